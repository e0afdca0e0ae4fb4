"""WRONG ANSWER (the pi^2 forgotten when inverting the restitution formula)."""
from demlab.grading import based_on

based_on(__file__, globals())


def damping_ratio(e):
    le = math.log(e)
    return -le / math.sqrt(1.0 + le ** 2)
