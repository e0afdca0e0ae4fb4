"""Mutation testing of the checks (`demlab grade --mutants`): the mutants are the edits a slip
makes, the checks of a toy lesson catch the ones that change the answer, equivalent mutants are
listed by the instructor (with a reason) and left out of the rate, and a sample of a real lesson's
mutants is caught."""
import os

import pytest

from demlab.errors import SceneError
from demlab.grading import mutants
from demlab.grading.cli import grade_main

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

SOLUTION = '''\
import numpy as np


def kick(v, a, dt):
    """v + a dt (numbers)."""
    ### BEGIN SOLUTION
    v = v + a * dt
    return v
    ### END SOLUTION


def clipped(x, cap):
    """x limited to [-cap, cap]."""
    ### BEGIN SOLUTION
    if x > cap:
        return cap
    return max(x, -cap)
    ### END SOLUTION
'''

CHECKS = '''\
from demlab.grading import Result, Stage, close

def check_kick(ex, rng):
    v, a, dt = rng.uniform(1, 2), rng.uniform(1, 2), rng.uniform(0.1, 0.2)
    return close(ex.kick(v, a, dt), v + a * dt, rel=1e-12, what="kick")

def check_clip(ex, rng):
    cap = rng.uniform(1, 2)
    for x in (3 * cap, -3 * cap, 0.5 * cap):
        got = ex.clipped(x, cap)
        if abs(got - max(-cap, min(cap, x))) > 1e-12:
            return Result(False, f"clipped({x}, {cap}) = {got}")
    return Result(True, "clipped right")

STAGES = [Stage("kick", 1, check_kick, time_limit=20), Stage("clip", 1, check_clip, time_limit=20)]
WRONG = {}
'''


@pytest.fixture
def lesson(tmp_path):
    d = tmp_path / "solutions" / "00_toy"
    d.mkdir(parents=True)
    (d / "exercises.py").write_text(SOLUTION)
    (d / "checks.py").write_text(CHECKS)
    return d


def test_mutants_are_one_edit_inside_solution_blocks_only():
    ms = mutants.mutants(SOLUTION)
    kinds = {m.description for m in ms}
    assert {"+ -> -", "* -> /", "> -> >=", "> -> <", "statement deleted", "unary minus dropped"} <= kinds
    assert all(m.line in range(7, 9) or m.line in range(15, 19) for m in ms), [m.ident for m in ms]
    for m in ms:
        diff = [(a, b) for a, b in zip(SOLUTION.splitlines(), m.source.splitlines()) if a != b]
        assert len(diff) == 1 and len(m.source.splitlines()) == len(SOLUTION.splitlines()), m.ident
        compile(m.source, m.ident, "exec")
    assert len({m.ident for m in ms}) == len(ms)


def test_campaign_catches_and_lists_equivalents(lesson, capsys):
    ms = mutants.mutants(SOLUTION)
    # max(x, -cap) -> max(x, cap) is caught; `if x > cap` -> `if x >= cap` returns cap either way at x == cap
    equivalent = [m.ident for m in ms if m.description == "> -> >="]
    assert len(equivalent) == 1
    (lesson / mutants.EQUIVALENT_FILE).write_text(f"{equivalent[0]}  # x == cap returns cap on both branches\n")
    results = mutants.campaign(str(lesson))
    caught, n, rate = mutants.catch_rate(results)
    assert n == len(ms) - 1 and caught == n and rate == 1.0
    eq = [r for r in results if r.equivalent]
    assert [r.ident for r in eq] == equivalent and "both branches" in eq[0].equivalent
    rc = grade_main(["--mutants", str(lesson)])
    out = capsys.readouterr().out
    assert rc == 0 and f"{n} of {n} non-equivalent mutants caught (100.0%)" in out and "equivalent" in out


def test_a_campaign_in_two_processes_gives_the_same_verdicts_in_the_same_order(lesson, tmp_path):
    (lesson / "checks.py").write_text(CHECKS.replace("for x in (3 * cap, -3 * cap, 0.5 * cap):",
                                                     "for x in (3 * cap, 0.5 * cap):"))
    alone = mutants.campaign(str(lesson))
    seen = []
    two = mutants.campaign(str(lesson), jobs=2, on_done=seen.append)
    assert [(r.ident, r.caught, r.stage) for r in two] == [(r.ident, r.caught, r.stage) for r in alone]
    assert sorted(r.ident for r in seen) == sorted(r.ident for r in two)
    assert any(not r.caught for r in two) and any(r.caught for r in two)


def test_a_survivor_is_reported_and_fails_the_exit_code(lesson, capsys):
    (lesson / "checks.py").write_text(CHECKS.replace("for x in (3 * cap, -3 * cap, 0.5 * cap):",
                                                     "for x in (3 * cap, 0.5 * cap):"))
    assert grade_main(["--mutants", str(lesson)]) == 1
    out = capsys.readouterr().out
    assert "survivors" in out and "clipped:" in out


def test_equivalent_file_must_give_reasons_and_name_real_mutants(lesson):
    (lesson / mutants.EQUIVALENT_FILE).write_text("kick:7:8:+ -> -\n")
    with pytest.raises(SceneError, match="say why"):
        mutants.campaign(str(lesson))
    (lesson / mutants.EQUIVALENT_FILE).write_text("kick:99:0:+ -> -  # gone\n")
    with pytest.raises(SceneError, match="do not exist"):
        mutants.campaign(str(lesson))


@pytest.mark.slow
def test_a_sample_of_lesson_3_mutants_is_caught():
    """The per-lesson figure on a sample: every non-equivalent mutant of the sample loses a stage."""
    results = mutants.campaign(os.path.join(ROOT, "solutions", "03_stability"), sample=6, seed=2,
                               include_wrong=False)
    caught, n, rate = mutants.catch_rate(results)
    assert n >= 5 and rate == 1.0, [(r.ident, r.caught) for r in results]
