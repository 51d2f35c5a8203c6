"""Progress of long work: a tqdm bar on a terminal, plain lines elsewhere.

tqdm redraws its bar with carriage returns, so in a log file, a CI console or a pipe one bar
becomes hundreds of updates run together on one line. Where the output is not a terminal,
:func:`progress_bar` writes a line at the start, about every tenth of the work (at most every
``LINE_EVERY_S`` when the total is unknown), and at the end instead. tqdm has no such mode; this wrapper is the only
hand-written part, and on a terminal it is tqdm itself.
"""
from __future__ import annotations

import sys
import time
from typing import IO, Any, Iterable, Iterator

from tqdm import tqdm

LINE_EVERY_S = 5.0  # at most one line this often, whatever the steps


def progress_bar(iterable: Iterable | None = None, *, desc: str, unit: str = "it", total: float | None = None,
             disable: bool = False, file: IO[str] | None = None, **tqdm_options: Any):
    """tqdm(...) on a terminal; a :class:`LineProgress` with the same use (iterate it, or
    ``update(n)`` it in a ``with`` block) when ``file`` (stderr by default) is not one."""
    file = file if file is not None else sys.stderr
    if disable or (hasattr(file, "isatty") and file.isatty()):
        return tqdm(iterable, desc=desc, unit=unit, total=total, disable=disable, file=file, **tqdm_options)
    return LineProgress(iterable, desc=desc, unit=unit, total=total, file=file)


class LineProgress:
    """Progress as whole lines: ``desc: 25/252 animation (10 %)``."""

    def __init__(self, iterable: Iterable | None, *, desc: str, unit: str, total: float | None, file: IO[str]):
        self.iterable, self.desc, self.unit, self.file = iterable, desc, unit, file
        if total is None and iterable is not None and hasattr(iterable, "__len__"):
            total = len(iterable)
        self.total, self.n = total, 0
        self._started = self._last_line = time.monotonic()
        self._next_tenth = 1
        self._closed = False
        self.postfix = ""
        self._line("started")

    def _line(self, state: str | None = None) -> None:
        if state is None:
            done = f"{self._amount(self.n)}/{self._amount(self.total)} {self.unit}" if self.total else f"{self._amount(self.n)} {self.unit}"
            if self.total:
                done += f" ({100 * self.n / self.total:.0f} %)"
            state = done
        print(f"{self.desc}: {state}" + (f" ({self.postfix})" if self.postfix and not self._closed else ""),
              file=self.file, flush=True)
        self._last_line = time.monotonic()

    def _amount(self, value: float) -> str:
        if self.unit == "B":  # bytes, as tqdm's unit_scale shows them
            for prefix in ("", "k", "M", "G"):
                if value < 1000 or prefix == "G":
                    return f"{value:.0f}" if not prefix else f"{value:.1f}{prefix}"
                value /= 1000
        return f"{value:g}"

    def update(self, n: float = 1) -> None:
        """Count ``n`` more; a line at each new tenth of a known total (so at most nine between
        the first and the last), or every ``LINE_EVERY_S`` when the total is unknown."""
        self.n += n
        if self.total:
            tenth = int(10 * self.n / self.total)
            if self._next_tenth <= tenth < 10:
                self._next_tenth = tenth + 1
                self._line()
        elif time.monotonic() - self._last_line >= LINE_EVERY_S:
            self._line()

    def set_postfix_str(self, text: str) -> None:
        """What is being done now, shown with the next line (tqdm's postfix)."""
        self.postfix = text

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._line(f"{self._amount(self.n)} {self.unit} in {time.monotonic() - self._started:.1f} s")

    def __iter__(self) -> Iterator:
        try:
            for item in self.iterable:
                yield item
                self.update(1)
        finally:
            self.close()

    def __enter__(self) -> "LineProgress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def write(self, text: str) -> None:  # tqdm.write's place: a line of its own
        print(text, file=self.file, flush=True)
