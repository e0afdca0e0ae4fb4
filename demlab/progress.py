"""A tiny progress bar for long runs and long renders (no dependencies).

    with Progress(n_frames, "gif") as bar:
        for frame in frames:
            ...
            bar.update()

It writes to stderr, redraws at most about 5 times a second (a run of a million steps must
not spend its time printing), and stays silent when the job is small or when the environment
variable DEMLAB_PROGRESS is "0" (graders, tests, batch jobs). In a Jupyter kernel it is one
output that updates in place (a display handle), so a saved notebook holds the last state of
the bar, not a line per redraw.

`StopOnInterrupt` defers Ctrl-C (SIGINT, also a Jupyter kernel interrupt) to the next chunk
boundary of a run, where the state is whole; `Simulation.run` then raises `RunInterrupted`.
"""
from __future__ import annotations

import os
import signal
import sys
import threading
import time
from typing import Callable, TextIO

#: Jobs with fewer steps than this finish before a bar would be worth reading.
MIN_TOTAL = 50


def progress_enabled() -> bool:
    """False when the user turned progress bars off with DEMLAB_PROGRESS=0."""
    return os.environ.get("DEMLAB_PROGRESS", "1").strip() != "0"


class Progress:
    """A progress bar over `total` steps, advanced with update(k).

    enabled: None (default) shows the bar when total >= min_total; False never shows it;
    True shows it whatever the total. DEMLAB_PROGRESS=0 silences it in every case.
    interval: least seconds between two redraws. On a terminal the bar is redrawn in place
    ("\\r"); elsewhere (a CI log, a notebook's captured stderr) it prints whole lines, ten
    times less often, so a log does not fill with bars.
    """

    def __init__(self, total: int, label: str = "", *, enabled: bool | None = None,
                 min_total: int = MIN_TOTAL, interval: float = 0.2, stream: TextIO | None = None,
                 clock: Callable[[], float] = time.monotonic):
        self.total = max(int(total), 0)
        self.label = label
        self.n = 0
        self._stream = stream if stream is not None else sys.stderr
        self._clock = clock
        self._tty = bool(getattr(self._stream, "isatty", lambda: False)())
        # a notebook gets one updating output, unless the caller chose a stream
        self._handle = None
        self._notebook = stream is None and in_notebook()
        self._interval = interval if (self._tty or self._notebook) else 10.0 * interval
        wanted = self.total >= min_total if enabled is None else bool(enabled)
        self.active = wanted and self.total > 0 and progress_enabled()
        self._start = clock()
        self._last = float("-inf")
        self._closed = False

    def update(self, k: int = 1) -> None:
        """Advance by k steps; redraw if the last redraw is older than the interval."""
        self.n = min(self.n + int(k), self.total)
        if not self.active:
            return
        now = self._clock()
        if now - self._last >= self._interval:
            self._last = now
            self._draw(now)

    def close(self) -> None:
        """Draw the final state and end the line (called by the context manager)."""
        if self._closed:
            return
        self._closed = True
        if self.active:
            self._draw(self._clock(), final=True)

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _draw(self, now: float, final: bool = False) -> None:
        line = format_bar(self.label, self.n, self.total, now - self._start)
        if self._notebook:
            self._draw_notebook(line)
        elif self._tty:
            self._stream.write("\r" + line + ("\n" if final else ""))
        else:
            self._stream.write(line + "\n")
        self._stream.flush()


    def _draw_notebook(self, line: str) -> None:
        from IPython.display import display
        frac = self.n / self.total if self.total else 1.0
        html = (f'<div style="font-family:monospace"><progress value="{frac:.4f}" max="1" style="width:16em">'
                f'</progress> {_escape(line)}</div>')
        bundle = {"text/plain": line, "text/html": html}
        if self._handle is None:
            self._handle = display(bundle, raw=True, display_id=True)
        else:
            self._handle.update(bundle, raw=True)


def in_notebook() -> bool:
    """True inside a Jupyter kernel (an IPython shell with a kernel), where output is a cell's."""
    ipython = sys.modules.get("IPython")
    if ipython is None:
        return False
    try:
        shell = ipython.get_ipython()
    except Exception:
        return False
    return shell is not None and getattr(shell, "kernel", None) is not None


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


class RunInterrupted(KeyboardInterrupt):
    """A run stopped by Ctrl-C (or a kernel interrupt) at a chunk boundary: the simulation's state
    is that of step `steps_done`, whole and readable (state(), contacts(), save_checkpoint()), and
    run() may be called again to go on. A KeyboardInterrupt, so a script still stops."""

    def __init__(self, steps_done: int, t: float):
        self.steps_done, self.t = steps_done, t
        super().__init__(f"run interrupted at step {steps_done} (t = {t:.6g}); the state of that step is "
                         f"readable (state(), contacts(), save_checkpoint()) and run() goes on from it")


class StopOnInterrupt:
    """Within `with StopOnInterrupt() as stop:`, a first Ctrl-C (SIGINT) only sets stop.requested
    (the caller stops at its next safe point); a second one raises KeyboardInterrupt at once.
    Outside the main thread (where Python cannot handle signals) it does nothing."""

    def __init__(self):
        self.requested = False
        self._previous = None
        self._installed = False

    def __enter__(self) -> "StopOnInterrupt":
        if threading.current_thread() is threading.main_thread():
            previous = signal.getsignal(signal.SIGINT)
            if previous is not None:     # None: set outside Python, and could not be put back
                self._previous = previous
                signal.signal(signal.SIGINT, self._handle)
                self._installed = True
        return self

    def _handle(self, signum, frame) -> None:
        if self.requested:               # pressed twice: the user will not wait for the chunk
            raise KeyboardInterrupt
        self.requested = True

    def __exit__(self, *exc) -> None:
        if self._installed:
            signal.signal(signal.SIGINT, self._previous)
            self._installed = False


def format_bar(label: str, n: int, total: int, elapsed: float, width: int = 24) -> str:
    """One line: label, bar, percent, n/total, elapsed seconds and the estimated time left."""
    frac = n / total if total else 1.0
    filled = int(round(width * frac))
    eta = elapsed * (1.0 - frac) / frac if frac > 0 else float("nan")
    eta_text = f"{eta:.0f} s left" if frac < 1.0 and eta == eta else "done"
    head = f"{label} " if label else ""
    return f"{head}[{'#' * filled}{'-' * (width - filled)}] {100 * frac:3.0f}% {n}/{total} {elapsed:.1f} s, {eta_text}"
