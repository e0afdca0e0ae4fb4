"""Damping models: how the dashpot coefficient gamma_n (force per velocity) is set for a contact.

- "restitution": gamma_n = 2 zeta sqrt(m* k_n) with zeta from e, so every contact has the same e
  whatever the masses: zeta = -ln e / sqrt(pi^2 + ln^2 e).
- "constant": gamma_n given directly (force per velocity), the same for every contact.
- "mass": gamma_n = nu m* with nu in 1/time (LAMMPS gran/hooke's convention, used by the benchmark).
m* is the reduced mass m_i m_j / (m_i + m_j), or m_i against a wall.
"""
import math

import taichi as ti

from ..errors import SceneError

# codes baked into the kernels with ti.static
NONE, RESTITUTION, CONSTANT, MASS = 0, 1, 2, 3


def zeta_from_restitution(e: float) -> float:
    """Damping ratio of a linear spring-dashpot that gives the restitution coefficient e (0 < e <= 1)."""
    if not (0.0 < e <= 1.0):
        raise SceneError(f"contact.restitution = {e!r} must lie in (0, 1]; fix: e.g. restitution = 0.5")
    if e == 1.0:
        return 0.0
    le = math.log(e)
    return -le / math.sqrt(math.pi ** 2 + le ** 2)


def restitution_from_zeta(zeta: float) -> float:
    """Inverse of zeta_from_restitution (underdamped zeta < 1)."""
    if zeta >= 1.0:
        return 0.0
    return math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta ** 2))


@ti.func
def gamma(mode: ti.template(), coef, m_eff, k):
    """The dashpot coefficient for one contact: coef is zeta, gamma or nu depending on mode."""
    g = 0.0
    if ti.static(mode == RESTITUTION):
        g = 2.0 * coef * ti.sqrt(m_eff * k)
    elif ti.static(mode == CONSTANT):
        g = coef
    elif ti.static(mode == MASS):
        g = coef * m_eff
    return g


def gamma_host(mode: int, coef: float, m_eff: float, k: float) -> float:
    """The same coefficient on the host (stability estimates, reports)."""
    if mode == RESTITUTION:
        return 2.0 * coef * math.sqrt(m_eff * k)
    if mode == CONSTANT:
        return coef
    if mode == MASS:
        return coef * m_eff
    return 0.0
