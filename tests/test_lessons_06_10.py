"""Lessons 6 to 10 (general algorithm, neighbours, initial states, compaction, granular scenes).

Fast tests run the instructor's checks that need no engine in this process: the solutions pass them, every wrong
answer fails exactly the stages its WRONG entry names among them, an untouched stub raises its hint,
and lessons/ holds what `demlab make-student` generates. The slow tests go through the grader itself
(one subprocess per stage, as `demlab grade` does): solutions at full marks, every wrong answer
losing the stages it names, and every notebook executed headless.
"""
import importlib.util
import os
import time

import numpy as np
import pytest

from demlab.grading import Result, runner, student
from demlab.grading.remote import LocalExercises

from conftest import notebook_sample

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SOLUTIONS = os.path.join(ROOT, "solutions")
LESSONS = os.path.join(ROOT, "lessons")
MINE = ["06_algorithm", "07_neighbours", "08_initial_states", "09_compaction", "10_granular_scenes"]

# stages whose check runs no simulation (numpy, scipy, demlab.packing): cheap enough in-process
NO_ENGINE = {
    "06_algorithm": ["all-pairs forces", "energies", "prediction: energy error"],
    "07_neighbours": ["grid cells", "sweep and prune", "choice of n_v", "prediction: tests saved"],
    "08_initial_states": ["square grid", "hexagonal lattice", "random sequential addition",
                          "polydisperse placement", "deposit", "potential minimisation", "prediction: grid fraction"],
    "09_compaction": ["coordination number", "prediction: floor pressure"],
    "10_granular_scenes": ["discharge rate", "Beverloo fit", "strong network", "angle of repose",
                           "prediction: rate ratio"],
}


def _load(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


_CACHE = {}


def _module(lesson, rel, root=SOLUTIONS):
    key = (root, lesson, rel)
    if key not in _CACHE:
        tag = rel.replace("/", "_").replace(".py", "")
        _CACHE[key] = _load(f"lesson{lesson[:2]}_{tag}_{abs(hash(root))}", os.path.join(root, lesson, rel))
    return _CACHE[key]


def _stage(lesson, name):
    return {s.name: s for s in _module(lesson, "checks.py").STAGES}[name]


def _run(stage, ex, seed=0):
    """The stage's check on an imported module, in this process (cases drawn from `seed`)."""
    return runner.run_check(stage, LocalExercises(ex), np.random.default_rng(seed))


def _outcome(stage, ex):
    """(ok, message) of one stage run in-process, as the grader scores it."""
    try:
        res = _run(stage, ex)
    except AssertionError as exc:
        return False, str(exc)
    assert isinstance(res, Result), f"{stage.name}: the check returned {res!r}, not a Result"
    return res.ok, res.message


NO_ENGINE_CASES = [(lesson, s) for lesson in MINE for s in NO_ENGINE[lesson]]
WRONG_CASES = [(lesson, w) for lesson in MINE for w in sorted(_module(lesson, "checks.py").WRONG)]
# the wrong answers that lose a stage running the engine: graded through the grader (slow); the
# others are settled in this process by test_wrong_answer_fails_exactly_its_engine_free_stages
ENGINE_WRONG_CASES = [(lesson, w) for lesson, w in WRONG_CASES
                      if set(_module(lesson, "checks.py").WRONG[w]) - set(NO_ENGINE[lesson])]


def test_stage_lists_are_graded_lessons():
    """2 to 5 stages each, every WRONG file present and naming stages that exist."""
    for lesson in MINE:
        checks = _module(lesson, "checks.py")
        names = [s.name for s in checks.STAGES]
        assert 2 <= len(names) <= 7 and len(set(names)) == len(names), (lesson, names)
        assert set(NO_ENGINE[lesson]) <= set(names)
        for wrong, stages in checks.WRONG.items():
            assert os.path.isfile(os.path.join(SOLUTIONS, lesson, "wrong", wrong)), (lesson, wrong)
            assert stages and set(stages) <= set(names), (lesson, wrong, stages)
        # every stage is lost by at least one plausible wrong answer
        lost = set().union(*map(set, checks.WRONG.values()))
        assert lost == set(names), (lesson, set(names) - lost)


@pytest.mark.parametrize("lesson, stage", NO_ENGINE_CASES, ids=[f"{a}-{b}" for a, b in NO_ENGINE_CASES])
def test_solution_passes_stage(lesson, stage):
    ok, msg = _outcome(_stage(lesson, stage), _module(lesson, "exercises.py"))
    assert ok, msg


@pytest.mark.parametrize("lesson, wrong", WRONG_CASES, ids=[f"{a}-{b}" for a, b in WRONG_CASES])
def test_wrong_answer_fails_exactly_its_engine_free_stages(lesson, wrong):
    ex = _module(lesson, f"wrong/{wrong}")
    expected = set(_module(lesson, "checks.py").WRONG[wrong])
    for name in NO_ENGINE[lesson]:
        ok, msg = _outcome(_stage(lesson, name), ex)
        if name in expected:
            assert not ok, f"{wrong} should lose {name!r} but passed: {msg}"
            assert msg, f"{wrong}: stage {name!r} failed without a message"
        else:
            assert ok, f"{wrong} should keep {name!r} but failed: {msg}"


@pytest.mark.parametrize("lesson, stage", NO_ENGINE_CASES, ids=[f"{a}-{b}" for a, b in NO_ENGINE_CASES])
def test_student_stub_raises_its_hint(lesson, stage):
    ex = _module(lesson, "exercises.py", root=LESSONS)
    with pytest.raises(NotImplementedError) as info:
        _run(_stage(lesson, stage), ex)
    assert str(info.value).strip(), "the stub should carry a hint"


def test_lessons_are_generated_from_solutions(tmp_path):
    """lessons/06..10 are byte for byte what make-student writes (run it after editing solutions/)."""
    student.make_student(SOLUTIONS, str(tmp_path), only=MINE)
    for lesson in MINE:
        for dirpath, _, files in os.walk(tmp_path / lesson):
            for f in files:
                rel = os.path.relpath(os.path.join(dirpath, f), tmp_path)
                with open(os.path.join(dirpath, f), "rb") as a, open(os.path.join(LESSONS, rel), "rb") as b:
                    assert a.read() == b.read(), f"lessons/{rel} is out of date: run demlab make-student {lesson}"
        assert not os.path.exists(os.path.join(LESSONS, lesson, "wrong")), "wrong answers must not reach students"


# ---------------------------------------------------------------------- through the grader (slow)
@pytest.mark.slow
@pytest.mark.parametrize("lesson", MINE)
def test_solution_scores_full_marks(lesson):
    lr = runner.grade_lessons(os.path.join(SOLUTIONS, lesson), jobs=2)[0]
    assert lr.points == lr.max_points, [(s.name, s.status, s.message) for s in lr.stages if not s.ok]


@pytest.mark.slow
@pytest.mark.parametrize("lesson, wrong", ENGINE_WRONG_CASES, ids=[f"{a}-{b}" for a, b in ENGINE_WRONG_CASES])
def test_wrong_answer_loses_its_stages_in_the_grader(lesson, wrong):
    folder = os.path.join(SOLUTIONS, lesson)
    expected = _module(lesson, "checks.py").WRONG[wrong]
    lr = runner.grade_lessons(folder, jobs=2, exercises=os.path.join(folder, "wrong", wrong),
                              only_stages=set(expected))[0]
    assert {s.name for s in lr.stages} == set(expected)
    for s in lr.stages:
        assert not s.ok and s.points == 0 and s.status in ("fail", "error") and s.message, (s.name, s.status)


# the first graded function of each lesson: its mutants lose the first stage, so a sample is cheap
FIRST_STAGE = {"06_algorithm": "contact_forces", "07_neighbours": "grid_pairs", "08_initial_states": "grid_packing",
               "09_compaction": "coordination_number", "10_granular_scenes": "flow_rate"}


@pytest.mark.slow
def test_a_sample_of_each_lessons_mutants_is_caught():
    """The catch-rate figure on a cheap sample (`demlab grade --mutants solutions/NN_topic` grades
    them all): one mutant of each lesson's first graded function, drawn at random, loses a stage."""
    import random
    from demlab.grading import mutants
    rnd = random.Random(6)
    for lesson in MINE:
        folder = os.path.join(SOLUTIONS, lesson)
        with open(os.path.join(folder, "exercises.py"), encoding="utf-8") as f:
            pool = [m for m in mutants.mutants(f.read()) if m.ident.startswith(FIRST_STAGE[lesson] + ":")
                    and m.ident not in mutants.read_equivalent(folder)]
        m = rnd.choice(pool)
        caught, stage, message = mutants.grade_mutant(folder, m.source)
        assert caught and message, f"{lesson}: mutant {m.ident} survived"


@pytest.mark.slow
@pytest.mark.parametrize("lesson", notebook_sample(MINE))
def test_notebook_runs_headless(lesson):
    import nbformat
    from nbclient import NotebookClient
    folder = os.path.join(SOLUTIONS, lesson)
    nb = nbformat.read(os.path.join(folder, "lesson.ipynb"), as_version=4)
    t0 = time.perf_counter()
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": folder}}).execute()
    seconds = time.perf_counter() - t0
    figures = sum("image/png" in o.get("data", {}) for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    assert figures >= 2, f"{lesson}: the notebook drew {figures} figures"
    print(f"{lesson}: notebook ran in {seconds:.1f} s, {figures} figures")
