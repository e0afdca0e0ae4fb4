"""Offscreen pictures hold what the data says: grains where they are, colours that mean values,
force chains along contacts, GIFs streamed to disk with flat memory, errors that speak."""
from __future__ import annotations

import gc
import io
import tracemalloc

import numpy as np
import pytest
from PIL import Image

from demlab.errors import SceneError
from demlab.progress import Progress, format_bar
from demlab.render import (GifWriter, clip_half_plane, force_chains_rgb, frame_rgb, render_force_chains,
                           render_frame, render_trajectory_gif)
from demlab.walls import Wall

BOUNDS = (0.0, 0.0, 10.0, 10.0)
WHITE = np.array([255, 255, 255])


def _png(path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def _at(rgb, img, xy) -> np.ndarray:
    """The pixel of image array rgb at data point xy, via the render's own data->pixel map."""
    col, row = img.to_pixel(xy)[0]
    return rgb[int(row), int(col)].astype(int)


def _two_grains():
    x = np.array([[3.0, 3.0], [7.0, 7.0]])
    r = np.array([1.0, 1.0])
    v = np.array([[2.0, 0.0], [0.0, 0.0]])  # grain 0 moves, grain 1 is still
    return x, r, v


def test_png_has_grains_where_the_data_puts_them(tmp_path):
    x, r, v = _two_grains()
    path = render_frame(tmp_path / "f.png", x, r, v=v, t=0.5, bounds=BOUNDS, size=2, dpi=50)
    rgb = _png(path)
    img = frame_rgb(x, r, v=v, t=0.5, bounds=BOUNDS, size=2, dpi=50)  # same call, same layout
    assert rgb.shape == img.rgb.shape and np.array_equal(rgb, img.rgb)
    assert rgb.std() > 10, "blank image"
    for c in x:
        assert np.abs(_at(rgb, img, c) - WHITE).sum() > 60, f"no grain drawn at {c}"
    for empty in [(7.0, 3.0), (3.0, 7.0), (5.0, 5.0)]:
        assert np.array_equal(_at(rgb, img, empty), WHITE), f"something drawn at empty {empty}"
    # disks drawn to scale: just inside the rim is grain, just outside is background
    assert np.abs(_at(rgb, img, (3.0 + 0.8, 3.0)) - WHITE).sum() > 60
    assert np.array_equal(_at(rgb, img, (3.0 + 1.3, 3.0)), WHITE)


def test_speed_colour_tells_a_moving_grain_from_a_still_one():
    x, r, v = _two_grains()
    img = frame_rgb(x, r, v=v, bounds=BOUNDS, size=2, dpi=50)
    moving, still = _at(img.rgb, img, x[0]), _at(img.rgb, img, x[1])
    assert np.abs(moving - still).sum() > 100
    # viridis: 0 is dark purple, the top of the scale is yellow
    assert still[2] > still[1] and moving[0] > 200 and moving[1] > 200


def test_rotation_sign_size_array_and_none():
    x, r, _ = _two_grains()
    spin = frame_rgb(x, r, color_by="rotation", omega=[3.0, -3.0], bounds=BOUNDS, size=2, dpi=50)
    assert np.abs(_at(spin.rgb, spin, x[0]) - _at(spin.rgb, spin, x[1])).sum() > 100
    sized = frame_rgb(x, [0.5, 1.0], color_by="size", bounds=BOUNDS, size=2, dpi=50)
    assert np.abs(_at(sized.rgb, sized, x[0]) - _at(sized.rgb, sized, x[1])).sum() > 100
    field = frame_rgb(x, r, color_by=np.array([0.0, 1.0]), label="pressure", bounds=BOUNDS, size=2, dpi=50)
    assert np.abs(_at(field.rgb, field, x[0]) - _at(field.rgb, field, x[1])).sum() > 100
    plain = frame_rgb(x, r, color_by="none", bounds=BOUNDS, size=2, dpi=50)
    assert np.array_equal(_at(plain.rgb, plain, x[0]), _at(plain.rgb, plain, x[1]))
    assert plain.rgb.shape[1] < field.rgb.shape[1], "no colour bar when nothing is coloured"


def test_colour_bar_and_time_are_drawn():
    x, r, v = _two_grains()
    bare = frame_rgb(x, r, v=v, bounds=BOUNDS, size=2, dpi=50)
    timed = frame_rgb(x, r, v=v, t=1.25, bounds=BOUNDS, size=2, dpi=50)
    right = bare.to_pixel([(10.0, 5.0)])[0, 0]
    assert bare.rgb[:, int(right) + 3:].std() > 10, "no colour bar right of the view"
    corner = timed.to_pixel([(0.0, 10.0), (3.0, 9.0)]).astype(int)  # top-left of the view
    region = (slice(corner[0, 1], corner[1, 1]), slice(corner[0, 0], corner[1, 0]))
    assert not np.array_equal(bare.rgb[region], timed.rgb[region]), "no time in the corner"


def test_walls_line_shades_its_solid_side_and_segment_is_drawn():
    x = np.array([[5.0, 5.0]])
    walls = [Wall.line([0.0, 2.0], [0.0, 1.0]), Wall.segment([2.0, 8.0], [8.0, 8.0])]
    img = frame_rgb(x, [0.5], color_by="none", walls=walls, bounds=BOUNDS, size=2, dpi=50)
    assert np.abs(_at(img.rgb, img, (5.0, 1.0)) - WHITE).sum() > 60, "solid side of the floor not shaded"
    assert np.array_equal(_at(img.rgb, img, (5.0, 3.0)), WHITE)
    assert _at(img.rgb, img, (5.0, 8.0)).max() < 120, "segment wall not drawn"
    assert np.array_equal(_at(img.rgb, img, (5.0, 9.0)), WHITE)


def test_clip_half_plane_keeps_the_solid_side():
    solid, ends = clip_half_plane(BOUNDS, np.array([0.0, 2.0]), np.array([0.0, 1.0]))
    assert np.allclose(sorted(map(tuple, ends)), [(0.0, 2.0), (10.0, 2.0)])
    assert solid[:, 1].max() == pytest.approx(2.0) and solid[:, 1].min() == 0.0
    far, ends = clip_half_plane(BOUNDS, np.array([0.0, -5.0]), np.array([0.0, 1.0]))
    assert len(far) == 0 and ends == []


def test_force_chain_is_dark_along_the_contact_and_nowhere_else(tmp_path):
    x = np.array([[3.0, 5.0], [5.0, 5.0], [8.0, 8.0]])  # 0 and 1 touch; 2 is alone
    r = np.array([1.0, 1.0, 0.8])
    pairs, fn = np.array([[0, 1]]), np.array([4.0])
    path = render_force_chains(tmp_path / "fc.png", x, r, pairs, fn, bounds=BOUNDS, size=2, dpi=50)
    img = force_chains_rgb(x, r, pairs, fn, bounds=BOUNDS, size=2, dpi=50)
    rgb = _png(path)
    assert np.array_equal(rgb, img.rgb)
    grey = rgb.mean(axis=2)
    for s in np.linspace(0.1, 0.9, 9):
        p = x[0] + s * (x[1] - x[0])
        assert grey[tuple(img.to_pixel(p)[0, ::-1].astype(int))] < 100, f"no chain at {p}"
    # everything in the view more than a few pixels from the segment is light
    (c0, r0), (c1, r1) = img.to_pixel([(0.0, 10.0), (10.0, 0.0)]).astype(int)
    rows, cols = np.mgrid[r0 + 2:r1 - 2, c0 + 2:c1 - 2]
    (a_c, a_r), (b_c, b_r) = img.to_pixel(x[:2])
    far = (np.abs(rows - a_r) > 6) | (cols < a_c - 6) | (cols > b_c + 6)
    assert grey[rows, cols][far].min() > 150, "dark pixels away from the contact"
    assert grey[rows, cols][~far].min() < 60


def test_gif_of_100_frames_opens_with_all_frames(tmp_path):
    F, x, r = 100, np.array([[3.0, 3.0], [7.0, 7.0]]), np.array([1.0, 1.0])
    frames = np.repeat(x[None], F, axis=0)
    frames[:, 0, 0] += np.linspace(0.0, 3.0, F)  # grain 0 slides right; grain 1 still
    v = np.zeros((F, 2, 2))
    v[:, 0, 0] = 1.0
    path = render_trajectory_gif(tmp_path / "run.gif", frames, r, v=v, t=np.arange(F) * 0.01,
                                 bounds=BOUNDS, size=1, dpi=40, progress=False)
    with Image.open(path) as gif:
        assert gif.format == "GIF" and gif.n_frames == F
        gif.seek(0)
        first = np.asarray(gif.convert("RGB")).astype(int)
        gif.seek(F - 1)
        last = np.asarray(gif.convert("RGB")).astype(int)
    img = frame_rgb(frames[0], r, v=v[0], bounds=BOUNDS, size=1, dpi=40)
    assert first.std() > 10
    # one palette, one colour scale: the still grain keeps its colour
    assert np.array_equal(_at(first, img, x[1]), _at(last, img, x[1]))
    assert np.abs(_at(first, img, x[0]) - WHITE).sum() > 60  # grain 0 at its start ...
    assert np.array_equal(_at(last, img, x[0]), WHITE)  # ... and gone from there at the end


def test_gif_writer_streams_and_keeps_no_frames(tmp_path):
    r = np.array([1.0, 1.0])
    path = tmp_path / "long.gif"

    def grains(k):
        return np.array([[3.0 + 0.02 * k, 3.0], [7.0, 7.0]])

    with GifWriter(path, fps=25, color_by="none", bounds=BOUNDS, size=2, dpi=50) as gif:
        sizes = []
        for k in range(20):  # the full road: draw, quantise, encode, write
            gif.add_frame(grains(k), r)
            sizes.append(path.stat().st_size)
        assert all(a < b for a, b in zip(sizes, sizes[1:])), "frames are not written as they come"
        # drawing under tracemalloc is slow, and the writer's storage is add_image's: feed it
        # 200 distinct pre-drawn images (a real frame, shifted) and watch its memory
        many = np.random.default_rng(1).uniform(1.0, 9.0, (40, 2))  # rich frames: bigger encodings
        base = frame_rgb(many, 0.6, color_by="none", bounds=BOUNDS, size=2, dpi=50).rgb
        tracemalloc.start()
        try:
            for k in range(20, 40):  # warm-up: first-call caches are not growth
                gif.add_image(np.roll(base, k, axis=1))
            gc.collect()
            at_40 = tracemalloc.get_traced_memory()[0]
            for k in range(40, 220):
                gif.add_image(np.roll(base, k, axis=1))
            gc.collect()
            at_220 = tracemalloc.get_traced_memory()[0]
        finally:
            tracemalloc.stop()
        held = [k for k, v in vars(gif).items() if isinstance(v, (list, tuple, dict)) and len(v) >= 20]
        assert held == [], f"the writer holds growing containers: {held}"
    # 180 more frames kept as pixels (base.nbytes each) or as encoded bytes (per_frame each)
    # would add 180 times that; allow a tenth for interpreter noise (free lists, caches)
    per_frame = (path.stat().st_size - sizes[-1]) / 200
    assert at_220 - at_40 < 0.1 * 180 * per_frame < 0.1 * 180 * base.nbytes, (at_40, at_220, per_frame)
    with Image.open(path) as im:
        assert im.n_frames == 220


def test_gif_writer_rejects_frames_of_another_size_and_empty_gifs(tmp_path):
    x, r = np.array([[3.0, 3.0]]), np.array([1.0])
    with pytest.raises(SceneError, match="same"):
        with GifWriter(tmp_path / "a.gif", color_by="none", size=1, dpi=40) as gif:
            gif.add_frame(x, r, bounds=BOUNDS)
            gif.add_frame(x, r, bounds=(0.0, 0.0, 20.0, 10.0))
    with pytest.raises(SceneError, match="no frame"):
        GifWriter(tmp_path / "b.gif").close()
    with pytest.raises(SceneError, match="fps"):
        GifWriter(tmp_path / "c.gif", fps=100)


@pytest.mark.parametrize("kwargs, words", [
    (dict(x=np.zeros((3, 3)), r=np.ones(3)), ["x", "(n, 2)", "fix"]),
    (dict(x=np.zeros(4), r=np.ones(2)), ["x", "(n, 2)"]),
    (dict(x=np.zeros((3, 2)), r=np.ones(2)), ["r", "3 grains", "fix"]),
    (dict(x=np.zeros((3, 2)), r=[1.0, -1.0, 1.0]), ["r", "grain 1", "> 0", "fix"]),
    (dict(x=np.zeros((2, 2)), r=np.ones(2), color_by="colour"), ["color_by", "'speed'", "fix"]),
    (dict(x=np.zeros((2, 2)), r=np.ones(2), color_by="speed"), ["needs v", "fix"]),
    (dict(x=np.zeros((2, 2)), r=np.ones(2), color_by="rotation", omega=[1.0]), ["omega", "(2,)"]),
    (dict(x=[[0.0, np.nan], [1.0, 1.0]], r=np.ones(2), color_by="none"), ["x", "grain 0", "non-finite"]),
    (dict(x=np.zeros((2, 2)), r=np.ones(2), color_by="none", bounds=(0, 0, -1, 1)), ["bounds", "xmax > xmin"]),
    (dict(x=np.zeros((2, 2)), r=np.ones(2), color_by="none", walls=[(0, 0)]), ["walls[0]", "Wall.line"]),
    (dict(x=np.zeros((2, 2)), r=np.ones(2), color_by="size", vmin=2.0, vmax=1.0), ["vmax > vmin", "fix"]),
])
def test_bad_input_names_the_field_and_the_fix(tmp_path, kwargs, words):
    with pytest.raises(SceneError) as err:
        render_frame(tmp_path / "bad.png", **kwargs)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


@pytest.mark.parametrize("pairs, fn, words", [
    ([[0, 5]], [1.0], ["pairs", "contact 0", "0..1"]),
    ([[0, 1]], [-1.0], ["fn", "< 0", "np.maximum"]),
    ([[0, 1]], [1.0, 2.0], ["fn", "(1,)"]),
    ([[0.0, 1.0]], [1.0], ["pairs", "integer"]),
])
def test_bad_force_chain_input(tmp_path, pairs, fn, words):
    with pytest.raises(SceneError) as err:
        render_force_chains(tmp_path / "bad.png", np.zeros((2, 2)), np.ones(2), np.array(pairs), fn)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


class _Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def test_progress_is_throttled_and_finishes(monkeypatch):
    monkeypatch.delenv("DEMLAB_PROGRESS", raising=False)
    out, clock = io.StringIO(), _Clock()
    with Progress(1000, "run", stream=out, clock=clock, interval=0.2) as bar:
        for _ in range(500):  # all at one instant: one draw, not 500
            bar.update()
        clock.now = 10.0
        bar.update(500)
    lines = out.getvalue().splitlines()
    assert len(lines) == 3, lines  # first update, the one after the interval, the close
    assert "run" in lines[-1] and "100%" in lines[-1] and "1000/1000" in lines[-1]


def test_progress_is_silent_when_small_or_turned_off(monkeypatch):
    out = io.StringIO()
    monkeypatch.delenv("DEMLAB_PROGRESS", raising=False)
    with Progress(5, "tiny", stream=out) as bar:
        bar.update(5)
    monkeypatch.setenv("DEMLAB_PROGRESS", "0")
    with Progress(10_000, "off", stream=out, enabled=True) as bar:
        bar.update(10_000)
    assert out.getvalue() == ""
    assert "50%" in format_bar("x", 5, 10, 1.0) and "s left" in format_bar("x", 5, 10, 1.0)
