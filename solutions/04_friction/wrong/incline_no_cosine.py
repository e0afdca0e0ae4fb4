"""WRONG ANSWER (friction mu m g instead of mu m g cos(theta))."""
from demlab.grading import based_on

based_on(__file__, globals())


def sliding_on_incline(theta, mu, r, g=9.81):
    a = g * (math.sin(theta) - mu)
    alpha = 2.0 * mu * g * math.cos(theta) / r
    return a, alpha
