"""A scene file with a [packing] table, end to end: Scene.from_toml and `demlab run` with steps = 0
(which writes the packing itself as final.npz, the README's contract)."""
import json
import math

import numpy as np
import pytest

from demlab import Scene
from demlab.errors import SceneError
from demlab.packing import pack
from demlab.runner import main as run_main

SCENE = """
name = "packed"

[packing]
method = "{method}"
{count}
radius = {radius}
box = [0.0, 0.0, 30.0, 20.0]
seed = 7
{extra}

[contact]
kn = 1.0e5
restitution = 0.5

[run]
steps = 0
"""


def write_scene(tmp_path, method="random", count="n = 300", radius="[0.4, 0.6]", extra=""):
    path = tmp_path / "scene.toml"
    path.write_text(SCENE.format(method=method, count=count, radius=radius, extra=extra))
    return path


@pytest.mark.parametrize("method,count,radius,extra,kw", [
    ("random", "n = 300", "[0.4, 0.6]", "", dict(n=300, radius=[0.4, 0.6])),
    ("random", "", "0.5", "saturate = true", dict(radius=0.5, saturate=True)),
    ("grid", "", "[[0.5, 0.5], [0.7, 0.5]]", 'lattice = "hex"', dict(radius=[(0.5, 0.5), (0.7, 0.5)], lattice="hex")),
    ("deposit", "fraction = 0.6", "[0.4, 0.6]", 'variant = "global"', dict(fraction=0.6, radius=[0.4, 0.6], variant="global")),
    ("front", "", "[0.4, 0.6]", "", dict(radius=[0.4, 0.6])),
    ("voronoi", "n = 200", "[0.4, 0.6]", "", dict(n=200, radius=[0.4, 0.6])),
])
def test_demlab_run_with_zero_steps_writes_the_packing(tmp_path, method, count, radius, extra, kw):
    path = write_scene(tmp_path, method, count, radius, extra)
    # the packer called directly with the same request: the scene file must give the same grains
    ref = pack(method, box=[0.0, 0.0, 30.0, 20.0], seed=7, **kw)

    scene = Scene.from_toml(path)
    assert scene.n == ref.n
    np.testing.assert_array_equal(scene.x, ref.x)
    np.testing.assert_array_equal(scene.r, ref.r)
    assert scene.packing["method"] == method

    out = tmp_path / "out"
    assert run_main([str(path), "--out", str(out), "--quiet"]) == 0
    with np.load(out / "final.npz") as z:
        np.testing.assert_array_equal(z["x"], ref.x)
        np.testing.assert_array_equal(z["r"], ref.r)
        assert z["v"].shape == (ref.n, 2) and not np.any(z["v"])
        assert z["omega"].shape == (ref.n,)
        np.testing.assert_allclose(z["m"], math.pi * ref.r ** 2)     # density 1, areal mass
        assert float(z["t"]) == 0.0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == 0 and summary["n"] == ref.n
    # every grain lies inside the box, so the fraction is the plain area ratio
    assert summary["packing_fraction"] == pytest.approx(math.pi * np.sum(ref.r ** 2) / (30.0 * 20.0), rel=1e-9)
    assert summary["packing"]["method"] == method


def test_saturated_equal_disks_reach_the_rsa_limit_through_a_scene_file(tmp_path):
    # random sequential addition of equal disks saturates at 0.547 (Feder 1980; Hinrichsen et al.
    # 1986): the same number through the scene file
    path = write_scene(tmp_path, "random", "", "0.5", "saturate = true")
    out = tmp_path / "out"
    run_main([str(path), "--out", str(out), "--quiet"])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["packing_fraction"] == pytest.approx(0.547, abs=0.02)


def test_packing_table_errors_name_the_key(tmp_path):
    with pytest.raises(SceneError, match="packing.method"):
        Scene.from_toml(write_scene(tmp_path, method="hexagons"))
    with pytest.raises(SceneError, match="colour"):
        Scene.from_toml(write_scene(tmp_path, extra='colour = "red"'))
    with pytest.raises(SceneError, match="packing.radius"):
        Scene.from_toml(write_scene(tmp_path, radius="-0.5"))
    with pytest.raises(SceneError, match="packing.box"):
        Scene.from_toml(write_scene(tmp_path, radius="[20.0, 25.0]"))
    both = SCENE.format(method="random", count="n = 10", radius="0.5", extra="") + \
        "\n[particles]\nx = [[0.0, 0.0]]\nr = [0.5]\n"
    with pytest.raises(SceneError, match=r"\[particles\].*\[packing\]"):
        Scene.from_toml_string(both)
