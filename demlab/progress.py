"""A tiny progress bar for long runs and long renders (no dependencies).

    with Progress(n_frames, "gif") as bar:
        for frame in frames:
            ...
            bar.update()

It writes to stderr, redraws at most about 5 times a second (a run of a million steps must
not spend its time printing), and stays silent when the job is small or when the environment
variable DEMLAB_PROGRESS is "0" (graders, tests, batch jobs).
"""
from __future__ import annotations

import os
import sys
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
        self._interval = interval if self._tty else 10.0 * interval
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
        if self._tty:
            self._stream.write("\r" + line + ("\n" if final else ""))
        else:
            self._stream.write(line + "\n")
        self._stream.flush()


def format_bar(label: str, n: int, total: int, elapsed: float, width: int = 24) -> str:
    """One line: label, bar, percent, n/total, elapsed seconds and the estimated time left."""
    frac = n / total if total else 1.0
    filled = int(round(width * frac))
    eta = elapsed * (1.0 - frac) / frac if frac > 0 else float("nan")
    eta_text = f"{eta:.0f} s left" if frac < 1.0 and eta == eta else "done"
    head = f"{label} " if label else ""
    return f"{head}[{'#' * filled}{'-' * (width - filled)}] {100 * frac:3.0f}% {n}/{total} {elapsed:.1f} s, {eta_text}"
