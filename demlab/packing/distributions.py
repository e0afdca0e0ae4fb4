"""Grain size distributions (la granulométrie): what a packer is asked to build.

Every distribution is a *number* distribution of radii (length units of the scene):
``sample(n, rng)`` returns n radii, ``cdf(r)`` the fraction of grains with a radius <= r (used
for Kolmogorov–Smirnov checks), ``mean_area`` the mean grain area E[pi r^2] (used to turn a
target packing fraction into a number of grains), and ``rmin`` / ``rmax`` bound every sample
(packers size their cell grids with ``rmax``).

``as_distribution`` accepts what a scene file can say:

- a number: all grains equal,
- ``[rmin, rmax]``: uniform in radius,
- ``[[r1, f1], [r2, f2], ...]``: a table of radii with number fractions (bidisperse, ...),
- ``{"lognormal": {"median": ..., "sigma": ..., "rmin": ..., "rmax": ...}}``,
- or a distribution object.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.special import ndtr, ndtri

from ..errors import SceneError


def _positive(value, field: str) -> float:
    """A finite, strictly positive float, or a SceneError naming the field."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise SceneError(f"{field}: {value!r} is not a number; fix: give a positive length") from None
    if not math.isfinite(v) or v <= 0.0:
        raise SceneError(f"{field}: {value!r} must be a finite positive length; fix: give a radius > 0")
    return v


class Distribution:
    """Base class. Subclasses set ``rmin``, ``rmax`` and implement sample, cdf and mean_area."""

    rmin: float
    rmax: float
    continuous = True

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n radii, float64 array of shape (n,)."""
        raise NotImplementedError

    def cdf(self, r):
        """Number fraction of grains with radius <= r (array in, array out)."""
        raise NotImplementedError

    @property
    def mean_area(self) -> float:
        """E[pi r^2], the mean grain area (length^2)."""
        raise NotImplementedError

    def describe(self) -> dict:
        """A plain dict for reports: the kind and its parameters."""
        raise NotImplementedError


class Equal(Distribution):
    """All grains of radius r."""

    continuous = False

    def __init__(self, r):
        self.r = _positive(r, "radius")
        self.rmin = self.rmax = self.r

    def sample(self, n, rng):
        return np.full(int(n), self.r)

    def cdf(self, r):
        return (np.asarray(r, dtype=float) >= self.r).astype(float)

    @property
    def mean_area(self):
        return math.pi * self.r ** 2

    def describe(self):
        return {"kind": "equal", "r": self.r}


class Uniform(Distribution):
    """Radii uniform in [rmin, rmax] (by number)."""

    def __init__(self, rmin, rmax):
        self.rmin = _positive(rmin, "radius[0] (rmin)")
        self.rmax = _positive(rmax, "radius[1] (rmax)")
        if self.rmax < self.rmin:
            raise SceneError(f"radius: range [{rmin}, {rmax}] has rmax < rmin; fix: write [rmin, rmax] with rmin <= rmax")
        if self.rmax == self.rmin:
            self.continuous = False

    def sample(self, n, rng):
        return rng.uniform(self.rmin, self.rmax, int(n))

    def cdf(self, r):
        r = np.asarray(r, dtype=float)
        if self.rmax == self.rmin:
            return (r >= self.rmin).astype(float)
        return np.clip((r - self.rmin) / (self.rmax - self.rmin), 0.0, 1.0)

    @property
    def mean_area(self):
        a, b = self.rmin, self.rmax
        return math.pi * (a * a + a * b + b * b) / 3.0

    def describe(self):
        return {"kind": "uniform", "rmin": self.rmin, "rmax": self.rmax}


class Discrete(Distribution):
    """A table of radii with number fractions, e.g. bidisperse [(0.5, 0.5), (0.7, 0.5)].

    Sampling gives exact counts (largest remainder rounding) in a shuffled order, so a
    bidisperse sample of 1000 grains is exactly 500 + 500, not 500 +- 16.
    """

    continuous = False

    def __init__(self, pairs):
        try:
            rows = [tuple(p) for p in pairs]
        except TypeError:
            raise SceneError(f"radius: {pairs!r} is not a list of (radius, fraction) pairs; fix: e.g. [[0.5, 0.5], [0.7, 0.5]]") from None
        if not rows or any(len(p) != 2 for p in rows):
            raise SceneError(f"radius: {pairs!r} is not a list of (radius, fraction) pairs; fix: e.g. [[0.5, 0.5], [0.7, 0.5]]")
        self.radii = np.array([_positive(p[0], f"radius[{k}][0]") for k, p in enumerate(rows)])
        fr = []
        for k, p in enumerate(rows):
            f = float(p[1])
            if not math.isfinite(f) or f < 0.0:
                raise SceneError(f"radius[{k}][1]: number fraction {p[1]!r} must be >= 0; fix: give fractions in [0, 1]")
            fr.append(f)
        self.fractions = np.array(fr)
        total = float(self.fractions.sum())
        if abs(total - 1.0) > 1e-6:
            raise SceneError(f"radius: number fractions sum to {total:g}, not 1; fix: make the fractions add up to 1")
        order = np.argsort(self.radii)
        self.radii, self.fractions = self.radii[order], self.fractions[order]
        self.rmin, self.rmax = float(self.radii.min()), float(self.radii.max())

    def sample(self, n, rng):
        n = int(n)
        exact = self.fractions * n
        counts = np.floor(exact).astype(int)
        # give the grains lost to rounding to the classes with the largest remainders
        short = n - counts.sum()
        counts[np.argsort(-(exact - counts), kind="stable")[:short]] += 1
        r = np.repeat(self.radii, counts)
        rng.shuffle(r)
        return r

    def cdf(self, r):
        r = np.asarray(r, dtype=float)
        cum = np.cumsum(self.fractions)
        idx = np.searchsorted(self.radii, r, side="right")
        return np.where(idx > 0, cum[np.maximum(idx - 1, 0)], 0.0)

    @property
    def mean_area(self):
        return float(math.pi * np.sum(self.fractions * self.radii ** 2))

    def describe(self):
        return {"kind": "table", "radii": self.radii.tolist(), "fractions": self.fractions.tolist()}


Table = Discrete


class Lognormal(Distribution):
    """ln r normal with median ``median`` and standard deviation ``sigma``, truncated to [rmin, rmax].

    Grains must have bounded sizes (packers size their grids with rmax), so the tails are cut;
    by default at median * exp(-+3 sigma), which keeps 99.7 % of the untruncated law.
    The cdf is that of the truncated law, so a KS test compares like with like.
    """

    def __init__(self, median, sigma, rmin=None, rmax=None):
        self.median = _positive(median, "radius.lognormal.median")
        self.sigma = _positive(sigma, "radius.lognormal.sigma")
        self.mu = math.log(self.median)
        self.rmin = _positive(rmin, "radius.lognormal.rmin") if rmin is not None else self.median * math.exp(-3 * self.sigma)
        self.rmax = _positive(rmax, "radius.lognormal.rmax") if rmax is not None else self.median * math.exp(3 * self.sigma)
        if self.rmax <= self.rmin:
            raise SceneError(f"radius.lognormal: rmax={self.rmax:g} <= rmin={self.rmin:g}; fix: give rmin < rmax")
        self._a = (math.log(self.rmin) - self.mu) / self.sigma
        self._b = (math.log(self.rmax) - self.mu) / self.sigma
        self._Fa, self._Fb = float(ndtr(self._a)), float(ndtr(self._b))

    def sample(self, n, rng):
        # inverse-cdf sampling restricted to [F(rmin), F(rmax)]: exact truncation, no rejection loop
        u = rng.uniform(self._Fa, self._Fb, int(n))
        return np.clip(np.exp(self.mu + self.sigma * ndtri(u)), self.rmin, self.rmax)

    def cdf(self, r):
        r = np.asarray(r, dtype=float)
        z = (np.log(np.maximum(r, 1e-300)) - self.mu) / self.sigma
        return np.clip((ndtr(z) - self._Fa) / (self._Fb - self._Fa), 0.0, 1.0)

    @property
    def mean_area(self):
        # E[r^2] of a truncated lognormal: exp(2 mu + 2 sigma^2) times a ratio of normal cdfs
        s = self.sigma
        num = ndtr(self._b - 2 * s) - ndtr(self._a - 2 * s)
        return float(math.pi * math.exp(2 * self.mu + 2 * s * s) * num / (self._Fb - self._Fa))

    def describe(self):
        return {"kind": "lognormal", "median": self.median, "sigma": self.sigma, "rmin": self.rmin, "rmax": self.rmax}


def as_distribution(radius) -> Distribution:
    """Turn a scene's ``radius`` value into a Distribution (see the module docstring)."""
    if isinstance(radius, Distribution):
        return radius
    if radius is None:
        raise SceneError("radius: missing; fix: give radius = 0.5, a range [rmin, rmax] or [[r, fraction], ...]")
    if isinstance(radius, dict):
        if set(radius) == {"lognormal"} and isinstance(radius["lognormal"], dict):
            try:
                return Lognormal(**radius["lognormal"])
            except TypeError as e:
                raise SceneError(f"radius.lognormal: {e}; fix: give median, sigma and optionally rmin, rmax") from None
        raise SceneError(f"radius: unknown table {sorted(radius)}; fix: use {{lognormal = {{median = ..., sigma = ...}}}}")
    if isinstance(radius, (bool, str)):
        raise SceneError(f"radius: {radius!r} is not a length; fix: give a positive number")
    if np.isscalar(radius):
        return Equal(radius)
    items = list(radius)
    if len(items) == 2 and all(np.isscalar(v) and not isinstance(v, str) for v in items):
        return Uniform(items[0], items[1])
    return Discrete(items)
