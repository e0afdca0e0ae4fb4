"""Reading a submission before running it: what grading allows a student's exercises.py to do.

The grader parses the source (it never imports it) and refuses, with the line and the reason:
- an import the lesson's own solution does not make (beyond a few harmless standard modules),
  so the engine's own contact law, a reference helper or `os`/`sys`/`subprocess` cannot be reached;
- the builtins that reach around that rule or touch files (open, exec, eval, compile, __import__,
  getattr/setattr/delattr, globals/locals/vars, breakpoint, input), and any dunder name other
  than __init__, __name__ and __main__;
- assigning to an attribute of an imported module (monkeypatching numpy, math or Taichi);
- a graded function or method left out, so that a class inherits a working one from the engine
  (the graded definitions are those holding a SOLUTION block in the instructor's exercises.py),
  or written as a call to super().

The instructor's own solution and wrong answers (files inside the lesson folder) are trusted.
"""
from __future__ import annotations

import ast
import os

from .student import BEGIN

HARMLESS = {"math", "numpy", "taichi", "cmath", "itertools", "functools", "collections", "dataclasses",
            "typing", "__future__", "bisect", "heapq", "statistics", "fractions"}
FORBIDDEN_CALLS = {"open", "exec", "eval", "compile", "__import__", "getattr", "setattr", "delattr",
                   "globals", "locals", "vars", "breakpoint", "input", "memoryview", "help", "exit", "quit"}
ALLOWED_DUNDERS = {"__init__", "__name__", "__main__", "__future__", "__doc__"}


def graded_definitions(solution_path: str) -> list[str]:
    """'function' or 'Class.method' for every definition holding a SOLUTION block."""
    with open(solution_path, encoding="utf-8") as f:
        text = f.read()
    tree = ast.parse(text)
    lines = [k + 1 for k, ln in enumerate(text.split("\n")) if ln.strip() == BEGIN]
    out = []

    def visit(node, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                name = prefix + child.name
                if any(child.lineno <= ln <= child.end_lineno for ln in lines) and name not in out:
                    out.append(name)
            elif isinstance(child, ast.ClassDef):
                visit(child, child.name + ".")
    visit(tree, "")
    return out


def allowed_imports(solution_path: str) -> set[str]:
    """Modules (dotted) and `module:name` pairs the lesson's solution imports, plus HARMLESS."""
    with open(solution_path, encoding="utf-8") as f:
        tree = ast.parse(f.read())
    out = set(HARMLESS)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            out |= {f"{node.module}:{a.name}" for a in node.names}
    return out


def _import_ok(module: str, allowed: set[str], name: str | None = None) -> bool:
    root = module.split(".")[0]
    if root in HARMLESS:
        return True
    if name is None:
        return module in allowed
    return f"{module}:{name}" in allowed


def screen(source: str, solution_path: str) -> list[str]:
    """Reasons (with line numbers) to refuse this source; empty when it may run."""
    return screen_against(source, allowed_imports(solution_path), graded_definitions(solution_path))


def screen_against(source: str, allowed: set[str], graded: list[str]) -> list[str]:
    """screen() with the allowed imports and the graded definitions given."""
    try:
        tree = ast.parse(source)
    except SyntaxError as exc:
        return [f"SyntaxError: {exc.msg} (exercises.py, line {exc.lineno})"]
    allowed = set(allowed) | HARMLESS
    problems = []
    modules = set()
    for node in ast.walk(tree):
        line = getattr(node, "lineno", "?")
        if isinstance(node, ast.Import):
            for a in node.names:
                if not _import_ok(a.name, allowed):
                    problems.append(f"line {line}: `import {a.name}` (this lesson's code needs only "
                                    f"{_listing(allowed)})")
                modules.add((a.asname or a.name).split(".")[0])
        elif isinstance(node, ast.ImportFrom):
            for a in node.names:
                if node.level or not node.module or not _import_ok(node.module, allowed, a.name):
                    problems.append(f"line {line}: `from {'.' * node.level}{node.module or ''} import {a.name}` "
                                    f"(this lesson's code needs only {_listing(allowed)})")
                if node.module and node.module.split(".")[0] in HARMLESS:
                    modules.add(a.asname or a.name)
        elif isinstance(node, ast.Name):
            if node.id in FORBIDDEN_CALLS:
                problems.append(f"line {line}: `{node.id}` is not allowed in graded code")
            elif node.id.startswith("__") and node.id not in ALLOWED_DUNDERS:
                problems.append(f"line {line}: `{node.id}` is not allowed in graded code")
        elif isinstance(node, ast.Attribute):
            if node.attr.startswith("__") and node.attr not in ALLOWED_DUNDERS:
                problems.append(f"line {line}: `.{node.attr}` is not allowed in graded code")
    for node in ast.walk(tree):
        targets = []
        if isinstance(node, (ast.Assign, ast.Delete)):
            targets = node.targets
        elif isinstance(node, (ast.AugAssign, ast.AnnAssign)):
            targets = [node.target]
        for t in targets:
            base = t
            while isinstance(base, (ast.Attribute, ast.Subscript)):
                base = base.value
            if t is not base and isinstance(base, ast.Name) and base.id in modules:
                problems.append(f"line {node.lineno}: changing `{base.id}` (an imported module) is not allowed")
    problems += _missing(tree, graded)
    return problems


def _listing(allowed):
    mods = sorted({a.split(":")[0] for a in allowed} - {"__future__"})
    return ", ".join(m for m in mods if m not in ("cmath", "bisect", "heapq", "statistics", "fractions"))


def _missing(tree, graded):
    """Graded definitions absent from the module (or class) body, or delegating to super()."""
    top = {n.name: n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    problems = []
    for name in graded:
        cls, _, meth = name.rpartition(".")
        if cls:
            node = top.get(cls)
            body = {n.name: n for n in node.body if isinstance(n, ast.FunctionDef)} if isinstance(node, ast.ClassDef) else {}
            fn = body.get(meth)
        else:
            fn = top.get(name) if isinstance(top.get(name), ast.FunctionDef) else None
        if fn is None:
            problems.append(f"`{name}` is not defined in exercises.py: write it there (a method the class "
                            f"inherits, or one imported, is not your work)")
            continue
        for sub in ast.walk(fn):
            if isinstance(sub, ast.Call) and isinstance(sub.func, ast.Name) and sub.func.id == "super":
                problems.append(f"line {sub.lineno}: `{name}` calls super(): write it yourself")
                break
    return problems


def is_trusted(exercises_path: str, lesson_folder: str) -> bool:
    """The instructor's own files: the lesson's exercises.py and its wrong/ answers."""
    p = os.path.realpath(exercises_path)
    root = os.path.realpath(lesson_folder) + os.sep
    return p.startswith(root)
