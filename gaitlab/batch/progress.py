"""The text progress bar of a batch run, on stderr, advanced by :func:`~gaitlab.batch.run_batch` per trial.

Plain text, so that it reads the same in a log file as on a terminal; its rate leaves out the
trials skipped as done by an earlier run, so the ETA is that of the work still to do.
"""

from __future__ import annotations

import sys
import time
from typing import Any


class Progress:
    """A plain-text progress bar on stderr: redrawn in place on a terminal, else every tenth."""

    def __init__(self, total: int, enabled: bool, stream: Any = None) -> None:
        self.total, self.enabled = total, enabled
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.counts = {"ok": 0, "failed": 0, "skipped": 0}
        self.t0, self.step = time.monotonic(), max(1, total // 10)

    def update(self, status: str) -> None:
        self.counts[status] += 1
        done = sum(self.counts.values())
        if self.enabled and (self.tty or done % self.step == 0 or done == self.total):
            self.stream.write(("\r" if self.tty else "") + self.line(done) + ("" if self.tty else "\n"))
            self.stream.flush()

    def line(self, done: int) -> str:
        filled = 24 * done // max(1, self.total)
        elapsed = time.monotonic() - self.t0
        rate = (done - self.counts["skipped"]) / elapsed if elapsed > 0 else 0.0
        eta = f"{(self.total - done) / rate:.0f} s" if rate > 0 else "-"
        counts = "  ".join(f"{k} {v}" for k, v in self.counts.items())
        return f"gaitlab batch [{'#' * filled}{'.' * (24 - filled)}] {done}/{self.total}  {counts}  {rate:.2f} trials/s  ETA {eta}"

    def close(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()
