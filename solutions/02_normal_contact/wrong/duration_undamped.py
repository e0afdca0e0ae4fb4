"""WRONG ANSWER (contact duration of the undamped spring, whatever the damping)."""
from demlab.grading import based_on

based_on(__file__, globals())


def contact_duration(kn, m_eff, zeta):
    return math.pi / math.sqrt(kn / m_eff)
