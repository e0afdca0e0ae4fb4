"""Contact laws, composed from sub-models as in LAMMPS' granular model.

A `ContactLaw` holds a normal model, a damping mode, and optionally a tangential and a rolling
model. A sub-model left as None is not compiled into the kernels. `MODELS` maps names to classes so a
scene (or a student's exercise) can name or replace any piece.

>>> law = ContactLaw.from_names(normal="hooke", tangential="linear_history")
>>> law.physics()
['normal', 'tangential']
"""
from dataclasses import dataclass
from typing import Any

from .damping import CONSTANT, MASS, NONE, RESTITUTION, zeta_from_restitution, restitution_from_zeta
from .normal import LinearSpringDashpot
from .rolling import RollingSpring
from .tangential import CoulombSpring

MODELS = {
    "normal": {"hooke": LinearSpringDashpot},
    "tangential": {"linear_history": CoulombSpring},
    "rolling": {"sds": RollingSpring},
}


@dataclass
class ContactLaw:
    """The pieces of the contact law the kernels are compiled with (objects with @ti.func methods)."""

    normal: Any
    tangential: Any = None
    rolling: Any = None

    @classmethod
    def from_names(cls, normal="hooke", tangential=None, rolling=None):
        pick = lambda kind, name: None if name is None else MODELS[kind][name]()
        return cls(pick("normal", normal), pick("tangential", tangential), pick("rolling", rolling))

    def physics(self):
        out = ["normal"]
        if self.tangential is not None:
            out.append("tangential")
        if self.rolling is not None:
            out.append("rolling")
        return out

    def key(self):
        """Identity of the compiled code: two laws with the same key share kernels."""
        return tuple(type(p).__qualname__ + ":" + str(id(type(p))) if p is not None else None
                     for p in (self.normal, self.tangential, self.rolling)) + \
            tuple(getattr(p, "cache_key", None) for p in (self.normal, self.tangential, self.rolling))


__all__ = ["ContactLaw", "MODELS", "LinearSpringDashpot", "CoulombSpring", "RollingSpring",
           "NONE", "RESTITUTION", "CONSTANT", "MASS", "zeta_from_restitution", "restitution_from_zeta"]
