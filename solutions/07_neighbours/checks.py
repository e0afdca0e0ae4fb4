"""Checks for lesson 7. Reference neighbour lists come from scipy's k-d tree (cKDTree), an
independent implementation; the engine stage compares a run driven by the student's cell search
with the same run on demlab's all-pairs (brute) search, and the final contacts with the k-d tree."""
import math

import numpy as np
from scipy.spatial import cKDTree

from demlab.grading import Result, Stage, close

PROBES = "demlab.course.probes_07_neighbours"


def reference_pairs(x, r, skin):
    """Pairs with |x_j - x_i| < r_i + r_j + skin, from a k-d tree query at the largest cut-off."""
    cand = cKDTree(x).query_pairs(2.0 * r.max() + skin, output_type="ndarray")
    if len(cand) == 0:
        return np.zeros((0, 2), np.int64)
    i, j = cand.min(axis=1), cand.max(axis=1)
    d = np.linalg.norm(x[j] - x[i], axis=1)
    keep = d < r[i] + r[j] + skin
    p = np.stack([i[keep], j[keep]], axis=1)
    return p[np.lexsort((p[:, 1], p[:, 0]))]


def _cases(rng):
    """(label, x, r, skin): polydisperse and dilute, dense and equal, negative coordinates."""
    out = []
    n = 600
    out.append(("600 grains, radii 0.2 to 1.0, box [-20, 20]^2", rng.uniform(-20, 20, (n, 2)),
                rng.uniform(0.2, 1.0, n), 0.1))
    # a jittered triangular lattice: every grain has 6 neighbours at about one diameter
    k = 20
    a, b = np.meshgrid(np.arange(k), np.arange(k))
    x = np.stack([a.ravel() + 0.5 * (b.ravel() % 2), b.ravel() * math.sqrt(3) / 2], 1) * 1.0
    x = x + rng.uniform(-0.02, 0.02, x.shape) + np.array([-7.3, 3.1])
    out.append(("a jittered triangular lattice of 400 equal grains (radius 0.5)", x, np.full(len(x), 0.5), 0.05))
    # a few big grains among many small ones: a cell must fit the largest diameter
    r = np.where(rng.random(500) < 0.05, 2.0, 0.3)
    out.append(("500 grains, 5% of radius 2 among radius 0.3", rng.uniform(-15, 15, (500, 2)), r, 0.2))
    # a skin larger than a grain (a long refresh interval n_v): the search reaches well past contact
    out.append(("300 grains, radii 0.3 to 0.6, skin 1.5", rng.uniform(-12, 12, (300, 2)), rng.uniform(0.3, 0.6, 300),
                1.5))
    return out


def _compare(fn_name, fn, hint_missing, cells, rng):
    cases = _cases(rng)
    for label, x, r, skin in cases:
        got = fn(x.copy(), r.copy(), skin)
        got = np.asarray(got)
        if got.ndim != 2 or (len(got) and got.shape[1] != 2):
            raise AssertionError(f"{fn_name} returned shape {got.shape}, expected (m, 2): use sorted_pairs(i, j)")
        got = got.astype(np.int64).reshape(-1, 2)
        ref = reference_pairs(x, r, skin)
        if len(got) and np.any(got[:, 0] >= got[:, 1]):
            return Result(False, f"{label}: {fn_name} returned a pair with i >= j: list each pair once, i < j "
                                 f"(sorted_pairs does it)")
        gs = {tuple(p) for p in got.tolist()}
        if len(gs) != len(got):
            return Result(False, f"{label}: {fn_name} lists {len(got) - len(gs)} pair(s) twice, expected each pair "
                                 f"once: is only j > i kept, and the result passed through sorted_pairs?")
        rs = {tuple(p) for p in ref.tolist()}
        missing, extra = sorted(rs - gs), sorted(gs - rs)
        if missing:
            i, j = missing[0]
            gap = np.linalg.norm(x[j] - x[i]) - r[i] - r[j]
            why = _cell_diagnosis(x[i], x[j], r, skin) if cells else hint_missing
            return Result(False, f"{label}: {fn_name} missed {len(missing)} of {len(ref)} pairs, e.g. ({i}, {j}) "
                                 f"with gap {gap:.3f} < skin {skin} (radii {r[i]:.2g} and {r[j]:.2g}): {why}")
        if extra:
            i, j = extra[0]
            gap = np.linalg.norm(x[j] - x[i]) - r[i] - r[j]
            return Result(False, f"{label}: {fn_name} lists {len(extra)} pair(s) that are not neighbours, e.g. "
                                 f"({i}, {j}) with gap {gap:.3f} >= skin {skin}: is the distance test the last step?")
        if len(got) and np.any(np.diff(got[:, 0] * (len(r) + 1) + got[:, 1]) < 0):
            return Result(False, f"{label}: the pairs are right but not sorted by (i, j): use sorted_pairs")
    return Result(True, f"{fn_name} finds the same pairs as a k-d tree in {len(cases)} packings")


def check_grid(ex, rng):
    return _compare("grid_pairs", ex.grid_pairs,
                    "are the 8 cells around a grain's cell all visited, diagonals too, and is the cell side "
                    "the largest diameter plus the skin?", cells=True, rng=rng)


def check_sap(ex, rng):
    return _compare("sweep_and_prune", ex.sweep_and_prune,
                    "does each interval reach r + skin/2 on both sides, so that two intervals overlap "
                    "whenever the gap is below the skin?", cells=False, rng=rng)


def _settling_pile(rng):
    from demlab.packing import pack
    p = pack("random", n=250, radius=[0.35, 0.65], box=[0, 0, 16, 40], seed=int(rng.integers(1 << 30)))
    return p.x, p.r


def _reference_run(x, r, steps):
    """The same pile on demlab's all-pairs search, in the grader."""
    from demlab import Contact, Run, Scene, Simulation, Wall
    walls = [Wall.line((0, 0), (0, 1)), Wall.line((0, 0), (1, 0)), Wall.line((16, 0), (-1, 0))]
    scene = Scene(x=x, r=r, contact=Contact(kn=1.0e4, restitution=0.3), walls=walls,
                  run=Run(gravity=(0.0, -10.0), dt=2.0e-3, neighbor_every=10))
    with Simulation(scene, broadphase="brute") as sim:
        sim.step(steps)
        return sim.state()["x"]


def _cell_diagnosis(xi, xj, r, skin):
    """The likely reason why a search by cells misses the pair at xi, xj (radii r, skin)."""
    dist = float(np.linalg.norm(xj - xi))
    h = 2 * r.max() + skin
    if dist >= 2 * r.max():
        return (f"they are {dist:.3f} apart, beyond the largest diameter 2 r_max = {2 * r.max():.3f} but within "
                f"the skin: a cell side that forgets the skin misses them; it must be 2 r_max + skin = {h:.3f}")
    if dist >= 2 * r.mean() + skin:
        return (f"they are {dist:.3f} apart, beyond the mean diameter plus the skin ({2 * r.mean() + skin:.3f}): is "
                f"the cell side the LARGEST diameter plus the skin, {h:.3f}?")
    ci, cj = np.floor(xi / h).astype(int), np.floor(xj / h).astype(int)
    d = np.abs(ci - cj)
    if d.min() == 1:
        return f"their cells {ci.tolist()} and {cj.tolist()} are diagonal neighbours: are the diagonal cells visited?"
    if d.max() == 1:
        return f"their cells {ci.tolist()} and {cj.tolist()} are side by side: are the 8 cells around a grain's cell visited?"
    return f"they share the cell {ci.tolist()}: is every grain j > i of the same cell kept?"


def check_engine_grid(ex, rng):
    x, r = _settling_pile(rng)
    steps = 1500
    try:
        got, pairs, skin = ex.probe("settling_pile", x, r, 16.0, steps, 2.0e-3, 10)
    except RuntimeError as exc:
        return Result(False, f"with your GridSearch the settling pile blew up ({exc}). A contact that is never "
                             f"listed lets two grains sink into each other: are all 9 cells (the diagonal ones "
                             f"too) visited, is the cell side 2 r_max + skin, and every grain j > i of each cell kept?")
    got = np.asarray(got, float)
    if got.shape != x.shape or not np.all(np.isfinite(got)):
        return Result(False, f"the run with your GridSearch produced positions of shape {got.shape} with NaN, expected "
                             f"{x.shape}, finite: does visit write only cnt pairs, from slot base, and return cnt?")
    listed = {tuple(p) for p in np.asarray(pairs).reshape(-1, 2).tolist()}
    touching = reference_pairs(got, r, 0.0)
    missed = [tuple(p) for p in touching.tolist() if tuple(p) not in listed]
    if missed:
        i, j = missed[0]
        return Result(False, f"after {steps} steps of a pile settling, grains {i} and {j} overlap by "
                             f"{r[i] + r[j] - np.linalg.norm(got[j] - got[i]):.3g} but your search never listed "
                             f"them ({len(missed)} such pairs); "
                             f"{_cell_diagnosis(got[i], got[j], r, float(skin))}")
    ref = _reference_run(x, r, steps)
    err = float(np.abs(got - ref).max())
    if err > 1e-9:
        return Result(False, f"the run with your GridSearch drifts from the all-pairs run by {err:.3g} after "
                             f"{steps} steps: a pair is missed at some rebuild (one within the skin but not yet "
                             f"touching: is the cell side 2 r_max + skin?), or listed twice")
    return Result(True, f"{steps} steps with your cell search: the same trajectory as the all-pairs search "
                        f"(to {err:.1e}), {len(listed)} contacts all listed")


def check_interval(ex):
    # the last case is safe only at n_v = 1, a rebuild at every step: a valid answer, not a refusal
    cases = [(1.0, 1e-3, 0.1), (2.5, 4e-4, 0.05), (0.3, 1e-3, 0.2), (10.0, 1e-5, 0.01), (1.0, 1e-3, 3e-3)]
    for v, dt, skin in cases:
        want = math.floor(skin / (2 * v * dt) + 1e-9)
        try:
            got = ex.safe_rebuild_interval(v, dt, skin)
        except ValueError as exc:
            return Result(False, f"v_max = {v}, dt = {dt}, skin = {skin}: safe_rebuild_interval refused ({exc}), "
                                 f"expected n_v = {want}: 2 v_max dt = {2 * v * dt:g} fits {want} time(s) in the skin, "
                                 f"so a rebuild every {want} step(s) is safe; refuse only when not even one is")
        if not isinstance(got, (int, np.integer)) or isinstance(got, bool):
            return Result(False, f"safe_rebuild_interval({v}, {dt}, {skin}) returned {got!r}: a number of steps, "
                                 f"a whole number (math.floor)")
        if got != want:
            hint = ("two grains approach each other, both moving at v_max: the gap closes by 2 v_max dt per step"
                    if got == math.floor(skin / (v * dt) + 1e-9) else
                    "n_v steps later the gap may have closed by 2 v_max dt n_v, which must stay below the skin")
            return Result(False, f"v_max = {v}, dt = {dt}, skin = {skin}: n_v = {got}, expected {want}: {hint}")
        # the worst case, head on: gap just above the skin at a rebuild, both grains closing at v_max
        gap_after = skin * (1 + 1e-9) - 2 * v * dt * got
        if gap_after <= 0:
            return Result(False, f"v_max = {v}, dt = {dt}, skin = {skin}: with n_v = {got} two grains closing head "
                                 f"on at v_max close {2 * v * dt * got:.3g} > skin before the next update: n_v "
                                 f"must keep 2 v_max dt n_v below the skin")
    try:
        got = ex.safe_rebuild_interval(1.0, 1e-3, 1e-3)
    except ValueError:
        return Result(True, "n_v = skin / (2 v_max dt), rounded down; an impossible request is refused")
    return Result(False, f"skin = 0.001 with v_max dt = 0.001: even one step can close a gap of 0.002 > skin, "
                         f"yet safe_rebuild_interval returned {got!r}: raise ValueError saying what to change")


def check_prediction(ex):
    # the expected number of candidate tests of a cell search among grains spread uniformly:
    # n * (grains in 9 cells of side h) / 2 (j > i), against n (n - 1) / 2 for all pairs
    n, phi, r, skin = 4000, 0.5, 0.5, 0.1
    density = phi / (math.pi * r * r)
    cells = n * 9 * (2 * r + skin) ** 2 * density / 2
    want = n * (n - 1) / 2 / cells
    got = ex.predict_test_ratio()
    if isinstance(got, (int, float)) and abs(got / want - 0.5) < 0.1:
        hint = "about half the expected factor: the cell method tests each pair once too (j > i)"
    else:
        hint = "all pairs: n (n - 1) / 2 tests; cells: each grain against the grains j > i of 9 cells"
    return close(got, want, rel=0.45, what="your prediction of how many times fewer tests the cells make", hint=hint)


STAGES = [
    Stage("grid cells", 3, check_grid, time_limit=60,
          description="grid_pairs: the partition method gives the same pairs as a k-d tree"),
    Stage("sweep and prune", 2, check_sap, time_limit=60,
          description="sweep_and_prune: intervals on x, then y, then the distance"),
    Stage("engine grid search", 3, check_engine_grid, time_limit=240,
          description="GridSearch.visit drives demlab's engine: the same run as the all-pairs search"),
    Stage("choice of n_v", 2, check_interval, time_limit=30,
          description="safe_rebuild_interval: the largest n_v that misses no contact"),
    Stage("prediction: tests saved", 1, check_prediction, time_limit=20,
          description="predict_test_ratio: how many times fewer distance tests the cells make"),
]

WRONG = {
    "no_diagonal.py": ["grid cells", "engine grid search"],
    "mean_cell.py": ["grid cells"],
    "sap_no_skin.py": ["sweep and prune"],
    "one_grain_moves.py": ["choice of n_v"],
    "prediction_pairs_twice.py": ["prediction: tests saved"],
}
