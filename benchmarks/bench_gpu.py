"""GPU readiness: the benchmark scene on the GPU against the CPU, and the engine tests on the GPU.

Run it as it is on a machine with a GPU (CUDA, Vulkan or Metal through Taichi):

    python benchmarks/bench_gpu.py                    # 10k, 160k, 1M grains; f64 and f32; GPU and CPU
    python benchmarks/bench_gpu.py --json gpu.json    # the rows as JSON too

1. Speed: the settled benchmark scene (demlab/data/settled_10k.csv, tiled: 10k = 1 tile, 160k = 16,
   1M = 100; a slice of the pile below 10k) in f64 and f32, on `arch = "gpu"` and on the CPU (all
   cores), each in its own process (Taichi's arch and precision are per process). Printed per row:
   particle-steps/s, the GPU/CPU ratio at the same size and precision, the first step (compile) and
   the contacts at the end (GPU and CPU must agree: the pile is at rest).
2. Correctness: the engine tests (free fall, contact laws, friction, conservation, broad phases,
   checkpoints) run with every scene on the GPU (benchmarks/gpu_pytest_plugin.py maps the arch).

Without a GPU (demlab.runtime.probe_gpu, in a child process), the script says so ("no GPU") and
runs the CPU rows only. `--tiny` is the CI path: a 600-grain slice, 30 steps, the CPU rows, the GPU probe, and one
engine test through the plugin (tests/test_bench_gpu.py runs it).
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)            # this checkout's demlab, as the child processes get it
ENGINE_TESTS = ["tests/test_engine_motion.py", "tests/test_engine_contact.py", "tests/test_engine_friction.py",
                "tests/test_engine_conservation.py", "tests/test_engine_broadphase.py",
                "tests/test_engine_checkpoint.py"]
TINY_TEST = "tests/test_engine_motion.py::test_free_fall_is_exact_at_whole_steps"


def _env(**extra) -> dict:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([ROOT, os.path.join(ROOT, "benchmarks"),
                                                       os.environ.get("PYTHONPATH", "")]))
    env.update(extra)
    return env


def _python(code: str, timeout: float) -> tuple[dict | None, str]:
    """Run code in a fresh process; it prints one 'RESULT <json>' line."""
    try:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env(),
                             timeout=timeout, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return None, f"timed out after {timeout:.0f} s"
    for line in out.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:]), ""
    return None, (out.stderr or out.stdout)[-800:]


def probe_gpu() -> dict:
    """Whether Taichi finds a GPU here (demlab's probe, in a child process): {"gpu": bool, "backend": name
    or the reason there is none}."""
    from demlab import runtime
    usable, what = runtime.probe_gpu(use_cache=False)
    return dict(gpu=usable, backend=what)


def gpu_name() -> str | None:
    """The GPU's name as nvidia-smi gives it (to quote figures with), or None."""
    try:
        out = subprocess.run(["nvidia-smi", "--query-gpu=name,memory.total", "--format=csv,noheader"],
                             capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def size_args(n: int) -> dict:
    """Tiles of the 10k pile for n >= 10k (rounded), a slice of it below."""
    return dict(tiles=max(1, round(n / 10000))) if n >= 10000 else dict(tiles=1, n_limit=int(n))


def time_row(n: int, arch: str, precision: str, steps: int, timeout: float) -> dict:
    kw = dict(size_args(n), steps=steps, precision=precision, arch=arch,
              mode="parallel" if arch == "gpu" else "auto")
    code = ("import json; from demlab.bench import time_demlab; "
            f"print('RESULT', json.dumps(time_demlab(**json.loads({json.dumps(json.dumps(kw))}))))")
    res, err = _python(code, timeout)
    return res if res is not None else dict(n=n, arch=arch, precision=precision, error=err)


def run_engine_tests(arch: str, tests: list[str], timeout: float) -> dict:
    """pytest on `tests` with every scene on `arch` (the plugin); returns its exit code and tail."""
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "gpu_pytest_plugin", *tests]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=timeout,
                             env=_env(DEMLAB_TEST_ARCH=arch, DEMLAB_PROGRESS="0"))
    except subprocess.TimeoutExpired:
        return dict(arch=arch, returncode=None, tail=f"timed out after {timeout:.0f} s")
    lines = (out.stdout + out.stderr).strip().splitlines()
    counts = [ln for ln in lines if re.search(r"\d+ (passed|failed|error)", ln)]    # pytest's closing line
    return dict(arch=arch, returncode=out.returncode, tail=(counts or lines or [""])[-1].strip("= "))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="*", default=[10_000, 160_000, 1_000_000])
    ap.add_argument("--precisions", nargs="*", default=["f64", "f32"], choices=["f64", "f32"])
    ap.add_argument("--steps", type=int, default=200, help="timed steps per row (after 20 warm-up steps)")
    ap.add_argument("--no-cpu", action="store_true", help="GPU rows only")
    ap.add_argument("--no-tests", action="store_true", help="skip the engine tests on the GPU")
    ap.add_argument("--tiny", action="store_true", help="the CI path: 600 grains, 30 steps, one engine test")
    ap.add_argument("--timeout", type=float, default=1800.0, help="seconds per child process")
    ap.add_argument("--json", help="write the rows and the test results as JSON")
    a = ap.parse_args(argv)
    sizes, steps, tests = a.sizes, a.steps, ENGINE_TESTS
    if a.tiny:
        sizes, steps, tests = [600], 30, [TINY_TEST]
    gpu = probe_gpu()
    gpu["name"] = gpu_name()
    print(f"GPU: {gpu['backend']} ({gpu['name'] or 'name unknown'})" if gpu["gpu"] else
          f"no GPU: {gpu['backend']}; GPU rows and GPU tests skipped", flush=True)
    archs = (["gpu"] if gpu["gpu"] else []) + ([] if a.no_cpu else ["cpu"])
    rows = []
    for n in sizes:
        for prec in a.precisions:
            by_arch = {}
            for arch in archs:
                row = time_row(n, arch, prec, steps, a.timeout)
                by_arch[arch] = row
                rows.append(row)
            if "gpu" in by_arch and "cpu" in by_arch and "error" not in by_arch["gpu"] and "error" not in by_arch["cpu"]:
                by_arch["gpu"]["ratio_vs_cpu"] = by_arch["gpu"]["particle_steps_per_s"] / by_arch["cpu"]["particle_steps_per_s"]
            for row in by_arch.values():
                _print_row(row)
    results = dict(gpu=gpu, rows=rows, tests=[])
    if not a.no_tests:
        for arch in archs if a.tiny else [x for x in archs if x == "gpu"]:
            res = run_engine_tests(arch, tests, a.timeout)
            results["tests"].append(res)
            print(f"engine tests on {arch}: {res['tail']} (exit {res['returncode']})", flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1)
    failed = [r for r in rows if "error" in r] + [t for t in results["tests"] if t["returncode"] != 0]
    return 1 if failed else 0


def _print_row(r: dict) -> None:
    if "error" in r:
        print(f"n={r['n']} {r['arch']} {r['precision']}: error: {r['error']}", flush=True)
        return
    ratio = f"  {r['ratio_vs_cpu']:.2f}x the CPU" if "ratio_vs_cpu" in r else ""
    print(f"n={r['n']:8d} {r['arch']:3s} ({r['backend']}) {r['precision']} mode={r['mode']:8s} "
          f"{r['particle_steps_per_s']:.3g} particle-steps/s{ratio}  first step {r['first_step_s']:.1f} s  "
          f"contacts {r['contacts']}  {r['bytes_per_grain']:.0f} B/grain", flush=True)


if __name__ == "__main__":
    sys.exit(main())
