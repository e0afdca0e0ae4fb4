"""Hostile scene files against `demlab run`: no traceback, no hang, no signal death, and exit 0
only with finite results that advanced in time.

    python -m demlab.fuzz --cases 500                  random scenes mutated from the schema
    python -m demlab.fuzz --corpus tests/data/hostile  hand-written files ("# expect: ..." first line)

Each case runs `python -m demlab run CASE --out DIR` in its own process with a time limit. A
generated case starts from a small valid scene and breaks one to three keys (a wrong type, inf,
NaN, a huge or tiny number, a missing table...) drawn from validate.SCHEMA, so a key added there
is fuzzed too. A corpus file may name its expected outcome on its first line: `# expect: ok` (it
must run), or `# expect: TEXT` (it must be refused with a message holding TEXT).
The test suite runs the corpus and a few generated cases (tests/test_fuzz.py); the long campaign
is this command.
"""
from __future__ import annotations

import argparse
import copy
import json
import math
import os
import random
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field

import numpy as np

from .validate import SCHEMA

BASE = {
    "name": "fuzz",
    "particles": {"x": [[1.0, 1.0], [2.2, 1.0]], "r": [0.5, 0.5]},
    "contact": {"kn": 1.0e4, "restitution": 0.5},
    "walls": [{"point": [0.0, 0.0], "normal": [0.0, 1.0]}],
    "run": {"gravity": [0.0, -9.81], "dt": 1.0e-4, "steps": 50},
}
BASE_PACKING = {
    "name": "fuzz-packing",
    "packing": {"method": "random", "n": 20, "radius": [0.3, 0.4], "box": [0.0, 0.0, 6.0, 6.0], "seed": 1},
    "contact": {"kn": 1.0e4, "restitution": 0.5},
    "run": {"gravity": [0.0, -9.81], "dt": 1.0e-4, "steps": 50},
}
PARTICLE_KEYS = ("x", "r", "v", "omega", "density", "fixed", "file")
PACKING_KEYS = ("method", "n", "radius", "box", "seed", "fraction", "saturate", "container", "lattice", "variant",
                "size")
# values that have broken parsers before: wrong types, non-finite, extreme, empty, nested
HOSTILE = ["0.5", "", "gpu", "grid", 0, -1, 1, 3, 2 ** 63 - 1, -(2 ** 63), 0.0, -0.0, 2.5, 1e-300, -1e-300,
           1e18, 1e150, 1e300, -1e300, 1.7976931348623157e308, math.inf, -math.inf, math.nan, True, False,
           [], [1.0], [0.0, -9.81], [1.0, 2.0, 3.0], ["a", "b"], [math.inf, 0.0], [math.nan, 1.0], [[1.0, 1.0]],
           [[1.0, 1.0], [2.2, 1.0]], [0.5, 0.5], [[1e300, 0.0], [2.0, 0.0]], {}, {"a": 1}, "/dev/zero", "."]


def valid_value(key, rnd: random.Random):
    """A value a key accepts (so that a mutation of another key is what fails)."""
    if key.kind == "name":
        return rnd.choice(key.choices)
    if key.kind == "bool":
        return rnd.choice([True, False])
    if key.kind == "text":
        return rnd.choice(["hooke", "hertz", "dmt"])     # model names a registry resolves (or refuses)
    if key.kind == "vector":
        return [rnd.uniform(-2, 2) for _ in range(key.size)]
    low = 1 if key.range.startswith(">= 1") else 0
    if key.kind == "integer":
        return rnd.randint(max(low, 1), 100)
    return {"(0, 1]": rnd.uniform(0.05, 1.0), "(0, 1)": rnd.uniform(0.05, 0.95)}.get(key.range, rnd.uniform(0.01, 10.0))


def mutate(rnd: random.Random, base: dict | None = None) -> dict:
    """A copy of `base` (default: BASE, or one time in four BASE_PACKING) with one to three keys
    broken (or a table dropped or replaced)."""
    d = copy.deepcopy(base if base is not None else BASE_PACKING if rnd.random() < 0.25 else BASE)
    for _ in range(rnd.randint(1, 3)):
        if "packing" in d and isinstance(d["packing"], dict) and rnd.random() < 0.5:
            d["packing"][rnd.choice(PACKING_KEYS)] = rnd.choice(HOSTILE)
            continue
        what = rnd.random()
        if what < 0.1:
            d.pop(rnd.choice(["particles", "packing", "contact", "walls", "run"]), None)
            continue
        if what < 0.15:
            d[rnd.choice(["particles", "contact", "run"])] = rnd.choice(HOSTILE)
            continue
        if what < 0.3:
            table, key = ("packing", rnd.choice(PACKING_KEYS)) if "packing" in d else \
                ("particles", rnd.choice(PARTICLE_KEYS))
        else:
            table = rnd.choice(sorted(SCHEMA))
            key = rnd.choice(sorted(SCHEMA[table]))
        value = rnd.choice(HOSTILE) if rnd.random() < 0.8 else (
            valid_value(SCHEMA[table][key], rnd) if table in SCHEMA else rnd.choice(HOSTILE))
        if table == "walls":
            walls = d.get("walls")
            if isinstance(walls, list) and walls and isinstance(walls[0], dict):
                walls[0][key] = value
        elif isinstance(d.get(table), dict):
            d[table][key] = value
    return d


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(d: dict) -> str:
    """TOML for any mix of tables, arrays of tables and values (including inf / nan)."""
    head, body = [], []
    for k, v in d.items():
        if isinstance(v, dict) and v:
            body.append(f"\n[{k}]")
            body += [f"{json.dumps(kk)} = {_toml_value(vv)}" for kk, vv in v.items()]
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for item in v:
                body.append(f"\n[[{k}]]")
                body += [f"{json.dumps(kk)} = {_toml_value(vv)}" for kk, vv in item.items()]
        else:
            head.append(f"{json.dumps(k)} = {_toml_value(v)}")
    return "\n".join(head + body) + "\n"


@dataclass
class Outcome:
    case: str
    returncode: int | None
    seconds: float
    output: str
    problem: str = ""          # empty: the case behaved
    expect: str | None = None
    checks: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problem


def expectation(path) -> str | None:
    with open(path, "rb") as f:
        first = f.readline().decode("utf-8", "replace").strip()
    return first.split(":", 1)[1].strip() if first.startswith("# expect:") else None


def _results_problem(out: str) -> str:
    """Exit 0: the files must hold finite numbers, and time must have advanced (steps > 0)."""
    try:
        with open(os.path.join(out, "summary.json")) as f:
            summary = json.load(f)
        with np.load(os.path.join(out, "final.npz")) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError) as exc:
        return f"exit 0 but the results cannot be read ({exc})"
    bad = [k for k, a in arrays.items() if a.dtype.kind == "f" and not np.all(np.isfinite(a))]
    if bad:
        return f"exit 0 with non-finite {', '.join(bad)}"
    if summary.get("steps", 0) == 0:
        return ""            # steps = 0: the initial state, written on purpose
    if not (summary.get("t", 0.0) > 0.0 and float(arrays["t"]) > 0.0):
        return f"exit 0 but time did not advance (t = {summary.get('t')})"
    return ""


def run_case(path, timeout: float = 120.0, workdir: str | None = None) -> Outcome:
    """Run `demlab run` on one scene file in a child process and judge what it did."""
    path = os.fspath(path)
    expect = expectation(path)
    with tempfile.TemporaryDirectory(dir=workdir) as tmp:
        out = os.path.join(tmp, "out")
        env = dict(os.environ, DEMLAB_PROGRESS="0")
        here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        env["PYTHONPATH"] = os.pathsep.join([here] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
        t0 = time.perf_counter()
        try:
            p = subprocess.run([sys.executable, "-m", "demlab", "run", path, "--out", out, "--quiet"],
                               capture_output=True, text=True, timeout=timeout, env=env, errors="replace")
        except subprocess.TimeoutExpired as exc:
            text = (exc.stdout or b"").decode("utf-8", "replace") if isinstance(exc.stdout, bytes) else (exc.stdout or "")
            return Outcome(path, None, timeout, text, f"no answer in {timeout:.0f} s (a hang?)", expect)
        seconds = time.perf_counter() - t0
        text = p.stdout + p.stderr
        o = Outcome(path, p.returncode, seconds, text, expect=expect)
        if p.returncode < 0:
            o.problem = f"killed by signal {-p.returncode}"
        elif "Traceback (most recent call last)" in text:
            o.problem = "a traceback: " + text.strip().splitlines()[-1][:200]
        elif p.returncode == 0:
            o.problem = _results_problem(out)
            if not o.problem and expect not in (None, "ok"):
                o.problem = f"exit 0, but it should be refused ({expect!r})"
        elif p.returncode in (1, 2):
            if "error" not in p.stderr:
                o.problem = f"exit {p.returncode} without an error message"
            elif expect == "ok":
                o.problem = "refused, but it should run: " + p.stderr.strip().splitlines()[-1][:200]
            elif expect is not None and expect.lower() not in p.stderr.lower():
                o.problem = f"refused, but the message does not name {expect!r}: {p.stderr.strip()[:300]}"
        else:
            o.problem = f"exit status {p.returncode}"
        return o


def generate(n: int, seed: int, folder: str) -> list:
    """Write n mutated scenes into folder; returns their paths."""
    rnd = random.Random(seed)
    paths = []
    for k in range(n):
        path = os.path.join(folder, f"case_{seed}_{k:04d}.toml")
        with open(path, "w") as f:
            f.write(to_toml(mutate(rnd)))
        paths.append(path)
    return paths


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m demlab.fuzz", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", type=int, default=100, help="generated cases (default 100)")
    ap.add_argument("--corpus", help="also run every *.toml in this folder")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds per case (default 120)")
    ap.add_argument("--keep", help="write the generated cases into this folder (kept)")
    a = ap.parse_args(argv)
    if a.cases < 0 or a.timeout <= 0:
        print("python -m demlab.fuzz: error: --cases must be >= 0 and --timeout > 0", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        folder = a.keep or tmp
        os.makedirs(folder, exist_ok=True)
        paths = generate(a.cases, a.seed, folder)
        if a.corpus:
            paths += sorted(os.path.join(a.corpus, f) for f in os.listdir(a.corpus) if f.endswith(".toml"))
        failed, refused, ran = [], 0, 0
        for path in paths:
            o = run_case(path, a.timeout)
            if not o.ok:
                failed.append(o)
                print(f"FAIL {os.path.basename(path)}: {o.problem}", flush=True)
            elif o.returncode == 0:
                ran += 1
            else:
                refused += 1
        print(f"{len(paths)} cases: {ran} ran, {refused} refused with a message, {len(failed)} failed")
        if failed and not a.keep:
            print("(rerun with --keep DIR to keep the generated cases)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
