"""Graded stages of lesson 4. References: Coulomb's law for the tangential spring (an
independent numpy implementation of the rule), the sliding disk on an incline
a = g (sin θ - μ cos θ), α = 2 μ g cos θ / r, and the rigid-body oblique impact in gross sliding
Δv_t = μ (1+e) v_n, Δ(ω r) = 2 μ (1+e) v_n (impulse balance of a disk, I = m r²/2)."""
import math

import numpy as np

from demlab.grading import Result, Stage, all_of, close

PROBES = "demlab.course.probes_04_friction"

G = 9.81
R = 0.5
KN = 1.0e5


def _coulomb_reference(d, du, v, fn, kt, gt, mu):
    d_new = d + du
    ft = -kt * d_new - gt * v
    cap = mu * max(fn, 0.0)
    if abs(ft) > cap:
        ft = math.copysign(cap, ft)
        d_new = -(ft + gt * v) / kt
    return ft, d_new


CASES = [  # delta_t, du_t, v_t, f_n, kt, gamma_t, mu : what it tests
    ((1e-3, 5e-4, 0.1, 100.0, 1e4, 2.0, 0.5), "sticking contact (|F_t| below mu F_n)"),
    ((4e-3, 2e-3, 0.1, 100.0, 1e4, 2.0, 0.5), "sliding contact (trial force above mu F_n)"),
    ((-4e-3, -2e-3, -0.1, 100.0, 1e4, 0.0, 0.3), "sliding the other way"),
    ((1e-3, 1e-3, 0.0, -5.0, 1e4, 0.0, 0.5), "no normal force (F_n < 0): no friction"),
]


def _cases(rng):
    """CASES with every number scaled by a random factor (signs and regimes kept)."""
    out = []
    for args, what in CASES:
        sliding = _sliding(*args)
        while True:
            d, du, v, fn, kt, gt, mu = args
            f = rng.uniform(0.7, 1.3, 4)
            case = (d * f[0], du * f[0], v * f[1], fn * f[2], kt * f[3], gt * f[1], mu)
            if _sliding(*case) == sliding:
                break
        out.append((case, what))
    return out


def _sliding(d, du, v, fn, kt, gt, mu):
    return abs(-kt * (d + du) - gt * v) > mu * max(fn, 0.0)


def check_coulomb(ex, rng):
    cases = _cases(rng)
    got = np.asarray(ex.probe("coulomb_update", [c for c, _ in cases]), float)
    if got.shape != (len(cases), 2):
        return Result(False, f"update returned {got.shape[-1] if got.ndim == 2 else got.shape} values per call; "
                             f"expected two: (F_t, new delta_t)")
    for (args, what), (ft, d) in zip(cases, got):
        ft_ref, d_ref = _coulomb_reference(*args)
        hint = {"sticking": "below the cap the spring acts alone: F_t = -kt (delta_t + du_t) - gamma_t v_t",
                "sliding c": "above mu F_n the force is capped at mu F_n, with the sign of the trial force",
                "sliding t": "the cap keeps the sign of the trial force",
                "no normal": "the cap is mu max(F_n, 0): no normal force, no friction"}
        h = next(v for k, v in hint.items() if what.startswith(k))
        r1 = close(ft, ft_ref, abs_=1e-9 + 1e-9 * abs(ft_ref), what=f"F_t for a {what}", hint=h)
        if not r1.ok:
            return r1
        r2 = close(d, d_ref, abs_=1e-12 + 1e-9 * abs(d_ref), what=f"new delta_t for a {what}",
                   hint="while sliding, hold the spring at the bound: delta_t = -(F_t + gamma_t v_t) / kt, so "
                        "that it does not keep stretching")
        if not r2.ok:
            return r2
    return Result(True, f"Coulomb's law right in the {len(cases)} cases (stick, slide both ways, no normal force)")


def _disk_on_floor(ex, gravity, x0, v0, omega0, mu, restitution, dt, steps, every):
    return np.asarray(ex.probe("disk_on_floor", R, KN, gravity, x0, v0, omega0, mu, restitution, dt, steps, every),
                      float)


def check_incline(ex, rng):
    theta = math.radians(rng.uniform(25.0, 35.0))
    mu = rng.uniform(0.3, 0.8) * math.tan(theta) / 3      # below tan(theta)/3: it slides
    a_ref = G * (math.sin(theta) - mu * math.cos(theta))
    alpha_ref = 2 * mu * G * math.cos(theta) / R
    a, alpha = ex.sliding_on_incline(theta, mu, R, G)
    r0 = all_of(close(a, a_ref, rel=1e-6, what="sliding_on_incline: a",
                      hint="gravity along the slope g sin(theta) minus friction mu g cos(theta)"),
                close(alpha, alpha_ref, rel=1e-6, what="sliding_on_incline: alpha",
                      hint="torque r mu m g cos(theta) over I = m r^2 / 2"))
    if not r0.ok:
        return r0
    # the slope: a horizontal floor with gravity tilted by theta (the disk slides towards +x)
    m = math.pi * R ** 2
    gvec = (G * math.sin(theta), -G * math.cos(theta))
    y0 = R - m * G * math.cos(theta) / KN
    tr = _disk_on_floor(ex, gvec, (0.0, y0), (0.0, 0.0), 0.0, mu, 0.5, 2e-4, 2500, 250)
    t, vx, om = tr[:, 0], tr[:, 3], tr[:, 5]
    a_meas = (vx[-1] - vx[0]) / (t[-1] - t[0])
    al_meas = (om[-1] - om[0]) / (t[-1] - t[0])
    return all_of(
        r0,
        close(a_meas, a_ref, rel=0.01, what="acceleration of the sliding disk in the engine",
              hint="a disk sliding at mu < tan(theta)/3 is slowed by mu F_n exactly: is the force capped at mu F_n?"),
        close(al_meas, -alpha_ref, rel=0.02, what="its angular acceleration (negative: it turns clockwise "
                                                  "rolling towards +x)",
              hint="friction at the bottom opposes the slip and spins the disk forward"))


def check_oblique(ex, rng):
    vn, e, mu = rng.uniform(0.5, 1.5), rng.uniform(0.5, 0.9), rng.uniform(0.2, 0.4)
    limit = 3 * mu * (1 + e) * vn       # above it the contact point slides throughout the impact
    cases = [((vn, rng.uniform(1.2, 2.0) * limit, e, mu), "sliding throughout"),
             ((vn, rng.uniform(0.2, 0.8) * limit, e, mu), "leaves rolling")]
    out = []
    for (vn, vt, e, mu), what in cases:
        jt = mu * (1 + e) * vn
        if vt <= 3 * jt:
            jt = vt / 3
        dvt, dwr = ex.oblique_impact(vn, vt, e, mu)
        args = f"{vn:.3g}, {vt:.3g}, {e:.3g}, {mu:.3g}"
        out.append(close(dvt, jt, rel=1e-6, what=f"oblique_impact({args}) dv_t ({what})",
                         hint="friction impulse mu J_n = mu m (1+e) v_n, or just enough to stop the contact "
                              "point sliding (v_t' = r omega')"))
        out.append(close(dwr, 2 * jt, rel=1e-6, what=f"oblique_impact({args}) domega_r ({what})",
                         hint="the same impulse turns the disk: I domega = r J_t with I = m r^2 / 2, so "
                              "domega_r = 2 dv_t"))
    r0 = all_of(*out)
    if not r0.ok:
        return r0
    vn, vt, e, mu = 1.0, rng.uniform(1.8, 2.2), 0.8, 0.3      # 3 mu (1 + e) vn = 1.62: it slides throughout
    tr = _disk_on_floor(ex, (0.0, 0.0), (0.0, R + 0.002), (vt, -vn), 0.0, mu, e, 2e-5, 2000, 20)
    if not (tr[-1, 2] > R and tr[-1, 4] > 0):
        return Result(False, f"the disk has not bounced off the floor after the impact (height {tr[-1, 2]:.4g}, "
                             f"vertical velocity {tr[-1, 4]:.3g})")
    dvt_ref = mu * (1 + e) * vn
    return all_of(
        r0,
        close(vt - tr[-1, 3], dvt_ref, rel=0.03, what="tangential velocity lost in the simulated impact",
              hint="in gross sliding the friction impulse is mu times the normal impulse: is F_t capped at mu F_n?"),
        close(-tr[-1, 5] * R, 2 * dvt_ref, rel=0.03, what="r omega gained in the simulated impact",
              hint="the friction force must oppose the slip of the contact point"))


STAGES = [
    Stage("Coulomb slider", 3, check_coulomb, time_limit=60),
    Stage("sliding on an incline", 3, check_incline, time_limit=120),
    Stage("oblique impact", 3, check_oblique, time_limit=120),
]

WRONG = {
    "no_slip_cap.py": ["Coulomb slider", "sliding on an incline", "oblique impact"],
    "spring_not_held.py": ["Coulomb slider"],
    "incline_no_cosine.py": ["sliding on an incline"],
    "impact_no_rotation_factor.py": ["oblique impact"],
}
