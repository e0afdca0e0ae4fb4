"""WRONG ANSWER (the disk's inertia forgotten: domega_r = dv_t)."""
from demlab.grading import based_on

based_on(__file__, globals())


def oblique_impact(v_n, v_t, e, mu):
    jt = mu * (1.0 + e) * v_n
    if v_t <= 3.0 * jt:
        jt = v_t / 3.0
    return jt, jt
