"""Cell grids for the packers (la grille de cellules): who is near whom, in near-linear time.

Two flavours:

- ``CellGrid``: built once from n points (counting sort by cell), queried with many points at
  once in numpy; used by batched random placement.
- ``DynamicGrid``: grains added one at a time (a dict of lists), queried from plain Python;
  used by the sequential packers (deposit, front), where one grain is placed at a time.

Cell size h >= the largest interaction distance, so the 3 x 3 cells around a point hold every
grain that can touch it.
"""
from __future__ import annotations

import math

import numpy as np


class CellGrid:
    """Static cell list of points x (n, 2) with cell size h over bounds (x0, y0, x1, y1)."""

    def __init__(self, x: np.ndarray, h: float, bounds):
        self.h = float(h)
        self.x0, self.y0 = bounds[0] - h, bounds[1] - h  # one guard cell so neighbours never wrap
        self.nx = int(math.ceil((bounds[2] - self.x0) / h)) + 2
        self.ny = int(math.ceil((bounds[3] - self.y0) / h)) + 2
        cid = self.cell_of(x)
        self.order = np.argsort(cid, kind="stable")
        counts = np.bincount(cid, minlength=self.nx * self.ny)
        self.start = np.concatenate([[0], np.cumsum(counts)[:-1]])
        self.count = counts

    def cell_xy(self, p: np.ndarray):
        """Integer cell coordinates (k,), (k,) of points p (k, 2), clamped to the grid."""
        ix = np.clip(((p[:, 0] - self.x0) / self.h).astype(np.int64), 0, self.nx - 1)
        iy = np.clip(((p[:, 1] - self.y0) / self.h).astype(np.int64), 0, self.ny - 1)
        return ix, iy

    def cell_of(self, p: np.ndarray) -> np.ndarray:
        ix, iy = self.cell_xy(p)
        return iy * self.nx + ix

    def pairs_near(self, p: np.ndarray):
        """All (query index, point index) pairs with the point in the 3 x 3 cells around a query.

        p (k, 2). Returns two int arrays of equal length; a superset of the pairs closer than h.
        """
        ix, iy = self.cell_xy(p)
        qi, st, ct = [], [], []
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                jx, jy = ix + dx, iy + dy
                ok = (jx >= 0) & (jx < self.nx) & (jy >= 0) & (jy < self.ny)
                c = np.where(ok, jy * self.nx + jx, 0)
                qi.append(np.arange(len(p)))
                st.append(self.start[c])
                ct.append(np.where(ok, self.count[c], 0))
        qi, st, ct = np.concatenate(qi), np.concatenate(st), np.concatenate(ct)
        total = int(ct.sum())
        if total == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        rep_q = np.repeat(qi, ct)
        # position inside each run: global arange minus the run's first index
        first = np.repeat(np.cumsum(ct) - ct, ct)
        slot = np.repeat(st, ct) + (np.arange(total) - first)
        return rep_q, self.order[slot]


class DynamicGrid:
    """Cell list that grows one grain at a time: ``add(i, x, y)``, ``near(x, y)``."""

    def __init__(self, h: float):
        self.h = float(h)
        self.cells: dict[tuple[int, int], list[int]] = {}

    def key(self, x: float, y: float):
        return (int(math.floor(x / self.h)), int(math.floor(y / self.h)))

    def add(self, i: int, x: float, y: float):
        self.cells.setdefault(self.key(x, y), []).append(i)

    def near(self, x: float, y: float, reach: int = 1):
        """Indices of grains in the (2 reach + 1)^2 cells around (x, y)."""
        cx, cy = self.key(x, y)
        out = []
        cells = self.cells
        for a in range(cx - reach, cx + reach + 1):
            for b in range(cy - reach, cy + reach + 1):
                lst = cells.get((a, b))
                if lst:
                    out.extend(lst)
        return out
