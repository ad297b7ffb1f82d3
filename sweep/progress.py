"""Progress of a long sweep on rank 0: one updating line on a terminal, plain lines in a
log (a line at every 10 % or every 30 s, whichever comes first)."""
from __future__ import annotations

import sys
import time
from typing import TextIO


def _clock(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    h, rem = divmod(seconds, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    def __init__(self, total: int, stream: TextIO = sys.stderr, label: str = "cases",
                 start: int = 0) -> None:
        """``start``: cases done before (a resume), not counted in the rate."""
        self.total = total
        self.start = start
        self.stream = stream
        self.label = label
        self.tty = hasattr(stream, "isatty") and stream.isatty()
        self.t0 = time.monotonic()
        self.last_print = 0.0
        self.last_decile = -1
        self.done = 0

    def _line(self, done: int) -> str:
        elapsed = time.monotonic() - self.t0
        rate = (done - self.start) / elapsed if elapsed > 0 else 0.0
        left = (self.total - done) / rate if rate > 0 else float("nan")
        pct = 100.0 * done / self.total if self.total else 100.0
        eta = _clock(left) if left == left else "?"
        return (f"{done}/{self.total} {self.label} ({pct:5.1f} %), {rate:7.1f} {self.label}/s, "
                f"elapsed {_clock(elapsed)}, left {eta}")

    def update(self, done: int) -> None:
        self.done = done
        now = time.monotonic()
        if self.tty:
            if now - self.last_print >= 0.2:
                width = 24
                fill = int(width * done / self.total) if self.total else width
                self.stream.write(f"\r[{'#' * fill}{'.' * (width - fill)}] {self._line(done)}")
                self.stream.flush()
                self.last_print = now
            return
        decile = int(10 * done / self.total) if self.total else 10
        if decile > self.last_decile or now - self.last_print >= 30.0:
            self.stream.write(self._line(done) + "\n")
            self.stream.flush()
            self.last_decile = decile
            self.last_print = now

    def finish(self) -> None:
        if self.tty:
            self.stream.write(f"\r{self._line(self.done)}\n")
        elif self.last_decile < 10:
            self.stream.write(self._line(self.done) + "\n")
        self.stream.flush()
