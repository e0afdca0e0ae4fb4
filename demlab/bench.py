"""The benchmark scene (../shared/bench/settled_10k.csv, tiled K times) as a demlab Scene, and
`demlab bench`: particle-steps per second against LAMMPS measured in the same run."""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time

import numpy as np

W_TILE = 125.0


def find_bench_dir() -> str:
    """../shared/bench beside the project root (or DEMLAB_BENCH_DIR)."""
    env = os.environ.get("DEMLAB_BENCH_DIR")
    if env:
        return env
    here = os.path.dirname(os.path.abspath(__file__))
    for up in (os.path.join(here, "..", "..", "shared", "bench"), os.path.join(os.getcwd(), "..", "shared", "bench")):
        if os.path.exists(os.path.join(up, "settled_10k.csv")):
            return os.path.abspath(up)
    raise FileNotFoundError("settled_10k.csv not found: set DEMLAB_BENCH_DIR to the folder of the benchmark scene")


def settled_scene(tiles: int = 1, steps: int = 1000, broadphase: str = "grid", precision: str = "f64",
                  friction: bool = True, n_limit: int | None = None):
    """The settled packing with the benchmark's physics (see shared/bench/README.md)."""
    from .scene import Contact, Run, Scene
    from .walls import Wall
    from .scene import read_csv
    rows = read_csv(os.path.join(find_bench_dir(), "settled_10k.csv"))
    width = W_TILE
    if n_limit:
        # a slice of the whole depth, x + r <= width, closed by a wall at x = width: the same
        # pile, fewer grains (cost per grain comparable with the full scene)
        width = W_TILE * n_limit / len(rows)
        rows = rows[rows[:, 0] + rows[:, 2] <= width]
    x = np.concatenate([rows[:, :2] + [t * width, 0.0] for t in range(tiles)])
    r = np.tile(rows[:, 2], tiles)
    kn = 1.0e5
    contact = Contact(kn=kn, gamma_n_mass=200.0, kt=kn * 2.0 / 7.0, mu=0.5, gamma_t_mass=100.0) if friction else \
        Contact(kn=kn, gamma_n_mass=200.0)
    walls = [Wall.line((0.0, 0.0), (1.0, 0.0)), Wall.line((width * tiles, 0.0), (-1.0, 0.0)),
             Wall.line((0.0, 0.0), (0.0, 1.0))]
    run = Run(gravity=(0.0, -10.0), dt=2.0e-4, steps=steps, broadphase=broadphase, skin=0.3,
              neighbor_every=1000000, output_every=steps, precision=precision,
              track_energy=False)    # LAMMPS keeps no dissipation account either
    return Scene(x=x, r=r, contact=contact, walls=walls, run=run, name=f"settled_{tiles}x")


def time_demlab(tiles=1, steps=1000, broadphase="grid", precision="f64", mode="auto", friction=True, n_limit=None,
                energy=False):
    """Run the settled scene; returns a dict of figures (wall time excludes set-up and compile)."""
    from .simulation import Simulation
    from . import runtime
    scene = settled_scene(tiles, steps, broadphase, precision, friction, n_limit)
    t0 = time.perf_counter()
    sim = Simulation(scene, mode=mode, energy=energy)
    setup = time.perf_counter() - t0
    sim.step(min(20, steps))           # compile the step kernel, warm caches
    first = time.perf_counter() - t0
    w0, s0 = sim.wall_s, sim.steps_done
    sim.step(steps)
    wall = sim.wall_s - w0
    n_steps = sim.steps_done - s0
    summ = sim.summary()
    rebuild_s = _time_rebuild(sim) if sim.broadphase.name == "grid" else None
    out = dict(code="demlab", n=scene.n, steps=n_steps, wall_s=wall, particle_steps_per_s=scene.n * n_steps / wall,
               broadphase=broadphase, precision=precision, mode=sim.mode, threads=runtime.threads(),
               friction=friction, setup_s=setup, first_step_s=first, bytes_per_grain=sim.eng.bytes / scene.n,
               rebuilds=summ["neighbor_rebuilds"], ke=summ["kinetic_energy"], contacts=summ["contacts"],
               rebuild_s=rebuild_s)
    sim.close()
    return out


def _time_rebuild(sim, k: int = 5) -> float:
    """Seconds per neighbour-list rebuild (the in-kernel grid), from the final positions; the best
    of k (it runs after the timed steps, so the run's figures are untouched)."""
    import taichi as ti
    best = float("inf")
    for _ in range(k):
        ti.sync()
        t = time.perf_counter()
        sim.eng.rebuild_now()
        ti.sync()
        best = min(best, time.perf_counter() - t)
    return best


def time_lammps(tiles=1, steps=1000, ranks=1):
    """The peer: shared/bench/peer_lammps.py, or None when LAMMPS is not installed."""
    if shutil.which("lmp") is None:
        return None
    script = os.path.join(find_bench_dir(), "peer_lammps.py")
    out = subprocess.run([sys.executable, script, "--tiles", str(tiles), "--steps", str(steps), "--ranks", str(ranks)],
                         capture_output=True, text=True)
    line = out.stdout.strip().splitlines()[-1] if out.stdout.strip() else ""
    fields = dict(kv.split("=", 1) for kv in line.split()[1:] if "=" in kv)
    if "particle_steps_per_s" not in fields:
        return dict(code="lammps", error=(out.stderr or out.stdout)[-500:])
    return dict(code="lammps", ranks=ranks, n=int(fields["particles"]), steps=int(fields["steps"]),
                wall_s=float(fields["loop_s"]), particle_steps_per_s=float(fields["particle_steps_per_s"]))


def _child(args):
    """Run one demlab timing in a fresh process (threads and precision are per process)."""
    env = dict(os.environ, DEMLAB_THREADS=str(args["threads"]))
    kw = {k: v for k, v in args.items() if k != "threads"}
    code = ("import json,sys; from demlab.bench import time_demlab; "
            f"print('RESULT', json.dumps(time_demlab(**json.loads({json.dumps(json.dumps(kw))}))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    for line in out.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    return dict(code="demlab", error=out.stderr[-800:])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="demlab bench", description=__doc__)
    ap.add_argument("--tiles", type=int, nargs="*", default=[1], help="K copies of the 10k scene side by side")
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--threads", type=int, nargs="*", default=[1, 2])
    ap.add_argument("--broadphase", nargs="*", default=["grid"])
    ap.add_argument("--precision", nargs="*", default=["f64"])
    ap.add_argument("--no-lammps", action="store_true")
    ap.add_argument("--json", help="write the rows as JSON")
    a = ap.parse_args(argv)
    rows = []
    for tiles in a.tiles:
        for threads in a.threads:
            peer = None if a.no_lammps else time_lammps(tiles, a.steps, ranks=threads)
            for bp in a.broadphase:
                for prec in a.precision:
                    row = _child(dict(tiles=tiles, steps=a.steps, broadphase=bp, precision=prec, threads=threads))
                    row["threads"] = threads
                    if peer and "particle_steps_per_s" in peer and "particle_steps_per_s" in row:
                        row["ratio_vs_lammps"] = row["particle_steps_per_s"] / peer["particle_steps_per_s"]
                        row["lammps_particle_steps_per_s"] = peer["particle_steps_per_s"]
                    rows.append(row)
                    _print_row(row)
    if a.json:
        from .io import atomic_write_json
        atomic_write_json(a.json, rows)
    return 0


def _print_row(r):
    if "error" in r:
        print(f"error: {r['error']}")
        return
    ratio = f"{r['ratio_vs_lammps']:.2f}x LAMMPS ({r['lammps_particle_steps_per_s']:.3g})" if "ratio_vs_lammps" in r \
        else "no LAMMPS"
    print(f"n={r['n']:7d} threads={r['threads']} {r['broadphase']:5s} {r['precision']} mode={r['mode']:8s} "
          f"{r['particle_steps_per_s']:.3g} particle-steps/s  {ratio}  first step {r['first_step_s']:.1f}s  "
          f"{r['bytes_per_grain']:.0f} B/grain", flush=True)


if __name__ == "__main__":
    sys.exit(main())
