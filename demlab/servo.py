"""Servo-controlled walls: a wall that moves along its normal to hold a target normal stress.

The controller runs on the host between chunks of `every` steps (as DEM codes do: LAMMPS' fix
wall/gran with a servo, YADE's TriaxialStressController). After each chunk it measures the
wall's normal stress sigma = -F . n / length (F: the force of the grains on the wall, n its
inward normal; sigma > 0 in compression, force per length in 2D) and sets the wall's velocity
along n to

    v_n = gain * (target - sigma),   clipped to |v_n| <= max_speed,

so the wall advances while the sample is under-loaded and retreats while it is over-loaded.
gain is a compliance rate (length / (time x stress)). The loop is stable while one chunk's
correction stays below the stress error: gain * every * dt * k_n / length < 1 (k_n the contact
stiffness; a stiffer sample needs a smaller gain); max_speed keeps the wall's travel per step
far below the grains' overlaps (a tenth of a skin per chunk is a safe start). Every chunk
records t, sigma, the wall's travel along its inward normal, its velocity along it and the strain
(change of the sample's height over the initial height, the height measured from the wall to
`opposite`, a point on the facing side: negative in compression).
"""
from __future__ import annotations

import math
import numpy as np

from . import validate
from .errors import SceneError


COLUMNS = ("t", "stress", "position", "velocity", "strain")


class ServoRecord:
    """One row per chunk: t, stress (force/length), position (travel along the inward normal),
    velocity (along it) and strain; arrays() gives each column as a numpy array."""

    def __init__(self):
        self.columns = {k: [] for k in COLUMNS}

    def add(self, **row) -> None:
        for k in COLUMNS:
            self.columns[k].append(row[k])

    def arrays(self) -> dict:
        return {k: np.array(v) for k, v in self.columns.items()}


class ServoWall:
    """Hold wall `wall` (a line) of simulation `sim` at normal stress `target` (force/length).

    length: the length of wall the grains press on (the sample's width); gain, max_speed,
    every: see the module docstring; opposite: a point on the facing side, for the strain.
    """

    def __init__(self, sim, wall: int, target: float, length: float, gain: float, max_speed: float,
                 every: int = 50, opposite=(0.0, 0.0)):
        walls = sim.scene.walls
        if not (0 <= wall < len(walls)) or walls[wall].kind != "line":
            raise SceneError(f"servo: wall {wall} must be a line wall of the scene (it has {len(walls)} walls)")
        for name, v in (("target", target), ("length", length), ("gain", gain), ("max_speed", max_speed)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise SceneError(f"servo: {name} = {v!r} must be a positive number")
        if not (isinstance(every, int) and every >= 1):
            raise SceneError(f"servo: every = {every!r} must be a whole number of steps >= 1")
        self.sim, self.wall, self.target, self.length = sim, wall, float(target), float(length)
        self.gain, self.max_speed, self.every = float(gain), float(max_speed), every
        self.normal = walls[wall].normal.copy()
        # the sample's initial height: from the wall to the facing side, along the inward normal
        self.start = float((np.asarray(opposite, float) - walls[wall].point) @ self.normal)
        self.origin = walls[wall].point.copy()
        self.record = ServoRecord()

    def stress(self) -> float:
        """The wall's normal stress now: -F . n / length (> 0 in compression)."""
        return -float(self.sim.wall_forces()[self.wall] @ self.normal) / self.length

    def run(self, duration: float) -> ServoRecord:
        """Advance `duration`, correcting the wall's velocity after every chunk; returns the record."""
        sim = self.sim
        if not (isinstance(duration, (int, float)) and not isinstance(duration, bool) and math.isfinite(duration)
                and duration > 0):
            raise SceneError(f"servo run duration = {duration!r}: it must be a positive, finite time; fix: e.g. "
                             f"servo.run(1.0)")
        steps = validate.run_length(sim.scene, sim.dt, duration=float(duration))
        done = 0
        while done < steps:
            k = min(self.every, steps - done)
            sim.run(steps=k, every=k)
            done += k
            sigma = self.stress()
            v_n = max(-self.max_speed, min(self.max_speed, self.gain * (self.target - sigma)))
            sim.set_wall_velocity(self.wall, v_n * self.normal)
            travel = float((sim.walls_now()[self.wall].point - self.origin) @ self.normal)
            self.record.add(t=sim.t, stress=sigma, position=travel, velocity=v_n,
                            strain=-travel / self.start if self.start else math.nan)
        return self.record
