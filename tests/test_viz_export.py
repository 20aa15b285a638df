"""pelican_pin.viz.export: self-contained pages and PNG pictures, bad input refused first.

A page is decoded back into meshcat's drawing commands (``viz_support.commands``): the tests
check what it draws -- object names, colours and placements against the book's kinematics (5.1).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import book
import viz_support as support
from pelican_pin import PelicanError, PelicanParams, viz
from pelican_pin.cli import main
from pelican_pin.viz import export, screenshots
from viz_support import (
    VISUALS,
    Q,
    book_point,
    commands,
    last_transform,
    our_servers,
    rgb_int,
    visible,
)

# Fixtures of viz_support, active in this module (no_server_left: autouse)
no_server_left = support.no_server_left
still_page = support.still_page


def test_static_page_is_self_contained(still_page):
    assert still_page.lstrip().lower().startswith("<!doctype html>")
    # No external script, stylesheet or fetch: everything is inline or a data: URL.
    assert not re.search(r"<script[^>]+src=", still_page, re.I)
    assert not re.search(r"<link[^>]+href=", still_page, re.I)
    assert not re.findall(r'fetch\("([a-z]+):', still_page)  # commands run inline, in order
    assert commands(still_page)
    assert "new MeshCat.Viewer" in still_page  # the viewer script is embedded, not linked
    assert len(still_page) > 500_000  # meshcat's bundled three.js (~0.85 MB) is in the page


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
    # Key times are in frames of the clip's rate: time (s) = key / fps. Every sample is a
    # keyframe; between them, keyframes on the straight joint-space segments, no joint moving
    # more than 0.05 rad from one to the next (meshcat moves each link on its own: samples
    # 0.1 rad apart left link 2's origin off link 1's end by up to r Δ² / 8)
    times = np.array([k["time"] for k in keys]) / clip["fps"] + t[0]
    at = np.searchsorted(times, t - 1e-9)
    np.testing.assert_allclose(times[at], t, rtol=0, atol=1e-12)
    between = np.stack([np.interp(times, t, q[:, k]) for k in range(2)], -1)
    assert np.abs(np.diff(between, axis=0)).max() <= 0.05 + 1e-12 < np.abs(np.diff(q, axis=0)).max()
    positions = np.array([k["value"] for k in keys])
    assert np.allclose(positions, book_point(between, book.L1, book.L2), atol=1e-12)
    assert len(tracks[".quaternion"]["keys"]) == len(keys)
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


def test_controls_can_be_hidden(tmp_path, still_page):
    style = ".dg { display: none !important; }"
    assert style not in still_page  # shown by default in an exported page
    hidden = viz.export_html(tmp_path / "bare.html", q=Q, controls=False).read_text("utf-8")
    assert style in hidden[: hidden.index("</head>")]
    assert len(commands(hidden)) == len(commands(still_page))
    with pytest.raises(PelicanError, match="controls"):
        viz.export_html(tmp_path / "x.html", q=Q, controls="no")


def test_still_of_a_trajectory_at_a_time(tmp_path):
    t = np.linspace(0.0, 2.0, 11)
    q = np.stack([np.sin(t), 0.5 * t], -1)
    page = viz.export_html(tmp_path / "at.html", t, q, time=1.3).read_text(encoding="utf-8")
    cmds = commands(page)
    assert not [c for c in cmds if c["type"] == "set_animation"]  # a still
    at = np.array([np.interp(1.3, t, q[:, 0]), np.interp(1.3, t, q[:, 1])])
    tip = last_transform(cmds, "/meshcat/pelican/visuals/tip_0")
    assert np.allclose(tip[:3, 3], book_point(at, book.L1, book.L2), atol=1e-12)
    assert "/meshcat/pelican/path" in {c["path"] for c in cmds if c["type"] == "set_object"}
    with pytest.raises(PelicanError, match="needs a trajectory"):
        viz.export_html(tmp_path / "x.html", q=Q, time=1.0)
    with pytest.raises(PelicanError, match="framing"):
        viz.export_html(tmp_path / "x.html", q=Q, framing="tight")
    with pytest.raises(PelicanError, match="aspect"):
        viz.export_html(tmp_path / "x.html", q=Q, aspect=0)


def test_pages_are_written_atomically(tmp_path, monkeypatch):
    out = tmp_path / "page.html"
    out.write_text("the old page", encoding="utf-8")
    # A page that cannot be encoded fails while writing: the old file must survive whole.
    monkeypatch.setattr(viz.Viewer, "static_html", lambda self, **kw: "<html>\ud800</html>")
    with pytest.raises(UnicodeEncodeError):
        viz.export_html(out, q=Q)
    assert out.read_text(encoding="utf-8") == "the old page"
    assert [p.name for p in tmp_path.iterdir()] == ["page.html"]  # no temporary file left


def test_python_writers_ask_for_the_suffixes_the_command_line_asks_for(tmp_path):
    """export_html('page.png') wrote a page under a PNG's name (animate --out refused it)."""
    with pytest.raises(PelicanError, match=r"HTML file '.*page\.png' must end in \.html or \.htm"):
        viz.export_html(tmp_path / "page.png", q=Q)
    with pytest.raises(PelicanError, match=r"'.*arm\.jpg': a picture is a PNG; give a name ending"):
        viz.picture(tmp_path / "arm.jpg", q=Q)
    with viz.Viewer() as v, pytest.raises(PelicanError, match=r"must end in \.html or \.htm"):
        v.export_html(tmp_path / "scene.txt")
    assert list(tmp_path.iterdir()) == []


def _no_work(*args, **kwargs):
    raise AssertionError("the work started before Chromium was found")


def test_picture_needs_chromium_and_says_so_first(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(screenshots, "find_chromium", lambda: None)
    monkeypatch.setattr(export, "Viewer", _no_work)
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
        # read by animations only, it was not checked for a still
        ({"q": [0.0, 0.0], "progress": "x"}, r"^progress must be True or False, got 'x'$"),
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


def test_picture_checks_a_given_chromium_before_any_server(tmp_path, monkeypatch):
    from pelican_pin.viz import server

    def no_server(*args, **kwargs):
        raise AssertionError("a server was started")

    monkeypatch.setattr(server.Server, "__init__", no_server)
    with pytest.raises(PelicanError, match=r"chromium '/no/such/chrome' is not an executable file"):
        viz.picture(tmp_path / "x.png", chromium="/no/such/chrome")
    assert list(tmp_path.iterdir()) == []
