"""Constrained Voronoi partition (partition de Voronoi contrainte): one grain per cell.

The container is divided into cells, one per seed point; each cell then receives one grain:
a grain of the requested size distribution (the default) or the largest disk inscribed in it. To control the grain
sizes, the partition is a *power diagram* (a Voronoi diagram with weights w_i): cell i holds
the points x with |x - p_i|^2 - w_i <= |x - p_j|^2 - w_j for all j. The seeds are relaxed:

- Lloyd step: every seed moves to the centroid of its cell, which makes cells round (so the
  inscribed disk fills them well);
- capacity step: w_i grows when cell i is smaller than its target area A r_i^2 / sum r_j^2,
  so the cell areas follow the wanted size distribution.

The power diagram comes from scipy (Qhull): its dual, the regular triangulation, is the lower
convex hull of the lifted points (x, y, x^2 + y^2 - w). Each cell is the container polygon
clipped by the half-planes of its triangulation neighbours, so it is clipped to the container
exactly (no mirror seeds needed) and works for any convex container. The inscribed disk of a
convex cell is its Chebyshev disk (see container.chebyshev_disks). Cells do not overlap, so
neither do inscribed grains. Requested grains keep their sampled radii: the few that are larger
than their cell are given room by a short overlap-energy minimisation (see fit_requested), and
the packer refuses, rather than shrink a grain out of the asked distribution, when that fails.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize
from scipy.spatial import ConvexHull, QhullError, cKDTree

from ..errors import SceneError
from .container import chebyshev_disks
from .core import Request

REACH = 0.80     # the inscribed disks of relaxed cells fill ~0.75-0.8 of the container
DEFAULT_FILL = 0.65  # fraction used to choose n when neither n nor fraction is given
SIZES = ("requested", "inscribed")
FIT_ROUNDS = 8   # overlap-energy minimisations for grains larger than their cells
FIT_TOL = 1e-7   # overlap left, in largest diameters (the packing tests allow 1e-6)
FIT_PAD = 1e-5   # radii are padded by this fraction while minimising, so true contacts keep a gap


def pack_voronoi(req: Request, iterations: int = 20, size: str = "requested", step: float = 0.5):
    """One grain in each cell of a relaxed power diagram of the container.

    iterations: relaxation steps; size: "requested" keeps every sampled radius (the radii
    follow the asked distribution exactly; a SceneError when they cannot all be placed),
    "inscribed" gives every grain the cell's inscribed radius (denser, sizes set by the cells);
    step: capacity step (0..1).
    """
    if size not in SIZES:
        raise SceneError(f"packing.size: {size!r} is not one of {SIZES}; fix: size = \"requested\" or \"inscribed\"")
    if not (isinstance(iterations, int) and iterations >= 0):
        raise SceneError(f"packing.iterations: {iterations!r} must be an integer >= 0; fix: e.g. iterations = 20")
    if size == "requested":  # inscribed grains take the cells' sizes, whatever was asked
        req.check_reach("voronoi", REACH, "the inscribed disks of relaxed cells")
    n = req.target_n()
    if n is None:
        n = req.n_for_fraction(DEFAULT_FILL)
    cont = req.container
    r_req = req.dist.sample(n, req.rng)
    target = cont.area * r_req ** 2 / np.sum(r_req ** 2)
    p = cont.sample_inside(n, req.rng)
    w = np.zeros(n)  # start from the plain Voronoi diagram; the capacity steps build the weights
    for _ in range(iterations):
        polys, counts = power_cells(p, w, cont)
        area, cen = polygon_area_centroid(polys, counts)
        w = w + step * (target - area) / math.sqrt(3.0)  # d(area)/dw ~ sqrt(3) for round cells
        p = np.where((area > 0)[:, None], cen, p)
    polys, counts = power_cells(p, w, cont)
    for _ in range(50):
        # a seed hidden by heavier neighbours has no cell: give it weight until it reappears
        hidden = counts < 3
        if not np.any(hidden):
            break
        w[hidden] += target[hidden] / math.sqrt(3.0)
        polys, counts = power_cells(p, w, cont)
    empty = counts < 3
    if np.any(empty):
        raise SceneError(
            f"packing.n: {int(empty.sum())} Voronoi cells came out empty (first: grain {int(np.argmax(empty))}); "
            f"fix: raise iterations, or use fewer grains")
    centres, rho = chebyshev_disks(polys, counts)
    if size == "inscribed":
        r, fit_rounds = rho, 0
    else:
        centres, r, fit_rounds = fit_requested(centres, rho, r_req, cont)
    area, _ = polygon_area_centroid(polys, counts)
    info = {"iterations": iterations, "size": size, "fit_rounds": fit_rounds,
            "cell_area_error": float(np.sqrt(np.mean((area - target) ** 2)) / np.mean(target)),
            "inscribed_fraction": float(math.pi * np.sum(rho ** 2) / cont.area)}
    return centres, r, info


def fit_requested(centres, rho, r_req, container, rounds: int = FIT_ROUNDS):
    """Every sampled radius at its full size, without overlaps, or a SceneError.

    centres (n, 2), rho (n,): the cells' inscribed disks; r_req (n,): the sampled radii. The
    radii go to the cells by rank (the largest grain to the largest inscribed disk; the
    sample, hence the asked distribution, is kept exactly). A grain larger than its cell
    overlaps its neighbours a little; those overlaps are removed by minimising the overlap
    energy 1/2 sum(overlap^2) + 1/2 sum(depth outside an edge^2) over the centres (L-BFGS),
    with radii padded by FIT_PAD so that the minimum leaves true gaps. Shrinking the grains
    instead would change the distribution the scene asked for.
    Returns the centres (n, 2), the radii (n,) and the minimisations used (0: all fitted).
    """
    r = np.empty_like(r_req)
    r[np.argsort(rho, kind="stable")] = np.sort(r_req)
    x = centres.copy()
    if np.all(rho >= r):
        return x, r, 0
    tol = FIT_TOL * 2.0 * float(r.max())
    padded = r * (1.0 + FIT_PAD)
    for k in range(1, rounds + 1):
        i, j = cKDTree(x).query_pairs(2.5 * float(r.max()), output_type="ndarray").T
        result = minimize(_overlap_energy, x.ravel(), args=(i, j, padded, container), jac=True,
                          method="L-BFGS-B", options={"maxiter": 2000, "gtol": 1e-14, "ftol": 1e-30})
        x = result.x.reshape(-1, 2)
        overlap, depth = _worst_overlap(x, r, container)
        if overlap <= tol and depth <= tol:
            return x, r, k
    raise SceneError(
        f"packing.n: voronoi could not give all {len(r)} grains their requested sizes without overlaps (largest "
        f"overlap left {max(overlap, depth) / (2 * r.max()):.2g} diameters); shrinking them would change the size "
        f"distribution asked for; fix: ask for fewer grains (n or fraction), or size = \"inscribed\" (grains "
        f"take the cells' sizes), or another method")


def _overlap_energy(flat, i, j, r, container):
    """1/2 sum of squared overlaps of pairs (i, j) and of squared depths past the edges, and its gradient."""
    x = flat.reshape(-1, 2)
    d = x[j] - x[i]
    dist = np.hypot(d[:, 0], d[:, 1])
    overlap = np.maximum(r[i] + r[j] - dist, 0.0)
    push = (overlap / np.maximum(dist, 1e-300))[:, None] * d
    grad = np.zeros_like(x)
    np.add.at(grad, i, push)
    np.add.at(grad, j, -push)
    depth = np.minimum(container.edge_distances(x) - r[:, None], 0.0)
    grad += depth @ container.normals
    return 0.5 * (np.sum(overlap ** 2) + np.sum(depth ** 2)), grad.ravel()


def _worst_overlap(x, r, container):
    """Largest pair overlap and largest depth past an edge (0 when none), in length units."""
    pairs = cKDTree(x).query_pairs(2.0 * float(r.max()), output_type="ndarray")
    d = x[pairs[:, 1]] - x[pairs[:, 0]]
    overlap = r[pairs[:, 0]] + r[pairs[:, 1]] - np.hypot(d[:, 0], d[:, 1])
    depth = r[:, None] - container.edge_distances(x)
    return max(0.0, float(overlap.max(initial=0.0))), max(0.0, float(depth.max()))


def power_cells(p: np.ndarray, w: np.ndarray, container, kmax: int = 48):
    """Cells of the power diagram of seeds p (n, 2) with weights w (n,), clipped to container.

    Returns padded polygons (n, K, 2), counter-clockwise, and vertex counts (n,). A seed whose
    cell is empty (hidden by heavier neighbours) gets count 0.
    """
    n = len(p)
    a_i, a_j = regular_neighbours(p, w)
    # half-plane of pair (i, j): 2 (p_j - p_i) . x <= |p_j|^2 - w_j - |p_i|^2 + w_i
    hp_a = 2.0 * (p[a_j] - p[a_i])
    hp_b = np.sum(p[a_j] ** 2, 1) - w[a_j] - np.sum(p[a_i] ** 2, 1) + w[a_i]
    order = np.argsort(a_i, kind="stable")
    a_i, hp_a, hp_b = a_i[order], hp_a[order], hp_b[order]
    first = np.searchsorted(a_i, np.arange(n))
    slot = np.arange(len(a_i)) - first[a_i]
    V = container.vertices
    polys = np.broadcast_to(V, (n, len(V), 2)).copy()
    counts = np.full(n, len(V))
    seen = np.zeros(n, bool)
    seen[a_i] = True
    counts[~seen] = 0 if n > 1 else len(V)  # hidden seeds have no cell
    for s in range(int(slot.max()) + 1 if len(slot) else 0):
        k = slot == s
        rows = a_i[k]
        live = counts[rows] >= 3
        rows = rows[live]
        if len(rows) == 0:
            continue
        P, c = _clip(polys[rows], counts[rows], hp_a[k][live], hp_b[k][live])
        if P.shape[1] > polys.shape[1]:
            if P.shape[1] > kmax:
                raise SceneError("packing: a Voronoi cell has too many vertices; fix: use another seed")
            polys = np.concatenate([polys, np.repeat(polys[:, -1:], P.shape[1] - polys.shape[1], axis=1)], axis=1)
        polys[rows, :P.shape[1]] = P
        counts[rows] = c
    return polys, counts


def regular_neighbours(p: np.ndarray, w: np.ndarray):
    """Edges (i, j), both directions, of the regular triangulation of weighted points.

    The lower hull of the lifted points (x, y, x^2 + y^2 - w) projects onto it (Qhull).
    """
    n = len(p)
    if n == 1:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    if n == 2:
        return np.array([0, 1]), np.array([1, 0])
    scale = float(np.ptp(p, axis=0).max()) or 1.0
    q = (p - p.mean(axis=0)) / scale  # well-conditioned coordinates for Qhull
    lifted = np.column_stack([q, np.sum(q ** 2, 1) - w / scale ** 2])
    try:
        hull = ConvexHull(lifted)
    except QhullError as e:
        raise SceneError(f"packing: the Voronoi seeds are degenerate ({str(e).splitlines()[0]}); fix: use more grains or another seed") from None
    tri = hull.simplices[hull.equations[:, 2] < 0]
    e = np.vstack([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    e = np.unique(np.sort(e, axis=1), axis=0)
    return np.concatenate([e[:, 0], e[:, 1]]), np.concatenate([e[:, 1], e[:, 0]])


def _clip(P: np.ndarray, cnt: np.ndarray, a: np.ndarray, b: np.ndarray):
    """Sutherland–Hodgman clip of many convex polygons by one half-plane each, a . x <= b.

    P (m, K, 2) padded, cnt (m,); a (m, 2), b (m,). Each edge k -> k+1 emits its start vertex
    when inside and the crossing point when it crosses the line; order is kept.
    """
    m, K = P.shape[:2]
    idx = np.arange(K)[None, :]
    valid = idx < cnt[:, None]
    nxt = np.where(idx + 1 < cnt[:, None], idx + 1, 0)
    val = np.einsum("mkj,mj->mk", P, a) - b[:, None]
    vn = np.take_along_axis(val, nxt, axis=1)
    Pn = np.take_along_axis(P, nxt[..., None], axis=1)
    inside = val <= 0.0
    cross = valid & (inside != (vn <= 0.0))
    den = np.where(cross, val - vn, 1.0)
    t = np.where(cross, val / den, 0.0)
    X = P + t[..., None] * (Pn - P)
    out = np.stack([P, X], axis=2).reshape(m, 2 * K, 2)
    mask = np.stack([inside & valid, cross], axis=2).reshape(m, 2 * K)
    order = np.argsort(~mask, axis=1, kind="stable")
    newcnt = mask.sum(axis=1)
    width = max(int(newcnt.max()), 1)
    out = np.take_along_axis(out, order[:, :width, None], axis=1)
    # pad with the last real vertex so padded slots stay harmless
    last = np.take_along_axis(out, np.maximum(newcnt - 1, 0)[:, None, None], axis=1)
    pad = np.arange(width)[None, :] >= newcnt[:, None]
    out = np.where(pad[..., None], last, out)
    return out, newcnt


def polygon_area_centroid(P: np.ndarray, cnt: np.ndarray):
    """Areas (n,) and centroids (n, 2) of padded polygons P (n, K, 2) with counts cnt (n,)."""
    K = P.shape[1]
    idx = np.arange(K)[None, :]
    valid = idx < cnt[:, None]
    nxt = np.where(idx + 1 < cnt[:, None], idx + 1, 0)
    Pn = np.take_along_axis(P, nxt[..., None], axis=1)
    cr = np.where(valid, P[..., 0] * Pn[..., 1] - Pn[..., 0] * P[..., 1], 0.0)
    area = 0.5 * cr.sum(axis=1)
    safe = np.where(np.abs(area) > 0, area, 1.0)
    cx = np.sum((P[..., 0] + Pn[..., 0]) * cr, axis=1) / (6.0 * safe)
    cy = np.sum((P[..., 1] + Pn[..., 1]) * cr, axis=1) / (6.0 * safe)
    area = np.where(cnt >= 3, area, 0.0)
    return area, np.column_stack([cx, cy])
