"""A plain stderr progress bar (no dependency): one line per technique, redrawn as passes run."""

from __future__ import annotations

import sys
import time


class Progress:
    """Progress of one job of ``total`` jobs; ``step(text)`` is what a technique's ``progress`` gets.

    On a terminal the line is redrawn in place; otherwise each step prints one line.
    """

    WIDTH = 24

    def __init__(self, total: int, stream=None):
        self.total = max(1, total)
        self.index = 0
        self.label = ""
        self.steps = 0
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()

    def start(self, label: str) -> None:
        self.index += 1
        self.label = label
        self.steps = 0
        self._draw("starting")

    def step(self, text: str) -> None:
        self.steps += 1
        self._draw(text)

    def done(self, text: str = "done") -> None:
        self._draw(text, final=True)

    def _draw(self, text: str, final: bool = False) -> None:
        filled = int(self.WIDTH * (self.index - (0 if final else 1)) / self.total)
        bar = "#" * filled + "-" * (self.WIDTH - filled)
        line = (f"[{bar}] {self.index}/{self.total} {self.label}: step {self.steps} {text}"
                f" ({time.perf_counter() - self.t0:.1f} s)")
        if self.tty:
            self.stream.write("\r\x1b[K" + line + ("\n" if final else ""))
        else:
            self.stream.write(line + "\n")
        self.stream.flush()
