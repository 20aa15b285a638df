"""meshcat views of the Pelican: a live viewer, trajectory animations, HTML pages and PNG pictures.

Built on Pinocchio's ``MeshcatVisualizer``. The camera looks at the arm face-on as in the book's
Fig. 5.2 (``x`` right, ``y`` up) and frames it tightly: ``framing="workspace"`` fits the whole
disc the arm can reach, centred on the shoulder; ``framing="fit"`` fits what is drawn (a pose,
every pose of an animation, the tip's path), so that the arm fills the picture.

Servers: a :class:`Viewer` either starts its own meshcat server (a subprocess whose HTTP and
ZeroMQ sockets are bound to 127.0.0.1 only) or attaches to a running one (``zmq_url=``, which
it then leaves running). A server it started is stopped by :meth:`Viewer.close`, by leaving a
``with`` block, when the viewer is garbage-collected, at interpreter exit, and -- should the
Python process die without any of these -- by the server itself once its parent is gone.

:func:`export_html` writes a self-contained page; :func:`picture` photographs one in headless
Chromium (:func:`screenshot`) and writes a PNG, with meshcat's control panel hidden. Files are
checked before the work and written atomically. meshcat and Pinocchio are imported inside the
functions, so ``import pelican_pin`` stays light.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import io
import math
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
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from . import frames as _frames
from ._io import output_path, write_bytes, write_text
from ._validate import as_float_array, as_vectors, check_params
from .errors import PelicanError
from .params import PelicanParams

if TYPE_CHECKING:
    import pinocchio as pin
    from pinocchio.visualize import MeshcatVisualizer

__all__ = [
    "BACKGROUND",
    "CHROMIUM_NAMES",
    "DEFAULT_DISTANCE",
    "FIELD_OF_VIEW",
    "FIT_FIELD_OF_VIEW",
    "FRAME_NAMES",
    "FRAMINGS",
    "LOOPBACK",
    "MARGIN",
    "PATH_COLOR",
    "ROOT_NODE",
    "Camera",
    "Viewer",
    "animate",
    "export_html",
    "find_chromium",
    "hide_controls",
    "in_order",
    "picture",
    "pose_at",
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
#: meshcat's camera: a perspective camera with this vertical field of view, degrees (the
#: ``"workspace"`` framing keeps it).
FIELD_OF_VIEW = 75.0
#: The narrower lens of the ``"fit"`` framing, degrees: from farther away the arm looks nearly
#: flat, as in the book's Fig. 5.2, instead of showing the sides of its motor housings.
FIT_FIELD_OF_VIEW = 30.0
#: Air left around what the camera frames, as a fraction of the picture's half-size.
MARGIN = 0.05
#: How the camera frames the arm: the whole reachable disc about the shoulder, or what is drawn.
FRAMINGS = ("workspace", "fit")
#: Camera distance from the book plane of the ``"workspace"`` framing of Table 5.1's arm (in a
#: picture at least as wide as tall), m: the disc the tip ball sweeps (r = 0.535 m) spans the
#: picture's height, with :data:`MARGIN` and the perspective of the parts nearer the camera.
DEFAULT_DISTANCE = 0.737
#: Background gradient, top and bottom (neutral greys: the link colours stand out by hue).
BACKGROUND = ((1.0, 1.0, 1.0), (0.78, 0.78, 0.78))
#: Colour of the tip's path in an animation (dark green: not a link colour).
PATH_COLOR = 0x1B7F3B

_SERVER_START_TIMEOUT = 30.0  # s; a cold start imports tornado and zmq
_REPLY_TIMEOUT_MS = 20_000  # a static page is ~1 MB; a live server answers in milliseconds
_CLIP_FPS = 30.0  # meshcat keyframe times are in frames of the clip's rate
_MAX_FRAMES = 20_000  # the HTML grows ~2 kB per frame
_MAX_FIT_POSES = 1000  # poses sampled to frame an animation (the margin covers the rest)
_MAX_TRAIL = 5000  # points of a tip path drawn from a long recording
_FRAME_AXIS = 0.1  # m, length of the frame triads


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


def _trajectory(t: Any, q: Any, *, limit: bool = True) -> tuple[np.ndarray, np.ndarray]:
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
    if limit and t.size > _MAX_FRAMES:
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


def _framing(value: Any) -> str:
    if value not in FRAMINGS:
        raise PelicanError(
            f"framing must be one of {', '.join(map(repr, FRAMINGS))}, got {value!r}"
        )
    return str(value)


def pose_at(t: Any, q: Any, time: Any) -> np.ndarray:
    """The configuration of the trajectory ``q(t)`` (N, 2) at ``time`` (s), shape (2,).

    Linear between samples, as an animation plays; ``time`` must lie in ``[t[0], t[-1]]``.
    """
    t, q = _trajectory(t, q, limit=False)
    time = as_float_array("time", time)
    if time.ndim != 0:
        raise PelicanError(f"time must be one number (s), got shape {time.shape}")
    if not t[0] <= float(time) <= t[-1]:
        raise PelicanError(
            f"time {float(time):g} s is outside the trajectory, which runs from {t[0]:g} to "
            f"{t[-1]:g} s"
        )
    return np.array([np.interp(float(time), t, q[:, k]) for k in range(2)])


# --- framing: where the camera looks, and from how far ----------------------------------------


@dataclass(frozen=True)
class Camera:
    """A face-on camera (Fig. 5.2): the book-plane point ``center`` (x, y) it looks at, its
    ``distance`` in front of the book plane, m, and its vertical field of view ``fov``, deg."""

    center: tuple[float, float]
    distance: float
    fov: float = FIELD_OF_VIEW

    @property
    def half_height(self) -> float:
        """Half the height of the picture, measured in the book plane, m."""
        return self.distance * math.tan(math.radians(self.fov / 2))


def _usable_tan(aspect: float, fov: float) -> tuple[float, float]:
    """tan of the half-angles (vertical, horizontal) left for the subject after the margin."""
    tan = math.tan(math.radians(fov / 2)) / (1.0 + MARGIN)
    return tan, tan * aspect


def _round_up(distance: float) -> float:
    return math.ceil(distance * 1000.0 - 1e-6) / 1000.0  # to the millimetre, never nearer


def _shape_points(shape: Any) -> np.ndarray:
    """Points on a coal shape, in its own frame, whose extent is the shape's (to 0.5 %)."""
    ring = np.linspace(0.0, 2.0 * np.pi, 32, endpoint=False)
    c, s, z = np.cos(ring), np.sin(ring), np.zeros_like(ring)
    kind = type(shape).__name__
    if kind == "Sphere":
        r = shape.radius
        return r * np.concatenate([np.stack(v, -1) for v in ((c, s, z), (c, z, s), (z, c, s))])
    if kind == "Cylinder":
        r, h = shape.radius, shape.halfLength
        return np.concatenate([np.stack([r * c, r * s, z + e], -1) for e in (-h, h)])
    if kind == "Box":
        lo, hi = -np.asarray(shape.halfSide), np.asarray(shape.halfSide)
    else:
        shape.computeLocalAABB()
        lo, hi = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
    corners = np.array(np.meshgrid([0, 1], [0, 1], [0, 1])).reshape(3, -1).T
    return lo + corners * (hi - lo)


def _attached_points(
    model: pin.Model, geometry: pin.GeometryModel, frame_ids: list[int] | None
) -> dict[int, np.ndarray]:
    """Joint id -> (K, 3) points, in that joint's frame, bounding what is drawn on it: the
    shapes of ``geometry`` and, with ``frame_ids``, the triads of those frames."""
    found: dict[int, list[np.ndarray]] = {}
    for g in geometry.geometryObjects:
        m = g.placement
        found.setdefault(g.parentJoint, []).append(
            _shape_points(g.geometry) @ m.rotation.T + m.translation
        )
    for fid in frame_ids or ():
        frame = model.frames[fid]
        m = frame.placement
        triad = np.vstack([np.zeros(3), _FRAME_AXIS * np.eye(3)])
        found.setdefault(frame.parentJoint, []).append(triad @ m.rotation.T + m.translation)
    return {j: np.concatenate(v) for j, v in found.items()}


def _drawn_points(
    model: pin.Model, attached: dict[int, np.ndarray], poses: np.ndarray
) -> np.ndarray:
    """Book-frame points (M, 3) of everything drawn, at each of the poses (N, 2)."""
    import pinocchio as pin

    data = model.createData()
    out = []
    for q in poses:
        pin.forwardKinematics(model, data, q)
        for j, pts in attached.items():
            m = data.oMi[j]
            out.append(pts @ m.rotation.T + m.translation)
    return _frames.points_world_to_book(np.concatenate(out))


def _fit_camera(points: np.ndarray, aspect: float) -> Camera:
    """The nearest face-on camera that shows every book point (M, 3), centred on their box."""
    tan_v, tan_h = _usable_tan(aspect, FIT_FIELD_OF_VIEW)
    lo, hi = points[:, :2].min(0), points[:, :2].max(0)
    center = (lo + hi) / 2.0
    off = np.abs(points[:, :2] - center)
    depth = points[:, 2]  # towards the camera: nearer parts look larger
    distance = float(np.max(np.maximum(depth + off[:, 1] / tan_v, depth + off[:, 0] / tan_h)))
    return Camera((float(center[0]), float(center[1])), _round_up(distance), FIT_FIELD_OF_VIEW)


def _workspace_camera(model: pin.Model, attached: dict[int, np.ndarray], aspect: float) -> Camera:
    """The nearest camera centred on the shoulder that shows the arm in every pose.

    A point carried by joint ``j`` reaches at most ``reach[j]`` (the summed lengths of the
    links before ``j``: the arm stretched out) plus its distance from the joint's axis.
    """
    import pinocchio as pin

    data = model.createData()
    pin.forwardKinematics(model, data, np.zeros(model.nq))
    origins = _frames.points_world_to_book(np.array([m.translation for m in data.oMi]))
    reach = np.zeros(model.njoints)
    for j in range(1, model.njoints):
        parent = model.parents[j]
        reach[j] = reach[parent] + np.hypot(*(origins[j, :2] - origins[parent, :2]))
    tan = min(_usable_tan(aspect, FIELD_OF_VIEW))
    distance = 0.0
    for j, pts in attached.items():
        m = data.oMi[j]
        book = _frames.points_world_to_book(pts @ m.rotation.T + m.translation)
        radial = reach[j] + np.hypot(*(book[:, :2] - origins[j, :2]).T)
        distance = max(distance, float(np.max(book[:, 2] + radial / tan)))
    return Camera((0.0, 0.0), _round_up(distance))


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
        distance: camera distance from the book plane, m (face-on view, Fig. 5.2); None frames
            the whole workspace, centred on the shoulder (:meth:`frame`).
        open: open the viewer page in the default web browser.

    Example::

        with Viewer() as v:
            v.display([np.pi / 4, np.pi / 3])
            v.frame([np.pi / 4, np.pi / 3])  # the arm fills the picture
            page = v.static_html(controls=False)
    """

    def __init__(
        self,
        params: PelicanParams | None = None,
        *,
        zmq_url: str | None = None,
        frames: bool = False,
        collision: bool = False,
        distance: float | None = None,
        open: bool = False,
    ) -> None:
        if params is not None:
            check_params(params)
        frames, collision = _flag("frames", frames), _flag("collision", collision)
        if distance is not None:
            distance = _positive("distance", distance)
        open = _flag("open", open)
        import pinocchio as pin

        meshcat = _import_meshcat()
        from pinocchio.visualize import MeshcatVisualizer

        from .model import load

        robot = load(params=params)
        self.params = params
        self._robot = robot
        self._server: _Server | None = None
        self._closed = False
        self._camera: Camera | None = None
        self._shown = {"frames": False, "collision": False}
        self._path_points: np.ndarray | None = None  # book frame, (N, 3)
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
                self.set_options(frames=frames, collision=collision)
                if distance is None:
                    self.frame()
                else:
                    self.set_camera(distance)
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

    @property
    def camera(self) -> Camera:
        """Where the camera looks (book plane) and from how far."""
        assert self._camera is not None
        return self._camera

    def set_camera(
        self,
        distance: float = DEFAULT_DISTANCE,
        *,
        center: Any = (0.0, 0.0),
        fov: float = FIELD_OF_VIEW,
    ) -> None:
        """Face-on camera (Fig. 5.2): book ``x`` to the right, ``y`` up, looking at ``center``.

        ``distance`` in front of the book plane, m; ``fov`` the vertical field of view, deg.

        Hides meshcat's grid and axes and sets a neutral background. meshcat's camera sits in
        a frame rotated so that its ``z`` points out of the book plane (world ``-y``):
        ``position [0, 0, d]`` there puts it ``d`` metres in front of the world origin, looking
        at it; meshcat's orbit controls always aim there. So to look at another book point,
        the arm's node (``/meshcat/pelican``: the arm, its path and its frames) is shifted by
        ``-center`` instead. Draw your own objects under that node to keep them aligned.
        Commands are sent only for what changes.
        """
        distance = _positive("distance", distance)
        c = as_vectors("center", center)
        if c.ndim != 1:
            raise PelicanError(f"center must be one book-plane point (x, y) in m, got {c.shape}")
        fov = _positive("fov", fov)
        if not 1.0 <= fov <= 170.0:
            raise PelicanError(
                f"fov must be a vertical field of view in 1..170 degrees, got {fov!r}"
            )
        new = Camera((float(c[0]), float(c[1])), distance, fov)
        old = self._camera
        vis = self.meshcat
        with self._talking():
            if old is None:
                vis["/Grid"].set_property("visible", False)
                vis["/Axes"].set_property("visible", False)
                vis["/Background"].set_property("top_color", list(BACKGROUND[0]))
                vis["/Background"].set_property("bottom_color", list(BACKGROUND[1]))
                vis["/Cameras/default"].set_transform(np.eye(4))
            lens = vis["/Cameras/default/rotated/<object>"]
            if old is None or old.distance != new.distance:
                lens.set_property("position", [0.0, 0.0, distance])
            if (old is None and fov != FIELD_OF_VIEW) or (old and old.fov != fov):
                lens.set_property("fov", fov)
            if (old is None and new.center != (0.0, 0.0)) or (old and old.center != new.center):
                shift = np.eye(4)
                shift[:3, 3] = -_frames.points_book_to_world(c)
                vis[ROOT_NODE].set_transform(shift)
        self._camera = new

    def frame(self, q: Any = None, *, aspect: float = 4 / 3) -> Camera:
        """Aim the camera so that the arm fills a picture ``aspect`` (width / height) wide.

        ``q`` None: the whole workspace, centred on the shoulder (every pose fits), with
        meshcat's own lens. ``q`` one configuration (2,) or several (N, 2): just what is drawn
        at those poses (the shapes shown, the frame triads if shown, the tip's path if drawn),
        centred, through the narrower :data:`FIT_FIELD_OF_VIEW`. Returns the camera.
        """
        aspect = _positive("aspect", aspect)
        robot = self._robot
        geometry = robot.collision_model if self._shown["collision"] else robot.visual_model
        frame_ids = self._frame_ids if self._shown["frames"] else None
        attached = _attached_points(robot.model, geometry, frame_ids)
        if q is None:
            camera = _workspace_camera(robot.model, attached, aspect)
        else:
            poses = as_vectors("q", q).reshape(-1, 2)
            if len(poses) > _MAX_FIT_POSES:
                keep = np.unique(np.linspace(0, len(poses) - 1, _MAX_FIT_POSES).round().astype(int))
                poses = poses[keep]
            points = _drawn_points(robot.model, attached, poses)
            if self._path_points is not None:
                points = np.concatenate([points, self._path_points])
            camera = _fit_camera(points, aspect)
        self.set_camera(camera.distance, center=camera.center, fov=camera.fov)
        return camera

    def set_options(self, *, frames: bool | None = None, collision: bool | None = None) -> None:
        """Toggle the frame triads and the visual/collision geometry (None: leave as is)."""
        with self._talking():
            if frames is not None:
                frames = _flag("frames", frames)
                self.viz.displayFrames(frames, frame_ids=self._frame_ids, axis_length=_FRAME_AXIS)
                self._shown["frames"] = frames
            if collision is not None:
                collision = _flag("collision", collision)
                self.viz.displayCollisions(collision)
                self.viz.displayVisuals(not collision)
                self._shown["collision"] = collision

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
        world = self.tip_positions(q)
        line = mg.Line(
            mg.PointsGeometry(world.T.astype(np.float32)), mg.LineBasicMaterial(color=PATH_COLOR)
        )
        with self._talking():
            self.meshcat[f"{ROOT_NODE}/path"].set_object(line)
        self._path_points = _frames.points_world_to_book(world)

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

    def static_html(self, *, controls: bool = True) -> str:
        """The scene (and its animation, if any) as one self-contained HTML page.

        The page embeds meshcat's viewer script and every drawing command: it opens from disk
        or in a notebook ``<iframe srcdoc=...>`` with no server running. The commands run in
        the order they were given (:func:`in_order`). ``controls=False`` hides meshcat's
        control panel (the "Open Controls" bar, :func:`hide_controls`).
        """
        controls = _flag("controls", controls)
        with self._talking():
            page = in_order(self.meshcat.static_html())
        return page if controls else hide_controls(page)

    def export_html(self, path: str | os.PathLike[str], *, controls: bool = True) -> Path:
        """Write :meth:`static_html` to ``path`` (atomically) and return it as a ``Path``."""
        target = output_path(path, "HTML file")
        return write_text(target, self.static_html(controls=controls), "HTML file")

    def screenshot(
        self,
        path: str | os.PathLike[str],
        *,
        size: tuple[int, int] = (800, 600),
        controls: bool = False,
        chromium: str | None = None,
        timeout: float = 120.0,
    ) -> Path:
        """Photograph the scene as it stands and write a PNG (see :func:`screenshot`)."""
        import tempfile

        target = output_path(path, "PNG file")
        exe = _chromium(chromium)
        _size(size)
        with tempfile.TemporaryDirectory(prefix="pelican-page-") as tmp:
            page = Path(tmp) / "scene.html"
            page.write_text(self.static_html(controls=controls), encoding="utf-8")
            return screenshot(page, target, size=size, chromium=exe, timeout=timeout)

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


#: CSS that hides meshcat's control panel (a dat.GUI panel, the "Open Controls" bar).
_HIDE_CONTROLS = "<style>.dg { display: none !important; }</style>"


def hide_controls(page: str) -> str:
    """A static ``page`` with meshcat's control panel (the "Open Controls" bar) hidden."""
    if _HIDE_CONTROLS in page:
        return page
    head = page.find("</head>")
    if head < 0:
        return _HIDE_CONTROLS + page
    return page[:head] + _HIDE_CONTROLS + page[head:]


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


def _content(
    t: Any, q: Any, time: Any, trail: Any, *, picture: bool
) -> tuple[np.ndarray | None, tuple[np.ndarray, np.ndarray] | None, np.ndarray | None]:
    """(still pose, animation (t, q), tip path) for the arguments of export_html / picture."""
    trail = _flag("trail", trail)
    if t is None:
        if time is not None:
            raise PelicanError("time needs a trajectory: give t (N,) and q of shape (N, 2)")
        return _pose(np.zeros(2) if q is None else q), None, None
    if q is None:
        raise PelicanError("q is required with t: give q of shape (N, 2), one row per time")
    if time is None and not picture:
        t, q = _trajectory(t, q)
        return None, (t, q), q if trail else None
    t, q = _trajectory(t, q, limit=False)  # a still: no keyframes, any length
    pose = pose_at(t, q, t[-1] if time is None else time)
    return pose, None, _decimate(q) if trail else None


def _decimate(q: np.ndarray, n: int = _MAX_TRAIL) -> np.ndarray:
    """At most ``n`` rows of ``q``, evenly spread, the first and the last kept."""
    if len(q) <= n:
        return q
    return q[np.unique(np.linspace(0, len(q) - 1, n).round().astype(int))]


def _resample(t: np.ndarray, q: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """``q(t)`` at ``fps`` samples per second (linear), or as it is if sampled more coarsely."""
    step = 1.0 / fps
    if len(t) < 2 or np.min(np.diff(t)) >= step * (1.0 - 1e-9):
        return t, q
    times = np.arange(t[0], t[-1], step)
    if t[-1] - times[-1] > 1e-9 * step:
        times = np.append(times, t[-1])
    if len(times) < 2:
        times = np.array([t[0], t[-1]])
    return times, np.stack([np.interp(times, t, q[:, k]) for k in range(2)], -1)


def _page_options(
    params: Any,
    frames: Any,
    collision: Any,
    framing: Any,
    aspect: Any,
    distance: Any,
    controls: Any,
) -> dict[str, Any]:
    """The drawing options, checked before any server starts."""
    if params is not None:
        check_params(params)
    return {
        "params": params,
        "frames": _flag("frames", frames),
        "collision": _flag("collision", collision),
        "framing": _framing(framing),
        "aspect": _positive("aspect", aspect),
        "distance": None if distance is None else _positive("distance", distance),
        "controls": _flag("controls", controls),
    }


def _page(
    *,
    still: np.ndarray | None = None,
    anim: tuple[np.ndarray, np.ndarray] | None = None,
    trail: np.ndarray | None = None,
    progress: bool = False,
    params: PelicanParams | None,
    frames: bool,
    collision: bool,
    framing: str,
    aspect: float,
    distance: float | None,
    controls: bool,
) -> str:
    """Draw a pose (or an animation) in a private viewer, frame it, and return the page."""
    say = print if progress else (lambda *a, **k: None)
    say(f"starting a meshcat server on {LOOPBACK} ...", file=sys.stderr, flush=True)
    with Viewer(params, frames=frames, collision=collision) as viewer:
        if trail is not None:
            viewer.draw_path(trail)
        if anim is not None:
            viewer.animate(*anim, path=False, progress=progress)
            shown = anim[1]
        else:
            viewer.display(still)
            shown = still
        camera = viewer.frame(shown if framing == "fit" else None, aspect=aspect)
        if distance is not None:
            viewer.set_camera(distance, center=camera.center, fov=camera.fov)
        say("packing the scene into one page ...", file=sys.stderr, flush=True)
        page = viewer.static_html(controls=controls)
    say("meshcat server stopped", file=sys.stderr, flush=True)
    return page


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
        trail: with ``t``, draw the tip's path as a line.
        framing: ``"workspace"``, the whole disc the arm can reach, centred on the shoulder; or
            ``"fit"``, just what is drawn (every pose of an animation), centred.
        aspect: width / height of the window the page will be seen in (for the framing).
        distance: camera distance from the book plane, m, instead of the framing's.
        controls: False hides meshcat's control panel ("Open Controls").
        progress: show progress bars on stderr (the command line does).

    A private server runs while the page is built and is stopped before this returns; the
    page opens from disk with no server.
    """
    target = output_path(path, "HTML file")
    options = _page_options(params, frames, collision, framing, aspect, distance, controls)
    still, anim, path_q = _content(t, q, time, trail, picture=False)
    page = _page(still=still, anim=anim, trail=path_q, progress=progress, **options)
    return write_text(target, page, "HTML file")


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
    this returns) and photographed by headless Chromium (:func:`screenshot`); other arguments
    as for :func:`export_html`. The folder of ``path`` and Chromium are checked first.
    """
    import tempfile

    target = output_path(path, "PNG file")
    exe = _chromium(chromium)
    size = _size(size)
    timeout = _positive("timeout", timeout)
    options = _page_options(
        params, frames, collision, framing, size[0] / size[1], distance, controls
    )
    still, _, path_q = _content(t, q, time, trail, picture=True)
    page = _page(still=still, trail=path_q, progress=progress, **options)
    with tempfile.TemporaryDirectory(prefix="pelican-picture-") as tmp:
        html = Path(tmp) / "pelican.html"
        html.write_text(page, encoding="utf-8")
        png = _render(exe, html, size, 5000, timeout)
    return write_bytes(target, png, "PNG file")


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


def _chromium(chromium: str | None) -> str:
    exe = chromium or find_chromium()
    if exe is None:
        raise PelicanError(
            f"no Chromium found on PATH (tried {', '.join(CHROMIUM_NAMES)}); install one, "
            "e.g. `apt-get install chromium` (Debian; `make browser` does it)"
        )
    return exe


def _size(size: Any) -> tuple[int, int]:
    if (
        not isinstance(size, tuple)
        or len(size) != 2
        or not all(
            isinstance(v, (int, np.integer)) and not isinstance(v, bool) and 16 <= v <= 8192
            for v in size
        )
    ):
        raise PelicanError(
            f"size must be a (width, height) tuple of ints in 16..8192, got {size!r}"
        )
    return int(size[0]), int(size[1])


def _render(exe: str, page: Path, size: tuple[int, int], budget_ms: int, timeout: float) -> bytes:
    """The PNG bytes of ``page`` drawn by headless Chromium (see :func:`screenshot`)."""
    import signal
    import tempfile

    with tempfile.TemporaryDirectory(prefix="pelican-chromium-") as tmp:
        shot = Path(tmp) / "shot.png"
        cmd = [
            exe,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--no-first-run",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={Path(tmp) / 'profile'}",
            f"--window-size={size[0]},{size[1]}",
            f"--virtual-time-budget={budget_ms}",
            f"--screenshot={shot}",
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
        if proc.returncode != 0 or not shot.is_file():
            tail = "\n".join(err.decode("utf-8", "replace").strip().splitlines()[-5:])
            raise PelicanError(f"Chromium failed (exit code {proc.returncode}): {tail}")
        return shot.read_bytes()


def screenshot(
    html_path: str | os.PathLike[str],
    png_path: str | os.PathLike[str],
    *,
    size: tuple[int, int] = (800, 600),
    budget_ms: int = 5000,
    timeout: float = 120.0,
    chromium: str | None = None,
    controls: bool = True,
) -> Path:
    """Render a page written by :func:`export_html` in headless Chromium and save a PNG.

    Chromium runs with a fresh temporary profile, no network services, software WebGL, and
    ``budget_ms`` of virtual time for the page to draw; it is killed (its whole process group)
    after ``timeout`` seconds. The PNG is written atomically; ``controls=False`` hides meshcat's
    control panel (in a copy of the page). The sandbox is off (``--no-sandbox``) so that it
    runs as root in containers: render only pages you wrote yourself.
    """
    import tempfile

    exe = _chromium(chromium)
    page = Path(html_path).resolve() if isinstance(html_path, (str, os.PathLike)) else None
    if page is None or not page.is_file():
        raise PelicanError(f"html_path must be an existing HTML file, got {html_path!r}")
    target = output_path(png_path, "PNG file")
    size = _size(size)
    if isinstance(budget_ms, bool) or not isinstance(budget_ms, int) or budget_ms < 0:
        raise PelicanError(f"budget_ms must be an integer >= 0, got {budget_ms!r}")
    timeout = _positive("timeout", timeout)
    if _flag("controls", controls):
        return write_bytes(target, _render(exe, page, size, budget_ms, timeout), "PNG file")
    with tempfile.TemporaryDirectory(prefix="pelican-page-") as tmp:
        copy = Path(tmp) / page.name
        copy.write_text(hide_controls(page.read_text(encoding="utf-8")), encoding="utf-8")
        png = _render(exe, copy, size, budget_ms, timeout)
    return write_bytes(target, png, "PNG file")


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


def _recording(path: str, run: int | None) -> tuple[np.ndarray, np.ndarray, PelicanParams | None]:
    """(t, q, params) of one run of a simulation saved by ``pelican-pin simulate --out``."""
    from .params import PELICAN
    from .sim import SimResult

    result = SimResult.load_npz(path)
    t, q = np.asarray(result.t, dtype=float), np.asarray(result.q, dtype=float)
    batch = q.shape[1:-1]
    if batch:
        runs = int(np.prod(batch))
        if run is None or not 0 <= run < runs:
            raise PelicanError(
                f"{path} holds a batch of {runs} runs (shape {batch}); choose one with "
                f"--run K, 0 <= K < {runs}" + ("" if run is None else f" (got {run})")
            )
        q = q.reshape(len(t), runs, 2)[:, run]
    elif run not in (None, 0):
        raise PelicanError(f"{path} holds a single run; --run {run} does not exist")
    return t, q, None if result.params == PELICAN else result.params


def _cut(t: np.ndarray, q: np.ndarray, t_final: float | None) -> tuple[np.ndarray, np.ndarray]:
    """The recording up to ``t[0] + t_final`` (all of it when None)."""
    if t_final is None:
        return t, q
    keep = t <= t[0] + _positive("--t-final", t_final) * (1 + 1e-12)
    if keep.sum() < 2:
        raise PelicanError(f"--t-final {t_final:g} s keeps fewer than 2 samples of the recording")
    return t[keep], q[keep]


def _animate_command(args: argparse.Namespace) -> int:
    target = output_path(args.out, "HTML file")  # first: a bad --out fails before the work
    fps = _positive("--fps", args.fps)
    options = _page_options(
        None, args.frames, args.collision, args.framing, 4 / 3, None, not args.no_controls
    )
    if args.source is not None:
        t, q, options["params"] = _recording(args.source, args.run)
        t, q = _cut(t, q, args.t_final)
        trail = None if args.no_path else _decimate(q)
        t, q = _resample(t, q, fps)
        if len(t) > _MAX_FRAMES:
            raise PelicanError(
                f"{len(t)} frames at --fps {fps:g}; at most {_MAX_FRAMES}: lower --fps or "
                "give --t-final"
            )
        what = args.source
    else:
        if args.run is not None:
            raise PelicanError("--run selects a run of a saved simulation: give --from too")
        t_final = _positive("--t-final", 10.0 if args.t_final is None else args.t_final)
        n = max(2, round(t_final * fps) + 1)
        if n > _MAX_FRAMES:
            raise PelicanError(
                f"--t-final {t_final:g} s at --fps {fps:g} makes {n} frames; at most {_MAX_FRAMES}"
            )
        from .trajectory import reference

        t = np.linspace(0.0, t_final, n)
        q = reference(t)[0]
        trail = None if args.no_path else q
        what = "the reference (5.7)"
    t, q = _trajectory(t, q)
    print(f"animating {what}: {len(t)} frames over {t[-1] - t[0]:g} s", file=sys.stderr)
    page = _page(anim=(t, q), trail=trail, progress=True, **options)
    out = write_text(target, page, "HTML file")
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB); open it in a web browser")
    return 0


_PICTURE_RATE = 100.0  # samples per second of the reference's path in a picture


def _picture_command(args: argparse.Namespace) -> int:
    target = output_path(args.out, "PNG file")  # first: a bad --out fails before the work
    size = _size(tuple(args.size))
    trajectory = args.reference or args.source is not None
    if not trajectory and (args.time, args.t_final, args.run) != (None, None, None):
        raise PelicanError("--time, --t-final and --run need a trajectory: --reference or --from")
    if args.reference and args.run is not None:
        raise PelicanError(
            "--run selects a run of a saved simulation: give --from, not --reference"
        )
    options = {
        "frames": args.frames,
        "collision": args.collision,
        "trail": not args.no_path,
        "framing": args.framing,
        "size": size,
        "controls": args.controls,
        "chromium": _chromium(None),
        "progress": True,
    }
    if args.source is not None:
        t, q, params = _recording(args.source, args.run)
        t, q = _cut(t, q, args.t_final)
        out = picture(target, t, q, time=args.time, params=params, **options)
    elif args.reference:
        from .trajectory import reference

        t_final = _positive("--t-final", 10.0 if args.t_final is None else args.t_final)
        t = np.linspace(0.0, t_final, max(2, round(t_final * _PICTURE_RATE) + 1))
        if args.time is not None and 0.0 <= args.time <= t_final:
            t = np.union1d(t, [args.time])  # a sample at that very time: the pose is (5.7)'s
        out = picture(target, t, reference(t)[0], time=args.time, **options)
    else:
        out = picture(target, q=args.q, **options)
    print(f"wrote {out} ({size[0]} x {size[1]} px)")
    return 0


def _add_look_options(p: argparse.ArgumentParser, framing: str) -> None:
    p.add_argument("--frames", action="store_true", help="draw the base_link and tip frames")
    p.add_argument("--collision", action="store_true", help="show the collision geometry")
    p.add_argument("--no-path", action="store_true", help="do not draw the tip's path")
    p.add_argument(
        "--framing",
        choices=FRAMINGS,
        default=framing,
        help="'workspace': the whole reachable disc, centred on the shoulder; 'fit': just what "
        f"is drawn, so that the arm fills the picture (default {framing})",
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
        help="duration, s (default: 10 for the reference, all of a saved simulation)",
    )


def register_cli(subparsers: Any) -> None:
    """Add ``pelican-pin view``, ``pelican-pin animate`` and ``pelican-pin picture``."""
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
        "animate",
        help="write the reference trajectory (5.7), or a saved simulation, as a self-contained "
        "HTML animation",
    )
    a.add_argument("--out", required=True, help="HTML file to write, e.g. pelican.html")
    _add_source_options(a)
    a.add_argument("--fps", type=float, default=30.0, help="samples per second (default 30)")
    _add_look_options(a, "workspace")
    a.add_argument(
        "--no-controls", action="store_true", help="hide meshcat's control panel in the page"
    )
    a.set_defaults(func=_animate_command)

    c = subparsers.add_parser(
        "picture",
        help="write a PNG of a pose, or of the reference (5.7) or a saved simulation at a time "
        "(needs Chromium)",
    )
    c.add_argument("--out", required=True, help="PNG file to write, e.g. arm.png")
    source = c.add_mutually_exclusive_group()
    source.add_argument(
        "--q",
        nargs=2,
        type=float,
        default=[0.0, 0.0],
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
    c.add_argument("--controls", action="store_true", help="show meshcat's control panel")
    c.set_defaults(func=_picture_command)


def _at_exit() -> None:
    shutdown()
    _stop_all_servers()


atexit.register(_at_exit)
