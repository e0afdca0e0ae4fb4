"""`demlab run | demo | report | grade | make-student | bench | export-lammps | compare`.

Each subcommand lives with its module (a `main(argv)` function); this file only dispatches.
"""
from __future__ import annotations

import importlib
import sys

COMMANDS = {
    "run": ("demlab.runner", "main", "run a scene file: demlab run scene.toml --out DIR [--png] [--gif]"),
    "demo": ("demlab.scenes.demo", "main", "the hourglass, from packing to discharge: demlab demo [--out DIR]"),
    "report": ("demlab.report", "main", "error against run time: demlab report [--out DIR] [--json FILE]"),
    "grade": ("demlab.grading.cli", "grade_main", "grade lessons: demlab grade PATH [--json FILE]"),
    "make-student": ("demlab.grading.student", "main", "generate lessons/ from solutions/"),
    "bench": ("demlab.bench", "main", "speed on the benchmark scene: demlab bench [--tiles K]"),
    "export-lammps": ("demlab.export.lammps", "export_main", "write a LAMMPS deck: demlab export-lammps scene.toml DIR"),
    "course": ("demlab.site", "main", "build the course website: demlab course build --out SITE"),
    "compare": ("demlab.export.lammps", "compare_main", "run LAMMPS and demlab on DIR and compare"),
}


def usage() -> str:
    lines = ["usage: demlab COMMAND [ARGS]", "", "commands:"]
    lines += [f"  {name:14s} {help_}" for name, (_, _, help_) in COMMANDS.items()]
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(usage())
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"demlab: unknown command {name!r}\n\n{usage()}", file=sys.stderr)
        return 2
    module, func, _ = COMMANDS[name]
    from .errors import DemlabError
    try:
        return int(getattr(importlib.import_module(module), func)(rest) or 0)
    except DemlabError as exc:
        print(f"demlab {name}: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
