"""A conveyor belt (tapis roulant), and a belt-driven drum that segregates a mixture.

Walls in demlab move at constant velocity: the wall's geometry is translated by v t. A line
moving along itself is therefore a belt: its geometry does not change, but its surface moves,
and friction drags the grains along. (A rotating drum needs a wall whose velocity turns, which
constant-velocity walls cannot give; the belt-driven box below is its unrolled analogue.)

- make_conveyor: grains dropped on a belt are carried at the belt's speed once friction has
  brought them up to it (with rolling resistance; a lone disk without it rolls at V/3).
- make_drum: a box whose floor is a belt moving towards one end wall. Grains are dragged
  along the floor, pile against the far wall, and avalanche back along the free surface: the
  steady "rolling" circulation of a half-filled rotating drum, belt for drum wall. A mixture of
  small and large grains segregates in it as in a drum: the small grains percolate down through
  the flowing layer into the core, the large ones ride the surface to the foot of the slope.
"""
from __future__ import annotations

import numpy as np

from ..errors import SceneError
from ..scene import Scene
from ..walls import Wall
from ._common import RADIUS, grains_for, material, packed_scene, positive, run_settings

SMALL, LARGE = 0.35, 0.7   # the drum's mixture: radii in ratio 2, equal areas of each


def make_conveyor(speed: float = 2.0, length: float = 20.0, height: float = 2.0, n: int | None = None,
                  mu: float = 0.5, mu_roll: float = 0.3, seed: int = 1, duration: float = 4.0) -> Scene:
    """A layer `length` x `height` of grains resting on a belt moving at `speed` (to +x).

    Round grains without rolling resistance roll on a belt instead of riding it (a lone disk
    ends at a third of the belt's speed, v + omega r = V with r omega = 2 v); rolling resistance
    (default mu_roll = 0.3) locks them, so the layer travels at the belt's speed as on a real
    conveyor."""
    speed = positive(speed, "conveyor speed", "a belt speed, e.g. 2 (grain diameters per time unit)")
    length = positive(length, "conveyor length", "e.g. 20")
    height = positive(height, "conveyor height", "e.g. 2")
    n = grains_for(length * height) if n is None else int(n)
    packing = dict(n=n, radius=list(RADIUS), box=[0.0, 0.0, length, round(1.6 * height + 4.0, 6)], seed=int(seed))
    belt = Wall.line((0.0, 0.0), (0.0, 1.0), velocity=(speed, 0.0))
    return packed_scene("deposit", packing, contact=material(mu, mu_roll), walls=[belt],
                        run=run_settings(duration), name="conveyor")


def make_drum(speed: float = 3.0, length: float = 30.0, height: float = 9.0, n: int | None = None,
              mu: float = 0.5, seed: int = 1, duration: float = 40.0) -> Scene:
    """A box `length` long, filled to about `height` with a small/large mixture (radii 0.35 and
    0.7, equal areas), whose floor is a belt moving at `speed` towards the right wall."""
    speed = positive(speed, "drum speed", "a belt speed, e.g. 3 (grain diameters per time unit)")
    length = positive(length, "drum length", "e.g. 30")
    height = positive(height, "drum height", "e.g. 9")
    if height >= length:
        raise SceneError(f"drum height = {height:g} >= length = {length:g}; fix: a long, shallow box")
    # equal areas of small and large grains: 4 small ones for each large one
    mix = [[SMALL, 0.8], [LARGE, 0.2]]
    mean_area = np.pi * (0.8 * SMALL ** 2 + 0.2 * LARGE ** 2)
    n = max(2, int(round(0.78 * length * height / mean_area))) if n is None else int(n)
    packing = dict(n=n, radius=mix, box=[0.0, 0.0, length, round(1.6 * height + 4.0, 6)], seed=int(seed))
    walls = [Wall.line((0.0, 0.0), (0.0, 1.0), velocity=(speed, 0.0)),     # the belt
             Wall.line((0.0, 0.0), (1.0, 0.0)), Wall.line((length, 0.0), (-1.0, 0.0))]
    return packed_scene("deposit", packing, contact=material(mu), walls=walls, run=run_settings(duration),
                        name="drum")


def segregation(x, r) -> dict:
    """How far apart the two species sit: the mean height and mean abscissa of the large grains
    minus those of the small ones, in mean diameters (0 for a well-mixed bed)."""
    x, r = np.asarray(x), np.asarray(r)
    cut = 0.5 * (SMALL + LARGE)
    big, small = r > cut, r <= cut
    if not big.any() or not small.any():
        raise SceneError("segregation: needs both small and large grains (the drum's mixture)")
    d = 2.0 * float(np.mean(r))
    return dict(dy=float((x[big, 1].mean() - x[small, 1].mean()) / d),
                dx=float((x[big, 0].mean() - x[small, 0].mean()) / d))
