#!/usr/bin/env python3
"""The same scene in demlab and in LAMMPS (through demlab export-lammps), with the speed of each on
1 and 2 MPI ranks (LAMMPS) / CPU threads (demlab), and how far the two end states are apart.

    python benchmarks/bench_lammps_compare.py [--width 40] [--steps 1000] [--cores 1 2] [--pair hooke granular]

The scene: a slice of the settled benchmark packing (demlab/data/settled_10k.csv, grains with
x + r <= width, walls at x = 0, width and y = 0), its law (kn 1e5, gamma_n 200/time and gamma_t
100/time on the reduced mass, kt 2/7 kn, mu 0.5), gravity 10, dt 2e-4, skin 0.3. Kept to a few
seconds per run: this is not the lead benchmark (demlab bench), which times the 10k..160k scenes.
Each demlab timing runs in a fresh process (Taichi's thread count is fixed per process) and excludes
set-up and compilation; LAMMPS' figure is its "Loop time". Quote ratios from one run of this script
(shared machines are noisy).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))


def make_scene(width: float, steps: int):
    from demlab.bench import settled_scene
    from demlab.scene import Scene
    from demlab.walls import Wall
    base = settled_scene(tiles=1, steps=steps)
    keep = base.x[:, 0] + base.r <= width
    walls = [Wall.line((0.0, 0.0), (1.0, 0.0)), Wall.line((width, 0.0), (-1.0, 0.0)), Wall.line((0.0, 0.0), (0.0, 1.0))]
    return Scene(x=base.x[keep], r=base.r[keep], contact=base.contact, walls=walls,
                 run=dict(vars(base.run), output_every=steps), name=f"settled_slice_{width:g}")


def demlab_child(outdir: str, threads: int) -> dict:
    code = ("import json, numpy as np; from demlab.export.lammps import run_demlab; "
            f"t = run_demlab({outdir!r}); np.save({os.path.join(outdir, f'demlab_x_{threads}.npy')!r}, t['x'][-1]); "
            "print('RESULT', json.dumps(dict(wall_s=t['wall_s'], pss=t['particle_steps_per_s'])))")
    env = dict(os.environ, DEMLAB_THREADS=str(threads), DEMLAB_PROGRESS="0")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    for line in p.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    raise SystemExit(f"demlab failed:\n{p.stderr[-1500:]}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--width", type=float, default=40.0, help="slice of the 125-wide packing (40: ~3100 grains)")
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--cores", type=int, nargs="*", default=[1, 2], help="MPI ranks / CPU threads")
    ap.add_argument("--pair", nargs="*", default=["hooke", "granular"], help="LAMMPS pair styles to time")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    from demlab.export import lammps as L
    if L.lammps_available() is None:
        print("LAMMPS (lmp) is not installed: apt-get install -y lammps; timing demlab only")
    scene = make_scene(a.width, a.steps)
    rows = []
    with tempfile.TemporaryDirectory(prefix="demlab-vs-lammps-") as tmp:
        dirs = {}
        for pair in a.pair:
            dirs[pair] = os.path.join(tmp, pair)
            L.export_lammps(scene, dirs[pair], pair=pair)
        first = dirs[a.pair[0]]
        ref_x = {}
        for cores in a.cores:
            d = demlab_child(first, cores)
            ref_x[cores] = np.load(os.path.join(first, f"demlab_x_{cores}.npy"))
            rows.append(dict(code="demlab", style="leapfrog", cores=cores, n=scene.n, steps=a.steps, wall_s=d["wall_s"],
                             pss=d["pss"], dx=None))
            if L.lammps_available() is None:
                continue
            for pair in a.pair:
                info = L.run_lammps(dirs[pair], ranks=cores)
                lx = L.read_lammps_trajectory(dirs[pair])["x"][-1]
                dx = float(np.max(np.linalg.norm(lx - ref_x[cores], axis=1) / scene.r))
                rows.append(dict(code="lammps", style=pair, cores=cores, n=info["atoms"], steps=info["steps"],
                                 wall_s=info["loop_s"], pss=info["particle_steps_per_s"], dx=dx))
    print(f"{scene.n} grains, {a.steps} steps (dt 2e-4); dx = max |x_lammps - x_demlab| / r at the end")
    print(f"{'code':7s} {'style':9s} {'cores':>5s} {'wall s':>8s} {'particle-steps/s':>17s} {'vs demlab':>9s} {'dx':>9s}")
    for r in rows:
        same = next(x for x in rows if x["code"] == "demlab" and x["cores"] == r["cores"])
        ratio = r["pss"] / same["pss"]
        dx = "-" if r["dx"] is None else f"{r['dx']:.2e}"
        print(f"{r['code']:7s} {r['style']:9s} {r['cores']:5d} {r['wall_s']:8.3f} {r['pss']:17.4g} {ratio:9.2f} {dx:>9s}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
