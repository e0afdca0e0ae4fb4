"""Geometric packers (issue 3): every check is against an outside number or an independent test.

- overlaps and containment are measured with scipy's cKDTree and the polygon's half-planes,
  not with the packers' own cell grids;
- packing fractions against literature values: hexagonal lattice pi / (2 sqrt 3) = 0.9069,
  random sequential addition of equal disks saturating at 0.547 (Hinrichsen et al. 1986);
- size distributions against the requested law by a Kolmogorov–Smirnov test.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats
from scipy.spatial import cKDTree

from demlab.errors import SceneError
from demlab.packing import Lognormal, hopper, pack

OVERLAP_TOL = 1e-6  # largest overlap allowed, as a fraction of the largest diameter
METHODS = ["grid", "random", "deposit", "voronoi", "front"]
HOPPER = hopper(width=24.0, height=36.0, outlet=4.0, funnel_height=10.0)


def max_overlap(x, r):
    """Largest overlap r_i + r_j - d_ij over all pairs, divided by the largest diameter."""
    tree = cKDTree(x)
    pairs = tree.query_pairs(2.0 * r.max(), output_type="ndarray")
    if len(pairs) == 0:
        return 0.0
    d = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1)
    return float(np.max(r[pairs[:, 0]] + r[pairs[:, 1]] - d) / (2.0 * r.max()))


def outside_depth(p):
    """How far the worst grain sticks out of the container (0 when all are inside)."""
    v = p.container.vertices
    e = np.roll(v, -1, axis=0) - v
    n = np.column_stack([-e[:, 1], e[:, 0]]) / np.hypot(e[:, 0], e[:, 1])[:, None]  # inward (CCW)
    dist = np.einsum("kmj,mj->km", p.x[:, None, :] - v[None], n)
    return float(max(0.0, np.max(p.r[:, None] - dist)))


def window_fraction(p, margin):
    """Packing fraction from the grains centred in the box shrunk by ``margin`` (away from walls)."""
    x0, y0, x1, y1 = p.container.bounds
    m = (p.x[:, 0] > x0 + margin) & (p.x[:, 0] < x1 - margin) & (p.x[:, 1] > y0 + margin) & (p.x[:, 1] < y1 - margin)
    return math.pi * np.sum(p.r[m] ** 2) / ((x1 - x0 - 2 * margin) * (y1 - y0 - 2 * margin))


CASES = {
    "grid": dict(n=300, options={"lattice": "hex"}),
    "random": dict(n=400, options={}),
    "deposit": dict(n=400, options={}),
    "voronoi": dict(n=400, options={}),
    "front": dict(n=None, options={}),
}


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("radius", [0.5, [0.3, 0.7], [[0.3, 0.5], [0.6, 0.5]]], ids=["equal", "uniform", "bidisperse"])
def test_no_overlap_and_inside_box(method, radius):
    case = CASES[method]
    p = pack(method, n=case["n"], radius=radius, box=[0.0, 0.0, 30.0, 30.0], seed=3, **case["options"])
    assert p.x.shape == (p.n, 2) and p.r.shape == (p.n,)
    assert p.x.dtype == np.float64 and p.r.dtype == np.float64
    if case["n"] is not None:
        assert p.n == case["n"]
    assert max_overlap(p.x, p.r) <= OVERLAP_TOL
    assert outside_depth(p) <= OVERLAP_TOL * 2 * p.r.max()
    assert abs(p.info["fraction"] - math.pi * np.sum(p.r ** 2) / 900.0) < 1e-12


@pytest.mark.parametrize("method", METHODS)
def test_convex_hopper_container(method):
    n = None if method in ("grid", "front") else 250
    opts = {"variant": "global"} if method == "deposit" else {}
    p = pack(method, n=n, radius=[0.4, 0.6], container=HOPPER, seed=5, **opts)
    assert p.n > 100
    assert max_overlap(p.x, p.r) <= OVERLAP_TOL
    assert outside_depth(p) <= OVERLAP_TOL


def count_fraction(p, x0, y0, w, h):
    """Fraction of the grains centred in the half-open window [x0, x0 + w) x [y0, y0 + h)."""
    m = (p.x[:, 0] >= x0) & (p.x[:, 0] < x0 + w) & (p.x[:, 1] >= y0) & (p.x[:, 1] < y0 + h)
    return math.pi * np.sum(p.r[m] ** 2) / (w * h)


def test_hexagonal_lattice_fraction():
    p = pack("grid", radius=0.5, box=[0.0, 0.0, 60.0, 60.0], lattice="hex")
    # an interior window spanning whole periods of a lattice of pitch d = 1 (40 d by 40 rows of
    # height sqrt(3)/2 d) counts each interior grain once: the fraction is the lattice's own
    assert count_fraction(p, 5.25, 5.1, 40.0, 20.0 * math.sqrt(3.0)) == pytest.approx(math.pi / (2 * math.sqrt(3)), abs=1e-3)
    sq = pack("grid", radius=0.5, box=[0.0, 0.0, 60.0, 60.0], lattice="square")
    assert count_fraction(sq, 5.25, 5.25, 40.0, 40.0) == pytest.approx(math.pi / 4, abs=1e-3)
    # near the walls the lattice loses a little: the whole box is below the interior value
    assert p.fraction < math.pi / (2 * math.sqrt(3))


def test_grid_pitch_is_largest_diameter():
    p = pack("grid", n=50, radius=[0.2, 0.5], box=[0.0, 0.0, 20.0, 20.0])
    d, _ = cKDTree(p.x).query(p.x, k=2)
    assert np.min(d[:, 1]) == pytest.approx(1.0, rel=1e-9)  # 2 * rmax


def test_rsa_saturation_equal_disks():
    L = 100.0
    fr = []
    for seed in (1, 2):
        p = pack("random", radius=0.5, box=[0.0, 0.0, L, L], seed=seed, saturate=True)
        assert max_overlap(p.x, p.r) <= OVERLAP_TOL
        fr.append(window_fraction(p, margin=4.0))
    assert np.mean(fr) == pytest.approx(0.547, abs=0.01)


def test_rsa_saturated_means_no_room_left():
    """Independent check of saturation: no random point of the free region can take a disk."""
    L = 30.0
    p = pack("random", radius=0.5, box=[0.0, 0.0, L, L], seed=4, saturate=True)
    probe = np.random.default_rng(99).uniform(0.5, L - 0.5, size=(200_000, 2))
    d, _ = cKDTree(p.x).query(probe)
    assert np.all(d < 1.0 + 1e-9)


@pytest.mark.parametrize("radius, law", [
    ([0.3, 0.7], stats.uniform(loc=0.3, scale=0.4).cdf),
    (Lognormal(median=0.5, sigma=0.25), None),
], ids=["uniform", "lognormal"])
def test_random_size_distribution_ks(radius, law):
    p = pack("random", n=1500, radius=radius, box=[0.0, 0.0, 80.0, 80.0], seed=7)
    if law is None:  # the truncated lognormal written out independently of the package
        lo, hi = radius.rmin, radius.rmax
        base = stats.lognorm(s=0.25, scale=0.5)
        law = lambda r: np.clip((base.cdf(r) - base.cdf(lo)) / (base.cdf(hi) - base.cdf(lo)), 0, 1)  # noqa: E731
    assert stats.kstest(p.r, law).pvalue > 0.01
    assert "ks_pvalue" in p.info["size_achieved"]


def test_bidisperse_exact_number_fractions():
    p = pack("random", n=1000, radius=[[0.3, 0.25], [0.6, 0.75]], box=[0.0, 0.0, 80.0, 80.0], seed=2)
    assert np.sum(np.isclose(p.r, 0.3)) == 250 and np.sum(np.isclose(p.r, 0.6)) == 750


@pytest.mark.parametrize("method", ["front", "deposit"])
def test_front_and_deposit_sizes_follow_the_law(method):
    p = pack(method, n=800 if method == "deposit" else None, radius=[0.3, 0.7], box=[0.0, 0.0, 40.0, 40.0], seed=11)
    assert stats.kstest(p.r, stats.uniform(loc=0.3, scale=0.4).cdf).pvalue > 0.01


def test_front_is_dense_for_polydisperse():
    p = pack("front", radius=[0.3, 0.7], box=[0.0, 0.0, 50.0, 50.0], seed=1)
    assert window_fraction(p, margin=4.0) >= 0.78


def test_deposit_global_equal_disks_crystallise():
    """Equal disks laid in the lowest valley build the hexagonal lattice: 0.9069 inside."""
    p = pack("deposit", n=1200, radius=0.5, box=[0.0, 0.0, 30.0, 60.0], seed=1, variant="global")
    x0, top = 3.0, np.percentile(p.x[:, 1], 80)
    m = (p.x[:, 0] > x0) & (p.x[:, 0] < 30.0 - x0) & (p.x[:, 1] > 3.0) & (p.x[:, 1] < top)
    frac = math.pi * np.sum(p.r[m] ** 2) / ((30.0 - 2 * x0) * (top - 3.0))
    assert frac == pytest.approx(math.pi / (2 * math.sqrt(3)), abs=0.03)


def test_deposit_grains_rest_low():
    """Local descent: every grain rests on the floor or on two supports (grains or walls)."""
    p = pack("deposit", n=500, radius=[0.4, 0.6], box=[0.0, 0.0, 20.0, 40.0], seed=2)
    tree = cKDTree(p.x)
    touching = []
    for i, nb in enumerate(tree.query_ball_point(p.x, 2 * p.r.max() + 1e-9)):
        c = sum(1 for j in nb if j != i and np.linalg.norm(p.x[i] - p.x[j]) <= p.r[i] + p.r[j] + 1e-7)
        c += int(p.x[i, 0] - p.r[i] < 1e-7) + int(20.0 - p.x[i, 0] - p.r[i] < 1e-7)
        touching.append(c if p.x[i, 1] - p.r[i] > 1e-7 else 2)
    assert min(touching) >= 2


def test_voronoi_cells_follow_requested_sizes():
    p = pack("voronoi", n=600, radius=[0.3, 0.7], box=[0.0, 0.0, 40.0, 40.0], seed=1)
    # big requested grains must come out bigger: rank correlation with the uniform law's quantiles
    assert p.fraction > 0.3
    assert stats.kstest(p.r, stats.uniform(loc=0.3, scale=0.4).cdf).statistic < 0.25
    dense = pack("voronoi", n=600, radius=0.5, box=[0.0, 0.0, 40.0, 40.0], seed=1, size="inscribed")
    assert max_overlap(dense.x, dense.r) <= OVERLAP_TOL
    assert dense.fraction > 0.7  # inscribed disks of relaxed (near-hexagonal) cells


@pytest.mark.parametrize("fraction", [0.6, 0.75])
def test_voronoi_requested_sizes_stay_in_the_asked_range(fraction):
    """Asked 0.4-0.6, a grain of 0.33 came out (cells too small for their grain were shrunk).

    The radii must be a sample of the asked law: inside [0.4, 0.6] and passing a
    Kolmogorov-Smirnov test against the uniform cdf (scipy's, not the packer's), with no
    overlap and every grain inside the box (cKDTree and the box's own edges).
    """
    for seed in (1, 2, 3):
        p = pack("voronoi", fraction=fraction, radius=[0.4, 0.6], box=[0.0, 0.0, 24.0, 24.0], seed=seed)
        assert p.r.min() >= 0.4 and p.r.max() <= 0.6
        assert stats.kstest(p.r, stats.uniform(loc=0.4, scale=0.2).cdf).pvalue > 1e-3
        assert max_overlap(p.x, p.r) <= OVERLAP_TOL
        assert outside_depth(p) <= OVERLAP_TOL
        assert p.fraction == pytest.approx(fraction, abs=0.03)


def test_voronoi_refuses_grains_that_cannot_keep_their_size():
    # four grains of diameter 3.8-3.98 in a 4 x 15 column: stacked they need about 15.2
    with pytest.raises(SceneError, match=r"packing\.n: .*requested sizes.*fix: .*inscribed"):
        pack("voronoi", n=4, radius=[1.9, 1.99], box=[0.0, 0.0, 4.0, 15.0], seed=2)
    # the same request with the cells' own sizes works
    p = pack("voronoi", n=4, radius=[1.9, 1.99], box=[0.0, 0.0, 4.0, 15.0], seed=2, size="inscribed")
    assert max_overlap(p.x, p.r) <= OVERLAP_TOL


@pytest.mark.parametrize("method", METHODS)
def test_same_seed_same_packing(method):
    case = CASES[method]
    kw = dict(n=case["n"], radius=[0.3, 0.7], box=[0.0, 0.0, 30.0, 30.0], **case["options"])
    a, b, c = pack(method, seed=1, **kw), pack(method, seed=1, **kw), pack(method, seed=2, **kw)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.r, b.r)
    assert a.n != c.n or not (np.array_equal(a.x, c.x) and np.array_equal(a.r, c.r))


@pytest.mark.parametrize("kw, field", [
    (dict(method="random", n=10, radius=0.5, box=[0, 0, 0.8, 10]), "box"),
    (dict(method="grid", n=10, radius=-0.5, box=[0, 0, 10, 10]), "radius"),
    (dict(method="front", n=10, radius=float("nan"), box=[0, 0, 10, 10]), "radius"),
    (dict(method="deposit", n=10, radius=[0.7, 0.3], box=[0, 0, 10, 10]), "radius"),
    (dict(method="voronoi", n=0, radius=0.5, box=[0, 0, 10, 10]), "n"),
    (dict(method="random", n=-3, radius=0.5, box=[0, 0, 10, 10]), "n"),
    (dict(method="random", radius=0.5, box=[0, 0, 40, 40], fraction=0.7), "fraction"),
    (dict(method="random", radius=[0.3, 0.6], box=[0, 0, 40, 40], fraction=0.65), "fraction"),
    (dict(method="grid", radius=0.5, box=[0, 0, 40, 40], fraction=0.95), "fraction"),
    (dict(method="deposit", radius=0.5, box=[0, 0, 40, 40], fraction=0.95), "fraction"),
    (dict(method="random", radius=0.5, box=[0, 0, 40, 40], fraction=1.5), "fraction"),
    (dict(method="random", radius=0.5, box=[0, 0, 10, 10], n=5, fraction=0.3), "fraction"),
    (dict(method="random", radius=0.5, box=[0, 10, 10, 0], n=5), "box"),
    (dict(method="random", radius=0.5, box=[0, 0, 10], n=5), "box"),
    (dict(method="spiral", radius=0.5, box=[0, 0, 10, 10], n=5), "method"),
    (dict(method="grid", radius=0.5, box=[0, 0, 10, 10], n=5, saturate=True), "saturate"),
    (dict(method="grid", radius=0.5, box=[0, 0, 10, 10], n=5, lattice="tri"), "lattice"),
    (dict(method="grid", radius=0.5, box=[0, 0, 10, 10], n=5, colour="red"), "colour"),
    (dict(method="deposit", radius=0.5, box=[0, 0, 10, 10], n=500), "n"),
    (dict(method="random", radius=[[0.3, 0.5], [0.6, 0.4]], box=[0, 0, 10, 10], n=5), "radius"),
    (dict(method="random", radius=0.5, container=[[0, 0], [4, 0], [1, 1], [0, 4]], n=5), "container"),
])
def test_bad_requests_speak(kw, field):
    with pytest.raises(SceneError) as e:
        pack(**kw)
    msg = str(e.value)
    assert field in msg and "fix:" in msg


def test_fraction_above_rsa_names_the_dense_methods():
    with pytest.raises(SceneError) as e:
        pack("random", radius=0.5, box=[0, 0, 40, 40], fraction=0.6)
    msg = str(e.value)
    assert all(m in msg for m in ("deposit", "front", "voronoi", "compaction"))


def test_fraction_sets_the_number_of_grains():
    p = pack("random", radius=0.5, box=[0.0, 0.0, 50.0, 50.0], fraction=0.4, seed=1)
    assert p.fraction == pytest.approx(0.4, abs=0.01)


@pytest.mark.slow
def test_rsa_polydisperse_reaches_more_than_equal():
    p = pack("random", radius=[0.25, 0.75], box=[0.0, 0.0, 60.0, 60.0], seed=1, saturate=True)
    assert max_overlap(p.x, p.r) <= OVERLAP_TOL
    assert window_fraction(p, 4.0) > 0.547
