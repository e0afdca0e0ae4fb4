"""Graded stages of lesson 3. References: the leapfrog stability limit of a damped oscillator,
the contact modes' frequencies (DESIGN.md, "Reference results"), and the blow-up threshold of a
grain squeezed between two walls, an oscillator of stiffness 2 k_n: dt_c = 2 / sqrt(2 k_n / m)."""
import math

import numpy as np

from demlab.grading import Result, Stage, all_of, close


def _limit(omega, zeta=0.0):
    return (2.0 / omega) * (math.sqrt(1.0 + zeta * zeta) - zeta)


def check_limit(ex):
    out = []
    for omega, zeta in ((100.0, 0.0), (100.0, 0.3), (3.0e4, 0.9)):
        hint = ("leapfrog is stable for omega dt < 2 (undamped)" if zeta == 0 else
                "damping lowers the limit: (2 / omega) (sqrt(1 + zeta^2) - zeta)")
        out.append(close(ex.leapfrog_limit(omega, zeta), _limit(omega, zeta), rel=1e-6,
                         what=f"leapfrog_limit(omega={omega:g}, zeta={zeta})", hint=hint))
    return all_of(*out)


def check_modes(ex):
    out = [
        close(ex.normal_omega(1.0e5, 2.0, 2.0), math.sqrt(1.0e5 / 1.0), rel=1e-6, what="normal_omega(kn=1e5, 2, 2)",
              hint="two equal free masses: m* = m/2, omega = sqrt(2 kn / m)"),
        close(ex.normal_omega(1.0e5, 2.0), math.sqrt(1.0e5 / 2.0), rel=1e-6, what="normal_omega(kn=1e5, m=2, wall)",
              hint="against a wall the grain alone moves: m* = m"),
        close(ex.normal_omega(1.0e5, 1.0e-6, 3.0), math.sqrt(1.0e5 / (3.0e-6 / 3.000001)), rel=1e-6,
              what="normal_omega(kn=1e5, tiny mass 1e-6, 3)", hint="m* = m_i m_j / (m_i + m_j): the tiny mass sets it"),
        close(ex.tangential_omega(1.0e5, 2.0), math.sqrt(3.0e5 / 2.0), rel=1e-6, what="tangential_omega(kt=1e5, m=2, wall)",
              hint="the contact point of a disk that can roll moves with inverse mass 1/m + r^2/I = 3/m"),
        close(ex.tangential_omega(1.0e5, 2.0, 2.0), math.sqrt(3.0e5 / 1.0), rel=1e-6,
              what="tangential_omega(kt=1e5, 2, 2)", hint="omega_t = sqrt(3 kt / m*)"),
    ]
    return all_of(*out)


def squeezed_grain_stable(dt, kn=1.0e4, r=0.5, squeeze=0.01, amp=1.0e-5, steps=2000):
    """A disk squeezed between two walls, nudged sideways: True when its oscillation stays
    bounded (below 100 times its initial amplitude, still in contact with both walls) for
    `steps` steps. A stable leapfrog inflates the amplitude by 1 / sqrt(1 - (omega dt / 2)^2),
    which passes 100 only within 0.005 % of the threshold."""
    from demlab import Contact, Run, Scene, Simulation, Wall
    from demlab.errors import DemlabError
    m = math.pi * r * r
    omega = math.sqrt(2.0 * kn / m)
    scene = Scene(x=[[0.0, 0.0]], r=[r], v=[[amp * omega, 0.0]], contact=Contact(kn=kn),
                  walls=[Wall.line((-(r - squeeze), 0.0), (1.0, 0.0)), Wall.line((r - squeeze, 0.0), (-1.0, 0.0))],
                  run=Run(dt=dt, check_dt=False))
    try:
        with Simulation(scene) as sim:
            for _ in range(steps // 100):
                sim.step(100)
                x = float(sim.state()["x"][0, 0])
                if not abs(x) < 100 * amp:
                    return False
    except DemlabError:        # the engine stopped a run that blew up
        return False
    return True


def check_blowup(ex):
    kn, r = 1.0e4, 0.5
    m = math.pi * r * r
    dt_c = 2.0 / math.sqrt(2.0 * kn / m)
    calls = []

    def is_stable(dt):
        calls.append(dt)
        if len(calls) > 200:
            raise AssertionError("find_threshold called is_stable more than 200 times: does the bracket "
                                 "[dt_lo, dt_hi] shrink by half at every step?")
        return squeezed_grain_stable(dt, kn, r)

    found = ex.find_threshold(is_stable, 0.5 * dt_c, 2.0 * dt_c, 2e-3)
    res = close(found, dt_c, rel=0.005, what="blow-up threshold found by find_threshold for a grain squeezed "
                                            "between two walls", unit="s",
                hint="keep dt_lo stable and dt_hi unstable: a stable midpoint replaces dt_lo, an unstable one dt_hi")
    if res.ok:
        res = Result(True, res.message + f" (2 / omega, omega = sqrt(2 kn / m); {len(calls)} runs)", res.value)
    return res


def _scene_reference(m, kn, kt, zeta, walls):
    m = np.sort(np.asarray(m, float))
    red = ([m[0]] if walls else []) + ([m[0] * m[1] / (m[0] + m[1])] if len(m) > 1 else [])
    lims = [_limit(math.sqrt(kn / me), zeta) for me in red]
    if kt is not None:
        lims += [_limit(math.sqrt(3 * kt / me)) for me in red]
    return min(lims)


def check_scene(ex):
    rng = np.random.default_rng(7)
    r = rng.uniform(0.5, 1.5, 50)
    m = math.pi * r ** 2
    m[17] = 1.0e-3 * m[17]          # one tiny grain
    out = []
    for kt, zeta, walls, what in ((None, 0.0, True, "frictionless, walls"),
                                  (None, 0.5, False, "frictionless, strong damping zeta = 0.5, no walls"),
                                  (1.0e5, 0.2, True, "friction kt = kn, walls")):
        got = ex.scene_critical_dt(m, 1.0e5, kt=kt, zeta=zeta, walls=walls)
        out.append(close(got, _scene_reference(m, 1.0e5, kt, zeta, walls), rel=1e-6,
                         what=f"scene_critical_dt ({what})", unit="s",
                         hint="the lightest grain sets the step (its normal mode with a wall or with the next "
                              "lightest grain), and with kt close to kn the tangential mode sqrt(3 kt / m*) is faster"))
    return all_of(*out)


STAGES = [
    Stage("leapfrog limit", 2, check_limit, time_limit=30),
    Stage("contact modes", 2, check_modes, time_limit=30),
    Stage("observed blow-up", 3, check_blowup, time_limit=150),
    Stage("scene estimate", 3, check_scene, time_limit=30),
]

WRONG = {
    # the scene estimate calls the student's leapfrog_limit, so its errors show there too
    "factor_two.py": ["leapfrog limit", "scene estimate"],
    "damping_ignored.py": ["leapfrog limit", "scene estimate"],
    "tangential_no_rotation.py": ["contact modes", "scene estimate"],
    "heaviest_grain.py": ["scene estimate"],
    "bisection_wrong_side.py": ["observed blow-up"],
}
