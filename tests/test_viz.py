"""pelican_pin.viz: exported pages, the live viewer's server, the CLI, bad input.

A page written by ``export_html`` is decoded back into meshcat's drawing commands (base64
msgpack blobs), so the tests check what the page will draw -- object names, colours and
placements against the book's kinematics (5.1) -- not merely that some text is present.
"""

from __future__ import annotations

import base64
import math
import os
import queue
import re
import signal
import socket
import subprocess
import sys
import textwrap
import threading
import time
import urllib.request

import numpy as np
import psutil
import pytest
import umsgpack  # meshcat's own dependency: decodes the page's drawing commands

import book
from pelican_pin import PelicanError, PelicanParams, viz
from pelican_pin.cli import main
from pelican_pin.urdf import COLORS, GEOMETRY

VISUALS = ("base_link_0", "link1_0", "link2_0", "link2_1", "tip_0")  # Pinocchio: <link>_<index>
Q = np.array([math.pi / 4, math.pi / 3])
BLOB = re.compile(r'pelicanCommand\("([A-Za-z0-9+/=]+)"\)')


def commands(page: str) -> list[dict]:
    """meshcat's drawing commands embedded in a static page, in order."""
    return [umsgpack.unpackb(base64.b64decode(b)) for b in BLOB.findall(page)]


def last_transform(cmds: list[dict], path: str) -> np.ndarray:
    mats = [c["matrix"] for c in cmds if c["type"] == "set_transform" and c["path"] == path]
    assert mats, f"no placement of {path}"
    return np.array(mats[-1], dtype=float).reshape(4, 4).T  # three.js: column-major


def visible(cmds: list[dict], path: str) -> bool:
    values = [
        c["value"]
        for c in cmds
        if c["type"] == "set_property" and c["path"] == path and c["property"] == "visible"
    ]
    assert values, f"no visibility set on {path}"
    return bool(values[-1])


def camera_of(cmds: list[dict]) -> tuple[np.ndarray, float, float]:
    """(book-plane point looked at, distance from the plane, vertical field of view in deg).

    meshcat's camera looks at the world origin from ``position [0, 0, d]`` in its rotated
    frame; a look at another point is a shift of the arm's node by minus that point.
    """

    def last(prop: str, default):
        values = [
            c["value"]
            for c in cmds
            if c["type"] == "set_property"
            and c["path"] == "/Cameras/default/rotated/<object>"
            and c["property"] == prop
        ]
        return values[-1] if values else default

    shifts = [c for c in cmds if c["type"] == "set_transform" and c["path"] == "/meshcat/pelican"]
    shift = last_transform(cmds, "/meshcat/pelican") if shifts else np.eye(4)
    assert np.allclose(shift[:3, :3], np.eye(3)) and shift[1, 3] == 0.0  # in the book plane
    center = -shift[[0, 2], 3]  # world (x, z) is book (x, y)
    position = last("position", None)
    assert position is not None and position[:2] == [0.0, 0.0]
    return center, float(position[2]), float(last("fov", 75.0))


def arm_box(q: np.ndarray, l1: float = book.L1, l2: float = book.L2) -> np.ndarray:
    """Book-plane box [xmin, xmax, ymin, ymax] of the drawn arm at q: motors, bars, tip ball."""
    g = GEOMETRY
    elbow, tip = book_point(q, l1)[[0, 2]], book_point(q, l1, l2)[[0, 2]]
    discs = [
        (np.zeros(2), g["shoulder_motor_radius"]),
        (elbow, g["elbow_motor_radius"]),
        (tip, g["tip_radius"]),
    ]
    lo = np.min([c - r for c, r in discs], 0)
    hi = np.max([c + r for c, r in discs], 0)
    return np.array([lo[0], hi[0], lo[1], hi[1]])


def book_point(q: np.ndarray, along1: float, along2: float = 0.0) -> np.ndarray:
    """World position of a point ``along1`` down link 1 (or ``along2`` down link 2), book (5.1).

    The book plane is the world ``x-z`` plane (base_link rotated +π/2 about world x):
    book ``(x, y)`` is world ``(x, 0, y)``.
    """
    q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
    x = along1 * np.sin(q1) + along2 * np.sin(q12)
    y = -along1 * np.cos(q1) - along2 * np.cos(q12)
    return np.stack([x, np.zeros_like(x), y], -1)


def rgb_int(name: str) -> int:
    r, g, b, _ = COLORS[name]
    return int(r * 255) * 65536 + int(g * 255) * 256 + int(b * 255)


def our_servers() -> list[psutil.Process]:
    """meshcat servers started (directly or not) by this test process."""
    found = []
    for child in psutil.Process().children(recursive=True):
        try:
            if any("_serve_loopback" in part for part in child.cmdline()):
                found.append(child)
        except psutil.NoSuchProcess:
            continue
    return found


def listening_ports() -> set[int]:
    return {c.laddr.port for c in psutil.net_connections(kind="inet") if c.status == "LISTEN"}


def port_of(url: str) -> int:
    return int(re.search(r":(\d+)", url.split("//", 1)[1]).group(1))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(autouse=True)
def no_server_left():
    yield
    viz.shutdown()
    left = our_servers()
    assert not left, f"meshcat servers left running: {[p.pid for p in left]}"


# --- exported pages ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def still_page(tmp_path_factory) -> str:
    out = viz.export_html(tmp_path_factory.mktemp("viz") / "still.html", q=Q)
    return out.read_text(encoding="utf-8")


def test_static_page_is_self_contained(still_page):
    assert still_page.lstrip().lower().startswith("<!doctype html>")
    # No external script, stylesheet or fetch: everything is inline or a data: URL.
    assert not re.search(r"<script[^>]+src=", still_page, re.I)
    assert not re.search(r"<link[^>]+href=", still_page, re.I)
    assert not re.findall(r'fetch\("([a-z]+):', still_page)  # commands run inline, in order
    assert commands(still_page)
    assert "new MeshCat.Viewer" in still_page  # the viewer script is embedded, not linked
    assert len(still_page) > 500_000  # meshcat's bundled three.js (~0.85 MB) is in the page


def _meshcat_page(payloads: list[bytes]) -> str:
    """A page in meshcat's export form: one fetch per command."""
    fetches = "".join(
        f'fetch("data:application/octet-binary;base64,{base64.b64encode(p).decode()}")\n'
        "    .then(res => res.arrayBuffer())\n"
        "    .then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));\n"
        for p in payloads
    )
    return f"<script>var viewer = new MeshCat.Viewer(x);\n{fetches}</script>"


def test_commands_run_in_the_order_given():
    """meshcat's fetches settle in any order (in headless Chromium an 800 kB mesh was seen
    to land after a later placement); the page runs them synchronously, in order."""
    payloads = [umsgpack.packb({"type": "set_transform", "k": k}) for k in range(5)]
    page = viz.in_order(_meshcat_page(payloads))
    assert "fetch(" not in page and page.count("function pelicanCommand(") == 1
    assert [c["k"] for c in commands(page)] == list(range(5))
    assert page.index("function pelicanCommand(") < page.index('pelicanCommand("')
    assert viz.in_order("<p>no commands</p>") == "<p>no commands</p>"
    other = _meshcat_page(payloads[:1]).replace("res.arrayBuffer()", "res.blob()")
    with pytest.raises(PelicanError, match="command fetches of an unknown form"):
        viz.in_order(other)


def test_static_page_holds_the_geometry_in_colour(still_page):
    cmds = commands(still_page)
    objects = {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}
    for name in VISUALS:
        assert f"/meshcat/pelican/visuals/{name}" in objects
        assert f"/meshcat/pelican/collisions/{name}" in objects

    def colour(name: str) -> int:
        return objects[f"/meshcat/pelican/visuals/{name}"]["materials"][0]["color"]

    assert colour("link1_0") == rgb_int("link1")
    assert colour("link2_1") == rgb_int("link2")  # link2_0 is the elbow motor
    assert colour("link2_0") == rgb_int("motor")
    assert colour("tip_0") == rgb_int("tip")
    assert visible(cmds, "/meshcat/pelican/visuals")
    assert not visible(cmds, "/meshcat/pelican/collisions")
    assert not visible(cmds, "/meshcat/pelican/frames")


def test_static_page_places_the_arm_at_q(still_page):
    cmds = commands(still_page)
    # Placements are computed in float64 and sent as doubles: agreement to ~1e-15 m;
    # 1e-12 leaves room for summation order.
    tol = 1e-12
    link1 = last_transform(cmds, "/meshcat/pelican/visuals/link1_0")
    assert np.allclose(link1[:3, 3], book_point(Q, book.L1 / 2), atol=tol)
    bar2 = last_transform(cmds, "/meshcat/pelican/visuals/link2_1")
    assert np.allclose(bar2[:3, 3], book_point(Q, book.L1, book.L2 / 2), atol=tol)
    tip = last_transform(cmds, "/meshcat/pelican/visuals/tip_0")
    assert np.allclose(tip[:3, 3], book_point(Q, book.L1, book.L2), atol=tol)
    # Link 2's bar points from the elbow to the tip: its frame's -y axis, in the book plane.
    direction = book_point(Q, 0.0, 1.0)  # unit vector along link 2
    assert np.allclose(-bar2[:3, 1], direction, atol=tol)


def test_static_page_frames_the_arm_face_on(still_page):
    cmds = commands(still_page)
    assert not visible(cmds, "/Grid")
    assert not visible(cmds, "/Axes")
    assert np.allclose(last_transform(cmds, "/Cameras/default"), np.eye(4))
    cam = [
        c["value"]
        for c in cmds
        if c["type"] == "set_property"
        and c["path"] == "/Cameras/default/rotated/<object>"
        and c["property"] == "position"
    ]
    assert cam == [[0.0, 0.0, viz.DEFAULT_DISTANCE]]


def test_frames_and_collision_options(tmp_path):
    page = viz.export_html(tmp_path / "opts.html", q=Q, frames=True, collision=True)
    cmds = commands(page.read_text(encoding="utf-8"))
    objects = {c["path"] for c in cmds if c["type"] == "set_object"}
    assert {"/meshcat/pelican/frames/base_link", "/meshcat/pelican/frames/tip"} <= objects
    assert not any(p.startswith("/meshcat/pelican/frames/link") for p in objects)  # only the two
    assert visible(cmds, "/meshcat/pelican/frames")
    assert visible(cmds, "/meshcat/pelican/collisions")
    assert not visible(cmds, "/meshcat/pelican/visuals")
    tip_frame = last_transform(cmds, "/meshcat/pelican/frames/tip")
    assert np.allclose(tip_frame[:3, 3], book_point(Q, book.L1, book.L2), atol=1e-12)
    base_frame = last_transform(cmds, "/meshcat/pelican/frames/base_link")
    # base_link is the book frame: its y axis is world up (+z), its z axis world -y.
    assert np.allclose(base_frame[:3, :3], [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-12)
    collided = last_transform(cmds, "/meshcat/pelican/collisions/tip_0")
    assert np.allclose(collided[:3, 3], book_point(Q, book.L1, book.L2), atol=1e-12)


def test_animation_page_holds_every_frame_and_the_tip_path(tmp_path):
    t = np.linspace(0.5, 2.5, 21)  # starts at 0.5 s: the clip starts at t[0]
    q = np.stack([0.3 + np.sin(t), -0.4 + 0.5 * t], -1)
    page = viz.export_html(tmp_path / "anim.html", t, q).read_text(encoding="utf-8")
    assert not re.search(r"<script[^>]+src=", page, re.I)
    cmds = commands(page)
    anims = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anims) == 1
    assert anims[0]["options"]["play"] is True
    clips = {a["path"]: a["clip"] for a in anims[0]["animations"]}
    for name in VISUALS:
        assert f"/meshcat/pelican/visuals/{name}" in clips
    clip = clips["/meshcat/pelican/visuals/tip_0"]
    tracks = {tr["name"]: tr for tr in clip["tracks"]}
    keys = tracks[".position"]["keys"]
    assert len(keys) == len(t)
    # Key times are in frames of the clip's rate: time (s) = key / fps.
    times = np.array([k["time"] for k in keys]) / clip["fps"]
    assert np.allclose(times, t - t[0], atol=1e-12)
    positions = np.array([k["value"] for k in keys])
    assert np.allclose(positions, book_point(q, book.L1, book.L2), atol=1e-12)
    assert len(tracks[".quaternion"]["keys"]) == len(t)
    # The tip's path: one line through every sample (float32 in the page: ~3e-8 m).
    lines = [c for c in cmds if c["type"] == "set_object" and c["path"] == "/meshcat/pelican/path"]
    assert len(lines) == 1
    obj = lines[0]["object"]
    assert obj["object"]["type"] == "Line"
    buf = obj["geometries"][0]["data"]["attributes"]["position"]
    raw = buf["array"].data  # a msgpack extension: meshcat's typed Float32Array
    points = np.frombuffer(raw, dtype=np.float32).reshape(-1, buf["itemSize"])
    assert np.allclose(points, book_point(q, book.L1, book.L2), atol=1e-6)


def test_animation_without_path(tmp_path):
    t = np.array([0.0, 1.0])
    page = viz.export_html(tmp_path / "nopath.html", t, [[0.0, 0.0], [1.0, 1.0]], trail=False)
    paths = {c["path"] for c in commands(page.read_text(encoding="utf-8"))}
    assert "/meshcat/pelican/path" not in paths


def test_variant_arm_is_drawn_with_its_own_lengths(tmp_path):
    p = PelicanParams(l1=0.4, l2=0.2, lc1=0.15, lc2=0.05)
    page = viz.export_html(tmp_path / "variant.html", q=Q, params=p)
    tip = last_transform(
        commands(page.read_text(encoding="utf-8")), "/meshcat/pelican/visuals/tip_0"
    )
    assert np.allclose(tip[:3, 3], book_point(Q, 0.4, 0.2), atol=1e-12)


# --- framing, the control panel, stills of a trajectory ---------------------------------------


def test_workspace_framing_is_tight(still_page):
    """The disc the arm sweeps spans the picture's height (at 1 m it filled a quarter of it)."""
    center, d, fov = camera_of(commands(still_page))
    assert center.tolist() == [0.0, 0.0] and fov == viz.FIELD_OF_VIEW == 75.0
    assert d == viz.DEFAULT_DISTANCE
    half = d * math.tan(math.radians(fov / 2))  # the picture's half-height in the book plane
    reach = book.L1 + book.L2 + GEOMETRY["tip_radius"]
    assert reach / half > 0.9
    # Nothing is cut: the tip ball's rim, nearer the camera by its radius, still fits.
    assert reach * d / (d - GEOMETRY["tip_radius"]) < half


def test_workspace_framing_follows_the_arm(tmp_path):
    p = PelicanParams(l1=0.4, l2=0.2, lc1=0.15, lc2=0.05)
    page = viz.export_html(tmp_path / "variant.html", q=Q, params=p)
    _, d, fov = camera_of(commands(page.read_text(encoding="utf-8")))
    half = d * math.tan(math.radians(fov / 2))
    assert 0.9 < (0.4 + 0.2 + GEOMETRY["tip_radius"]) / half < 1.0


def bars_box(q: np.ndarray) -> np.ndarray:
    """Book-plane box of the two link bars (width GEOMETRY["link_width"]) at q."""
    w = GEOMETRY["link_width"] / 2
    ends = [(np.zeros(2), book_point(q, book.L1)[[0, 2]])]
    ends.append((ends[0][1], book_point(q, book.L1, book.L2)[[0, 2]]))
    corners = []
    for a, b in ends:
        n = np.array([-(b - a)[1], (b - a)[0]]) / np.linalg.norm(b - a) * w
        corners += [a + n, a - n, b + n, b - n]
    c = np.array(corners)
    return np.array([c[:, 0].min(), c[:, 0].max(), c[:, 1].min(), c[:, 1].max()])


@pytest.mark.parametrize("q", [(math.pi / 4, math.pi / 3), (0.0, 0.0), (-2.0, 1.2)])
def test_fit_framing_fills_the_picture_with_the_arm(tmp_path, q):
    q = np.array(q)
    page = viz.export_html(tmp_path / "fit.html", q=q, framing="fit", aspect=4 / 3)
    cmds = commands(page.read_text(encoding="utf-8"))
    center, d, fov = camera_of(cmds)
    assert fov == viz.FIT_FIELD_OF_VIEW
    a, b = arm_box(q), bars_box(q)
    box = np.array([min(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), max(a[3], b[3])])
    # Centred on what is drawn (the rims are sampled at 32 points: < 0.3 mm off)...
    assert np.allclose(center, [(box[0] + box[1]) / 2, (box[2] + box[3]) / 2], atol=1e-3)
    half_h = d * math.tan(math.radians(fov / 2))
    fill = max((box[1] - box[0]) / 2 / (half_h * 4 / 3), (box[3] - box[2]) / 2 / half_h)
    # ... and filling it, up to the margin (5 %) and the perspective of the motor faces.
    assert 0.85 < fill < 1.0
    # The placements themselves are unchanged: the camera is aimed, the arm is not moved.
    tip = last_transform(cmds, "/meshcat/pelican/visuals/tip_0")
    assert np.allclose(tip[:3, 3], book_point(q, book.L1, book.L2), atol=1e-12)


def test_fit_framing_of_an_animation_holds_every_pose(tmp_path):
    t = np.linspace(0.0, 1.0, 11)
    q = np.stack([np.linspace(-1.5, 1.5, 11), np.zeros(11)], -1)  # a swing from left to right
    page = viz.export_html(tmp_path / "swing.html", t, q, framing="fit")
    center, d, fov = camera_of(commands(page.read_text(encoding="utf-8")))
    half_w = d * math.tan(math.radians(fov / 2)) * 4 / 3
    reach = (book.L1 + book.L2) * math.sin(1.5) + GEOMETRY["tip_radius"]
    assert abs(center[0]) < 1e-3 and 0.8 < reach / half_w < 1.0  # both ends of the swing


def test_controls_can_be_hidden(tmp_path, still_page):
    style = ".dg { display: none !important; }"
    assert style not in still_page  # shown by default in an exported page
    hidden = viz.export_html(tmp_path / "bare.html", q=Q, controls=False).read_text("utf-8")
    assert style in hidden[: hidden.index("</head>")]
    assert len(commands(hidden)) == len(commands(still_page))
    assert viz.hide_controls(viz.hide_controls("<head></head>")).count(style) == 1
    with pytest.raises(PelicanError, match="controls"):
        viz.export_html(tmp_path / "x.html", q=Q, controls="no")


def test_still_of_a_trajectory_at_a_time(tmp_path):
    t = np.linspace(0.0, 2.0, 11)
    q = np.stack([np.sin(t), 0.5 * t], -1)
    page = viz.export_html(tmp_path / "at.html", t, q, time=1.3).read_text(encoding="utf-8")
    cmds = commands(page)
    assert not [c for c in cmds if c["type"] == "set_animation"]  # a still
    at = np.array([np.interp(1.3, t, q[:, 0]), np.interp(1.3, t, q[:, 1])])
    assert np.allclose(viz.pose_at(t, q, 1.3), at, atol=1e-15)
    tip = last_transform(cmds, "/meshcat/pelican/visuals/tip_0")
    assert np.allclose(tip[:3, 3], book_point(at, book.L1, book.L2), atol=1e-12)
    assert "/meshcat/pelican/path" in {c["path"] for c in cmds if c["type"] == "set_object"}
    assert np.array_equal(viz.pose_at(t, q, 2.0), q[-1])
    assert np.array_equal(viz.pose_at(t, q, 0.0), q[0])
    with pytest.raises(PelicanError, match="outside the trajectory"):
        viz.pose_at(t, q, 2.5)
    with pytest.raises(PelicanError, match="one number"):
        viz.pose_at(t, q, [1.0, 2.0])
    with pytest.raises(PelicanError, match="needs a trajectory"):
        viz.export_html(tmp_path / "x.html", q=Q, time=1.0)
    with pytest.raises(PelicanError, match="framing"):
        viz.export_html(tmp_path / "x.html", q=Q, framing="tight")
    with pytest.raises(PelicanError, match="aspect"):
        viz.export_html(tmp_path / "x.html", q=Q, aspect=0)


# --- the live viewer and its server ---------------------------------------------------------


def test_viewer_serves_on_loopback_only_and_stops_cleanly():
    with viz.Viewer() as v:
        assert v.owns_server
        server = psutil.Process(v.server_pid)
        assert server in our_servers()
        web, zmq_port = port_of(v.url), port_of(v.zmq_url)
        assert v.url.startswith("http://127.0.0.1:")
        listening = [c for c in server.net_connections(kind="inet") if c.status == "LISTEN"]
        assert {c.laddr.port for c in listening} == {web, zmq_port}
        # Loopback only: meshcat's own meshcat-server would listen on 0.0.0.0 and :: here.
        assert {c.laddr.ip for c in listening} == {"127.0.0.1"}
        v.display(Q)
        with urllib.request.urlopen(v.url, timeout=10) as reply:
            assert reply.status == 200
            assert b"MeshCat" in reply.read()
        page = v.static_html()
        assert np.allclose(
            last_transform(commands(page), "/meshcat/pelican/visuals/tip_0")[:3, 3],
            book_point(Q, book.L1, book.L2),
            atol=1e-12,
        )
    assert v.closed and not v.alive()
    assert not psutil.pid_exists(server.pid)
    assert not {web, zmq_port} & listening_ports()
    v.close()  # twice is harmless
    with pytest.raises(PelicanError, match="closed"):
        v.display(Q)


def test_attach_to_a_running_server_leaves_it_running():
    with viz.Viewer() as owner:
        guest = viz.Viewer(zmq_url=owner.zmq_url)
        assert not guest.owns_server and guest.server_pid is None
        assert guest.url == owner.url
        guest.display(Q)
        guest.close()
        assert owner.alive() and psutil.pid_exists(owner.server_pid)
        owner.display([0.0, 0.0])  # the server still answers


def test_attach_without_a_server_fails_fast():
    start = time.monotonic()
    with pytest.raises(PelicanError, match="no meshcat server answers"):
        viz.Viewer(zmq_url=f"tcp://127.0.0.1:{free_port()}")
    assert time.monotonic() - start < 10


def test_show_reuses_one_viewer_and_shutdown_stops_it():
    first = viz.show(Q)
    second = viz.show([0.1, 0.2], frames=True)
    assert first is second and first.alive()
    pid = first.server_pid
    third = viz.animate([0.0, 0.5, 1.0], [[0, 0], [0.5, 0.5], [1.0, 1.0]])
    assert third is first
    viz.shutdown()
    assert first.closed and not psutil.pid_exists(pid)


def _run_python(code: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _wait_gone(pid: int, within: float) -> bool:
    deadline = time.monotonic() + within
    while time.monotonic() < deadline:
        if not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
            return True
        time.sleep(0.1)
    return False


def test_server_stops_at_exit_when_never_closed():
    done = _run_python(
        """
        from pelican_pin import viz
        v = viz.Viewer()
        print(v.server_pid, flush=True)
        """
    )
    assert done.returncode == 0, done.stderr
    assert _wait_gone(int(done.stdout.split()[-1]), within=5)


def test_server_stops_when_its_parent_is_killed():
    done = _run_python(
        """
        import os, signal
        from pelican_pin import viz
        v = viz.Viewer()
        print(v.server_pid, flush=True)
        os.kill(os.getpid(), signal.SIGKILL)  # no atexit, no finalizer
        """
    )
    assert done.returncode == -signal.SIGKILL
    # The server's watchdog polls its parent every 0.5 s.
    assert _wait_gone(int(done.stdout.split()[-1]), within=10)


# --- command line ---------------------------------------------------------------------------


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "kill"])
def test_cli_view_prints_the_url_and_stops_its_server(stop):
    proc = subprocess.Popen(
        [sys.executable, "-m", "pelican_pin", "view", "--q", "0.5", "-0.5", "--frames"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    lines: queue.Queue[str] = queue.Queue()
    threading.Thread(target=lambda: [lines.put(x) for x in proc.stdout], daemon=True).start()
    try:
        url = None
        deadline = time.monotonic() + 60
        while url is None and time.monotonic() < deadline:
            try:
                line = lines.get(timeout=1)
            except queue.Empty:
                assert proc.poll() is None, proc.stderr.read()
                continue
            if line.startswith("meshcat viewer: "):
                url = line.split(": ", 1)[1].strip()
        assert url and url.startswith("http://127.0.0.1:")
        servers = [
            p
            for p in psutil.Process(proc.pid).children()
            if "_serve_loopback" in " ".join(p.cmdline())
        ]
        assert len(servers) == 1
        with urllib.request.urlopen(url, timeout=10) as reply:
            assert reply.status == 200
        proc.send_signal(stop)
        assert proc.wait(timeout=20) == 0
        assert _wait_gone(servers[0].pid, within=5)
        assert port_of(url) not in listening_ports()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_cli_view_rejects_nan():
    from pelican_pin.cli import main

    assert main(["view", "--q", "nan", "0"]) == 2


def test_cli_animate_writes_the_reference_trajectory(tmp_path, capsys):
    trajectory = pytest.importorskip("pelican_pin.trajectory")
    from pelican_pin.cli import main

    out = tmp_path / "pelican.html"
    assert main(["animate", "--out", str(out), "--t-final", "2", "--fps", "10"]) == 0
    assert "wrote" in capsys.readouterr().out
    cmds = commands(out.read_text(encoding="utf-8"))
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    clip = {a["path"]: a["clip"] for a in anim["animations"]}["/meshcat/pelican/visuals/tip_0"]
    keys = {tr["name"]: tr for tr in clip["tracks"]}[".position"]["keys"]
    t = np.linspace(0.0, 2.0, 21)
    qd = trajectory.reference(t)[0]
    assert np.allclose([k["value"] for k in keys], book_point(qd, book.L1, book.L2), atol=1e-12)


@pytest.mark.parametrize(
    "argv",
    [
        ["animate", "--out", "x.html", "--fps", "0"],
        ["animate", "--out", "x.html", "--t-final", "-1"],
        ["animate", "--out", "x.html", "--t-final", "1e6"],
        ["animate", "--out", os.path.join("no-such-folder", "x.html")],
    ],
)
def test_cli_animate_rejects_bad_options(argv, tmp_path, monkeypatch):
    from pelican_pin.cli import main

    monkeypatch.chdir(tmp_path)
    pytest.importorskip("pelican_pin.trajectory")
    assert main(argv) == 2
    assert not (tmp_path / "x.html").exists()


@pytest.fixture(scope="module")
def saved_runs(tmp_path_factory) -> dict:
    """A single and a batched closed-loop run (0.5 s), saved as by `simulate --out`."""
    sim = pytest.importorskip("pelican_pin.sim")
    from pelican_pin.control import PDGravity

    folder = tmp_path_factory.mktemp("runs")
    pd = PDGravity(kp=30.0, kv=[7.0, 3.0], qd=[0.5, 0.3])
    one = sim.simulate(pd, q0=[0.0, 0.0], dq0=[0.0, 0.0], t_final=0.5)
    two = sim.simulate(pd, q0=[[0.0, 0.0], [1.0, -0.5]], dq0=[0.0, 0.0], t_final=0.5)
    one.save_npz(folder / "one.npz")
    two.save_npz(folder / "two.npz")
    return {"one": (folder / "one.npz", one), "two": (folder / "two.npz", two)}


def tip_keys(cmds: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    clip = {a["path"]: a["clip"] for a in anim["animations"]}["/meshcat/pelican/visuals/tip_0"]
    keys = {tr["name"]: tr for tr in clip["tracks"]}[".position"]["keys"]
    return np.array([k["time"] for k in keys]) / clip["fps"], np.array([k["value"] for k in keys])


def test_cli_animate_plays_a_saved_simulation(saved_runs, tmp_path, capsys):
    path, run = saved_runs["one"]
    out = tmp_path / "run.html"
    assert main(["animate", "--from", str(path), "--out", str(out), "--fps", "20"]) == 0
    assert "wrote" in capsys.readouterr().out
    cmds = commands(out.read_text(encoding="utf-8"))
    times, tips = tip_keys(cmds)
    t, q = np.asarray(run.t), np.asarray(run.q)
    assert np.allclose(times, np.linspace(0.0, 0.5, 11), atol=1e-9)  # resampled at 20 fps
    at = np.stack([np.interp(times, t, q[:, k]) for k in range(2)], -1)
    assert np.allclose(tips, book_point(at, book.L1, book.L2), atol=1e-12)
    (line,) = [
        c for c in cmds if c["type"] == "set_object" and c["path"] == "/meshcat/pelican/path"
    ]
    buf = line["object"]["geometries"][0]["data"]["attributes"]["position"]
    points = np.frombuffer(buf["array"].data, dtype=np.float32).reshape(-1, 3)
    assert np.allclose(points, book_point(q, book.L1, book.L2), atol=1e-6)  # the path: every step


def test_cli_animate_picks_one_run_of_a_batch(saved_runs, tmp_path, capsys):
    path, run = saved_runs["two"]
    out = tmp_path / "second.html"
    assert main(["animate", "--from", str(path), "--out", str(out)]) == 2
    assert "--run" in capsys.readouterr().err and not out.exists()
    assert main(["animate", "--from", str(path), "--out", str(out), "--run", "2"]) == 2
    assert main(["animate", "--from", str(path), "--out", str(out), "--run", "1"]) == 0
    times, tips = tip_keys(commands(out.read_text(encoding="utf-8")))
    t, q = np.asarray(run.t), np.asarray(run.q)[:, 1]
    at = np.stack([np.interp(times, t, q[:, k]) for k in range(2)], -1)
    assert np.allclose(tips, book_point(at, book.L1, book.L2), atol=1e-12)


def _no_work(*args, **kwargs):
    raise AssertionError("the work started before the output path was checked")


@pytest.mark.parametrize(
    "argv",
    [
        ["animate", "--from", "run.npz"],
        ["animate", "--t-final", "2"],
        ["picture", "--q", "0.5", "1.0"],
        ["picture", "--reference", "--time", "1.2"],
    ],
    ids=["animate-from", "animate", "picture", "picture-time"],
)
def test_cli_output_into_a_missing_folder_fails_first(argv, tmp_path, monkeypatch, capsys):
    for name in ("_page", "_recording", "_chromium", "_render", "Viewer"):
        monkeypatch.setattr(viz, name, _no_work)
    monkeypatch.chdir(tmp_path)
    assert main([*argv, "--out", os.path.join("missing", "out.file")]) == 2
    err = capsys.readouterr().err
    assert "does not exist" in err and "missing" in err, err
    assert not our_servers()


def test_pages_are_written_atomically(tmp_path, monkeypatch):
    out = tmp_path / "page.html"
    out.write_text("the old page", encoding="utf-8")
    # A page that cannot be encoded fails while writing: the old file must survive whole.
    monkeypatch.setattr(viz.Viewer, "static_html", lambda self, **kw: "<html>\ud800</html>")
    with pytest.raises(UnicodeEncodeError):
        viz.export_html(out, q=Q)
    assert out.read_text(encoding="utf-8") == "the old page"
    assert [p.name for p in tmp_path.iterdir()] == ["page.html"]  # no temporary file left


def _fake_chromium(monkeypatch) -> dict:
    """Photograph nothing: record the page and the size Chromium would have been given."""
    seen: dict = {}

    def render(exe, page, size, budget_ms, timeout):
        seen.update(page=page.read_text(encoding="utf-8"), size=size)
        return b"\x89PNG not really"

    monkeypatch.setattr(viz, "find_chromium", lambda: "/nonexistent/chromium")
    monkeypatch.setattr(viz, "_render", render)
    return seen


def test_cli_picture_of_a_pose(tmp_path, monkeypatch, capsys):
    seen = _fake_chromium(monkeypatch)
    out = tmp_path / "arm.png"
    argv = ["picture", "--q", "0.5", "1.0", "--out", str(out), "--size", "640", "480"]
    assert main(argv) == 0
    assert "wrote" in capsys.readouterr().out
    assert out.read_bytes() == b"\x89PNG not really" and seen["size"] == (640, 480)
    cmds = commands(seen["page"])
    tip = last_transform(cmds, "/meshcat/pelican/visuals/tip_0")
    assert np.allclose(tip[:3, 3], book_point(np.array([0.5, 1.0]), book.L1, book.L2), atol=1e-12)
    assert ".dg { display: none" in seen["page"]  # no control panel in a picture
    assert camera_of(cmds)[2] == viz.FIT_FIELD_OF_VIEW  # the arm fills it
    assert not our_servers()


def test_cli_picture_at_a_time(saved_runs, tmp_path, monkeypatch):
    trajectory = pytest.importorskip("pelican_pin.trajectory")
    seen = _fake_chromium(monkeypatch)
    out = tmp_path / "at.png"
    assert main(["picture", "--reference", "--time", "1.2", "--out", str(out)]) == 0
    tip = last_transform(commands(seen["page"]), "/meshcat/pelican/visuals/tip_0")
    qd = trajectory.reference(np.array([1.2]))[0][0]
    assert np.allclose(tip[:3, 3], book_point(qd, book.L1, book.L2), atol=1e-12)
    path, run = saved_runs["two"]
    argv = ["picture", "--from", str(path), "--run", "1", "--time", "0.25", "--out", str(out)]
    assert main([*argv, "--framing", "workspace"]) == 0
    cmds = commands(seen["page"])
    t, q = np.asarray(run.t), np.asarray(run.q)[:, 1]
    at = np.array([np.interp(0.25, t, q[:, k]) for k in range(2)])
    tip = last_transform(cmds, "/meshcat/pelican/visuals/tip_0")
    assert np.allclose(tip[:3, 3], book_point(at, book.L1, book.L2), atol=1e-12)
    assert camera_of(cmds)[1:] == (viz.DEFAULT_DISTANCE, 75.0)


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--q", "0", "0", "--time", "1"], "need a trajectory"),
        (["--reference", "--time", "11"], "outside the trajectory"),
        (["--reference", "--run", "1"], "--from"),
        (["--q", "nan", "0"], "NaN"),
        (["--size", "0", "600"], "size"),
        (["--from", "no-such-run.npz"], "no-such-run.npz"),
    ],
)
def test_cli_picture_rejects_bad_options(argv, match, tmp_path, monkeypatch, capsys):
    _fake_chromium(monkeypatch)
    monkeypatch.chdir(tmp_path)
    assert main(["picture", *argv, "--out", "x.png"]) == 2
    assert re.search(match, capsys.readouterr().err)
    assert not (tmp_path / "x.png").exists()
    assert not our_servers()


def test_picture_needs_chromium_and_says_so_first(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(viz, "find_chromium", lambda: None)
    monkeypatch.setattr(viz, "Viewer", _no_work)
    assert main(["picture", "--out", str(tmp_path / "arm.png")]) == 2
    assert "no Chromium" in capsys.readouterr().err
    with pytest.raises(PelicanError, match="no Chromium"):
        viz.picture(tmp_path / "arm.png", q=Q)
    assert not (tmp_path / "arm.png").exists()


# --- bad input: PelicanError before any server starts ---------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"q": [math.nan, 0.0]}, "NaN"),
        ({"q": [0.0, 0.0, 0.0]}, r"shape \(\.\.\., 2\)"),
        ({"q": [[0.0, 0.0], [1.0, 1.0]]}, r"shape \(2,\)"),
        ({"q": "up"}, "real numbers"),
        ({"t": [0.0, 1.0]}, "q is required"),
        ({"t": [0.0, 1.0, 2.0], "q": np.zeros((2, 2))}, "same length"),
        ({"t": [0.0, 1.0, 1.0], "q": np.zeros((3, 2))}, "strictly increasing"),
        ({"t": [0.0, 2.0, 1.0], "q": np.zeros((3, 2))}, "strictly increasing"),
        ({"t": [0.0, np.inf], "q": np.zeros((2, 2))}, "NaN or inf"),
        ({"t": [[0.0, 1.0]], "q": np.zeros((2, 2))}, "1-D"),
        ({"t": [0.0], "q": np.zeros((1, 2))}, "at least 2"),
        ({"t": [0.0, 1.0], "q": np.zeros(2)}, r"\(N, 2\)"),
        ({"t": [0.0, 1.0], "q": [[0.0, 0.0], [math.nan, 0.0]]}, "NaN"),
        ({"q": [0.0, 0.0], "distance": 0.0}, "distance"),
        ({"q": [0.0, 0.0], "frames": "yes"}, "frames"),
        ({"q": [0.0, 0.0], "params": "PELICAN"}, "params"),
    ],
)
def test_export_html_rejects_bad_input(tmp_path, kwargs, match):
    with pytest.raises(PelicanError, match=match):
        viz.export_html(tmp_path / "bad.html", **kwargs)
    assert not (tmp_path / "bad.html").exists()
    assert not our_servers()


@pytest.mark.parametrize("path", ["missing-folder/x.html", ".", 42])
def test_export_html_rejects_bad_paths(tmp_path, monkeypatch, path):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(PelicanError, match=r"path|folder|directory"):
        viz.export_html(path, q=[0.0, 0.0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"zmq_url": "http://127.0.0.1:7000"}, "zmq_url"),
        ({"distance": -1.0}, "distance"),
        ({"collision": 1}, "collision"),
        ({"params": {"l1": 0.26}}, "params"),
    ],
)
def test_viewer_rejects_bad_options(kwargs, match):
    with pytest.raises(PelicanError, match=match):
        viz.Viewer(**kwargs)


def test_screenshot_rejects_bad_input(tmp_path):
    with pytest.raises(PelicanError, match="html_path"):
        viz.screenshot(tmp_path / "missing.html", tmp_path / "x.png", chromium="/bin/true")
    page = tmp_path / "p.html"
    page.write_text("<html></html>")
    with pytest.raises(PelicanError, match="size"):
        viz.screenshot(page, tmp_path / "x.png", size=(0, 600), chromium="/bin/true")
    with pytest.raises(PelicanError, match="Chromium failed"):
        viz.screenshot(page, tmp_path / "x.png", chromium="/bin/false")
