"""Placement on a fixed grid (mise en place sur grille fixe).

Grains sit on the sites of a square or hexagonal lattice whose pitch is the largest diameter,
so no two grains can overlap whatever their sizes. Fast and simple; the fraction is low for
polydisperse grains (every grain gets a site sized for the biggest), so compaction costs a lot.
Equal disks on a hexagonal lattice touch and reach pi / (2 sqrt 3) = 0.9069 in the interior.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import SceneError
from .core import Request

LATTICES = ("square", "hex")


def lattice_sites(container, pitch: float, lattice: str, margin: float) -> np.ndarray:
    """Lattice sites (k, 2) inside ``container`` with ``margin`` to every edge, bottom row first.

    The lattice is anchored at the lower-left corner of the container's bounds shifted by the
    margin, so in a box the first row and column touch the walls.
    """
    x0, y0, x1, y1 = container.bounds
    if lattice == "square":
        dy, shift = pitch, 0.0
    else:
        dy, shift = pitch * math.sqrt(3.0) / 2.0, pitch / 2.0
    ys = y0 + margin + dy * np.arange(int(math.floor((y1 - y0 - 2 * margin) / dy + 1e-9)) + 1)
    nx = int(math.floor((x1 - x0 - 2 * margin) / pitch + 1e-9)) + 1
    rows = []
    for k, y in enumerate(ys):
        xs = x0 + margin + (shift if k % 2 else 0.0) + pitch * np.arange(nx)
        rows.append(np.column_stack([xs, np.full(nx, y)]))
    if not rows:
        return np.zeros((0, 2))
    sites = np.vstack(rows)
    return sites[container.inside(sites, margin)]


def pack_grid(req: Request, lattice: str = "square"):
    """Grains on lattice sites, filled from the bottom row up.

    n given (or through fraction): the first n sites; n omitted: every site. Radii are drawn
    from the distribution and dealt to the sites in random order.
    """
    if lattice not in LATTICES:
        raise SceneError(f"packing.lattice: {lattice!r} is not one of {LATTICES}; fix: lattice = \"square\" or \"hex\"")
    rmax = req.dist.rmax
    reach = math.pi / 4 if lattice == "square" else math.pi / (2 * math.sqrt(3))
    req.check_reach(f"grid ({lattice})", reach * req.dist.mean_area / (math.pi * rmax ** 2), "the lattice fraction for these sizes")
    sites = lattice_sites(req.container, 2.0 * rmax, lattice, rmax)
    n = req.target_n()
    if n is None:
        n = len(sites)
    if n > len(sites):
        raise SceneError(
            f"packing.n: the {lattice} lattice of pitch {2 * rmax:g} (the largest diameter) has only "
            f"{len(sites)} sites in the container, {n} asked; fix: enlarge the box, reduce n, or use a denser method")
    if n == 0:
        raise SceneError("packing.box: not a single lattice site fits; fix: enlarge the box or use smaller grains")
    r = req.dist.sample(n, req.rng)
    return sites[:n].copy(), r, {"lattice": lattice, "pitch": 2.0 * rmax, "sites": len(sites)}
