"""Self-contained HTML pages and PNG pictures of the arm, each drawn by a private viewer.

:func:`export_html` writes a page that opens from disk with no server; :func:`picture` has
headless Chromium photograph one (:mod:`.screenshots`) and writes a PNG. A private meshcat
server runs while the page is built and is stopped before they return. Output files are checked
before the work starts and written atomically.
"""

from __future__ import annotations

import logging
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .._io import output_path, write_bytes, write_text
from .._validate import flag, params_or_book, positive, positive_time
from ..errors import PelicanError
from ..params import PelicanParams
from . import screenshots
from .framing import check_aspect, check_framing
from .inputs import Trajectory, decimate, pose, pose_at, trajectory
from .server import LOOPBACK
from .viewer import Viewer

_log = logging.getLogger("pelican_pin.viz")

__all__ = [
    "Drawing",
    "PageOptions",
    "build_page",
    "drawing",
    "export_html",
    "page_options",
    "picture",
]


class Drawing(NamedTuple):
    """What a page shows: a ``still`` pose (2,) or a ``motion`` to animate, and the tip's path
    through the configurations ``trail`` (N, 2) when it is drawn."""

    still: np.ndarray | None
    motion: Trajectory | None
    trail: np.ndarray | None


@dataclass(frozen=True)
class PageOptions:
    """How a page draws the arm: the options of :func:`export_html`, checked."""

    params: PelicanParams
    frames: bool
    collision: bool
    framing: str
    aspect: float
    distance: float | None
    controls: bool


def page_options(
    *,
    params: Any = None,
    frames: Any = False,
    collision: Any = False,
    framing: Any = "workspace",
    aspect: Any = 4 / 3,
    distance: Any = None,
    controls: Any = True,
) -> PageOptions:
    """The drawing options, checked before any server starts."""
    return PageOptions(
        params=params_or_book(params),
        frames=flag("frames", frames),
        collision=flag("collision", collision),
        framing=check_framing(framing),
        aspect=check_aspect(aspect),
        distance=None if distance is None else positive("distance", distance),
        controls=flag("controls", controls),
    )


def drawing(t: Any, q: Any, time: Any, trail: Any, *, still: bool) -> Drawing:
    """The :class:`Drawing` of the arguments of :func:`export_html` (``still=False``: a
    trajectory is animated unless ``time`` is given) or of :func:`picture` (``still=True``)."""
    trail = flag("trail", trail)
    if t is None:
        if time is not None:
            raise PelicanError("time needs a trajectory: give t (N,) and q of shape (N, 2)")
        return Drawing(pose(np.zeros(2) if q is None else q), None, None)
    if q is None:
        raise PelicanError("q is required with t: give q of shape (N, 2), one row per time")
    if time is None and not still:
        motion = trajectory(t, q)
        return Drawing(None, motion, motion.q if trail else None)
    t, q = trajectory(t, q, limit=False)  # a still: no keyframes, any length
    at = pose_at(t, q, t[-1] if time is None else time)
    return Drawing(at, None, decimate(q) if trail else None)


def build_page(scene: Drawing, options: PageOptions, *, progress: bool = False) -> str:
    """Draw ``scene`` in a private viewer, frame it, and return the page.

    Its steps are logged (logger ``pelican_pin.viz``, level INFO; the command line shows them);
    ``progress`` shows a tqdm bar of the keyframes of an animation.
    """
    _log.info("starting a meshcat server on %s ...", LOOPBACK)
    with Viewer(
        params=options.params, frames=options.frames, collision=options.collision
    ) as viewer:
        if scene.trail is not None:
            viewer.draw_path(scene.trail)
        shown: np.ndarray | None
        if scene.motion is not None:
            viewer.animate(*scene.motion, trail=False, progress=progress)
            shown = scene.motion.q
        else:
            viewer.display(scene.still)
            shown = scene.still
        camera = viewer.frame(shown if options.framing == "fit" else None, aspect=options.aspect)
        if options.distance is not None:
            viewer.set_camera(options.distance, center=camera.center, fov=camera.fov)
        _log.info("packing the scene into one page ...")
        html = viewer.static_html(controls=options.controls)
    _log.info("meshcat server stopped")
    return html


def export_html(
    path: str | os.PathLike[str],
    t: Any = None,
    q: Any = None,
    *,
    time: float | None = None,
    params: PelicanParams | None = None,
    frames: bool = False,
    collision: bool = False,
    trail: bool = True,
    framing: str = "workspace",
    aspect: float = 4 / 3,
    distance: float | None = None,
    controls: bool = True,
    progress: bool = False,
) -> Path:
    """Write a self-contained HTML page of the arm (``t`` None) or of a trajectory animation.

    Args:
        path: the ``.html`` file to write (its folder must exist; written atomically).
        t: sample times (N,), strictly increasing, s; None for a still picture.
        q: one configuration (2,) for a still picture (``[0, 0]`` when None), or (N, 2) with t.
        time: with ``t``, a still picture of the pose at this time (linear between samples)
            instead of the animation; the tip's path is the whole trajectory's.
        params: the arm to draw (Table 5.1 when None).
        frames: draw the ``base_link`` (book frame) and ``tip`` frames as triads.
        collision: show the collision geometry instead of the visual geometry.
        trail: with ``t``, draw the tip's path as a line.
        framing: ``"workspace"``, the whole disc the arm can reach, centred on the shoulder; or
            ``"fit"``, just what is drawn (every pose of an animation), centred.
        aspect: width / height of the window the page will be seen in (for the framing).
        distance: camera distance from the book plane, m, instead of the framing's.
        controls: False hides meshcat's control panel ("Open Controls").
        progress: show a progress bar of the keyframes on stderr (the command line does).

    A private server runs while the page is built and is stopped before this returns; the
    page opens from disk with no server.
    """
    target = output_path(path, "HTML file", (".html", ".htm"))
    progress = flag("progress", progress)  # (read by animations only: checked for stills too)
    options = page_options(
        params=params,
        frames=frames,
        collision=collision,
        framing=framing,
        aspect=aspect,
        distance=distance,
        controls=controls,
    )
    scene = drawing(t, q, time, trail, still=False)
    return write_text(target, build_page(scene, options, progress=progress), "HTML file")


def picture(
    path: str | os.PathLike[str],
    t: Any = None,
    q: Any = None,
    *,
    time: float | None = None,
    params: PelicanParams | None = None,
    frames: bool = False,
    collision: bool = False,
    trail: bool = True,
    framing: str = "fit",
    size: tuple[int, int] = (800, 600),
    distance: float | None = None,
    controls: bool = False,
    chromium: str | None = None,
    timeout: float = 120.0,
    progress: bool = False,
) -> Path:
    """Write a PNG of the arm: a pose ``q`` (2,), or the trajectory ``q(t)`` at ``time``.

    With ``t``, the arm stands where the trajectory is at ``time`` (its end when None; linear
    between samples, as the animation plays) and the tip's path of the whole trajectory is
    drawn (``trail``). By default the arm fills the picture (``framing="fit"``) and meshcat's
    control panel is hidden. The page is drawn by a private meshcat server (stopped before
    this returns) and photographed by headless Chromium (:func:`~pelican_pin.viz.screenshot`;
    ``chromium`` is its executable, found on ``PATH`` when None, and ``timeout`` its time
    limit, s); ``size`` is (width, height) in px; other arguments as for :func:`export_html`.
    The folder of ``path`` and Chromium are checked first.
    """
    target = output_path(path, "PNG file")
    if target.suffix.lower() != ".png":  # Chromium writes PNG bytes whatever the name says
        raise PelicanError(f"{str(target)!r}: a picture is a PNG; give a name ending in .png")
    exe = screenshots.chromium_path(chromium)
    size = screenshots.window_size(size)
    timeout = positive_time("timeout", timeout)
    progress = flag("progress", progress)
    options = page_options(
        params=params,
        frames=frames,
        collision=collision,
        framing=framing,
        aspect=size[0] / size[1],
        distance=distance,
        controls=controls,
    )
    html = build_page(drawing(t, q, time, trail, still=True), options, progress=progress)
    with tempfile.TemporaryDirectory(prefix="pelican-picture-") as tmp:
        saved = Path(tmp) / "pelican.html"
        saved.write_text(html, encoding="utf-8")
        png = screenshots.render(exe, saved, size, screenshots.BUDGET_MS, timeout)
    return write_bytes(target, png, "PNG file")
