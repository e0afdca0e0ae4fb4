"""The course's checks, one module per lesson (checks_NN_topic.py): the stages, points and
reference values that grade a lesson's exercises, and the plausible wrong answers each stage must
catch (WRONG). They live here, once: `solutions/NN_topic/checks.py` and the student's
`lessons/NN_topic/checks.py` only import them, so the instructor's and the student's graders
cannot drift apart."""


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
