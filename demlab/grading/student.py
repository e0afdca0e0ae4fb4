"""`demlab make-student`: the student version of the lessons, generated from solutions/.

    demlab make-student [--solutions solutions] [--out lessons] [LESSON ...]

For each solutions/NN_topic/:
- exercises.py (and any other .py except checks.py): every block between `### BEGIN SOLUTION`
  and `### END SOLUTION` becomes `raise NotImplementedError("hint")` at the marker's indentation;
  the hint is the `# HINT: ...` comment line just above BEGIN (which is dropped), or
  "write this function";
- checks.py (the instructor's checks: never shipped): replaced by the self-checks of public.py,
  which name the graded definitions and the imports the grading screen allows;
- lesson.ipynb (any .ipynb): solution blocks in code cells replaced the same way, every output
  and execution count cleared;
- hints.json: the hints of every exercise in tiers (`# HINT:` the idea, shown in the stub;
  `# HINT 2:` the relation; `# HINT 3:` the formula), shown on request by `demlab grade
  lessons/NN_topic --hint 2`;
- wrong/ (the instructor's wrong answers), equivalent_mutants.txt, caches and checkpoints: not copied.
The output is deterministic, so a test can regenerate it and compare bytes.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil

from ..errors import SceneError

BEGIN, END = "### BEGIN SOLUTION", "### END SOLUTION"
# `# HINT: the idea` (tier 1, in the stub), `# HINT 2: the relation`, `# HINT 3: the formula`
HINT_RE = re.compile(r"^\s*#\s*HINT(?:\s+([23]))?:\s*(.*?)\s*$")
DEFAULT_HINT = "write this function"
SKIP_DIRS = {"wrong", "__pycache__", ".ipynb_checkpoints", ".pytest_cache"}
SKIP_SUFFIXES = (".pyc", ".pyo")
INSTRUCTOR_ONLY = {"equivalent_mutants.txt"}    # the mutation campaign's notes stay with the instructor
LESSON_RE = re.compile(r"^\d\d_[A-Za-z0-9_]+$")


def strip_solutions(text: str, where: str = "<text>", top_level: bool = False) -> str:
    """Replace every solution block of a source text by a NotImplementedError stub (top_level:
    a block may sit at column 0, as in a notebook cell)."""
    lines = text.split("\n")
    out, k = [], 0
    while k < len(lines):
        line = lines[k]
        s = line.strip()
        if s == END:
            raise SceneError(f"{where}, line {k + 1}: '{END}' without a '{BEGIN}' above it")
        if s != BEGIN:
            out.append(line)
            k += 1
            continue
        indent = line[:len(line) - len(line.lstrip())]
        if not indent and not top_level:
            raise SceneError(f"{where}, line {k + 1}: a solution block at module level; fix: put it inside "
                             f"the function the student writes")
        tiers = {}
        while out and HINT_RE.match(out[-1]):
            m = HINT_RE.match(out.pop())
            tiers[int(m.group(1) or 1)] = m.group(2)
        hint = tiers.get(1) or DEFAULT_HINT
        start = k
        k += 1
        while k < len(lines) and lines[k].strip() != END:
            if lines[k].strip() == BEGIN:
                raise SceneError(f"{where}, line {k + 1}: '{BEGIN}' inside the block opened at line {start + 1}")
            k += 1
        if k == len(lines):
            raise SceneError(f"{where}, line {start + 1}: '{BEGIN}' is never closed by '{END}'")
        out.append(f"{indent}raise NotImplementedError({json.dumps(hint, ensure_ascii=False)})")
        k += 1
    return "\n".join(out)


def solution_hints(text: str) -> dict[str, list[str]]:
    """{graded definition ('f' or 'Class.f'): [tier 1, tier 2, tier 3 hints]} of a solution's text
    (the HINT comments just above each SOLUTION block; missing tiers are left out)."""
    import ast
    tree = ast.parse(text)
    lines = text.split("\n")
    owners = []

    def visit(node, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                owners.append((child.lineno, child.end_lineno, prefix + child.name))
            elif isinstance(child, ast.ClassDef):
                visit(child, child.name + ".")
    visit(tree, "")
    out = {}
    for k, line in enumerate(lines):
        if line.strip() != BEGIN:
            continue
        tiers, j = {}, k - 1
        while j >= 0 and HINT_RE.match(lines[j]):
            m = HINT_RE.match(lines[j])
            tiers[int(m.group(1) or 1)] = m.group(2)
            j -= 1
        name = next((n for a, b, n in owners if a <= k + 1 <= b), None)
        if name and tiers:
            out.setdefault(name, [tiers[t] for t in sorted(tiers)])
    return out


def student_notebook(text: str, where: str = "<notebook>") -> str:
    """A notebook (JSON text) with solution blocks stubbed and every output cleared."""
    nb = json.loads(text)
    for n, cell in enumerate(nb.get("cells", [])):
        if cell.get("cell_type") != "code":
            continue
        src = cell.get("source", "")
        src = "".join(src) if isinstance(src, list) else src
        if BEGIN in src or END in src:
            src = strip_solutions(src, f"{where}, cell {n}", top_level=True)
        cell["source"] = src.splitlines(keepends=True)
        cell["outputs"] = []
        cell["execution_count"] = None
        md = cell.get("metadata", {})
        for k in ("execution", "collapsed", "scrolled"):
            md.pop(k, None)
        cell["metadata"] = md
    return json.dumps(nb, indent=1, sort_keys=True, ensure_ascii=False) + "\n"


def lesson_files(src_dir: str) -> list[str]:
    """Relative paths of the files of a solution lesson that go to the student version, sorted."""
    out = []
    for root, dirs, files in os.walk(src_dir):
        dirs[:] = sorted(d for d in dirs if d not in SKIP_DIRS and not d.startswith("."))
        for f in sorted(files):
            if f.endswith(SKIP_SUFFIXES) or f.startswith(".") or f in INSTRUCTOR_ONLY:
                continue
            out.append(os.path.relpath(os.path.join(root, f), src_dir))
    return sorted(out)


def render_lesson(src_dir: str) -> dict[str, bytes]:
    """{relative path: bytes} of the student version of one lesson."""
    out = {}
    for rel in lesson_files(src_dir):
        path = os.path.join(src_dir, rel)
        where = os.path.join(os.path.basename(src_dir), rel)
        name = os.path.basename(rel)
        if rel == "checks.py":
            out[rel] = _self_checks(src_dir).encode("utf-8")
            with open(os.path.join(src_dir, "exercises.py"), encoding="utf-8") as f:
                hints = solution_hints(f.read())
            out["hints.json"] = (json.dumps(hints, indent=1, ensure_ascii=False, sort_keys=True) + "\n").encode("utf-8")
        elif name.endswith(".py") and name != "checks.py":
            with open(path, encoding="utf-8") as f:
                out[rel] = strip_solutions(f.read(), where).encode("utf-8")
        elif name.endswith(".ipynb"):
            with open(path, encoding="utf-8") as f:
                out[rel] = student_notebook(f.read(), where).encode("utf-8")
        else:
            with open(path, "rb") as f:
                out[rel] = f.read()
    return out


def _self_checks(src_dir: str) -> str:
    from . import public, screen
    solution = os.path.join(src_dir, "exercises.py")
    allowed = screen.allowed_imports(solution) - screen.HARMLESS
    return public.self_check_source(screen.graded_definitions(solution), allowed, os.path.basename(src_dir))


def solution_lessons(solutions: str, only=None) -> list[str]:
    if not os.path.isdir(solutions):
        raise SceneError(f"make-student: {solutions} is not a folder; fix: --solutions solutions")
    names = sorted(d for d in os.listdir(solutions)
                   if LESSON_RE.match(d) and os.path.isdir(os.path.join(solutions, d)))
    if only:
        missing = [o for o in only if o not in names]
        if missing:
            raise SceneError(f"make-student: no lesson {missing} in {solutions} (lessons: {names})")
        names = [n for n in names if n in only]
    return names


def make_student(solutions: str = "solutions", out: str = "lessons", only=None) -> list[str]:
    """Write out/NN_topic/ for every (or the named) solution lesson; files in out/NN_topic/ that
    the generator does not produce are removed. Returns the lesson names written."""
    names = solution_lessons(solutions, only)
    for name in names:
        files = render_lesson(os.path.join(solutions, name))
        dst = os.path.join(out, name)
        if os.path.isdir(dst):
            shutil.rmtree(dst)
        for rel, data in files.items():
            path = os.path.join(dst, rel)
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "wb") as f:
                f.write(data)
    return names


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="demlab make-student", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--solutions", default="solutions", help="the instructor's lessons (default: solutions)")
    ap.add_argument("--out", default="lessons", help="where the student version goes (default: lessons)")
    ap.add_argument("lessons", nargs="*", help="only these lessons (NN_topic); default: all")
    args = ap.parse_args(argv)
    names = make_student(args.solutions, args.out, args.lessons or None)
    for n in names:
        print(f"{os.path.join(args.out, n)}  <-  {os.path.join(args.solutions, n)}")
    return 0
