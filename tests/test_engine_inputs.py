"""Bad input is refused with a SceneError that names the field, the grain and the fix.

No engine is compiled here: every check fires while the scene is built or read, before Taichi.
"""
from __future__ import annotations

import math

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
    (Contact(mu=0.5), ["contact.mu", "kt"]),                               # mu without kt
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
