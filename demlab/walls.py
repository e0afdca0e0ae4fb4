"""Walls: infinite lines and segments, fixed or moving (plain data; the contact law is shared with grains).

A line is given by a point on it and its inward unit normal; grains live on the side the normal
points to. A segment is given by its end points a and b and is two-sided (a grain touches it from
either side, and its end caps act as points).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import SceneError


@dataclass
class Wall:
    """One wall. kind = "line" (point, normal) or "segment" (a, b); velocity in length/time."""

    kind: str
    point: np.ndarray | None = None
    normal: np.ndarray | None = None
    a: np.ndarray | None = None
    b: np.ndarray | None = None
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(2))

    @staticmethod
    def line(point, normal, velocity=(0.0, 0.0)) -> "Wall":
        n = np.asarray(normal, dtype=float)
        norm = float(np.hypot(*n)) if n.shape == (2,) else 0.0
        if not np.isfinite(norm) or norm == 0.0:
            raise SceneError(f"walls: normal {normal!r} must be a non-zero 2-vector; fix: give e.g. normal = [0.0, 1.0]")
        return Wall("line", point=_vec2(point, "point"), normal=n / norm, velocity=_vec2(velocity, "velocity"))

    @staticmethod
    def segment(a, b, velocity=(0.0, 0.0)) -> "Wall":
        a, b = _vec2(a, "a"), _vec2(b, "b")
        # relative to the coordinates: a 0.5-long segment at x = 1e5 is a segment; ends closer than
        # ~1e4 roundings of their coordinates are not (the unit vector along it would be noise)
        scale = max(float(np.abs(a).max()), float(np.abs(b).max()))
        if float(np.hypot(*(b - a))) <= 1e4 * np.finfo(float).eps * scale or np.array_equal(a, b):
            raise SceneError(f"walls: segment end points a={a.tolist()} and b={b.tolist()} coincide; fix: give two distinct points")
        return Wall("segment", a=a, b=b, velocity=_vec2(velocity, "velocity"))

    def as_row(self) -> np.ndarray:
        """The wall packed as 7 floats for the kernels: kind, p/a (2), n/b (2), velocity (2)."""
        if self.kind == "line":
            return np.array([0.0, *self.point, *self.normal, *self.velocity])
        return np.array([1.0, *self.a, *self.b, *self.velocity])

    def to_dict(self) -> dict:
        d = {"point": self.point.tolist(), "normal": self.normal.tolist()} if self.kind == "line" else \
            {"a": self.a.tolist(), "b": self.b.tolist()}
        if np.any(self.velocity != 0.0):
            d["velocity"] = self.velocity.tolist()
        return d


def _vec2(v, name: str) -> np.ndarray:
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise SceneError(f"walls: {name} = {v!r} must be two finite numbers, e.g. [0.0, 1.0]") from None
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise SceneError(f"walls: {name} = {v!r} must be two finite numbers, e.g. [0.0, 1.0]")
    return a


# ---------------------------------------------------------------------- geometry (numpy and kernel twins)
LINE, SEGMENT = 0, 1      # Wall.as_row()[0]


def wall_gap(x, r, wall):
    """delta_n (n,) of grains (x (n, 2), r (n,)) against `wall`, and the unit vectors (n, 2) from
    each grain's centre towards its closest point on the wall. The kernels' twin is
    `demlab.contact.geometry.wall_gap` (kept apart so that reading a scene does not import Taichi)."""
    x = np.atleast_2d(np.asarray(x, float))
    if wall.kind == "line":
        return (x - wall.point) @ wall.normal - r, np.broadcast_to(-wall.normal, x.shape).copy()
    ab = wall.b - wall.a
    u = np.clip(((x - wall.a) @ ab) / (ab @ ab), 0.0, 1.0)
    d = wall.a + u[:, None] * ab - x
    dist = np.linalg.norm(d, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        n = np.where(dist[:, None] > 0, d / dist[:, None], 0.0)
    return dist - r, n


def wall_gaps(x, r, walls) -> np.ndarray:
    """(n, w) signed gaps delta_n between grains (x, r) and each wall (< 0: in contact)."""
    out = np.zeros((len(r), len(walls)))
    for k, w in enumerate(walls):
        out[:, k] = wall_gap(x, r, w)[0]
    return out
