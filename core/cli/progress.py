"""A plain text progress bar for long commands (no dependencies, writes to stderr)."""

from __future__ import annotations

import sys
import time


class ProgressBar:
    """``bar = ProgressBar(n, "carving"); bar(k)`` after each item; ``bar.close()`` at the end.

    Also usable as a ``progress(done, total)`` callback.

    Redraws at most ten times a second; on a non-terminal stream it prints a
    line every 10 %, so logs stay short.
    """

    def __init__(self, total: int, label: str = "", stream=None, unit: str = "frames"):
        self.total, self.label, self.unit = max(int(total), 0), label, unit
        self.stream = sys.stderr if stream is None else stream
        self.start = time.perf_counter()
        self._last = 0.0
        self._last_decile = -1
        self._tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def rate(self, done: int) -> float:
        dt = time.perf_counter() - self.start
        return done / dt if dt > 0 else 0.0

    def __call__(self, done: int, total: int | None = None, extra: str = "") -> None:
        """Report ``done`` items (of ``total``, which may change), with an ``extra`` note."""
        if total is not None:
            self.total = int(total)
        now = time.perf_counter()
        frac = done / self.total if self.total else 1.0
        text = (
            f"{self.label} {done}/{self.total} {self.unit} ({100 * frac:5.1f} %, "
            f"{self.rate(done):.1f} {self.unit}/s){' ' + extra if extra else ''}"
        )
        if self._tty:
            if now - self._last < 0.1 and done < self.total:
                return
            width = 24
            filled = int(width * frac)
            self.stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {text}\033[K")
        else:
            decile = int(10 * frac)
            if decile == self._last_decile and done < self.total:
                return
            self._last_decile = decile
            self.stream.write(text + "\n")
        self._last = now
        self.stream.flush()

    def close(self) -> None:
        if self._tty:
            self.stream.write("\n")
            self.stream.flush()
