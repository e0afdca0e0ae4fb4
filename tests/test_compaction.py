"""DEM compaction (demlab.packing.compaction) against published packing physics.

References: frictionless 50:50 bidisperse disks (radius ratio 1.4) jam at phi_J = 0.842
(O'Hern, Silbert, Liu & Nagel, PRE 68, 011306, 2003), with the isostatic coordination z = 2d = 4
once rattlers are removed; frictional disks come to rest between the frictional isostatic value
z = d + 1 = 3 and 4. At static equilibrium the Love–Weber stress of a box of grains equals the
wall pressure (the virial theorem): checked against the wall forces measured by the engine.
"""
import math

import numpy as np
import pytest

from demlab.errors import FaultError, SceneError
from demlab.packing import Box, Packing, hopper, pack
from demlab.packing.compaction import (compact_to_pressure, container_walls, find_rattlers, grow_radii,
                                       love_weber_stress, settle)

BIDISPERSE = [(0.5, 0.5), (0.7, 0.5)]      # O'Hern's 1:1.4 mixture
OVERLAP_TOL = 0.01                          # largest overlap / smaller diameter after compaction
KN = 1.0e5


@pytest.fixture(scope="module")
def front_start():
    # the advancing front gives a dense, contact-free start of ~250 grains (cheap to compact)
    return pack("front", radius=BIDISPERSE, box=[0, 0, 20, 20], seed=1)


@pytest.fixture(scope="module")
def jammed(front_start):
    # a target above random close packing: growth must stop on jamming
    return grow_radii(front_start, target_fraction=0.9)


def test_radius_growth_jams_near_random_close_packing(jammed):
    assert jammed.jammed and jammed.converged
    assert "jammed" in jammed.reason
    # bulk fraction (2 diameters away from the walls) against phi_J = 0.842
    assert 0.82 <= jammed.fraction_bulk <= 0.86, jammed.fraction_bulk
    # walls lower the fraction next to them: the whole box is looser than its bulk
    assert jammed.fraction < jammed.fraction_bulk
    assert jammed.max_overlap < OVERLAP_TOL
    # at rest, jammed: a positive pressure of the order of the jamming threshold (1e-3 kn)
    assert 1e-5 * KN <= jammed.pressure <= 1.5e-3 * KN


def test_jammed_frictionless_packing_is_isostatic(jammed):
    assert 3.8 <= jammed.z_bulk <= 4.4, jammed.z_bulk
    # rattlers are a few percent of a jammed packing, and removing them raises z
    assert 0 < jammed.n_rattlers < 0.15 * len(jammed.r)
    assert jammed.z_no_rattlers > jammed.z


def test_radius_growth_reports_its_cost(jammed, front_start):
    assert jammed.steps > 0 and jammed.wall_s > 0 and jammed.total_s >= jammed.wall_s
    assert jammed.history[-1]["step"] == jammed.steps
    # every radius grew by the same factor
    f = jammed.r / front_start.r
    assert np.allclose(f, f[0]) and f[0] > 1.0
    assert jammed.fraction == pytest.approx(front_start.fraction * f[0] ** 2)


def test_pressure_servo_reaches_the_target_and_love_weber_agrees(front_start):
    P = 1e-3 * KN
    res = compact_to_pressure(front_start, P, tolerance=0.02)
    assert res.converged
    # wall pressures measured by the engine (Simulation.wall_forces), each over its length
    assert abs(res.wall_pressure.mean() - P) <= 0.02 * P
    assert np.all(np.abs(res.wall_pressure - P) <= 0.1 * P)
    # the virial: Love–Weber mean stress (contacts and walls) = mean wall pressure
    assert 0.5 * np.trace(res.stress) == pytest.approx(res.wall_pressure.mean(), rel=0.1)
    # the grain-grain contacts alone, in the bulk window, carry the same mean stress
    assert 0.5 * np.trace(res.stress_bulk) == pytest.approx(res.wall_pressure.mean(), rel=0.1)
    # the walls moved in: the box shrank, the packing densified towards jamming
    x0, y0, x1, y1 = res.container.box
    assert (x1 - x0) < 20 and (y1 - y0) < 20
    assert front_start.fraction < res.fraction < 0.86
    assert res.max_overlap < OVERLAP_TOL
    assert res.steps > 0


def test_gravity_settling_comes_to_rest():
    p = pack("deposit", radius=[0.4, 0.6], box=[0, 0, 14, 14], seed=3)
    g = 9.81
    res = settle(p, gravity=(0.0, -g))
    # the threshold, computed here from the grains: 1e-4 m g d per grain
    m = math.pi * p.r ** 2
    assert res.kinetic_energy < 1e-4 * len(p.r) * m.mean() * g * 2 * p.r.mean()
    assert res.converged and res.steps > 0
    # a frictional (mu = 0.5) random packing at rest: between the frictional isostatic value 3
    # and the frictionless one 4, denser than random placement, looser than jamming
    assert 3.0 <= res.z_bulk <= 4.0, res.z_bulk
    assert 0.74 <= res.fraction_bulk <= 0.85, res.fraction_bulk
    assert res.max_overlap < OVERLAP_TOL
    # the grains are below where they started (they fell) and inside the box
    assert np.mean(res.x[:, 1]) <= np.mean(p.x[:, 1]) + 1e-9
    assert np.all(res.x[:, 1] - res.r > -OVERLAP_TOL * 2 * res.r)


def test_love_weber_of_a_grain_between_two_walls_by_hand():
    # one grain of radius a squeezed by the walls x = 0 and x = L with force F each: the mean
    # stress of the box is sigma_xx = 2 F (a - delta) / A, nothing else
    a, delta, F, L, H = 1.0, 0.01, 5.0, 2 * 1.0 - 2 * 0.01, 3.0
    x = np.array([[L / 2, 1.5]])
    walls = container_walls(Box(0, 0, L, H))     # bottom, right, top, left
    ct = dict(pairs=np.zeros((0, 2), int), fn=np.zeros(0), ft=np.zeros(0),
              wall_pairs=np.array([[0, 1], [0, 3]]), wall_fn=np.array([F, F]))
    s = love_weber_stress(x, np.array([a]), ct, walls, L * H)
    assert s == pytest.approx(np.array([[2 * F * (a - delta) / (L * H), 0], [0, 0]]))


def test_love_weber_of_a_pair_by_hand():
    # two grains along y pressed together with fn: sigma_yy = fn l / A
    x = np.array([[0.0, 0.0], [0.0, 0.9]])
    ct = dict(pairs=np.array([[0, 1]]), fn=np.array([2.0]), ft=np.array([0.0]))
    s = love_weber_stress(x, np.array([0.5, 0.5]), ct, [], 10.0)
    assert s == pytest.approx(np.array([[0, 0], [0, 2.0 * 0.9 / 10.0]]))


def test_rattlers_are_removed_round_after_round():
    # a triangle 0-1-2, each grain also on a wall; grain 3 hangs on 2 and holds 4, which
    # touches two walls: 3 (2 contacts) goes first, then 4 (left with its 2 walls)
    pairs = np.array([[0, 1], [1, 2], [0, 2], [2, 3], [3, 4]])
    wall_pairs = np.array([[0, 0], [1, 1], [2, 2], [4, 0], [4, 3]])
    assert find_rattlers(5, pairs, wall_pairs, min_contacts=3).tolist() == [False, False, False, True, True]
    # the frictional criterion (2 contacts) keeps them all
    assert find_rattlers(5, pairs, wall_pairs, min_contacts=2).tolist() == [False] * 5


def test_bad_requests_give_clear_errors(front_start):
    with pytest.raises(SceneError, match="target_fraction"):
        grow_radii(front_start, target_fraction=1.2)
    with pytest.raises(SceneError, match="above target_fraction"):
        grow_radii(front_start, target_fraction=0.5)
    with pytest.raises(SceneError, match="Packing"):
        grow_radii(np.zeros((3, 2)))
    with pytest.raises(SceneError, match="pressure"):
        compact_to_pressure(front_start, -1.0)
    with pytest.raises(SceneError, match="box container"):
        h = pack("random", n=40, radius=0.5, container=hopper(12, 16, 3, 5), seed=1)
        compact_to_pressure(h, 100.0)
    with pytest.raises(SceneError, match="grain 0"):
        bad = Packing(x=np.array([[30.0, 5.0], [5.0, 5.0]]), r=np.array([0.5, 0.5]), container=Box(0, 0, 10, 10))
        grow_radii(bad)
    with pytest.raises(FaultError, match="max_steps"):
        grow_radii(front_start, target_fraction=0.9, max_steps=200)


@pytest.mark.slow
def test_denser_start_compacts_cheaper():
    """The lecture's point: the same target from a denser geometric start takes fewer steps."""
    box = [0, 0, 24, 24]
    steps = {}
    for method, kw in (("random", {"fraction": 0.45}), ("voronoi", {"fraction": 0.6}), ("front", {})):
        p = pack(method, radius=BIDISPERSE, box=box, seed=2, **kw)
        res = grow_radii(p, target_fraction=0.8)
        assert res.converged and not res.jammed
        assert res.fraction == pytest.approx(0.8)
        steps[method] = res.steps
    assert steps["front"] < steps["voronoi"] < steps["random"], steps
