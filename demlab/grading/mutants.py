"""Mutation testing of a lesson's checks: `demlab grade --mutants solutions/NN_topic`.

Every SOLUTION block of the lesson's exercises.py is mutated one small edit at a time, the edits a
student's slip makes:
- an arithmetic operator swapped (+ -, * /, ** *), a unary minus dropped;
- a comparison turned (< <=, > >=, < >, == !=), `and` / `or` swapped;
- an augmented assignment turned (+= -=, *= /=);
- a number changed (0 -> 1, an integer n -> n + 1, a float c -> 2 c);
- a statement deleted (an assignment or an update such as `omega += alpha dt` that never happens).
Each mutant (and each of the instructor's wrong/ answers) is graded by the lesson's checks; it is
caught when it loses at least one stage (grading stops at the first stage lost). Mutants that the
instructor has judged equivalent (they compute the same thing) are listed, with the reason, in
`solutions/NN_topic/equivalent_mutants.txt`, one per line: `MUTANT_ID  # why`. They are shown,
not hidden, and left out of the catch rate.
"""
from __future__ import annotations

import ast
import copy
import os
import random
import tempfile
import time
from dataclasses import dataclass

from ..errors import SceneError
from .student import BEGIN, END

EQUIVALENT_FILE = "equivalent_mutants.txt"

_BINOP_SWAP = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult, ast.Pow: ast.Mult,
               ast.FloorDiv: ast.Div, ast.Mod: ast.FloorDiv}
_CMP_SWAP = {ast.Lt: ast.LtE, ast.LtE: ast.Lt, ast.Gt: ast.GtE, ast.GtE: ast.Gt, ast.Eq: ast.NotEq,
             ast.NotEq: ast.Eq}
_CMP_TURN = {ast.Lt: ast.Gt, ast.Gt: ast.Lt, ast.LtE: ast.GtE, ast.GtE: ast.LtE}
_SYMBOL = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**", ast.FloorDiv: "//",
           ast.Mod: "%", ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!=",
           ast.And: "and", ast.Or: "or"}


@dataclass(frozen=True)
class Mutant:
    ident: str          # function:+line:col:what, the line counted from the function's def
    line: int
    description: str
    source: str         # the whole mutated exercises.py


def solution_blocks(text: str) -> list[tuple[int, int]]:
    """(first, last) line numbers (1-based, inclusive) of the code inside each SOLUTION block."""
    out, start = [], None
    for k, line in enumerate(text.split("\n"), 1):
        if line.strip() == BEGIN:
            start = k + 1
        elif line.strip() == END and start is not None:
            out.append((start, k - 1))
            start = None
    return out


def _enclosing(tree, line):
    """(name, first line) of the innermost function holding `line`."""
    best = ("module", 1)
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.lineno <= line <= node.end_lineno:
            best = (node.name, node.lineno)
    return best


def _offsets(text):
    starts, pos = [0], 0
    for line in text.split("\n"):
        pos += len(line) + 1
        starts.append(pos)
    return starts


def _replace(text, starts, node, new):
    a = starts[node.lineno - 1] + node.col_offset
    b = starts[node.end_lineno - 1] + node.end_col_offset
    return text[:a] + new + text[b:]


def _edits(node):
    """(description, replacement source) for the mutations of one expression or statement node."""
    out = []
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOP_SWAP:
        new = copy.deepcopy(node)
        new.op = _BINOP_SWAP[type(node.op)]()
        out.append((f"{_SYMBOL[type(node.op)]} -> {_SYMBOL[type(new.op)]}", "(" + ast.unparse(new) + ")"))
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        out.append(("unary minus dropped", "(" + ast.unparse(node.operand) + ")"))
    elif isinstance(node, ast.Compare) and len(node.ops) == 1:
        for table in (_CMP_SWAP, _CMP_TURN):
            if type(node.ops[0]) in table:
                new = copy.deepcopy(node)
                new.ops = [table[type(node.ops[0])]()]
                out.append((f"{_SYMBOL[type(node.ops[0])]} -> {_SYMBOL[type(new.ops[0])]}", "(" + ast.unparse(new) + ")"))
    elif isinstance(node, ast.BoolOp):
        new = copy.deepcopy(node)
        new.op = ast.Or() if isinstance(node.op, ast.And) else ast.And()
        out.append((f"{_SYMBOL[type(node.op)]} -> {_SYMBOL[type(new.op)]}", "(" + ast.unparse(new) + ")"))
    elif isinstance(node, ast.Constant) and type(node.value) in (int, float) and not isinstance(node.value, bool):
        v = node.value
        if v == 0:
            w = type(v)(1)
        elif isinstance(v, int):
            w = v + 1
        else:
            w = 2.0 * v
        out.append((f"constant {v!r} -> {w!r}", repr(w)))
    return out


def _statement_edits(node):
    if isinstance(node, ast.AugAssign) and type(node.op) in (ast.Add, ast.Sub, ast.Mult, ast.Div):
        swap = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult}
        new = copy.deepcopy(node)
        new.op = swap[type(node.op)]()
        yield (f"{_SYMBOL[type(node.op)]}= -> {_SYMBOL[type(new.op)]}=", ast.unparse(new))
    if isinstance(node, (ast.Assign, ast.AugAssign, ast.AnnAssign)):
        yield ("statement deleted", "pass")


def mutants(text: str) -> list[Mutant]:
    """Every mutant of the SOLUTION blocks of a solution's source text, in source order."""
    tree = ast.parse(text)
    blocks = solution_blocks(text)
    starts = _offsets(text)

    def inside(node):
        return any(a <= node.lineno and node.end_lineno <= b for a, b in blocks)

    found = []
    for node in ast.walk(tree):
        if not hasattr(node, "lineno") or not inside(node):
            continue
        edits = list(_edits(node)) if isinstance(node, ast.expr) else list(_statement_edits(node))
        for what, new in edits:
            source = _replace(text, starts, node, new)
            # lines counted from the function's `def`: an id survives edits elsewhere in the file
            name, first = _enclosing(tree, node.lineno)
            ident = f"{name}:+{node.lineno - first}:{node.col_offset}:{what}"
            try:
                compile(source, "<mutant>", "exec", dont_inherit=True)
            except SyntaxError:
                continue
            found.append(Mutant(ident, node.lineno, what, source))
    found.sort(key=lambda m: (m.line, m.ident))
    return found


def read_equivalent(lesson_folder) -> dict[str, str]:
    """{mutant id: reason} from the lesson's equivalent_mutants.txt (absent: none)."""
    path = os.path.join(lesson_folder, EQUIVALENT_FILE)
    out = {}
    if not os.path.isfile(path):
        return out
    with open(path, encoding="utf-8") as f:
        for k, line in enumerate(f, 1):
            line = line.rstrip("\n")
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            ident, _, why = line.partition("#")
            if not why.strip():
                raise SceneError(f"{path}, line {k}: say why the mutant is equivalent: `{ident.strip()}  # reason`")
            out[ident.strip()] = why.strip()
    return out


@dataclass
class MutantResult:
    ident: str
    description: str
    caught: bool
    equivalent: str = ""        # the instructor's reason, when marked equivalent
    stage: str = ""             # the first stage lost
    message: str = ""


def grade_mutant(lesson_folder, source, label="mutant") -> tuple[bool, str, str]:
    """(caught, first stage lost, its message) for one mutated exercises.py."""
    from . import runner
    with tempfile.TemporaryDirectory(prefix="demlab-mutant-") as tmp:
        path = os.path.join(tmp, "exercises.py")
        with open(path, "w", encoding="utf-8") as f:
            f.write(source)
        grader = runner._Grader(lesson_folder, path, label, screened=False)
        try:
            for st in grader.checks.STAGES:
                res = grader.stage(st)
                if res.status == "crash":
                    grader.close()
                    res = grader.stage(st)
                if not res.ok:
                    return True, st.name, res.message
        finally:
            grader.close()
    return False, "", ""


def _grade_mutant_task(task):
    """grade_mutant for one (index, lesson folder, source) task, in a grader process of a pool."""
    return grade_mutant(task[1], task[2])


def campaign(lesson_folder, sample: int | None = None, seed: int = 0, include_wrong: bool = True,
             on_done=None, jobs: int = 1) -> list[MutantResult]:
    """Grade the mutants of a lesson (a random sample of `sample` of them when given) and its
    wrong/ answers; equivalent ones (listed by the instructor) are reported, not graded. With
    jobs > 1, that many mutants are graded at once, each in its own grader process."""
    lesson_folder = os.path.abspath(lesson_folder)
    solution = os.path.join(lesson_folder, "exercises.py")
    if not os.path.isfile(solution):
        raise SceneError(f"grade --mutants: {solution} is missing; fix: point at solutions/NN_topic")
    with open(solution, encoding="utf-8") as f:
        text = f.read()
    todo = mutants(text)
    if not todo:
        raise SceneError(f"grade --mutants: {solution} has no SOLUTION block to mutate")
    equivalent = read_equivalent(lesson_folder)
    unknown = set(equivalent) - {m.ident for m in todo}
    if unknown:
        raise SceneError(f"grade --mutants: {EQUIVALENT_FILE} names mutants that do not exist (the solution "
                         f"changed?): {sorted(unknown)[:3]}; fix: list them again from `--mutants` output")
    if sample is not None and sample < len(todo):
        todo = sorted(random.Random(seed).sample(todo, sample), key=lambda m: (m.line, m.ident))
    from . import runner
    slots = [None] * len(todo)              # the results in the mutants' order, whatever order they finish in

    def done(task, verdict):
        k = task[0]
        slots[k] = MutantResult(todo[k].ident, todo[k].description, verdict[0], "", verdict[1], verdict[2])
        if on_done:
            on_done(slots[k])
    for k, m in enumerate(todo):
        if m.ident in equivalent:
            slots[k] = MutantResult(m.ident, m.description, False, equivalent[m.ident])
            if on_done:
                on_done(slots[k])
    tasks = [(k, lesson_folder, m.source) for k, m in enumerate(todo) if m.ident not in equivalent]
    runner._run_parallel(tasks, max(1, int(jobs)), done, work=_grade_mutant_task)
    out = slots
    wrong_dir = os.path.join(lesson_folder, "wrong")
    if include_wrong and os.path.isdir(wrong_dir):
        for name in sorted(f for f in os.listdir(wrong_dir) if f.endswith(".py")):
            results = runner.grade_submission(lesson_folder, os.path.join(wrong_dir, name), student="wrong")
            lost = [r for r in results if not r.ok]
            res = MutantResult(f"wrong/{name}", "the instructor's wrong answer", bool(lost), "",
                               lost[0].name if lost else "", lost[0].message if lost else "")
            out.append(res)
            if on_done:
                on_done(res)
    return out


def catch_rate(results) -> tuple[int, int, float]:
    """(caught, graded non-equivalent, rate)."""
    graded = [r for r in results if not r.equivalent]
    caught = sum(r.caught for r in graded)
    return caught, len(graded), (caught / len(graded) if graded else 1.0)


def report(lesson, results, seconds) -> str:
    caught, n, rate = catch_rate(results)
    lines = [f"{lesson}: {caught} of {n} non-equivalent mutants caught ({rate:.1%}) in {seconds:.0f} s"]
    eq = [r for r in results if r.equivalent]
    if eq:
        lines.append(f"  equivalent (marked by the instructor in {EQUIVALENT_FILE}): {len(eq)}")
        lines += [f"    {r.ident}  # {r.equivalent}" for r in eq]
    survivors = [r for r in results if not r.caught and not r.equivalent]
    if survivors:
        lines.append("  survivors (no stage lost): strengthen a check, or mark as equivalent with a reason")
        lines += [f"    {r.ident}" for r in survivors]
    return "\n".join(lines)


def main(path, sample=None, seed=0, jobs=1) -> int:
    t0 = time.perf_counter()

    def progress(r):
        tag = "equivalent" if r.equivalent else ("caught by " + repr(r.stage) if r.caught else "SURVIVED")
        print(f"  {r.ident:60s} {tag}", flush=True)

    results = campaign(path, sample=sample, seed=seed, on_done=progress, jobs=jobs)
    print(report(os.path.basename(os.path.abspath(path)), results, time.perf_counter() - t0))
    caught, n, rate = catch_rate(results)
    return 0 if rate >= 0.95 else 1
