"""A layer of grains on a shaken plate (vibration): the Gamma = 1 take-off threshold.

The floor oscillates vertically, y = A sin(2 pi f t), between two fixed side walls. The plate's
acceleration peaks at A (2 pi f)^2: the reduced acceleration Gamma = A (2 pi f)^2 / g compares it
with gravity. Below Gamma = 1 the plate never pulls away faster than the grains fall, so the
layer rides it; above 1 the plate drops away from the layer once per period (at the phase
asin(1/Gamma)), the layer flies and lands again (the onset of granular Leidenfrost and
convection states at larger Gamma).

What to measure: ``lift_off`` (the gap between the plate and the lowest grain of the layer over
the run); tests/test_scenes.py checks the threshold on a layer, tests/test_boundaries.py on a
single grain against the analytic phase.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import SceneError
from ..scene import Scene
from ..walls import Wall
from ..packing import pack
from ._common import G, RADIUS, grains_for, material, positive, run_settings


def make_vibration(gamma: float = 2.0, frequency: float = 5.0, width: float = 12.0, layers: float = 3.0,
                   n: int | None = None, mu: float = 0.5, seed: int = 1, duration: float = 2.0) -> Scene:
    """A bed `width` wide and about `layers` grains deep on a plate shaken at `frequency` with
    reduced acceleration `gamma` (amplitude A = gamma g / (2 pi f)^2). The grains start at rest
    on the plate (deposit packer), moving up with it at its starting speed 2 pi f A."""
    gamma = positive(gamma, "vibration gamma", "A (2 pi f)^2 / g, e.g. gamma = 2.0")
    frequency = positive(frequency, "vibration frequency", "e.g. frequency = 5.0 (per time unit)")
    width = positive(width, "vibration width", "e.g. width = 12 (grain diameters)")
    layers = positive(layers, "vibration layers", "e.g. layers = 3")
    amplitude = gamma * G / (2.0 * math.pi * frequency) ** 2
    if amplitude > 0.5 * width:
        raise SceneError(f"vibration: the amplitude A = {amplitude:.3g} is larger than half the bed; fix: a higher "
                         f"frequency or a smaller gamma")
    n = grains_for(width * layers) if n is None else int(n)
    packing = dict(n=n, radius=list(RADIUS), box=[0.0, 0.0, width, round(1.6 * layers + 4.0, 6)], seed=int(seed))
    plate = Wall.line((0.0, 0.0), (0.0, 1.0), oscillation={"amplitude": [0.0, amplitude], "frequency": frequency})
    walls = [plate, Wall.line((0.0, 0.0), (1.0, 0.0)), Wall.line((width, 0.0), (-1.0, 0.0))]
    p = pack("deposit", **packing)
    # moving with the plate at t = 0 (explicit grains: a [packing] table has no velocities)
    v = np.column_stack([np.zeros(p.n), np.full(p.n, 2.0 * math.pi * frequency * amplitude)])
    return Scene(x=p.x, r=p.r, v=v, contact=material(mu), walls=walls, run=run_settings(duration), name="vibration")


def plate_of(scene: Scene) -> Wall:
    """The shaken floor (the first oscillating wall)."""
    for w in scene.walls:
        if w.oscillating:
            return w
    raise SceneError("this scene has no oscillating wall; fix: build it with make_vibration")


def gamma_of(scene: Scene) -> float:
    """A (2 pi f)^2 / g of the scene's plate."""
    plate = plate_of(scene)
    return float(np.hypot(*plate.amplitude)) * (2.0 * math.pi * plate.frequency) ** 2 / float(np.hypot(*scene.run.gravity))


def lift_off(sim, duration: float, samples_per_period: int = 40) -> np.ndarray:
    """Run `sim` for `duration`, sampling the gap (length) between the plate and the bottom of the
    lowest grain `samples_per_period` times a period; returns the gaps (> 0: the layer flies)."""
    scene = sim.scene
    plate = plate_of(scene)
    chunk = max(1, int(round(1.0 / (plate.frequency * samples_per_period * sim.dt))))
    gaps = []
    end = sim.t + duration
    while sim.t < end:
        sim.run(steps=chunk, every=chunk)
        x = sim.state()["x"]
        y_plate = plate.at(sim.t).point[1]
        gaps.append(float(np.min(x[:, 1] - scene.r) - y_plate))
    return np.array(gaps)
