"""Time to grade a class: K submissions of one lesson graded as `demlab grade --class` does, and the
time for a class of N extrapolated (per-student cost is flat: one child per student).

    python benchmarks/bench_grade_class.py --lesson solutions/11_contact_laws --grade 6 --class-size 100 --jobs 2

Each submission is the solution with every @ti.func / function body made textually distinct (an
unused local holding the student's number), so Taichi compiles each student's kernels afresh, as
for real students' code; --identical grades plain copies (the offline cache then serves them).
"""
import argparse
import os
import re
import shutil
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from demlab.grading import runner  # noqa: E402
from demlab.grading.student import BEGIN  # noqa: E402


def _cpu() -> float:
    """CPU seconds of this process and of its finished children (grader processes, sandboxes)."""
    import resource
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def distinct(source: str, k: int) -> str:
    """The solution with `_student_mark = k` as the first line of every SOLUTION block."""
    out = []
    for line in source.split("\n"):
        out.append(line)
        if line.strip() == BEGIN:
            indent = re.match(r"\s*", line).group(0)
            out.append(f"{indent}_student_mark = {k + 1}.0")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lesson", default="solutions/11_contact_laws")
    ap.add_argument("--grade", type=int, default=6, help="submissions actually graded")
    ap.add_argument("--class-size", type=int, default=100, help="the class size to extrapolate to")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--identical", action="store_true", help="plain copies of the solution")
    args = ap.parse_args()
    with open(os.path.join(args.lesson, "exercises.py")) as f:
        source = f.read()
    tmp = tempfile.mkdtemp(prefix="bench-class-")
    try:
        for k in range(args.grade):
            d = os.path.join(tmp, f"student{k:03d}")
            os.makedirs(d)
            with open(os.path.join(d, "exercises.py"), "w") as f:
                f.write(source if args.identical else distinct(source, k))
        t0 = time.perf_counter()
        cpu0 = _cpu()
        infos, results = runner.grade_class(tmp, args.lesson, jobs=args.jobs)
        wall = time.perf_counter() - t0
        cpu = _cpu() - cpu0
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    full = sum(1 for lr in results.values() if lr and lr.points == lr.max_points)
    for student, lr in results.items():
        for st in (lr.stages if lr else []):
            if not st.ok:      # a loaded machine can push a stage past its time limit: say so
                print(f"  {student}: {st.name} {st.status}: {st.message[:200]}")
    per = wall / args.grade
    stage_s = {i.name: sum(next(s.seconds for s in lr.stages if s.name == i.name) for lr in results.values())
               / len(results) for i in infos}
    print(f"{os.path.basename(args.lesson)}: {args.grade} submissions ({'identical' if args.identical else 'distinct'} "
          f"code) graded in {wall:.0f} s with --jobs {args.jobs} ({full} at full marks): {per:.1f} s per student")
    print("  mean seconds per stage (inside one child): " + ", ".join(f"{k} {v:.1f}" for k, v in stage_s.items()))
    est = per * args.class_size
    print(f"  a class of {args.class_size}: about {est / 60:.1f} min on this machine as loaded now (load average "
          f"{os.getloadavg()[0]:.1f}) with --jobs {args.jobs}")
    # CPU seconds do not depend on what else runs: on idle cores the class takes about CPU / cores
    cores = min(args.jobs, os.cpu_count() or 1)
    print(f"  CPU: {cpu:.0f} s in all, {cpu / args.grade:.1f} s per student: a class of {args.class_size} on "
          f"{cores} idle cores about {cpu / args.grade * args.class_size / cores / 60:.1f} min")


if __name__ == "__main__":
    main()
