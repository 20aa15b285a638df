"""pelican_pin.viz.framing: the camera face-on (Fig. 5.2), framing the workspace or the arm.

Checked on exported pages: where meshcat's camera is told to look, from how far, through which
lens, against the book's kinematics (5.1) and the shapes of ``pelican_pin.urdf.GEOMETRY``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import book
import viz_support as support
from pelican_pin import PelicanError, PelicanParams, viz
from pelican_pin.urdf import GEOMETRY
from pelican_pin.viz import framing
from viz_support import (
    Q,
    arm_box,
    bars_box,
    book_point,
    camera_of,
    commands,
    last_transform,
    visible,
)

# Fixtures of viz_support, active in this module (no_server_left: autouse)
no_server_left = support.no_server_left
still_page = support.still_page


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
    assert cam == [[0.0, 0.0, framing.DEFAULT_DISTANCE]]


def test_workspace_framing_is_tight(still_page):
    """The disc the arm sweeps spans the picture's height (at 1 m it filled a quarter of it)."""
    center, d, fov = camera_of(commands(still_page))
    assert center.tolist() == [0.0, 0.0] and fov == framing.FIELD_OF_VIEW == 75.0
    assert d == framing.DEFAULT_DISTANCE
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


@pytest.mark.parametrize("q", [(math.pi / 4, math.pi / 3), (0.0, 0.0), (-2.0, 1.2)])
def test_fit_framing_fills_the_picture_with_the_arm(tmp_path, q):
    q = np.array(q)
    page = viz.export_html(tmp_path / "fit.html", q=q, framing="fit", aspect=4 / 3)
    cmds = commands(page.read_text(encoding="utf-8"))
    center, d, fov = camera_of(cmds)
    assert fov == framing.FIT_FIELD_OF_VIEW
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


def test_a_camera_and_the_framings():
    camera = viz.Camera((0.1, -0.2), 2.0, 90.0)
    assert math.isclose(camera.half_height, 2.0)  # tan 45° = 1
    assert viz.Camera((0.0, 0.0), 1.0).fov == framing.FIELD_OF_VIEW
    assert framing.check_framing("fit") == "fit"
    with pytest.raises(PelicanError, match="framing must be one of 'workspace', 'fit'"):
        framing.check_framing("tight")


def test_fit_framing_holds_a_single_excursion_among_thousands_of_poses():
    # Only 1,000 evenly spread poses were framed: a one-frame swing in 3,000 put the tip at
    # 2.14 times the half-picture, outside it.
    q = np.zeros((3000, 2))
    q[1501] = [math.pi / 2, 0.0]  # one frame stretched out to the right
    with viz.Viewer() as v:
        camera = v.frame(q)
        half_w = camera.distance * math.tan(math.radians(camera.fov / 2)) * 4 / 3
        reach = book.L1 + book.L2 + GEOMETRY["tip_radius"]
        assert reach - camera.center[0] <= half_w  # the excursion's tip is inside
        whole = framing.drawn_points(v._robot.model, framing.attached_points(
            v._robot.model, v._robot.visual_model, None), q)  # fmt: skip
        assert camera == framing.fit_camera(whole, 4 / 3)  # the reduced points: the same camera


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda v: v.frame(np.zeros((0, 2))), r"^q must hold at least one configuration"),
        (lambda v: v.frame(aspect=1e-320), r"^aspect must be a picture's width / height, from"),
        (lambda v: v.frame(Q, aspect=1e-200), r"^aspect must be a picture's width / height"),
        (lambda v: v.frame(Q, aspect=101.0), r"from 1/100 to 100, got 101\.0$"),
    ],
)
def test_framing_refuses_no_pose_and_absurd_pictures(call, message):
    # numpy's "need at least one array to concatenate"; an OverflowError; a camera 1e200 m away
    with viz.Viewer() as v:
        with pytest.raises(PelicanError, match=message):
            call(v)
        assert v.frame(Q, aspect=100.0).distance < 1.0 < v.frame(Q, aspect=0.01).distance < 200.0
