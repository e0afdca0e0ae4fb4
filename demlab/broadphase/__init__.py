"""Broad phases: which pairs of grains may touch before the next rebuild.

All of them answer the same question, "which pairs (i, j) have |x_i - x_j| < r_i + r_j + skin?",
and fill the same Verlet list (neighbors.py). Two run inside the kernels (brute, grid); two are
built on the host from numpy arrays and uploaded at each rebuild (sap, delaunay).

- brute:     every pair, O(n^2): the reference, usable up to a few thousand grains.
- grid:      cell lists (cell = largest diameter + skin), hashed so the domain is unbounded.
- sap:       sweep-and-prune on the x intervals, then a y-interval and distance test.
- delaunay:  the edges of the Delaunay triangulation of the centres (the lecture's fourth method).
             It misses pairs in polydisperse packings, by construction: `delaunay_misses` counts them.
"""
from .brute import Brute
from .grid import Grid
from .host import SweepAndPrune, Delaunay, pairs_brute_numpy

BROADPHASES = {"brute": Brute, "grid": Grid, "sap": SweepAndPrune, "delaunay": Delaunay}


def get(name):
    from ..errors import SceneError
    if not isinstance(name, str):
        return name
    if name not in BROADPHASES:
        raise SceneError(f"run.broadphase = {name!r} is unknown; fix: use one of {sorted(BROADPHASES)}")
    return BROADPHASES[name]()


__all__ = ["Brute", "Grid", "SweepAndPrune", "Delaunay", "BROADPHASES", "get", "pairs_brute_numpy"]
