"""Grade submissions: the checks run here, the student's code in a sandboxed child (remote.py).

A lesson's checks.py is imported by the grader (it is the instructor's code, or the public
self-checks); the submission never is. For each submission, one child imports it and answers the
stages one after the other (a stage that times out, crashes or errors gets the next stage a fresh
child). Before any child starts, the source is screened (screen.py) when the lesson folder holds
the instructor's solution: a refused submission scores 0 on every stage, with the reasons.

Each stage's check is `check(ex, rng)` (or `check(ex)`): `ex` runs the student's functions in the
child, `rng` is a numpy Generator seeded from the submission's name, the lesson and the stage (and
DEMLAB_GRADE_SALT, the instructor's secret, when set), so that the cases differ per student.
"""
from __future__ import annotations

import hashlib
import importlib.util
import inspect
import math
import os
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from ..errors import SceneError
from . import screen, student
from .remote import RemoteExercises, Sandbox, SandboxError, StudentError

STATUSES = ("pass", "fail", "unfinished", "error", "timeout", "crash", "refused")


@dataclass
class StageResult:
    name: str
    points: float
    max_points: float
    status: str           # one of STATUSES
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

    @classmethod
    def from_dict(cls, d):
        keys = ("name", "points", "max_points", "status", "message", "seconds")
        return cls(d["lesson"], d["path"], d["exercises"], [StageResult(*(s[k] for k in keys)) for s in d["stages"]])


@dataclass(frozen=True)
class StageInfo:
    """A stage's name and points, as a gradebook lists them."""
    name: str
    points: float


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


_LOADED: dict = {}


def load_checks(lesson_folder):
    """The lesson's checks.py, imported in the grader (cached per path and modification time)."""
    path = os.path.join(os.path.abspath(lesson_folder), "checks.py")
    key = (path, os.path.getmtime(path))
    if key not in _LOADED:
        name = "demlab_checks_" + hashlib.sha1(path.encode()).hexdigest()[:12]
        spec = importlib.util.spec_from_file_location(name, path)
        mod = importlib.util.module_from_spec(spec)
        try:
            spec.loader.exec_module(mod)
        except Exception as exc:
            raise SceneError(f"grade: {path} does not import ({type(exc).__name__}: {exc}); fix the checks") from None
        if not getattr(mod, "STAGES", None):
            raise SceneError(f"grade: {path} does not define STAGES; fix: STAGES = [Stage(name, points, check), ...]")
        _LOADED[key] = mod
    return _LOADED[key]


def stage_seed(lesson: str, stage: str, student: str) -> int:
    salt = os.environ.get("DEMLAB_GRADE_SALT", "")
    digest = hashlib.sha256(f"{salt}|{lesson}|{stage}|{student}".encode()).digest()
    return int.from_bytes(digest[:8], "little")


def _instructor_solution(lesson_folder) -> str | None:
    """The lesson's solution (exercises.py with SOLUTION blocks), when this is an instructor folder."""
    path = os.path.join(lesson_folder, "exercises.py")
    if not os.path.isfile(path):
        return None
    with open(path, encoding="utf-8", errors="replace") as f:
        if student.BEGIN not in f.read():
            return None
    return path


class _Grader:
    """Grades one submission against one lesson, stage after stage, restarting the child as needed."""

    def __init__(self, lesson_folder, exercises, student, threads=1, screened=True):
        self.folder = os.path.abspath(lesson_folder)
        self.lesson = os.path.basename(self.folder)
        self.checks = load_checks(self.folder)
        self.exercises = os.path.abspath(exercises)
        self.student = student
        self.threads = threads
        solution = _instructor_solution(self.folder)
        self.refusal = None
        if solution and screened and not screen.is_trusted(self.exercises, self.folder):
            with open(self.exercises, encoding="utf-8", errors="replace") as f:
                problems = screen.screen(f.read(), solution)
            if problems:
                self.refusal = ("grading refused this exercises.py: " + "; ".join(problems[:5])
                                + (f"; and {len(problems) - 5} more" if len(problems) > 5 else ""))
        # the instructor's tree (solutions and their wrong answers) stays out of a child's reach
        self.deny = [os.path.dirname(self.folder)] if solution else [self.folder]
        self.sandbox = None
        self.import_failure = None

    def _ensure(self):
        if self.sandbox is not None and self.sandbox.alive:
            return self.sandbox
        self.close()
        box = Sandbox(self.exercises, probes=getattr(self.checks, "PROBES", None), deny_read=self.deny,
                      threads=self.threads, limits=getattr(self.checks, "LIMITS", None))
        box.start()
        self.sandbox = box
        return box

    def close(self):
        if self.sandbox is not None:
            self.sandbox.close()
            self.sandbox = None

    def stage(self, st) -> StageResult:
        t0 = time.perf_counter()

        def result(status, message):
            points = st.points if status == "pass" else 0.0
            return StageResult(st.name, points, st.points, status, message, time.perf_counter() - t0)

        if self.refusal:
            return result("refused", self.refusal)
        if self.import_failure:
            return result(*self.import_failure)
        try:
            box = self._ensure()
        except SandboxError as exc:
            if exc.status.startswith("import-"):
                status = exc.status[len("import-"):]
                self.import_failure = ("unfinished" if status == "unfinished" else "error", exc.message)
                return result(*self.import_failure)
            return result(exc.status, exc.message)
        ex = RemoteExercises(box, time.monotonic() + st.time_limit)
        rng = np.random.default_rng(stage_seed(self.lesson, st.name, self.student))
        try:
            res = run_check(st, ex, rng)
        except SandboxError as exc:
            self.close()
            if exc.status == "timeout":
                return result("timeout", f"ran past its time limit of {st.time_limit:g} s and was stopped: an "
                                         f"endless loop, or far too many steps (a time step much too small?)")
            return result(exc.status, exc.message)
        except StudentError as exc:
            if exc.status not in ("unfinished", "fail"):
                self.close()     # a Taichi error may leave the runtime unusable: a fresh child next
            return result(exc.status, exc.message)
        except AssertionError as exc:
            return result("fail", str(exc) or "a check failed (no message)")
        except Exception as exc:   # the check choked on what the student's code returned
            return result("error", f"{type(exc).__name__} while checking what your code returned: {exc}")
        from . import Result
        if not isinstance(res, Result):
            return result("error", f"the check returned {type(res).__name__}, not a Result (instructor: "
                                   f"return Result(ok, message))")
        note = self.sandbox.drain.note() if self.sandbox is not None else ""
        if res.ok and res.value is not None and not math.isfinite(res.value):
            return result("fail", f"returned {res.value} (not a finite number): {res.message}{note}")
        return result("pass" if res.ok else "fail", res.message + note)


def run_check(stage, ex, rng):
    """stage.check(ex, rng), or stage.check(ex) for a check that draws no case."""
    takes_rng = len(inspect.signature(stage.check).parameters) >= 2
    return stage.check(ex, rng) if takes_rng else stage.check(ex)


def grade_submission(lesson_folder, exercises, student=None, only_stages=None, threads=1,
                     screened=True) -> list[StageResult]:
    """Every stage (or those named) of one submission; a crashed stage is retried once in a fresh
    child (Taichi's offline cache, shared by all processes, can fail a load that a second try
    compiles afresh)."""
    student = student or os.path.basename(os.path.dirname(os.path.abspath(exercises)))
    grader = _Grader(lesson_folder, exercises, student, threads, screened)
    out = []
    try:
        for st in grader.checks.STAGES:
            if only_stages is not None and st.name not in only_stages:
                continue
            res = grader.stage(st)
            if res.status == "crash":
                grader.close()
                res = grader.stage(st)
            out.append(res)
    finally:
        grader.close()
    return out


def stage_names(lesson_folder) -> list:
    """The lesson's Stage objects, in order."""
    return list(load_checks(lesson_folder).STAGES)


def _grade_task(task):
    """One (lesson, exercises, student, stage names, threads) task, in a pool's process."""
    lesson, exercises, student_name, names, threads = task
    return grade_submission(lesson, exercises, student=student_name, only_stages=names, threads=threads)


def _run_parallel(tasks, jobs, on_result=None, work=None):
    """work (grade_submission by default) over tasks, `jobs` grader processes at once (the checks
    run in a process's main thread: a check may run Taichi, which refuses other threads). `work`
    is a module-level function (it is sent to the pool's processes). Results in task order."""
    work = work or _grade_task
    if jobs <= 1 or len(tasks) <= 1:
        out = []
        for t in tasks:
            out.append(work(t))
            if on_result:
                on_result(t, out[-1])
        return out
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    out = [None] * len(tasks)
    from .remote import die_with_parent
    # each grader process dies with this one (and its sandboxed children with it): no orphans
    with ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"),
                             initializer=die_with_parent, initargs=(os.getpid(),)) as pool:
        futures = {pool.submit(work, t): k for k, t in enumerate(tasks)}
        for fut in as_completed(futures):
            k = futures[fut]
            out[k] = fut.result()
            if on_result:
                on_result(tasks[k], out[k])
    return out


def grade_lessons(path, jobs: int = 1, exercises: str | None = None, only_stages=None,
                  student=None) -> list[LessonResult]:
    """Grade the lesson at `path` (or every lesson below it) with the exercises.py next to each
    checks.py, or `exercises` if given (one lesson only). With jobs > 1 a lesson's stages are
    shared among that many children."""
    lessons = find_lessons(path)
    if exercises is not None and len(lessons) != 1:
        raise SceneError("grade: an exercises file can only be given for one lesson folder")
    jobs = max(1, int(jobs))
    threads = max(1, (os.cpu_count() or 1) // jobs)
    out, tasks = [], []
    for k, lesson in enumerate(lessons):
        ex = os.path.abspath(exercises or os.path.join(lesson, "exercises.py"))
        out.append(LessonResult(os.path.basename(lesson), lesson, ex))
        names = [s.name for s in stage_names(lesson) if only_stages is None or s.name in only_stages]
        groups = [names[g::jobs] for g in range(min(jobs, len(names)))] or [[]]
        tasks += [(k, (lesson, ex, student, set(g), threads)) for g in groups if g]

    by_lesson = {}
    for (k, _), results in zip(tasks, _run_parallel([t for _, t in tasks], jobs)):
        by_lesson.setdefault(k, []).extend(results)
    for k, lr in enumerate(out):
        order = {s.name: n for n, s in enumerate(stage_names(lr.path))}
        lr.stages = sorted(by_lesson.get(k, []), key=lambda s: order[s.name])
    return out


def find_submission(folder, lesson_name) -> str | None:
    """The exercises.py of one student's submission: at its top, or in a sub-folder named after
    the lesson."""
    for cand in (os.path.join(folder, "exercises.py"), os.path.join(folder, lesson_name, "exercises.py")):
        if os.path.isfile(cand):
            return cand
    return None


def parse_shard(text: str | None) -> tuple[int, int]:
    """'K/N' -> (K, N) with 1 <= K <= N (shard K of N); None -> (1, 1)."""
    if text is None:
        return 1, 1
    try:
        k, n = (int(v) for v in text.split("/"))
    except ValueError:
        raise SceneError(f"grade --shard {text!r}: give K/N, e.g. --shard 3/10 (shard 3 of 10)") from None
    if not (1 <= k <= n):
        raise SceneError(f"grade --shard {text!r}: need 1 <= K <= N")
    return k, n


def class_students(submissions, shard=(1, 1)) -> list[str]:
    """The student folders of `submissions`, sorted; shard (K, N) keeps every N-th from the K-th."""
    if not os.path.isdir(submissions):
        raise SceneError(f"grade --class: {submissions} is not a folder of submissions (one folder per student)")
    students = sorted(d for d in os.listdir(submissions) if os.path.isdir(os.path.join(submissions, d))
                      and not d.startswith("."))
    k, n = shard
    return students[k - 1::n]


def grade_class(submissions, lesson, jobs: int = 2, on_done=None, shard=(1, 1)):
    """Grade every sub-folder of `submissions` (or this shard of them) with the checks of `lesson`
    (one instructor lesson folder); returns (stages, {student: LessonResult or None when no
    exercises.py was found}). One child per student at a time, `jobs` students at once (each in its own grader process)."""
    if not is_lesson(lesson):
        raise SceneError(f"grade --class: {lesson} has no checks.py; fix: --lesson solutions/NN_topic")
    lesson = os.path.abspath(lesson)
    name = os.path.basename(lesson)
    infos = stage_names(lesson)
    jobs = max(1, int(jobs))
    threads = max(1, (os.cpu_count() or 1) // jobs)
    out, todo = {}, []
    for s in class_students(submissions, shard):
        ex = find_submission(os.path.join(submissions, s), name)
        out[s] = None if ex is None else LessonResult(name, lesson, os.path.abspath(ex))
        if ex is not None:
            todo.append(s)

    def done(task, results):
        if on_done is not None:
            for r in results:
                on_done((task[2], r.name), r)

    tasks = [(lesson, out[s].exercises, s, None, threads) for s in todo]
    for s, results in zip(todo, _run_parallel(tasks, jobs, done)):
        out[s].stages = results
    return infos, out
