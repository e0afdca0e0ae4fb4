"""WRONG ANSWER (the disk's rotational inertia forgotten: deceleration mu_roll g)."""
from demlab.grading import based_on

based_on(__file__, globals())


def stopping_distance(v0, mu_roll, g=9.81):
    return v0 ** 2 / (2.0 * mu_roll * g)
