"""meshcat views of the Pelican: a live viewer, trajectory animations, self-contained HTML.

Built on Pinocchio's ``MeshcatVisualizer``. The camera frames the arm face-on as in the book's
Fig. 5.2 (``x`` right, ``y`` up, the shoulder in the middle of the picture).

Servers: a :class:`Viewer` either starts its own meshcat server (a subprocess whose HTTP and
ZeroMQ sockets are bound to 127.0.0.1 only) or attaches to a running one (``zmq_url=``, which
it then leaves running). A server it started is stopped by :meth:`Viewer.close`, by leaving a
``with`` block, when the viewer is garbage-collected, at interpreter exit, and -- should the
Python process die without any of these -- by the server itself once its parent is gone.

:func:`screenshot` renders a saved page to PNG in headless Chromium (the browser test and the
README picture use it). meshcat and Pinocchio are imported inside the functions, so
``import pelican_pin`` stays light.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import io
import os
import queue
import re
import shutil
import subprocess
import sys
import threading
import time
import weakref
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._validate import as_float_array, as_vectors, check_params
from .errors import PelicanError
from .params import PelicanParams

if TYPE_CHECKING:
    from pinocchio.visualize import MeshcatVisualizer

__all__ = [
    "BACKGROUND",
    "CHROMIUM_NAMES",
    "DEFAULT_DISTANCE",
    "FRAME_NAMES",
    "LOOPBACK",
    "PATH_COLOR",
    "ROOT_NODE",
    "Viewer",
    "animate",
    "export_html",
    "find_chromium",
    "in_order",
    "register_cli",
    "screenshot",
    "show",
    "shutdown",
]

#: The only address a server started by this module listens on.
LOOPBACK = "127.0.0.1"
#: Name of the robot's node in the meshcat scene (``/meshcat/pelican/visuals/link1_0`` ...).
ROOT_NODE = "pelican"
#: Frames drawn as triads on request: the book frame and the end effector.
FRAME_NAMES = ("base_link", "tip")
#: Camera distance from the book plane, m. meshcat's camera has a 75° vertical field of view,
#: so the picture's half-height spans 0.77 m here: the whole workspace (r <= 0.52 m) fits.
DEFAULT_DISTANCE = 1.0
#: Background gradient, top and bottom (neutral greys: the link colours stand out by hue).
BACKGROUND = ((1.0, 1.0, 1.0), (0.78, 0.78, 0.78))
#: Colour of the tip's path in an animation (dark green: not a link colour).
PATH_COLOR = 0x1B7F3B

_SERVER_START_TIMEOUT = 30.0  # s; a cold start imports tornado and zmq
_REPLY_TIMEOUT_MS = 20_000  # a static page is ~1 MB; a live server answers in milliseconds
_CLIP_FPS = 30.0  # meshcat keyframe times are in frames of the clip's rate
_MAX_FRAMES = 20_000  # the HTML grows ~2 kB per frame


# --- the server subprocess ------------------------------------------------------------------


def _serve_loopback(parent_pid: int) -> None:
    """Body of the server subprocess: meshcat's bridge, with its web server on 127.0.0.1.

    meshcat's own ``meshcat-server`` binds ZeroMQ to 127.0.0.1 but its HTTP port to every
    interface (the IPv4 and IPv6 wildcard addresses); here the HTTP ``listen`` is pinned to the loopback address.
    A watchdog thread ends the process when its parent is gone, so no server outlives Python.
    """
    from functools import partial

    from meshcat.servers import zmqserver

    class _LoopbackBridge(zmqserver.ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            app.listen = partial(app.listen, address=LOOPBACK)
            return app

    def watchdog() -> None:
        while os.getppid() == parent_pid:
            time.sleep(0.5)
        os._exit(0)

    threading.Thread(target=watchdog, daemon=True).start()
    bridge = _LoopbackBridge(host=LOOPBACK)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    bridge.run()


class _Server:
    """A meshcat server subprocess owned by this process (started, then stopped exactly once)."""

    def __init__(self) -> None:
        package_parent = str(Path(__file__).resolve().parent.parent)
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(
            p for p in (package_parent, env.get("PYTHONPATH", "")) if p
        )
        code = f"from pelican_pin.viz import _serve_loopback; _serve_loopback({os.getpid()})"
        # A new session: Ctrl-C in a terminal (or a notebook interrupt) reaches this process,
        # which then stops the server in order, instead of killing the server underneath it.
        self.proc = subprocess.Popen(
            [sys.executable, "-u", "-c", code],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            env=env,
            start_new_session=True,
        )
        self.pid = self.proc.pid
        lines: queue.Queue[str | None] = queue.Queue()
        threading.Thread(target=self._drain, args=(self.proc.stdout, lines), daemon=True).start()
        found: dict[str, str] = {}
        deadline = time.monotonic() + _SERVER_START_TIMEOUT
        try:
            while len(found) < 2:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise PelicanError(
                        f"the meshcat server did not start within {_SERVER_START_TIMEOUT:.0f} s"
                    )
                try:
                    line = lines.get(timeout=remaining)
                except queue.Empty:
                    continue
                if line is None:
                    raise PelicanError(
                        f"the meshcat server exited at start-up (exit code {self.proc.wait()}); "
                        "check that meshcat is installed (pip install meshcat)"
                    )
                key, _, value = line.partition("=")
                if key in ("zmq_url", "web_url"):
                    found[key] = value
        except BaseException:
            self.stop()
            raise
        self.zmq_url, self.web_url = found["zmq_url"], found["web_url"]
        _LIVE_SERVERS.add(self)

    @staticmethod
    def _drain(stream: io.BufferedReader, lines: queue.Queue[str | None]) -> None:
        # Read the two URL lines, then keep the pipe empty so the server never blocks on it.
        for raw in stream:
            lines.put(raw.decode("utf-8", "replace").strip())
        lines.put(None)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self) -> None:
        """Terminate the server and wait for it (kill it if it ignores the request)."""
        _LIVE_SERVERS.discard(self)
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)
        if self.proc.stdout is not None:
            self.proc.stdout.close()


_LIVE_SERVERS: set[_Server] = set()


def _stop_all_servers() -> None:
    for server in list(_LIVE_SERVERS):
        server.stop()


def _ask_web_url(zmq_url: str) -> str:
    """The web URL of the meshcat server at ``zmq_url``, or PelicanError if none answers."""
    import zmq

    if not isinstance(zmq_url, str) or not zmq_url.startswith(("tcp://", "ipc://")):
        raise PelicanError(
            f"zmq_url must be a ZeroMQ address such as 'tcp://127.0.0.1:6000', got {zmq_url!r}"
        )
    sock = zmq.Context.instance().socket(zmq.REQ)
    sock.setsockopt(zmq.LINGER, 0)
    sock.setsockopt(zmq.RCVTIMEO, 3000)
    try:
        sock.connect(zmq_url)
        sock.send(b"url")
        return sock.recv().decode("utf-8")
    except zmq.Again:
        raise PelicanError(
            f"no meshcat server answers at {zmq_url} (start one with `meshcat-server`, "
            "or leave zmq_url unset to let the viewer start its own)"
        ) from None
    except zmq.ZMQError as exc:
        raise PelicanError(f"cannot connect to the meshcat server at {zmq_url!r}: {exc}") from None
    finally:
        sock.close()


def _import_meshcat() -> Any:
    import warnings

    with warnings.catch_warnings():
        # meshcat 0.3 imports zmq.eventloop.ioloop, deprecated since pyzmq 17: not ours to fix.
        warnings.filterwarnings("ignore", category=DeprecationWarning, module="meshcat")
        import meshcat
        import meshcat.servers.zmqserver
    return meshcat


def _release(window: Any, server: _Server | None) -> None:
    with contextlib.suppress(Exception):
        window.zmq_socket.close(linger=0)
    if server is not None:
        server.stop()


# --- input checks ---------------------------------------------------------------------------


def _pose(q: Any) -> np.ndarray:
    q = as_vectors("q", q)
    if q.ndim != 1:
        raise PelicanError(
            f"q must be one configuration of shape (2,) [q1, q2] in rad, got shape {q.shape} "
            "(for a trajectory give t and q of shape (N, 2))"
        )
    return np.ascontiguousarray(q)


def _trajectory(t: Any, q: Any) -> tuple[np.ndarray, np.ndarray]:
    t = as_float_array("t", t)
    if t.ndim != 1 or t.size < 2:
        raise PelicanError(f"t must be a 1-D array of at least 2 times (s), got shape {t.shape}")
    q = as_vectors("q", q)
    if q.ndim != 2:
        raise PelicanError(f"q must have shape (N, 2) for a trajectory, got shape {q.shape}")
    if q.shape[0] != t.size:
        raise PelicanError(
            f"t and q must have the same length: t has {t.size} times, q has {q.shape[0]} rows"
        )
    steps = np.diff(t)
    if np.any(steps <= 0.0):
        k = int(np.argmax(steps <= 0.0))
        raise PelicanError(
            f"t must be strictly increasing; t[{k + 1}] = {t[k + 1]!r} <= t[{k}] = {t[k]!r}"
        )
    if t.size > _MAX_FRAMES:
        raise PelicanError(
            f"a trajectory of {t.size} samples is too long to animate (at most {_MAX_FRAMES}); "
            "subsample it"
        )
    return t, np.ascontiguousarray(q)


def _positive(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise PelicanError(f"{name} must be a number > 0, got {value!r}")
    value = float(value)
    if not (np.isfinite(value) and value > 0.0):
        raise PelicanError(f"{name} must be a finite number > 0, got {value!r}")
    return value


def _flag(name: str, value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise PelicanError(f"{name} must be True or False, got {value!r}")
    return bool(value)


# --- the viewer -----------------------------------------------------------------------------


class Viewer:
    """The Pelican in a meshcat scene; a context manager that stops its server on exit.

    Args:
        params: the arm to draw (Table 5.1 when None; a variant is built in memory).
        zmq_url: attach to the meshcat server at this address (``tcp://127.0.0.1:6000``, as
            printed by ``meshcat-server``) and leave it running; when None, start a private
            server on 127.0.0.1 and stop it in :meth:`close`.
        frames: draw the ``base_link`` (book frame) and ``tip`` frames as triads.
        collision: show the collision geometry instead of the visual geometry.
        distance: camera distance from the book plane, m (face-on view, Fig. 5.2).
        open: open the viewer page in the default web browser.

    Example::

        with Viewer() as v:
            v.display([np.pi / 4, np.pi / 3])
            page = v.static_html()
    """

    def __init__(
        self,
        params: PelicanParams | None = None,
        *,
        zmq_url: str | None = None,
        frames: bool = False,
        collision: bool = False,
        distance: float = DEFAULT_DISTANCE,
        open: bool = False,
    ) -> None:
        if params is not None:
            check_params(params)
        frames, collision = _flag("frames", frames), _flag("collision", collision)
        distance = _positive("distance", distance)
        open = _flag("open", open)
        import pinocchio as pin

        meshcat = _import_meshcat()
        from pinocchio.visualize import MeshcatVisualizer

        from .model import load

        robot = load(params=params)
        self.params = params
        self._server: _Server | None = None
        self._closed = False
        if zmq_url is None:
            self._server = _Server()
            zmq_url = self._server.zmq_url
        window = None
        try:
            self._web_url = _ask_web_url(zmq_url)
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
                vis = meshcat.Visualizer(zmq_url=zmq_url)
            window = vis.window
            self._finalizer = weakref.finalize(self, _release, window, self._server)
            self._tune_socket(window)
            self.zmq_url = zmq_url
            self.meshcat = vis
            viz = MeshcatVisualizer(robot.model, robot.collision_model, robot.visual_model)
            with self._talking():
                viz.initViewer(viewer=vis)
                viz.loadViewerModel(rootNodeName=ROOT_NODE)
                self._frame_ids = [robot.model.getFrameId(name) for name in FRAME_NAMES]
                self.viz: MeshcatVisualizer = viz
                self._pin = pin
                self.set_camera(distance)
                self.set_options(frames=frames, collision=collision)
                self.display(np.zeros(2))
        except BaseException:
            if window is not None:
                self._finalizer()
            elif self._server is not None:
                self._server.stop()
            self._closed = True
            raise
        if open:
            vis.open()

    @staticmethod
    def _tune_socket(window: Any) -> None:
        import zmq

        # meshcat's socket waits forever; a dead server must raise instead of hanging.
        window.zmq_socket.setsockopt(zmq.LINGER, 0)
        window.zmq_socket.setsockopt(zmq.RCVTIMEO, _REPLY_TIMEOUT_MS)

    @contextlib.contextmanager
    def _talking(self) -> Iterator[None]:
        import zmq

        if self._closed:
            raise PelicanError("this viewer is closed; create a new Viewer")
        try:
            yield
        except zmq.ZMQError as exc:
            raise PelicanError(
                f"the meshcat server at {self.zmq_url} stopped answering ({exc}); "
                "close this viewer and create a new one"
            ) from None

    # -- properties -----------------------------------------------------------------------

    @property
    def url(self) -> str:
        """The web page of the live viewer (on 127.0.0.1 for a server this viewer started)."""
        return self._web_url

    @property
    def owns_server(self) -> bool:
        """True when this viewer started its server (and will stop it)."""
        return self._server is not None

    @property
    def server_pid(self) -> int | None:
        """Process id of the server this viewer started, None when attached to another one."""
        return None if self._server is None else self._server.pid

    @property
    def closed(self) -> bool:
        return self._closed

    def alive(self) -> bool:
        """True while the viewer is open and (for an owned server) its server runs."""
        if self._closed:
            return False
        return self._server is None or self._server.alive()

    # -- scene ----------------------------------------------------------------------------

    def set_camera(self, distance: float = DEFAULT_DISTANCE) -> None:
        """Face-on camera (Fig. 5.2): book ``x`` to the right, ``y`` up, shoulder centred.

        Hides meshcat's grid and axes and sets a neutral background. meshcat's camera sits in
        a frame rotated so that its ``z`` points out of the book plane (world ``-y``):
        ``position [0, 0, d]`` there puts it ``d`` metres in front of the shoulder, looking at it.
        """
        distance = _positive("distance", distance)
        vis = self.meshcat
        with self._talking():
            vis["/Grid"].set_property("visible", False)
            vis["/Axes"].set_property("visible", False)
            vis["/Background"].set_property("top_color", list(BACKGROUND[0]))
            vis["/Background"].set_property("bottom_color", list(BACKGROUND[1]))
            vis["/Cameras/default"].set_transform(np.eye(4))
            vis["/Cameras/default/rotated/<object>"].set_property("position", [0.0, 0.0, distance])

    def set_options(self, *, frames: bool | None = None, collision: bool | None = None) -> None:
        """Toggle the frame triads and the visual/collision geometry (None: leave as is)."""
        with self._talking():
            if frames is not None:
                self.viz.displayFrames(
                    _flag("frames", frames), frame_ids=self._frame_ids, axis_length=0.1
                )
            if collision is not None:
                collision = _flag("collision", collision)
                self.viz.displayCollisions(collision)
                self.viz.displayVisuals(not collision)

    def display(self, q: Any) -> None:
        """Place the arm at configuration ``q = [q1, q2]`` (rad, book convention)."""
        q = _pose(q)
        with self._talking():
            self.viz.display(q)

    show = display

    def tip_positions(self, q: np.ndarray) -> np.ndarray:
        """World positions of the ``tip`` frame for configurations ``q`` (N, 2), shape (N, 3)."""
        pin, model = self._pin, self.viz.model
        data = model.createData()
        tip = self._frame_ids[1]
        out = np.empty((len(q), 3))
        for k, qk in enumerate(q):
            pin.framesForwardKinematics(model, data, qk)
            out[k] = data.oMf[tip].translation
        return out

    def draw_path(self, q: Any) -> None:
        """Draw the tip's path through configurations ``q`` (N, 2) as a line."""
        import meshcat.geometry as mg

        q = as_vectors("q", q).reshape(-1, 2)
        points = self.tip_positions(q).T.astype(np.float32)
        line = mg.Line(mg.PointsGeometry(points), mg.LineBasicMaterial(color=PATH_COLOR))
        with self._talking():
            self.meshcat[f"{ROOT_NODE}/path"].set_object(line)

    def animate(
        self,
        t: Any,
        q: Any,
        *,
        path: bool = True,
        play: bool = True,
        repetitions: int = 1,
        progress: bool = False,
    ) -> None:
        """Animate the trajectory ``q(t)`` (N, 2) in real time, with the tip's path as a line.

        The animation starts at ``t[0]``; meshcat interpolates linearly between samples.
        ``progress`` shows a tqdm bar (on stderr) while the keyframes are built.
        """
        from meshcat.animation import Animation

        t, q = _trajectory(t, q)
        path, play = _flag("path", path), _flag("play", play)
        if isinstance(repetitions, bool) or not isinstance(repetitions, (int, np.integer)):
            raise PelicanError(f"repetitions must be an integer >= 1, got {repetitions!r}")
        if repetitions < 1:
            raise PelicanError(f"repetitions must be an integer >= 1, got {repetitions!r}")
        with self._talking():
            if path:
                self.draw_path(q)
            self.display(q[0])
            animation = Animation(default_framerate=_CLIP_FPS)
            live = self.viz.viewer
            frames = (t - t[0]) * _CLIP_FPS
            steps: Any = range(len(t))
            if progress:
                from tqdm import tqdm

                steps = tqdm(steps, desc="keyframes", unit="frame", file=sys.stderr)
            try:
                for k in steps:
                    # Pinocchio's display() writes every placement through viz.viewer: pointing
                    # it at an animation frame records them as keyframes instead.
                    self.viz.viewer = animation.at_frame(live, float(frames[k]))
                    self.viz.display(q[k])
            finally:
                self.viz.viewer = live
            live.set_animation(animation, play=play, repetitions=int(repetitions))

    def static_html(self) -> str:
        """The scene (and its animation, if any) as one self-contained HTML page.

        The page embeds meshcat's viewer script and every drawing command: it opens from disk
        or in a notebook ``<iframe srcdoc=...>`` with no server running. The commands run in
        the order they were given (:func:`in_order`).
        """
        with self._talking():
            return in_order(self.meshcat.static_html())

    def export_html(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`static_html` to ``path`` and return it as a ``Path``."""
        target = _output_path(path)
        target.write_text(self.static_html(), encoding="utf-8")
        return target

    # -- lifetime -------------------------------------------------------------------------

    def close(self) -> None:
        """Disconnect, and stop the server if this viewer started it. Safe to call twice."""
        if not self._closed:
            self._closed = True
            self._finalizer()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._closed else self.url
        owner = f"server pid {self.server_pid}" if self.owns_server else f"attached {self.zmq_url}"
        return f"<pelican_pin.viz.Viewer {state} ({owner})>"


# meshcat's static page hands each drawing command to the viewer through its own
# ``fetch("data:...")``; those promises settle in any order (a short command can overtake a
# mesh of 800 kB), so a later placement could land before an earlier one, or an animation's
# keyframes before the pose they replace.
_FETCHED_COMMAND = re.compile(
    r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)\s*'
    r"\.then\(res => res\.arrayBuffer\(\)\)\s*"
    r"\.then\(buffer => viewer\.handle_command_bytearray\(new Uint8Array\(buffer\)\)\);"
)
_IN_ORDER_JS = """function pelicanCommand(b64) {  // one drawing command, now, in page order
    const text = atob(b64);
    const bytes = new Uint8Array(text.length);
    for (let i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
    viewer.handle_command_bytearray(bytes);
}
"""


def in_order(page: str) -> str:
    """meshcat's static ``page`` with its drawing commands run synchronously, in order.

    Each ``fetch`` of a command becomes a call that decodes it and hands it to the viewer at
    once. Raises :class:`PelicanError` if the page holds command fetches of another form (a
    meshcat whose export this does not know).
    """
    found = _FETCHED_COMMAND.findall(page)
    if page.count('fetch("data:application/octet-binary') != len(found):
        raise PelicanError("meshcat's static page has command fetches of an unknown form")
    if not found:
        return page
    first = _FETCHED_COMMAND.search(page).start()
    page = page[:first] + _IN_ORDER_JS + page[first:]
    return _FETCHED_COMMAND.sub(lambda m: f'pelicanCommand("{m.group(1)}");', page)


def _output_path(path: Any) -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise PelicanError(f"path must be a file name (str or path), got {type(path).__name__}")
    target = Path(path)
    if target.is_dir():
        raise PelicanError(f"path {str(target)!r} is a directory; give a file name such as x.html")
    if not target.parent.is_dir():
        raise PelicanError(
            f"cannot write {str(target)!r}: folder {str(target.parent)!r} is missing"
        )
    return target


# --- module-level helpers: one shared viewer per process ------------------------------------

_shared: Viewer | None = None


def _shared_viewer(params: PelicanParams | None, zmq_url: str | None, open: bool) -> Viewer:
    global _shared
    if _shared is not None and (
        not _shared.alive()
        or _shared.params != params
        or (zmq_url is not None and zmq_url != _shared.zmq_url)
    ):
        _shared.close()
        _shared = None
    if _shared is None:
        _shared = Viewer(params, zmq_url=zmq_url, open=open)
        print(f"meshcat viewer: {_shared.url}")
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

    The first call starts the viewer (its URL is printed); later calls reuse it. It is closed
    by :func:`shutdown` or at interpreter exit. Arguments as for :class:`Viewer`.
    """
    q = _pose(q)
    viewer = _shared_viewer(params, zmq_url, open)
    viewer.set_options(frames=frames, collision=collision)
    viewer.display(q)
    return viewer


def animate(
    t: Any,
    q: Any,
    *,
    params: PelicanParams | None = None,
    path: bool = True,
    frames: bool = False,
    collision: bool = False,
    zmq_url: str | None = None,
    open: bool = False,
    repetitions: int = 1,
) -> Viewer:
    """Play the trajectory ``q(t)`` in the shared viewer (see :func:`show`), tip path drawn."""
    t, q = _trajectory(t, q)
    viewer = _shared_viewer(params, zmq_url, open)
    viewer.set_options(frames=frames, collision=collision)
    viewer.animate(t, q, path=path, repetitions=repetitions)
    return viewer


def shutdown() -> None:
    """Close the shared viewer of :func:`show` and :func:`animate` (and stop its server)."""
    global _shared
    if _shared is not None:
        _shared.close()
        _shared = None


def export_html(
    path: str | os.PathLike[str],
    t: Any = None,
    q: Any = None,
    *,
    params: PelicanParams | None = None,
    frames: bool = False,
    collision: bool = False,
    trail: bool = True,
    distance: float = DEFAULT_DISTANCE,
    progress: bool = False,
) -> Path:
    """Write a self-contained HTML page of the arm (``t`` None) or of a trajectory animation.

    Args:
        path: the ``.html`` file to write.
        t: sample times (N,), strictly increasing, s; None for a still picture.
        q: one configuration (2,) for a still picture (``[0, 0]`` when None), or (N, 2) with t.
        trail: in an animation, draw the tip's path as a line.
        progress: show progress bars on stderr (the command line does).

    A private server runs while the page is built and is stopped before this returns; the
    page opens from disk with no server.
    """
    target = _output_path(path)
    if t is None:
        pose = _pose(np.zeros(2) if q is None else q)
    else:
        if q is None:
            raise PelicanError("q is required with t: give q of shape (N, 2), one row per time")
        t, q = _trajectory(t, q)
        trail = _flag("trail", trail)
    say = print if progress else (lambda *a, **k: None)
    say(f"starting a meshcat server on {LOOPBACK} ...", file=sys.stderr, flush=True)
    with Viewer(params, frames=frames, collision=collision, distance=distance) as viewer:
        if t is None:
            viewer.display(pose)
        else:
            viewer.animate(t, q, path=trail, progress=progress)
        say("packing the scene into one page ...", file=sys.stderr, flush=True)
        page = viewer.static_html()
    say("meshcat server stopped", file=sys.stderr, flush=True)
    target.write_text(page, encoding="utf-8")
    return target


# --- pictures: a saved page rendered by headless Chromium -----------------------------------

#: Executable names tried, in order, by :func:`find_chromium`.
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def find_chromium() -> str | None:
    """Path of a Chromium (or Chrome) executable on ``PATH``, or None."""
    for name in CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


def screenshot(
    html_path: str | os.PathLike[str],
    png_path: str | os.PathLike[str],
    *,
    size: tuple[int, int] = (800, 600),
    budget_ms: int = 5000,
    timeout: float = 120.0,
    chromium: str | None = None,
) -> Path:
    """Render a page written by :func:`export_html` in headless Chromium and save a PNG.

    Chromium runs with a fresh temporary profile, no network services, software WebGL, and
    ``budget_ms`` of virtual time for the page to draw; it is killed (its whole process group)
    after ``timeout`` seconds. The sandbox is off (``--no-sandbox``) so that it runs as root
    in containers: render only pages you wrote yourself.
    """
    import signal
    import tempfile

    exe = chromium or find_chromium()
    if exe is None:
        raise PelicanError(
            f"no Chromium found on PATH (tried {', '.join(CHROMIUM_NAMES)}); install one, "
            "e.g. `apt-get install chromium`"
        )
    page = Path(html_path).resolve() if isinstance(html_path, (str, os.PathLike)) else None
    if page is None or not page.is_file():
        raise PelicanError(f"html_path must be an existing HTML file, got {html_path!r}")
    target = _output_path(png_path).resolve()
    if (
        not isinstance(size, tuple)
        or len(size) != 2
        or not all(isinstance(v, int) and 16 <= v <= 8192 for v in size)
    ):
        raise PelicanError(
            f"size must be a (width, height) tuple of ints in 16..8192, got {size!r}"
        )
    if isinstance(budget_ms, bool) or not isinstance(budget_ms, int) or budget_ms < 0:
        raise PelicanError(f"budget_ms must be an integer >= 0, got {budget_ms!r}")
    timeout = _positive("timeout", timeout)
    target.unlink(missing_ok=True)
    with tempfile.TemporaryDirectory(prefix="pelican-chromium-") as profile:
        cmd = [
            exe,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--no-first-run",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={profile}",
            f"--window-size={size[0]},{size[1]}",
            f"--virtual-time-budget={budget_ms}",
            f"--screenshot={target}",
            page.as_uri(),
        ]
        proc = subprocess.Popen(
            cmd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            start_new_session=True,
        )
        try:
            _, err = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
            raise PelicanError(f"Chromium did not finish within {timeout:g} s") from None
        finally:
            if hasattr(os, "killpg"):  # helper processes Chromium may leave in its group
                with contextlib.suppress(ProcessLookupError, PermissionError):
                    os.killpg(proc.pid, signal.SIGKILL)
    if proc.returncode != 0 or not target.is_file():
        tail = "\n".join(err.decode("utf-8", "replace").strip().splitlines()[-5:])
        raise PelicanError(f"Chromium failed (exit code {proc.returncode}): {tail}")
    return target


# --- command line ---------------------------------------------------------------------------


def _view_command(args: argparse.Namespace) -> int:
    import signal

    def stop(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    q = _pose(args.q)
    previous = signal.signal(signal.SIGTERM, stop)  # `kill` stops the server too
    try:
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
    finally:
        signal.signal(signal.SIGTERM, previous)


def _animate_command(args: argparse.Namespace) -> int:
    t_final = _positive("--t-final", args.t_final)
    fps = _positive("--fps", args.fps)
    n = max(2, round(t_final * fps) + 1)
    if n > _MAX_FRAMES:
        raise PelicanError(
            f"--t-final {t_final:g} s at --fps {fps:g} makes {n} frames; at most {_MAX_FRAMES}"
        )
    from .trajectory import reference

    t = np.linspace(0.0, t_final, n)
    qd = reference(t)[0]
    print(f"animating the reference (5.7): {n} frames over {t_final:g} s", file=sys.stderr)
    out = export_html(
        args.out,
        t,
        qd,
        frames=args.frames,
        collision=args.collision,
        trail=not args.no_path,
        progress=True,
    )
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB); open it in a web browser")
    return 0


def register_cli(subparsers: Any) -> None:
    """Add ``pelican-pin view`` and ``pelican-pin animate``."""
    p = subparsers.add_parser(
        "view", help="show the arm in a meshcat viewer (web browser) until Ctrl-C"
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
        "animate", help="write the reference trajectory (5.7) as a self-contained HTML animation"
    )
    a.add_argument("--out", required=True, help="HTML file to write, e.g. pelican.html")
    a.add_argument("--t-final", type=float, default=10.0, help="duration, s (default 10)")
    a.add_argument("--fps", type=float, default=30.0, help="samples per second (default 30)")
    a.add_argument("--frames", action="store_true", help="draw the base_link and tip frames")
    a.add_argument("--collision", action="store_true", help="show the collision geometry")
    a.add_argument("--no-path", action="store_true", help="do not draw the tip's path")
    a.set_defaults(func=_animate_command)


def _at_exit() -> None:
    shutdown()
    _stop_all_servers()


atexit.register(_at_exit)
