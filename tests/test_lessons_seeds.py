"""The instructor's checks draw their cases per student: the solution passes whatever the seed,
and each wrong answer fails its stages whatever the seed (stages with no engine run, in-process;
the slow tests of test_grading.py run every stage through the sandbox)."""
import importlib.util
import os

import numpy as np
import pytest

from demlab.grading import Result, runner
from demlab.grading.remote import LocalExercises

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SOLUTIONS = os.path.join(ROOT, "solutions")

# stages that run no simulation in the student's code (numpy, scipy): cheap in this process
PURE = {
    "01_newton_leapfrog": ["free fall", "spring: second order", "prediction: energy error order"],
    "02_normal_contact": ["damping ratio", "prediction: restitution of a stiffer contact"],
    "03_stability": ["leapfrog limit", "contact modes", "scene estimate", "prediction: heavier grain"],
    # (the calibration's check runs the engine itself, in this process; the student's code does not)
    "04_friction": ["contact point velocity", "life of the tangential spring",
                    "calibrating e and mu from rebounds", "prediction: energy lost before rolling"],
    "05_rolling": ["rolling or sliding", "prediction: twice as fast"],
    "06_algorithm": ["all-pairs forces", "energies"],
    "07_neighbours": ["grid cells", "sweep and prune", "choice of n_v"],
    "08_initial_states": ["square grid", "hexagonal lattice", "random sequential addition", "deposit",
                          "potential minimisation"],
    "09_compaction": ["coordination number"],
    "10_granular_scenes": ["discharge rate", "Beverloo fit", "strong network", "angle of repose"],
    "11_contact_laws": ["prediction: duration at 32 v"],
    "12_boundaries_regimes": ["inertial number", "Love-Weber stress", "friction angle", "prediction: take-off amplitude"],
}
SEEDS = [1, 2, 3]
_MODULES = {}


def _load(path):
    if path not in _MODULES:
        name = "seeds_" + str(abs(hash(path)))
        spec = importlib.util.spec_from_file_location(name, path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        _MODULES[path] = mod
    return _MODULES[path]


def _outcome(lesson, stage_name, exercises, seed):
    checks = _load(os.path.join(SOLUTIONS, lesson, "checks.py"))
    stage = {s.name: s for s in checks.STAGES}[stage_name]
    try:
        res = runner.run_check(stage, LocalExercises(_load(exercises)), np.random.default_rng(seed))
    except AssertionError as exc:
        return False, str(exc)
    assert isinstance(res, Result)
    return res.ok, res.message


CASES = [(lesson, s) for lesson, stages in PURE.items() for s in stages]


@pytest.mark.parametrize("lesson, stage", CASES, ids=[f"{a}-{b}" for a, b in CASES])
def test_solution_passes_for_every_seed(lesson, stage):
    for seed in SEEDS:
        ok, msg = _outcome(lesson, stage, os.path.join(SOLUTIONS, lesson, "exercises.py"), seed)
        assert ok, (seed, msg)


def _wrong_cases():
    out = []
    for lesson, stages in PURE.items():
        wrong = _load(os.path.join(SOLUTIONS, lesson, "checks.py")).WRONG
        for f, lost in sorted(wrong.items()):
            for s in stages:
                if s in lost:
                    out.append((lesson, f, s))
    return out


WRONG = _wrong_cases()


@pytest.mark.parametrize("lesson, wrong, stage", WRONG, ids=[f"{a}-{b}-{c}" for a, b, c in WRONG])
def test_wrong_answer_fails_for_every_seed(lesson, wrong, stage):
    for seed in SEEDS:
        ok, msg = _outcome(lesson, stage, os.path.join(SOLUTIONS, lesson, "wrong", wrong), seed)
        assert not ok and msg, (seed, msg)


def _passes_the_others():
    """(lesson, wrong answer, stage): for lessons 1-5, a wrong answer that loses only stages in PURE
    (the slow sandbox test leaves it out) keeps the PURE stages it is not meant to lose."""
    out = []
    for lesson, stages in PURE.items():
        if lesson >= "06":
            continue
        wrong = _load(os.path.join(SOLUTIONS, lesson, "checks.py")).WRONG
        for f, lost in sorted(wrong.items()):
            if set(lost) <= set(stages):
                out += [(lesson, f, s) for s in stages if s not in lost]
    return out


KEPT = _passes_the_others()


@pytest.mark.parametrize("lesson, wrong, stage", KEPT, ids=[f"{a}-{b}-{c}" for a, b, c in KEPT])
def test_wrong_answer_keeps_the_stages_it_does_not_break(lesson, wrong, stage):
    ok, msg = _outcome(lesson, stage, os.path.join(SOLUTIONS, lesson, "wrong", wrong), SEEDS[0])
    assert ok, msg


def test_cases_change_with_the_student():
    seeds = {runner.stage_seed("01_newton_leapfrog", "free fall", s) for s in ("alice", "bob", "carol")}
    assert len(seeds) == 3
    assert runner.stage_seed("01_newton_leapfrog", "free fall", "alice") == \
        runner.stage_seed("01_newton_leapfrog", "free fall", "alice")
