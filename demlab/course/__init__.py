"""The course's experiments ("probes"), one module per lesson (probes_NN_topic.py).

A probe runs in the grading sandbox next to a student's code: it builds a scene, runs demlab's
engine with the student's piece (an integrator, a contact force, a cell search) and returns raw
measurements: numbers and arrays. It holds no reference value and judges nothing: the instructor's
checks (solutions/NN_topic/checks.py, never shipped to students) draw the cases, compute the
references and give the verdict in the grader's own process.
"""


def disk_track(scene, law, steps: int, every: int):
    """Grain 0 of `scene` run under `law` for `steps` steps, sampled every `every`: an array of
    rows (t, x, y, vx, vy, omega), one per sample (lessons 4 and 5: a disk on a floor or slope)."""
    import numpy as np
    from ..simulation import Simulation
    out = []
    with Simulation(scene, law=law) as sim:
        for _ in range(steps // every):
            sim.step(every)
            s = sim.state()
            out.append((sim.t, s["x"][0, 0], s["x"][0, 1], s["v"][0, 0], s["v"][0, 1], s["omega"][0]))
    return np.array(out)
