"""Potential minimisation (minimisation de potentiel): grains laid from the bottom up.

Each new grain is put as low as it can sit on the grains already in place, layer after layer.
Two variants, as in the lecture:

- ``variant="local"``: a random abscissa, a vertical fall onto the pile, then a descent to the
  local minimum: the grain rolls around the grain it landed on (or slides down a slanted
  wall) until it rests on two supports that hold it against gravity (two grains, a grain and a
  wall, or the floor).
- ``variant="global"``: the terrain profile of the layer is kept up to date: P(x) is the
  height the centre of a grain of radius rho would stop at if it fell at abscissa x (the upper
  envelope of every grain's arc of radius r_j + rho, and of the floor). The grain goes to the
  lowest point of P, then settles exactly as in the local variant.

The geometry is exact (circle-circle and circle-line intersections); the grain never overlaps
another, so there is nothing to relax afterwards. As the lecture warns, large grains leave
voids beneath them.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import SceneError
from ._grid import DynamicGrid
from .core import Request, dense_methods_but

VARIANTS = ("local", "global")
EPS = 1e-9  # relative to the largest diameter: contact and direction tolerance


def pack_deposit(req: Request, variant: str = "local", max_misses: int = 50):
    """Lay grains one by one (see the module docstring); n, fraction, or fill to the top.

    ``max_misses``: abscissae a local grain tries before the container counts as full.
    """
    if variant not in VARIANTS:
        raise SceneError(f"packing.variant: {variant!r} is not one of {VARIANTS}; fix: variant = \"local\" or \"global\"")
    req.check_reach("deposit", math.pi / (2 * math.sqrt(3)), "the hexagonal close packing")
    want = req.target_n()
    fill = want is None
    pile = _Pile(req.container, req.dist.rmax, req.rng)
    profile = _Profile(req.container, float(np.median(req.dist.sample(257, np.random.default_rng(0)))),
                       req.dist.rmin) if variant == "global" else None
    count = want if want is not None else int(math.pi / (2 * math.sqrt(3)) * req.container.area / req.dist.mean_area) + 16
    radii = req.dist.sample(count, req.rng)
    for r in radii:
        r = float(r)
        c = None
        # a local grain that finds no room at one abscissa gets others before the pile counts as full
        for _ in range(1 if profile is not None else max_misses):
            x = profile.lowest(r) if profile is not None else pile.random_abscissa(r)
            c = None if x is None else pile.settle(x, r)
            if c is not None:
                break
        if c is None:
            break
        pile.add(c, r)
        if profile is not None:
            profile.add(c, r)
    x, r = pile.arrays()
    if want is not None and len(r) < want:
        raise SceneError(
            f"packing.n: deposit fitted only {len(r)} of {want} grains before the pile reached the top of the "
            f"container; fix: enlarge the box (make it taller), ask for fewer grains, or use {dense_methods_but('deposit')}")
    return x, r, {"variant": variant}


class _Pile:
    """The grains in place and the exact kinematics of one new grain (fall, roll, slide)."""

    def __init__(self, container, rmax, rng):
        self.cont = container
        self.h = 2.0 * rmax  # cell size: the largest contact distance
        self.tol = EPS * self.h
        self.rng = rng
        self.grid = DynamicGrid(self.h)
        self.col_top: dict[int, float] = {}
        self.cx: list[float] = []
        self.cy: list[float] = []
        self.cr: list[float] = []
        self.normals = [tuple(map(float, n)) for n in container.normals]
        self.offsets = [float(b) for b in container.offsets]

    # -- bookkeeping ----------------------------------------------------------------------

    def add(self, c, r):
        i = len(self.cr)
        self.cx.append(c[0])
        self.cy.append(c[1])
        self.cr.append(r)
        self.grid.add(i, c[0], c[1])
        col = int(math.floor(c[0] / self.h))
        self.col_top[col] = max(self.col_top.get(col, -math.inf), c[1] + r)

    def arrays(self):
        return np.column_stack([self.cx, self.cy]) if self.cr else np.zeros((0, 2)), np.array(self.cr, dtype=float)

    def random_abscissa(self, r):
        """A uniform abscissa where a grain of radius r clears the side walls at the top."""
        x0, _, x1, _ = self.cont.bounds
        if x1 - x0 < 2 * r:
            return None
        return float(self.rng.uniform(x0 + r, x1 - r))

    # -- the descent ------------------------------------------------------------------------

    def settle(self, x, r, max_moves=200):
        """Centre (x, y) where a grain of radius r dropped at abscissa x comes to rest, or None
        when it cannot rest inside the container (the pile reached the top)."""
        col = int(math.floor(x / self.h))
        top = max(self.col_top.get(k, -math.inf) for k in (col - 1, col, col + 1))
        y_start = max(top + r, self._floor_y(x, r)) + self.tol
        c, contacts = self._fall((x, y_start), r, exclude=())
        if c is None:
            return None
        contacts = self._touching(c, r, contacts)
        for _ in range(max_moves):
            move = self._choose_move(c, r, contacts)
            if move is None:
                break
            kind, s, t = move
            if kind == "fall":
                c, contacts = self._fall(c, r, exclude=contacts)
            elif s[0] == "g":
                c, contacts = self._roll(c, r, s, contacts, right=t[0] > 0)
            else:
                c, contacts = self._slide(c, r, s, contacts, t)
            if c is None:
                return None
            contacts = self._touching(c, r, contacts)
        if not self._inside(c, r) or self._overlaps(c, r):
            return None
        return c

    def _touching(self, c, r, known):
        """Every obstacle in contact with a grain (c, r): the known ones plus any other grain or
        edge within the tolerance (a move can end touching more than the obstacle it hit)."""
        out = list(known)
        tol = 1e3 * self.tol
        for m in self.grid.near(c[0], c[1], reach=1):
            if ("g", m) not in out and math.hypot(c[0] - self.cx[m], c[1] - self.cy[m]) <= self.cr[m] + r + tol:
                out.append(("g", m))
        for e, ((nx, ny), b) in enumerate(zip(self.normals, self.offsets)):
            if ("e", e) not in out and nx * c[0] + ny * c[1] - b <= r + tol:
                out.append(("e", e))
        return out

    def _normal(self, c, r, obj):
        """Unit contact normal from obstacle obj to the grain's centre c."""
        if obj[0] == "g":
            j = obj[1]
            dx, dy = c[0] - self.cx[j], c[1] - self.cy[j]
            d = math.hypot(dx, dy)
            return dx / d, dy / d
        return self.normals[obj[1]]

    def _downhill(self, n, grain: bool):
        """Direction of motion (going down) on a support of normal n: around a grain, or along a
        slanted edge; None on a level floor. ``n[0] == 0`` on a grain is an unstable balance:
        the grain tips to a random side."""
        nx, ny = n
        if not grain and abs(nx) <= EPS:
            return None
        side = 1.0 if nx > 0 else -1.0
        if nx == 0.0:
            side = 1.0 if self.rng.random() < 0.5 else -1.0
        return (ny * side, -abs(nx))

    def _choose_move(self, c, r, contacts):
        """Fall, roll or slide on one support, or None to rest: a move must not push into any
        other contact (so a grain held by two supports against gravity stays)."""
        normals = [self._normal(c, r, o) for o in contacts]
        if all(n[1] <= EPS for n in normals):
            return "fall", None, None
        for s, ns in zip(contacts, normals):
            if ns[1] <= EPS:
                continue
            t = self._downhill(ns, grain=s[0] == "g")
            if t is None:
                continue
            if all(t[0] * no[0] + t[1] * no[1] >= -EPS for o, no in zip(contacts, normals) if o != s):
                return "move", s, t
        return None

    def _floor_y(self, x, r):
        """Lowest centre height of a grain of radius r at abscissa x allowed by the floor edges."""
        best = -math.inf
        for (nx, ny), b in zip(self.normals, self.offsets):
            if ny > EPS:
                best = max(best, (b + r - nx * x) / ny)
        return best

    def _fall(self, c, r, exclude):
        """Vertical fall from c: the first grains or floor edges hit (ties within the tolerance
        all count, e.g. a valley between two grains); returns (centre, contacts)."""
        x, y0 = c
        hits = []  # (height, obstacle)
        for e, ((nx, ny), b) in enumerate(zip(self.normals, self.offsets)):
            if ny > EPS and ("e", e) not in exclude:
                y = (b + r - nx * x) / ny
                if y <= y0 + self.tol:
                    hits.append((y, ("e", e)))
        best = max((y for y, _ in hits), default=-math.inf)
        h = self.h
        cx, cy, cr, cells = self.cx, self.cy, self.cr, self.grid.cells
        kx = int(math.floor(x / h))
        row = int(math.floor(y0 / h))
        # a grain centred in a row reaches at most (row + 2) h: stop once that is below best
        while (row + 2) * h >= best - self.tol:
            for a in (kx - 1, kx, kx + 1):
                for j in cells.get((a, row), ()):
                    R = cr[j] + r
                    dx = x - cx[j]
                    if abs(dx) >= R or ("g", j) in exclude:
                        continue
                    y = cy[j] + math.sqrt(R * R - dx * dx)
                    if y <= y0 + self.tol:
                        hits.append((y, ("g", j)))
                        best = max(best, y)
            row -= 1
        if not hits:
            return None, []
        return (x, best), [o for y, o in hits if y >= best - self.tol]

    def _roll(self, c, r, s, contacts, right: bool):
        """Roll around grain s (downhill) until another obstacle or the horizontal is reached."""
        j = s[1]
        px, py, R = self.cx[j], self.cy[j], self.cr[j] + r
        th0 = math.atan2(c[1] - py, c[0] - px)
        span = th0 if right else math.pi - th0  # angle left before the grain leaves s sideways
        best, hit = span, None
        for ang, obj in self._arc_events(px, py, R, r, exclude=contacts):
            d = (th0 - ang) if right else (ang - th0)
            d = (d + math.pi) % (2 * math.pi) - math.pi
            if 1e-12 < d < best:
                best, hit = d, obj
        th = th0 - best if right else th0 + best
        nc = (px + R * math.cos(th), py + R * math.sin(th))
        if hit is None:
            # left the support at its side: now only the support is touched, with a horizontal normal
            return nc, [s]
        return nc, [s, hit]

    def _arc_events(self, px, py, R, r, exclude):
        """Angles where a centre on the circle (p, R) touches another grain or an edge."""
        out = []
        for m in self.grid.near(px, py, reach=2):
            if ("g", m) in exclude:
                continue
            Rm = self.cr[m] + r
            dx, dy = self.cx[m] - px, self.cy[m] - py
            d = math.hypot(dx, dy)
            if d == 0 or d >= R + Rm or d <= abs(R - Rm):
                continue
            a = (R * R - Rm * Rm + d * d) / (2 * d)
            base = math.atan2(dy, dx)
            half = math.acos(max(-1.0, min(1.0, a / R)))
            out.append((base + half, ("g", m)))
            out.append((base - half, ("g", m)))
        for e, ((nx, ny), b) in enumerate(zip(self.normals, self.offsets)):
            if ("e", e) in exclude:
                continue
            q = (b + r - nx * px - ny * py) / R
            if abs(q) <= 1.0:
                phi = math.atan2(ny, nx)
                half = math.acos(q)
                out.append((phi + half, ("e", e)))
                out.append((phi - half, ("e", e)))
        return out

    def _slide(self, c, r, s, contacts, t):
        """Slide down the slanted edge s (direction t) until a grain or another edge is met."""
        lam, hit = math.inf, None
        for e, ((nx, ny), b) in enumerate(zip(self.normals, self.offsets)):
            rate = nx * t[0] + ny * t[1]
            if ("e", e) in contacts or rate >= -EPS:
                continue
            l = (b + r - nx * c[0] - ny * c[1]) / rate
            if -self.tol < l < lam:
                lam, hit = max(l, 0.0), ("e", e)
        if hit is None:
            return None, []
        seen = set()
        step = 0.0
        while step <= lam + self.h:
            for m in self.grid.near(c[0] + step * t[0], c[1] + step * t[1], reach=2):
                if m in seen or ("g", m) in contacts:
                    continue
                seen.add(m)
                Rm = self.cr[m] + r
                wx, wy = c[0] - self.cx[m], c[1] - self.cy[m]
                bq = wx * t[0] + wy * t[1]
                disc = bq * bq - (wx * wx + wy * wy - Rm * Rm)
                if disc < 0:
                    continue
                l = -bq - math.sqrt(disc)
                if -self.tol < l < lam:
                    lam, hit = max(l, 0.0), ("g", m)
            step += self.h
        return (c[0] + lam * t[0], c[1] + lam * t[1]), [s, hit]

    def _inside(self, c, r):
        return all(nx * c[0] + ny * c[1] - b >= r - 1e3 * self.tol for (nx, ny), b in zip(self.normals, self.offsets))

    def _overlaps(self, c, r):
        """Safety net: a grain that ended overlapping another (a missed event) is refused."""
        for m in self.grid.near(c[0], c[1], reach=1):
            if math.hypot(c[0] - self.cx[m], c[1] - self.cy[m]) < self.cr[m] + r - 1e3 * self.tol:
                return True
        return False


class _Profile:
    """The terrain profile P(x) for grains of radius rho, sampled every dx (global variant)."""

    def __init__(self, container, rho, rmin):
        self.cont = container
        self.rho = rho
        x0, _, x1, _ = container.bounds
        self.dx = rmin / 4.0
        self.xs = np.arange(x0 + rho, x1 - rho + 0.5 * self.dx, self.dx)
        if len(self.xs) == 0:
            self.xs = np.array([0.5 * (x0 + x1)])
        # the floor dilated by rho: lowest centre height allowed by the floor edges' half-planes
        up = container.normals[:, 1] > 1e-12
        n, b = container.normals[up], container.offsets[up]
        self.P = np.max((b[None, :] + rho - self.xs[:, None] * n[None, :, 0]) / n[None, :, 1], axis=1)
        pts = np.column_stack([self.xs, self.P])
        self.P[~container.inside(pts, rho, tol=1e-9 * rho)] = np.inf
        self.ceiling = container.ceiling_height(self.xs)

    def add(self, c, r):
        """Raise P under the new grain: the envelope gains its arc of radius r + rho."""
        R = r + self.rho
        lo = np.searchsorted(self.xs, c[0] - R)
        hi = np.searchsorted(self.xs, c[0] + R)
        u = self.xs[lo:hi] - c[0]
        arc = c[1] + np.sqrt(np.maximum(R * R - u * u, 0.0))
        np.maximum(self.P[lo:hi], arc, out=self.P[lo:hi])

    def lowest(self, r):
        """Abscissa of the lowest point of the profile, or None when the profile is at the top."""
        k = int(np.argmin(self.P))
        if not np.isfinite(self.P[k]) or self.P[k] + self.rho > self.ceiling[k]:
            return None
        x0, _, x1, _ = self.cont.bounds
        return float(min(max(self.xs[k], x0 + r), x1 - r))
