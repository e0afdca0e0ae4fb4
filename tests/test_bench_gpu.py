"""The GPU script's CPU path (`benchmarks/bench_gpu.py --tiny`): it probes for a GPU, times the
benchmark scene in f64 and f32, and runs an engine test through its arch-mapping plugin."""
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_bench_gpu_tiny_runs_on_a_machine_without_a_gpu(tmp_path):
    out = tmp_path / "gpu.json"
    res = subprocess.run([sys.executable, os.path.join(ROOT, "benchmarks", "bench_gpu.py"), "--tiny", "--json", str(out)],
                         capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert res.returncode == 0, res.stdout + res.stderr
    data = json.loads(out.read_text())
    gpu = data["gpu"]
    assert gpu["backend"] is not None, gpu        # the probe ran (it used to crash the process)
    if not gpu["gpu"]:
        assert "no GPU" in res.stdout
    cpu = {r["precision"]: r for r in data["rows"] if r["arch"] == "cpu"}
    assert set(cpu) == {"f64", "f32"}
    for r in cpu.values():
        assert r["backend"] in ("x64", "arm64") and r["particle_steps_per_s"] > 0 and r["steps"] == 30
        assert 500 < r["n"] < 700
    # the pile is at rest: f32 and f64 see the same contacts, to a few in a thousand
    assert abs(cpu["f32"]["contacts"] - cpu["f64"]["contacts"]) <= 0.01 * cpu["f64"]["contacts"]
    tests = data["tests"]
    assert [t["arch"] for t in tests] == ["cpu"] and tests[0]["returncode"] == 0 and "1 passed" in tests[0]["tail"]
