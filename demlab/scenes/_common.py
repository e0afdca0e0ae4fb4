"""What the ready scenes share: the grain material, the scene-file writer, running with frames.

Units: the mean grain diameter d = 1 (radii uniform in [0.4, 0.6], polydisperse so the packings
do not crystallise), areal density 1 (a grain weighs about m = 0.8), gravity g = 9.81. With
kn = 2e4 a grain under the weight of a 30-grain column overlaps its neighbour by about 1 % of
d, the usual stiffness level of granular-flow DEM (kn / (m g / d) about 2500).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import SceneError
from ..progress import Progress
from ..scene import Contact, Run, Scene, dumps_toml
from ..walls import Wall

RADIUS = (0.4, 0.6)          # radii of the grains: uniform, mean diameter 1
MEAN_AREA = math.pi * (0.25 + 0.1 ** 2 / 3.0)   # E[pi r^2] for r uniform in [0.4, 0.6]
G = 9.81
KN = 2.0e4
RESTITUTION = 0.5
MU = 0.5
DT_FACTOR = 0.2              # of the critical estimate (Gershgorin bound over the contacts present)

TOML_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "toml")


def material(mu: float | None = MU, mu_roll: float = 0.0, kn: float = KN, restitution: float = RESTITUTION) -> Contact:
    """The grains' contact law. mu=None: frictionless (no tangential code compiled).

    kt = 2/7 kn keeps the tangential mode (omega_t^2 = 3 kt / m*) slower than the normal one,
    so friction does not shorten the time step.
    """
    if mu is None:
        if mu_roll:
            raise SceneError("contact.mu_roll needs friction (the rolling spring rides on it); fix: give mu")
        return Contact(kn=kn, restitution=restitution)
    return Contact(kn=kn, restitution=restitution, kt=2.0 / 7.0 * kn, mu=float(mu), mu_roll=float(mu_roll))


def run_settings(duration: float, output_every: int = 500, gravity=(0.0, -G)) -> Run:
    return Run(gravity=tuple(gravity), dt_factor=DT_FACTOR, duration=float(duration), output_every=output_every)


def grains_for(area: float, fraction: float = 0.78) -> int:
    """How many grains of the standard sizes cover `fraction` of `area` (a deposit reaches ~0.78)."""
    return max(1, int(round(fraction * area / MEAN_AREA)))


def positive(value, name: str, fix: str) -> float:
    """value as a float > 0, or a SceneError that names the parameter."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise SceneError(f"{name} = {value!r} is not a number; fix: {fix}") from None
    if not (math.isfinite(v) and v > 0):
        raise SceneError(f"{name} = {value!r} must be a positive number; fix: {fix}")
    return v


def walls_at(walls, t: float) -> list[Wall]:
    """The walls where their prescribed motion puts them at time t (Wall.at)."""
    return [w.at(t) for w in walls]


# --------------------------------------------------------------------------------------------
# Scene files

def toml_path(name: str) -> str:
    return os.path.join(TOML_DIR, f"{name}.toml")


def scene_toml(scene: Scene, header: str = "") -> str:
    """The scene as a scene file: a [packing] table when the grains are a packer's plain result
    (a short, readable file that rebuilds the same grains), explicit [particles] otherwise."""
    d = scene.to_dict()
    if scene.packing is not None:
        d.pop("particles")
        packing = {k: (list(v) if isinstance(v, tuple) else v) for k, v in scene.packing.items()}
        d = {"name": d.pop("name"), "packing": packing, **d}
    text = dumps_toml(d)
    if header:
        text = "".join(f"# {line}\n" if line else "#\n" for line in header.strip().splitlines()) + "\n" + text
    return text


def packed_scene(method: str, packing: dict, **scene_kw) -> Scene:
    """A Scene whose grains are exactly pack(method, **packing): what a [packing] table rebuilds."""
    from ..scene import run_packer
    req = {"method": method, **packing}
    p = run_packer(dict(req))
    return Scene(x=p.x, r=p.r, packing=req, **scene_kw)


# --------------------------------------------------------------------------------------------
# Running with frames

@dataclass
class Recording:
    """Frames of a run, taken every `every` steps: t (F,), x (F, n, 2), v (F, n, 2), omega (F, n)."""

    t: list = field(default_factory=list)
    x: list = field(default_factory=list)
    v: list = field(default_factory=list)
    omega: list = field(default_factory=list)

    def add(self, st: dict) -> None:
        self.t.append(float(st["t"]))
        self.x.append(st["x"])
        self.v.append(st["v"])
        self.omega.append(st["omega"])

    def arrays(self) -> dict:
        return dict(t=np.array(self.t), x=np.array(self.x), v=np.array(self.v), omega=np.array(self.omega))


def run_frames(sim, duration: float, frames: int, observe=None, progress: bool = False,
               label: str = "run", stop=None) -> Recording:
    """Advance `sim` by `duration` in `frames` equal chunks, recording a frame after each (and at
    the start). observe(sim, state) is called at every frame; stop(sim, state) -> True ends early."""
    steps = max(1, int(round(duration / sim.dt)))
    chunk = max(1, steps // max(1, frames))
    rec = Recording()
    st = sim.state()
    rec.add(st)
    if observe is not None:
        observe(sim, st)
    done = 0
    with Progress(steps, label, enabled=None if progress else False) as bar:
        while done < steps:
            k = min(chunk, steps - done)
            sim.run(steps=k, every=k)
            done += k
            bar.update(k)
            st = sim.state()
            rec.add(st)
            if observe is not None:
                observe(sim, st)
            if stop is not None and stop(sim, st):
                break
    return rec
