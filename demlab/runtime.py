"""The one place that calls ti.init: architecture, threads, offline cache.

Taichi can be initialised once per process (re-initialising destroys every field), so demlab
initialises lazily on the first simulation and refuses a conflicting request while engines live.
Precision is not a runtime setting here: every field carries its own dtype (f64 or f32).

Environment: DEMLAB_ARCH (cpu|gpu), DEMLAB_THREADS (CPU threads), DEMLAB_DEBUG=1 (bounds checks).
"""
from __future__ import annotations

import os

import taichi as ti

from .errors import SceneError

_state = {"arch": None, "threads": None, "precision": None}


def _arch(name: str):
    if name == "cpu":
        return ti.cpu
    if name == "gpu":
        # Taichi's ti.gpu also probes OpenGL, whose probe crashes the process (segfault) on a
        # machine without a display or GPU; these are the backends with f64 kernels. Without any,
        # Taichi falls back to the CPU (runtime.backend() then says "x64")
        return [ti.cuda, ti.vulkan, ti.metal, ti.amdgpu]
    raise SceneError(f"run.arch = {name!r} is unknown; fix: use \"cpu\" or \"gpu\"")


def init(arch: str | None = None, threads: int | None = None, precision: str | None = None) -> str:
    """Initialise Taichi once; later calls with the same (or no) request are free.

    precision sets the arithmetic of the kernels (Taichi's default_fp) at the first call: "f64"
    (default) or "f32" (DEMLAB_PRECISION). An f32 scene in an f64 process stores f32 but computes
    in f64; an f64 scene in an f32 process is refused (its accuracy would be lost silently).
    Returns the architecture in use ("cpu" or the GPU backend's name)."""
    arch = arch or os.environ.get("DEMLAB_ARCH", "cpu")
    if _state["arch"] is not None and precision == "f64" and _state["precision"] == "f32":
        raise SceneError("run.precision = \"f64\" but this process computes in f32 (its first scene was f32); "
                         "fix: run f64 scenes in another process")
    if threads is None and os.environ.get("DEMLAB_THREADS"):
        threads = int(os.environ["DEMLAB_THREADS"])
    if _state["arch"] is not None:
        if arch != _state["arch"] or (threads is not None and threads != _state["threads"]):
            raise SceneError(
                f"run.arch = {arch!r} (threads={threads}) but this process already runs Taichi on "
                f"{_state['arch']!r} (threads={_state['threads']}); Taichi cannot switch inside a process. "
                f"fix: start a new Python process, or call demlab.runtime.reset() when no simulation is alive")
        return _state["backend"]
    precision = precision or os.environ.get("DEMLAB_PRECISION", "f64")
    if precision not in ("f64", "f32"):
        raise SceneError(f"run.precision = {precision!r}; fix: \"f64\" or \"f32\"")
    kw = dict(arch=_arch(arch), default_fp=ti.f64 if precision == "f64" else ti.f32, default_ip=ti.i32, offline_cache=True,
              log_level=ti.WARN, debug=os.environ.get("DEMLAB_DEBUG") == "1")
    if threads is not None:
        kw["cpu_max_num_threads"] = int(threads)
    ti.init(**kw)
    backend = str(ti.lang.impl.current_cfg().arch).split(".")[-1]
    _state.update(arch=arch, threads=threads, backend=backend, precision=precision)
    return backend


def is_initialised() -> bool:
    return _state["arch"] is not None


def threads() -> int:
    """CPU threads Taichi uses (its default is the number of cores)."""
    return _state["threads"] or os.cpu_count() or 1


def backend() -> str | None:
    return _state.get("backend")


def reset() -> None:
    """Forget the Taichi runtime (every field dies): only when no simulation is alive."""
    from . import engine
    engine.clear_pool()
    if _state["arch"] is not None:
        ti.reset()
    _state.update(arch=None, threads=None, backend=None, precision=None)
