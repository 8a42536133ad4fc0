"""A dependency-free progress bar for long batches: runs done / total, runs/s, ETA."""

from __future__ import annotations

import sys
import time


def _clock(seconds: float) -> str:
    if seconds != seconds or seconds == float("inf"):
        return "--:--"
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"


class Progress:
    """Progress of ``total`` runs (or other ``unit`` s: the summary parts a resume indexes)
    on ``stream`` (stderr).

    ``mode``: ``"auto"`` redraws one line on a terminal and prints a line every
    ``interval`` seconds otherwise (logs, CI); ``"bar"`` always redraws; ``"off"`` is silent.
    :attr:`note` (say, the rows read so far) is shown after the counts.
    """

    def __init__(
        self,
        total: int,
        mode: str = "auto",
        stream=None,
        interval: float = 10.0,
        unit: str = "runs",
    ):
        if mode not in ("auto", "bar", "off"):
            raise ValueError(f"progress = {mode!r} is not allowed: 'auto', 'bar' or 'off'")
        self.total = total
        self.unit = unit
        self.note = ""
        self.stream = stream or sys.stderr
        tty = getattr(self.stream, "isatty", lambda: False)()
        self.redraw = mode == "bar" or (mode == "auto" and tty)
        self.enabled = mode != "off" and total > 0
        self.interval = 0.2 if self.redraw else interval
        self.done = 0
        #: Jobs counted done without running (already written, refused): not in the rate.
        self.skipped = 0
        self.start = time.perf_counter()
        self._last = -float("inf")

    def skip(self, n: int) -> None:
        """``n`` jobs done without a run (resume, refused): they advance the bar, not the rate."""
        self.skipped += n
        self.update(n)

    def text(self) -> str:
        elapsed = time.perf_counter() - self.start
        rate = (self.done - self.skipped) / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else float("nan")
        width = 24
        filled = int(width * self.done / self.total) if self.total else width
        bar = "#" * filled + "-" * (width - filled)
        note = f"  {self.note}" if self.note else ""
        return (
            f"[{bar}] {self.done}/{self.total} {self.unit}{note}  {rate:.1f} {self.unit}/s  "
            f"elapsed {_clock(elapsed)}  ETA {_clock(eta)}"
        )

    def update(self, n: int = 1) -> None:
        self.done += n
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._last >= self.interval or self.done >= self.total:
            self._last = now
            end = "" if self.redraw else "\n"
            prefix = "\r" if self.redraw else ""
            self.stream.write(prefix + self.text() + end)
            self.stream.flush()

    def close(self) -> None:
        if self.enabled and self.redraw:
            self.stream.write("\n")
            self.stream.flush()
