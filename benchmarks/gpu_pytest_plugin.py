"""pytest plugin (`-p gpu_pytest_plugin`, benchmarks/ on the path): every scene of the test session
runs on DEMLAB_TEST_ARCH (default "gpu") through demlab's own switch (DEMLAB_ARCH overrides every
scene's run.arch); the session stops at once when that is a GPU Taichi does not find (the run would
fall back to the CPU and prove nothing). Used by bench_gpu.py to run the engine tests on a GPU."""
import os

import pytest


def pytest_configure(config):
    from demlab import runtime
    arch = os.environ.get("DEMLAB_TEST_ARCH", "gpu")
    os.environ["DEMLAB_ARCH"] = arch
    if arch == "gpu":
        os.environ["DEMLAB_ARCH_STRICT"] = "1"       # no silent fall-back to the CPU
        usable, what = runtime.probe_gpu()
        if not usable:
            pytest.exit(f"DEMLAB_TEST_ARCH=gpu but there is no usable GPU here ({what}): nothing to test", 3)


def pytest_report_header(config):
    return f"demlab scenes run on arch = {os.environ.get('DEMLAB_TEST_ARCH', 'gpu')} (gpu_pytest_plugin)"
