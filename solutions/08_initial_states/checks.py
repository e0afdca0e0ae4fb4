"""Checks for lesson 8. References: the lattice geometry (pitch, 6 touching neighbours), published
packing fractions (hexagonal pi / (2 sqrt 3) = 0.9069; random sequential addition of equal disks
saturates at 0.547, approached as t^(-1/2): Feder 1980, Hinrichsen, Feder and Jossang 1986), the
definition of random sequential addition checked attempt by attempt with a periodic k-d tree, and
closed-form landing heights."""
import math

import numpy as np
from scipy.spatial import cKDTree

from demlab.grading import Result, Stage, close

HEX = math.pi / (2.0 * math.sqrt(3.0))
RSA_SATURATION = 0.547


def _overlaps(x, r, tol=1e-9):
    """(i, j, overlap) of the worst overlapping pair, or None (k-d tree)."""
    pairs = cKDTree(x).query_pairs(2.0 * r.max(), output_type="ndarray")
    if len(pairs) == 0:
        return None
    i, j = pairs[:, 0], pairs[:, 1]
    ov = r[i] + r[j] - np.linalg.norm(x[j] - x[i], axis=1)
    k = int(np.argmax(ov))
    return (int(i[k]), int(j[k]), float(ov[k])) if ov[k] > tol else None


def _inside(x, r, box, tol=1e-9):
    x0, y0, x1, y1 = box
    out = (x[:, 0] - r < x0 - tol) | (x[:, 0] + r > x1 + tol) | (x[:, 1] - r < y0 - tol) | (x[:, 1] + r > y1 + tol)
    return np.nonzero(out)[0]


def _array(x, n=None, what="x"):
    x = np.asarray(x, float)
    if x.ndim != 2 or x.shape[1] != 2 or (n is not None and len(x) != n):
        raise AssertionError(f"{what} has shape {x.shape}, expected ({n if n is not None else 'n'}, 2)")
    if not np.all(np.isfinite(x)):
        raise AssertionError(f"{what} holds NaN or inf")
    return x


def check_grid(ex, rng):
    r = rng.uniform(0.2, 0.5, 150)
    box = (3.0, -2.0, 17.0, 10.0)             # 14 x 12, away from the origin
    x = _array(ex.grid_packing(r, box), len(r))
    bad = _overlaps(x, r)
    if bad:
        i, j, ov = bad
        return Result(False, f"grains {i} and {j} overlap by {ov:.3g}: is the pitch the LARGEST diameter, "
                             f"2 max(r) = {2 * r.max():.3g}, not the mean one?")
    out = _inside(x, r, box)
    if len(out):
        return Result(False, f"grain {out[0]} at {x[out[0]].round(3).tolist()} sticks out of the box {box}")
    # the sites: a square lattice of pitch d = 2 r_max
    d = 2 * r.max()
    q = (x - np.array([box[0], box[1]]) - d / 2) / d
    if not np.allclose(q, np.round(q), atol=1e-9):
        k = int(np.argmax(np.abs(q - np.round(q)).max(axis=1)))
        return Result(False, f"grain {k} is at {x[k].round(4).tolist()}, not on a site x0 + d/2 + a d "
                             f"(d = 2 r_max = {d:.4g})")
    sites = {tuple(p) for p in np.round(q).astype(int).tolist()}
    if len(sites) != len(r):
        return Result(False, "two grains share a site")
    # the fraction over the occupied sites: pi <r^2> / d^2, as the lecture warns, far below dense
    phi = math.pi * np.sum(r ** 2) / (len(r) * d * d)
    # a box that the sites fill exactly, where rounding bites: 0.7 / 0.1 = 6.999999999999999 in floats
    try:
        tight = _array(ex.grid_packing(np.full(49, 0.05), (0.0, 0.0, 0.7, 0.7)), 49, "grid_packing of 49 grains")
    except ValueError as exc:
        return Result(False, f"49 grains of radius 0.05 fill a 0.7 x 0.7 box exactly (7 x 7 sites of pitch 0.1), "
                             f"expected them placed, but grid_packing refused ({exc}): in floats 0.7 / 0.1 = "
                             f"{0.7 / 0.1!r}, so floor() needs a small margin")
    if len(_inside(tight, np.full(49, 0.05), (0.0, 0.0, 0.7, 0.7))):
        return Result(False, "49 grains of radius 0.05 on 7 x 7 sites of pitch 0.1 in a 0.7 x 0.7 box: one sticks out")
    try:
        ex.grid_packing(np.full(500, 0.5), (0.0, 0.0, 5.0, 5.0))
    except ValueError:
        return Result(True, f"square grid of pitch d_max; fraction over the sites pi <r^2> / d_max^2 = {phi:.3f} "
                            f"(0.785 for equal disks): loose, as the lecture says")
    return Result(False, "500 grains of radius 0.5 cannot fit a 5 x 5 box (25 sites), yet grid_packing returned: "
                         "raise ValueError saying how many sites there are")


def check_hex(ex):
    r = 0.5
    box = (0.0, 0.0, 40.0, 30.0)
    x = _array(ex.hex_lattice(r, box))
    rr = np.full(len(x), r)
    if len(x) < 10:
        return Result(False, f"hex_lattice placed {len(x)} disks in a 40 x 30 box of radius 0.5")
    bad = _overlaps(x, rr)
    if bad:
        return Result(False, f"disks {bad[0]} and {bad[1]} overlap by {bad[2]:.3g}: rows sqrt(3) r apart, "
                             f"neighbours in a row 2 r apart")
    out = _inside(x, rr, box)
    if len(out):
        return Result(False, f"disk {out[0]} at {x[out[0]].round(3).tolist()} sticks out of the box")
    # interior disks (a diameter from every wall) must touch exactly 6 neighbours
    tree = cKDTree(x)
    interior = np.nonzero((x[:, 0] > 3 * r) & (x[:, 0] < box[2] - 3 * r) & (x[:, 1] > 3 * r) &
                          (x[:, 1] < box[3] - 3 * r))[0]
    touching = np.array([len(tree.query_ball_point(x[i], 2 * r * (1 + 1e-9))) - 1 for i in interior])
    if len(interior) == 0 or np.any(touching != 6):
        k = int(interior[np.argmax(touching != 6)]) if len(interior) else -1
        z = touching[touching != 6][0] if len(interior) else 0
        return Result(False, f"interior disk {k} touches {z} disks, not 6: is every other row shifted by r, and "
                             f"are the rows sqrt(3) r = {math.sqrt(3) * r:.4f} apart?")
    # as many as fit: rows sqrt(3) r apart from y0 + r; even rows from x0 + r, odd ones from x0 + 2 r
    rows = int(math.floor((box[3] - box[1] - 2 * r) / (math.sqrt(3) * r) + 1e-9)) + 1
    even = int(math.floor((box[2] - box[0] - 2 * r) / (2 * r) + 1e-9)) + 1
    odd = int(math.floor((box[2] - box[0] - 3 * r) / (2 * r) + 1e-9)) + 1
    want = even * ((rows + 1) // 2) + odd * (rows // 2)
    if len(x) != want:
        return Result(False, f"hex_lattice placed {len(x)} disks of radius {r} in the box {box}, expected {want} "
                             f"({rows} rows of {even} and {odd} alternately): does each row go on while a disk "
                             f"still fits, the last one touching the wall (a small margin against rounding)?")
    # a box the lattice fills exactly, 9 disks wide and 7 rows tall, where rounding decides the last row
    fit = (1.0, 2.0, 1.0 + 18 * r, 2.0 + 2 * r + 6 * math.sqrt(3) * r)
    n_fit = len(_array(ex.hex_lattice(r, fit), what="hex_lattice in a box it fills exactly"))
    if n_fit != 4 * 9 + 3 * 8:
        return Result(False, f"in the box {tuple(round(c, 6) for c in fit)}, which 7 rows of 9 and 8 disks of radius {r} fill "
                             f"exactly (the last ones touching the walls), hex_lattice placed {n_fit} disks, expected "
                             f"{4 * 9 + 3 * 8}: does a row or a disk that just fits stay in, with a small margin "
                             f"against rounding?")
    phi = len(x) * math.pi * r * r / ((box[2] - box[0]) * (box[3] - box[1]))
    # a finite box loses a strip along its walls: at most about a diameter's worth on each side
    if not (HEX * (1 - 4 * r / 30.0) <= phi <= HEX + 1e-9):
        return Result(False, f"fraction {phi:.4f} in a 40 x 30 box, expected a little below {HEX:.4f}: does the "
                             f"lattice fill the box?")
    return Result(True, f"every interior disk touches 6: the hexagonal packing; fraction {phi:.4f} in the box "
                        f"(interior {HEX:.4f})")


def check_rsa(ex, rng):
    radius, L, seed = float(rng.uniform(0.4, 0.6)), 30.0, int(rng.integers(1 << 30))
    a = math.pi * radius ** 2 / L ** 2        # one attempt is this much dimensionless time
    attempts = int(round(100 / a))
    x, at = ex.rsa(radius, L, attempts, seed)
    x = _array(x)
    at = np.asarray(at, np.int64)
    if len(at) != len(x):
        return Result(False, f"{len(x)} disks but {len(at)} attempt indices: one index per kept disk")
    if np.any(np.diff(at) <= 0) or (len(at) and (at[0] < 0 or at[-1] >= attempts)):
        return Result(False, "accepted_at must increase, within 0 .. attempts - 1")
    pts = np.random.default_rng(seed).uniform(0.0, L, (attempts, 2))
    if not np.allclose(x, pts[at], atol=1e-12):
        k = int(np.argmax(np.abs(x - pts[at]).max(axis=1)))
        return Result(False, f"disk {k} is at {x[k].round(4).tolist()} but attempt {at[k]} drew "
                             f"{pts[at[k]].round(4).tolist()}: draw positions with rng.uniform(0, L, ...) from "
                             f"np.random.default_rng(seed), and keep a drawn position as it is")
    # more disks than even the hexagonal packing holds must overlap; said before any pair search,
    # which on such a cloud would list millions of pairs
    n_max = HEX * L * L / (math.pi * radius ** 2)
    if len(x) > n_max:
        return Result(False, f"{len(x)} disks of radius {radius:.3f} kept in a {L:g} x {L:g} square, more than the "
                             f"{n_max:.0f} the densest (hexagonal) packing holds: kept positions overlap; is every "
                             f"attempt tested against the disks kept before it, with the distance 2 r?")
    tree = cKDTree(np.mod(x, L), boxsize=L)
    near = tree.query_pairs(2 * radius * (1 - 1e-9))
    if near:
        # where the overlaps lie tells the slip: only across the edges, the periodic images are
        # missed (the distance or the cell indices not wrapped); inside the square too, the search
        # itself misses neighbours (cells narrower than a diameter, cells not visited)
        pairs = sorted(near)
        across = [np.any(np.abs(x[j] - x[i]) > L / 2) for i, j in pairs]
        i, j = pairs[int(np.argmin(across))] if not all(across) else pairs[0]
        raw = np.abs(x[j] - x[i])
        if all(across):
            why = (f"all {len(pairs)} overlapping pairs are across the periodic edges (e.g. raw separation "
                   f"{raw.round(3).tolist()}): is the distance taken with the minimum image, d - L round(d / L), "
                   f"and are the cell indices wrapped modulo the number of cells?")
        else:
            why = (f"{len(across) - sum(across)} of the {len(pairs)} overlapping pairs lie inside the square, away "
                   f"from the edges, so the search misses neighbours, not images: are the cells at least one "
                   f"diameter (2 r = {2 * radius:g}) wide, all 3 x 3 cells around the candidate searched, and the "
                   f"distance tested against 2 r?")
        return Result(False, f"disks {i} and {j} overlap by {2 * radius - np.linalg.norm(raw - L * np.round(raw / L)):.3g}, "
                             f"expected no overlap: {why}")
    # every rejected attempt must overlap a disk kept before it
    kept_before = np.searchsorted(at, np.arange(attempts), side="left")
    rejected = np.setdiff1d(np.arange(attempts), at)
    for k in rejected[:: max(1, len(rejected) // 4000)]:
        near = tree.query_ball_point(np.mod(pts[k], L), 2 * radius * (1 - 1e-9))
        if not any(q < kept_before[k] for q in near):
            return Result(False, f"attempt {k} at {pts[k].round(4).tolist()} overlaps no disk placed before it, "
                                 f"yet it was rejected: test each attempt against every disk kept so far")
    # the approach to saturation, phi(t) = phi_inf - A t^(-1/2)
    t = np.arange(1, attempts + 1) * a
    phi = np.searchsorted(at, np.arange(attempts), side="right") * a
    sel = t > 15
    slope, phi_inf = np.polyfit(t[sel] ** -0.5, phi[sel], 1)
    if not (abs(phi_inf - RSA_SATURATION) < 0.03 and phi[-1] < RSA_SATURATION + 0.005):
        return Result(False, f"fraction {phi[-1]:.3f} after t = 100, extrapolated (Feder's t^-1/2 law) to "
                             f"{phi_inf:.3f}, expected {RSA_SATURATION} ± 0.03")
    return Result(True, f"{len(x)} disks, fraction {phi[-1]:.3f} at t = 100; Feder's law extrapolates to "
                        f"{phi_inf:.3f} (published saturation {RSA_SATURATION})")


def _reference_polydisperse(radii, box, tries, seed, order):
    """The check's own random placement (cells of side 2 r_max hold the placed grains), grains taken
    in `order`; same draws as the exercise's contract. Returns (x, placed)."""
    x0, y0, x1, y1 = box
    draw = np.random.default_rng(seed)
    h = 2.0 * radii.max()
    cells, xs, placed = {}, [], []
    for k in order:
        r = radii[k]
        for _ in range(tries):
            p = draw.uniform((x0 + r, y0 + r), (x1 - r, y1 - r))
            cx, cy = int((p[0] - x0) // h), int((p[1] - y0) // h)
            free = True
            for q in (q for ox in (-1, 0, 1) for oy in (-1, 0, 1) for q in cells.get((cx + ox, cy + oy), ())):
                if math.hypot(p[0] - xs[q][0], p[1] - xs[q][1]) < r + radii[placed[q]]:
                    free = False
                    break
            if free:
                cells.setdefault((cx, cy), []).append(len(xs))
                xs.append(p)
                placed.append(int(k))
                break
    return np.array(xs, float).reshape(-1, 2), np.array(placed, np.int64)


def check_polydisperse(ex, rng):
    radii = rng.uniform(0.2, 1.0, 260)
    box = (0.0, 0.0, float(rng.uniform(18.0, 22.0)), float(rng.uniform(18.0, 22.0)))
    tries, seed = 60, int(rng.integers(1 << 30))
    out = ex.rsa_polydisperse(radii, box, tries, seed)
    if not (isinstance(out, tuple) and len(out) == 2):
        raise AssertionError("rsa_polydisperse must return a pair (x, placed)")
    x = _array(out[0])
    placed = np.asarray(out[1]).astype(np.int64).reshape(-1)
    if len(placed) != len(x) or (len(placed) and (placed.min() < 0 or placed.max() >= len(radii))) or \
            len(set(placed.tolist())) != len(placed):
        return Result(False, f"{len(x)} centres but placed = {placed[:6].tolist()}...: one index into radii per "
                             f"placed grain, each grain at most once")
    r = radii[placed]
    if np.any(np.diff(r) > 0):
        k = int(np.argmax(np.diff(r) > 0))
        return Result(False, f"grain {placed[k + 1]} (radius {r[k + 1]:.3f}) was placed after grain {placed[k]} "
                             f"(radius {r[k]:.3f}): expected the largest grains first (decreasing radii): the gaps "
                             f"left between big grains are what the small ones fill")
    out_of_box = _inside(x, r, box)
    if len(out_of_box):
        k = int(out_of_box[0])
        return Result(False, f"grain {placed[k]} (radius {r[k]:.3f}) at {x[k].round(3).tolist()} sticks out of the "
                             f"box {box}: expected each draw within a radius of the walls, "
                             f"rng.uniform((x0 + r, y0 + r), (x1 - r, y1 - r))")
    bad = _overlaps(x, r)
    if bad:
        i, j, ov = bad
        return Result(False, f"placed grains {placed[i]} and {placed[j]} overlap by {ov:.3g}, expected none: is a draw "
                             f"tested against every grain placed before it, with the sum of the two radii?")
    order = np.argsort(-radii, kind="stable")
    ref_x, ref_placed = _reference_polydisperse(radii, box, tries, seed, order)
    if len(ref_placed) != len(placed) or not np.array_equal(ref_placed, placed) or \
            not np.allclose(ref_x, x, atol=1e-9):
        k = next((k for k in range(min(len(placed), len(ref_placed)))
                  if placed[k] != ref_placed[k] or not np.allclose(x[k], ref_x[k], atol=1e-9)),
                 min(len(placed), len(ref_placed)))
        return Result(False, f"{len(placed)} grains placed, expected {len(ref_placed)} with these draws; the first "
                             f"difference is the {k}-th placed grain: does each grain get up to `tries` draws, one "
                             f"rng.uniform per draw from np.random.default_rng(seed), the first free one kept?")
    # what the order buys: the same draws in random order leave the big grains no room at the end
    phi = math.pi * np.sum(r ** 2) / ((box[2] - box[0]) * (box[3] - box[1]))
    _, shuffled = _reference_polydisperse(radii, box, tries, seed, np.random.default_rng(seed).permutation(len(radii)))
    phi_random = math.pi * np.sum(radii[shuffled] ** 2) / ((box[2] - box[0]) * (box[3] - box[1]))
    return Result(True, f"{len(placed)} of {len(radii)} grains placed, largest first: fraction {phi:.3f} (in random "
                        f"order {phi_random:.3f})")


def check_deposit(ex, rng):
    # closed-form landings
    xp = np.array([[0.0, 1.0], [3.0, 0.5]])
    rp = np.array([1.0, 0.5])
    cases = [(6.0, 0.5, 0.5, "on the floor, far from the pile"),
             (0.0, 1.0, 3.0, "straight on top of a disk: y_j + r + r_j"),
             (1.2, 0.6, 1.0 + math.sqrt(1.6 ** 2 - 1.2 ** 2), "on the flank of a disk: y_j + sqrt((r + r_j)^2 - dx^2)"),
             (2.2, 0.5, 0.5 + math.sqrt(1.0 - 0.8 ** 2), "on the flank of the smaller disk")]
    for xc, r, want, what in cases:
        got = ex.drop_height(xc, r, xp, rp)
        if not (math.isfinite(got) and abs(got - want) < 1e-9):
            return Result(False, f"a disk of radius {r} dropped at x = {xc} ({what}) stops at y = {got:.6g}, "
                                 f"expected {want:.6g}")
    got = ex.drop_height(0.5, 0.5, np.zeros((0, 2)), np.zeros(0))
    if abs(got - 0.5) > 1e-12:
        return Result(False, f"onto an empty floor a disk of radius 0.5 stops at y = {got}, expected 0.5")
    # a pile: no overlap, inside the walls, every grain resting on the floor or on a grain below
    radii = rng.uniform(0.3, 0.6, 200)
    width = 12.0
    x = _array(ex.deposit(radii, width, seed=int(rng.integers(1 << 30))), len(radii))
    bad = _overlaps(x, radii, tol=1e-7)
    if bad:
        return Result(False, f"in the pile, grains {bad[0]} and {bad[1]} overlap by {bad[2]:.3g}")
    if np.any(x[:, 0] - radii < -1e-9) or np.any(x[:, 0] + radii > width + 1e-9) or np.any(x[:, 1] - radii < -1e-9):
        return Result(False, "a grain of the pile is outside the container (0 <= x <= width, y >= 0)")
    tree = cKDTree(x)
    for k in range(len(radii)):
        if abs(x[k, 1] - radii[k]) < 1e-7:
            continue
        support = [j for j in tree.query_ball_point(x[k], radii[k] + radii.max() + 1e-6)
                   if j != k and x[j, 1] < x[k, 1] and
                   abs(np.linalg.norm(x[j] - x[k]) - radii[j] - radii[k]) < 1e-7]
        if not support:
            return Result(False, f"grain {k} at height {x[k, 1]:.3f} touches neither the floor nor a grain "
                                 f"below it: it floats. Is the landing height computed with the horizontal "
                                 f"offset, sqrt((r + r_j)^2 - dx^2)?")
    area = math.pi * np.sum(radii ** 2)
    top = float(np.max(x[:, 1] + radii))
    return Result(True, f"landing heights right; a sticky pile of {len(radii)} grains, fraction below its top "
                        f"{area / (width * top):.2f}: loose, grains stop at their first contact")


def _potential(p, r, x_pile, r_pile, width, k_n):
    """The check's own U and grad U (see contact_potential): weight 1, one spring per overlap."""
    gx, gy, springs = 0.0, 1.0, 0.0
    dx, dy = p[0] - x_pile[:, 0], p[1] - x_pile[:, 1]
    dist = np.hypot(dx, dy)
    for ddx, ddy, dd, rj in zip(dx[dist < r + r_pile], dy[dist < r + r_pile], dist[dist < r + r_pile],
                                r_pile[dist < r + r_pile]):
        delta = r + rj - dd
        springs += delta * delta
        gx -= k_n * delta * ddx / dd
        gy -= k_n * delta * ddy / dd
    for delta, (nx, ny) in ((r - p[1], (0.0, 1.0)), (r - p[0], (1.0, 0.0)), (p[0] + r - width, (-1.0, 0.0))):
        if delta > 0:                         # a floor or wall spring pushes along its inward normal
            springs += delta * delta
            gx -= k_n * delta * nx
            gy -= k_n * delta * ny
    return p[1] + 0.5 * k_n * springs, np.array([gx, gy])


def _landing(xc, r, x_pile, r_pile):
    """Where a disk dropped at xc first touches the floor or a pile disk (the check's own drop_height)."""
    y = r
    for (xj, yj), rj in zip(x_pile, r_pile):
        if abs(xc - xj) < r + rj:
            y = max(y, yj + math.sqrt((r + rj) ** 2 - (xc - xj) ** 2))
    return y


def _descend(p, r, x_pile, r_pile, width, k_n, tol=1e-9, max_steps=200_000):
    """The check's own steepest descent with relax's step 0.25 / k_n. Only the pile disks within 4 r
    of reach are looked at, chosen again every 50 steps: a step moves the grain by 0.25 |grad U| / k_n,
    a few hundredths of r, so 50 steps stay well within that reach."""
    p = np.array(p, float)
    for _ in range(max_steps // 50):
        near = np.hypot(*(x_pile - p).T) < r + r_pile + 4.0 * r
        xs, rs = x_pile[near], r_pile[near]
        for _ in range(50):
            _, g = _potential(p, r, xs, rs, width, k_n)
            if math.hypot(g[0], g[1]) < tol:
                return p
            p -= (0.25 / k_n) * g
    return p


def _is_minimum(p, r, x_pile, r_pile, width, k_n, tol):
    """|grad U| below tol and U no lower a small step away in any of 16 directions."""
    u, g = _potential(p, r, x_pile, r_pile, width, k_n)
    if math.hypot(g[0], g[1]) > tol:
        return False
    eps = 1e-4
    return all(_potential(p + eps * np.array([math.cos(a), math.sin(a)]), r, x_pile, r_pile, width, k_n)[0]
               >= u - 1e-12 for a in np.linspace(0.0, 2 * math.pi, 16, endpoint=False))


def check_relaxation(ex, rng):
    k_n = float(rng.uniform(60.0, 200.0))
    width = 10.0
    pile = np.array([[2.0, 1.0], [4.0 + float(rng.uniform(0.6, 1.4)), 1.0], [7.5, 0.6]])
    rp = np.array([1.0, 1.0, 0.6])
    # the energy and its gradient: free, on one disk, against the floor and a wall, in a corner of two disks
    gap = pile[1, 0] - pile[0, 0]
    points = [((8.5, 5.0), 0.5, "a grain touching nothing"),
              ((2.3, 2.0 + 0.9), 1.0, "a grain pressed into one pile disk"),
              ((0.45, 0.4), 0.5, "a grain pressed into the floor and the left wall"),
              ((9.6, 0.9), 0.5, "a grain pressed into the right wall and the floor"),
              ((pile[0, 0] + gap / 2, 1.0 + math.sqrt(max(4.0 - gap * gap / 4, 0.0)) - 0.05), 1.0,
               "a grain pressed between two pile disks")]
    for q, r, what in points:
        q = np.array(q) + rng.uniform(-0.02, 0.02, 2)
        out = ex.contact_potential(q, r, pile, rp, width, k_n)
        if not (isinstance(out, tuple) and len(out) == 2):
            raise AssertionError("contact_potential must return a pair (U, grad)")
        got_u, got_g = float(out[0]), np.asarray(out[1], float).reshape(-1)
        want_u, want_g = _potential(q, r, pile, rp, width, k_n)
        if got_g.shape != (2,) or not np.all(np.isfinite(got_g)) or not math.isfinite(got_u):
            return Result(False, f"contact_potential returned grad {got_g.tolist()}: expected 2 finite numbers")
        if abs(got_u - want_u) > 1e-9 * (1 + abs(want_u)) or np.max(np.abs(got_g - want_g)) > 1e-9 * (1 + k_n):
            push = want_g - np.array([0.0, 1.0])
            if np.allclose(got_g, np.array([0.0, 1.0]) - push, atol=1e-9 * k_n) and np.any(push != 0):
                why = ("the springs' term has the wrong sign: a spring pushes the grain out of the overlap, "
                       "so -grad U points away from what it overlaps")
            elif abs(got_u - want_u) < 1e-9 * (1 + abs(want_u)):
                why = "U is right but not its gradient: differentiate each spring term along its normal"
            else:
                why = ("the weight gives y; each overlap delta_n > 0, with a disk, the floor or a wall, adds "
                       "k_n delta_n^2 / 2")
            return Result(False, f"for {what} at {q.round(3).tolist()} (radius {r}, k_n = {k_n:.4g}), "
                                 f"contact_potential gives U = {got_u:.8g}, grad = {got_g.round(6).tolist()}; expected "
                                 f"U = {want_u:.8g}, grad = {want_g.round(6).tolist()}: {why}")
    # a grain landing on the flank of a disk slides down to where its weight and the springs balance
    starts = [(pile[0, 0] + float(rng.uniform(0.2, 0.8)), 1.0, "rolls into the groove between the two big disks"),
              (pile[0, 0] - float(rng.uniform(0.2, 0.6)), 0.8, "rolls into the corner of the left wall and the first disk"),
              (pile[2, 0] - float(rng.uniform(0.1, 0.3)), 0.35, "rolls into the groove between two disks of different size")]
    for xc, r, what in starts:
        start = np.array([xc, _landing(xc, r, pile, rp)])
        want = _descend(start, r, pile, rp, width, k_n)
        given = start.copy()
        got = np.asarray(ex.relax(given, r, pile, rp, width, k_n), float).reshape(-1)
        if got.shape != (2,) or not np.all(np.isfinite(got)):
            return Result(False, f"relax returned {got.tolist()}: expected a position, 2 finite numbers")
        if not np.array_equal(given, start):
            return Result(False, f"relax changed the array p it was given, from {start.round(4).tolist()} to "
                                 f"{given.round(4).tolist()}: the caller's start is not yours to move; work on a copy")
        slope = float(np.hypot(*_potential(got, r, pile, rp, width, k_n)[1]))
        if slope > 2e-9:
            return Result(False, f"a grain of radius {r} landing at {start.round(4).tolist()}, which {what}, stops at "
                                 f"{got.round(6).tolist()}, where |grad U| = {slope:.3g}, above tol = 1e-9: does the "
                                 f"stopping test take the length of the whole gradient, both components?")
        if np.max(np.abs(got - want)) > 1e-6:
            if np.max(np.abs(got - start)) < 1e-9:
                why = "it did not move: relax must walk downhill from the landing point until |grad U| < tol"
            elif _is_minimum(got, r, pile, rp, width, k_n, 1e-6):
                why = ("that is a minimum, but not the one the descent from this start reaches: is every step "
                       "p - (0.25 / k_n) grad U, from the given p?")
            else:
                why = (f"there |grad U| = {np.hypot(*_potential(got, r, pile, rp, width, k_n)[1]):.3g}, not a minimum: "
                       f"does the descent stop only when |grad U| < tol, and step against the gradient?")
            return Result(False, f"a grain of radius {r} landing at {start.round(4).tolist()}, which {what}, relaxes "
                                 f"to {got.round(6).tolist()}; expected {want.round(6).tolist()} (k_n = {k_n:.4g}): {why}")
    try:
        ex.relax(np.array([pile[0, 0] + 0.5, _landing(pile[0, 0] + 0.5, 1.0, pile, rp)]), 1.0, pile, rp,
                 width, k_n, 1e-9, 3)
    except RuntimeError:
        pass
    else:
        return Result(False, "relax returned after max_steps = 3 steps far from any minimum: raise RuntimeError "
                             "(with |grad U|) when max_steps steps do not reach tol")
    # the pile: each grain where the descent from its own landing point takes it, on the grains before it
    radii = rng.uniform(0.3, 0.6, 50)
    width, seed = float(rng.uniform(6.0, 8.0)), int(rng.integers(1 << 30))
    x = _array(ex.relaxed_deposit(radii, width, k_n, seed), len(radii))
    draw = np.random.default_rng(seed)
    sticky = np.zeros_like(x)                 # the same draws, each grain stopped where it lands
    for k, r in enumerate(radii):
        xc = draw.uniform(r, width - r)
        sticky[k] = xc, _landing(xc, r, sticky[:k], radii[:k])
        start = np.array([xc, _landing(xc, r, x[:k], radii[:k])])
        want = _descend(start, r, x[:k], radii[:k], width, k_n)
        if np.max(np.abs(x[k] - want)) > 1e-6:
            if np.max(np.abs(x[k] - start)) < 1e-9:
                why = "it stayed where it landed: relax each grain from its landing point"
            else:
                why = ("is each grain dropped at its own draw rng.uniform(r, width - r), in order, landing on the grains "
                       "placed before it (drop_height), then relaxed with those grains held fixed?")
            return Result(False, f"grain {k} (radius {r:.3f}) of the relaxed deposit is at {x[k].round(6).tolist()}; "
                                 f"dropped at x = {xc:.6f}, it lands at {start.round(6).tolist()} and relaxes to "
                                 f"{want.round(6).tolist()} (k_n = {k_n:.4g}): {why}")
    band = lambda y: float(np.sum(np.pi * radii ** 2 * ((y > 1.0) & (y < 3.0))) / (2.0 * width))
    return Result(True, f"each grain rests in the local minimum its descent reaches; between y = 1 and 3 the relaxed "
                        f"pile fills {band(x[:, 1]):.2f} of the area, the sticky one {band(sticky[:, 1]):.2f}")


def check_prediction(ex):
    # radii uniform on [0.4, 0.6]: E[r^2] = 0.4^2 + 0.4 * 0.2 + 0.2^2 / 3 (integrated), pitch 1.2
    lo, hi = 0.4, 0.6
    mean_r2 = (hi ** 3 - lo ** 3) / (3 * (hi - lo))
    want = math.pi * mean_r2 / (2 * hi) ** 2
    got = ex.predict_grid_fraction()
    hint = ("pi / 4 holds for equal disks; here the pitch is set by the largest grain, 1.2, and the mean "
            "grain is smaller" if isinstance(got, (int, float)) and abs(got - math.pi / 4) < 0.02 else
            "a grain's mean area over the area of a site, (largest diameter)^2")
    return close(got, want, abs_=0.03, what="your prediction of the grid's packing fraction over its sites",
                 hint=hint)


STAGES = [
    Stage("square grid", 2, check_grid, time_limit=30,
          description="grid_packing: pitch = largest diameter, no overlap"),
    Stage("hexagonal lattice", 2, check_hex, time_limit=30,
          description="hex_lattice: 6 touching neighbours, fraction 0.9069"),
    Stage("random sequential addition", 3, check_rsa, time_limit=120,
          description="rsa: kept when no overlap; saturation 0.547"),
    Stage("polydisperse placement", 2, check_polydisperse, time_limit=60,
          description="rsa_polydisperse: random placement of several sizes, largest first"),
    Stage("deposit", 3, check_deposit, time_limit=60,
          description="drop_height and deposit: grains stop on the floor or on the pile"),
    Stage("potential minimisation", 3, check_relaxation, time_limit=120,
          description="contact_potential, relax and relaxed_deposit: each grain slides into a local minimum"),
    Stage("prediction: grid fraction", 1, check_prediction, time_limit=20,
          description="predict_grid_fraction: how full a square grid of polydisperse grains is"),
]

WRONG = {
    "mean_pitch.py": ["square grid"],
    "square_rows.py": ["hexagonal lattice"],
    "overlapping_rsa.py": ["random sequential addition"],
    "no_wrap_rsa.py": ["random sequential addition"],
    "rsa_narrow_cells.py": ["random sequential addition"],
    "straight_on_top.py": ["deposit"],
    "smallest_first.py": ["polydisperse placement"],
    "rsa_box_edges.py": ["polydisperse placement"],
    "prediction_equal_disks.py": ["prediction: grid fraction"],
    "relax_stays_landed.py": ["potential minimisation"],
    "potential_no_walls.py": ["potential minimisation"],
    "springs_pull.py": ["potential minimisation"],
}
