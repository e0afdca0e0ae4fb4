"""The four broad phases against an independent contact set (scipy's k-d tree), Delaunay's known
misses, and tangential springs that survive a rebuild of the neighbour list.

Every scene here has the same physics (friction, restitution, no walls, no gravity): one compiled
engine per broad phase. The first simulation of each is built with a large pair capacity, so that
later modules (test_engine_checkpoint) reuse the pooled engines instead of compiling again.
"""
from __future__ import annotations

import numpy as np
import pytest

from demlab import Simulation
from demlab.broadphase import Delaunay
from test_engine_support import BIG, as_set, friction_scene, moving_packing, relaxed_packing, touching_pairs


@pytest.fixture(scope="module")
def packing():
    return moving_packing()


def run_and_compare(scene, broadphase, steps, every):
    """Run, and at every `every` steps compare the engine's contacts with the k-d tree's."""
    seen = []

    def check(sim):
        st, ct = sim.state(), sim.contacts()
        ref = touching_pairs(st["x"], st["r"])
        seen.append((ref, as_set(ct["pairs"])))

    with Simulation(scene, broadphase=broadphase, pair_capacity=BIG) as sim:
        assert sim.summary()["physics"] == ["normal", "tangential"] and sim.eng.pair_hist
        check(sim)
        sim.run(steps=steps, callback=check, every=every)
        final = sim.state()
        rebuilds = sim.summary()["neighbor_rebuilds"]
    return seen, final, rebuilds


def test_brute_grid_sap_find_exactly_the_reference_contacts(packing):
    x, r, v, omega = packing
    scene = friction_scene(x, r, v, omega, neighbor_every=10)
    finals = {}
    for bp in ("grid", "brute", "sap"):
        seen, finals[bp], rebuilds = run_and_compare(scene, bp, steps=250, every=50)
        assert rebuilds >= 25                              # the list was rebuilt along the way
        for k, (ref, got) in enumerate(seen):
            assert len(ref) > 100                          # a packing with many contacts
            assert got == ref, f"{bp}, sample {k}: missed {sorted(ref - got)[:5]}, extra {sorted(got - ref)[:5]}"
    # the same contacts in the same order: the three trajectories agree to the last bit
    for bp in ("brute", "sap"):
        np.testing.assert_array_equal(finals[bp]["x"], finals["grid"]["x"])
        np.testing.assert_array_equal(finals[bp]["omega"], finals["grid"]["omega"])


def bimodal_packing(seed):
    """30 % big disks (r = 0.6) among small ones (r = 0.12): a strongly polydisperse packing."""
    rng = np.random.default_rng(seed)
    r = np.where(rng.random(150) < 0.3, 0.6, 0.12)
    x, r, _ = relaxed_packing(r, 0.82, seed=seed)
    return x, r


def test_delaunay_misses_contacts_in_a_strongly_polydisperse_packing():
    x, r = bimodal_packing(1)
    scene = friction_scene(x, r)
    ref = touching_pairs(x, r)
    with Simulation(scene, broadphase="delaunay", pair_capacity=BIG) as sim:
        got = as_set(sim.contacts()["pairs"])
    with Simulation(scene, broadphase="brute", pair_capacity=BIG) as sim:
        assert as_set(sim.contacts()["pairs"]) == ref
    assert got < ref                                      # never an extra contact ...
    missed = ref - got
    assert len(missed) >= 5                               # ... but real ones missed (the lecture's warning)
    # the broad phase's own report of its misses (for lessons) names exactly these pairs
    assert as_set(Delaunay().misses(x, r)) == missed


def test_delaunay_missed_contact_exerts_no_force():
    """Two big disks A, B that overlap, with small disks C, D above and below their contact point:
    D lies inside the circle through A, B, C, so the Delaunay edge is C-D and A-B is missed."""
    x = np.array([[-1.0, 0.0], [0.98, 0.0], [0.0, 0.9], [0.0, -0.9]])
    r = np.array([1.0, 1.0, 0.3, 0.3])
    assert touching_pairs(x, r) == {(0, 1)}
    scene = friction_scene(x, r, dt=1e-4)
    for bp, repelled in (("delaunay", False), ("brute", True)):
        with Simulation(scene, broadphase=bp) as sim:
            sim.run(steps=200)
            st = sim.state()
            assert (as_set(sim.contacts()["pairs"]) == {(0, 1)}) == repelled
        moved = np.abs(st["x"][:2] - x[:2]).max()
        assert (moved > 1e-4) == repelled, f"{bp}: A and B moved {moved}"


def test_delaunay_finds_every_contact_of_equal_disks_in_a_dense_lattice():
    r0, rows, cols = 0.5, 12, 12
    a = 2.0 * r0 * 0.99                                   # 1 % overlap with each of 6 neighbours
    x = np.array([[c * a + (row % 2) * a / 2, row * a * np.sqrt(3) / 2] for row in range(rows) for c in range(cols)])
    r = np.full(len(x), r0)
    ref = touching_pairs(x, r)
    assert len(ref) == rows * (cols - 1) + (rows - 1) * (2 * cols - 1)     # 6 neighbours inside
    scene = friction_scene(x, r)
    with Simulation(scene, broadphase="delaunay", pair_capacity=BIG) as sim:
        sim.run(steps=50)
        st = sim.state()
        assert as_set(sim.contacts()["pairs"]) == touching_pairs(st["x"], r)
    assert len(touching_pairs(st["x"], r)) == len(ref)


def test_tangential_springs_survive_a_rebuild(packing):
    """A list rebuilt every step (n_v = 1) and one never rebuilt (n_v = 1000, a skin larger than
    any displacement) carry the same springs: the trajectories agree to round-off."""
    x, r, v, omega = packing
    out = {}
    for nv in (1, 1000):
        scene = friction_scene(x, r, v, omega, neighbor_every=nv, skin=0.5)
        with Simulation(scene, pair_capacity=BIG) as sim:
            sim.run(steps=300)
            out[nv] = (sim.state(), sim.contacts(), sim.summary()["neighbor_rebuilds"])
    (s1, c1, n1), (s2, c2, n2) = out[1], out[1000]
    assert n1 >= 300 and n2 == 1
    # springs are loaded (friction acts), and they are the same springs
    assert np.count_nonzero(np.abs(c2["delta_t"]) > 1e-8) > 50
    assert as_set(c1["pairs"]) == as_set(c2["pairs"])
    np.testing.assert_allclose(s1["x"], s2["x"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(s1["omega"], s2["omega"], rtol=0, atol=1e-9)
