"""Shared pieces of the engine tests (no tests here): independent references and scene builders.

Everything in this file is plain numpy/scipy, written without demlab's own helpers, so that the
engine is checked against code that shares nothing with it.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from demlab import Contact, Run, Scene, Wall

# The physics most engine tests share (friction, restitution, no walls, no gravity): one compiled
# engine per broad phase serves them all. BIG: the pair capacity of the first engine built, so
# that later scenes (and a grown list) fit in the pooled engine without compiling another.
FRICTION = Contact(kn=1.0e4, restitution=0.5, kt=2.0e3, mu=0.4)
BIG = 4096


def friction_scene(x, r, v=None, omega=None, contact=FRICTION, density=1.0, **run):
    return Scene(x=x, r=r, v=v, omega=omega, density=density, contact=contact, run=Run(**run))


def touching_pairs(x, r):
    """Pairs (i < j) with |x_i - x_j| < r_i + r_j, by scipy's k-d tree: the reference contact set."""
    tree = cKDTree(x)
    cand = tree.query_pairs(2.0 * float(r.max()), output_type="ndarray")
    if len(cand) == 0:
        return set()
    i, j = np.minimum(cand[:, 0], cand[:, 1]), np.maximum(cand[:, 0], cand[:, 1])
    gap = np.linalg.norm(x[j] - x[i], axis=1) - r[i] - r[j]
    return {(int(a), int(b)) for a, b in zip(i[gap < 0], j[gap < 0])}


def as_set(pairs):
    return {(int(min(a, b)), int(max(a, b))) for a, b in np.asarray(pairs).reshape(-1, 2)}


def relaxed_packing(r, fraction, seed, max_overlap=0.02, squeeze=0.985):
    """A dense disordered packing of disks of radii r at about the given packing fraction, in a
    square box from the origin: random centres, then overlaps relaxed by pushing every overlapping
    pair apart, until the largest overlap is below max_overlap x the
    smaller radius. Finally centres are drawn towards the box centre by `squeeze` so that most
    near contacts become (small) overlaps: a packing with many contacts, all within tolerance."""
    rng = np.random.default_rng(seed)
    r = np.asarray(r, float)
    n, r_min, r_max = len(r), float(r.min()), float(r.max())
    side = math.sqrt(math.pi * np.sum(r ** 2) / fraction)
    x = rng.uniform(r_max, side - r_max, (n, 2))
    for _ in range(2000):
        tree = cKDTree(x)
        p = tree.query_pairs(2.0 * r_max, output_type="ndarray")
        d = x[p[:, 1]] - x[p[:, 0]]
        dist = np.linalg.norm(d, axis=1)
        ov = r[p[:, 0]] + r[p[:, 1]] - dist
        hit = ov > 0
        if not hit.any() or ov[hit].max() < 1e-3 * r_min:
            break
        p, d, dist, ov = p[hit], d[hit], dist[hit], ov[hit]
        push = 0.5 * (ov / dist)[:, None] * d
        np.add.at(x, p[:, 0], -push)
        np.add.at(x, p[:, 1], push)
        x = np.clip(x, r[:, None], side - r[:, None])     # each centre at least its radius inside
    c = np.array([side / 2, side / 2])
    x = c + squeeze * (x - c)
    # keep the worst overlap within max_overlap by relaxing once more if the squeeze went too far
    for _ in range(200):
        tree = cKDTree(x)
        p = tree.query_pairs(2.0 * r_max, output_type="ndarray")
        dist = np.linalg.norm(x[p[:, 1]] - x[p[:, 0]], axis=1)
        rel = (r[p[:, 0]] + r[p[:, 1]] - dist) / np.minimum(r[p[:, 0]], r[p[:, 1]])
        bad = rel > max_overlap
        if not bad.any():
            break
        q = p[bad]
        d = x[q[:, 1]] - x[q[:, 0]]
        dd = np.linalg.norm(d, axis=1)
        push = 0.5 * ((rel[bad] - 0.5 * max_overlap) * np.minimum(r[q[:, 0]], r[q[:, 1]]) / dd)[:, None] * d
        np.add.at(x, q[:, 0], -push)
        np.add.at(x, q[:, 1], push)
    return x, r, side


def moving_packing(n=150, seed=7, speed=0.05, spin=0.3):
    """n disks, radii uniform in [0.3, 0.6], packed to phi ~ 0.8 with small random velocities and
    spins: a few hundred contacts, friction springs loaded, the list rebuilt as it moves (with no
    walls it slowly expands: keep runs to a few hundred steps)."""
    rng = np.random.default_rng(seed)
    x, r, _ = relaxed_packing(rng.uniform(0.3, 0.6, n), 0.8, seed=seed)
    return x, r, rng.normal(0.0, speed, (n, 2)), rng.normal(0.0, spin, n)


def box(x0, y0, x1, y1):
    """Four line walls enclosing [x0, x1] x [y0, y1] (floor, ceiling, left, right), normals inward."""
    return [Wall.line((x0, y0), (0.0, 1.0)), Wall.line((x0, y1), (0.0, -1.0)),
            Wall.line((x0, y0), (1.0, 0.0)), Wall.line((x1, y0), (-1.0, 0.0))]


def zeta_of(e):
    """Damping ratio of a linear spring-dashpot with restitution e (docs/contact_laws.md)."""
    le = math.log(e)
    return -le / math.sqrt(math.pi ** 2 + le ** 2)


def restitution_of(zeta):
    return math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta ** 2))


def box_scene(x, r, v=None, contact=None, side=20.0, **run):
    """Grains in a square box of 4 line walls, frictionless, no gravity (the 'gas' physics)."""
    return Scene(x=x, r=r, v=v, contact=contact if contact is not None else Contact(kn=1.0e4, restitution=1.0),
                 walls=box(0.0, 0.0, side, side), run=Run(**run))


def random_gas(n, side, seed, r_min=0.3, r_max=0.5, speed=1.0):
    """n disks at random non-overlapping places in the box [0, side]^2, random velocities."""
    rng = np.random.default_rng(seed)
    r = rng.uniform(r_min, r_max, n)
    x = np.zeros((n, 2))
    k = 0
    while k < n:
        p = rng.uniform(r[k] + 0.01, side - r[k] - 0.01, 2)
        if k == 0 or np.all(np.linalg.norm(x[:k] - p, axis=1) > r[:k] + r[k] + 0.01):
            x[k] = p
            k += 1
    return x, r, rng.normal(0.0, speed, (n, 2))
