"""Silo discharge (vidange de silo): a flat-bottomed silo emptying through a central orifice.

The silo is `width` wide; grains are laid by the deposit packer up to about `height`; the
floor is two segments leaving an orifice of width `orifice` in the middle. The engine has no
sink, so a catch floor far below holds what falls out; a grain counts as discharged once its
centre is a diameter below the orifice.

What to measure (tests/test_scenes.py does):
- the mass flow rate W against the orifice width D follows Beverloo's law, in 2D
  W = C rho sqrt(g) (D - k d)^(3/2), with k of order 1.5 (grains near the edge of the orifice
  do not pass: the "empty annulus");
- W does not depend on the fill height once it is above about the silo width: the walls carry
  the weight (Janssen), the orifice sees only the local arch;
- at a few grain diameters, arches form across the orifice and the flow stops (clogging);
  the force chains show the arch.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SceneError
from ..scene import Scene
from ..walls import Wall
from ._common import MEAN_AREA, RADIUS, grains_for, material, packed_scene, positive, run_settings


def make_silo(width: float = 16.0, height: float = 24.0, orifice: float = 6.0, n: int | None = None,
              seed: int = 1, mu: float = 0.5, mu_roll: float = 0.0, catch_depth: float | None = None,
              duration: float = 10.0) -> Scene:
    """A silo `width` x ~`height` (in mean diameters) with an orifice `orifice` wide.

    n: number of grains (default: enough to fill to `height`); catch_depth: how far below the
    orifice the catch floor lies (default: deep enough to hold every grain, so the heap under
    the orifice never reaches it).
    """
    width = positive(width, "silo width", "e.g. width = 16 (grain diameters)")
    height = positive(height, "silo height", "e.g. height = 24")
    orifice = positive(orifice, "silo orifice", "e.g. orifice = 6 (grain diameters)")
    if orifice >= width - 2.0:
        raise SceneError(f"silo orifice = {orifice:g} leaves no floor in a silo {width:g} wide; "
                         f"fix: orifice < width - 2 (a grain diameter of floor on each side)")
    n = grains_for(width * height) if n is None else int(n)
    # the packer's box is taller than the fill so that n grains always fit; they settle to ~height
    box = [0.0, 0.0, width, round(1.6 * height + 4.0, 6)]
    packing = dict(n=n, radius=list(RADIUS), box=box, seed=int(seed))
    if catch_depth is None:
        catch_depth = round(1.3 * n * MEAN_AREA / (0.75 * width) + 10.0, 1)
    catch_depth = positive(catch_depth, "silo catch_depth", "a depth below the orifice, e.g. 40")
    a, b = 0.5 * (width - orifice), 0.5 * (width + orifice)
    walls = [Wall.line((0.0, 0.0), (1.0, 0.0)), Wall.line((width, 0.0), (-1.0, 0.0)),
             Wall.segment((0.0, 0.0), (a, 0.0)), Wall.segment((b, 0.0), (width, 0.0)),
             Wall.line((0.0, -catch_depth), (0.0, 1.0))]
    s = packed_scene("deposit", packing, contact=material(mu, mu_roll), walls=walls,
                     run=run_settings(duration), name="silo")
    return s


def orifice_of(scene: Scene) -> tuple[float, float]:
    """(left edge, right edge) of the orifice: the gap between the two floor segments."""
    segs = [w for w in scene.walls if w.kind == "segment" and abs(w.a[1]) < 1e-12 and abs(w.b[1]) < 1e-12]
    if len(segs) != 2:
        raise SceneError("this scene has no silo floor (two segments at y = 0); fix: build it with make_silo")
    left, right = sorted(segs, key=lambda w: min(w.a[0], w.b[0]))
    return max(left.a[0], left.b[0]), min(right.a[0], right.b[0])


@dataclass
class Discharge:
    """A discharge record: t (k,), the discharged mass and count at each t, and the verdict."""

    t: np.ndarray
    mass: np.ndarray
    count: np.ndarray
    n: int
    clogged: bool
    clog_time: float | None
    orifice: float
    fill_height: float

    def rate(self, lo: float = 0.1, hi: float = 0.6) -> float:
        """Mass flow rate: slope of the discharged mass against t while between lo and hi of the
        grains have left (the start-up transient and the emptying tail left out)."""
        return self.rate_between(lo * self.n, hi * self.n)

    def rate_between(self, first: float, last: float) -> float:
        """Mass flow rate while the `first`-th to the `last`-th grain leave (a least-squares slope)."""
        sel = (self.count >= first) & (self.count <= last)
        if sel.sum() < 3:
            raise SceneError(f"silo discharge: only {int(sel.sum())} records while grains {first:.0f}..{last:.0f} "
                             f"left (clogged: {self.clogged}); fix: run longer, or record more often")
        return float(np.polyfit(self.t[sel], self.mass[sel], 1)[0])


def discharge(scene: Scene, duration: float | None = None, record_every: float = 0.1, stop_fraction: float = 1.0,
              clog_after: float = 2.0, sim=None) -> Discharge:
    """Run a silo and record what leaves it.

    stop_fraction: stop once this fraction of the grains has left. A run counts as clogged when
    no grain leaves for `clog_after` time units while grains remain above the orifice and the
    flow had started; it stops there (an arch that held that long is a clog, not a pause).
    """
    from ..simulation import Simulation
    duration = scene.run.duration if duration is None else duration
    left, right = orifice_of(scene)
    d_mean = 2.0 * float(np.mean(scene.r))
    below = -d_mean
    m = scene.m
    fill = float(np.max(scene.x[:, 1] + scene.r))
    own = sim is None
    sim = Simulation(scene) if own else sim
    try:
        every = max(1, int(round(record_every / sim.dt)))
        steps = int(round(duration / sim.dt))
        ts, mass, count = [], [], []
        clogged, clog_t, last_change = False, None, 0.0
        done = 0
        while True:
            st = sim.state()
            out = st["x"][:, 1] < below
            ts.append(st["t"])
            mass.append(float(m[out].sum()))
            count.append(int(out.sum()))
            if len(count) > 1 and count[-1] != count[-2]:
                last_change = st["t"]
            if count[-1] >= stop_fraction * scene.n or done >= steps:
                break
            if count[-1] > 0 and count[-1] < scene.n and st["t"] - last_change > clog_after:
                clogged, clog_t = True, last_change
                break
            k = min(every, steps - done)
            sim.run(steps=k, every=k)
            done += k
    finally:
        if own:
            sim.close()
    return Discharge(np.array(ts), np.array(mass), np.array(count), scene.n, clogged, clog_t, right - left, fill)


def beverloo_fit(D, W, d: float = 1.0, g: float = 9.81, rho: float = 1.0) -> dict:
    """Fit W = C rho sqrt(g) (D - k d)^b to flow rates W (mass/time) at orifice widths D.

    Returns the free fit (C, k, exponent b and their standard errors) and the fit with the
    exponent held at 3/2 (C_32, k_32): the second is how Beverloo's k is usually quoted.
    """
    from scipy.optimize import curve_fit
    D, W = np.asarray(D, float), np.asarray(W, float)
    if len(D) < 4 or np.any(W <= 0):
        raise SceneError(f"beverloo_fit: needs at least 4 orifices with a positive rate (got {len(D)}: {W.tolist()}); "
                         "fix: leave out clogged runs, add openings")
    scale = rho * math.sqrt(g)

    def law(Dv, logC, k, b):
        return logC + b * np.log(np.maximum(Dv - k * d, 1e-9))

    # the exponent-3/2 fit first: W^(2/3) is linear in D, its root gives k
    slope, icpt = np.polyfit(D, (W / scale) ** (2.0 / 3.0), 1)
    k32 = -icpt / slope / d
    p0 = (math.log(slope ** 1.5), k32, 1.5)
    upper_k = (float(D.min()) / d) * 0.999
    (logC, k, b), cov = curve_fit(law, D, np.log(W / scale), p0=p0,
                                  bounds=([-np.inf, -5.0, 0.1], [np.inf, upper_k, 5.0]))
    err = np.sqrt(np.diag(cov))
    pred = law(D, logC, k, b)
    return dict(C=math.exp(logC), k=float(k), exponent=float(b), k_err=float(err[1]), exponent_err=float(err[2]),
                C_32=float(slope ** 1.5), k_32=float(k32),
                rms_log_residual=float(np.sqrt(np.mean((np.log(W / scale) - pred) ** 2))))


def arch_grains(scene: Scene, state: dict, contacts: dict) -> np.ndarray:
    """Indices of the grains just above the orifice that carry load in a clog (the arch)."""
    left, right = orifice_of(scene)
    x, r = state["x"], scene.r
    near = (x[:, 0] > left - 2.0) & (x[:, 0] < right + 2.0) & (x[:, 1] > -1.0) & (x[:, 1] < right - left + 2.0)
    loaded = np.zeros(scene.n, bool)
    if len(contacts["pairs"]):
        loaded[contacts["pairs"][contacts["fn"] > 0].ravel()] = True
    return np.flatnonzero(near & loaded)
