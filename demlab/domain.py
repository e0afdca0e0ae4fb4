"""The domain: periodic directions (a periodic cell) for the grains.

``[domain] periodic_x = [x0, x1]`` makes x periodic with period L_x = x1 - x0: a grain that
leaves through x1 comes back through x0, and two grains interact through the boundary, by the
minimum image (the nearest of the partner's copies shifted by whole periods). Positions are kept
wrapped into [x0, x1) (so every output is wrapped). ``periodic_y`` likewise. The minimum image is
the only image a contact can need while the largest contact reach, 2 r_max + skin, stays under
half the period: a larger grain is refused.

This module is plain numpy (the kernels' twins are in engine.py): the host-side checks,
contacts, stresses and tests use it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import SceneError

KEYS = ("periodic_x", "periodic_y", "shear_rate")


@dataclass
class Domain:
    """periodic_x, periodic_y: (low, high) of a periodic direction, or None (length units).
    shear_rate: Lees-Edwards shear (1/time); not in this version (refused)."""

    periodic_x: tuple | None = None
    periodic_y: tuple | None = None
    shear_rate: float | None = None

    def __post_init__(self):
        for name in ("periodic_x", "periodic_y"):
            setattr(self, name, _interval(getattr(self, name), f"domain.{name}"))
        if self.shear_rate is not None:
            raise SceneError(f"domain.shear_rate = {self.shear_rate!r}: Lees-Edwards shear is not in this version of "
                             f"demlab; fix: drop shear_rate (shear a periodic cell with moving walls instead)")

    @property
    def periodic(self) -> tuple[bool, bool]:
        return self.periodic_x is not None, self.periodic_y is not None

    @property
    def any(self) -> bool:
        return any(self.periodic)

    def low(self) -> np.ndarray:
        """(2,) lower corner of the periodic directions (0 where not periodic)."""
        return np.array([self.periodic_x[0] if self.periodic_x else 0.0, self.periodic_y[0] if self.periodic_y else 0.0])

    def period(self) -> np.ndarray:
        """(2,) periods (0 where not periodic)."""
        return np.array([self.periodic_x[1] - self.periodic_x[0] if self.periodic_x else 0.0,
                         self.periodic_y[1] - self.periodic_y[0] if self.periodic_y else 0.0])

    def wrap(self, x) -> np.ndarray:
        """Positions (n, 2) moved by whole periods into [low, low + L) along the periodic directions."""
        x = np.array(x, dtype=float, copy=True)
        lo, L = self.low(), self.period()
        for k in range(2):
            if L[k] > 0:
                x[:, k] = lo[k] + np.mod(x[:, k] - lo[k], L[k])
        return x

    def separation(self, d) -> np.ndarray:
        """Minimum-image separation vectors (m, 2) of raw differences d = x_j - x_i (m, 2)."""
        d = np.array(d, dtype=float, copy=True)
        L = self.period()
        for k in range(2):
            if L[k] > 0:
                d[:, k] -= L[k] * np.round(d[:, k] / L[k])
        return d

    def check_reach(self, reach: float) -> None:
        """SceneError when a contact's reach (2 r_max + skin, length) is not under half a period."""
        for name, L in zip(("periodic_x", "periodic_y"), self.period()):
            if L > 0 and reach >= 0.5 * L:
                raise SceneError(
                    f"domain.{name}: the period {L:g} is too short for the largest grains (a contact reaches "
                    f"2 r_max + skin = {reach:g}, which must stay under half the period, {0.5 * L:g}); fix: a period "
                    f"longer than {2 * reach:g}, or smaller grains")

    def to_dict(self) -> dict:
        return {k: list(getattr(self, k)) for k in ("periodic_x", "periodic_y") if getattr(self, k) is not None}

    @staticmethod
    def from_dict(d: dict) -> "Domain":
        if not isinstance(d, dict):
            raise SceneError("[domain] must be a table, e.g. periodic_x = [0.0, 20.0]")
        unknown = set(d) - set(KEYS)
        if unknown:
            raise SceneError(f"unknown key domain.{sorted(unknown)[0]}; allowed keys: {', '.join(KEYS)}")
        return Domain(**d)


def _interval(value, field: str):
    if value is None:
        return None
    fix = "fix: e.g. periodic_x = [0.0, 20.0] (low, high)"
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise SceneError(f"{field} = {value!r} must be two numbers [low, high]; {fix}") from None
    if isinstance(value, (str, bytes)) or not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        raise SceneError(f"{field} = {value!r} must be two finite numbers with low < high; {fix}")
    return (lo, hi)
