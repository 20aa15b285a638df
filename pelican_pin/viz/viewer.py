"""The Pelican in a meshcat scene: pose, camera, tip path, animation, and the page it makes.

A :class:`Viewer` either starts its own meshcat server (:class:`~pelican_pin.viz.server.Server`,
on 127.0.0.1 only) or attaches to a running one (``zmq_url=``, which it then leaves running). A
server it started is stopped by :meth:`Viewer.close`, by leaving a ``with`` block, when the
viewer is garbage-collected, and at interpreter exit.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
import weakref
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import frames as _frames
from .._interrupts import held
from .._io import output_path, write_text
from .._validate import as_vectors, count, flag, params_or_book, positive
from ..errors import PelicanError
from ..params import PELICAN, PelicanParams
from . import framing
from . import screenshots as _shots
from .framing import DEFAULT_DISTANCE, FIELD_OF_VIEW, FRAME_AXIS, Camera
from .inputs import densify, pose, trajectory
from .page import hide_controls, in_order
from .server import Server, ask_web_url

if TYPE_CHECKING:
    from pinocchio.visualize import MeshcatVisualizer

__all__ = ["BACKGROUND", "FRAME_NAMES", "PATH_COLOR", "ROOT_NODE", "Viewer"]

#: Name of the robot's node in the meshcat scene (``/meshcat/pelican/visuals/link1_0`` ...).
ROOT_NODE = "pelican"
#: Frames drawn as triads on request: the book frame and the end effector.
FRAME_NAMES = ("base_link", "tip")
#: Background gradient, top and bottom (neutral greys: the link colours stand out by hue).
BACKGROUND = ((1.0, 1.0, 1.0), (0.78, 0.78, 0.78))
#: Colour of the tip's path (dark green: not a link colour).
PATH_COLOR = 0x1B7F3B

_REPLY_TIMEOUT_MS = 20_000  # a static page is ~1 MB; a live server answers in milliseconds
_CLIP_FPS = 30.0  # meshcat keyframe times are in frames of the clip's rate


def _import_meshcat() -> Any:
    import warnings

    with warnings.catch_warnings():
        # meshcat 0.3 imports zmq.eventloop.ioloop, deprecated since pyzmq 17: not ours to fix.
        warnings.filterwarnings("ignore", category=DeprecationWarning, module="meshcat")
        import meshcat
        import meshcat.servers.zmqserver
    return meshcat


def _release(window: Any, server: Server | None) -> None:
    with contextlib.suppress(Exception):
        window.zmq_socket.close(linger=0)
    if server is not None:
        server.stop()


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
        *,
        params: PelicanParams | None = None,
        zmq_url: str | None = None,
        frames: bool = False,
        collision: bool = False,
        distance: float | None = None,
        open: bool = False,
    ) -> None:
        self.params: PelicanParams = params_or_book(params)
        frames, collision = flag("frames", frames), flag("collision", collision)
        if distance is not None:
            distance = positive("distance", distance)
        open = flag("open", open)
        meshcat = _import_meshcat()
        with held():  # its `try: import coal / except:` would swallow a Ctrl-C
            from pinocchio.visualize import MeshcatVisualizer

        from ..model import load

        robot = load(params=None if self.params == PELICAN else self.params)
        self._robot = robot
        self._server: Server | None = None
        self._closed = False
        self._camera: Camera | None = None
        self._shown = {"frames": False, "collision": False}
        self._trail_points: np.ndarray | None = None  # book frame, (N, 3)
        self._clip = False  # an animation clip is set (a still replaces it)
        self._q = np.zeros(2)  # the pose shown (the frame triads are placed at it)
        self._trail_is_clip = False  # the tip's path was drawn by animate() (and goes with it)
        if zmq_url is None:
            self._server = Server()
            zmq_url = self._server.zmq_url
        window = None
        try:
            self._web_url = ask_web_url(zmq_url)
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
                vis = meshcat.Visualizer(zmq_url=zmq_url)
            window = vis.window
            self._finalizer = weakref.finalize(self, _release, window, self._server)
            self._tune_socket(window)
            self.zmq_url: str = zmq_url
            self.meshcat: Any = vis
            viz = MeshcatVisualizer(robot.model, robot.collision_model, robot.visual_model)
            with self._talking():
                viz.initViewer(viewer=vis)
                viz.loadViewerModel(rootNodeName=ROOT_NODE)
                if self._server is None:  # attached: the scene may hold another's clip and path
                    self._clip = True
                    self.meshcat[f"{ROOT_NODE}/path"].delete()
                self._frame_ids = [robot.model.getFrameId(name) for name in FRAME_NAMES]
                self.viz: MeshcatVisualizer = viz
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
        if self._server is not None and not self._server.alive():  # (else a 20 s wait)
            raise PelicanError(
                f"the meshcat server this viewer started (pid {self._server.pid}) has stopped; "
                "close this viewer and create a new one"
            )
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
        """True once :meth:`close` ran (or the viewer failed to start)."""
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
        distance = positive("distance", distance)
        c = as_vectors("center", center)
        if c.ndim != 1:
            raise PelicanError(f"center must be one book-plane point (x, y) in m, got {c.shape}")
        fov = positive("fov", fov)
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
            # the first time, everything: an attached viewer's scene holds another's lens
            if old is None or old.fov != fov:
                lens.set_property("fov", fov)
            if old is None or old.center != new.center:
                shift = np.eye(4)
                shift[:3, 3] = -_frames.points_book_to_world(c)
                vis[ROOT_NODE].set_transform(shift)
        self._camera = new

    def frame(self, q: Any = None, *, aspect: float = 4 / 3) -> Camera:
        """Aim the camera so that the arm fills a picture ``aspect`` (width / height) wide.

        ``q`` None: the whole workspace, centred on the shoulder (every pose fits), with
        meshcat's own lens. ``q`` one configuration (2,) or several (N, 2): just what is drawn
        at those poses (the shapes shown, the frame triads if shown, the tip's path if drawn),
        centred, through the narrower :data:`~pelican_pin.viz.framing.FIT_FIELD_OF_VIEW`.
        Returns the camera.
        """
        aspect = framing.check_aspect(aspect)
        robot = self._robot
        geometry = robot.collision_model if self._shown["collision"] else robot.visual_model
        frame_ids = self._frame_ids if self._shown["frames"] else None
        attached = framing.attached_points(robot.model, geometry, frame_ids)
        if q is None:
            camera = framing.workspace_camera(robot.model, attached, aspect)
        else:
            poses = as_vectors("q", q).reshape(-1, 2)
            if not len(poses):
                raise PelicanError("q must hold at least one configuration to frame, got none")
            points = framing.drawn_points(robot.model, attached, poses, aspect)
            if self._trail_points is not None:
                points = np.concatenate([points, self._trail_points])
            camera = framing.fit_camera(points, aspect)
        self.set_camera(camera.distance, center=camera.center, fov=camera.fov)
        return camera

    def set_options(self, *, frames: bool | None = None, collision: bool | None = None) -> None:
        """Toggle the frame triads and the visual/collision geometry (None: leave as is)."""
        with self._talking():
            if frames is not None:
                frames = flag("frames", frames)
                self.viz.displayFrames(frames, frame_ids=self._frame_ids, axis_length=FRAME_AXIS)
                self._shown["frames"] = frames
                if frames:  # Pinocchio makes the triads at the origin: place them at the pose
                    self.viz.display(self._q)
            if collision is not None:
                collision = flag("collision", collision)
                self.viz.displayCollisions(collision)
                self.viz.displayVisuals(not collision)
                self._shown["collision"] = collision

    def display(self, q: Any) -> None:
        """Place the arm at configuration ``q = [q1, q2]`` (rad, book convention).

        A still replaces an animation: its clip, and the tip's path it drew, are removed (a
        path drawn by :meth:`draw_path` stays)."""
        q = pose(q)
        with self._talking():
            self._stop_clip()
            self.viz.display(q)
            self._q = q

    def _stop_clip(self) -> None:
        """Remove the animation clip, if any, and the tip's path :meth:`animate` drew."""
        if self._clip:
            from meshcat.animation import Animation

            self.meshcat.set_animation(Animation(default_framerate=_CLIP_FPS), play=False)
            self._clip = False
        if self._trail_is_clip:
            self.meshcat[f"{ROOT_NODE}/path"].delete()
            self._trail_points, self._trail_is_clip = None, False

    show = display

    def tip_positions(self, q: Any) -> np.ndarray:
        """World positions of the ``tip`` frame for configurations ``q`` (N, 2), shape (N, 3)."""
        from .. import pin_face

        book = pin_face.fk(as_vectors("q", q).reshape(-1, 2), model=self._robot.model)
        return _frames.points_book_to_world(book)

    def draw_path(self, q: Any) -> None:
        """Draw the tip's path through configurations ``q`` (N, 2) as a line."""
        import meshcat.geometry as mg

        world = self.tip_positions(q)
        line = mg.Line(
            mg.PointsGeometry(world.T.astype(np.float32)), mg.LineBasicMaterial(color=PATH_COLOR)
        )
        with self._talking():
            self.meshcat[f"{ROOT_NODE}/path"].set_object(line)
        self._trail_points = _frames.points_world_to_book(world)
        self._trail_is_clip = False

    def animate(
        self,
        t: Any,
        q: Any,
        *,
        trail: bool = True,
        play: bool = True,
        repetitions: int = 1,
        progress: bool = False,
    ) -> None:
        """Animate the trajectory ``q(t)`` (N, 2) in real time; ``trail`` draws the tip's path.

        The animation starts at ``t[0]``; between samples the arm moves linearly in joint
        space (keyframes at most :data:`~pelican_pin.viz.inputs.KEYFRAME_STEP` apart in each
        joint are added, :func:`~pelican_pin.viz.inputs.densify`: meshcat interpolates each
        link's placement on its own). ``progress`` shows a tqdm bar (on stderr) while the
        keyframes are built.
        """
        from meshcat.animation import Animation

        t, q = trajectory(t, q)
        trail, play = flag("trail", trail), flag("play", play)
        repetitions = count("repetitions", repetitions, 1)
        t, q = densify(t, q)
        with self._talking():
            self._stop_clip()
            if trail:
                self.draw_path(q)
                self._trail_is_clip = True
            self.viz.display(q[0])
            self._q = q[-1]  # where the clip ends
            animation = Animation(default_framerate=_CLIP_FPS)
            live = self.viz.viewer
            frames = (t - t[0]) * _CLIP_FPS
            steps: Any = range(len(t))
            if flag("progress", progress):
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
            live.set_animation(animation, play=play, repetitions=repetitions)
            self._clip = True

    def static_html(self, *, controls: bool = True) -> str:
        """The scene (and its animation, if any) as one self-contained HTML page.

        The page embeds meshcat's viewer script and every drawing command: it opens from disk
        or in a notebook ``<iframe srcdoc=...>`` with no server running. The commands run in
        the order they were given. ``controls=False`` hides meshcat's control panel (the
        "Open Controls" bar).
        """
        controls = flag("controls", controls)
        with self._talking():
            page = in_order(self.meshcat.static_html())
        return page if controls else hide_controls(page)

    def export_html(self, path: str | os.PathLike[str], *, controls: bool = True) -> Path:
        """Write :meth:`static_html` to ``path`` (atomically) and return it as a ``Path``."""
        target = output_path(path, "HTML file", (".html", ".htm"))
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
        """Photograph the scene as it stands and write a PNG (see
        :func:`~pelican_pin.viz.screenshot`)."""
        if self._closed:  # (before Chromium is looked for: that is not what is wrong)
            raise PelicanError("this viewer is closed; create a new Viewer")
        target = output_path(path, "PNG file", (".png",))
        exe = _shots.chromium_path(chromium)
        _shots.window_size(size)
        with tempfile.TemporaryDirectory(prefix="pelican-page-") as tmp:
            page = Path(tmp) / "scene.html"
            page.write_text(self.static_html(controls=controls), encoding="utf-8")
            return _shots.screenshot(page, target, size=size, chromium=exe, timeout=timeout)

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
