"""Ctrl-C held while a third-party import runs that would swallow it.

``pinocchio.visualize`` imports ``coal``, and through ``trimesh`` scipy, inside ``try: ...
except:`` blocks: a Ctrl-C arriving during those (slow) imports is caught there and lost, and
the command runs on to the end. Inside :func:`held` an interrupt is only recorded; it is raised,
as a ``KeyboardInterrupt``, as soon as the block ends. Main thread only (where Python runs
signal handlers); elsewhere a no-op.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["held"]


@contextmanager
def held() -> Iterator[None]:
    """Record a SIGINT during the block instead of raising it there; raise it afterwards."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []

    def record(signum: int, frame: Any) -> None:
        caught.append(signum)

    previous = signal.signal(signal.SIGINT, record)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught:
        raise KeyboardInterrupt
