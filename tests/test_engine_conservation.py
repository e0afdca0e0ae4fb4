"""Conservation laws: momentum and angular momentum on random scenes (hypothesis), and the energy of
a gas in a box, elastic and damped, with the engine's bookkeeping.

Momentum scenes share test_engine_broadphase's physics (friction, no walls, no gravity); the gas
is frictionless in a box of 4 line walls (the physics test_engine_contact reuses).
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, example, given, settings
from hypothesis import strategies as st

from demlab import Contact, Run, Scene, Simulation, Wall
from test_engine_support import FRICTION, box, box_scene, friction_scene, random_gas

# ------------------------------------------------------------------ momentum


@st.composite
def cluster(draw):
    """2 to 8 grains on a jittered lattice, moving towards each other and spinning: they collide."""
    n = draw(st.integers(2, 8))
    floats = lambda lo, hi, k: np.array(draw(st.lists(st.floats(lo, hi), min_size=k, max_size=k)))
    r = floats(0.3, 0.6, n)
    cols = int(np.ceil(np.sqrt(n)))
    base = np.array([[k % cols, k // cols] for k in range(n)], float) * 1.4
    x = base + floats(-0.05, 0.05, 2 * n).reshape(n, 2)
    x *= np.maximum(1.0, (r[:, None] + r[None, :] + 0.02) / np.maximum(
        np.linalg.norm(x[:, None] - x[None], axis=2) + np.eye(n) * 1e9, 1e-9)).max()   # no initial overlap
    v = -1.5 * (x - x.mean(axis=0)) + floats(-0.5, 0.5, 2 * n).reshape(n, 2)
    omega = floats(-3.0, 3.0, n)
    density = floats(0.5, 3.0, n)
    mu = draw(st.floats(0.1, 1.0))
    return x, r, v, omega, density, mu


def momenta(sim):
    s = sim.state()
    m, inertia = s["m"], sim.scene.inertia
    p = (m[:, None] * s["v"]).sum(axis=0)
    lin = m * (s["x"][:, 0] * s["v"][:, 1] - s["x"][:, 1] * s["v"][:, 0])
    return p, float(lin.sum() + (inertia * s["omega"]).sum()), s


@pytest.fixture(scope="module", autouse=True)
def engine_for_eight():
    """Build (or take from the pool) an engine for 8 grains first, so that every example fits it."""
    x = np.array([[k * 1.4, 0.0] for k in range(8)])
    with Simulation(friction_scene(x, np.full(8, 0.5), dt=1e-4)):
        pass


def run_cluster(scene_args):
    x, r, v, omega, density, mu = scene_args
    contact = Contact(kn=FRICTION.kn, restitution=FRICTION.restitution, kt=FRICTION.kt, mu=mu)
    scene = friction_scene(x, r, v, omega, contact=contact, density=density, dt_factor=0.05)
    with Simulation(scene) as sim:
        p0, l0, s0 = momenta(sim)
        for _ in range(8):
            sim.step(50)
        p1, l1, _ = momenta(sim)
    m = s0["m"]
    p_scale = float(np.sum(m * np.linalg.norm(s0["v"], axis=1))) + 1e-300
    l_scale = float(np.sum(m * np.linalg.norm(s0["x"], axis=1) * np.linalg.norm(s0["v"], axis=1))
                    + np.sum(sim.scene.inertia * np.abs(s0["omega"]))) + 1e-300
    return (p0, p1, p_scale), (l0, l1, l_scale)


# two grains overlapping and sliding past each other: a frictional contact from the first step
SLIDING_PAIR = (np.array([[0.0, 0.0], [0.99, 0.0]]), np.array([0.5, 0.5]), np.array([[0.0, 1.0], [0.0, -1.0]]),
                np.zeros(2), np.ones(2), 0.5)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cluster())
@example(SLIDING_PAIR)
def test_momentum_is_conserved(scene_args):
    """Every pair force is applied once to each grain, with opposite signs (Newton's third law):
    the total momentum stays constant to round-off, collisions or not."""
    (p0, p1, scale), _ = run_cluster(scene_args)
    np.testing.assert_allclose(p1, p0, rtol=0, atol=1e-12 * scale)


@settings(max_examples=10, deadline=None, phases=[Phase.explicit, Phase.generate],
          suppress_health_check=[HealthCheck.too_slow])
@given(cluster())
@example(SLIDING_PAIR)
def test_angular_momentum_is_conserved_with_friction(scene_args):
    """Orbital plus spin angular momentum, sum m x cross v + I omega, is conserved when the torque
    of each tangential force balances the moment of the pair force (arms summing to |x_j - x_i|)."""
    _, (l0, l1, scale) = run_cluster(scene_args)
    assert abs(l1 - l0) <= 1e-10 * scale, f"angular momentum drifted by {(l1 - l0) / scale:.2e} of its scale"


# ------------------------------------------------------------------ energy of a gas in a box
SIDE = 10.0


def sample_energies(scene, steps, every):
    rows, seen = [], set()

    def grab(sim):
        en = sim.energies()
        rows.append([en["kinetic"], en["elastic"], en["dissipated"], en["wall_work"], en["potential"], en["total"]])
        seen.update(tuple(p) for p in sim.contacts()["pairs"].tolist())

    # one capacity for every gas: the default (from the pairs listed at t = 0) differs by a few
    # pairs between gases, and an engine with a smaller list cannot serve the next one
    with Simulation(scene, pair_capacity=256) as sim:
        assert sim.summary()["physics"] == ["normal", "walls"]
        grab(sim)
        sim.run(steps=steps, callback=grab, every=every, check_every=1000)
    return np.array(rows), seen


def test_elastic_gas_conserves_energy():
    x, r, v = random_gas(40, SIDE, seed=11, speed=2.0)
    scene = box_scene(x, r, v, contact=Contact(kn=1.0e3, restitution=1.0), side=SIDE, dt_factor=0.05)
    E, seen = sample_energies(scene, steps=6000, every=100)
    mech = E[:, 0] + E[:, 1]
    assert len(seen) > 60                              # many distinct grain-grain collisions
    assert np.all(E[:, 2] == 0.0) and np.all(E[:, 3] == 0.0)   # e = 1: nothing dissipated
    assert np.max(np.abs(mech - mech[0])) <= 2e-3 * mech[0]


def test_damped_gas_energy_never_rises_and_the_books_balance():
    x, r, v = random_gas(40, SIDE, seed=12, speed=2.0)
    scene = box_scene(x, r, v, contact=Contact(kn=1.0e3, restitution=0.7), side=SIDE, dt_factor=0.05)
    E, seen = sample_energies(scene, steps=6000, every=100)
    mech = E[:, 0] + E[:, 1]
    e0 = mech[0]
    assert len(seen) > 40
    # kinetic + elastic goes down, up to leapfrog's O(dt^2) wobble during a contact
    assert np.all(np.diff(mech) <= 2e-3 * e0)
    assert mech[-1] < 0.5 * e0                          # most of it is gone ...
    # ... into the dashpots: total = KE + PE + elastic + dissipated - wall_work stays put
    np.testing.assert_allclose(E[:, 0] + E[:, 4] + E[:, 1] + E[:, 2] - E[:, 3], E[:, 5], rtol=1e-12)
    assert np.max(np.abs(E[:, 5] - E[0, 5])) <= 0.01 * e0
    assert np.all(np.diff(E[:, 2]) >= 0)                # dissipation only accumulates


def test_a_moving_wall_does_work_and_the_books_still_balance():
    """The right wall of the box moves in at constant speed through a damped gas: the gas gains the
    wall's work, and total = KE + elastic + dissipated - wall_work stays put."""
    x, r, v = random_gas(40, SIDE, seed=13, speed=0.5)
    walls = box(0.0, 0.0, SIDE, SIDE)
    walls[3] = Wall.line((SIDE, 0.0), (-1.0, 0.0), velocity=(-0.5, 0.0))
    scene = Scene(x=x, r=r, v=v, contact=Contact(kn=1.0e3, restitution=0.7), walls=walls, run=Run(dt_factor=0.05))
    E, _ = sample_energies(scene, steps=6000, every=100)
    e0 = E[0, 0]
    assert E[-1, 3] > 0.5 * e0                          # the wall pushed on the gas
    assert np.max(np.abs(E[:, 5] - E[0, 5])) <= 0.01 * max(e0, E[-1, 3])
