"""A plain progress bar on stderr: redrawn in place on a terminal, a line every 10 % otherwise."""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


class Progress:
    """Count finished items of `total` and show it; `close()` ends the line."""

    def __init__(self, total: int, label: str, stream=None) -> None:
        self.total, self.label, self.done = total, label, 0
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.started = time.perf_counter()
        self._last_decile = -1

    def advance(self, n: int = 1) -> None:
        self.done += n
        elapsed = time.perf_counter() - self.started
        width = 30
        filled = round(width * self.done / self.total) if self.total else width
        text = f"{self.label} [{'#' * filled}{'-' * (width - filled)}] {self.done}/{self.total} {elapsed:.1f} s"
        if self.tty:
            self.stream.write("\r" + text)
            self.stream.flush()
        else:
            decile = (10 * self.done) // max(self.total, 1)
            if decile != self._last_decile:
                self._last_decile = decile
                self.stream.write(text + "\n")
                self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
