"""Lesson 8 -- initial states (génération d'un état initial).

A simulation starts from grains that do not overlap. The lecture's geometric methods, simplest first:

- a fixed grid (grille fixe): one grain per site, pitch = the largest diameter: cheap, loose;
- the hexagonal lattice: equal disks, each touching 6 others: the densest packing in 2D,
  pi / (2 sqrt 3) = 0.9069;
- random placement (mise en place aléatoire, random sequential addition): draw a position, keep it
  if the grain overlaps no grain already placed; it saturates at 0.547 for equal disks; with
  several sizes, the largest first, the small ones filling the gaps left between them;
- potential minimisation (minimisation de potentiel): drop each grain from above onto the pile,
  where it stops at its first contact, or, the lecture's local variant, where it then relaxes by a
  descent method into the local minimum of its potential energy.

Densities here are packing fractions: grain area over container area.
"""
import math

import numpy as np


def grid_packing(r, box):
    """Place grains of radii r (any sizes) on a square grid of pitch = the largest diameter, filling
    the box [x0, y0, x1, y1] row by row from the bottom left (grain k on the k-th site).

    Returns x (n, 2). Raise ValueError when the box has fewer sites than grains.
    """
    r = np.asarray(r, float)
    x0, y0, x1, y1 = box
    # HINT: a square lattice whose pitch fits the largest grain
    # HINT 2: the pitch is the largest diameter; the first site sits half a pitch from the walls
    # HINT 3: pitch d = 2 max(r); sites at x0 + d/2 + a d (a = 0, 1, ... while the site fits), same in y.
    ### BEGIN SOLUTION
    d = 2.0 * r.max()
    nx = int(math.floor((x1 - x0) / d + 1e-12))
    ny = int(math.floor((y1 - y0) / d + 1e-12))
    if nx * ny < len(r):
        raise ValueError(f"the box holds {nx} x {ny} = {nx * ny} sites of pitch {d:g}, fewer than the "
                         f"{len(r)} grains; fix: a larger box, or fewer grains")
    k = np.arange(len(r))
    return np.stack([x0 + d / 2 + (k % nx) * d, y0 + d / 2 + (k // nx) * d], axis=1)
    ### END SOLUTION


def hex_lattice(radius, box):
    """Equal disks of this radius on the hexagonal (triangular) lattice, as many as fit in the box
    [x0, y0, x1, y1] (every disk inside it): rows sqrt(3) r apart, every other row shifted by r.

    Returns x (n, 2).
    """
    x0, y0, x1, y1 = box
    r = float(radius)
    # HINT: rows of touching disks, every other row shifted by a radius
    # HINT 2: rows sqrt(3) r apart; keep every disk inside the box
    # HINT 3: row k sits at y = y0 + r + k sqrt(3) r; odd rows start at x0 + 2 r, even ones at x0 + r; keep the centres within r of no wall.
    ### BEGIN SOLUTION
    pts = []
    k = 0
    while y0 + r + k * math.sqrt(3) * r <= y1 - r + 1e-12:
        y = y0 + r + k * math.sqrt(3) * r
        xs = np.arange(x0 + r + (k % 2) * r, x1 - r + 1e-12, 2 * r)
        pts.extend((xx, y) for xx in xs)
        k += 1
    return np.array(pts, float).reshape(-1, 2)
    ### END SOLUTION


def rsa(radius, L, attempts, seed=0):
    """Random sequential addition of equal disks in a periodic square of side L.

    Draw `attempts` uniform positions one after the other (rng = np.random.default_rng(seed)); keep a
    position when the disk overlaps no disk kept so far, the distance taken across the periodic
    edges (minimum image). Returns (x, accepted_at): x (n, 2) the kept centres in the order kept,
    accepted_at (n,) the index of the attempt that placed each one.
    """
    rng = np.random.default_rng(seed)
    # HINT: accept a random position when it overlaps no disk accepted before, distances taken across the periodic edges
    # HINT 2: the minimum image d - L round(d / L); to go fast, cells at least one diameter wide
    # HINT 3: draw all positions at once; for speed keep the placed disks in square cells of side >= 2 r (a dict), and test a candidate only against the 3 x 3 cells around it, wrapping the cell indices (modulo) and the distances (d - L round(d / L)).
    ### BEGIN SOLUTION
    pts = rng.uniform(0.0, L, (attempts, 2))
    m = max(1, int(L // (2.0 * radius)))      # cells per side, each at least one diameter wide
    h = L / m
    cells = {}
    kept, at = [], []
    d2min = (2.0 * radius) ** 2
    for k in range(attempts):
        px, py = pts[k]
        cx, cy = int(px // h) % m, int(py // h) % m
        ok = True
        for ox in (-1, 0, 1):
            for oy in (-1, 0, 1):
                for q in cells.get(((cx + ox) % m, (cy + oy) % m), ()):
                    dx = px - kept[q][0]
                    dy = py - kept[q][1]
                    dx -= L * round(dx / L)
                    dy -= L * round(dy / L)
                    if dx * dx + dy * dy < d2min:
                        ok = False
                        break
                if not ok:
                    break
            if not ok:
                break
        if ok:
            cells.setdefault((cx, cy), []).append(len(kept))
            kept.append((px, py))
            at.append(k)
    return np.array(kept, float).reshape(-1, 2), np.array(at, np.int64)
    ### END SOLUTION


def rsa_polydisperse(radii, box, tries, seed=0):
    """Random placement (mise en place aléatoire) of a polydisperse sample in a box with walls,
    the largest grains first.

    radii (n,): the grains; box [x0, y0, x1, y1]. Take the grains in decreasing size (ties in their
    given order: np.argsort(-radii, kind="stable")). For each, draw up to `tries` positions one at
    a time, rng.uniform((x0 + r, y0 + r), (x1 - r, y1 - r)) with rng = np.random.default_rng(seed),
    and keep the first where it overlaps no grain placed so far; a grain that finds no room in
    `tries` draws is left out. Returns (x, placed): x (m, 2) the centres of the placed grains in the
    order placed, placed (m,) their indices in radii.
    """
    radii = np.asarray(radii, float)
    x0, y0, x1, y1 = box
    rng = np.random.default_rng(seed)
    # HINT: the big grains are the hard ones to fit: place them while the box is empty, then fill the gaps with smaller ones
    # HINT 2: sort by decreasing radius; each draw keeps the grain inside the box; a draw is accepted when the grain overlaps no grain placed before
    # HINT 3: for k in np.argsort(-radii, kind="stable"): up to `tries` times p = rng.uniform((x0 + r, y0 + r), (x1 - r, y1 - r)); accept when every |p - x_j| >= r + r_j over the placed j (numpy on the placed arrays).
    ### BEGIN SOLUTION
    xs, rs, placed = np.zeros((len(radii), 2)), np.zeros(len(radii)), []
    for k in np.argsort(-radii, kind="stable"):
        r = radii[k]
        m = len(placed)
        for _ in range(tries):
            p = rng.uniform((x0 + r, y0 + r), (x1 - r, y1 - r))
            d = xs[:m] - p
            if np.all(np.einsum("ij,ij->i", d, d) >= (rs[:m] + r) ** 2):
                xs[m], rs[m] = p, r
                placed.append(int(k))
                break
    return xs[:len(placed)].copy(), np.array(placed, np.int64)
    ### END SOLUTION


def drop_height(xc, r, x_pile, r_pile):
    """A disk of radius r falls straight down at abscissa xc onto a floor at y = 0 and a pile of
    disks (centres x_pile (m, 2), radii r_pile (m,)). Return the height of its centre when it first
    touches the floor or a pile disk (it stops there: no rolling).
    """
    x_pile = np.asarray(x_pile, float).reshape(-1, 2)
    r_pile = np.asarray(r_pile, float)
    # HINT: a falling disk stops at the first obstacle below it: the floor or a disk of the pile
    # HINT 2: touching disk j their centres are r + r_j apart; with the horizontal offset known, Pythagoras gives the height
    # HINT 3: on the floor: y = r. On pile disk j, when |xc - x_j| < r + r_j: y = y_j + sqrt((r + r_j)^2 - (xc - x_j)^2). It stops at the highest of these.
    ### BEGIN SOLUTION
    y = r
    dx = xc - x_pile[:, 0]
    s = r + r_pile
    hit = np.abs(dx) < s
    if np.any(hit):
        y = max(y, float(np.max(x_pile[hit, 1] + np.sqrt(s[hit] ** 2 - dx[hit] ** 2))))
    return float(y)
    ### END SOLUTION


def deposit(radii, width, seed=0):
    """Build a pile in a container 0 <= x <= width by dropping the grains one by one, in the given
    order, at a random abscissa (uniform in [r, width - r], rng = np.random.default_rng(seed)),
    each stopping where drop_height says. Returns x (n, 2).
    """
    rng = np.random.default_rng(seed)
    radii = np.asarray(radii, float)
    # HINT: drop the grains one by one, at random abscissas
    # HINT 2: each one lands, with drop_height, on those already placed
    # HINT 3: one rng.uniform(r, width - r) per grain, in order; drop_height against the grains already placed.
    ### BEGIN SOLUTION
    x = np.zeros((len(radii), 2))
    for k, r in enumerate(radii):
        xc = rng.uniform(r, width - r)
        x[k] = xc, drop_height(xc, r, x[:k], radii[:k])
    return x
    ### END SOLUTION


def contact_potential(p, r, x_pile, r_pile, width, k_n):
    """The potential energy of one grain of radius r at p = (x, y) (2,), and its gradient (2,):
    U = y + (k_n / 2) sum delta_n^2, its weight m g = 1 for every grain, and a normal spring of
    stiffness k_n (per unit weight) on each overlap delta_n > 0 (no term where delta_n <= 0) with
    the pile disks (centres x_pile (m, 2), radii r_pile (m,)), the floor y = 0 and the walls x = 0
    and x = width. -grad U is the net force on the grain: its weight and the springs' pushes.

    Returns (U, grad): a float and an array (2,).
    """
    x_pile = np.asarray(x_pile, float).reshape(-1, 2)
    r_pile = np.asarray(r_pile, float)
    # HINT: the grain's weight and one normal spring per overlap, with the pile disks, the floor and both walls
    # HINT 2: a disk overlaps the grain by delta_n = r + r_j - |p - x_j| when that is positive; the floor by r - y, the walls by r - x and x + r - width
    # HINT 3: grad U = (0, 1) - k_n sum_j delta_j (p - x_j) / |p - x_j| + k_n (delta_right - delta_left, -delta_floor).
    ### BEGIN SOLUTION
    p = np.asarray(p, float)
    d = p - x_pile
    dist = np.sqrt(np.einsum("ij,ij->i", d, d))
    delta = np.maximum(0.0, r + r_pile - dist)
    floor, left, right = max(0.0, r - p[1]), max(0.0, r - p[0]), max(0.0, p[0] + r - width)
    energy = p[1] + 0.5 * k_n * (np.sum(delta ** 2) + floor ** 2 + left ** 2 + right ** 2)
    on = delta > 0
    grad = np.array([0.0, 1.0]) - k_n * np.sum((delta[on] / dist[on])[:, None] * d[on], axis=0)
    grad += k_n * np.array([right - left, -floor])
    return float(energy), grad
    ### END SOLUTION


def relax(p, r, x_pile, r_pile, width, k_n, tol=1e-9, max_steps=100_000):
    """The lecture's local potential minimisation: from p (2,), move the grain by steepest descent
    of contact_potential, p <- p - (0.25 / k_n) grad U, the pile held fixed, until |grad U| < tol.
    (The step is a quarter of 1 / k_n: a descent with a fixed step diverges when it exceeds
    2 / (largest curvature of U), about 2 / (n k_n) with n contacts.)

    Returns the final p (2,). Raise RuntimeError, with |grad U|, when max_steps steps do not reach tol.
    """
    # HINT: walk downhill on the potential, a small fixed step at a time, until the slope vanishes
    # HINT 2: each step moves p against the gradient of contact_potential, by 0.25 / k_n times it
    # HINT 3: p = p - (0.25 / k_n) grad, with grad from contact_potential at the current p; stop when hypot(grad) < tol.
    ### BEGIN SOLUTION
    p = np.array(p, float)
    step = 0.25 / k_n
    for _ in range(max_steps):
        _, grad = contact_potential(p, r, x_pile, r_pile, width, k_n)
        if math.hypot(grad[0], grad[1]) < tol:
            return p
        p -= step * grad
    raise RuntimeError(f"relax: |grad U| = {math.hypot(grad[0], grad[1]):.3g} after {max_steps} steps, above "
                       f"tol = {tol:g}")
    ### END SOLUTION


def relaxed_deposit(radii, width, k_n, seed=0):
    """deposit's pile, each grain relaxed: dropped at a random abscissa (one rng.uniform(r, width - r)
    per grain, in the given order, rng = np.random.default_rng(seed)), landing where drop_height says
    on the grains placed before it, then relaxed from there into its local minimum, those grains
    held fixed. Returns x (n, 2).
    """
    rng = np.random.default_rng(seed)
    radii = np.asarray(radii, float)
    # HINT: deposit's pile, where each grain, once landed, slides downhill to rest before the next one falls
    # HINT 2: the landing point of drop_height is the start of relax, the grains already placed its fixed pile
    # HINT 3: per grain: xc = rng.uniform(r, width - r); x[k] = relax((xc, drop_height(xc, r, x[:k], radii[:k])), r, x[:k], radii[:k], width, k_n).
    ### BEGIN SOLUTION
    x = np.zeros((len(radii), 2))
    for k, r in enumerate(radii):
        xc = rng.uniform(r, width - r)
        x[k] = relax((xc, drop_height(xc, r, x[:k], radii[:k])), r, x[:k], radii[:k], width, k_n)
    return x
    ### END SOLUTION


def predict_grid_fraction():
    """Your prediction, written before you run the notebook's "square grid" cell: grains of radii
    drawn uniformly between 0.4 and 0.6 placed by grid_packing (pitch: the largest diameter, 1.2).
    What packing fraction do they reach over the sites they occupy (grain area / site area)?
    Return that fraction, a number."""
    # HINT: each grain sits alone in a square site; compare a typical grain's area with a site's
    # HINT 2: the site is the largest diameter squared; a grain's mean area is pi times the mean of r^2
    # HINT 3: phi = pi <r^2> / (2 r_max)^2, with <r^2> = <r>^2 + var(r) for a uniform radius.
    ### BEGIN SOLUTION
    # <r^2> = 0.5^2 + 0.2^2 / 12 = 0.2533 (a uniform radius), a site 1.2^2: pi 0.2533 / 1.44
    return 0.553
    ### END SOLUTION
