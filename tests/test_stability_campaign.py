"""The stability campaign (issue 6): extreme scenes, the engine's critical-step estimate against
the observed blow-up threshold and against an independent linearised limit.

For each case: a run at 0.9 x the estimate survives, and the observed threshold (dt bisected until
the engine stops the run) lies between the estimate and twice it. The table in docs/stability.md
comes from `demlab report --stability docs/stability_table.md`.
"""
import math

import numpy as np
import pytest

from demlab import Contact, Run, Scene, Wall
from demlab import report
from demlab.stability import critical_dt, leapfrog_limit, textbook_limit

CASES = {c.name: c for c in report.CAMPAIGN}


# ---------------------------------------------------------------------- the one-oscillator limit
def _radius(omega, zeta, dt):
    """Spectral radius of the lecture's leapfrog on x'' = -w^2 x - 2 z w x', written out from the
    scheme (state x_k, v_{k+1/2}, a_k; the dashpot sees v_{k+1/2} + a_k dt / 2)."""
    w2, c = omega * omega, 2.0 * zeta * omega
    A = np.zeros((3, 3))
    A[0] = [1.0, dt, 0.0]
    A[2] = [-w2, -w2 * dt - c, -0.5 * c * dt]
    A[1] = [dt * A[2, 0], 1.0 + dt * A[2, 1], dt * A[2, 2]]
    return max(abs(np.linalg.eigvals(A)))


@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.215, 0.5, 1.0, 2.0, 5.0])
def test_leapfrog_limit_is_the_schemes_spectral_radius_one(zeta):
    omega = 357.0
    h = leapfrog_limit(omega, zeta)
    assert _radius(omega, zeta, 0.999 * h) <= 1.0 + 1e-9
    assert _radius(omega, zeta, 1.001 * h) > 1.0 + 1e-6
    # the textbook formula (dashpot at the half step) overestimates the lecture scheme's limit
    if zeta > 0:
        assert textbook_limit(omega, zeta) > 1.01 * h


def test_estimate_counts_wall_contacts():
    """A grain squeezed between two walls feels 2 k_n: omega^2 = 2 k_n / m, not k_n / m."""
    r, kn = 0.5, 1e5
    s = Scene(x=[[0.0, 0.495]], r=[r], contact=Contact(kn=kn),
              walls=[Wall.line((0, 0), (0, 1)), Wall.line((0, 0.99), (0, -1))], run=Run(dt=1e-5))
    m = math.pi * r * r
    est = critical_dt(s)
    assert est.dt == pytest.approx(2.0 / math.sqrt(2.0 * kn / m), rel=1e-12)


def test_travel_mode_allows_for_the_speed_an_impact_adds():
    s = report.impact()
    est = critical_dt(s)
    v, r = np.linalg.norm(s.v[0]), s.r[0]
    a = 0.5 * r / v
    w = math.sqrt(s.contact.kn / s.m[0])
    assert est.mode == "travel"
    assert est.dt == pytest.approx(a / math.sqrt(1 + (a * w / 2) ** 2), rel=1e-12)
    # slow grains: no travel mode
    assert "travel" not in critical_dt(report.hex_box()).modes


# ---------------------------------------------------------------------- the campaign
FAST = [c.name for c in report.CAMPAIGN if not c.slow]
# cases where the blow-up is sharp: the observed threshold is the linearised one (to 3 %)
SHARP = {"single", "damped", "stack", "stiff", "tiny_mass", "mass_ratio", "overdamped", "dense", "size_ratio",
         "kt_ge_kn"}


@pytest.fixture(scope="module")
def results():
    return {}


@pytest.mark.parametrize("name", FAST)
def test_campaign_case(name, results):
    res = report.run_case(CASES[name], long=False)
    results[name] = res
    assert res.stable_at_0_9, f"{name}: a run at 0.9 x the estimate {res.estimate:.4g} blew up: {res.reason}"
    # conservative (the bisection resolves 1 %), not wasteful
    assert 0.98 * res.estimate <= res.observed <= 2.0 * res.estimate, (name, res.estimate, res.observed)
    # the estimate never exceeds the exact linearised limit
    assert res.estimate <= res.linear * (1 + 1e-9)
    if name in SHARP:
        assert res.observed == pytest.approx(res.linear, rel=0.03), (name, res.linear, res.observed)


def test_kt_ge_kn_is_bound_by_the_rotational_mode():
    s = CASES["kt_ge_kn"].build()
    est = critical_dt(s)
    # with k_t = k_n the tangential mode (3 k_t / m*) is faster than the normal one
    assert est.modes["tangential"] < est.modes["normal wall"]
    assert est.dt == pytest.approx(2.0 / math.sqrt(3.0 * s.contact.kt / s.m[0]), rel=1e-12)


def test_size_ratio_grid_finds_the_pairs_but_tests_many_more_candidates():
    """Grid cells are sized by the largest grain: 1:20 puts ~400 small grains in a cell. The grid
    stays correct (same contacts as brute force and sweep-and-prune), at a cost."""
    from demlab.simulation import Simulation
    s = CASES["size_ratio"].build()
    cost = report.broadphase_cost(s)
    assert cost["grid"] > 10 * cost["pairs"]
    assert cost["sap"] < cost["grid"]
    found = {}
    for bp in ("grid", "sap", "brute"):
        with Simulation(s, broadphase=bp, dt=0.1 * critical_dt(s).dt) as sim:
            sim.step(50)
            found[bp] = {tuple(p) for p in sim.contacts()["pairs"].tolist()}
    assert found["grid"] == found["sap"] == found["brute"]
    assert len(found["grid"]) > 100


@pytest.mark.slow
def test_undamped_million_steps_energy_bounded():
    c = CASES["undamped_long"]
    s = c.build()
    from demlab.simulation import Simulation
    with Simulation(s) as sim:
        est = sim.estimate.dt
    out = report.long_run(s, 0.9 * est, c.long_steps)
    assert out["long_steps"] == 1_000_000
    # leapfrog is symplectic: the energy error oscillates, it does not drift
    assert out["energy_drift"] < 0.05
    assert out["position_drift"] < 1e-3


@pytest.mark.slow
def test_resting_grain_does_not_creep():
    c = CASES["resting_long"]
    s = c.build()
    from demlab.simulation import Simulation
    with Simulation(s) as sim:
        est = sim.estimate.dt
    out = report.long_run(s, 0.9 * est, c.long_steps)
    assert out["long_steps"] == 1_000_000
    # the springs hold it: after settling it moves by less than 1e-3 of its radius in 10^6 steps
    assert out["position_drift"] < 1e-3
