"""Containers (le conteneur): a box or any convex polygon (a hopper, a silo).

A convex polygon is the intersection of half-planes, one per edge: a point p is inside when
``normals[e] . p - offsets[e] >= 0`` for every edge e (inward unit normals). The smallest of
these values is the distance to the nearest edge line, which is the exact distance to the
boundary for a point inside a convex polygon: that is what "a grain of radius r is inside"
needs (signed distance >= r).
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import SceneError


class ConvexPolygon:
    """A convex polygon given by its vertices (m, 2), in either orientation.

    Attributes: ``vertices`` (m, 2) counter-clockwise, ``normals`` (m, 2) inward unit normals
    of edge e = (v_e, v_e+1), ``offsets`` (m,), ``area``, ``bounds`` = (x0, y0, x1, y1).
    """

    def __init__(self, vertices, field: str = "container"):
        v = np.asarray(vertices, dtype=float)
        if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3:
            raise SceneError(f"{field}: vertices must be a list of at least 3 [x, y] points, got shape {v.shape}; fix: e.g. [[0,0],[4,0],[4,6],[0,6]]")
        if not np.all(np.isfinite(v)):
            raise SceneError(f"{field}: vertices contain NaN or infinity; fix: give finite coordinates")
        area2 = _shoelace2(v)
        if area2 < 0:  # make it counter-clockwise so left normals point inward
            v = v[::-1].copy()
            area2 = -area2
        if area2 <= 0:
            raise SceneError(f"{field}: the polygon has zero area; fix: give vertices that enclose a region")
        edges = np.roll(v, -1, axis=0) - v
        lengths = np.hypot(edges[:, 0], edges[:, 1])
        if np.any(lengths <= 1e-12 * math.sqrt(area2)):
            k = int(np.argmin(lengths))
            raise SceneError(f"{field}: vertices {k} and {(k + 1) % len(v)} coincide; fix: remove the repeated vertex")
        cross = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
        if np.any(cross < -1e-12 * area2):
            k = int(np.argmin(cross))
            raise SceneError(f"{field}: the polygon is not convex at vertex {(k + 1) % len(v)}; fix: give a convex polygon (packers need convex containers)")
        self.vertices = v
        self.normals = np.column_stack([-edges[:, 1], edges[:, 0]]) / lengths[:, None]
        self.offsets = np.einsum("ij,ij->i", self.normals, v)
        self.area = 0.5 * area2
        self.bounds = (float(v[:, 0].min()), float(v[:, 1].min()), float(v[:, 0].max()), float(v[:, 1].max()))

    # -- geometry ---------------------------------------------------------------------------

    def signed_distance(self, x) -> np.ndarray:
        """Distance from points x (k, 2) to the nearest edge line, positive inside; shape (k,).

        Exact inside a convex polygon; outside it is negative (its magnitude is a lower bound
        of the true distance near a corner, which is all the inside tests need).
        """
        x = np.atleast_2d(np.asarray(x, dtype=float))
        return np.min(x @ self.normals.T - self.offsets, axis=1)

    def edge_distances(self, x) -> np.ndarray:
        """Signed distance of points x (k, 2) to every edge line, shape (k, m)."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        return x @ self.normals.T - self.offsets

    def inside(self, x, margin=0.0, tol=1e-12) -> np.ndarray:
        """True where a point is inside with at least ``margin`` (scalar or (k,)) to every edge."""
        return self.signed_distance(x) >= np.asarray(margin, dtype=float) - tol

    def inradius(self) -> float:
        """Radius of the largest disk that fits in the polygon (its Chebyshev radius)."""
        return float(chebyshev_disks(self.vertices[None], np.array([len(self.vertices)]))[1][0])

    def floor_height(self, x) -> np.ndarray:
        """Lowest y inside the polygon at abscissae x (k,): the lower chain, the container's floor."""
        x = np.asarray(x, dtype=float)
        up = self.normals[:, 1] > 1e-12
        n, b = self.normals[up], self.offsets[up]
        # n . (x, y) >= b with n_y > 0  <=>  y >= (b - n_x x) / n_y
        return np.max((b[None, :] - x[:, None] * n[None, :, 0]) / n[None, :, 1], axis=1)

    def ceiling_height(self, x) -> np.ndarray:
        """Highest y inside the polygon at abscissae x (k,) (+inf for an open top)."""
        x = np.asarray(x, dtype=float)
        down = self.normals[:, 1] < -1e-12
        if not np.any(down):
            return np.full(x.shape, np.inf)
        n, b = self.normals[down], self.offsets[down]
        return np.min((b[None, :] - x[:, None] * n[None, :, 0]) / n[None, :, 1], axis=1)

    def sample_inside(self, k: int, rng: np.random.Generator, margin=0.0) -> np.ndarray:
        """k points uniform in the polygon shrunk by ``margin``, shape (k, 2) (rejection sampling)."""
        x0, y0, x1, y1 = self.bounds
        out = np.empty((0, 2))
        while len(out) < k:
            p = rng.uniform((x0, y0), (x1, y1), size=(2 * (k - len(out)) + 16, 2))
            out = np.vstack([out, p[self.inside(p, margin)]])
        return out[:k]

    def to_dict(self) -> dict:
        return {"kind": "polygon", "vertices": self.vertices.tolist()}

    def __repr__(self):
        return f"ConvexPolygon({self.vertices.tolist()})"


class Box(ConvexPolygon):
    """The rectangle [x0, x1] x [y0, y1]."""

    def __init__(self, x0, y0, x1, y1, field: str = "box"):
        vals = []
        for name, v in zip(("x0", "y0", "x1", "y1"), (x0, y0, x1, y1)):
            try:
                f = float(v)
            except (TypeError, ValueError):
                raise SceneError(f"{field}: {name} = {v!r} is not a number; fix: box = [x0, y0, x1, y1]") from None
            if not math.isfinite(f):
                raise SceneError(f"{field}: {name} = {v!r} is not finite; fix: box = [x0, y0, x1, y1] with finite numbers")
            vals.append(f)
        x0, y0, x1, y1 = vals
        if not (x1 > x0 and y1 > y0):
            raise SceneError(f"{field}: [{x0:g}, {y0:g}, {x1:g}, {y1:g}] needs x1 > x0 and y1 > y0; fix: box = [x0, y0, x1, y1]")
        super().__init__([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], field=field)
        self.box = (x0, y0, x1, y1)

    def inradius(self) -> float:
        x0, y0, x1, y1 = self.box
        return 0.5 * min(x1 - x0, y1 - y0)

    def to_dict(self) -> dict:
        return {"kind": "box", "box": list(self.box)}

    def __repr__(self):
        return f"Box{self.box}"


def hopper(width: float, height: float, outlet: float, funnel_height: float, x0: float = 0.0, y0: float = 0.0) -> ConvexPolygon:
    """A silo with a converging hopper at its foot (a convex hexagon).

    The vessel is ``width`` wide and ``height`` tall overall; its floor is an outlet slit of
    width ``outlet`` centred at the bottom, joined to the vertical walls by two straight
    walls rising over ``funnel_height``. Bottom centre at (x0 + width/2, y0).
    """
    if not (0 < outlet < width and 0 < funnel_height < height):
        raise SceneError("hopper: need 0 < outlet < width and 0 < funnel_height < height; fix: adjust the dimensions")
    c = x0 + 0.5 * width
    return ConvexPolygon([[c - outlet / 2, y0], [c + outlet / 2, y0], [x0 + width, y0 + funnel_height],
                          [x0 + width, y0 + height], [x0, y0 + height], [x0, y0 + funnel_height]], field="hopper")


def as_container(box=None, container=None) -> ConvexPolygon:
    """The container of a packing request: ``box`` = [x0, y0, x1, y1] or ``container`` (vertices or object)."""
    if box is not None and container is not None:
        raise SceneError("packing: both box and container given; fix: give one of them")
    if container is not None:
        return container if isinstance(container, ConvexPolygon) else ConvexPolygon(container)
    if box is None:
        raise SceneError("packing.box: missing; fix: give box = [x0, y0, x1, y1] or a container polygon")
    if isinstance(box, ConvexPolygon):
        return box
    try:
        vals = list(box)
    except TypeError:
        raise SceneError(f"packing.box: {box!r} is not a list; fix: box = [x0, y0, x1, y1]") from None
    if len(vals) != 4:
        raise SceneError(f"packing.box: needs 4 numbers [x0, y0, x1, y1], got {len(vals)}; fix: box = [x0, y0, x1, y1]")
    return Box(*vals)


def _shoelace2(v: np.ndarray) -> float:
    """Twice the signed area of polygon v (m, 2) (positive when counter-clockwise)."""
    return float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))


def chebyshev_disks(polys: np.ndarray, counts: np.ndarray):
    """Largest inscribed disk of many convex counter-clockwise polygons at once.

    polys (k, K, 2): vertices, rows padded beyond counts (k,). Returns centres (k, 2) and
    radii (k,). The optimal disk touches three edge lines (or two parallel ones and a third),
    so every triple of edges is tried: the centre and radius solve n_e . c - r = b_e for the
    three edges (Cramer's rule), and the best triple is the largest r that keeps
    n_e . c - b_e >= r for all edges. Cells are grouped by vertex count so no padding is solved.
    """
    k = len(polys)
    centres = np.zeros((k, 2))
    radii = np.zeros(k)
    for m in np.unique(counts):
        rows = np.nonzero(counts == m)[0]
        if m < 3:
            continue
        v = polys[rows, :m]
        e = np.roll(v, -1, axis=1) - v
        length = np.hypot(e[..., 0], e[..., 1])
        ok_edge = length > 1e-14
        length = np.where(ok_edge, length, 1.0)
        nrm = np.stack([-e[..., 1], e[..., 0]], axis=-1) / length[..., None]  # inward for CCW
        b = np.einsum("kmj,kmj->km", nrm, v)
        tri = np.array([(i, j, l) for i in range(m) for j in range(i + 1, m) for l in range(j + 1, m)])
        best_r = np.full(len(rows), -np.inf)
        best_c = v.mean(axis=1)
        for chunk in np.array_split(tri, max(1, len(tri) // 64)):
            A = nrm[:, chunk]  # (kk, t, 3, 2)
            bb = b[:, chunk]   # (kk, t, 3)
            # rows of the 3x3 system: [n_x, n_y, -1] (c_x, c_y, r) = b
            a1, a2 = A[..., 0], A[..., 1]
            a3 = -np.ones_like(a1)
            det = _det3(a1, a2, a3)
            good = np.abs(det) > 1e-12
            det = np.where(good, det, 1.0)
            cx = _det3(bb, a2, a3) / det
            cy = _det3(a1, bb, a3) / det
            r = _det3(a1, a2, bb) / det
            d = np.einsum("kmj,ktj->ktm", nrm, np.stack([cx, cy], -1)) - b[:, None, :]
            d = np.where(ok_edge[:, None, :], d, np.inf)
            feasible = good & (r > 0) & np.all(d >= r[..., None] * (1 - 1e-9) - 1e-12, axis=-1)
            r = np.where(feasible, r, -np.inf)
            t = np.argmax(r, axis=1)
            rt = r[np.arange(len(rows)), t]
            better = rt > best_r
            best_r = np.where(better, rt, best_r)
            best_c = np.where(better[:, None], np.stack([cx, cy], -1)[np.arange(len(rows)), t], best_c)
        radii[rows] = np.maximum(best_r, 0.0)
        centres[rows] = best_c
    return centres, radii


def _det3(c1, c2, c3):
    """Determinant of 3x3 matrices given by their columns c1, c2, c3 (..., 3)."""
    return (c1[..., 0] * (c2[..., 1] * c3[..., 2] - c2[..., 2] * c3[..., 1])
            - c2[..., 0] * (c1[..., 1] * c3[..., 2] - c1[..., 2] * c3[..., 1])
            + c3[..., 0] * (c1[..., 1] * c2[..., 2] - c1[..., 2] * c2[..., 1]))
