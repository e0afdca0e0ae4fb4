"""Damping models: how the dashpot coefficient gamma (force per velocity) of a contact is set.

- "restitution": gamma_n = 2 zeta sqrt(m* k) with zeta from e, so every contact has the same e
  whatever the masses; k is the normal model's tangent stiffness (k_n for the linear spring), and
  zeta(e) the normal model's own relation (zeta = -ln e / sqrt(pi^2 + ln^2 e) for the linear law).
- "constant": gamma given directly (force per velocity), the same for every contact.
- "mass": gamma = nu m* with nu in 1/time (LAMMPS gran/hooke's convention, used by the benchmark).
- "none": an elastic contact.
m* is the reduced mass m_i m_j / (m_i + m_j), or m_i against a wall. The normal dashpot reads
restitution, gamma_n or gamma_n_mass; the tangential one gamma_t or gamma_t_mass.
"""

import enum
import math

import taichi as ti

from ..errors import SceneError
from .model import Param, SubModel, non_negative


class DampingMode(enum.IntEnum):
    """Codes baked into the kernels with ti.static."""
    NONE = 0
    RESTITUTION = 1
    CONSTANT = 2
    MASS = 3


NONE, RESTITUTION, CONSTANT, MASS = DampingMode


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


def gamma_host(mode: int, coef, m_eff, k):
    """The same coefficient on the host (stability estimates, reports); numpy arrays work."""
    if mode == RESTITUTION:
        return 2.0 * coef * (m_eff * k) ** 0.5
    if mode == CONSTANT:
        return coef + 0.0 * m_eff
    if mode == MASS:
        return coef * m_eff
    return 0.0 * m_eff


class Dashpot(SubModel):
    """A dashpot of one mode on one motion ("normal" reads restitution / gamma_n / gamma_n_mass,
    "tangential" gamma_t / gamma_t_mass). `coefficient` is zeta, gamma or nu by mode."""

    kind = "damping"
    KEYS = {("normal", CONSTANT): "gamma_n", ("normal", MASS): "gamma_n_mass", ("normal", RESTITUTION): "restitution",
            ("tangential", CONSTANT): "gamma_t", ("tangential", MASS): "gamma_t_mass"}

    def __init__(self, mode: DampingMode, motion: str = "normal", zeta_of=zeta_from_restitution):
        super().__init__()
        self.mode, self.motion = DampingMode(mode), motion
        self.name = self.mode.name.lower()
        self.key = self.KEYS.get((motion, self.mode))
        self.zeta_of = zeta_of      # the normal model's zeta(e) (restitution mode)
        slot_name = f"gamma_{motion}"
        self.params = (Param(slot_name, self.coefficient),) if self.mode != NONE else ()
        self.slot_name = slot_name

    def coefficient(self, contact) -> float:
        if self.mode == NONE:
            return 0.0
        value = getattr(contact, self.key)
        return self.zeta_of(value) if self.mode == RESTITUTION else float(value)

    def validate(self, contact) -> None:
        if self.mode == RESTITUTION:
            value = contact.restitution
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (0.0 < value <= 1.0):
                raise SceneError(f"contact.restitution = {value!r} must lie in (0, 1]; fix: e.g. restitution = 0.5")
        elif self.mode != NONE:
            non_negative(getattr(contact, self.key), f"contact.{self.key}", "a dashpot coefficient, e.g. 0, or omit it")

    @ti.func
    def gamma(self, prm: ti.template(), m_eff, k):
        """gamma (force per velocity) of one contact of reduced mass m_eff and tangent stiffness k."""
        g = 0.0
        if ti.static(self.mode != NONE):
            g = gamma(self.mode, prm[ti.static(self.slot[self.slot_name])], m_eff, k)
        return g

    def gamma_host(self, contact, m_eff, k):
        return gamma_host(self.mode, self.coefficient(contact), m_eff, k)

    @property
    def cache_key(self):
        return ("Dashpot", int(self.mode), self.motion)


def normal_dashpot(contact, zeta_of=zeta_from_restitution) -> Dashpot:
    """The normal dashpot a scene's [contact] asks for (restitution, gamma_n, gamma_n_mass or none)."""
    given = [k for k in ("restitution", "gamma_n", "gamma_n_mass") if getattr(contact, k) is not None]
    if len(given) > 1:
        raise SceneError(f"contact: {' and '.join(given)} all set the normal damping; fix: keep one of them")
    mode = {"restitution": RESTITUTION, "gamma_n": CONSTANT, "gamma_n_mass": MASS}[given[0]] if given else NONE
    return Dashpot(mode, "normal", zeta_of)


def tangential_dashpot(contact) -> Dashpot:
    if contact.gamma_t is not None and contact.gamma_t_mass is not None:
        raise SceneError("contact: gamma_t and gamma_t_mass both set the tangential damping; fix: keep one")
    mode = CONSTANT if contact.gamma_t is not None else MASS if contact.gamma_t_mass is not None else NONE
    return Dashpot(mode, "tangential")
