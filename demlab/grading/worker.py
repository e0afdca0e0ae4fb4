"""Runs ONE stage of one lesson, in its own process, and writes the outcome as JSON.

    python -m demlab.grading.worker CHECKS.py EXERCISES.py STAGE_NAME OUT.json

The parent (runner.py) enforces the time limit by killing this process; everything that can go
wrong inside the student's code (an exception, a NaN, a Taichi compile error, an exercise left
as its stub) is turned here into a message a student can act on.
"""
from __future__ import annotations

import importlib.util
import json
import math
import os
import re
import sys
import time
import traceback

STUB_RE = re.compile(r"NotImplementedError\(\s*(['\"])(.*?)\1\s*\)", re.S)


def load_module(name: str, path: str, front: bool = True):
    """Import a file as module `name` (registered in sys.modules, its folder on sys.path: first,
    or last when front=False so that the student's folder wins any `import exercises`)."""
    path = os.path.abspath(path)
    folder = os.path.dirname(path)
    if folder not in sys.path:
        if front:
            sys.path.insert(0, folder)
        else:
            sys.path.append(folder)
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None:
        raise ImportError(f"cannot import {path}")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def _where(exc, exercises_path: str) -> str:
    """' (exercises.py, line 42, in normal_force)' for the innermost frame in the student's file."""
    target = os.path.abspath(exercises_path)
    spot = ""
    for fr in traceback.extract_tb(exc.__traceback__):
        if os.path.abspath(fr.filename) == target:
            spot = f" ({os.path.basename(target)}, line {fr.lineno}, in {fr.name})"
    return spot


def explain(exc: BaseException, exercises_path: str) -> tuple[str, str]:
    """(status, message) for an exception raised while checking a stage."""
    text = str(exc)
    if isinstance(exc, NotImplementedError):
        return "unfinished", f"not written yet: {text or 'this exercise still raises NotImplementedError'}"
    if isinstance(exc, AssertionError):
        return "fail", text or "a check failed (no message)"
    # a stub left inside a @ti.func reaches Taichi's compiler as an unsupported `raise`
    m = STUB_RE.search(text)
    if m and type(exc).__name__.startswith("Taichi"):
        return "unfinished", f"not written yet: {m.group(2)}"
    if type(exc).__name__.startswith("Taichi"):
        first = text.strip().splitlines()
        tail = first[-1] if first else ""
        return "error", (f"{type(exc).__name__}: Taichi could not compile your @ti.func: {tail}. "
                         f"Inside a @ti.func use only arithmetic, ti.math / ti.abs / ti.max / ti.min, "
                         f"if/for, and return one value (or a tuple) at the end"
                         f"{_where(exc, exercises_path)}")
    first_line = text.strip().splitlines()[0] if text.strip() else ""
    return "error", f"{type(exc).__name__}: {first_line}{_where(exc, exercises_path)}"


def run_stage(checks_path: str, exercises_path: str, stage_name: str, ready_path: str | None = None) -> dict:
    t0 = time.perf_counter()
    out = {"stage": stage_name}
    ex_folder = os.path.dirname(os.path.abspath(exercises_path))
    if ex_folder not in sys.path:
        sys.path.insert(0, ex_folder)
    try:
        checks = load_module("checks", checks_path, front=False)
    except Exception as exc:   # the instructor's file: report it plainly
        return dict(out, status="error", ok=False, message=f"checks.py does not import: {type(exc).__name__}: {exc}")
    stages = {s.name: s for s in getattr(checks, "STAGES", [])}
    if stage_name not in stages:
        return dict(out, status="error", ok=False, message=f"no stage named {stage_name!r} in {checks_path}")
    stage = stages[stage_name]
    if ready_path:
        # the parent's clock for this stage's time limit starts here (start-up is not the student's)
        open(ready_path, "w").close()
        t0 = time.perf_counter()
    try:
        ex = load_module("exercises", exercises_path)
    except Exception as exc:
        status, msg = explain(exc, exercises_path)
        if status != "unfinished":
            msg = f"exercises.py does not import: {msg}"
        return dict(out, status="error" if status != "unfinished" else status, ok=False, message=msg,
                    seconds=time.perf_counter() - t0)
    from . import Result
    try:
        res = stage.check(ex)
        if not isinstance(res, Result):
            status, ok, msg = "error", False, (f"the check returned {type(res).__name__} {res!r}, not a "
                                                f"Result (instructor: return Result(ok, message))")
        elif res.ok and res.value is not None and not math.isfinite(res.value):
            status, ok, msg = "fail", False, f"returned {res.value} (not a finite number): {res.message}"
        else:
            status, ok, msg = ("pass" if res.ok else "fail"), res.ok, res.message
    except BaseException as exc:   # noqa: BLE001 - SystemExit from student code is a failure too
        if isinstance(exc, KeyboardInterrupt):
            raise
        if os.environ.get("DEMLAB_GRADE_DEBUG") == "1":   # instructors: the full traceback on stderr
            traceback.print_exc()
        status, msg = explain(exc, exercises_path)
        ok = False
    return dict(out, status=status, ok=bool(ok), message=msg, seconds=time.perf_counter() - t0)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if len(argv) != 4:
        print("usage: python -m demlab.grading.worker CHECKS.py EXERCISES.py STAGE OUT.json", file=sys.stderr)
        return 2
    checks_path, exercises_path, stage, out_path = argv
    os.environ.setdefault("DEMLAB_PROGRESS", "0")
    result = run_stage(checks_path, exercises_path, stage, out_path + ".ready")
    tmp = out_path + ".part"
    with open(tmp, "w") as f:
        json.dump(result, f)
    os.replace(tmp, out_path)
    # a normal exit: Taichi writes its offline cache of compiled kernels at exit, which the next
    # stage (same student code) reuses
    return 0


if __name__ == "__main__":
    sys.exit(main())
