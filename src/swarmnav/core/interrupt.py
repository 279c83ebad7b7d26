"""Ctrl-C during many runs: noted at once, acted on where stopping is safe.

Python raises KeyboardInterrupt wherever the main thread happens to be when Ctrl-C comes. Most
places are harmless, but not all: one that lands in a C extension's module initialisation
(matplotlib's ``ft2font``, imported when a sweep draws its figures) leaves the extension half
made, and the process aborts or segfaults when it exits; one that lands in a finalizer (numba's
type cache has one) is swallowed, and the batch would run on. So while a batch runs
(:class:`CtrlC`), the first press is only noted; a KeyboardInterrupt is raised at once inside a
:func:`stoppable` region (a simulation's step loop, the executor waiting for a job) and on
entering one, and anywhere at the second press (the user insists). The batch's own loop checks
:attr:`CtrlC.pressed` after each run, so a press that lands between runs stops it there.

Outside a :class:`CtrlC`, nothing changes: Python's own handler raises wherever it lands.
Signals reach only the main thread's handler, so both contexts do nothing on another thread.
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

_active: CtrlC | None = None  # the CtrlC installed on the main thread, if any
_stoppable_depth = 0  # how deep the main thread is in stoppable() regions


def _on_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


class CtrlC:
    """While active, notes Ctrl-C (:attr:`pressed`) and raises KeyboardInterrupt only where it is
    safe (see the module's docstring). A KeyboardInterrupt that still lands in a finalizer after
    the press is not printed ("Exception ignored in ..."): it says nothing the user needs; every
    other unraisable exception is reported as before. One entered inside another shares its
    presses."""

    def __init__(self) -> None:
        self._presses = 0
        self._outer: CtrlC | None = None
        self._installed = False
        self._handler_before = None
        self._hook_before = None

    @property
    def pressed(self) -> bool:
        """Whether Ctrl-C was pressed while this (or the one it is inside) was active."""
        return (self._outer or self)._presses > 0

    def _handler(self, signum, frame) -> None:
        self._presses += 1
        if _stoppable_depth > 0 or self._presses > 1:
            signal.default_int_handler(signum, frame)

    def _unraisable(self, unraisable) -> None:
        if self.pressed and isinstance(unraisable.exc_value, KeyboardInterrupt):
            return
        self._hook_before(unraisable)

    def __enter__(self) -> CtrlC:
        global _active
        if not _on_main_thread():
            return self
        if _active is not None:
            self._outer = _active
            return self
        self._handler_before = signal.signal(signal.SIGINT, self._handler)
        self._hook_before = sys.unraisablehook
        sys.unraisablehook = self._unraisable
        self._installed = True
        _active = self
        return self

    def __exit__(self, *exc) -> None:
        global _active
        if self._installed:
            signal.signal(signal.SIGINT, self._handler_before)
            sys.unraisablehook = self._hook_before
            self._installed = False
            _active = None


@contextmanager
def stoppable() -> Iterator[None]:
    """A region where a KeyboardInterrupt may land anywhere (pure Python and numpy, no imports):
    inside a :class:`CtrlC`, a press noted before it raises on entry, and a press within raises
    at once."""
    global _stoppable_depth
    if not _on_main_thread():
        yield
        return
    if _active is not None and _active.pressed:
        raise KeyboardInterrupt
    _stoppable_depth += 1
    try:
        yield
    finally:
        _stoppable_depth -= 1


def hold_ctrl_c() -> CtrlC:
    """Handle Ctrl-C as a :class:`CtrlC` does for the rest of this process, with no press noted
    yet: the initializer of a pool's worker processes, which Ctrl-C reaches too (the terminal
    signals its whole process group). A press then stops the worker's run where that is safe
    and every later one as it starts, and never kills the worker between jobs."""
    global _active, _stoppable_depth
    _stoppable_depth = 0
    if _active is not None and _on_main_thread():  # a forked worker inherits its parent's
        _active._presses = 0
        return _active
    return CtrlC().__enter__()


__all__ = ["CtrlC", "hold_ctrl_c", "stoppable"]
