"""Ctrl-C inside a batch (swarmnav.core.interrupt): noted at once, raised only where stopping is safe."""

import os
import signal
import sys
import threading
import time

import pytest

from swarmnav.core.interrupt import CtrlC, hold_ctrl_c, stoppable


def press() -> None:
    """Ctrl-C, as the terminal sends it; the handler runs before this returns to the caller's
    next statement (the main thread's next bytecode)."""
    os.kill(os.getpid(), signal.SIGINT)
    time.sleep(0.05)


def test_a_press_outside_a_stoppable_region_is_only_noted():
    with CtrlC() as ctrl_c:
        press()  # raises nothing
        assert ctrl_c.pressed


def test_a_noted_press_stops_the_next_stoppable_region_as_it_starts():
    entered = []
    with CtrlC():
        press()
        with pytest.raises(KeyboardInterrupt):
            with stoppable():
                entered.append(True)
    assert not entered


def test_a_press_inside_a_stoppable_region_raises_there():
    with CtrlC() as ctrl_c:
        with pytest.raises(KeyboardInterrupt):
            with stoppable():
                press()
                pytest.fail("the press did not stop the region")
        assert ctrl_c.pressed


def test_a_second_press_raises_anywhere():
    with CtrlC():
        press()
        with pytest.raises(KeyboardInterrupt):
            press()


def test_outside_a_ctrl_c_python_raises_as_ever_and_the_handler_comes_back():
    # Python's own handler, whatever this process inherited: a shell without job control starts
    # a background job with SIGINT ignored, and Python then installs no handler of its own
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with CtrlC():
            assert signal.getsignal(signal.SIGINT) is not signal.default_int_handler
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
        with pytest.raises(KeyboardInterrupt):
            press()
        with stoppable():  # no CtrlC: the region changes nothing
            pass
    finally:
        signal.signal(signal.SIGINT, inherited)


def test_a_ctrl_c_hands_back_an_ignored_sigint_as_it_found_it():
    inherited = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with CtrlC() as ctrl_c:
            press()
            assert ctrl_c.pressed
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
        press()  # ignored, as before the CtrlC
    finally:
        signal.signal(signal.SIGINT, inherited)


def test_a_ctrl_c_inside_another_shares_its_presses():
    with CtrlC() as outer:
        with CtrlC() as inner:
            press()
            assert inner.pressed
        assert outer.pressed


def test_on_another_thread_both_do_nothing():
    seen = []

    def worker():
        with CtrlC() as ctrl_c, stoppable():
            seen.append(ctrl_c.pressed)

    before = signal.getsignal(signal.SIGINT)
    thread = threading.Thread(target=worker)
    thread.start()
    thread.join()
    assert seen == [False] and signal.getsignal(signal.SIGINT) is before


def test_a_keyboard_interrupt_in_a_finalizer_after_the_press_is_not_printed():
    # Python swallows an exception raised in a finalizer and prints it with its traceback: a
    # Ctrl-C landing in numba's type cache finalizer did, at the end of a sweep it stopped
    class Finalizer:
        def __init__(self, error):
            self.error = error

        def __del__(self):
            raise self.error

    reported = []
    before = sys.unraisablehook
    sys.unraisablehook = lambda unraisable: reported.append(type(unraisable.exc_value))
    try:
        with CtrlC():
            Finalizer(KeyboardInterrupt())  # before the press: reported
            press()
            Finalizer(KeyboardInterrupt())  # dropped at once
            Finalizer(ValueError("any other"))
        Finalizer(KeyboardInterrupt())  # after the batch: the hook from before it again
    finally:
        sys.unraisablehook = before
    assert reported == [KeyboardInterrupt, ValueError, KeyboardInterrupt]


def test_a_pool_worker_holds_ctrl_c_for_good_with_no_press_yet():
    before = signal.getsignal(signal.SIGINT)
    try:
        with CtrlC():
            press()
            held = hold_ctrl_c()  # as a forked worker, which inherits the parent's
            assert not held.pressed
        held = hold_ctrl_c()  # as a worker started afresh
        assert not held.pressed and signal.getsignal(signal.SIGINT) is not before
        press()
        assert held.pressed
    finally:
        held.__exit__(None, None, None)
    assert signal.getsignal(signal.SIGINT) is before
