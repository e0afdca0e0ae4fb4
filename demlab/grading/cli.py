"""`demlab grade`: grade one lesson, all lessons, or a whole class.

    demlab grade PATH [--json FILE] [--jobs N] [--stage NAME ...]
    demlab grade --class SUBMISSIONS --lesson solutions/NN_topic --csv gradebook.csv [--jobs 2] [--json FILE]
                 [--shard K/N]       only every N-th student from the K-th (a batch job array's task K)
    demlab grade --merge SHARD.json [SHARD.json ...] --csv gradebook.csv [--json FILE]
    demlab grade --mutants solutions/NN_topic [--sample N] [--seed S] [--jobs N]
                 mutation testing of the lesson's checks (catch rate, survivors; exit 0 at >= 95 %)

Exit code 0 only at full marks (for one lesson or all of them; for a class: every student).
"""
from __future__ import annotations

import argparse
import csv
import io
import json
import os
import sys
import textwrap

from ..errors import SceneError
from ..io import atomic_write_json, atomic_write_text
from . import runner

FORMAT = "demlab-grade/1"


def _fmt_pts(x: float) -> str:
    return f"{x:g}"


def table(lessons) -> str:
    """A plain-text table: lesson, stage, points/max, status, message (wrapped)."""
    rows = []
    for lr in lessons:
        for s in lr.stages:
            msg = s.message
            if s.ok and len(msg) > 150:     # a passing stage needs no essay (the JSON keeps it all)
                msg = msg[:147].rstrip() + "..."
            rows.append((lr.lesson, s.name, f"{_fmt_pts(s.points)}/{_fmt_pts(s.max_points)}",
                         "PASS" if s.ok else s.status.upper(), msg))
    w = [max([len(h)] + [len(r[k]) for r in rows]) for k, h in enumerate(("lesson", "stage", "points", "result"))]
    head = f"{'lesson':{w[0]}}  {'stage':{w[1]}}  {'points':>{w[2]}}  {'result':{w[3]}}  message"
    out = [head, "-" * len(head)]
    indent = sum(w) + 8
    for r in rows:
        msg = textwrap.wrap(r[4], width=max(40, 110 - indent)) or [""]
        out.append(f"{r[0]:{w[0]}}  {r[1]:{w[1]}}  {r[2]:>{w[2]}}  {r[3]:{w[3]}}  {msg[0]}")
        out += [" " * indent + m for m in msg[1:]]
    total = sum(lr.points for lr in lessons)
    mx = sum(lr.max_points for lr in lessons)
    out.append("-" * len(head))
    for lr in lessons:
        if len(lessons) > 1:
            out.append(f"{lr.lesson}: {_fmt_pts(lr.points)}/{_fmt_pts(lr.max_points)}")
    out.append(f"total: {_fmt_pts(total)}/{_fmt_pts(mx)}" + ("  (full marks)" if total == mx else ""))
    return "\n".join(out)


def as_json(lessons) -> dict:
    return dict(format=FORMAT, points=sum(lr.points for lr in lessons),
                max_points=sum(lr.max_points for lr in lessons),
                lessons=[lr.as_dict() for lr in lessons])


def hints_text(lessons, tier: int) -> str:
    """The hints, up to `tier`, of every exercise whose self-check says it is not written yet."""
    out = []
    for lr in lessons:
        path = os.path.join(lr.path, "hints.json")
        if not os.path.isfile(path):
            out.append(f"{lr.lesson}: no hints.json (hints come with the student lessons, lessons/NN_topic)")
            continue
        with open(path, encoding="utf-8") as f:
            hints = json.load(f)
        todo = [s.name.split(": ", 1)[1] for s in lr.stages if s.name.startswith("written: ") and not s.ok]
        for name in todo:
            tiers = hints.get(name, [])
            out.append(f"{lr.lesson} {name}:")
            out += [f"  hint {k}: {h}" for k, h in enumerate(tiers[:tier], 1)]
            if tier < len(tiers):
                out.append(f"  (more with --hint {tier + 1})")
    return "\n".join(out) if out else "every exercise is written: no hint to give"


def gradebook_csv(infos, results) -> str:
    """One row per student: total, max, one column per stage, and the messages of failed stages."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    mx = sum(i.points for i in infos)
    w.writerow(["student", "points", "max_points"] + [f"{i.name} ({_fmt_pts(i.points)})" for i in infos]
               + ["comments"])
    for student, lr in results.items():
        if lr is None:
            w.writerow([student, 0, _fmt_pts(mx)] + [0] * len(infos) +
                       ["no exercises.py found in the submission"])
            continue
        by_name = {s.name: s for s in lr.stages}
        comments = "; ".join(f"{s.name}: {s.message}" for s in lr.stages if not s.ok)
        w.writerow([student, _fmt_pts(lr.points), _fmt_pts(mx)] +
                   [_fmt_pts(by_name[i.name].points) for i in infos] + [comments])
    return buf.getvalue()


def grade_main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="demlab grade", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("path", nargs="?", help="a lesson folder (with checks.py) or a folder of lesson folders")
    ap.add_argument("--json", metavar="FILE", help="write the results as JSON (for a course platform)")
    ap.add_argument("--jobs", type=int, default=1, help="stages (with --class: students; with --mutants: "
                                                        "mutants) graded at the same time, in as many processes")
    ap.add_argument("--stage", action="append", help="grade only this stage (repeatable)")
    ap.add_argument("--exercises", metavar="FILE", help="grade this exercises.py instead of the lesson's own")
    ap.add_argument("--class", dest="klass", metavar="SUBMISSIONS",
                    help="a folder of submissions, one folder per student")
    ap.add_argument("--lesson", help="with --class: the lesson whose checks grade the submissions")
    ap.add_argument("--csv", metavar="FILE", help="with --class or --merge: the gradebook to write")
    ap.add_argument("--shard", metavar="K/N", help="with --class: grade only shard K of N (sorted students, "
                                                   "every N-th from the K-th); merge the shards' --json with --merge")
    ap.add_argument("--merge", nargs="+", metavar="SHARD_JSON", help="merge the --json gradebooks of shards")
    ap.add_argument("--hint", type=int, choices=(1, 2, 3), metavar="TIER",
                    help="with a student lesson: the hints of the exercises not yet written, up to this tier "
                         "(1 the idea, 2 the relation, 3 the formula)")
    ap.add_argument("--mutants", metavar="LESSON", help="mutation testing of an instructor lesson's checks")
    ap.add_argument("--sample", type=int, help="with --mutants: grade only a random sample of N mutants")
    ap.add_argument("--seed", type=int, default=0, help="with --mutants --sample: the sample's seed")
    args = ap.parse_args(argv)
    if args.merge:
        return _merge(args)
    if args.mutants:
        from . import mutants
        if args.sample is not None and args.sample < 1:
            raise SceneError(f"grade --sample {args.sample}: give 1 or more")
        if args.jobs < 1:
            raise SceneError(f"grade --mutants --jobs {args.jobs}: give 1 or more")
        return mutants.main(args.mutants, sample=args.sample, seed=args.seed, jobs=args.jobs)
    if args.jobs < 1:
        raise SceneError(f"grade: --jobs = {args.jobs}; fix: 1 or more")
    if args.klass:
        return _grade_class(args)
    if not args.path:
        ap.error("give PATH (a lesson folder or a folder of lessons), or --class SUBMISSIONS --lesson L --csv F")
    lessons = runner.grade_lessons(args.path, jobs=args.jobs, exercises=args.exercises, only_stages=args.stage)
    print(table(lessons))
    if args.hint:
        print(hints_text(lessons, args.hint))
    if args.json:
        atomic_write_json(args.json, as_json(lessons))
    full = all(lr.points == lr.max_points for lr in lessons)
    return 0 if full else 1


def _grade_class(args) -> int:
    if not args.lesson or not args.csv:
        raise SceneError("grade --class needs --lesson solutions/NN_topic and --csv gradebook.csv")

    def progress(key, res):
        student, stage = key
        print(f"  {student:20s} {stage:32s} {_fmt_pts(res.points)}/{_fmt_pts(res.max_points)} "
              f"{'PASS' if res.ok else res.status.upper()}", file=sys.stderr, flush=True)

    infos, results = runner.grade_class(args.klass, args.lesson, jobs=args.jobs, on_done=progress,
                                        shard=runner.parse_shard(args.shard))
    atomic_write_text(args.csv, gradebook_csv(infos, results))
    mx = sum(i.points for i in infos)
    for student, lr in results.items():
        pts = lr.points if lr is not None else 0
        print(f"{student}: {_fmt_pts(pts)}/{_fmt_pts(mx)}" + ("" if lr is not None else "  (no exercises.py)"))
    print(f"gradebook written to {args.csv} ({len(results)} submissions)")
    if args.json:
        atomic_write_json(args.json, dict(format=FORMAT, lesson=os.path.basename(os.path.abspath(args.lesson)),
                                          shard=args.shard or "1/1",
                                          stages=[[i.name, i.points] for i in infos],
                                          students={s: (lr.as_dict() if lr else None) for s, lr in results.items()}))
    return 0 if results and all(lr is not None and lr.points == mx for lr in results.values()) else 1


def _merge(args) -> int:
    """One gradebook from the --json gradebooks of the shards of one class."""
    if not args.csv:
        raise SceneError("grade --merge needs --csv gradebook.csv")
    lesson, stages, students, shards = None, None, {}, []
    for path in args.merge:
        try:
            with open(path) as f:
                book = json.load(f)
        except (OSError, ValueError) as exc:
            raise SceneError(f"grade --merge: cannot read {path} ({exc}); fix: give the --json files of "
                             f"`demlab grade --class ... --shard K/N`") from None
        if book.get("format") != FORMAT or "students" not in book or "stages" not in book:
            raise SceneError(f"grade --merge: {path} is not a class gradebook ({FORMAT} with students)")
        if lesson is None:
            lesson, stages = book["lesson"], book["stages"]
        elif book["lesson"] != lesson or book["stages"] != stages:
            raise SceneError(f"grade --merge: {path} grades {book['lesson']!r} with other stages than "
                             f"{args.merge[0]} ({lesson!r}): merge the shards of one lesson only")
        shards.append(book.get("shard", "1/1"))
        for s, lr in book["students"].items():
            if s in students:
                raise SceneError(f"grade --merge: student {s!r} is in two shards (second: {path})")
            students[s] = lr
    infos = [runner.StageInfo(str(n), float(p)) for n, p in stages]
    results = {s: (None if d is None else runner.LessonResult.from_dict(d)) for s, d in sorted(students.items())}
    atomic_write_text(args.csv, gradebook_csv(infos, results))
    if args.json:
        atomic_write_json(args.json, dict(format=FORMAT, lesson=lesson, shard="1/1", stages=stages,
                                          students={s: d for s, d in sorted(students.items())}))
    print(f"gradebook written to {args.csv}: {len(results)} submissions from {len(shards)} shards ({', '.join(shards)})")
    mx = sum(i.points for i in infos)
    return 0 if results and all(lr is not None and lr.points == mx for lr in results.values()) else 1
