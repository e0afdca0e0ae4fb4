"""What every sub-model of a contact law declares, next to its force.

A sub-model is one piece of the law (normal, damping, tangential, rolling, cohesion). Besides its
@ti.func force it states, so that nothing outside `demlab/contact/` assumes a linear spring:

    kind          which piece it is ("normal", "damping", ...)
    name          the name a scene file gives it (`[contact] normal = "hooke"`)
    params        `Param`s: the numbers it reads, each from the scene's [contact] table; the engine
                  gives each one a slot in its parameter field (`law.slot`)
    history       names of the per-contact numbers it keeps from step to step (the engine
                  allocates one field per name for pairs, one for walls, and hands them over at
                  each rebuild of the neighbour list); odd_history: those that change sign
                  when the pair is read the other way round
    validate      checks of its own keys: a SceneError naming the field, the value and the fix
    stiffness     the effective stiffness (force/length, or moment/radian for rolling) the
                  critical time step is estimated from, at an overlap the scene can reach
    energy        the elastic energy it stores at a contact (host side, numpy)
    lammps        its words in LAMMPS' `pair_style granular`, or a SceneError saying there are none

@ti.func methods receive `prm` (the engine's parameter field) and read their numbers as
`prm[self.slot["kn"]]`: the slot numbers are Python ints fixed when the law is bound, so each
read compiles to one load.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ..errors import SceneError


@dataclass(frozen=True)
class Param:
    """One number a sub-model reads: `name` (its slot), and `value(contact)` (from [contact])."""

    name: str
    value: Callable


class SubModel:
    """Base of every sub-model: empty declarations that a model overrides where it has some."""

    kind = ""
    name = ""
    params: tuple = ()
    history: tuple = ()
    odd_history: tuple = ()     # history names whose sign flips when the pair (i, j) is read as (j, i)
    rolling_reference = None    # the param whose value times R*^2 is the default rolling stiffness
    tangential_without_kt = None    # normal models: the tangential model `mu` alone selects

    def __init__(self):
        self.slot = {}      # param name -> slot in the engine's parameter field (ContactLaw.bind)
        self.hslot = {}     # history name -> index in the law's history vector

    def validate(self, contact) -> None:
        """Raise SceneError for an unusable value of this model's keys (before anything compiles)."""

    def lammps(self, contact, r_eff: float, m_eff: float) -> list:
        raise SceneError(f"contact: the {self.kind} model {self.name!r} has no LAMMPS equivalent; "
                         f"fix: export a scene without it")

    @property
    def cache_key(self):
        """Identity of the compiled code this model contributes (its class and its formula's)."""
        formula = getattr(self, "formula", None)
        return (type(self).__qualname__, id(type(self)),
                None if formula is None or formula is self else (type(formula).__qualname__, id(type(formula))))


def positive(value, field: str, fix: str) -> None:
    """A finite number > 0, else a SceneError naming the field, the value and the fix."""
    import math
    import numbers
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) or value <= 0:
        raise SceneError(f"{field} = {value!r} must be a positive number; fix: {fix}")


def non_negative(value, field: str, fix: str) -> None:
    import math
    import numbers
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) or value < 0:
        raise SceneError(f"{field} = {value!r} must be a number >= 0; fix: {fix}")
