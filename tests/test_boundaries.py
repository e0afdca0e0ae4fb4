"""Boundaries that turn, shake and wrap (issue 12): circles, prescribed wall motion.

Every expected number comes from outside the code under test: rotation matrices and the
derivative of x0 + A sin(2 pi f t) written out by hand, analytic contact results.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from demlab.errors import SceneError
from demlab.scene import Scene
from demlab.walls import Wall


# --------------------------------------------------------------------------------------------
# the wall as data: tables, pose and velocity at time t

def test_scene_file_tables_round_trip_circles_and_motion(tmp_path):
    text = """
[particles]
x = [[0.0, 0.0]]
r = [0.5]
[contact]
kn = 1.0e4
[[walls]]
center = [0.0, 0.0]
radius = 4.0
inside = true
angular_velocity = 0.3
[[walls]]
center = [2.0, 0.0]
radius = 0.5
inside = false
[[walls]]
a = [-3.0, -3.0]
b = [3.0, -3.0]
pivot = [0.0, -3.5]
angular_velocity = -0.1
oscillation = {amplitude = [0.0, 0.02], frequency = 5.0}
[run]
steps = 0
"""
    path = tmp_path / "scene.toml"
    path.write_text(text)
    scene = Scene.from_toml(path)
    drum, post, plate = scene.walls
    assert drum.kind == "circle" and drum.inside and drum.radius == 4.0 and drum.angular_velocity == 0.3
    assert post.kind == "circle" and not post.inside
    assert plate.frequency == 5.0 and plate.amplitude.tolist() == [0.0, 0.02]
    assert plate.pivot_point().tolist() == [0.0, -3.5]
    again = [Wall.from_dict(w.to_dict()) for w in scene.walls]
    assert [w.to_dict() for w in again] == [w.to_dict() for w in scene.walls]


def test_pose_and_velocity_of_a_turning_shaken_segment():
    # a segment (0,0)-(2,0) about its midpoint (1,0) at omega = pi/2, oscillating 0.1 in y at 2 Hz
    w = Wall.segment((0.0, 0.0), (2.0, 0.0), angular_velocity=math.pi / 2,
                     oscillation={"amplitude": [0.0, 0.1], "frequency": 2.0})
    t = 0.3
    lift = 0.1 * math.sin(2 * math.pi * 2.0 * t)
    angle = math.pi / 2 * t
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    at = w.at(t)
    np.testing.assert_allclose(at.a, np.array([1.0, lift]) + rot @ [-1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(at.b, np.array([1.0, lift]) + rot @ [1.0, 0.0], atol=1e-12)
    # the material point now at b: the oscillation's speed plus omega z x (b - pivot(t))
    v = w.velocity_at([at.b], t)[0]
    arm = at.b - np.array([1.0, lift])
    expected = np.array([0.0, 0.1 * 2 * math.pi * 2.0 * math.cos(2 * math.pi * 2.0 * t)]) + math.pi / 2 * np.array([-arm[1], arm[0]])
    np.testing.assert_allclose(v, expected, atol=1e-12)
    # a numerical derivative of the pose agrees
    h = 1e-6
    np.testing.assert_allclose((w.at(t + h).b - w.at(t - h).b) / (2 * h), v, rtol=1e-6)


@pytest.mark.parametrize("table, words", [
    ({"center": [0.0, 0.0]}, ["radius is missing"]),
    ({"center": [0.0, 0.0], "radius": -1.0}, ["radius", "-1", "fix"]),
    ({"center": [0.0, 0.0], "radius": 1.0, "inside": "yes"}, ["inside", "'yes'"]),
    ({"point": [0.0, 0.0], "normal": [0.0, 1.0], "angular_velocity": 1.0}, ["cannot turn", "segment"]),
    ({"a": [0.0, 0.0], "b": [1.0, 0.0], "oscillation": {"amplitude": [0.0, 1.0]}}, ["oscillation", "frequency", "fix"]),
    ({"a": [0.0, 0.0], "b": [1.0, 0.0], "oscillation": {"amplitude": [0.0, 1.0], "frequency": -2}}, ["frequency", "-2"]),
    ({"a": [0.0, 0.0], "b": [1.0, 0.0], "angular_velocity": "fast"}, ["angular_velocity", "'fast'"]),
    ({"a": [0.0, 0.0], "b": [1.0, 0.0], "center": [1.0, 1.0], "radius": 2.0}, ["segment and circle"]),
    ({"a": [0.0, 0.0], "b": [1.0, 0.0], "spin": 1.0}, ["unknown key 'spin'"]),
])
def test_bad_wall_tables_name_the_field(table, words):
    with pytest.raises(SceneError) as err:
        Wall.from_dict(table, "walls[2]")
    msg = str(err.value)
    assert msg.startswith("walls[2]: ")
    for w in words:
        assert w in msg, msg
