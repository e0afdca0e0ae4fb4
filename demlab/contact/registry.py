"""Contact sub-models by kind and name: what a scene file's [contact] names resolve to.

A new model is a class (see model.py for what it declares) plus one line here, e.g.

    register(MyNormalLaw)          # then [contact] normal = "my_name" picks it
"""
from __future__ import annotations

from ..errors import SceneError
from .cohesion import DMTCohesion
from .normal import HertzSpringDashpot, LinearSpringDashpot
from .rolling import RollingSpring
from .tangential import CoulombSpring, MindlinSpring

MODELS: dict = {"normal": {}, "tangential": {}, "rolling": {}, "cohesion": {}}


def register(cls, name: str | None = None):
    """Make a sub-model class known under `name` (default: its `name`) for its `kind`; returns it,
    so it can be used as a class decorator."""
    if cls.kind not in MODELS:
        raise SceneError(f"register({cls.__name__}): kind {cls.kind!r} is not one of {sorted(MODELS)}")
    MODELS[cls.kind][name or cls.name] = cls
    return cls


def lookup(kind: str, name: str):
    """The class registered as `name` for `kind`, or a SceneError listing the known names."""
    known = MODELS.get(kind, {})
    if name not in known:
        raise SceneError(f"contact.{kind} = {name!r} is not a known {kind} model; fix: one of "
                         f"{', '.join(repr(k) for k in sorted(known))}")
    return known[name]


register(LinearSpringDashpot)
register(HertzSpringDashpot)
register(CoulombSpring)
register(MindlinSpring)
register(RollingSpring)
register(DMTCohesion)
