"""A notebook's parameter sweep: 50 small runs in one process. Does it simulate or compile?

    python benchmarks/bench_sweep.py

Prints, per run, set-up (engine from the pool, upload, first forces) and simulation time, and the
process's resident memory, so that kernel reuse and memory give-back are visible.
"""
import os
import resource
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import numpy as np  # noqa: E402

from demlab import Contact, Run, Scene, Simulation, Wall  # noqa: E402


def rss_mb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def scene(e, kn, seed):
    rng = np.random.default_rng(seed)
    x = np.stack(np.meshgrid(np.arange(8) * 1.2 + 0.7, np.arange(8) * 1.2 + 0.7), -1).reshape(-1, 2)
    x += rng.uniform(-0.05, 0.05, x.shape)
    return Scene(x=x, r=np.full(len(x), 0.5), v=rng.normal(0, 1, x.shape),
                 contact=Contact(kn=kn, restitution=e, kt=0.3 * kn, mu=0.4),
                 walls=[Wall.line((0, 0), (0, 1)), Wall.line((0, 0), (1, 0)), Wall.line((10, 0), (-1, 0))],
                 run=Run(gravity=(0, -9.81), dt_factor=0.1, steps=2000))


def main():
    t_all = time.perf_counter()
    setup, sim_s = [], []
    for k in range(50):
        e = 0.2 + 0.6 * (k % 10) / 9
        kn = 1e4 * (1 + k // 10)
        t0 = time.perf_counter()
        sim = Simulation(scene(e, kn, k))
        t1 = time.perf_counter()
        sim.run()
        t2 = time.perf_counter()
        sim.close()
        setup.append(t1 - t0)
        sim_s.append(t2 - t1)
        if k in (0, 1, 2, 9, 24, 49):
            print(f"run {k:2d}: set-up {setup[-1]:6.2f} s  simulate {sim_s[-1]:6.2f} s  rss {rss_mb():6.0f} MB", flush=True)
    total = time.perf_counter() - t_all
    print(f"50 runs x 64 grains x 2000 steps in {total:.1f} s: set-up {sum(setup):.1f} s "
          f"(first run {setup[0]:.1f} s, compile included; the others {np.mean(setup[1:]) * 1e3:.0f} ms each), "
          f"simulation {sum(sim_s):.1f} s ({100 * sum(sim_s[1:]) / (sum(sim_s[1:]) + sum(setup[1:])):.0f}% of runs 2-50)")


if __name__ == "__main__":
    main()
