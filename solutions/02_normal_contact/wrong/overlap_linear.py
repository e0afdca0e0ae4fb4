"""WRONG ANSWER (energy balance written with delta_max instead of delta_max^2)."""
from demlab.grading import based_on

based_on(__file__, globals())


def stiffness_for_overlap(v_impact, m_eff, diameter, fraction):
    return m_eff * v_impact ** 2 / (fraction * diameter)
