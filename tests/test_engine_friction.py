"""Friction, rotation and rolling resistance against rigid-body mechanics: a disk
rolling and one sliding down an incline, an oblique impact in gross sliding, and a disk braked by
rolling resistance.

Physics: friction + walls + gravity + restitution (one engine), then the same with rolling
resistance (a second one). Every scene is one disk on one line wall.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from demlab import Contact, Run, Scene, Simulation, Wall

KN, KT, R0, G = 1.0e5, 2.0e4, 0.5, 9.81
M = math.pi * R0 ** 2
INERTIA = 0.5 * M * R0 ** 2


def on_incline(theta, mu, mu_roll=0.0, v0=0.0):
    """A disk resting on a line wall tilted by theta (its equilibrium overlap m g cos(theta) / k_n),
    optionally rolling downhill at v0 without slip. Returns the scene, the unit normal and the
    downhill unit tangent."""
    n = np.array([-math.sin(theta), math.cos(theta)])
    down = -np.array([math.cos(theta), math.sin(theta)])
    overlap = M * G * math.cos(theta) / KN
    contact = Contact(kn=KN, restitution=0.5, kt=KT, mu=mu, mu_roll=mu_roll)
    # rolling without slip downhill: v + omega z x (-r n) = 0
    scene = Scene(x=[(R0 - overlap) * n], r=[R0], v=[v0 * down], omega=[v0 / R0], contact=contact,
                  walls=[Wall.line((0.0, 0.0), n)], run=Run(gravity=(0.0, -G), dt=1e-4))
    return scene, n, down


def track(scene, duration, every, t_from, n, down):
    """Downhill velocity, spin, and slip velocity of the contact point, sampled; a linear fit of
    the velocities after t_from gives the accelerations (the contact's small elastic wobble
    averages out)."""
    t, v, w, slip = [], [], [], []

    def grab(sim):
        s = sim.state()
        vel, om = s["v"][0], s["omega"][0]
        arm = -R0 * n
        t.append(s["t"])
        v.append(vel @ down)
        w.append(om)
        slip.append((vel + om * np.array([-arm[1], arm[0]])) @ down)

    with Simulation(scene) as sim:
        sim.run(duration=duration, callback=grab, every=every)
        physics = sim.summary()["physics"]
    t, v, w, slip = map(np.array, (t, v, w, slip))
    k = t >= t_from
    return np.polyfit(t[k], v[k], 1)[0], np.polyfit(t[k], w[k], 1)[0], slip[k], v[k], physics


@pytest.mark.parametrize("theta_deg,mu", [(20.0, 0.5), (30.0, 0.2)])
def test_disk_rolls_down_an_incline(theta_deg, mu):
    theta = math.radians(theta_deg)
    assert mu >= math.tan(theta) / 3                     # the rolling condition
    scene, n, down = on_incline(theta, mu)
    a, alpha, slip, v, physics = track(scene, 1.0, 100, 0.1, n, down)
    assert physics == ["normal", "tangential", "walls", "gravity"]
    assert a == pytest.approx(2.0 / 3.0 * G * math.sin(theta), rel=0.01)
    assert alpha * R0 == pytest.approx(a, rel=0.01)     # no slip: a = alpha r
    assert np.max(np.abs(slip)) < 0.01 * np.max(v)


@pytest.mark.parametrize("theta_deg,mu", [(30.0, 0.1), (40.0, 0.2)])
def test_disk_slides_down_an_incline(theta_deg, mu):
    theta = math.radians(theta_deg)
    assert mu < math.tan(theta) / 3                      # it must slip
    scene, n, down = on_incline(theta, mu)
    a, alpha, slip, _, _ = track(scene, 1.0, 100, 0.1, n, down)
    assert a == pytest.approx(G * (math.sin(theta) - mu * math.cos(theta)), rel=0.01)
    assert alpha == pytest.approx(2.0 * mu * G * math.cos(theta) / R0, rel=0.01)
    assert np.all(slip > 0)                             # sliding the whole time


@pytest.mark.parametrize("e", [0.5, 0.9])
def test_oblique_impact_in_gross_sliding(e):
    """v_t / v_n = 10: the contact point slides during the whole impact, so the tangential impulse is
    mu times the normal one: delta v_t = mu (1 + e) v_n, delta(omega r) = 2 mu (1 + e) v_n. The
    speeds are high against g t_c so that gravity adds < 0.5 % to the normal impulse."""
    mu, vn, vt = 0.3, 20.0, 200.0
    floor = Wall.line((0.0, 0.0), (0.0, 1.0))
    scene = Scene(x=[[0.0, R0 + 1e-3]], r=[R0], v=[[vt, -vn]], walls=[floor],
                  contact=Contact(kn=KN, restitution=e, kt=KT, mu=mu), run=Run(gravity=(0.0, -G), dt=2e-5))
    with Simulation(scene) as sim:
        sim.run(steps=1000)                              # t_c ~ 9 ms: the disk has left the floor
        s = sim.state()
        assert len(sim.contacts()["wall_pairs"]) == 0
    dvt = vt - s["v"][0, 0]
    dwr = -s["omega"][0] * R0                            # spun clockwise (backspin on a +x slide)
    assert s["v"][0, 1] == pytest.approx(e * vn, rel=0.02)
    assert dvt == pytest.approx(mu * (1 + e) * vn, rel=0.03)
    assert dwr == pytest.approx(2 * mu * (1 + e) * vn, rel=0.03)
    # both come from the same tangential impulse J: delta v_t = J/m, delta(omega r) = J r^2 / I = 2 J/m
    assert dwr == pytest.approx(2.0 * dvt, rel=1e-9)


@pytest.mark.parametrize("mu_roll", [0.05, 0.2])
def test_rolling_resistance_brakes_a_rolling_disk(mu_roll):
    """A disk rolling on a flat wall, braked by the resisting moment M = mu_roll r m g (the bound,
    reached while it rolls): a = -M / (r m (1 + I / (m r^2))) = -(2/3) mu_roll g."""
    scene, n, down = on_incline(0.0, 0.5, mu_roll=mu_roll, v0=1.0)
    a_ref = -(2.0 / 3.0) * mu_roll * G
    stop = 1.0 / abs(a_ref)
    a, alpha, slip, v, physics = track(scene, 0.6 * stop, 50, 0.05 * stop, n, down)
    assert physics == ["normal", "tangential", "rolling", "walls", "gravity"]
    assert a == pytest.approx(a_ref, rel=0.01)
    # it rolls: the contact point only wobbles on the tangential spring, it does not slide
    assert abs(np.mean(slip)) < 2e-3 and np.max(np.abs(slip)) < 0.05
    assert v[-1] > 0.3                                   # still rolling when measured


def test_rolling_resistance_stops_the_disk_and_holds_it():
    """Once stopped, the rolling spring holds the disk (it rocks a little on its springs, which
    have no dashpot, but does not creep or roll back), where constant deceleration puts it."""
    mu_roll, v0 = 0.2, 0.5
    scene, n, down = on_incline(0.0, 0.5, mu_roll=mu_roll, v0=v0)
    stop = v0 / ((2.0 / 3.0) * mu_roll * G)
    xs = []
    with Simulation(scene) as sim:
        sim.run(duration=stop + 0.1)
        sim.run(duration=0.5, callback=lambda s: xs.append(s.state()["x"][0, 0]), every=20)
    xs = np.array(xs)
    assert np.ptp(xs) < 1e-3 * R0
    assert np.mean(xs) * down[0] == pytest.approx(v0 ** 2 / (2 * (2.0 / 3.0) * mu_roll * G), rel=0.02)
