"""WRONG ANSWER (critical step off by a factor of two: 1/omega)."""
from demlab.grading import based_on

based_on(__file__, globals())


def leapfrog_limit(omega, zeta=0.0):
    return (1.0 / omega) * (math.sqrt(1.0 + zeta ** 2) - zeta)
