"""Initial states (génération d'un état initial): geometric packers behind one interface.

    from demlab.packing import pack
    p = pack("random", n=2000, radius=[0.4, 0.6], box=[0, 0, 60, 60], seed=1)
    p.x, p.r, p.info["fraction"]

Methods (the lecture's list): ``grid`` (fixed lattice), ``random`` (random sequential
addition), ``deposit`` (potential minimisation, local or global), ``voronoi`` (constrained
Voronoi partition), ``front`` (geometric assembly by an advancing front). DEM compaction
comes after (``demlab.packing.compaction``).

Every packer is pure numpy/scipy and deterministic for a given seed.
"""
from __future__ import annotations

import inspect
import math
import time

import numpy as np
from scipy import stats as _stats

from .. import validate
from ..errors import SceneError
from .container import Box, ConvexPolygon, as_container, hopper
from .core import Packing, Request
from .deposit import pack_deposit
from .distributions import Discrete, Distribution, Equal, Lognormal, Table, Uniform, as_distribution
from .front import pack_front
from .grid import pack_grid
from .random import pack_random
from .voronoi import pack_voronoi

PACKERS = {
    "grid": pack_grid,
    "random": pack_random,
    "deposit": pack_deposit,
    "voronoi": pack_voronoi,
    "front": pack_front,
}

__all__ = ["pack", "Packing", "PACKERS", "Box", "ConvexPolygon", "hopper", "Distribution", "Equal",
           "Uniform", "Discrete", "Table", "Lognormal", "as_distribution"]


def pack(method: str, n=None, radius=None, box=None, seed: int = 0, fraction=None, saturate: bool = False,
         container=None, _force: bool = False, **options) -> Packing:
    """Build an initial state.

    method: one of PACKERS. n: number of grains (or give ``fraction``, a target packing
    fraction, instead; or neither, for packers that fill the container: grid, front, random
    with ``saturate=True``). radius: a float, [rmin, rmax], [(radius, fraction), ...] or a
    Distribution. box: [x0, y0, x1, y1], or ``container``: convex polygon vertices (or a
    ConvexPolygon). seed: the packing is a function of the seed. options: method-specific
    keywords (e.g. ``lattice="hex"`` for grid, ``variant="global"`` for deposit).

    Returns a Packing: x (n, 2), r (n,), container, info.
    _force: past the grain-count limit (validate.grain_count).
    """
    if not isinstance(method, str) or method not in PACKERS:
        raise SceneError(f"packing.method: {method!r} is unknown; fix: use one of {', '.join(PACKERS)}")
    packer = PACKERS[method]
    if isinstance(box, (list, tuple)) and all(validate._is_real(c) for c in box) and \
            not all(abs(c) <= validate.MAX_MAGNITUDE for c in box):
        raise SceneError(f"packing.box = {box!r}: coordinates must be finite and below {validate.MAX_MAGNITUDE:g}; "
                         f"fix: e.g. box = [0.0, 0.0, 10.0, 10.0]")
    req = _request(method, n, radius, box, seed, fraction, saturate, container)
    _check_options(method, packer, options)
    # sizes the arithmetic can hold: a radius so small next to the container that its area
    # underflows, or that 1e14 of them would fill it, is a unit mistake
    area = req.container.area
    if not (math.isfinite(area) and area > 0 and req.dist.mean_area > 0 and req.dist.rmin > 1e-7 * math.sqrt(area)):
        raise SceneError(f"packing.radius: grains of radius {req.dist.rmin:.3g} in a container of area {area:.3g} (side "
                         f"about {math.sqrt(area) if area >= 0 else area:.3g}) are out of scale (below 1e-7 of its side); "
                         f"fix: check the units of radius and box")
    # grains asked for, or (packers that fill) as many as the container holds at most
    expected = req.target_n() or area / req.dist.mean_area
    validate.grain_count(int(min(expected, 1e18)), "packing.n" if n is not None else "packing", force=_force)
    t0 = time.perf_counter()
    x, r, extra = packer(req, **options)
    elapsed = time.perf_counter() - t0
    x = np.ascontiguousarray(x, dtype=np.float64)
    r = np.ascontiguousarray(r, dtype=np.float64)
    p = Packing(x=x, r=r, container=req.container)
    info = {"method": method, "n": int(len(r)), "n_requested": req.target_n(), "fraction": p.fraction,
            "fraction_requested": fraction, "time_s": elapsed, "seed": seed, "options": dict(options),
            "container": req.container.to_dict()}
    info.update(size_report(r, req.dist))
    info.update(extra)
    p.info = info
    return p


def size_report(r: np.ndarray, dist: Distribution) -> dict:
    """The size distribution achieved (r, shape (n,)) against the one asked for.

    For a continuous law, the Kolmogorov–Smirnov statistic and p-value of r against its cdf;
    for a table, the achieved number fraction of each radius class.
    """
    out = {"size_requested": dist.describe(),
           "size_achieved": {"mean": float(np.mean(r)) if len(r) else math.nan,
                             "std": float(np.std(r)) if len(r) else math.nan,
                             "min": float(np.min(r)) if len(r) else math.nan,
                             "max": float(np.max(r)) if len(r) else math.nan}}
    if len(r) and dist.continuous:
        ks = _stats.kstest(r, dist.cdf)
        out["size_achieved"]["ks_statistic"] = float(ks.statistic)
        out["size_achieved"]["ks_pvalue"] = float(ks.pvalue)
    elif len(r) and isinstance(dist, Discrete):
        out["size_achieved"]["fractions"] = [float(np.mean(np.isclose(r, q))) for q in dist.radii]
    return out


def _request(method, n, radius, box, seed, fraction, saturate, container) -> Request:
    """Validate the common keys and build the Request (every error names its field)."""
    try:
        dist = as_distribution(radius)
    except SceneError as e:      # the distributions name their field "radius...": it is the packing's
        raise SceneError(f"packing.{e}") from None
    cont = as_container(box, container)
    if n is not None:
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
            raise SceneError(f"packing.n: {n!r} is not a whole number; fix: give n as a positive integer")
        if n <= 0:
            raise SceneError(f"packing.n: {n} grains asked; fix: give n >= 1")
        n = int(n)
    if fraction is not None:
        try:
            fraction = float(fraction)
        except (TypeError, ValueError):
            raise SceneError(f"packing.fraction: {fraction!r} is not a number; fix: give a fraction in (0, 1)") from None
        if not (0.0 < fraction < 1.0):
            raise SceneError(f"packing.fraction: {fraction!r} is outside (0, 1); fix: give a packing fraction such as 0.5")
    if n is not None and fraction is not None:
        raise SceneError("packing: both n and fraction given; fix: give one of them")
    if saturate and method != "random":
        raise SceneError(f"packing.saturate: only random placement saturates, not {method!r}; fix: remove saturate or use method = \"random\"")
    if saturate and (n is not None or fraction is not None):
        raise SceneError("packing.saturate: saturate fills the container, so n and fraction must be left out; fix: remove n/fraction or saturate")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise SceneError(f"packing.seed: {seed!r} must be a non-negative integer; fix: e.g. seed = 1")
    inr = cont.inradius()
    if inr < dist.rmax:
        raise SceneError(
            f"packing.box: the container (largest inscribed disk radius {inr:g}) is smaller than the "
            f"largest grain (radius {dist.rmax:g}); fix: enlarge the box or use smaller grains")
    return Request(container=cont, dist=dist, n=n, fraction=fraction, saturate=bool(saturate),
                   rng=np.random.default_rng(int(seed)))


def _check_options(method, packer, options):
    allowed = [p for p in inspect.signature(packer).parameters if p != "req"]
    for key in options:
        if key not in allowed:
            raise SceneError(f"packing.{key}: not an option of {method!r}; fix: use one of {allowed or 'no options'}")
