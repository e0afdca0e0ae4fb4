"""The one place that calls ti.init: architecture, threads, offline cache.

Taichi can be initialised once per process (re-initialising destroys every field), so demlab
initialises lazily on the first simulation and refuses a conflicting request while engines live.
Precision is not a runtime setting here: every field carries its own dtype (f64 or f32).

Environment: DEMLAB_ARCH (cpu|gpu), DEMLAB_THREADS (CPU threads), DEMLAB_DEBUG=1 (bounds checks).

Architecture, by precedence: DEMLAB_ARCH when set (it overrides every scene's run.arch, so one
setting moves a whole course to the GPU or off it), else the scene's run.arch, else "cpu".
"gpu" is first probed in a child process (Taichi's own probing segfaults on some machines without
a GPU, taking the caller with it); the answer is cached per machine and Taichi build. Without a
usable GPU the run goes on the CPU with a warning, or stops with a SceneError when
DEMLAB_ARCH_STRICT=1.
"""
from __future__ import annotations

import hashlib
import json
import os
import platform
import subprocess
import sys
import warnings

import taichi as ti

from .errors import SceneError

_state = {"arch": None, "threads": None, "precision": None}
_probe_cache: dict = {}

# not ti.gpu: it also probes OpenGL, whose probe crashes the process (segfault) on a machine
# without a display or GPU; these are the backends with f64 kernels. Without any, Taichi falls
# back to the CPU (the probe then answers "x64")
GPU_BACKENDS = ("cuda", "vulkan", "metal", "amdgpu")
PROBE = ("import taichi as ti\n"
         f"ti.init(arch=[{', '.join('ti.' + b for b in GPU_BACKENDS)}], log_level=ti.ERROR, offline_cache=False)\n"
         "print('DEMLAB_PROBE_ARCH=' + str(ti.lang.impl.current_cfg().arch).split('.')[-1])\n")
CPU_BACKENDS = ("x64", "arm64")
PROBE_TIMEOUT_S = 120


def _cache_file() -> str:
    base = os.environ.get("DEMLAB_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "demlab")
    key = "|".join([".".join(map(str, ti.__version__)), sys.executable,
                    platform.node(), os.environ.get("CUDA_VISIBLE_DEVICES", "")])
    return os.path.join(base, f"gpu-probe-{hashlib.sha256(key.encode()).hexdigest()[:16]}.json")


def probe_gpu(use_cache: bool = True) -> tuple[bool, str]:
    """(usable, what): whether Taichi finds a GPU backend here, asked of a child process so that a
    crash in Taichi's probing cannot take this one with it. Cached in memory and on disk."""
    path = _cache_file()
    if use_cache and path in _probe_cache:
        return _probe_cache[path]
    if use_cache:
        try:
            with open(path) as f:
                d = json.load(f)
            _probe_cache[path] = (bool(d["usable"]), str(d["what"]))
            return _probe_cache[path]
        except (OSError, ValueError, KeyError, TypeError):
            pass
    try:
        p = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, timeout=PROBE_TIMEOUT_S)
        found = [line.split("=", 1)[1] for line in p.stdout.splitlines() if line.startswith("DEMLAB_PROBE_ARCH=")]
        if p.returncode < 0:
            result = (False, f"Taichi's GPU probe died with signal {-p.returncode}")
        elif p.returncode != 0 or not found:
            result = (False, f"Taichi's GPU probe failed (exit {p.returncode})")
        elif found[0] in CPU_BACKENDS:
            result = (False, f"Taichi found no GPU backend (it fell back to {found[0]})")
        else:
            result = (True, found[0])
    except subprocess.TimeoutExpired:
        result = (False, f"Taichi's GPU probe did not answer in {PROBE_TIMEOUT_S} s")
    _probe_cache[path] = result
    try:
        from .io import atomic_write_json
        atomic_write_json(path, {"usable": result[0], "what": result[1]})
    except OSError:
        pass                    # an unwritable cache only costs a probe next time
    return result


def resolve_arch(requested: str | None) -> str:
    """"cpu" or "gpu", by the precedence above; "gpu" only when the probe found one."""
    env = os.environ.get("DEMLAB_ARCH")
    arch = env or requested or "cpu"
    source = "DEMLAB_ARCH" if env else "run.arch"
    if arch not in ("cpu", "gpu"):
        raise SceneError(f"{source} = {arch!r} is unknown; fix: use \"cpu\" or \"gpu\"")
    if arch == "gpu":
        usable, what = probe_gpu()
        if not usable:
            if os.environ.get("DEMLAB_ARCH_STRICT") == "1":
                raise SceneError(f"{source} = \"gpu\" but this machine has no usable GPU ({what}); fix: arch = "
                                 f"\"cpu\", or unset DEMLAB_ARCH_STRICT to fall back to the CPU")
            warnings.warn(f"demlab: {source} = \"gpu\" but this machine has no usable GPU ({what}); running on the CPU",
                          RuntimeWarning, stacklevel=3)
            arch = "cpu"
    return arch


def init(arch: str | None = None, threads: int | None = None, precision: str | None = None) -> str:
    """Initialise Taichi once; later calls with the same (or no) request are free.

    precision sets the arithmetic of the kernels (Taichi's default_fp) at the first call: "f64"
    (default) or "f32" (DEMLAB_PRECISION). An f32 scene in an f64 process stores f32 but computes
    in f64; an f64 scene in an f32 process is refused (its accuracy would be lost silently).
    Returns the architecture in use ("cpu" or the GPU backend's name)."""
    arch = resolve_arch(arch)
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
    kw = dict(arch=[getattr(ti, b) for b in GPU_BACKENDS] if arch == "gpu" else ti.cpu,
              default_fp=ti.f64 if precision == "f64" else ti.f32, default_ip=ti.i32, offline_cache=True,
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
