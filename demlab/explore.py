"""Notebooks that respond: a slider that re-runs a small scene and redraws it.

    from demlab.explore import restitution_explorer
    restitution_explorer().show()

In a Jupyter notebook with ipywidgets (`pip install 'demlab[lessons]'`) `show()` draws a slider
and the figure; releasing the slider re-runs the scene (a fraction of a second once the engine is
compiled: the engine pool keeps it) and redraws. Without widgets (ipywidgets missing, a headless
run, the course website, or DEMLAB_WIDGETS=0) it draws the static fallback instead: the same
figure for a few fixed values, one after the other. `update(value)` is the callback itself: it
re-runs, keeps the measurements in `.result`, and returns the matplotlib Figure (tests call it
without a browser).

The explorers of the lessons:
- `restitution_explorer` (lesson 2): a disk dropped on the floor; the measured ratio of the speeds
  after and before the first impact against the e asked, and the bounce heights e^(2k) h0;
- `friction_explorer` (lesson 4): a disk thrown sliding along the floor; it rolls after
  t = v0 / (3 mu g) at v = 2 v0 / 3, whatever mu;
- `orifice_explorer` (lesson 10): a small silo discharging through an orifice of width D, with
  an animation of the discharge under the figure.
"""
from __future__ import annotations

import math
import os
from typing import Callable

import numpy as np

from .errors import SceneError


def widgets_available() -> bool:
    """ipywidgets can be shown: inside a Jupyter kernel, ipywidgets importable, DEMLAB_WIDGETS != 0."""
    from .progress import in_notebook
    if os.environ.get("DEMLAB_WIDGETS", "1").strip() == "0" or not in_notebook():
        return False
    try:
        import ipywidgets  # noqa: F401
    except ImportError:
        return False
    return True


class Explorer:
    """One slider over one scene. run(value) -> result (a dict of measurements and arrays);
    draw(fig, value, result) draws it on a new matplotlib Figure. The slider spans [low, high] by
    `step`, starting at `value`; `static` are the values of the static fallback."""

    def __init__(self, run: Callable, draw: Callable, *, name: str, low: float, high: float, step: float,
                 value: float, static: tuple, figsize=(10.0, 3.6), animate: Callable | None = None):
        for label, v in (("value", value), *((f"static value {s}", s) for s in static)):
            if not (low <= v <= high):
                raise SceneError(f"explorer {name}: {label} = {v} lies outside [{low}, {high}]; fix: a value in range")
        self.run, self.draw = run, draw
        self.name, self.low, self.high, self.step = name, low, high, step
        self.value, self.static, self.figsize = value, tuple(static), figsize
        self.animate = animate          # animate(result) -> GIF bytes, shown under the figure
        self.result = None
        self.slider = self.output = None

    def update(self, value: float):
        """Re-run the scene with `value` and return the new Figure (the slider's callback)."""
        import matplotlib.pyplot as plt
        value = float(value)
        if not (self.low <= value <= self.high):
            raise SceneError(f"explorer {self.name}: {value} lies outside [{self.low}, {self.high}]")
        self.value = value
        self.result = self.run(value)
        fig = plt.figure(figsize=self.figsize)
        self.draw(fig, value, self.result)
        return fig

    def show(self, widgets: bool | None = None):
        """The slider and its figure (widgets: None = when available), else the static fallback."""
        use = widgets_available() if widgets is None else widgets
        return self._widget() if use else self._static()

    def _static(self):
        from .progress import in_notebook
        figures = []
        for v in self.static:
            figures.append(self.update(v))
            if in_notebook():
                self._display(figures[-1])
        return figures

    def _display(self, fig):
        """The figure, then the animation when there is one."""
        import matplotlib.pyplot as plt
        from IPython.display import Image, display
        display(fig)
        plt.close(fig)
        if self.animate is not None:
            display(Image(data=self.animate(self.result), format="gif"))

    def _widget(self):
        import ipywidgets as w
        from IPython.display import display
        self.slider = w.FloatSlider(value=self.value, min=self.low, max=self.high, step=self.step,
                                    description=self.name, continuous_update=False,
                                    style={"description_width": "initial"})
        self.output = w.Output()

        def redraw(change=None):
            with self.output:
                self.output.clear_output(wait=True)
                self._display(self.update(self.slider.value))

        self.slider.observe(redraw, names="value")
        redraw()
        display(w.VBox([self.slider, self.output]))
        return self.slider


# ---------------------------------------------------------------------------- lesson 2
def drop_disk(e: float, height: float = 2.0, kn: float = 1.0e5, duration: float = 2.5) -> dict:
    """A disk (r = 0.5, density 1) dropped from `height` (its lowest point) onto the floor with
    restitution e. Returns t, y (centre height), vy, and e_measured = sqrt(h1 / h0), h1 the height
    of the first rebound (energy: the speed after the impact over the speed before)."""
    from . import Contact, Run, Scene, Simulation, Wall
    r = 0.5
    scene = Scene(x=[[0.0, r + height]], r=[r], contact=Contact(kn=kn, restitution=e),
                  walls=[Wall.line((0.0, 0.0), (0.0, 1.0))],
                  run=Run(gravity=(0.0, -9.81), dt_factor=0.1, duration=duration, output_every=10))
    rows = []
    with Simulation(scene) as sim:
        def keep(s):
            st = s.state()
            rows.append((st["t"], st["x"][0, 1], st["v"][0, 1]))
        keep(sim)
        sim.run(callback=keep, check_every=1000)
    t, y, vy = (np.array(c) for c in zip(*rows))
    # the first rebound: from the end of the first contact to the next one
    touching = y < r
    first = int(np.argmax(touching))
    after = first + int(np.argmax(~touching[first:]))
    back = after + int(np.argmax(touching[after:])) if touching[after:].any() else len(y)
    e_measured = math.sqrt(max(y[after:back].max() - r, 0.0) / height) if touching.any() and after > first \
        else float("nan")
    return dict(t=t, y=y, vy=vy, e_measured=e_measured, height=height, r=r)


def _draw_bounce(fig, e, res):
    _plot(fig, [(res["t"], res["y"] - res["r"], "lowest point of the disk")], ylabel="height",
          hlines=[(res["height"] * e ** (2 * k), None) for k in range(1, 6)],
          title=f"e asked {e:.2f}, measured {res['e_measured']:.3f} (dashed: bounce heights h0 e^2k)")


def _plot(fig, curves, *, ylabel, title, hlines=(), vlines=(), legend="upper right"):
    """One axes against t: curves [(t, y, label)], dashed horizontal and dotted vertical guides
    [(value, label or None)]."""
    ax = fig.subplots(1, 1)
    for t, y, label in curves:
        ax.plot(t, y, label=label)
    for value, label in hlines:
        ax.axhline(value, color="0.6", lw=0.8, ls="--", label=label)
    for value, label in vlines:
        ax.axvline(value, color="k", ls=":", label=label)
    ax.set_xlabel("t")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(loc=legend)


def restitution_explorer(value: float = 0.6) -> Explorer:
    return Explorer(drop_disk, _draw_bounce, name="restitution e", low=0.05, high=1.0, step=0.05, value=value,
                    static=(0.3, 0.9))


# ---------------------------------------------------------------------------- lesson 4
def slide_disk(mu: float, v0: float = 2.0, kn: float = 1.0e5) -> dict:
    """A disk (r = 0.5, density 1) resting on the floor, thrown at v0 without spin, Coulomb
    friction mu. Returns t, v (centre), omega_r (-omega r: the rim's speed), and t_roll_measured
    (the first time v - omega_r falls below 1 % of v0) with the rigid-body t_roll = v0/(3 mu g)."""
    from . import Contact, Run, Scene, Simulation, Wall
    g, r = 9.81, 0.5
    m = math.pi * r * r
    t_roll = v0 / (3.0 * mu * g)
    scene = Scene(x=[[0.0, r - m * g / kn]], r=[r], v=[[v0, 0.0]],
                  contact=Contact(kn=kn, restitution=0.5, kt=kn * 2.0 / 7.0, mu=mu),
                  walls=[Wall.line((0.0, 0.0), (0.0, 1.0))],
                  run=Run(gravity=(0.0, -g), dt_factor=0.1, duration=1.5 * t_roll + 0.1, output_every=5))
    rows = []
    with Simulation(scene) as sim:
        def keep(s):
            st = s.state()
            rows.append((st["t"], st["v"][0, 0], -st["omega"][0] * r))
        keep(sim)
        sim.run(callback=keep, check_every=1000)
    t, v, rim = (np.array(c) for c in zip(*rows))
    rolling = np.flatnonzero(v - rim < 0.01 * v0)
    return dict(t=t, v=v, omega_r=rim, v0=v0, mu=mu, t_roll=t_roll,
                t_roll_measured=float(t[rolling[0]]) if len(rolling) else float("nan"))


def _draw_slide(fig, mu, res):
    _plot(fig, [(res["t"], res["v"], "v (centre)"), (res["t"], res["omega_r"], "-ω r (rim)")], ylabel="speed",
          hlines=[(2 * res["v0"] / 3, "2 v0 / 3")], vlines=[(res["t_roll"], "t = v0 / (3 μ g)")], legend="lower right",
          title=f"μ = {mu:.2f}: rolls at t = {res['t_roll_measured']:.3f} (rigid body {res['t_roll']:.3f})")


def friction_explorer(value: float = 0.3) -> Explorer:
    return Explorer(slide_disk, _draw_slide, name="friction μ", low=0.1, high=1.0, step=0.05, value=value,
                    static=(0.2, 0.6))


# ---------------------------------------------------------------------------- lesson 10
class _Frames:
    """A Simulation that keeps the states read from it, one per instant (the frames a measurement
    looked at)."""

    def __init__(self, sim):
        self._sim, self.frames = sim, []

    def __getattr__(self, name):
        return getattr(self._sim, name)

    def state(self):
        st = self._sim.state()
        if not self.frames or st["t"] != self.frames[-1]["t"]:
            self.frames.append(st)
        return st


def small_silo(orifice: float, duration: float = 3.0, seed: int = 1) -> dict:
    """A silo 10 wide, filled about 8 high (mean grain diameter 1), discharging for `duration`
    through an orifice `orifice` wide. Returns the scene, the final state, the discharge record
    (t, mass, count; demlab.scenes.silo.discharge), the count of grains that left, and the frames
    the record was taken from (t, x, v: every 0.1 time unit)."""
    from .scenes import silo
    from .simulation import Simulation
    scene = silo.make_silo(width=10.0, height=8.0, orifice=orifice, seed=seed, duration=duration)
    with Simulation(scene) as sim:
        watched = _Frames(sim)
        rec = silo.discharge(scene, clog_after=1.0, sim=watched)
        state = sim.state()
    frames = {k: np.array([f[k] for f in watched.frames]) for k in ("t", "x", "v")}
    return dict(scene=scene, state=state, record=rec, left=int(rec.count[-1]), n=scene.n, frames=frames)


SILO_VIEW = (-1.0, -6.0, 11.0, 12.0)


def silo_gif(result: dict, size: float = 3.5, dpi: float = 64) -> bytes:
    """The discharge of small_silo as an animated GIF (bytes)."""
    import tempfile
    from .render import render_trajectory_gif
    f, s = result["frames"], result["scene"]
    with tempfile.TemporaryDirectory(prefix="demlab-gif-") as tmp:
        path = render_trajectory_gif(os.path.join(tmp, "silo.gif"), f["x"], s.r, v=f["v"], t=f["t"], walls=s.walls,
                                     bounds=SILO_VIEW, fps=10, progress=False, size=size, dpi=dpi)
        with open(path, "rb") as gif:
            return gif.read()


def _draw_silo(fig, D, res):
    from .render import draw_frame
    ax_scene, ax_mass = fig.subplots(1, 2, gridspec_kw=dict(width_ratios=[1.0, 1.4]))
    st, s, rec = res["state"], res["scene"], res["record"]
    draw_frame(ax_scene, st["x"], s.r, walls=s.walls, v=st["v"], bounds=SILO_VIEW, colorbar=False)
    ax_scene.set_title(f"orifice D = {D:.1f}: {res['left']} of {res['n']} grains out"
                       + (" (clogged)" if rec.clogged else ""))
    ax_mass.plot(rec.t, rec.mass)
    ax_mass.set_xlabel("t")
    ax_mass.set_ylabel("discharged mass")
    ax_mass.set_xlim(0.0, s.run.duration)


def orifice_explorer(value: float = 4.0) -> Explorer:
    return Explorer(small_silo, _draw_silo, name="orifice D", low=0.5, high=7.5, step=0.5, value=value,
                    static=(2.5, 5.0), figsize=(11.0, 4.2), animate=silo_gif)
