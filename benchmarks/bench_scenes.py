"""Speed of each ready scene: particle-steps per second over a short run (after compilation).

    python benchmarks/bench_scenes.py [--time T] [NAME ...]

Prints one line per scene: grains, time step, steps run, wall seconds, particle-steps/s, and
the physics compiled in. Compilation is timed separately (setup_s): it is paid once per
physics configuration, and the offline cache makes it cheaper on a second run.
"""
from __future__ import annotations

import argparse
import time

from demlab import Simulation, runtime
from demlab.scenes import SCENES, make


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", default=list(SCENES))
    ap.add_argument("--time", type=float, default=0.5, help="simulated time per scene (default 0.5)")
    args = ap.parse_args()
    runtime.init("cpu")
    print(f"{'scene':18s} {'n':>5s} {'dt':>9s} {'steps':>6s} {'setup_s':>8s} {'run_s':>7s} {'p-steps/s':>10s}  physics")
    for name in args.names:
        scene = make(name)
        t0 = time.perf_counter()
        with Simulation(scene) as sim:
            sim.step(10)                      # the first steps compile the stepping kernel
            setup = time.perf_counter() - t0
            steps = max(1, int(round(args.time / sim.dt)))
            t1 = time.perf_counter()
            sim.step(steps)
            run_s = time.perf_counter() - t1
            physics = ",".join(sim.summary()["physics"])
        print(f"{name:18s} {scene.n:5d} {sim.dt:9.3g} {steps:6d} {setup:8.2f} {run_s:7.2f} "
              f"{steps * scene.n / run_s:10.3g}  {physics}")


if __name__ == "__main__":
    main()
