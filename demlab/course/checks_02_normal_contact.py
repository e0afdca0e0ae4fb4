"""Graded stages of lesson 2. References: the linear spring-dashpot's analytic restitution
e = exp(-pi zeta / sqrt(1 - zeta^2)), contact duration t_c = pi / (omega_0 sqrt(1 - zeta^2)) and
the elastic overlap delta_max = v sqrt(m*/k_n) (DESIGN.md, "Reference results")."""
import math

import numpy as np

from demlab.grading import Result, Stage, all_of, close

R = 0.5
M = math.pi * R ** 2          # areal mass of the test disk (density 1)
KN = 1.0e4


def _zeta(e):
    le = math.log(e)
    return -le / math.sqrt(math.pi ** 2 + le ** 2)


def _t_contact(kn, m, zeta):
    return math.pi / (math.sqrt(kn / m) * math.sqrt(1.0 - zeta ** 2))


def impact(ex, kn, gamma_n, v0=1.0, steps_per_contact=200):
    """A disk thrown at a wall with the student's normal force. Returns (e, t_c, max overlap / d)
    measured from the trajectory (crossing times interpolated between steps)."""
    from demlab import Contact, ContactLaw, Run, Scene, Simulation, Wall
    tc0 = _t_contact(kn, M, 0.0)
    dt = tc0 / steps_per_contact
    gap = 5 * v0 * dt
    scene = Scene(x=[[0.0, R + gap]], r=[R], v=[[0.0, -v0]], contact=Contact(kn=kn, gamma_n=gamma_n),
                  walls=[Wall.line((0.0, 0.0), (0.0, 1.0))], run=Run(dt=dt))
    ys, vs = [R + gap], [-v0]
    with Simulation(scene, law=ContactLaw(normal=ex.SpringDashpot())) as sim:
        for _ in range(6 * steps_per_contact):
            sim.step(1)
            s = sim.state()
            ys.append(float(s["x"][0, 1]))
            vs.append(float(s["v"][0, 1]))
            if ys[-1] > R + gap or not math.isfinite(ys[-1]):
                break
    g = np.array(ys) - R
    inside = np.flatnonzero(g < 0)
    if not len(inside) or not np.isfinite(g).all():
        return float("nan"), float("nan"), float("nan")
    a, b = inside[0], inside[-1]
    if b == len(g) - 1:        # never left the wall
        return 0.0, float("inf"), float(-g.min() / (2 * R))
    t_in = (a - 1 + g[a - 1] / (g[a - 1] - g[a])) * dt
    t_out = (b + g[b] / (g[b] - g[b + 1])) * dt
    return vs[-1] / v0, t_out - t_in, float(-g.min() / (2 * R))


def check_damping_ratio(ex):
    out = []
    for e in (0.1, 0.5, 0.9):
        out.append(close(ex.damping_ratio(e), _zeta(e), rel=1e-6, what=f"damping_ratio({e})",
                         hint="invert e = exp(-pi zeta / sqrt(1 - zeta^2)): zeta = -ln e / sqrt(pi^2 + ln^2 e)"))
    out.append(close(ex.damping_ratio(1.0), 0.0, abs_=1e-12, what="damping_ratio(1.0)",
                     hint="an elastic contact (e = 1) has no dashpot"))
    m, kn = 0.3, 2.0e5
    out.append(close(ex.dashpot_coefficient(0.5, m, kn), 2 * _zeta(0.5) * math.sqrt(m * kn), rel=1e-6,
                     what="dashpot_coefficient(e=0.5, m*=0.3, kn=2e5)",
                     hint="gamma_n = 2 zeta sqrt(m* kn): zeta is gamma_n over the critical damping 2 sqrt(m* kn)"))
    return all_of(*out)


def check_restitution(ex):
    out = []
    for e in (0.5, 0.9):
        gamma = 2 * _zeta(e) * math.sqrt(M * KN)
        e_meas, _, _ = impact(ex, KN, gamma)
        out.append(close(e_meas, e, abs_=0.01, what=f"restitution measured with gamma_n for e = {e}:",
                         hint="is the dashpot force opposing the relative velocity (F_n = -kn delta_n - "
                              "gamma_n d(delta_n)/dt)? is the spring force pushing the grains apart?"))
    return all_of(*out)


def check_contact_duration(ex):
    out = []
    for kn, m, zeta in ((1.0e4, M, 0.0), (1.0e4, M, 0.4), (2.0e5, 0.01, 0.7)):
        out.append(close(ex.contact_duration(kn, m, zeta), _t_contact(kn, m, zeta), rel=1e-6,
                         what=f"contact_duration(kn={kn:g}, m*={m:g}, zeta={zeta})",
                         hint="half a period of the damped oscillator: pi / (omega_0 sqrt(1 - zeta^2))"))
    zeta = _zeta(0.3)
    _, tc, _ = impact(ex, KN, 2 * zeta * math.sqrt(M * KN))
    out.append(close(tc, _t_contact(KN, M, zeta), rel=0.01, what="contact duration measured at e = 0.3",
                     unit="s", hint="the spring term sets the duration: is it -kn delta_n, with delta_n < 0 "
                                    "in contact?"))
    return all_of(*out)


def check_overlap(ex):
    v, d, frac = 2.0, 2 * R, 0.01
    kn_ref = M * (v / (frac * d)) ** 2
    kn = ex.stiffness_for_overlap(v, M, d, frac)
    r1 = close(kn, kn_ref, rel=1e-6, what="stiffness_for_overlap(v=2, m*=0.785, d=1, fraction=0.01)",
               hint="elastic energy at the deepest point equals the kinetic energy: kn delta_max^2 = m* v^2")
    if not r1.ok:
        return r1
    _, _, ov = impact(ex, float(kn), 0.0, v0=v)
    return all_of(r1, close(ov, frac, abs_=0.0003, what="largest overlap / diameter in an elastic impact",
                            hint="the overlap is set by the spring alone (kn delta_n)"))


STAGES = [
    Stage("damping ratio", 2, check_damping_ratio, time_limit=30),
    Stage("restitution", 3, check_restitution, time_limit=90),
    Stage("contact duration", 2, check_contact_duration, time_limit=90),
    Stage("overlap against diameter", 2, check_overlap, time_limit=90),
]

WRONG = {
    "dashpot_sign.py": ["restitution"],
    "zeta_without_pi.py": ["damping ratio"],
    "duration_undamped.py": ["contact duration"],
    "overlap_linear.py": ["overlap against diameter"],
}
