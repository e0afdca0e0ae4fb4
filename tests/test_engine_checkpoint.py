"""Checkpoints, serial against parallel, a full neighbour list that grows, and the engine pool.

Same physics as test_engine_broadphase (friction, restitution, no walls, no gravity, grid), so
the pooled engine compiled there serves these scenes.
"""
from __future__ import annotations

import os

import numpy as np
import pytest

from demlab import Simulation
from demlab import engine as eng_mod
from test_engine_support import BIG, friction_scene, moving_packing


@pytest.fixture(scope="module")
def packing():
    return moving_packing(seed=3)


def snapshot(sim):
    st, ct = sim.state(), sim.contacts()
    return dict(x=st["x"], v=st["v"], omega=st["omega"], t=st["t"], pairs=ct["pairs"], delta_t=ct["delta_t"],
                fn=ct["fn"], **{"E_" + k: v for k, v in sim.energies().items()})


def assert_bitwise(a, b):
    for k in a:
        np.testing.assert_array_equal(np.asarray(a[k]), np.asarray(b[k]), err_msg=k)


def test_a_closed_engine_is_reused_by_the_next_simulation(packing):
    x, r, v, omega = packing
    sim = Simulation(friction_scene(x, r, v, omega), pair_capacity=BIG)
    old = sim.eng
    sim.run(steps=10)
    sim.close()
    # other masses, other stiffness, fewer grains: the same physics, so the same compiled engine
    with Simulation(friction_scene(x[:40], r[:40] * 0.98, density=2.0), pair_capacity=BIG) as sim2:
        assert sim2.eng is old
        sim2.run(steps=10)
        assert np.all(np.isfinite(sim2.state()["x"]))


def test_checkpoint_resume_is_bit_for_bit(packing, tmp_path):
    """Save at step k, resume, run to 2k: the same bits as an uninterrupted 2k run (k is not a
    multiple of n_v, so the resumed run rebuilds its list at another step than the original)."""
    x, r, v, omega = packing
    k = 125
    scene = friction_scene(x, r, v, omega, deterministic=True, neighbor_every=10)
    with Simulation(scene, pair_capacity=BIG) as sim:
        sim.run(steps=2 * k)
        ref = snapshot(sim)
    assert np.count_nonzero(ref["delta_t"]) > 20          # friction springs loaded at the end
    path = tmp_path / "run.ckpt.npz"
    with Simulation(scene, pair_capacity=BIG) as sim:
        sim.run(steps=k)
        sim.save_checkpoint(path)
    assert sorted(os.listdir(tmp_path)) == ["run.ckpt.npz"]   # written atomically: no temporary left
    with Simulation.from_checkpoint(path) as sim:
        assert sim.step_count == k
        sim.run(steps=k)
        assert sim.step_count == 2 * k
        got = snapshot(sim)
    assert_bitwise(got, ref)


def test_a_failed_checkpoint_write_leaves_the_old_file(packing, tmp_path, monkeypatch):
    x, r, v, omega = packing
    path = tmp_path / "run.ckpt.npz"
    with Simulation(friction_scene(x, r, v, omega), pair_capacity=BIG) as sim:
        sim.run(steps=20)
        sim.save_checkpoint(path)
        before = path.read_bytes()
        sim.run(steps=20)

        def broken_savez(f, **arrays):
            f.write(b"half a file")
            raise OSError("disk full")

        monkeypatch.setattr(np, "savez", broken_savez)
        with pytest.raises(OSError, match="disk full"):
            sim.save_checkpoint(path)
    assert path.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["run.ckpt.npz"]


def test_serial_and_parallel_modes_agree_bit_for_bit(packing):
    x, r, v, omega = packing
    scene = friction_scene(x, r, v, omega, neighbor_every=10)
    out = {}
    for mode in ("serial", "parallel"):
        with Simulation(scene, mode=mode, pair_capacity=BIG) as sim:
            assert sim.mode == mode
            sim.run(steps=120)
            out[mode] = snapshot(sim)
    assert_bitwise(out["parallel"], out["serial"])


def converging_lattice():
    """36 disks on a square lattice with gaps wider than the skin (no listed pair at first),
    moving towards the centre: the list fills as they pack."""
    r0, a = 0.5, 1.3
    g = np.arange(6) * a
    x = np.array([[i, j] for i in g for j in g])
    v = -0.8 * (x - x.mean(axis=0))
    return friction_scene(x, np.full(36, r0), v, neighbor_every=10, dt=5e-4)


def test_a_full_neighbour_list_grows_and_the_run_goes_on():
    scene = converging_lattice()
    steps = 600                                         # mid-collision: the most pairs
    with Simulation(scene, pair_capacity=BIG) as sim:
        sim.run(steps=steps)
        ref = snapshot(sim)
        key = sim.cfg.key()
    assert len(ref["pairs"]) > 40                       # far more contacts than the small list holds
    # a list of 8 pairs must be a new engine (a pooled one would be large enough): take the pooled
    # ones out while it is built, then put them back so that the grown list can reuse one
    bucket = eng_mod._pool.setdefault(key, [])
    saved = bucket[:]
    bucket.clear()
    try:
        small = Simulation(scene, pair_capacity=8)
    finally:
        bucket.extend(saved)
    tiny = small.eng
    try:
        assert small.summary()["pair_capacity"] == 8
        small.run(steps=steps)
        assert small.summary()["pair_capacity"] > 40
        got = snapshot(small)
    finally:
        small.close()
        if any(e is tiny for e in eng_mod._idle):       # keep the pool to useful engines
            eng_mod.discard(tiny)
    assert_bitwise(got, ref)
