"""pytest plugin (`-p gpu_pytest_plugin`, benchmarks/ on the path): every scene of the test session
runs on DEMLAB_TEST_ARCH (default "gpu"), whatever its run.arch says; the session stops at once
when that arch is a GPU that Taichi does not find (it would fall back to the CPU and prove nothing).
Used by bench_gpu.py to run the engine tests on another arch."""
import os

import pytest

CPU_BACKENDS = ("x64", "arm64")


def pytest_configure(config):
    from demlab import runtime
    arch = os.environ.get("DEMLAB_TEST_ARCH", "gpu")
    original = runtime.init

    def init_on_test_arch(arch_asked=None, threads=None, precision=None):
        # threads are a CPU setting: dropped on a GPU
        backend = original(arch, threads if arch == "cpu" else None, precision)
        if arch == "gpu" and backend in CPU_BACKENDS:
            pytest.exit(f"DEMLAB_TEST_ARCH=gpu but Taichi found no GPU (backend {backend}): nothing to test", 3)
        return backend

    runtime.init = init_on_test_arch
    config.addinivalue_line("markers", f"arch: scenes run on {arch}")


def pytest_report_header(config):
    return f"demlab scenes run on arch = {os.environ.get('DEMLAB_TEST_ARCH', 'gpu')} (gpu_pytest_plugin)"
