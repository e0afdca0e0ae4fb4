"""WRONG ANSWER (the damping is ignored: 2/omega whatever zeta)."""
from demlab.grading import based_on

based_on(__file__, globals())


def leapfrog_limit(omega, zeta=0.0):
    return 2.0 / omega
