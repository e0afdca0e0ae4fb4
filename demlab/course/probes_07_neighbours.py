"""Lesson 7's experiments: demlab's engine with the student's GridSearch (see __init__.py)."""
import numpy as np


def settling_pile(ex, x, r, box_width, steps, dt, neighbor_every):
    """Grains (x, r) settling in a box of width box_width (floor and side walls, kn = 1e4, e = 0.3,
    g = 10), their neighbours found by ex.GridSearch: (final positions, the pairs listed by the
    search at the end (array (m, 2)), the scene's skin)."""
    from demlab import Contact, Run, Scene, Simulation, Wall
    walls = [Wall.line((0, 0), (0, 1)), Wall.line((0, 0), (1, 0)), Wall.line((box_width, 0), (-1, 0))]
    scene = Scene(x=x, r=r, contact=Contact(kn=1.0e4, restitution=0.3), walls=walls,
                  run=Run(gravity=(0.0, -10.0), dt=dt, neighbor_every=neighbor_every))
    with Simulation(scene, broadphase=ex.GridSearch()) as sim:
        sim.step(steps)
        return sim.state()["x"], np.asarray(sim.contacts()["pairs"], np.int64).reshape(-1, 2), float(scene.skin())
