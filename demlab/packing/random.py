"""Random placement (mise en place aléatoire): random sequential addition (RSA).

Each grain is tried at uniform random positions and kept at the first one where it overlaps no
grain already in place. As the lecture says, the cost explodes near the end (more and more
tests, less and less free space), so three accelerations are used, none of which changes the
statistics of sequential addition:

1. a cell grid: a trial position is tested only against grains in the 3 x 3 cells around it;
2. trials are drawn in batches and tested in numpy; accepted trials are then resolved against
   one another in their drawing order, which is exactly what one-at-a-time addition would do;
3. once few trials succeed, trials are drawn only from *free voxels*: small squares not
   entirely covered by the exclusion disk (radius r_j + r_next) of one grain. Covered voxels
   can never accept a grain, so dropping them only skips trials that would fail. Voxels are
   halved when trials fail often; saturation is reached when no voxel is left (no grain fits).

Grains are placed in decreasing size (bigger grains first, they are the hardest to fit).
Equal disks saturate at a packing fraction of 0.547 in 2D; nothing above that can be asked of
this method (ask deposit, front or voronoi, then compaction).
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import SceneError
from ._grid import CellGrid
from .core import Request, dense_methods_but

RSA_EQUAL = 0.547   # saturation of equal disks in 2D (Hinrichsen, Feder & Jossang 1986)
RSA_POLY = 0.60     # polydisperse RSA saturates a little higher; a generous bound
OVERLAP_TOL = 1e-12  # relative; contact (d = r_i + r_j) is allowed


def pack_random(req: Request, max_level: int = 16):
    """Random sequential addition with overlap rejection; see the module docstring.

    ``n`` or ``fraction`` sets how many grains; ``saturate=True`` fills until no grain of the
    distribution's smallest size fits (radii then drawn one by one, not in decreasing order).
    ``max_level``: how many times free voxels may be halved before the search stops.
    """
    dist, cont = req.dist, req.container
    poly = dist.rmax > dist.rmin * (1 + 1e-12)
    if req.saturate:
        todo = None
    else:
        want = req.target_n()
        if want is None:
            raise SceneError("packing.n: random placement needs n, a fraction, or saturate = true; fix: give one of them")
        req.check_reach("random sequential addition", RSA_POLY if poly else RSA_EQUAL, "its saturation limit")
        todo = np.sort(dist.sample(want, req.rng))[::-1]  # decreasing size
    state = _Placed(cont, dist.rmax)
    stats = {"trials": 0, "rounds": 0, "voxel_level": None}

    _plain_rounds(req, state, todo, stats)
    todo = state.todo if todo is not None else None
    if todo is None or len(todo):
        _voxel_rounds(req, state, todo, stats, max_level)
    x, r = state.arrays()
    if not req.saturate and len(state.todo):
        phi = math.pi * float(np.sum(r ** 2)) / cont.area
        raise SceneError(
            f"packing.n: random sequential addition fitted only {len(r)} of {len(r) + len(state.todo)} grains "
            f"(fraction {phi:.3f}) before no free space was left; fix: ask for fewer grains, or use {dense_methods_but('random')}")
    stats["saturated"] = bool(req.saturate)
    return x, r, stats


class _Placed:
    """Grains in place, kept as growing lists of arrays; ``todo`` holds radii still to place."""

    def __init__(self, container, rmax):
        self.container = container
        self.h = 2.0 * rmax  # the largest contact distance
        self.xs, self.rs = [], []
        self.todo = np.zeros(0)
        self._cache = None

    def arrays(self):
        if self._cache is None:
            x = np.vstack(self.xs) if self.xs else np.zeros((0, 2))
            r = np.concatenate(self.rs) if self.rs else np.zeros(0)
            self._cache = (x, r)
        return self._cache

    def add(self, x, r):
        self.xs.append(x)
        self.rs.append(r)
        self._cache = None

    def grid(self):
        x, _ = self.arrays()
        return CellGrid(x, self.h, self.container.bounds)


def _candidate_radii(req, todo, m):
    """Radii for m trials and the todo slot each trial stands for (-1 when saturating)."""
    if todo is None:
        return req.dist.sample(m, req.rng), np.full(m, -1)
    slots = np.arange(m) % len(todo)  # the largest remaining grains first
    return todo[slots], slots


def _try(req, state, pts, todo):
    """Test trial points (m, 2) and keep the winners, in drawing order; returns accepted count."""
    cr, slots = _candidate_radii(req, todo, len(pts))
    ok = req.container.inside(pts, cr)
    pts, cr, slots = pts[ok], cr[ok], slots[ok]
    x, r = state.arrays()
    if len(r) and len(pts):
        qi, j = state.grid().pairs_near(pts)
        d2 = np.sum((pts[qi] - x[j]) ** 2, axis=1)
        hit = d2 < ((cr[qi] + r[j]) * (1 - OVERLAP_TOL)) ** 2
        free = np.ones(len(pts), bool)
        free[qi[hit]] = False
        pts, cr, slots = pts[free], cr[free], slots[free]
    keep = _resolve_in_order(pts, cr, slots, state.h, req.container.bounds)
    if len(keep):
        state.add(pts[keep], cr[keep])
        if todo is not None:
            used = np.zeros(len(todo), bool)
            used[slots[keep]] = True
            state.todo = todo[~used]
    return len(keep)


def _resolve_in_order(pts, cr, slots, h, bounds):
    """Indices of trials kept when they are added one by one in order (each once per slot)."""
    m = len(pts)
    if m == 0:
        return np.zeros(0, np.int64)
    g = CellGrid(pts, h, bounds)
    a, b = g.pairs_near(pts)
    d2 = np.sum((pts[a] - pts[b]) ** 2, axis=1)
    clash = (a > b) & (d2 < ((cr[a] + cr[b]) * (1 - OVERLAP_TOL)) ** 2)  # b was drawn before a
    a, b = a[clash], b[clash]
    order = np.argsort(a, kind="stable")
    a, b = a[order], b[order]
    starts = np.searchsorted(a, np.arange(m + 1))
    kept = np.zeros(m, bool)
    slot_used = set()
    for i in range(m):
        s = int(slots[i])
        if s >= 0 and s in slot_used:
            continue
        earlier = b[starts[i]:starts[i + 1]]
        if len(earlier) and kept[earlier].any():
            continue
        kept[i] = True
        if s >= 0:
            slot_used.add(s)
    return np.nonzero(kept)[0]


def _plain_rounds(req, state, todo, stats):
    """Uniform trials over the container until few succeed (or every grain is placed)."""
    cont, dist = req.container, req.dist
    x0, y0, x1, y1 = cont.bounds
    capacity = int(RSA_POLY * cont.area / dist.mean_area) + 1
    state.todo = todo if todo is not None else np.zeros(0)
    while True:
        remaining = len(state.todo) if todo is not None else capacity
        if todo is not None and remaining == 0:
            return
        m = int(min(max(1000, remaining, capacity // 4), 4 * capacity + 1000))
        pts = req.rng.uniform((x0, y0), (x1, y1), size=(m, 2))
        got = _try(req, state, pts, state.todo if todo is not None else None)
        stats["trials"] += m
        stats["rounds"] += 1
        if got < 0.02 * m:
            return


def _voxel_rounds(req, state, todo, stats, max_level):
    """Trials drawn only in free voxels, halving them as they fill; ends when none is left."""
    cont, dist = req.container, req.dist
    s = dist.rmin  # a square of side r fits in the exclusion disk (radius >= 2 rmin) of one grain
    vox = _initial_voxels(cont, s)
    vox = _prune(vox, s, state, req, todo)
    level = 0
    while len(vox):
        if todo is not None and len(state.todo) == 0:
            break
        m = int(min(max(len(vox), 256), 400_000))
        pick = vox[req.rng.integers(0, len(vox), m)]
        pts = pick + req.rng.uniform(0.0, s, size=(m, 2))
        n_before = len(state.arrays()[1])
        got = _try(req, state, pts, state.todo if todo is not None else None)
        stats["trials"] += m
        stats["rounds"] += 1
        if got:
            vox = _prune(vox, s, state, req, state.todo if todo is not None else None, since=n_before)
        if got < 0.05 * m and len(vox):
            if level >= max_level:
                break
            level += 1
            s *= 0.5
            vox = np.vstack([vox, vox + (s, 0.0), vox + (0.0, s), vox + (s, s)])
            vox = _prune(vox, s, state, req, state.todo if todo is not None else None)
    stats["voxel_level"] = level
    stats["voxels_left"] = int(len(vox))


def _initial_voxels(cont, s):
    """Lower-left corners (k, 2) of the squares of side s tiling the container's bounds."""
    x0, y0, x1, y1 = cont.bounds
    gx = x0 + s * np.arange(int(math.ceil((x1 - x0) / s)))
    gy = y0 + s * np.arange(int(math.ceil((y1 - y0) / s)))
    X, Y = np.meshgrid(gx, gy)
    return np.column_stack([X.ravel(), Y.ravel()])


def _prune(vox, s, state, req, todo, since=0, chunk=300_000):
    """Drop voxels where no new grain can go: outside the container shrunk by the smallest
    radius still to place, or inside the exclusion disk of a single grain (from ``since`` on)."""
    rsmall = req.dist.rmin if todo is None or len(todo) == 0 else float(np.min(todo))
    corners = np.array([(0.0, 0.0), (s, 0.0), (0.0, s), (s, s)])
    # outside: all four corners beyond the same edge (the shrunk polygon is convex)
    keep = np.ones(len(vox), bool)
    for lo in range(0, len(vox), chunk):
        v = vox[lo:lo + chunk]
        ed = np.stack([req.container.edge_distances(v + c) for c in corners])  # (4, k, m)
        keep[lo:lo + chunk] = ~np.any(np.all(ed < rsmall, axis=0), axis=1)
    vox = vox[keep]
    x, r = state.arrays()
    x, r = x[since:], r[since:]
    if len(r) == 0 or len(vox) == 0:
        return vox
    h = 2.0 * req.dist.rmax + s * math.sqrt(2.0)
    g = CellGrid(x, h, req.container.bounds)
    keep = np.ones(len(vox), bool)
    for lo in range(0, len(vox), chunk):
        v = vox[lo:lo + chunk]
        qi, j = g.pairs_near(v + 0.5 * s)
        ex2 = (r[j] + rsmall) ** 2
        inside_all = np.ones(len(qi), bool)
        for c in corners:
            inside_all &= np.sum((v[qi] + c - x[j]) ** 2, axis=1) <= ex2
        covered = np.zeros(len(v), bool)
        covered[qi[inside_all]] = True
        keep[lo:lo + chunk] = ~covered
    return vox[keep]
