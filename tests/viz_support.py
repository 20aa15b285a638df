"""Helpers shared by the tests of pelican_pin.viz (test_viz_*.py); no tests here.

A page written by ``export_html`` is decoded back into meshcat's drawing commands (base64
msgpack blobs), so the tests check what the page will draw -- object names, colours and
placements against the book's kinematics (5.1) -- not merely that some text is present.
Servers are found among this process's children by the code they run (``_serve_loopback``);
:func:`no_server_left` (autouse where imported) fails a test that leaves one running.
"""

from __future__ import annotations

import base64
import math
import re
import socket
import subprocess
import sys
import textwrap
import time

import numpy as np
import psutil
import pytest
import umsgpack  # meshcat's own dependency: decodes the page's drawing commands

import book
from pelican_pin import viz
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
    """After each test: the shared viewer closed, and no server of this process left running."""
    yield
    viz.shutdown()
    left = our_servers()
    assert not left, f"meshcat servers left running: {[p.pid for p in left]}"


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


def run_python(code: str, timeout: float = 60) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter and wait for it."""
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def wait_gone(pid: int, within: float) -> bool:
    """True once process ``pid`` is gone (or a zombie) within ``within`` seconds."""
    deadline = time.monotonic() + within
    while time.monotonic() < deadline:
        if not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
            return True
        time.sleep(0.1)
    return False


def tip_keys(cmds: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """(times in s, world positions) of the tip's keyframes in a page's animation."""
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    clip = {a["path"]: a["clip"] for a in anim["animations"]}["/meshcat/pelican/visuals/tip_0"]
    keys = {tr["name"]: tr for tr in clip["tracks"]}[".position"]["keys"]
    return np.array([k["time"] for k in keys]) / clip["fps"], np.array([k["value"] for k in keys])


@pytest.fixture(scope="module")
def still_page(tmp_path_factory) -> str:
    """The page of the arm at ``Q`` (defaults otherwise)."""
    out = viz.export_html(tmp_path_factory.mktemp("viz") / "still.html", q=Q)
    return out.read_text(encoding="utf-8")
