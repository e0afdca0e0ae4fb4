"""Geometric assembly (assemblage géométrique) by an advancing front.

The idea of Feng, Han & Owen (2003): start from three mutually tangent disks; the *front* is
the closed chain of disks on the outside of the assembly, in counter-clockwise order. Take the
front disk i closest to the origin and its successor j; the new disk k is put tangent to both,
on the outer side of the chain. If it overlaps a disk m of the front, the front is cut short
(the disks between i and m, or between m and j, are now inside) and k is tried again against
the new pair; if it fits, k joins the front between i and j. At a wall, k is put tangent to i
and the wall instead. Every disk touches two others when it is placed: the assembly is dense
(about 0.8 and more for polydisperse disks) and fast (each disk costs a few local tests), but,
as the lecture says, the sizes are controlled only through the sequence of radii fed in.
"""
from __future__ import annotations

import heapq
import math

import numpy as np

from ..errors import SceneError
from ._grid import DynamicGrid
from .core import Request

TOL = 1e-10  # relative to the largest diameter: contacts allowed, overlaps refused
ORIGINS = ("center", "bottom")


def pack_front(req: Request, origin="center", max_retries: int = 30, scan: int = 64):
    """Advancing-front packing: n grains (or a fraction), or fill the container when neither.

    origin: "center" (grow from the container's centroid), "bottom" (from the middle of the
    floor, a heap when n is small) or a point [x, y]. max_retries: front cuts tried for one
    disk at one pair before that front disk is closed; scan: how far along the front an
    overlapping disk is searched for.
    """
    want = req.target_n()
    req.check_reach("front", math.pi / (2 * math.sqrt(3)), "the hexagonal close packing")
    cont, dist = req.container, req.dist
    o = _origin(cont, origin, dist.rmax)
    stock = _RadiusStock(req, want)
    f = _Front(cont, dist.rmax, o)
    f.seed_triangle([stock.next(), stock.next(), stock.next()])
    while (want is None or f.n < want) and f.heap:
        i = f.pick()
        if i is None:
            break
        rk = stock.peek()
        if f.grow(i, rk, max_retries, scan):
            stock.next()
    x = np.column_stack([f.cx, f.cy])
    r = np.array(f.cr)
    if want is not None and len(r) < want:
        raise SceneError(
            f"packing.n: the advancing front fitted only {len(r)} of {want} grains in the container; "
            f"fix: enlarge the box or ask for fewer grains")
    return x, r, {"origin": [float(o[0]), float(o[1])], "front_length": f.front_length()}


class _RadiusStock:
    """The sequence of radii fed to the front, drawn from the distribution in blocks."""

    def __init__(self, req, want):
        self.req = req
        block = want if want is not None else int(0.92 * req.container.area / req.dist.mean_area) + 16
        self.r = list(req.dist.sample(block, req.rng))
        self.k = 0

    def peek(self) -> float:
        if self.k >= len(self.r):
            self.r.extend(self.req.dist.sample(max(16, len(self.r) // 4), self.req.rng))
        return float(self.r[self.k])

    def next(self) -> float:
        v = self.peek()
        self.k += 1
        return v


def _origin(cont, origin, rmax):
    """The point the assembly grows from."""
    if isinstance(origin, str):
        if origin not in ORIGINS:
            raise SceneError(f"packing.origin: {origin!r} is not one of {ORIGINS} or a point [x, y]; fix: origin = \"center\"")
        c = cont.vertices.mean(axis=0)
        if origin == "bottom":
            c = np.array([c[0], float(cont.floor_height(np.array([c[0]]))[0]) + 2.0 * rmax])
        return c
    try:
        c = np.asarray(origin, dtype=float).reshape(2)
    except ValueError:
        raise SceneError(f"packing.origin: {origin!r} is not a point [x, y]; fix: origin = [x, y]") from None
    if not cont.inside(c[None], 0.0)[0]:
        raise SceneError(f"packing.origin: {c.tolist()} is outside the container; fix: give a point inside")
    return c


class _Front:
    """Disks in place, the front (a doubly linked cycle) and the queue of front disks."""

    def __init__(self, container, rmax, origin):
        self.cont = container
        self.h = 2.0 * rmax
        self.tol = TOL * self.h
        self.grid = DynamicGrid(self.h)
        self.ox, self.oy = float(origin[0]), float(origin[1])
        self.cx, self.cy, self.cr = [], [], []
        self.nxt, self.prv, self.on, self.dead = [], [], [], []
        self.heap = []
        self.normals = [tuple(map(float, v)) for v in container.normals]
        self.offsets = [float(b) for b in container.offsets]

    @property
    def n(self):
        return len(self.cr)

    def _new(self, x, y, r):
        k = len(self.cr)
        self.cx.append(x)
        self.cy.append(y)
        self.cr.append(r)
        self.nxt.append(k)
        self.prv.append(k)
        self.on.append(True)
        self.dead.append(False)
        self.grid.add(k, x, y)
        heapq.heappush(self.heap, (math.hypot(x - self.ox, y - self.oy), k))
        return k

    def seed_triangle(self, radii):
        """Three mutually tangent disks around the origin, counter-clockwise: the first front."""
        r0, r1, r2 = radii
        a, b, d = r0 + r2, r1 + r2, r0 + r1
        t = (a * a - b * b + d * d) / (2 * d)
        pts = np.array([[0.0, 0.0], [d, 0.0], [t, math.sqrt(max(a * a - t * t, 0.0))]])
        pts += np.array([self.ox, self.oy]) - pts.mean(axis=0)
        if not np.all(self.cont.inside(pts, np.array(radii))):
            raise SceneError("packing.origin: the first three grains do not fit around the origin; fix: move the origin "
                             "away from the walls or enlarge the box")
        ids = [self._new(float(p[0]), float(p[1]), float(r)) for p, r in zip(pts, radii)]
        for u, v in zip(ids, ids[1:] + ids[:1]):
            self.nxt[u], self.prv[v] = v, u

    def pick(self):
        """The live front disk closest to the origin (None when the front is closed)."""
        while self.heap:
            _, i = self.heap[0]
            if self.on[i] and not self.dead[i] and self.nxt[i] != i:
                return i
            heapq.heappop(self.heap)
        return None

    def front_length(self):
        return int(sum(1 for k in range(self.n) if self.on[k]))

    # -- one new disk ----------------------------------------------------------------------

    def grow(self, i, rk, max_retries, scan):
        """Try to add a disk of radius rk after front disk i; True when it was placed."""
        for _ in range(max_retries):
            j = self.nxt[i]
            c = self._tangent(i, j, rk)
            if c is None or not self._inside(c, rk):
                c = self._at_wall(i, j, rk)
                if c is None:
                    break
            m = self._worst_overlap(c, rk)
            if m is None:
                k = self._new(c[0], c[1], rk)
                self.nxt[i], self.prv[k], self.nxt[k], self.prv[j] = k, i, j, k
                return True
            if not self._cut(i, j, m, scan) or not self.on[i]:
                break
        self.dead[i] = True  # nothing fits after i any more: close this part of the front
        return False

    def _tangent(self, i, j, rk):
        """Centre of a disk of radius rk touching i and j, on the outer (right) side of i -> j."""
        xi, yi, xj, yj = self.cx[i], self.cy[i], self.cx[j], self.cy[j]
        a, b = self.cr[i] + rk, self.cr[j] + rk
        dx, dy = xj - xi, yj - yi
        d = math.hypot(dx, dy)
        if d == 0.0:
            return None
        ex, ey = dx / d, dy / d
        if d >= a + b:  # i and j do not hold a disk between them: lean it on i, towards j
            return (xi + a * ex, yi + a * ey)
        t = (a * a - b * b + d * d) / (2 * d)
        h2 = a * a - t * t
        if h2 < 0:
            return None
        h = math.sqrt(h2)
        return (xi + t * ex + h * ey, yi + t * ey - h * ex)

    def _at_wall(self, i, j, rk):
        """Centre of a disk of radius rk touching i and the wall it would cross, outer side."""
        xi, yi = self.cx[i], self.cy[i]
        a = self.cr[i] + rk
        best = None
        for (nx, ny), b in zip(self.normals, self.offsets):
            q = b + rk - (nx * xi + ny * yi)  # the centre must satisfy n . c = b + rk
            if abs(q) > a:
                continue
            # points on the circle (c_i, a) on that line: foot of the perpendicular +- along it
            fx, fy = xi + q * nx, yi + q * ny
            s = math.sqrt(max(a * a - q * q, 0.0))
            for sg in (1.0, -1.0):
                c = (fx - sg * s * ny, fy + sg * s * nx)
                if not self._inside(c, rk):
                    continue
                # keep the point on the outer side of the chain i -> j
                side = (self.cx[j] - xi) * (c[1] - yi) - (self.cy[j] - yi) * (c[0] - xi)
                if side <= self.tol:
                    key = math.hypot(c[0] - self.cx[j], c[1] - self.cy[j])
                    if best is None or key < best[0]:
                        best = (key, c)
        return None if best is None else best[1]

    def _inside(self, c, r):
        return all(nx * c[0] + ny * c[1] - b >= r - self.tol for (nx, ny), b in zip(self.normals, self.offsets))

    def _worst_overlap(self, c, r):
        """The disk overlapping (c, r) the most, or None."""
        worst, m = self.tol, None
        for q in self.grid.near(c[0], c[1], reach=1):
            ov = self.cr[q] + r - math.hypot(c[0] - self.cx[q], c[1] - self.cy[q])
            if ov > worst:
                worst, m = ov, q
        return m

    def _cut(self, i, j, m, scan):
        """Shorten the front so that m becomes i's successor or j's predecessor; False if m is
        not on the front nearby (the pair i, j is then closed)."""
        if not self.on[m]:
            return False
        fwd, k = None, j
        for step in range(scan):
            if k == m:
                fwd = step
                break
            k = self.nxt[k]
        bwd, k = None, i
        for step in range(scan):
            if k == m:
                bwd = step
                break
            k = self.prv[k]
        if fwd is None and bwd is None:
            return False
        if bwd is None or (fwd is not None and fwd <= bwd):
            k = j
            while k != m:  # drop j .. prv(m): they are now enclosed
                self.on[k] = False
                k = self.nxt[k]
            self.nxt[i], self.prv[m] = m, i
        else:
            k = i
            while k != m:  # drop i .. nxt(m) backwards
                self.on[k] = False
                k = self.prv[k]
            self.nxt[m], self.prv[j] = j, m
        return True
