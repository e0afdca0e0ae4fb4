"""Grade lessons: every stage in its own subprocess, a time limit enforced by killing it.

A stage that raises, returns NaN, crashes the interpreter or runs past its limit scores 0 with
the reason, and the other stages still run. Stages (of one lesson or of a whole class) run `jobs`
at a time.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field

from ..errors import SceneError

# limit on starting Python and importing the lesson's checks (numpy, Taichi); a stage's own
# time_limit counts from then on (it includes importing the student's exercises.py)
STARTUP_S = 60.0


@dataclass
class StageResult:
    name: str
    points: float
    max_points: float
    status: str           # pass | fail | unfinished | error | timeout | crash
    message: str
    seconds: float

    @property
    def ok(self):
        return self.status == "pass"


@dataclass
class LessonResult:
    lesson: str
    path: str
    exercises: str
    stages: list = field(default_factory=list)

    @property
    def points(self):
        return sum(s.points for s in self.stages)

    @property
    def max_points(self):
        return sum(s.max_points for s in self.stages)

    def as_dict(self):
        return dict(lesson=self.lesson, path=self.path, exercises=self.exercises, points=self.points,
                    max_points=self.max_points,
                    stages=[dict(asdict(s), ok=s.ok) for s in self.stages])


@dataclass(frozen=True)
class StageInfo:
    name: str
    points: float
    time_limit: float


def is_lesson(path) -> bool:
    return os.path.isfile(os.path.join(path, "checks.py"))


def find_lessons(path) -> list[str]:
    """PATH itself if it is a lesson folder (holds checks.py), else its lesson sub-folders, sorted."""
    path = os.path.abspath(path)
    if not os.path.isdir(path):
        raise SceneError(f"grade: {path} is not a folder; fix: give a lesson folder (with checks.py) or a "
                         f"folder of lesson folders, e.g. demlab grade lessons/01_newton_leapfrog")
    if is_lesson(path):
        return [path]
    found = sorted(os.path.join(path, d) for d in os.listdir(path) if is_lesson(os.path.join(path, d)))
    if not found:
        raise SceneError(f"grade: {path} holds no lesson (no checks.py in it or in its sub-folders); fix: "
                         f"point at lessons/NN_topic or at lessons/")
    return found


def read_stages(checks_path) -> list[StageInfo]:
    """The stage list of a checks.py, read in a subprocess (a lesson's imports stay out of the grader)."""
    code = ("import json, sys; from demlab.grading.worker import load_module; "
            "m = load_module('checks', sys.argv[1]); "
            "print(json.dumps([[s.name, s.points, s.time_limit] for s in m.STAGES]))")
    p = subprocess.run([sys.executable, "-c", code, checks_path], capture_output=True, text=True,
                       timeout=120, env=_env(1))
    if p.returncode != 0:
        tail = p.stderr.strip().splitlines()[-1:] or ["(no message)"]
        raise SceneError(f"grade: {checks_path} does not define STAGES: {tail[0]}; fix: "
                         f"STAGES = [Stage(name, points, check), ...]")
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("[")]
    return [StageInfo(str(n), float(pt), float(tl)) for n, pt, tl in json.loads(lines[-1])]


def _env(threads: int) -> dict:
    env = dict(os.environ)
    env.setdefault("DEMLAB_PROGRESS", "0")
    env["DEMLAB_THREADS"] = str(max(1, threads))
    env["PYTHONDONTWRITEBYTECODE"] = "1"    # no __pycache__ in a student's folder
    env.pop("MPLBACKEND", None)
    env["MPLBACKEND"] = "Agg"
    return env


def run_stage(checks_path, exercises_path, stage: StageInfo, threads: int = 1) -> StageResult:
    """One stage in a fresh interpreter; killed (with its children) past its time limit.

    A crash or a Taichi-internal compile error is retried once: Taichi's offline cache of
    compiled kernels is shared by every process of the user, and a kernel evicted by another
    process while this one loads it fails the load (a second try compiles it afresh)."""
    res = _run_stage_once(checks_path, exercises_path, stage, threads)
    if res.status == "crash" or (res.status == "error" and res.message.startswith("Taichi")):
        res = _run_stage_once(checks_path, exercises_path, stage, threads)
    return res


def _run_stage_once(checks_path, exercises_path, stage: StageInfo, threads: int = 1) -> StageResult:
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="demlab-grade-") as tmp:
        out = os.path.join(tmp, "result.json")
        log = os.path.join(tmp, "log.txt")
        with open(log, "w") as logf:
            proc = subprocess.Popen(
                [sys.executable, "-m", "demlab.grading.worker", os.path.abspath(checks_path),
                 os.path.abspath(exercises_path), stage.name, out],
                stdout=logf, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=_env(threads),
                cwd=os.path.dirname(os.path.abspath(exercises_path)), start_new_session=True)
            rc = _wait(proc, out + ".ready", stage.time_limit)
            if rc is None:
                if not os.path.exists(out + ".ready"):
                    msg = (f"the grader could not even start this stage within {STARTUP_S:g} s (importing "
                           f"checks.py): the machine is overloaded, or checks.py hangs")
                else:
                    msg = (f"ran past its time limit of {stage.time_limit:g} s and was stopped: an endless "
                           f"loop, or far too many steps (a time step much too small?)")
                return StageResult(stage.name, 0.0, stage.points, "timeout", msg, time.perf_counter() - t0)
        seconds = time.perf_counter() - t0
        if os.path.exists(out):
            with open(out) as f:
                r = json.load(f)
            ok = bool(r.get("ok")) and r.get("status") == "pass"
            return StageResult(stage.name, stage.points if ok else 0.0, stage.points, r.get("status", "error"),
                               r.get("message", ""), seconds)
        with open(log, errors="replace") as f:
            lines = [ln for ln in f.read().strip().splitlines() if ln.strip()]
        tail = lines[-1] if lines else "no output"
        how = f"signal {-rc}" if rc < 0 else f"exit code {rc}"
        return StageResult(stage.name, 0.0, stage.points, "crash",
                           f"the Python process running this stage died ({how}) before reporting: {tail}", seconds)


def _wait(proc, ready_path, time_limit):
    """Exit code of proc, or None after killing it: STARTUP_S to get ready, then time_limit."""
    deadline = time.monotonic() + STARTUP_S
    started = False
    while True:
        try:
            return proc.wait(timeout=0.05)
        except subprocess.TimeoutExpired:
            pass
        now = time.monotonic()
        if not started and os.path.exists(ready_path):
            started = True
            deadline = now + time_limit
        if now > deadline:
            _kill(proc)
            return None


def _kill(proc):
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        proc.kill()
    proc.wait()


def grade_tasks(tasks, jobs: int = 1, on_done=None):
    """Run (key, checks_path, exercises_path, StageInfo) tasks, `jobs` at a time; {key: StageResult}."""
    jobs = max(1, int(jobs))
    threads = max(1, (os.cpu_count() or 1) // jobs)
    results = {}

    def one(task):
        key, checks, exercises, info = task
        res = run_stage(checks, exercises, info, threads)
        if on_done is not None:
            on_done(key, res)
        return key, res

    if jobs == 1:
        for t in tasks:
            k, r = one(t)
            results[k] = r
    else:
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            for k, r in pool.map(one, tasks):
                results[k] = r
    return results


def grade_lessons(path, jobs: int = 1, exercises: str | None = None, only_stages=None) -> list[LessonResult]:
    """Grade the lesson at `path` (or every lesson below it) with the exercises.py next to each
    checks.py, or `exercises` if given (one lesson only)."""
    lessons = find_lessons(path)
    if exercises is not None and len(lessons) != 1:
        raise SceneError("grade: an exercises file can only be given for one lesson folder")
    tasks, out = [], []
    for lesson in lessons:
        checks = os.path.join(lesson, "checks.py")
        ex = exercises or os.path.join(lesson, "exercises.py")
        lr = LessonResult(os.path.basename(lesson), lesson, ex)
        out.append(lr)
        infos = read_stages(checks)
        for info in infos:
            if only_stages is None or info.name in only_stages:
                tasks.append(((len(out) - 1, info.name), checks, ex, info))
    results = grade_tasks(tasks, jobs)
    for (k, name), *_ in tasks:
        out[k].stages.append(results[(k, name)])
    return out


def find_submission(folder, lesson_name) -> str | None:
    """The exercises.py of one student's submission: at its top, or in a sub-folder named after
    the lesson."""
    for cand in (os.path.join(folder, "exercises.py"), os.path.join(folder, lesson_name, "exercises.py")):
        if os.path.isfile(cand):
            return cand
    return None


def grade_class(submissions, lesson, jobs: int = 2, on_done=None) -> tuple[list[StageInfo], dict]:
    """Grade every sub-folder of `submissions` with the checks of `lesson` (one instructor lesson
    folder); returns (stages, {student: LessonResult or None when no exercises.py was found})."""
    if not is_lesson(lesson):
        raise SceneError(f"grade --class: {lesson} has no checks.py; fix: --lesson solutions/NN_topic")
    if not os.path.isdir(submissions):
        raise SceneError(f"grade --class: {submissions} is not a folder of submissions (one folder per student)")
    lesson = os.path.abspath(lesson)
    name = os.path.basename(lesson)
    checks = os.path.join(lesson, "checks.py")
    infos = read_stages(checks)
    students = sorted(d for d in os.listdir(submissions) if os.path.isdir(os.path.join(submissions, d))
                      and not d.startswith("."))
    out, tasks = {}, []
    for s in students:
        ex = find_submission(os.path.join(submissions, s), name)
        if ex is None:
            out[s] = None
            continue
        out[s] = LessonResult(name, lesson, ex)
        tasks += [((s, i.name), checks, ex, i) for i in infos]
    results = grade_tasks(tasks, jobs, on_done)
    for (s, stage), *_ in tasks:
        out[s].stages.append(results[(s, stage)])
    return infos, out
