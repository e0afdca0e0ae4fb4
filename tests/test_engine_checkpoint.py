"""Checkpoints, serial against parallel, a full neighbour list that grows, and the engine pool.

Same physics as test_engine_broadphase (friction, restitution, no walls, no gravity, grid), so
the pooled engine compiled there serves these scenes.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from demlab import Contact, Run, Scene, Simulation, Wall
from demlab import engine as eng_mod
from demlab.engine import Engine
from demlab.errors import SceneError
from test_engine_support import BIG, friction_scene, moving_packing, random_gas


@pytest.fixture(scope="module")
def packing():
    return moving_packing(seed=3)


def snapshot(sim):
    st, ct = sim.state(), sim.contacts()
    walls = {k: ct[k] for k in ("wall_pairs", "wall_fn", "wall_delta_t") if k in ct}
    return dict(x=st["x"], v=st["v"], omega=st["omega"], t=st["t"], pairs=ct["pairs"], delta_t=ct["delta_t"],
                fn=ct["fn"], **walls, **{"E_" + k: v for k, v in sim.energies().items()})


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


def walled_scene(steps=1000, seed=4, wall_speed=1.0):
    """Friction, gravity, a closed box whose lid moves down and a moving segment inside: every
    piece of state a checkpoint must carry (wall travel, wall springs, the list's reference
    positions and schedule)."""
    x, r, v = random_gas(56, 8.0, seed, r_min=0.3, r_max=0.4, speed=1.0)
    clear = np.abs(x[:, 1] - 4.0) > 0.6          # none on the segment
    x, r, v = x[clear], r[clear], v[clear]
    walls = [Wall.line((0, 0), (0, 1)), Wall.line((0, 0), (1, 0)), Wall.line((8, 0), (-1, 0)),
             Wall.line((0, 8), (0, -1), velocity=(0.0, -0.4 * wall_speed)),
             Wall.segment((2.5, 3.9), (5.0, 4.1), velocity=(0.2 * wall_speed, 0.0))]
    return Scene(x=x, r=r, v=v, contact=Contact(kn=1.0e4, restitution=0.5, kt=2.0e3, mu=0.4), walls=walls,
                 run=Run(gravity=(0.0, -10.0), dt=1.0e-3, steps=steps, deterministic=True, neighbor_every=10,
                         output_every=50))


def engine_list(sim):
    st = sim.eng.st.to_numpy()
    npairs = int(st[Engine.NPAIRS])
    return dict(nb_start=sim.eng.nb_start.to_numpy()[:sim.n + 1], pair_j=sim.eng.pair_j.to_numpy()[:npairs],
                builds=st[Engine.NBUILD], last=st[Engine.LAST])


def test_resume_with_walls_gravity_friction_and_moving_walls_is_bit_for_bit(tmp_path):
    """Killed at step k (not a multiple of n_v), resumed: the same bits as the uninterrupted run,
    and the same neighbour list, rebuilt at the same steps, 23 steps after the resume."""
    scene = walled_scene()
    k = 717
    with Simulation(scene) as sim:
        sim.run(steps=k + 23)
        list_ref = engine_list(sim)
        sim.run(steps=k - 23)
        ref = snapshot(sim)
        walls_ref = [w.to_dict() for w in sim.walls_now()]
    assert len(ref["pairs"]) > 20 and np.count_nonzero(ref["delta_t"]) > 10       # a settled bed, springs loaded
    assert len(ref["wall_pairs"]) > 5
    path = tmp_path / "run.ckpt.npz"
    with Simulation(scene) as sim:
        sim.run(steps=k)
        sim.save_checkpoint(path)
    with Simulation.from_checkpoint(path, scene) as sim:
        sim.run(steps=23)
        got_list = engine_list(sim)
        sim.run(steps=k - 23)
        got = snapshot(sim)
        walls_got = [w.to_dict() for w in sim.walls_now()]
    assert_bitwise(got_list, list_ref)
    assert_bitwise(got, ref)
    assert walls_got == walls_ref


def test_a_checkpoint_of_another_scene_or_a_damaged_one_is_refused(tmp_path):
    scene = walled_scene(steps=10)
    path = tmp_path / "checkpoint.npz"
    with Simulation(scene) as sim:
        sim.run(steps=10)
        sim.save_checkpoint(path)
    other = walled_scene(steps=10, seed=5)
    with pytest.raises(SceneError, match="another scene"):
        Simulation.from_checkpoint(path, other)
    longer = walled_scene(steps=2000)          # only the run's length (and allow_long) may change
    longer.run.allow_long = True
    Simulation.from_checkpoint(path, longer).close()
    stiffer = walled_scene(steps=10)
    stiffer.contact.kn *= 1.0000001
    with pytest.raises(SceneError, match="another scene"):
        Simulation.from_checkpoint(path, stiffer)
    data = path.read_bytes()
    for name, content in (("truncated", data[:len(data) // 2]), ("garbage", b"not a zip at all"),
                          ("flipped", data[:200] + bytes([data[200] ^ 0xFF]) + data[201:])):
        bad = tmp_path / f"{name}.npz"
        bad.write_bytes(content)
        with pytest.raises(SceneError, match="cannot be used"):
            Simulation.from_checkpoint(bad, scene)
    with pytest.raises(SceneError, match="does not exist"):
        Simulation.from_checkpoint(tmp_path / "missing.npz")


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


def _demlab(*args, **kw):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([os.getcwd()] + os.environ.get("PYTHONPATH", "").split(os.pathsep)),
               DEMLAB_PROGRESS="0")
    return subprocess.Popen([sys.executable, "-m", "demlab", "run", *args, "--quiet"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, **kw)


@pytest.mark.slow
def test_a_run_killed_by_sigkill_and_resumed_equals_the_uninterrupted_run(tmp_path):
    """demlab run killed with SIGKILL once a checkpoint exists, then --resume: final state and the
    whole trajectory (frames from t = 0, spacing output_every whatever --checkpoint-every) are the
    bits of an uninterrupted run."""
    from demlab.runner import run_scene
    scene = walled_scene(steps=100000, wall_speed=0.01)      # long enough to be killed mid-run
    scene.run.output_every = 500
    path = tmp_path / "scene.toml"
    scene.save(path)
    ref_dir = tmp_path / "ref"
    run_scene(Scene.from_toml(path), str(ref_dir), progress=False)
    killed = tmp_path / "killed"
    proc = _demlab(str(path), "--out", str(killed), "--checkpoint-every", "1300")
    ckpt = killed / "checkpoint.npz"
    deadline = time.monotonic() + 120
    while not ckpt.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait(30)
    assert proc.returncode == -signal.SIGKILL, proc.stdout.read().decode()
    assert not (killed / "final.npz").exists()
    with np.load(ckpt) as z:
        assert 0 < int(z["steps_done"]) < 100000
    resumed = _demlab(str(path), "--out", str(tmp_path / "resumed"), "--resume", str(ckpt))
    out = resumed.communicate(timeout=300)[0].decode()
    assert resumed.returncode == 0, out
    for name in ("final.npz", "trajectory.npz"):
        with np.load(ref_dir / name) as a, np.load(tmp_path / "resumed" / name) as b:
            assert sorted(a.files) == sorted(b.files)
            for k in a.files:
                np.testing.assert_array_equal(a[k], b[k], err_msg=f"{name}:{k}")
    with np.load(ref_dir / "trajectory.npz") as a:
        np.testing.assert_allclose(np.diff(a["t"]), 500 * scene.run.dt, rtol=1e-9)
