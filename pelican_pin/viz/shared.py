"""One viewer shared by the process: :func:`show` and :func:`animate` reuse it, :func:`shutdown`
closes it (and stops its server); it is also closed at interpreter exit.

The first call starts the viewer; its URL is in the viewer these functions return (its
``url``, and its repr, which a notebook or a REPL shows), and it is logged (logger
``pelican_pin.viz``, level INFO). Nothing here prints.
"""

from __future__ import annotations

import atexit
import logging
from typing import Any

from .._validate import flag, params_or_book
from ..params import PelicanParams
from .inputs import pose, trajectory
from .viewer import Viewer

__all__ = ["animate", "show", "shutdown"]

_log = logging.getLogger("pelican_pin.viz")

_shared: Viewer | None = None


def _shared_viewer(params: PelicanParams | None, zmq_url: Any, open: Any) -> Viewer:
    global _shared
    arm = params_or_book(params)
    open = flag("open", open)  # (checked on every call, as by a new Viewer)
    if _shared is not None and (
        not _shared.alive()
        or _shared.params != arm
        or (zmq_url is not None and zmq_url != _shared.zmq_url)
    ):
        _shared.close()
        _shared = None
    if _shared is None:
        _shared = Viewer(params=arm, zmq_url=zmq_url, open=open)
        _log.info("meshcat viewer: %s", _shared.url)
    elif open:  # reused: open= opens its page, as it does for a new viewer
        import webbrowser

        webbrowser.open(_shared.url)
    return _shared


def show(
    q: Any = (0.0, 0.0),
    *,
    params: PelicanParams | None = None,
    frames: bool = False,
    collision: bool = False,
    zmq_url: str | None = None,
    open: bool = False,
) -> Viewer:
    """Show configuration ``q`` in this process's shared viewer and return that viewer.

    The first call starts the viewer (its URL is logged, and shown by the viewer's repr); later
    calls reuse it. It is closed
    by :func:`shutdown` or at interpreter exit. Arguments as for
    :class:`~pelican_pin.viz.Viewer`.
    """
    q = pose(q)
    viewer = _shared_viewer(params, zmq_url, open)
    viewer.set_options(frames=frames, collision=collision)
    viewer.display(q)
    return viewer


def animate(
    t: Any,
    q: Any,
    *,
    params: PelicanParams | None = None,
    trail: bool = True,
    frames: bool = False,
    collision: bool = False,
    zmq_url: str | None = None,
    open: bool = False,
    repetitions: int = 1,
) -> Viewer:
    """Play the trajectory ``q(t)`` in the shared viewer (see :func:`show`); ``trail`` draws
    the tip's path."""
    t, q = trajectory(t, q)
    viewer = _shared_viewer(params, zmq_url, open)
    viewer.set_options(frames=frames, collision=collision)
    viewer.animate(t, q, trail=trail, repetitions=repetitions)
    return viewer


@atexit.register
def shutdown() -> None:
    """Close the shared viewer of :func:`show` and :func:`animate` (and stop its server)."""
    global _shared
    if _shared is not None:
        _shared.close()
        _shared = None
