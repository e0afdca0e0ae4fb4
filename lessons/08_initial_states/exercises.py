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
    raise NotImplementedError("a square lattice whose pitch fits the largest grain")


def hex_lattice(radius, box):
    """Equal disks of this radius on the hexagonal (triangular) lattice, as many as fit in the box
    [x0, y0, x1, y1] (every disk inside it): rows sqrt(3) r apart, every other row shifted by r.

    Returns x (n, 2).
    """
    x0, y0, x1, y1 = box
    r = float(radius)
    raise NotImplementedError("rows of touching disks, every other row shifted by a radius")


def rsa(radius, L, attempts, seed=0):
    """Random sequential addition of equal disks in a periodic square of side L.

    Draw `attempts` uniform positions one after the other (rng = np.random.default_rng(seed)); keep a
    position when the disk overlaps no disk kept so far, the distance taken across the periodic
    edges (minimum image). Returns (x, accepted_at): x (n, 2) the kept centres in the order kept,
    accepted_at (n,) the index of the attempt that placed each one.
    """
    rng = np.random.default_rng(seed)
    raise NotImplementedError("accept a random position when it overlaps no disk accepted before, distances taken across the periodic edges")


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
    raise NotImplementedError("the big grains are the hard ones to fit: place them while the box is empty, then fill the gaps with smaller ones")


def drop_height(xc, r, x_pile, r_pile):
    """A disk of radius r falls straight down at abscissa xc onto a floor at y = 0 and a pile of
    disks (centres x_pile (m, 2), radii r_pile (m,)). Return the height of its centre when it first
    touches the floor or a pile disk (it stops there: no rolling).
    """
    x_pile = np.asarray(x_pile, float).reshape(-1, 2)
    r_pile = np.asarray(r_pile, float)
    raise NotImplementedError("a falling disk stops at the first obstacle below it: the floor or a disk of the pile")


def deposit(radii, width, seed=0):
    """Build a pile in a container 0 <= x <= width by dropping the grains one by one, in the given
    order, at a random abscissa (uniform in [r, width - r], rng = np.random.default_rng(seed)),
    each stopping where drop_height says. Returns x (n, 2).
    """
    rng = np.random.default_rng(seed)
    radii = np.asarray(radii, float)
    raise NotImplementedError("drop the grains one by one, at random abscissas")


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
    raise NotImplementedError("the grain's weight and one normal spring per overlap, with the pile disks, the floor and both walls")


def relax(p, r, x_pile, r_pile, width, k_n, tol=1e-9, max_steps=100_000):
    """The lecture's local potential minimisation: from p (2,), move the grain by steepest descent
    of contact_potential, p <- p - (0.25 / k_n) grad U, the pile held fixed, until |grad U| < tol.
    (The step is a quarter of 1 / k_n: a descent with a fixed step diverges when it exceeds
    2 / (largest curvature of U), about 2 / (n k_n) with n contacts.)

    Returns the final p (2,). Raise RuntimeError, with |grad U|, when max_steps steps do not reach tol.
    """
    raise NotImplementedError("walk downhill on the potential, a small fixed step at a time, until the slope vanishes")


def relaxed_deposit(radii, width, k_n, seed=0):
    """deposit's pile, each grain relaxed: dropped at a random abscissa (one rng.uniform(r, width - r)
    per grain, in the given order, rng = np.random.default_rng(seed)), landing where drop_height says
    on the grains placed before it, then relaxed from there into its local minimum, those grains
    held fixed. Returns x (n, 2).
    """
    rng = np.random.default_rng(seed)
    radii = np.asarray(radii, float)
    raise NotImplementedError("deposit's pile, where each grain, once landed, slides downhill to rest before the next one falls")


def predict_grid_fraction():
    """Your prediction, written before you run the notebook's "square grid" cell: grains of radii
    drawn uniformly between 0.4 and 0.6 placed by grid_packing (pitch: the largest diameter, 1.2).
    What packing fraction do they reach over the sites they occupy (grain area / site area)?
    Return that fraction, a number."""
    raise NotImplementedError("each grain sits alone in a square site; compare a typical grain's area with a site's")
