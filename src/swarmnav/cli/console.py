"""What the command line prints besides its results: errors, the stages of a long command, and
progress.

Progress goes to stderr. On a terminal it is a live bar (done/total, rate, time left); anywhere
else (a CI log, ``nohup``, a notebook) it is a plain line every :data:`PLAIN_EVERY_S` seconds, so
that a long run is never silent. A finished bar reads finished, also when a run ends before its
bound (a swarm that arrives early).
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, TaskProgressColumn, TextColumn, TimeRemainingColumn
from rich.progress import Progress as RichProgress

# Piped or redirected output is not cut to 80 columns: a table is read in a file or a log, whole
# (COLUMNS, where set, still rules).
_PIPED_WIDTH = 200


def _console(stderr: bool) -> Console:
    cut = Console(stderr=stderr).is_terminal or os.environ.get("COLUMNS")
    return Console(stderr=stderr, width=None if cut else _PIPED_WIDTH)


out = _console(False)
err = _console(True)

# seconds between two plain progress lines where stderr is not a terminal
PLAIN_EVERY_S = 5.0


def print_errors(lines: Iterable[str]) -> None:
    """``error: ...``, one line each, on stderr."""
    for line in lines:
        err.print(f"[red]error:[/red] {line}", highlight=False, soft_wrap=True)


def stage(message: str) -> None:
    """One line on stderr saying what a long command is doing now."""
    err.print(f"[dim]{message}[/dim]", highlight=False, soft_wrap=True)


def _duration(seconds: float) -> str:
    if seconds < 60:
        return f"{seconds:.0f} s"
    minutes, seconds = divmod(int(seconds + 0.5), 60)
    return f"{minutes} min {seconds:02d} s" if minutes < 60 else f"{minutes // 60} h {minutes % 60:02d} min"


class Progress:
    """Progress of one task of ``total`` ``unit`` (steps, runs, worlds), shown on stderr.

    Call :meth:`update` with what is done (and a new total, if it changes); :meth:`finish` when
    the task ends, however it ends. Nothing is shown for a task that ends within ``delay``
    seconds.

    Args:
        label: what is being done (``paper · coaware``).
        total: how many units there are at most.
        unit: their name, plural.
        delay: seconds before anything is shown.
        every: seconds between plain lines where stderr is not a terminal.
    """

    def __init__(self, label: str, total: int, unit: str, delay: float = 1.0, every: float = PLAIN_EVERY_S) -> None:
        self.label = label
        self.total = max(1, int(total))
        self.unit = unit
        self.delay = delay
        self.every = every
        self.start = time.perf_counter()
        self.done = 0
        self._bar: RichProgress | None = None
        self._task = None
        self._last_line = self.start
        self._shown = False
        self._first: tuple[float, int] | None = None  # (when, how many) the first units were done

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self.finish(interrupted=exc_type is not None and issubclass(exc_type, KeyboardInterrupt))

    def _rate(self) -> float:
        # measured from the first unit done on: the time before it is spent compiling or starting
        # workers, and counting it made a first ETA of a day for a command of minutes
        if self._first is None or self.done <= self._first[1]:
            return 0.0
        elapsed = time.perf_counter() - self._first[0]
        return (self.done - self._first[1]) / elapsed if elapsed > 0 else 0.0

    def _line(self) -> str:
        rate = self._rate()
        left = (self.total - self.done) / rate if rate > 0 else float("inf")
        eta = f", about {_duration(left)} left" if left != float("inf") else ""
        share = 100.0 * self.done / self.total
        speed = f", {rate:,.0f} {self.unit}/s" if rate > 0 else ""
        return f"{self.label}: {self.done:,}/{self.total:,} {self.unit} ({share:.0f} %){speed}{eta}"

    def update(self, done: int, total: int | None = None) -> None:
        self.done = int(done)
        if self._first is None and self.done > 0:
            self._first = (time.perf_counter(), self.done)
        if total is not None:
            self.total = max(1, int(total))
        now = time.perf_counter()
        if now - self.start < self.delay:
            return
        if err.is_terminal:
            if self._bar is None:
                self._bar = RichProgress(
                    TextColumn("{task.description}"),
                    BarColumn(),
                    MofNCompleteColumn(),
                    TextColumn(self.unit),
                    TaskProgressColumn(),
                    TextColumn("{task.fields[rate]}"),
                    TimeRemainingColumn(),
                    console=err,
                    transient=False,
                )
                self._bar.start()
                self._task = self._bar.add_task(self.label, total=self.total, rate="")
            self._bar.update(self._task, completed=self.done, total=self.total, rate=f"{self._rate():,.0f}/s")
            self._shown = True
        elif now - self._last_line >= self.every:
            err.print(self._line(), highlight=False, soft_wrap=True)
            self._last_line = now
            self._shown = True

    def finish(self, note: str = "", interrupted: bool = False) -> None:
        """End the display: the bar filled and marked finished, or a last plain line; an interrupted
        task's bar stays where it stopped and says so."""
        elapsed = time.perf_counter() - self.start
        ended = "interrupted after" if interrupted else "finished,"
        summary = f"{self.label}: {ended} {self.done:,} {self.unit} in {_duration(elapsed)}" + (
            f" ({note})" if note else ""
        )
        if self._bar is not None:
            if interrupted:
                self._bar.update(self._task, description=f"{self.label} interrupted")
            else:
                self._bar.update(self._task, completed=self.total, total=self.total, description=f"{self.label} ✓")
            self._bar.stop()
            self._bar = None
            if note:
                err.print(f"[dim]{note}[/dim]", highlight=False)
        elif self._shown:
            err.print(summary, highlight=False, soft_wrap=True)
        self._shown = False
