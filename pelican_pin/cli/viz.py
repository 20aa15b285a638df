"""``pelican-pin view``, ``animate`` and ``picture``: the arm in meshcat, as a page or a PNG.

The commands call :mod:`pelican_pin.viz` and print what it returns. The options share the
library's names: ``--frames``, ``--collision``, ``--framing``, ``--no-trail`` (``trail=False``),
``--controls`` / ``--no-controls`` (``controls=``), ``--time``, ``--size``, ``--zmq-url``,
``--open``. meshcat starts only inside a command, so ``pelican-pin --help`` stays quick.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import math
import signal
import sys
import time
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from .._io import distinct, output_path, write_text
from .._validate import positive, positive_time
from ..errors import PelicanError
from ..params import PelicanParams
from ..viz.framing import FRAMINGS
from .output import run_index

__all__ = ["register_cli"]

_REFERENCE_SECONDS = 10.0  # default --t-final of the reference trajectory (5.7)
_PICTURE_RATE = 100.0  # samples per second of the reference's path in a picture


def _path_times(t_final: float) -> np.ndarray:
    """The times at which the reference's path is drawn: :data:`_PICTURE_RATE` a second."""
    return np.linspace(0.0, t_final, max(2, round(t_final * _PICTURE_RATE) + 1))


class Recording(NamedTuple):
    """One run of a saved simulation: times (N,), s, configurations (N, 2), rad, and the arm."""

    t: np.ndarray
    q: np.ndarray
    params: PelicanParams


def _stoppable(command: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """``command`` with SIGTERM (``kill``, ``timeout``) raised as KeyboardInterrupt, so that
    its clean-up runs: the meshcat server or Chromium stopped, temporary folders removed
    (Chromium runs in a session of its own, which the signal does not reach)."""

    def stop(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    @functools.wraps(command)
    def run(args: argparse.Namespace) -> int:
        try:
            previous = signal.signal(signal.SIGTERM, stop)
        except ValueError:  # not the main thread, whose signals these are
            return command(args)
        try:
            return command(args)
        finally:
            signal.signal(signal.SIGTERM, previous)

    return run


@_stoppable
def _view_command(args: argparse.Namespace) -> int:
    from ..viz import Viewer
    from ..viz.inputs import pose

    q = pose(args.q)
    print("starting the meshcat viewer ...", flush=True)
    with Viewer(
        zmq_url=args.zmq_url, frames=args.frames, collision=args.collision, open=args.open
    ) as viewer:
        viewer.display(q)
        print(f"meshcat viewer: {viewer.url}", flush=True)
        print("press Ctrl-C to stop", flush=True)
        try:
            while viewer.alive():
                time.sleep(0.2)
        except KeyboardInterrupt:
            print("stopping the viewer", flush=True)
            return 0
        print("pelican-pin view: the meshcat server stopped unexpectedly", file=sys.stderr)
        return 1


def _recording(path: str, run: int | None) -> Recording:
    """One run of a simulation saved by ``pelican-pin simulate --out``."""
    from ..sim import SimResult

    result = SimResult.load_npz(path)
    t, q = np.asarray(result.t, dtype=float), np.asarray(result.q, dtype=float)
    index = run_index(path, q.shape[1:-1], run)
    if index is not None:
        q = q.reshape(len(t), -1, 2)[:, index]
    return Recording(t, q, result.params)


def _cut(run: Recording, t_final: float | None) -> Recording:
    """The recording up to ``t[0] + t_final`` (all of it when None; past its end, an error)."""
    if t_final is None:
        return run
    duration = run.t[-1] - run.t[0]
    if positive_time("--t-final", t_final) > duration * (1 + 1e-12):
        raise PelicanError(
            f"--t-final {t_final:g} s is past the recording's end: it lasts {duration:g} s "
            "(leave --t-final out for all of it)"
        )
    keep = run.t <= run.t[0] + t_final * (1 + 1e-12)
    if keep.sum() < 2:
        raise PelicanError(f"--t-final {t_final:g} s keeps fewer than 2 samples of the recording")
    return run._replace(t=run.t[keep], q=run.q[keep])


@_stoppable
def _animate_command(args: argparse.Namespace) -> int:
    from ..viz import export
    from ..viz.inputs import MAX_FRAMES, decimate, frame_times, resample, trajectory

    target = output_path(args.out, "HTML file", (".html", ".htm"))  # first: before the work
    distinct(**{"--from": args.source, "--out": target})
    if args.reference and args.source is not None:
        raise PelicanError(
            "--reference and --from both say what to animate: give one of --reference (the "
            "trajectory (5.7), the default) or --from (a saved simulation)"
        )
    fps = positive("--fps", args.fps)
    options = export.page_options(
        frames=args.frames,
        collision=args.collision,
        framing=args.framing,
        controls=args.controls,
    )
    if args.source is not None:
        run = _cut(_recording(args.source, args.run), args.t_final)
        options = dataclasses.replace(options, params=run.params)
        trail = None if args.no_trail else decimate(run.q)
        t, q = resample(run.t, run.q, fps)
        if len(t) > MAX_FRAMES:
            raise PelicanError(
                f"{len(t)} frames at --fps {fps:g}; at most {MAX_FRAMES}: lower --fps or "
                "give --t-final"
            )
        what = args.source
    else:
        if args.run is not None:
            raise PelicanError("--run selects a run of a saved simulation: give --from too")
        t_final = positive_time(
            "--t-final", _REFERENCE_SECONDS if args.t_final is None else args.t_final
        )
        n = math.ceil(t_final * fps) + 1  # the frames (checked before they are made)
        if n > MAX_FRAMES:
            raise PelicanError(
                f"--t-final {t_final:g} s at --fps {fps:g} makes {n} frames; at most {MAX_FRAMES}"
            )
        from ..trajectory import reference

        t = frame_times(0.0, t_final, fps)  # every 1/fps s and the end, as a saved run's
        q = reference(t).q
        # the path: (5.7) at the picture's rate, however few the frames
        trail = None if args.no_trail else reference(_path_times(t_final)).q
        what = "the reference (5.7)"
    motion = trajectory(t, q)
    print(
        f"animating {what}: {len(motion.t)} frames over {motion.t[-1] - motion.t[0]:g} s",
        file=sys.stderr,
    )
    html = export.build_page(export.Drawing(None, motion, trail), options, progress=True)
    out = write_text(target, html, "HTML file")
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB); open it in a web browser")
    return 0


@_stoppable
def _picture_command(args: argparse.Namespace) -> int:
    from ..viz import export, screenshots

    target = output_path(args.out, "PNG file")  # first: a bad --out fails before the work
    distinct(**{"--from": args.source, "--out": target})
    given = [o for o, v in (("--q", args.q), ("--reference", args.reference or None),
                            ("--from", args.source)) if v is not None]  # fmt: skip
    if len(given) > 1:
        raise PelicanError(
            f"{' and '.join(given)} both say what to draw: give one of --q (a pose), "
            "--reference (the trajectory (5.7)) or --from (a saved simulation)"
        )
    q = [0.0, 0.0] if args.q is None else args.q
    size = screenshots.window_size(tuple(args.size))
    trajectory = args.reference or args.source is not None
    if not trajectory and (args.time, args.t_final, args.run) != (None, None, None):
        raise PelicanError("--time, --t-final and --run need a trajectory: --reference or --from")
    if args.reference and args.run is not None:
        raise PelicanError(
            "--run selects a run of a saved simulation: give --from, not --reference"
        )
    options: dict[str, Any] = {
        "frames": args.frames,
        "collision": args.collision,
        "trail": not args.no_trail,
        "framing": args.framing,
        "size": size,
        "controls": args.controls,
        "chromium": screenshots.chromium_path(None),
        "progress": True,
    }
    if args.source is not None:
        run = _cut(_recording(args.source, args.run), args.t_final)
        out = export.picture(target, run.t, run.q, time=args.time, params=run.params, **options)
    elif args.reference:
        from ..trajectory import reference

        if args.time is not None and not math.isfinite(args.time):  # (inf: "after --t-final")
            raise PelicanError(f"--time must be a finite number of seconds, got {args.time}")
        default = _REFERENCE_SECONDS  # (5.7) holds for every t >= 0: a later --time extends it
        if args.time is not None:
            default = max(default, args.time)
        t_final = positive_time("--t-final", default if args.t_final is None else args.t_final)
        if args.time is not None and args.time > t_final:
            raise PelicanError(
                f"--time {args.time:g} s is after --t-final {t_final:g} s, the end of the path "
                "drawn: raise --t-final (or leave it out)"
            )
        t = _path_times(t_final)
        if args.time is not None and 0.0 <= args.time <= t_final:
            t = np.union1d(t, [args.time])  # a sample at that very time: the pose is (5.7)'s
        out = export.picture(target, t, reference(t).q, time=args.time, **options)
    else:
        out = export.picture(target, q=q, **options)
    print(f"wrote {out} ({size[0]} x {size[1]} px)")
    return 0


def _add_look_options(p: argparse.ArgumentParser, framing: str) -> None:
    p.add_argument("--frames", action="store_true", help="draw the base_link and tip frames")
    p.add_argument("--collision", action="store_true", help="show the collision geometry")
    p.add_argument(
        "--no-trail",
        "--no-path",
        dest="no_trail",
        action="store_true",
        help="do not draw the tip's path",
    )
    p.add_argument(
        "--framing",
        choices=FRAMINGS,
        default=framing,
        help="'workspace': the whole reachable disc, centred on the shoulder; 'fit': just what "
        f"is drawn, so that the arm fills the picture (default {framing})",
    )


def _add_controls_option(p: argparse.ArgumentParser, shown: bool) -> None:
    """``--controls`` / ``--no-controls``: meshcat's control panel, shown by default or not."""
    p.add_argument(
        "--controls",
        action=argparse.BooleanOptionalAction,
        default=shown,
        help=f"show meshcat's control panel (default: {'shown' if shown else 'hidden'})",
    )


def _add_source_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--from",
        dest="source",
        metavar="RUN.npz",
        default=None,
        help="a simulation saved by `pelican-pin simulate --out RUN.npz`",
    )
    p.add_argument(
        "--run", type=int, default=None, help="which run of a batched simulation (0, 1, ...)"
    )
    p.add_argument(
        "--t-final",
        type=float,
        default=None,
        help="duration, s (default: 10 for the reference, or --time if later; all of a saved "
        "simulation)",
    )


def register_cli(subparsers: Any) -> None:
    """Add ``pelican-pin view``, ``pelican-pin animate`` and ``pelican-pin picture``."""
    p = subparsers.add_parser(
        "view",
        help="show the arm in a meshcat viewer (web browser) until Ctrl-C",
        description="Show the Pelican at a pose in a meshcat viewer: a meshcat server is "
        "started on 127.0.0.1 (or --zmq-url names a running one), its URL printed, and the "
        "viewer kept until Ctrl-C, which stops the server.",
    )
    p.add_argument(
        "--q",
        nargs=2,
        type=float,
        default=[0.0, 0.0],
        metavar=("Q1", "Q2"),
        help="joint angles in rad (book convention: q = 0 hangs down); default 0 0",
    )
    p.add_argument("--frames", action="store_true", help="draw the base_link and tip frames")
    p.add_argument("--collision", action="store_true", help="show the collision geometry")
    p.add_argument(
        "--zmq-url",
        default=None,
        help="attach to a running meshcat-server (e.g. tcp://127.0.0.1:6000) instead of "
        "starting one",
    )
    p.add_argument("--open", action="store_true", help="open the page in the default browser")
    p.set_defaults(func=_view_command)

    a = subparsers.add_parser(
        "animate",
        help="write the reference trajectory (5.7), or a saved simulation, as a self-contained "
        "HTML animation",
        description="Write a self-contained HTML page (no server needed to open it) animating "
        "the reference trajectory (5.7), or a simulation saved by `pelican-pin simulate --out`, "
        "sampled at --fps.",
    )
    a.add_argument("--out", required=True, help="HTML file to write, e.g. pelican.html")
    a.add_argument(
        "--reference",
        action="store_true",
        help="the reference trajectory (5.7), as picture takes it (the default without --from)",
    )
    _add_source_options(a)
    a.add_argument("--fps", type=float, default=30.0, help="samples per second (default 30)")
    _add_look_options(a, "workspace")
    _add_controls_option(a, True)
    a.set_defaults(func=_animate_command)

    c = subparsers.add_parser(
        "picture",
        help="write a PNG of a pose, or of the reference (5.7) or a saved simulation at a time "
        "(needs Chromium)",
        description="Write a PNG of the arm: at a pose (--q), or along the reference "
        "trajectory (5.7, --reference) or a saved simulation (--from) at --time, with the "
        "tip's path; drawn by meshcat in a headless Chromium on 127.0.0.1.",
    )
    c.add_argument("--out", required=True, help="PNG file to write, e.g. arm.png")
    source = c.add_mutually_exclusive_group()
    source.add_argument(
        "--q",
        nargs=2,
        type=float,
        default=None,
        metavar=("Q1", "Q2"),
        help="the pose, joint angles in rad (default 0 0: hanging)",
    )
    source.add_argument(
        "--reference", action="store_true", help="the reference trajectory (5.7), at --time"
    )
    _add_source_options(c)
    c.add_argument("--time", type=float, default=None, help="time, s (default: the end)")
    c.add_argument(
        "--size",
        nargs=2,
        type=int,
        default=[800, 600],
        metavar=("WIDTH", "HEIGHT"),
        help="picture size in pixels (default 800 600)",
    )
    _add_look_options(c, "fit")
    _add_controls_option(c, False)
    c.set_defaults(func=_picture_command)
