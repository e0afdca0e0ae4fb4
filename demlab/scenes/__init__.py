"""Ready scenes: each a Python factory make_<name>(**params) -> Scene and the same scene, with the
factory's defaults, as a scene file demlab/scenes/toml/<name>.toml (`demlab run` runs it).

    from demlab.scenes import make, load
    scene = make("silo", orifice=5.0)        # the factory, with parameters
    same = load("silo")                      # the scene file: the factory's defaults

Scenes: hourglass, silo (discharge, Beverloo, clogging), avalanche_smooth / avalanche_rough,
heap (angle of repose), compressed_box (force chains), conveyor (a moving wall), drum (a
turning circular drum that segregates a mixture), vibration (a layer on a shaken plate). Each module documents what to measure in it.
The modules import Taichi only when a run starts: building a scene is plain numpy.
"""
from __future__ import annotations

import functools
import importlib

from ..errors import SceneError

# name -> (module, factory, fixed keyword arguments)
_REGISTRY = {
    "hourglass": ("hourglass", "make_hourglass", {}),
    "silo": ("silo", "make_silo", {}),
    "avalanche_smooth": ("avalanche", "make_avalanche", {"rough": False}),
    "avalanche_rough": ("avalanche", "make_avalanche", {"rough": True}),
    "heap": ("heap", "make_heap", {}),
    "compressed_box": ("compression", "make_compressed_box", {}),
    "conveyor": ("conveyor", "make_conveyor", {}),
    "drum": ("drum", "make_drum", {}),
    "vibration": ("vibration", "make_vibration", {}),
}
SCENES = tuple(_REGISTRY)


def factory(name: str):
    """The factory of scene `name` (with the fixed arguments of variants such as avalanche_rough)."""
    if name not in _REGISTRY:
        raise SceneError(f"scene {name!r} is unknown; fix: use one of {', '.join(SCENES)}")
    mod, func, fixed = _REGISTRY[name]
    f = getattr(importlib.import_module(f".{mod}", __name__), func)
    return functools.partial(f, **fixed) if fixed else f


def make(name: str, **params):
    """Scene `name` built by its factory with `params` (see each make_<name> for them)."""
    return factory(name)(**params)


def toml_path(name: str) -> str:
    from ._common import toml_path as path
    factory(name)   # an unknown name fails here, with the list of names
    return path(name)


def load(name: str):
    """Scene `name` from its scene file (the factory's defaults)."""
    from ..scene import Scene
    return Scene.from_toml(toml_path(name))


def write_toml(name: str, path: str | None = None) -> str:
    """Write scene `name` (the factory's defaults) as a scene file; returns the path.

    The files under demlab/scenes/toml/ are written by this function (python -m
    demlab.scenes.write); tests check each still loads to its factory's scene.
    """
    from ..io import atomic_write_text
    from ._common import scene_toml
    f = factory(name)
    mod = importlib.import_module(f.func.__module__ if isinstance(f, functools.partial) else f.__module__)
    doc = (mod.__doc__ or "").strip().splitlines()[0]
    header = (f"{name}: {doc}\nWritten by demlab.scenes.write_toml({name!r}) from the factory's defaults;"
              f"\nrun it with: demlab run {name}.toml --out OUT --png")
    return atomic_write_text(path or toml_path(name), scene_toml(make(name), header))


__all__ = ["SCENES", "factory", "make", "load", "toml_path", "write_toml"]
