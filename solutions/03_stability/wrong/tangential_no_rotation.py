"""WRONG ANSWER (tangential mode without the rotation: sqrt(kt/m*))."""
from demlab.grading import based_on

based_on(__file__, globals())


def tangential_omega(kt, m_i, m_j=None):
    m_eff = m_i if m_j is None else m_i * m_j / (m_i + m_j)
    return math.sqrt(kt / m_eff)
