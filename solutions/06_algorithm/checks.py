"""Checks for lesson 6. References: closed-form two-grain values, an independent vectorised force
computation (pairs from scipy's cKDTree), demlab's compiled engine for the same box, and the energy
balance (nothing may create energy; the dashpots' loss must be accounted for)."""
import math

import numpy as np
from scipy.spatial import cKDTree

from demlab.grading import Result, Stage, all_of, close

KN = 1.0e3


def _box_grains(n, L, seed, speed=1.0):
    """n grains on a jittered lattice inside [0, L]^2 (radii 0.4..0.6, no overlap), random velocities."""
    rng = np.random.default_rng(seed)
    k = int(math.ceil(math.sqrt(n)))
    pitch = L / k
    ij = np.array([(a, b) for a in range(k) for b in range(k)][:n], float)
    r = rng.uniform(0.4, 0.6, n)
    slack = np.maximum(pitch / 2 - r - 0.02, 0.0)
    x = (ij + 0.5) * pitch + rng.uniform(-1, 1, (n, 2)) * slack[:, None]
    v = rng.normal(0.0, speed, (n, 2))
    return x, v, r, math.pi * r ** 2


def _reference_forces(x, v, r, kn, gamma_n, clipped=False):
    """Vectorised: pairs closer than 2 r_max from a k-d tree, then the spring-dashpot law (clipped:
    F_n held >= 0, the law of a common slip, used to name it)."""
    pairs = np.array(sorted(cKDTree(x).query_pairs(2.0 * r.max())), dtype=int).reshape(-1, 2)
    F = np.zeros_like(x)
    if len(pairs) == 0:
        return F, 0.0
    i, j = pairs[:, 0], pairs[:, 1]
    d = x[j] - x[i]
    dist = np.linalg.norm(d, axis=1)
    dn = dist - r[i] - r[j]
    keep = dn < 0
    i, j, d, dist, dn = i[keep], j[keep], d[keep], dist[keep], dn[keep]
    nij = d / dist[:, None]
    rate = np.einsum("ij,ij->i", v[j] - v[i], nij)
    fn = -kn * dn - gamma_n * rate
    if clipped:
        fn = np.maximum(fn, 0.0)
    np.add.at(F, i, -fn[:, None] * nij)
    np.add.at(F, j, fn[:, None] * nij)
    return F, float(np.sum(gamma_n * rate ** 2))


def _as_forces(out, n):
    if not (isinstance(out, tuple) and len(out) == 2):
        raise AssertionError("contact_forces must return a pair (F, P): F of shape (n, 2) and P a float")
    F = np.asarray(out[0], float)
    if F.shape != (n, 2):
        raise AssertionError(f"F has shape {F.shape}, expected ({n}, 2): one force vector per grain")
    if not np.all(np.isfinite(F)) or not math.isfinite(float(out[1])):
        raise AssertionError("F or P holds NaN or inf: is there a division by a zero distance?")
    return F, float(out[1])


def check_forces(ex, rng):
    # two grains closing at speed 1, overlap 0.1: F_n = k_n 0.1 + gamma_n 1 on each, opposite
    gamma = 20.0
    x = np.array([[0.0, 0.0], [0.9, 0.0]])
    v = np.array([[0.0, 0.0], [-1.0, 0.0]])
    F, P = _as_forces(ex.contact_forces(x, v, np.array([0.5, 0.5]), KN, gamma), 2)
    fn = KN * 0.1 + gamma * 1.0
    if abs(F[1, 0] - fn) > 1e-9 * fn and abs(F[1, 0] - (KN * 0.1 - gamma)) < 1e-9 * fn:
        return Result(False, f"two grains closing at speed 1 with overlap 0.1: F_n = {F[1, 0]:.6g}, expected "
                             f"k_n 0.1 + gamma_n 1 = {fn:.6g}: the dashpot must oppose the approach "
                             f"(check the sign of d(delta_n)/dt)")
    if not np.allclose(F, [[-fn, 0.0], [fn, 0.0]], rtol=1e-9, atol=1e-9):
        return Result(False, f"two grains closing at speed 1 with overlap 0.1: F = {F.tolist()}, expected "
                             f"[[{-fn}, 0], [{fn}, 0]]: grain 1 is pushed along +x, grain 0 along -x")
    res = close(P, gamma * 1.0, rel=1e-9, what="dissipated power of that contact",
                hint="P = gamma_n (d delta_n / dt)^2 summed over contacts")
    if not res.ok:
        return res
    # the end of a contact: separating at speed 1 with overlap 0.005, the dashpot outpulls the spring
    x = np.array([[0.0, 0.0], [0.995, 0.0]])
    v = np.array([[0.0, 0.0], [1.0, 0.0]])
    F, _ = _as_forces(ex.contact_forces(x, v, np.array([0.5, 0.5]), KN, gamma), 2)
    fn = KN * 0.005 - gamma * 1.0
    if not np.allclose(F, [[-fn, 0.0], [fn, 0.0]], rtol=1e-9, atol=1e-9):
        why = ("the force is clipped at zero: the lecture's law -k_n delta_n - gamma_n d(delta_n)/dt is negative "
               "here (the dashpot pulls)" if abs(F[1, 0]) < 1e-12 else
               "F_n = -k_n delta_n - gamma_n d(delta_n)/dt with d(delta_n)/dt = +1 (separating)")
        return Result(False, f"two grains separating at speed 1 with overlap 0.005: F_n on grain 1 = {F[1, 0]:.6g}, "
                             f"expected k_n 0.005 - gamma_n 1 = {fn:.6g}: {why}")
    # many grains, many contacts: compare with an independent computation
    n = 40
    x = rng.uniform(0, 7.0, (n, 2))
    v = rng.normal(0, 1, (n, 2))
    r = rng.uniform(0.4, 0.6, n)
    F, P = _as_forces(ex.contact_forces(x, v, r, KN, gamma), n)
    Fr, Pr = _reference_forces(x, v, r, KN, gamma)
    total = np.abs(F.sum(axis=0)).max()
    scale = np.abs(Fr).max()
    if total > 1e-9 * scale:
        return Result(False, f"the forces of {n} grains sum to {F.sum(axis=0).round(4).tolist()}, not zero: "
                             f"Newton's third law; does j receive +F_ij when i receives -F_ij?")
    err = np.abs(F - Fr).max(axis=1)
    g = int(np.argmax(err))
    if err[g] > 1e-9 * scale:
        if np.allclose(F, _reference_forces(x, v, r, KN, gamma, clipped=True)[0], rtol=1e-9, atol=1e-9 * scale):
            why = ("your forces are those of a law clipped at F_n >= 0: the lecture's spring-dashpot lets the "
                   "dashpot pull (F_n < 0) when two grains separate faster than k_n delta_n / gamma_n")
        elif np.allclose(F, 2 * Fr, rtol=1e-9, atol=1e-9 * scale):
            why = "every force is twice the expected one: is each pair visited twice (j over all grains, not j > i)?"
        else:
            why = "is every overlapping pair (j > i) visited once, with the normal from i to j?"
        return Result(False, f"{n} overlapping grains: grain {g} gets F = {F[g].round(4).tolist()}, expected "
                             f"{Fr[g].round(4).tolist()}: {why}")
    return all_of(close(P, Pr, rel=1e-9, what=f"dissipated power of {n} grains"),
                  Result(True, f"{n} grains: forces and dissipated power match an independent computation"))


def check_energies(ex):
    L = 10.0
    r = np.array([0.5, 0.5, 0.4])
    m = np.array([1.0, 2.0, 3.0])
    # a pair overlapping by 0.1, grain 2 overlapping the left wall by 0.05 and the bottom by 0.02
    x = np.array([[3.0, 5.0], [3.9, 5.0], [0.35, 0.38]])
    v = np.array([[1.0, 0.0], [0.0, -2.0], [0.5, 0.5]])
    e = ex.energies(x, v, r, m, KN, L)
    ke = 0.5 * (1.0 * 1.0 + 2.0 * 4.0 + 3.0 * 0.5)
    el = 0.5 * KN * (0.1 ** 2 + 0.05 ** 2 + 0.02 ** 2)
    res_el = close(e["elastic"], el, rel=1e-9, what="elastic energy (one pair overlapping 0.1, a grain 0.05 "
                   "into the left wall and 0.02 into the floor)",
                   hint=("each pair is counted twice?" if abs(e["elastic"] - el - 0.5 * KN * 0.01) < 1e-6 else
                         "k_n delta_n^2 / 2 per overlapping pair, and per grain-wall overlap"))
    return all_of(close(e["kinetic"], ke, rel=1e-9, what="kinetic energy", hint="sum of m v^2 / 2"), res_el)


def _run(ex, x, v, r, m, gamma, L, dt, steps, every):
    out = ex.run_box(x, v, r, m, KN, gamma, L, dt, steps, every)
    for key in ("t", "kinetic", "elastic", "dissipated", "x", "v"):
        if key not in out:
            raise AssertionError(f"run_box must return a dict with {key!r}")
        if not np.all(np.isfinite(np.asarray(out[key], float))):
            raise AssertionError(f"run_box: {key!r} holds NaN or inf: the run blew up (time step too large "
                                 f"for your scheme?)")
    # the records: every `every` steps from the start, and the last step
    steps_kept = sorted(set(range(0, steps + 1, every)) | {steps})
    t = np.asarray(out["t"], float).reshape(-1)
    if t.shape != (len(steps_kept),) or not np.allclose(t, dt * np.array(steps_kept), rtol=1e-9, atol=1e-12):
        raise AssertionError(f"run_box(steps={steps}, every={every}) recorded at t = {t[:4].round(6).tolist()}..., "
                             f"{len(t)} records; expected {len(steps_kept)} records at k dt for k = 0, {every}, "
                             f"{2 * every}, ... and the last step")
    return out


def _t_contact(r, kn):
    m = math.pi * r ** 2
    return math.pi * math.sqrt(0.5 * m / kn)


def _engine_box(x, v, r, L, dt, steps, gamma):
    """demlab's engine on the same box (four line walls, brute-force detection): its state after `steps`."""
    from demlab import Contact, Run, Scene, Simulation, Wall
    walls = [Wall.line((0, 0), (1, 0)), Wall.line((L, 0), (-1, 0)), Wall.line((0, 0), (0, 1)),
             Wall.line((0, L), (0, -1))]
    scene = Scene(x=x, r=r, v=v, density=1.0, contact=Contact(kn=KN, gamma_n=gamma), walls=walls,
                  run=Run(dt=dt, broadphase="brute"))
    with Simulation(scene) as sim:
        sim.step(steps)
        return sim.state()


def check_elastic_box(ex, rng):
    L = 6.0
    x, v, r, m = _box_grains(12, L, seed=int(rng.integers(1 << 30)))
    # grains 0 and 1 (lattice neighbours) start overlapping by 0.02: a_0 is not zero, so the first
    # half kick v_1/2 = v_0 + a_0 dt/2 shows
    d = x[1] - x[0]
    x[1] = x[0] + d / np.linalg.norm(d) * (r[0] + r[1] - 0.02)
    dt = _t_contact(0.4, KN) / 40
    steps = 300
    ref = _engine_box(x, v, r, L, dt, steps, gamma=None)
    out = _run(ex, x, v, r, m, 0.0, L, dt, steps, every=10)
    err = np.abs(np.asarray(out["x"]) - ref["x"]).max()
    if err > 1e-6:
        return Result(False, f"after {steps} steps the positions differ from demlab's engine by up to {err:.3g} "
                             f"(grain diameter ~1): is v_1/2 = v_0 + a_0 dt/2, and x_k = x_(k-1) + v_(k-1/2) dt?")
    verr = np.abs(np.asarray(out["v"]) - ref["v"]).max()
    if verr > 1e-5:
        return Result(False, f"after {steps} steps the whole-step velocities differ from demlab's engine by up "
                             f"to {verr:.3g}: is the returned v the average of v_(k-1/2) and v_(k+1/2)?")
    # a longer run: the total energy must stay put (leapfrog, no damping)
    out = _run(ex, x, v, r, m, 0.0, L, dt, 3000, every=10)
    E = np.asarray(out["kinetic"]) + np.asarray(out["elastic"])
    drift = float(np.max(np.abs(E - E[0])) / E[0])
    if drift > 5e-3:
        return Result(False, f"kinetic + elastic energy wanders by {drift:.2%} of its initial value in 3000 "
                             f"undamped steps (expected < 0.5%): leapfrog conserves it; explicit Euler does not")
    return Result(True, f"trajectory matches demlab's engine to {err:.1e}; energy kept to {drift:.2%} "
                        f"over 3000 steps")


def _books_diagnosis(ex, gamma):
    """Why the energy books gain energy, from the student's force on one separating pair: a
    clipped law removes less energy than the booked gamma_n (d delta_n / dt)^2; a reversed dashpot
    pushes along the relative velocity."""
    # grains separating at speed 1 with a small overlap: -k_n delta_n - gamma_n = negative (a pull)
    x = np.array([[0.0, 0.0], [0.995, 0.0]])
    v = np.array([[0.0, 0.0], [1.0, 0.0]])
    F, _ = _as_forces(ex.contact_forces(x, v, np.array([0.5, 0.5]), KN, gamma), 2)
    pull = KN * 0.005 - gamma
    if abs(F[1, 0]) < 1e-12 and pull < 0:
        return (f"two grains separating at speed 1 with overlap 0.005 get F_n = 0 from your contact_forces, "
                f"expected {pull:.4g} (a pull): the force is clipped at zero, so the dashpot removes less than the "
                f"gamma_n (d delta_n / dt)^2 your books count. Either keep the lecture's law or book the power "
                f"the clipped force really removes")
    if abs(F[1, 0] - (KN * 0.005 + gamma)) < 1e-9 * KN:
        return "the dashpot pushes along the relative velocity: check the sign of d(delta_n)/dt in F_n"
    return "is the dissipated energy the dashpots' power gamma_n (d delta_n / dt)^2 times dt, walls included?"


def check_damped_box(ex, rng):
    L = 6.0
    x, v, r, m = _box_grains(12, L, seed=int(rng.integers(1 << 30)))
    dt = _t_contact(0.4, KN) / 40
    mstar = 0.5 * math.pi * 0.5 ** 2
    gamma = 2 * 0.3 * math.sqrt(mstar * KN)      # damping ratio about 0.3 for a mean pair
    # the dashpots' velocity: the engine's v_k ~ v_(k-1/2) + a_(k-1) dt/2, step for step
    ref = _engine_box(x, v, r, L, dt, 300, gamma=gamma)
    out = _run(ex, x, v, r, m, gamma, L, dt, 300, every=10)
    err = np.abs(np.asarray(out["x"]) - ref["x"]).max()
    if err > 1e-6:
        return Result(False, f"with dashpots, after 300 steps the positions differ from demlab's engine by up to "
                             f"{err:.3g} (they agree without them): do the dashpots see v_k ~ v_(k-1/2) + a_(k-1) dt/2, "
                             f"half a step of the last acceleration, not v_(k-1/2) nor a whole step?")
    out = _run(ex, x, v, r, m, gamma, L, dt, 3000, every=10)
    K, E, D = (np.asarray(out[k], float) for k in ("kinetic", "elastic", "dissipated"))
    E0 = K[0] + E[0]
    if D[-1] < 0.2 * E0:
        return Result(False, f"the dashpots dissipated {D[-1]:.4g} of an initial {E0:.4g} in 3000 steps "
                             f"(kinetic energy now {K[-1]:.4g}): is the dissipated energy accumulated, "
                             f"(P_contacts + P_walls) dt at each step?")
    if np.any(np.diff(D) < -1e-12 * E0):
        return Result(False, "the dissipated energy decreases at some step: it can only grow (P >= 0)")
    grown = float(np.max(K + E + D - E0) / E0)
    if grown > 0.02:
        return Result(False, f"kinetic + elastic + dissipated rose to {1 + grown:.3g} times the initial energy, "
                             f"expected it to stay within 2% of it: {_books_diagnosis(ex, gamma)}")
    gap = float(np.max(np.abs(K + E + D - E0)) / E0)
    if gap > 0.02:
        return Result(False, f"kinetic + elastic + dissipated departs from the initial energy by {gap:.1%} "
                             f"(expected < 2%): does the dissipation count the walls' dashpots, at every step?")
    return Result(True, f"{D[-1] / E0:.0%} of the energy dissipated; the books balance to {gap:.2%}")


def check_prediction(ex):
    # the leapfrog is second order: an energy error ~ dt^2 shrinks 3^2 times when dt does 3 times
    order, shrink = 2, 3.0
    want = shrink ** order
    got = ex.predict_energy_error_ratio()
    hint = ("that is how a first-order scheme (explicit Euler) would do; the leapfrog is of order 2"
            if isinstance(got, (int, float)) and abs(got - shrink) < 0.5 else
            "the leapfrog's energy error scales as dt to the power of its order")
    return close(got, want, rel=0.25, what="your prediction of the energy error's shrink factor when dt is "
                 "divided by 3", hint=hint)


STAGES = [
    Stage("all-pairs forces", 3, check_forces, time_limit=60,
          description="contact_forces: the double loop over pairs, Newton's third law, the dashpot"),
    Stage("energies", 2, check_energies, time_limit=30,
          description="energies: kinetic and elastic (pairs and walls)"),
    Stage("elastic box", 3, check_elastic_box, time_limit=180,
          description="run_box without damping: the same trajectory as demlab, energy conserved"),
    Stage("damped box", 2, check_damped_box, time_limit=180,
          description="run_box with damping: kinetic + elastic + dissipated = initial energy"),
    Stage("prediction: energy error", 1, check_prediction, time_limit=20,
          description="predict_energy_error_ratio: how the leapfrog's error shrinks with dt"),
]

# run_box calls contact_forces and energies: a bug there also breaks the runs that use them
WRONG = {
    "one_sided.py": ["all-pairs forces", "elastic box", "damped box"],
    "sign_dashpot.py": ["all-pairs forces", "damped box"],
    "double_elastic.py": ["energies", "elastic box", "damped box"],
    "explicit_euler.py": ["elastic box", "damped box"],
    "forgets_dissipation.py": ["damped box"],
    "first_order_prediction.py": ["prediction: energy error"],
    "clipped_force.py": ["all-pairs forces", "damped box"],
    "no_first_half_kick.py": ["elastic box"],
    "dashpots_half_step_late.py": ["damped box"],
}
