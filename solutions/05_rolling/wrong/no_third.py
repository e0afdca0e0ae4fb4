"""WRONG ANSWER (the rolling criterion of a block, mu >= tan(theta), not tan(theta)/3)."""
from demlab.grading import based_on

based_on(__file__, globals())


def incline_motion(theta, mu, r, g=9.81):
    if mu >= math.tan(theta):
        a = 2.0 / 3.0 * g * math.sin(theta)
        return a, a / r, True
    a = g * (math.sin(theta) - mu * math.cos(theta))
    return a, 2.0 * mu * g * math.cos(theta) / r, False
