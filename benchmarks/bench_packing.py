"""Time to pack n grains with each geometric packer, and the packing fraction reached.

    python benchmarks/bench_packing.py            # n = 10k and 100k
    python benchmarks/bench_packing.py --n 2000   # one size, quick

Grains: radii uniform in [0.4, 0.6]. For each n the box is square and sized so that n grains
would fill it at a packing fraction of 0.8; packers that fill the container (grid, front,
deposit, saturated random) report how many grains they placed. ``run_packers(ns)`` returns
the rows, so DEM compaction columns can be added next to them.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from demlab.packing import Uniform, pack  # noqa: E402

RADIUS = Uniform(0.4, 0.6)

# (label, method, keywords): n=... is filled in per size where the packer takes a number
PACKERS = [
    ("grid (square)", "grid", {"lattice": "square"}),
    ("grid (hex)", "grid", {"lattice": "hex"}),
    ("random (fraction 0.45)", "random", {"fraction": 0.45}),
    ("deposit (local)", "deposit", {"variant": "local"}),
    ("deposit (global)", "deposit", {"variant": "global"}),
    ("voronoi (fraction 0.6)", "voronoi", {"fraction": 0.6}),
    ("voronoi (inscribed)", "voronoi", {"n": "n", "size": "inscribed"}),
    ("front", "front", {}),
]


def box_for(n: int, fraction: float = 0.8):
    """Square box [0, 0, L, L] that n grains of RADIUS fill at ``fraction``."""
    side = math.sqrt(n * RADIUS.mean_area / fraction)
    return [0.0, 0.0, side, side]


def run_packers(ns, seed: int = 1, packers=PACKERS):
    """One row per (packer, n): dict with method, n_target, n, seconds, fraction, box side."""
    rows = []
    for n in ns:
        box = box_for(n)
        for label, method, kw in packers:
            kw = {k: (n if v == "n" else v) for k, v in kw.items()}
            t0 = time.perf_counter()
            p = pack(method, radius=RADIUS, box=box, seed=seed, **kw)
            rows.append({"method": label, "n_target": n, "n": p.n, "seconds": time.perf_counter() - t0,
                         "fraction": p.fraction, "box": box[2]})
    return rows


def print_table(rows):
    print(f"{'method':<24} {'n (box for)':>11} {'n placed':>9} {'seconds':>9} {'fraction':>9}")
    for r in rows:
        print(f"{r['method']:<24} {r['n_target']:>11} {r['n']:>9} {r['seconds']:>9.2f} {r['fraction']:>9.3f}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[10_000, 100_000], help="sizes to pack")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    print_table(run_packers(args.n, seed=args.seed))


if __name__ == "__main__":
    main()
