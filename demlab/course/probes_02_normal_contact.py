"""Lesson 2's experiments: a disk thrown at a wall with the student's SpringDashpot (see __init__.py)."""
import math

import numpy as np


def impact(ex, kn, gamma_n, r, v0, dt, max_steps):
    """A disk of radius r (density 1) thrown at a floor at speed v0 from a gap of 5 v0 dt, the
    normal force of ex.SpringDashpot: its heights and vertical velocities, one per step, until it
    is back at its start height (or max_steps): two arrays of the same length, the start included."""
    from demlab import Contact, ContactLaw, Run, Scene, Simulation, Wall
    gap = 5 * v0 * dt
    scene = Scene(x=[[0.0, r + gap]], r=[r], v=[[0.0, -v0]], contact=Contact(kn=kn, gamma_n=gamma_n),
                  walls=[Wall.line((0.0, 0.0), (0.0, 1.0))], run=Run(dt=dt))
    ys, vs = [r + gap], [-v0]
    with Simulation(scene, law=ContactLaw(normal=ex.SpringDashpot())) as sim:
        for _ in range(max_steps):
            sim.step(1)
            s = sim.state()
            ys.append(float(s["x"][0, 1]))
            vs.append(float(s["v"][0, 1]))
            if ys[-1] > r + gap or not math.isfinite(ys[-1]):
                break
    return np.array(ys), np.array(vs)


def normal_force(ex, rows):
    """ex.SpringDashpot().force on each row (delta_n, ddelta_n_dt, kn, gamma_n), inside a Taichi
    kernel: an array of forces."""
    import taichi as ti
    from demlab import runtime
    runtime.init()
    model = ex.SpringDashpot()
    rows = np.asarray(rows, dtype=np.float64).reshape(-1, 4)
    n = len(rows)
    inp = ti.field(ti.f64, shape=(n, 4))
    out = ti.field(ti.f64, shape=n)
    inp.from_numpy(rows)

    @ti.kernel
    def run():
        for q in range(n):
            out[q] = model.force(inp[q, 0], inp[q, 1], inp[q, 2], inp[q, 3])

    run()
    return out.to_numpy()
