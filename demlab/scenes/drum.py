"""A rotating drum (tambour tournant) half full of a small/large mixture: flow regimes and segregation.

A circular wall of radius R turns at omega (counter-clockwise); friction with its rim carries
the bed up until it avalanches back down the free surface. The regime is set by the Froude
number Fr = omega^2 R / g (centrifugal over gravitational acceleration): slumping at very low
Fr, a steady "rolling" flat surface from about 1e-4 to 1e-2, a curved "cascading" surface
above, cataracting and centrifuging towards Fr = 1 (Mellmann 2001). The dynamic angle of
repose, the slope of the flowing surface, grows with Fr.

The mixture (radii 0.35 and 0.7, equal areas) segregates radially: the small grains percolate
down through the flowing layer and gather in the core of the bed's circulation, the large
ones ride the surface and end at the periphery (the classic radial segregation of drums,
Khakhar et al. 1997). ``segregation_index`` measures it.

What to measure: ``dynamic_angle`` against Fr (not yet tested), and ``segregation_index`` rising
from about 0 (a mixed fill) as the drum turns (tests/test_scenes.py, over three seeds).
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import SceneError
from ..scene import Scene
from ..walls import Wall
from ._common import G, material, packed_scene, positive, run_settings

SMALL, LARGE = 0.35, 0.7   # the mixture: radii in ratio 2, equal areas of each (4 small per large)


def make_drum(radius: float = 10.0, froude: float = 0.01, fill: float = 0.5, mu: float = 0.5, mu_roll: float = 0.1,
              seed: int = 1, duration: float = 120.0) -> Scene:
    """A drum of `radius` (mean diameters) turning counter-clockwise at omega = sqrt(froude g / R),
    filled to the fraction `fill` of its area with the mixture, laid at rest at the bottom
    (deposit packer in the polygon inscribed in the circular segment)."""
    radius = positive(radius, "drum radius", "e.g. radius = 10 (grain diameters)")
    froude = positive(froude, "drum froude", "omega^2 R / g, e.g. froude = 0.01 (rolling regime)")
    fill = positive(fill, "drum fill", "a fraction of the drum's area, e.g. fill = 0.5")
    if fill >= 0.9:
        raise SceneError(f"drum fill = {fill:g} leaves no free surface; fix: fill < 0.9")
    if froude >= 1.0:
        raise SceneError(f"drum froude = {froude:g}: at Fr >= 1 the bed centrifuges onto the rim; fix: froude < 1")
    omega = math.sqrt(froude * G / radius)
    # the chord at height h below which the circular segment holds `fill` of the disk's area
    h = _fill_height(radius, fill)
    inner = radius - 1e-3                          # the polygon lies inside the rim
    mean_area = math.pi * (0.8 * SMALL ** 2 + 0.2 * LARGE ** 2)
    n = max(2, int(round(0.8 * fill * math.pi * radius ** 2 / mean_area)))
    # a taller container than the segment, so that n grains always fit: they stop near h
    top = min(h + 2.0, 0.9 * radius)
    w = math.sqrt(radius ** 2 - top ** 2) - 1e-3
    ang = np.linspace(math.atan2(top, -w) - 2 * math.pi, math.atan2(top, w), 64)
    poly = np.column_stack([inner * np.cos(ang), inner * np.sin(ang)])
    packing = dict(n=n, radius=[[SMALL, 0.8], [LARGE, 0.2]], container=[list(p) for p in poly.tolist()],
                   seed=int(seed))
    walls = [Wall.circle((0.0, 0.0), radius, inside=True, angular_velocity=omega)]
    return packed_scene("deposit", packing, contact=material(mu, mu_roll), walls=walls,
                        run=run_settings(duration), name="drum")


def _fill_height(radius: float, fill: float) -> float:
    """Height h (from the centre) of the chord that cuts `fill` of the disk's area below it."""
    lo, hi = -radius, radius
    for _ in range(60):
        h = 0.5 * (lo + hi)
        phi = 2.0 * math.acos(-h / radius)            # angle of the segment below the chord
        if 0.5 * radius ** 2 * (phi - math.sin(phi)) / (math.pi * radius ** 2) < fill:
            lo = h
        else:
            hi = h
    return 0.5 * (lo + hi)


def froude(scene: Scene) -> float:
    """omega^2 R / g of the scene's drum (its first circular wall)."""
    drum = _drum(scene)
    return drum.angular_velocity ** 2 * drum.radius / float(np.hypot(*scene.run.gravity))


def _drum(scene: Scene) -> Wall:
    for w in scene.walls:
        if w.kind == "circle" and w.inside:
            return w
    raise SceneError("this scene has no drum (a circular wall with inside = true); fix: build it with make_drum")


def dynamic_angle(x, r, radius: float, band: float = 0.6) -> float:
    """Slope of the free surface in degrees (positive: rising towards +x, the side a
    counter-clockwise drum lifts): a line fitted to the top of the highest grain in each
    1-diameter column, over the central `band` of the surface's width."""
    x, r = np.asarray(x), np.asarray(r)
    top = x[:, 1] + r
    lo, hi = x[:, 0].min(), x[:, 0].max()
    mid, half = 0.5 * (lo + hi), 0.5 * band * (hi - lo)
    edges = np.arange(mid - half, mid + half + 1e-9, 1.0)
    cx, cy = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (x[:, 0] >= a) & (x[:, 0] < b)
        if sel.any():
            cx.append(0.5 * (a + b))
            cy.append(float(top[sel].max()))
    if len(cx) < 3:
        raise SceneError("dynamic_angle: fewer than 3 surface columns; fix: a larger drum or a fuller one")
    return math.degrees(math.atan(np.polyfit(cx, cy, 1)[0]))


def segregation_index(x, r) -> float:
    """Radial segregation: (mean distance of the large grains from the bed's centroid minus that of
    the small ones) / mean diameter. About 0 for a mixed bed; positive when the small grains form a
    core and the large ones the periphery."""
    x, r = np.asarray(x), np.asarray(r)
    cut = 0.5 * (SMALL + LARGE)
    big, small = r > cut, r <= cut
    if not big.any() or not small.any():
        raise SceneError("segregation_index: needs both small and large grains (the drum's mixture)")
    centre = np.average(x, axis=0, weights=r ** 2)
    dist = np.hypot(*(x - centre).T)
    return float((dist[big].mean() - dist[small].mean()) / (2.0 * float(np.mean(r))))
