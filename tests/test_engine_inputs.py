"""Bad input is refused with a SceneError that names the field, the grain and the fix.

No engine is compiled here: every check fires while the scene is built or read, before Taichi.
"""
from __future__ import annotations

import math
import os

import numpy as np
import pytest

from demlab import Contact, Run, Scene, Wall
from demlab.errors import SceneError

X2 = [[0.0, 0.0], [2.0, 0.0]]
R2 = [0.5, 0.5]


def refuse(match_all, **kw):
    """Build a scene from kw and check the SceneError's message holds every string in match_all."""
    with pytest.raises(SceneError) as info:
        Scene(**kw)
    msg = str(info.value)
    for s in match_all:
        assert s in msg, f"{s!r} not in the message: {msg}"
    return msg


# ------------------------------------------------------------------ grains
@pytest.mark.parametrize("bad", [0.0, -0.3])
def test_non_positive_radius_names_the_grain(bad):
    msg = refuse(["particles.r", "grain 2"], x=[[0, 0], [2, 0], [4, 0]], r=[0.5, 0.5, bad])
    assert "fix" in msg


def test_non_positive_density_scalar_and_per_grain():
    refuse(["particles.density", "grain 0"], x=X2, r=R2, density=0.0)
    refuse(["particles.density", "grain 1"], x=X2, r=R2, density=[1.0, -2.0])
    refuse(["particles.density"], x=X2, r=R2, density=[1.0, 1.0, 1.0])      # wrong length


@pytest.mark.parametrize("field,kw", [
    ("particles.x", dict(x=[[0.0, 0.0], [math.nan, 1.0]])),
    ("particles.x", dict(x=[[0.0, 0.0], [math.inf, 1.0]])),
    ("particles.v", dict(x=X2, v=[[0.0, 0.0], [0.0, math.nan]])),
    ("particles.omega", dict(x=X2, omega=[0.0, math.nan])),
    ("particles.r", dict(x=X2, r=[0.5, math.nan])),
])
def test_non_finite_values_name_field_and_grain(field, kw):
    kw.setdefault("r", R2)
    refuse([field, "grain 1"], **kw)


@pytest.mark.parametrize("field,kw", [
    ("particles.x", dict(x=[[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]], r=R2)),      # 3 columns
    ("particles.x", dict(x=[[0.0, 0.0]], r=R2)),                            # one row for two radii
    ("particles.v", dict(x=X2, r=R2, v=[[0.0, 0.0]])),
    ("particles.omega", dict(x=X2, r=R2, omega=[0.0, 0.0, 1.0])),
    ("particles.r", dict(x=X2, r=[[0.5, 0.5]])),                            # 2-D radii
    ("particles.r", dict(x=np.zeros((0, 2)), r=[])),                        # no grains
    ("particles.x", dict(x=[[0.0, 0.0], [1.0]], r=R2)),                     # ragged rows
])
def test_wrong_shapes_name_the_field(field, kw):
    refuse([field], **kw)


def test_overlapping_grains_beyond_tolerance_name_both():
    # grains 1 and 2 overlap by 0.2 (40 % of the radius); grain 0 is clear
    msg = refuse(["grains 1 and 2", "overlap", "overlap_tolerance"],
                 x=[[-5.0, 0.0], [0.0, 0.0], [0.8, 0.0]], r=[0.5, 0.5, 0.5])
    assert "fix" in msg
    # 2 % overlap is within the default 5 % tolerance, and a raised tolerance admits 40 %
    Scene(x=[[0.0, 0.0], [0.99, 0.0]], r=R2)
    Scene(x=[[0.0, 0.0], [0.8, 0.0]], r=R2, run=Run(overlap_tolerance=0.5))


def test_grain_behind_a_line_wall():
    floor = Wall.line((0.0, 0.0), (0.0, 1.0))
    refuse(["walls[0]", "grain 1", "behind"], x=[[0.0, 1.0], [3.0, -1.0]], r=R2, walls=[floor])


def test_grain_overlapping_a_line_wall_too_much():
    floor = Wall.line((0.0, 0.0), (0.0, 1.0))
    refuse(["walls[0]", "grain 1", "overlaps"], x=[[0.0, 1.0], [3.0, 0.3]], r=R2, walls=[floor])
    Scene(x=[[0.0, 1.0], [3.0, 0.49]], r=R2, walls=[floor])        # 2 %: accepted


def test_grain_overlapping_a_segment():
    seg = Wall.segment((-1.0, 0.0), (1.0, 0.0))
    left = Wall.line((-10.0, 0.0), (1.0, 0.0))
    # grain 1 sits 0.2 above the segment (overlap 60 % of r); the segment is walls[1]
    refuse(["walls[1]", "grain 1", "overlaps"], x=[[5.0, 5.0], [0.5, 0.2]], r=R2, walls=[left, seg])
    # a segment is two-sided and ends at its caps: a grain past the end is not touching it
    Scene(x=[[5.0, 5.0], [1.6, 0.0]], r=R2, walls=[left, seg])


def test_bad_walls():
    with pytest.raises(SceneError, match="normal"):
        Wall.line((0.0, 0.0), (0.0, 0.0))
    with pytest.raises(SceneError, match="coincide"):
        Wall.segment((1.0, 1.0), (1.0, 1.0))
    with pytest.raises(SceneError, match="point"):
        Wall.line((0.0, math.nan), (0.0, 1.0))


# ------------------------------------------------------------------ contact and run
@pytest.mark.parametrize("contact,words", [
    (Contact(kt=1e4), ["contact.kt", "contact.mu"]),                       # kt without mu
    (Contact(kn=0.0), ["contact.kn"]),
    (Contact(kn=-1.0), ["contact.kn"]),
    (Contact(restitution=0.5, gamma_n=1.0), ["restitution", "gamma_n"]),
    (Contact(restitution=1.5), ["contact.restitution"]),
    (Contact(restitution=0.0), ["contact.restitution"]),
    (Contact(gamma_n=-1.0), ["contact.gamma_n"]),
    (Contact(kt=1e4, mu=-0.1), ["contact.mu"]),
    (Contact(kt=1e4, mu=0.5, gamma_t=1.0, gamma_t_mass=1.0), ["gamma_t", "gamma_t_mass"]),
    (Contact(mu_roll=-0.1), ["contact.mu_roll"]),
])
def test_bad_contact_law(contact, words):
    refuse(words, x=X2, r=R2, contact=contact)


@pytest.mark.parametrize("run,words", [
    (Run(dt=1e-4, dt_factor=0.1), ["run", "dt", "dt_factor"]),             # both dt and dt_factor
    (Run(dt=-1e-4), ["run.dt"]),
    (Run(dt_factor=0.0), ["run.dt_factor"]),
    (Run(steps=10, duration=1.0), ["steps", "duration"]),
    (Run(steps=-1), ["run.steps"]),
    (Run(steps=2.5), ["run.steps"]),
    (Run(neighbor_every=0), ["run.neighbor_every"]),
    (Run(output_every=0), ["run.output_every"]),
    (Run(skin=-0.1), ["run.skin"]),
    (Run(broadphase="octree"), ["run.broadphase", "octree"]),
    (Run(integrator="rk4"), ["run.integrator", "rk4"]),
    (Run(precision="f16"), ["run.precision"]),
    (Run(arch="tpu"), ["run.arch"]),
    (Run(gravity=(0.0, math.nan)), ["run.gravity"]),
    (Run(gravity=(0.0, -9.81, 0.0)), ["run.gravity"]),
    (Run(overlap_tolerance=0.0), ["run.overlap_tolerance"]),
])
def test_bad_run_settings(run, words):
    refuse(words, x=X2, r=R2, run=run)


# ------------------------------------------------------------------ scene files
GOOD_TOML = """
name = "two"
[particles]
x = [[0.0, 0.0], [2.0, 0.0]]
r = [0.5, 0.5]
[contact]
kn = 1.0e4
restitution = 0.5
[[walls]]
point = [0.0, -1.0]
normal = [0.0, 1.0]
[run]
dt = 1.0e-4
steps = 10
"""


def test_good_toml_round_trip(tmp_path):
    p = tmp_path / "scene.toml"
    p.write_text(GOOD_TOML)
    s = Scene.from_toml(p)
    assert s.n == 2 and s.contact.restitution == 0.5 and s.run.steps == 10 and len(s.walls) == 1
    s2 = Scene.from_toml_string(s.to_toml_string())
    np.testing.assert_array_equal(s2.x, s.x)
    assert s2.contact == s.contact and s2.run == s.run


@pytest.mark.parametrize("old,new,words", [
    ("kn = 1.0e4", "kn = 1.0e4\nknn = 2.0", ["contact.knn"]),
    ("steps = 10", "steps = 10\ntimestep = 1.0", ["run.timestep"]),
    ("r = [0.5, 0.5]", "r = [0.5, 0.5]\nradius = 0.5", ["particles.radius"]),
    ('name = "two"', 'name = "two"\ncolour = "red"', ["colour"]),
    ("normal = [0.0, 1.0]", "normal = [0.0, 1.0]\nfriction = 0.3", ["walls[0]", "friction"]),
])
def test_unknown_keys_in_a_scene_file(tmp_path, old, new, words):
    assert old in GOOD_TOML
    p = tmp_path / "scene.toml"
    p.write_text(GOOD_TOML.replace(old, new, 1))
    with pytest.raises(SceneError) as info:
        Scene.from_toml(p)
    for w in words:
        assert w in str(info.value)


def test_bad_values_in_a_scene_file(tmp_path):
    p = tmp_path / "scene.toml"
    p.write_text(GOOD_TOML.replace("r = [0.5, 0.5]", "r = [0.5, -0.5]"))
    with pytest.raises(SceneError, match=r"particles\.r of grain 1"):
        Scene.from_toml(p)
    p.write_text(GOOD_TOML.replace("dt = 1.0e-4", "dt = 1.0e-4\ndt_factor = 0.1"))
    with pytest.raises(SceneError, match="dt_factor"):
        Scene.from_toml(p)
    p.write_text("[particles\nx = 1")
    with pytest.raises(SceneError, match="TOML"):
        Scene.from_toml(p)
    p.write_text("[contact]\nkn = 1.0\n")
    with pytest.raises(SceneError, match="particles"):
        Scene.from_toml(p)


def test_csv_grains(tmp_path):
    csv = tmp_path / "grains.csv"
    csv.write_text("# two grains\nx,y,r,vx,vy,omega\n0,0,0.5,1,0,0\n2,0,0.5,-1,0,3\n")
    toml = tmp_path / "scene.toml"
    toml.write_text('[particles]\nfile = "grains.csv"\n')
    s = Scene.from_toml(toml)
    np.testing.assert_array_equal(s.v, [[1, 0], [-1, 0]])
    assert s.omega[1] == 3
    csv.write_text("0,0,0.5\n2,0\n")
    with pytest.raises(SceneError, match="columns"):
        Scene.from_toml(toml)
    csv.write_text("0,0,0.5\n2,0,-0.5\n")
    with pytest.raises(SceneError, match=r"particles\.r of grain 1"):
        Scene.from_toml(toml)


# ------------------------------------------------------------------ simulation arguments (refused before any compile)
def test_bad_simulation_arguments():
    from demlab import Simulation
    from demlab.contact import ContactLaw
    s = Scene(x=X2, r=R2, run=Run(dt=1e-4))
    with pytest.raises(SceneError, match="mode"):
        Simulation(s, mode="fast")
    with pytest.raises(SceneError, match="contact.kt"):
        Simulation(s, law=ContactLaw.from_names("hooke", "linear_history"))      # friction model, no kt
    with pytest.raises(SceneError, match="mu_roll"):
        Simulation(Scene(x=X2, r=R2, contact=Contact(kt=1e3, mu=0.5), run=Run(dt=1e-4)),
                   law=ContactLaw.from_names("hooke", "linear_history", "sds"))  # rolling model, no mu_roll
    with pytest.raises(SceneError, match="integrator"):
        Simulation(s, integrator="rk4")
    with pytest.raises(SceneError, match="broadphase"):
        Simulation(s, broadphase="octree")


def test_mu_without_kt_is_refused_when_the_law_is_built():
    """Hertz-Mindlin takes mu alone, so the scene accepts it; a Hooke law refuses it before compiling."""
    from demlab.contact import ContactLaw
    scene = Scene(x=X2, r=R2, contact=Contact(mu=0.5))
    with pytest.raises(SceneError, match="contact.mu.*kt"):
        ContactLaw.for_contact(scene.contact)


# ------------------------------------------------------------------ types, limits, files (issue 15)
@pytest.mark.parametrize("contact, field", [
    (dict(kn=1.0e4, restitution="0.5"), "contact.restitution"),
    (dict(kn=1.0e4, kt=2.0e3, mu="0.4"), "contact.mu"),
    (dict(kn=1.0e4, mu_roll="0.1"), "contact.mu_roll"),
    (dict(kn=1e308), "contact.kn"),
    (dict(kn=True), "contact.kn"),
])
def test_a_wrong_type_or_an_overflowing_value_in_the_contact_names_it(contact, field):
    refuse([field, "fix"], x=X2, r=R2, contact=Contact(**contact))


@pytest.mark.parametrize("run, field", [
    (dict(steps=math.inf), "run.steps"), (dict(steps=math.nan), "run.steps"), (dict(steps=2.5), "run.steps"),
    (dict(neighbor_every=math.inf), "run.neighbor_every"), (dict(broadphase=3), "run.broadphase"),
    (dict(integrator=1), "run.integrator"), (dict(gravity="down"), "run.gravity"),
    (dict(gravity=(0.0, -1e300)), "run.gravity"), (dict(allow_long="yes"), "run.allow_long"),
])
def test_a_wrong_type_or_non_finite_value_in_the_run_names_it(run, field):
    refuse([field], x=X2, r=R2, run=Run(**run))


def test_whole_numbers_written_as_floats_become_integers():
    s = Scene(x=X2, r=R2, run=Run(steps=1e3, output_every=50.0))
    assert s.run.steps == 1000 and isinstance(s.run.steps, int) and isinstance(s.run.output_every, int)


def test_a_string_density_and_a_huge_coordinate_are_refused():
    refuse(["particles.density"], x=X2, r=R2, density="heavy")
    refuse(["particles.x", "grain 0"], x=[[1e300, 0.0], [2.0, 0.0]], r=R2)


def test_a_grain_beyond_the_grids_reach_is_told_so_not_to_add_walls():
    msg = refuse(["grain 0", "grid"], x=[[1e9, 0.0], [2.0, 0.0]], r=R2)
    assert "walls" not in msg and "sap" in msg
    Scene(x=[[1e9, 0.0], [2.0, 0.0]], r=R2, run=Run(broadphase="sap"))     # sap has no cells


def test_a_short_segment_far_from_the_origin_is_a_segment():
    w = Wall.segment((1.0e5, 0.0), (1.0e5 + 0.5, 0.0))
    assert w.b[0] - w.a[0] == 0.5
    with pytest.raises(SceneError, match="coincide"):
        Wall.segment((1.0e5, 0.0), (1.0e5, 1e-12))        # 1e-12 is below the spacing of the numbers there


def test_csv_semicolons_headers_and_garbage(tmp_path):
    toml = tmp_path / "s.toml"
    toml.write_text('[particles]\nfile = "grains.csv"\n')
    csv = tmp_path / "grains.csv"
    csv.write_text("x;y;r\n0;0;0.5\n2;0;0.5\n")
    assert Scene.from_toml(toml).n == 2
    csv.write_text("0\t0\t0.5\n2\t0\t0.5\n")
    assert Scene.from_toml(toml).n == 2
    csv.write_text("0,0;0,0;0,5\n2,0;0,0;0,5\n")
    with pytest.raises(SceneError, match="decimal commas"):
        Scene.from_toml(toml)
    csv.write_text("hello world\nnot data\n0,0,0.5\n")        # one header of names at most
    with pytest.raises(SceneError, match="line 2"):
        Scene.from_toml(toml)
    csv.write_text("x,y,r\n0,0,0.5\nx,y,r\n")
    with pytest.raises(SceneError, match="line 3"):
        Scene.from_toml(toml)


def test_non_regular_and_oversized_files_are_refused(tmp_path, monkeypatch):
    toml = tmp_path / "s.toml"
    toml.write_text('[particles]\nfile = "/dev/zero"\n')
    with pytest.raises(SceneError, match="not a regular file"):
        Scene.from_toml(toml)
    with pytest.raises(SceneError, match="not a regular file"):
        Scene.from_toml("/dev/zero")
    monkeypatch.setattr("demlab.validate.MAX_SCENE_FILE_BYTES", 10)
    with pytest.raises(SceneError, match="MiB"):
        from demlab import validate
        validate.input_file(toml, "scene file", 10)


def test_resource_limits_quote_the_estimate_and_can_be_insisted_on(monkeypatch):
    from demlab import validate
    row = [[1.1 * k, 0.0] for k in range(10)]
    scene = Scene(x=row, r=[0.5] * 10, run=Run(steps=2_000_000_000, dt=1e-4, output_every=10 ** 6))
    monkeypatch.setattr(validate, "physical_memory", lambda: 64 * 2 ** 30)
    with pytest.raises(SceneError) as info:
        validate.resources(scene, 1e-4)
    assert "2,000,000,000 steps" in str(info.value) and "allow_long" in str(info.value)
    plan = validate.resources(scene, 1e-4, force=True)
    # the estimate, from the cost model: 2e9 x (10 x 150 ns + 1 us) = 5000 s, past the hour
    assert plan.seconds == pytest.approx(2e9 * (10 * 150e-9 + 1e-6))
    scene.run.allow_long = True
    assert validate.resources(scene, 1e-4).steps == 2_000_000_000
    with pytest.raises(SceneError, match="step counter"):
        validate.run_length(Scene(x=X2, r=R2, run=Run(duration=1e100)), 1e-4)
    with pytest.raises(SceneError, match="neither steps nor duration"):
        validate.run_length(Scene(x=X2, r=R2), 1e-4)


def test_a_packer_asked_for_a_billion_grains_refuses_before_allocating():
    with pytest.raises(SceneError, match="packing.n"):
        Scene.from_dict({"packing": {"method": "random", "n": 10 ** 9, "radius": [0.4, 0.5],
                                     "box": [0.0, 0.0, 1e6, 1e6]}, "run": {"steps": 10}})


def test_positions_that_cannot_move_are_refused():
    from demlab import validate
    far = Scene(x=[[1.0e6, 1.0], [1.0e6, 3.0]], r=R2, run=Run(gravity=(0.0, -9.81), precision="f32", broadphase="sap"))
    with pytest.raises(SceneError, match="positions cannot move"):
        validate.motion(far, 1e-4)
    validate.motion(Scene(x=far.x, r=R2, run=Run(gravity=(0.0, -9.81), broadphase="sap")), 1e-4)   # f64 resolves it
    near = Scene(x=X2, r=R2, run=Run(gravity=(0.0, -9.81)))
    validate.motion(near, 1e-4)
    with pytest.raises(SceneError, match="positions cannot move"):
        validate.motion(near, 1e-300)
    with pytest.raises(SceneError, match="never advances"):
        validate.motion(near, 0.0)
    validate.motion(Scene(x=X2, r=R2), 1e-300)     # nothing set moving: nothing to resolve


def test_f32_grains_far_from_the_origin_really_do_not_move():
    """The check above is no guess: an f32 grain at x = 1e6 falling for 100 steps of 1e-4 does not
    move at all, the same grain near the origin falls g t^2 / 2."""
    import numpy as np
    from demlab import Simulation, runtime
    if runtime.is_initialised() and runtime._state["precision"] == "f64":
        # an f32 scene in an f64 process stores f32 (computes in f64): the rounding is the store's
        for x0, moves in ((1.0e6, False), (1.0, True)):
            scene = Scene(x=[[x0, 1.0e6 if not moves else 1.0]], r=[0.5], run=Run(gravity=(0.0, -9.81), dt=1e-4,
                                                                                 precision="f32", broadphase="sap"))
            if not moves:
                with pytest.raises(SceneError, match="positions cannot move"):
                    Simulation(scene)
                continue
            with Simulation(scene) as sim:
                sim.run(steps=100)
                assert sim.state()["x"][0, 1] == pytest.approx(1.0 - 0.5 * 9.81 * 0.01 ** 2, rel=1e-5)
        y = np.float32(1.0e6)
        assert y - np.float32(0.5 * 9.81 * 1e-4 ** 2) == y        # the swallowed displacement, plainly


def test_output_folder_checks(tmp_path):
    from demlab import validate
    f = tmp_path / "a_file"
    f.write_text("x")
    with pytest.raises(SceneError, match="is a file"):
        validate.output_folder(f)
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if not os.access(locked, os.W_OK):          # root writes anywhere: nothing to check then
            with pytest.raises(SceneError, match="not writable"):
                validate.output_folder(locked)
    finally:
        locked.chmod(0o700)
    assert validate.output_folder(tmp_path / "new" / "deep") == str(tmp_path / "new" / "deep")
    for k in (-1, 0, 2.5, True):
        with pytest.raises(SceneError, match="--checkpoint-every"):
            validate.positive_count("--checkpoint-every", k)


def test_arch_precedence_and_a_gpu_probe_that_crashes(monkeypatch, tmp_path):
    from demlab import runtime
    monkeypatch.setenv("DEMLAB_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(runtime, "_probe_cache", {})
    monkeypatch.delenv("DEMLAB_ARCH", raising=False)
    assert runtime.resolve_arch(None) == "cpu"
    assert runtime.resolve_arch("cpu") == "cpu"
    monkeypatch.setenv("DEMLAB_ARCH", "cpu")
    assert runtime.resolve_arch("gpu") == "cpu"          # the environment overrides the scene
    monkeypatch.setenv("DEMLAB_ARCH", "tpu")
    with pytest.raises(SceneError, match="DEMLAB_ARCH"):
        runtime.resolve_arch("cpu")
    monkeypatch.delenv("DEMLAB_ARCH")
    # a probe child that dies of a segfault, as Taichi's does on some machines without a GPU
    monkeypatch.setattr(runtime, "PROBE", "import os, signal\nos.kill(os.getpid(), signal.SIGSEGV)\n")
    with pytest.warns(RuntimeWarning, match="signal 11"):
        assert runtime.resolve_arch("gpu") == "cpu"
    assert runtime.probe_gpu() == (False, "Taichi's GPU probe died with signal 11")   # cached
    monkeypatch.setattr(runtime, "_probe_cache", {})
    assert runtime.probe_gpu()[0] is False                # from the file cache, no child this time
    monkeypatch.setenv("DEMLAB_ARCH_STRICT", "1")
    with pytest.raises(SceneError, match="no usable GPU"):
        runtime.resolve_arch("gpu")


def test_python_run_refuses_a_run_nobody_can_wait_for():
    # 100 grains for 1e9 steps: 1e11 particle-steps, hours by the cost model; refused before a
    # step is taken, with the estimate and the way to insist
    from demlab import Simulation, validate
    xs, ys = np.meshgrid(np.arange(10.0), np.arange(10.0))
    s = Scene(x=np.column_stack([xs.ravel(), ys.ravel()]), r=np.full(100, 0.4),
              contact=Contact(kn=1e4, restitution=0.5), run=Run(dt_factor=0.1, steps=10))
    with Simulation(s) as sim:
        with pytest.raises(SceneError, match=r"1,000,000,000 steps.*force=True"):
            sim.run(steps=10 ** 9)
        assert sim.steps_done == 0
        plan = validate.resources(s, sim.dt, 10 ** 9, force=True, frames=False)
        assert plan.seconds > validate.MAX_RUN_SECONDS and plan.frames == 0
        sim.run(steps=10)                    # an ordinary run is not touched
        assert sim.steps_done == 10
