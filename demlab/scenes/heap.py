"""A heap and its angle of repose (angle de talus): a column of grains collapses on a rough floor.

A column `width` wide and `height` tall (laid by the deposit packer) is released on a floor of
fixed grains (a rough floor, so the heap cannot slide away on its base). It spreads into a heap
whose flanks stand at the angle of repose. That angle grows with the friction between grains
and, for disks, even more with rolling resistance: round grains roll, and without a resisting
torque a pile of disks is a low, spread-out heap (about 20 degrees at mu = 0.5); a rolling
resistance mu_roll of 0.1 brings it near the 30-35 degrees of real sand.

No walls: the scene compiles only the normal and tangential contact, gravity and, when
mu_roll > 0, rolling resistance.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import SceneError
from ..packing import pack
from ..scene import Scene
from ._common import RADIUS, grains_for, material, positive, run_settings

FLOOR_R = 0.5        # radius of the fixed grains of the rough floor (touching, one diameter apart)


def make_heap(mu: float = 0.5, mu_roll: float = 0.0, width: float = 10.0, height: float = 30.0,
              floor: float | None = None, n: int | None = None, seed: int = 1, duration: float = 12.0) -> Scene:
    """A column `width` x `height` (grain diameters) on a rough floor `floor` long (default: long enough
    for the runout of a slippery pile); mu and mu_roll: friction and rolling resistance."""
    width = positive(width, "heap width", "e.g. width = 10 (grain diameters)")
    height = positive(height, "heap height", "e.g. height = 30")
    if floor is None:
        floor = width + 10.0 * height
    floor = positive(floor, "heap floor", "a floor length longer than the heap's runout, e.g. 200")
    if floor < width + 4.0:
        raise SceneError(f"heap floor = {floor:g} is shorter than the column ({width:g}); fix: floor >= width + 4")
    n = grains_for(width * height) if n is None else int(n)
    top = FLOOR_R + 1e-9          # the column rests on the floor grains' tops
    p = pack("deposit", n=n, radius=list(RADIUS), box=[-0.5 * width, top, 0.5 * width, top + 1.6 * height + 4.0],
             seed=int(seed))
    k = int(math.floor(floor / (2 * FLOOR_R)))
    xf = (np.arange(k) - 0.5 * (k - 1)) * 2 * FLOOR_R
    floor_x = np.column_stack([xf, np.zeros(k)])
    x = np.vstack([floor_x, p.x])
    r = np.concatenate([np.full(k, FLOOR_R), p.r])
    fixed = np.arange(k)
    return Scene(x=x, r=r, fixed=fixed, contact=material(mu, mu_roll), run=run_settings(duration), name="heap")


def settle(scene: Scene, max_time: float | None = None, check_every: float = 0.5, speed: float = 0.02,
           sim=None, progress: bool = False) -> dict:
    """Run until the grains on the floor are at rest (every speed below `speed`, in d per time) or
    max_time; returns the final state with 'settled' (bool) added."""
    from ..simulation import Simulation
    max_time = scene.run.duration if max_time is None else max_time
    own = sim is None
    sim = Simulation(scene) if own else sim
    try:
        chunk = max(1, int(round(check_every / sim.dt)))
        total = int(round(max_time / sim.dt))
        settled = False
        while sim.step_count < total:
            sim.run(steps=min(chunk, total - sim.step_count), every=chunk)
            st = sim.state()
            on = ~scene.fixed & (st["x"][:, 1] > 0.0)
            if np.max(np.hypot(*st["v"][on].T), initial=0.0) < speed:
                settled = True
                break
        st = sim.state()
        st["settled"] = settled
        st["contacts"] = sim.contacts()
        st["summary"] = sim.summary()
        return st
    finally:
        if own:
            sim.close()


def surface_profile(x, r, mobile, bin_width: float = 1.0):
    """The heap's free surface: for bins of `bin_width` along x, the top of the highest grain
    (y + r). Returns bin centres and heights (bins with no grain left out)."""
    x, r = np.asarray(x), np.asarray(r)
    keep = mobile & (x[:, 1] > 0.0)
    xs, top = x[keep, 0], x[keep, 1] + r[keep]
    if xs.size == 0:
        raise SceneError("heap: no grain lies on the floor; fix: check the run (did the heap fall off the floor?)")
    edges = np.arange(xs.min() - bin_width, xs.max() + 2 * bin_width, bin_width)
    idx = np.digitize(xs, edges) - 1
    h = np.full(len(edges) - 1, -np.inf)
    np.maximum.at(h, idx, top)
    ok = np.isfinite(h)
    return 0.5 * (edges[:-1] + edges[1:])[ok], h[ok]


def repose_angle(x, r, mobile, lo: float = 0.15, hi: float = 0.85, floor_top: float = 2 * FLOOR_R) -> dict:
    """Angle of repose of a heap, in degrees: the slope of a straight line fitted to each flank of
    the surface profile where it stands between lo and hi of the heap's height above the floor
    (the rounded peak and the thin, scattered foot left out). Returns left, right and mean."""
    xc, h = surface_profile(x, r, mobile)
    h = h - floor_top
    peak = int(np.argmax(h))
    H = float(h[peak])
    if H <= 2.0:
        return dict(left=0.0, right=0.0, mean=0.0, height=H, note="heap less than two grains tall")
    out = dict(height=H)
    for side, sel in (("left", np.arange(0, peak + 1)), ("right", np.arange(peak, len(h)))):
        band = sel[(h[sel] >= lo * H) & (h[sel] <= hi * H)]
        if len(band) < 3:
            out[side] = float("nan")
            continue
        slope = np.polyfit(xc[band], h[band], 1)[0]
        out[side] = math.degrees(math.atan(abs(slope)))
    out["mean"] = float(np.nanmean([out["left"], out["right"]]))
    return out
