"""The lessons' sliders without a browser: each callback re-runs its scene and its measurements
match the physics (restitution from the rebound height, the rolling time v0/(3 mu g) and speed
2 v0/3 of a disk thrown sliding, nothing through an orifice narrower than every grain)."""
import math

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from demlab import explore
from demlab.errors import SceneError


@pytest.mark.parametrize("e", [0.3, 0.9])
def test_restitution_callback_measures_the_e_asked(e):
    ex = explore.restitution_explorer()
    fig = ex.update(e)
    # h1 = e^2 h0 for an impact much shorter than the flight (the clipped dashpot loses a little)
    assert ex.result["e_measured"] == pytest.approx(e, abs=0.015)
    assert f"{e:.2f}" in fig.axes[0].get_title()
    assert ex.value == e


@pytest.mark.parametrize("mu", [0.2, 0.6])
def test_friction_callback_rolls_at_the_rigid_body_time_and_speed(mu):
    res = explore.friction_explorer().run(mu)
    g, v0 = 9.81, res["v0"]
    assert res["t_roll_measured"] == pytest.approx(v0 / (3 * mu * g), rel=0.03)
    late = res["t"] > 1.2 * res["t_roll"]
    assert np.mean(res["v"][late]) == pytest.approx(2 * v0 / 3, rel=0.01)


def test_orifice_callback_nothing_passes_an_orifice_narrower_than_every_grain():
    ex = explore.orifice_explorer()
    narrow = ex.run(0.7)                     # the smallest grain has diameter 0.8
    assert narrow["left"] == 0
    fig = ex.update(5.0)
    assert ex.result["left"] > 10 and ex.result["left"] <= ex.result["n"]
    rec = ex.result["record"]
    assert np.all(np.diff(rec.count) >= 0)   # what left stays out (the catch floor is below)
    assert len(fig.axes) == 2 and "D = 5.0" in fig.axes[0].get_title()


def test_the_slider_redraws_through_its_callback_and_the_fallback_is_static():
    pytest.importorskip("ipywidgets", reason="ipywidgets is in the test extra")
    ex = explore.restitution_explorer(value=0.5)
    slider = ex.show(widgets=True)           # the widget path, without a browser
    assert ex.result is not None and ex.value == 0.5
    first = ex.result["e_measured"]
    slider.value = 0.8                       # what releasing the slider does
    assert ex.value == 0.8 and ex.result["e_measured"] == pytest.approx(0.8, abs=0.015) and ex.result["e_measured"] != first
    figures = explore.restitution_explorer().show(widgets=False)
    assert len(figures) == 2 and [f.axes[0].get_title()[:12] for f in figures] == ["e asked 0.30", "e asked 0.90"]
    assert not explore.widgets_available()   # not in a notebook kernel here


def test_a_value_outside_the_slider_is_refused():
    with pytest.raises(SceneError, match=r"outside \[0.05, 1.0\]"):
        explore.restitution_explorer().update(1.5)
    with pytest.raises(SceneError, match="static value"):
        explore.Explorer(explore.drop_disk, None, name="e", low=0.0, high=1.0, step=0.1, value=0.5, static=(2.0,))
    assert math.isfinite(explore.drop_disk(0.5)["e_measured"])


def test_the_orifice_slider_animates_the_discharge_it_measured():
    import io
    from PIL import Image
    res = explore.small_silo(5.0)
    frames = res["frames"]
    # the record was taken from these frames: grains a diameter below the orifice, frame by frame
    below = (frames["x"][:, :, 1] < -2.0 * np.mean(res["scene"].r)).sum(axis=1)
    np.testing.assert_array_equal(below[:len(res["record"].count)], res["record"].count)
    im = Image.open(io.BytesIO(explore.silo_gif(res)))
    assert im.format == "GIF" and im.n_frames == len(frames["t"])
