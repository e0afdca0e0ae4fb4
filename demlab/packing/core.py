"""What every packer shares: the request it receives and the Packing it returns."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import SceneError
from .container import ConvexPolygon
from .distributions import Distribution

def dense_methods_but(method: str) -> str:
    """The methods that reach a dense state (then DEM compaction), without the one that failed."""
    others = [m for m in ("deposit", "front", "voronoi") if m != method]
    return f"{', '.join(others[:-1])} or {others[-1]} (then DEM compaction)"


@dataclass
class Request:
    """A validated packing request.

    container: where grains go; dist: the size distribution asked for; n: number of grains
    or None; fraction: target packing fraction (grain area / container area) or None;
    saturate: fill until nothing fits; rng: the only source of randomness (seeded).
    """

    container: ConvexPolygon
    dist: Distribution
    n: int | None
    fraction: float | None
    saturate: bool
    rng: np.random.Generator

    def n_for_fraction(self, fraction: float) -> int:
        """Number of grains whose expected total area is ``fraction`` of the container's."""
        return max(1, int(round(fraction * self.container.area / self.dist.mean_area)))

    def target_n(self) -> int | None:
        """n asked for directly or through a fraction; None when the packer should fill."""
        if self.n is not None:
            return self.n
        if self.fraction is not None:
            return self.n_for_fraction(self.fraction)
        return None

    def check_reach(self, method: str, reach: float, what: str):
        """SceneError when the grains asked for exceed what ``method`` can reach (``reach``)."""
        n = self.target_n()
        if n is None:
            return
        phi = self.fraction if self.fraction is not None else n * self.dist.mean_area / self.container.area
        if phi > reach:
            field_ = "fraction" if self.fraction is not None else "n"
            raise SceneError(
                f"packing.{field_}: {method} cannot reach a packing fraction of {phi:.3f} "
                f"({what}, about {reach:.3f} at most); fix: ask for less, or use {dense_methods_but(method.split()[0])}")


@dataclass
class Packing:
    """A packer's result.

    x: (n, 2) float64 centres; r: (n,) float64 radii (length units of the scene);
    container: the ConvexPolygon they sit in; info: method, fraction reached, time, the size
    distribution asked for and the one achieved, and method-specific numbers.
    """

    x: np.ndarray
    r: np.ndarray
    container: ConvexPolygon
    info: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.r)

    @property
    def fraction(self) -> float:
        """Packing fraction: total grain area over container area."""
        return float(math.pi * np.sum(self.r ** 2) / self.container.area)
