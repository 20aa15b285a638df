"""Ctrl-C during a third-party import that swallows it (pelican_pin._interrupts)."""

from __future__ import annotations

import os
import signal
import threading
import time

import pytest

from pelican_pin._interrupts import held


def _swallowing_import() -> bool:
    """What ``try: import coal / except:`` does to a Ctrl-C that arrives inside it."""
    try:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)  # the interrupt is delivered here
    except BaseException:  # the third-party code's bare except
        return True
    return False


def test_an_interrupt_inside_held_is_raised_after_the_block():
    before = signal.getsignal(signal.SIGINT)
    swallowed = []
    with pytest.raises(KeyboardInterrupt), held():
        swallowed.append(_swallowing_import())
    assert swallowed == [False]  # only recorded inside, raised after
    assert signal.getsignal(signal.SIGINT) is before  # the previous handler is back


def test_without_held_the_interrupt_is_lost():
    # (why held exists: the bare except would end the interrupt)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        assert _swallowing_import() is True
    finally:
        signal.signal(signal.SIGINT, previous)


def test_held_without_an_interrupt_changes_nothing():
    before = signal.getsignal(signal.SIGINT)
    with held():
        pass
    assert signal.getsignal(signal.SIGINT) is before


def test_held_off_the_main_thread_is_a_no_op():
    seen = []

    def work() -> None:
        with held():
            seen.append(signal.getsignal(signal.SIGINT))

    before = signal.getsignal(signal.SIGINT)
    t = threading.Thread(target=work)
    t.start()
    t.join()
    assert seen == [before]
