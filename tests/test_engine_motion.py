"""Time integration against closed forms: free fall (exact at whole steps for leapfrog), a grain
bouncing on a wall spring (x(t) known in closed form while in contact) for the convergence order of
each integrator, and the faults a too-large step makes (tunnelling).

Physics: one frictionless, undamped grain, one floor wall, gravity; one engine per integrator.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from demlab import Contact, Run, Scene, Simulation, Wall
from demlab.errors import FaultError, SceneError, StabilityError

KN, R0, G = 1.0e4, 0.5, 9.81
M = math.pi * R0 ** 2
OMEGA = math.sqrt(KN / M)                          # grain on a wall: m* = m
FLOOR = Wall.line((0.0, 0.0), (0.0, 1.0))


def grain(x, v, dt, integrator="leapfrog", **run):
    return Scene(x=x, r=[R0] * len(x), v=v, contact=Contact(kn=KN), walls=[FLOOR],
                 run=Run(gravity=(0.0, -G), dt=dt, integrator=integrator, **run))


# ------------------------------------------------------------------ free fall
def test_free_fall_is_exact_at_whole_steps():
    """Leapfrog started with v_1/2 = v_0 + a_0 dt/2 puts x_k = x_0 + v_0 t + g t^2/2 exactly (a
    constant force: the scheme's error vanishes), and the whole-step velocity v_0 + g t."""
    x0, v0, dt = np.array([[3.0, 100.0], [10.0, 50.0]]), np.array([[1.5, 2.0], [-1.0, 0.0]]), 1e-3
    g = np.array([0.0, -G])
    rows = []
    with Simulation(grain(x0, v0, dt)) as sim:
        sim.run(steps=2000, callback=lambda s: rows.append(s.state()), every=100)
    assert len(rows) == 20
    for s in rows:
        t = s["t"]
        np.testing.assert_allclose(s["x"], x0 + v0 * t + 0.5 * g * t * t, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(s["v"], v0 + g * t, rtol=1e-12, atol=1e-12)
    assert rows[-1]["t"] == pytest.approx(2.0, rel=1e-12)


# ------------------------------------------------------------------ a grain on a wall spring
def spring_exact(t, v_in):
    """Height of a grain that touches the floor at t = 0 going down at v_in, while in contact:
    m y'' = -k_n (y - r) - m g  ->  y - r = -(g/w^2)(1 - cos wt) - (v_in/w) sin wt."""
    return R0 - (G / OMEGA ** 2) * (1 - np.cos(OMEGA * t)) - (v_in / OMEGA) * np.sin(OMEGA * t)


def spring_error(integrator, dt, v_in=1.0):
    """Largest height error over the first half of the contact (it lasts a bit more than pi/w)."""
    steps = int(round(0.5 * math.pi / OMEGA / dt))
    errs = []

    def grab(sim):
        s = sim.state()
        errs.append(abs(s["x"][0, 1] - spring_exact(s["t"], v_in)))

    with Simulation(grain([[0.0, R0]], [[0.0, -v_in]], dt, integrator)) as sim:
        sim.run(steps=steps, callback=grab, every=1, check_every=steps)
        assert sim.contacts()["wall_delta_n"][0] < 0   # still in contact: the closed form holds
        final = sim.state()["x"][0, 1]
    return max(errs), final


_ERRORS: dict = {}


def spring_errors(name):
    """(largest error, final height) at three steps, each half the one before (cached per module)."""
    if name not in _ERRORS:
        base = 0.5 * math.pi / OMEGA / 60          # 60 steps for the quarter period to start
        _ERRORS[name] = [spring_error(name, base / 2 ** k) for k in range(3)]
    return _ERRORS[name]


# each integrator is one more compiled engine: the comparison schemes are marked slow
@pytest.mark.parametrize("name,order", [("leapfrog", 2),
                                        pytest.param("velocity_verlet", 2, marks=pytest.mark.slow),
                                        pytest.param("symplectic_euler", 1, marks=pytest.mark.slow),
                                        pytest.param("explicit_euler", 1, marks=pytest.mark.slow)])
def test_convergence_order_on_a_wall_spring(name, order):
    errs = [e for e, _ in spring_errors(name)]
    ratios = [errs[k] / errs[k + 1] for k in range(len(errs) - 1)]
    for q in ratios:                               # halving dt divides the error by 2^order
        assert q == pytest.approx(2.0 ** order, rel=0.05), f"{name}: error ratios {ratios}"
    amplitude = 1.0 / OMEGA
    assert errs[-1] < (1e-3 if order == 2 else 2e-2) * amplitude


@pytest.mark.slow
def test_velocity_verlet_positions_are_leapfrog_positions():
    """The two schemes generate the same positions (they differ in where v is stored)."""
    for (_, a), (_, b) in zip(spring_errors("leapfrog"), spring_errors("velocity_verlet")):
        assert a == pytest.approx(b, abs=1e-12)


# ------------------------------------------------------------------ faults
def test_a_grain_about_to_tunnel_through_the_wall_stops_the_run():
    """Grain 1 falls at 100 length/time with dt = 5e-3 (below the spring's limit, but a step moves
    it by a whole radius; check_dt = false, since the estimate refuses it): the run stops with an
    error naming grain 1 and the step."""
    x = [[5.0, 20.0], [0.0, 3.0]]
    v = [[0.0, 0.0], [0.0, -100.0]]
    assert 5e-3 < 2.0 / OMEGA
    with Simulation(grain(x, v, 5e-3, check_dt=False)) as sim:
        with pytest.raises((FaultError, StabilityError)) as info:
            sim.run(steps=100)
        msg = str(info.value)
        assert "grain 1" in msg and "step 1" in msg and "dt" in msg
        assert sim.state()["x"][1, 1] > 0.0        # stopped before it crossed the floor


def test_a_fast_grain_below_the_tunnel_limit_bounces():
    """The same grain at a step that moves it a tenth of a radius bounces back elastically."""
    x = [[5.0, 20.0], [0.0, 3.0]]
    v = [[0.0, 0.0], [0.0, -10.0]]
    with Simulation(grain(x, v, 5e-4)) as sim:
        sim.run(steps=2000)
        s = sim.state()
    assert s["x"][1, 1] > R0 and s["v"][1, 1] > 0          # above the floor, going up
    vy = s["v"][1, 1]
    assert 0.5 * vy ** 2 + G * s["x"][1, 1] == pytest.approx(0.5 * 10.0 ** 2 + G * 3.0, rel=1e-3)


def test_a_grain_far_outside_the_grid_is_refused_before_the_run():
    """The grid hashes cells of 32-bit coordinates: a grain beyond half their range is refused up
    front, naming the grain and the fix, not wrapped onto another cell. (The engine's own guard,
    Halt.FAR, stays for a grain that would travel there during a run; with half the range kept as
    room and the tunnelling check capping a step at r/2, no short run can reach it.)"""
    x = [[0.0, 1.0], [1.0e12, 1.0]]
    with pytest.raises(SceneError, match=r"grain 1 .*beyond the grid's reach.*fix: .*sap"):
        Simulation(grain(x, [[0.0, 0.0], [0.0, 0.0]], 1e-4))
