"""Lesson 1's experiments: demlab's engine moved by the student's Leapfrog (see __init__.py)."""
import numpy as np


def engine_free_fall(ex, x0, v0, g, dt, blocks, every):
    """One grain (radius 1) falling under gravity g from x0 with velocity v0, integrated by
    ex.Leapfrog: positions and whole-step velocities after each of `blocks` runs of `every` steps,
    two arrays of shape (blocks, 2)."""
    from demlab import Run, Scene, Simulation
    scene = Scene(x=[x0], r=[1.0], v=[v0], run=Run(gravity=(0.0, -g), dt=dt))
    xs, vs = [], []
    with Simulation(scene, integrator=ex.Leapfrog()) as sim:
        for _ in range(blocks):
            sim.step(every)
            s = sim.state()
            xs.append(s["x"][0])
            vs.append(s["v"][0])
    return np.array(xs), np.array(vs)


def resting_spring(ex, r, g, omega, y0, dt, steps):
    """A disk of radius r (density 1) on the floor, contact stiffness omega^2 m, released at height
    y0 under gravity g: its height after `steps` steps of ex.Leapfrog."""
    import math
    from demlab import Contact, Run, Scene, Simulation, Wall
    m = math.pi * r ** 2
    scene = Scene(x=[[0.0, y0]], r=[r], contact=Contact(kn=omega ** 2 * m),
                  walls=[Wall.line((0.0, 0.0), (0.0, 1.0))], run=Run(gravity=(0.0, -g), dt=dt))
    with Simulation(scene, integrator=ex.Leapfrog()) as sim:
        sim.step(steps)
        return float(sim.state()["x"][0, 1])


def damped_resting_spring(ex, r, g, omega, zeta, y0, dt, steps):
    """resting_spring with a dashpot of damping ratio zeta (gamma_n = 2 zeta omega m): the height
    after `steps` steps of ex.Leapfrog (the dashpot reads the integrator's whole-step estimate)."""
    import math
    from demlab import Contact, Run, Scene, Simulation, Wall
    m = math.pi * r ** 2
    scene = Scene(x=[[0.0, y0]], r=[r], contact=Contact(kn=omega ** 2 * m, gamma_n=2 * zeta * omega * m),
                  walls=[Wall.line((0.0, 0.0), (0.0, 1.0))], run=Run(gravity=(0.0, -g), dt=dt))
    with Simulation(scene, integrator=ex.Leapfrog()) as sim:
        sim.step(steps)
        return float(sim.state()["x"][0, 1])


def sliding_disk(ex, r, g, mu, v0, dt, blocks, every):
    """A disk of radius r set on a floor at speed v0 without spin (kn = 1e5, kt = 2/7 kn, friction
    mu), moved by ex.Leapfrog: rows (t, vx, omega) after each of `blocks` runs of `every` steps."""
    import math
    from demlab import Contact, Run, Scene, Simulation, Wall
    kn = 1.0e5
    m = math.pi * r ** 2
    scene = Scene(x=[[0.0, r - m * g / kn]], r=[r], v=[[v0, 0.0]],
                  contact=Contact(kn=kn, restitution=0.5, kt=2.0 / 7.0 * kn, mu=mu),
                  walls=[Wall.line((0.0, 0.0), (0.0, 1.0))], run=Run(gravity=(0.0, -g), dt=dt))
    out = []
    with Simulation(scene, integrator=ex.Leapfrog()) as sim:
        for _ in range(blocks):
            sim.step(every)
            s = sim.state()
            out.append((sim.t, s["v"][0, 0], s["omega"][0]))
    return np.array(out)
