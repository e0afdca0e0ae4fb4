"""Time to pack n grains with each geometric packer, and the packing fraction reached.

    python benchmarks/bench_packing.py            # n = 10k and 100k
    python benchmarks/bench_packing.py --n 2000   # one size, quick
    python benchmarks/bench_packing.py --n 1000 4000 --compact 0.82   # and the DEM steps to 0.82

Grains: radii uniform in [0.4, 0.6]. For each n the box is square and sized so that n grains
would fill it at a packing fraction of 0.8; packers that fill the container (grid, front,
deposit, saturated random) report how many grains they placed. ``run_packers(ns)`` returns
the rows.

With ``--compact PHI`` each packing is then compacted by DEM radius growth
(``demlab.packing.compaction.grow_radii``: frictionless, the same growth rate and time step
rule for all) to the packing fraction PHI in its own box, and the table gains the DEM steps
that took, the engine's seconds, the seconds in all (measurements, compile of the first run
included) and the fraction reached ("jam" when it jammed first). The lecture's point: the
denser the geometric start, the fewer DEM steps.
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


def run_packers_and_compact(ns, target: float, seed: int = 1, packers=PACKERS):
    """run_packers, then each packing grown by DEM to ``target``: adds dem_steps, dem_engine_s,
    dem_total_s, dem_fraction, dem_jammed to each row."""
    from demlab import runtime
    from demlab.packing.compaction import grow_radii
    runtime.init("cpu")
    rows = []
    for n in ns:
        box = box_for(n)
        for label, method, kw in packers:
            kw = {k: (n if v == "n" else v) for k, v in kw.items()}
            t0 = time.perf_counter()
            p = pack(method, radius=RADIUS, box=box, seed=seed, **kw)
            row = {"method": label, "n_target": n, "n": p.n, "seconds": time.perf_counter() - t0,
                   "fraction": p.fraction, "box": box[2]}
            if p.fraction >= target:        # already there: no DEM needed
                row.update(dem_steps=0, dem_engine_s=0.0, dem_total_s=0.0, dem_fraction=p.fraction,
                           dem_jammed=False, dem_z_bulk=None)
                rows.append(row)
                print_row(row, flush=True)
                continue
            res = grow_radii(p, target_fraction=target)
            row.update(dem_steps=res.steps, dem_engine_s=res.wall_s, dem_total_s=res.total_s,
                       dem_fraction=res.fraction, dem_jammed=res.jammed, dem_z_bulk=res.z_bulk)
            rows.append(row)
            print_row(row, flush=True)
    return rows


def print_header(compact=False):
    head = f"{'method':<24} {'n (box for)':>11} {'n placed':>9} {'seconds':>9} {'fraction':>9}"
    if compact:
        head += f" {'DEM steps':>10} {'engine s':>9} {'total s':>8} {'reached':>8}"
    print(head)


def print_row(r, flush=False):
    line = f"{r['method']:<24} {r['n_target']:>11} {r['n']:>9} {r['seconds']:>9.2f} {r['fraction']:>9.3f}"
    if "dem_steps" in r:
        reached = f"{r['dem_fraction']:.3f}" + (" jam" if r["dem_jammed"] else "")
        line += f" {r['dem_steps']:>10} {r['dem_engine_s']:>9.2f} {r['dem_total_s']:>8.1f} {reached:>8}"
    print(line, flush=flush)


def print_table(rows):
    print_header(compact=bool(rows) and "dem_steps" in rows[0])
    for r in rows:
        print_row(r)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[10_000, 100_000], help="sizes to pack")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--compact", type=float, metavar="PHI",
                    help="then compact each packing by DEM radius growth to this fraction (e.g. 0.82)")
    args = ap.parse_args(argv)
    if args.compact is None:
        print_table(run_packers(args.n, seed=args.seed))
    else:
        print_header(compact=True)
        run_packers_and_compact(args.n, args.compact, seed=args.seed)


if __name__ == "__main__":
    main()
