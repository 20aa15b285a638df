"""A real browser draws the exported page: headless Chromium screenshots, classified by hue.

The page from ``export_html`` is opened from disk (no server runs) in headless Chromium with
software WebGL. Pixels are classified by hue, since lighting changes the shade but not the
hue of the links' colours (``pelican_pin.urdf.COLORS``: link 1 blue, link 2 orange). Where
each link must appear is computed from the book's kinematics (5.1) and meshcat's camera: by
default a 75° vertical field of view, ``framing.DEFAULT_DISTANCE`` in front of the book plane,
looking at the shoulder, ``x`` right and ``y`` up (Fig. 5.2); a picture framed to fit the arm
looks at another point, from elsewhere, through another lens (``viz.Camera``). Screenshots
are kept in ``artifacts/``.
"""

from __future__ import annotations

import colorsys
import math
import os
import shutil
from pathlib import Path

import numpy as np
import psutil
import pytest
from PIL import Image

import book
from pelican_pin import viz
from pelican_pin.cli import main
from pelican_pin.urdf import COLORS, GEOMETRY
from pelican_pin.viz import framing, screenshots

pytestmark = pytest.mark.slow

ARTIFACTS = Path(__file__).resolve().parent.parent / "artifacts"
SIZE = (800, 600)


@pytest.fixture(scope="module")
def chromium() -> str:
    exe = screenshots.find_chromium()
    if exe is None:
        why = (
            f"no Chromium on PATH (tried {', '.join(screenshots.CHROMIUM_NAMES)}); "
            "`make browser` installs Debian's chromium package where it can"
        )
        if os.environ.get("PELICAN_PIN_REQUIRE_BROWSER") == "1":  # a run that must draw
            pytest.fail(f"{why} (PELICAN_PIN_REQUIRE_BROWSER=1)", pytrace=False)
        pytest.skip(why)
    return exe


def hue_of(name: str) -> float:
    r, g, b, _ = COLORS[name]
    return colorsys.rgb_to_hsv(r, g, b)[0]


def classify(png: Path, name: str) -> np.ndarray:
    """Boolean mask of the pixels that have the hue of material ``name`` (strongly coloured)."""
    rgb = np.asarray(Image.open(png).convert("RGB"), dtype=float) / 255.0
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    mx, mn = rgb.max(-1), rgb.min(-1)
    d = np.maximum(mx - mn, 1e-12)
    sat = (mx - mn) / np.maximum(mx, 1e-12)
    sector = np.where(
        mx == r, ((g - b) / d) % 6, np.where(mx == g, (b - r) / d + 2, (r - g) / d + 4)
    )
    hue = sector / 6.0  # the HSV hue, in turns
    dist = np.abs((hue - hue_of(name) + 0.5) % 1.0 - 0.5)
    # ±0.04 of a turn (±14°): Phong shading with white light keeps the hue within a few
    # degrees; blue (220°) and orange (28°) are far apart, the red tip (0°) is 28° from orange.
    return (dist < 0.04) & (sat > 0.5) & (mx > 0.25)


def pixel(point_xy: np.ndarray, camera: viz.Camera | None = None) -> np.ndarray:
    """Book-plane point (x, y) in m -> pixel (column, row) in the screenshot.

    ``camera`` None: the default one, ``framing.DEFAULT_DISTANCE`` from the shoulder, 75°.
    """
    if camera is None:
        camera = viz.Camera((0.0, 0.0), framing.DEFAULT_DISTANCE)
    focal = (SIZE[1] / 2) / math.tan(math.radians(camera.fov / 2))
    x, y = np.asarray(point_xy) - camera.center
    return np.array(
        [SIZE[0] / 2 + focal * x / camera.distance, SIZE[1] / 2 - focal * y / camera.distance]
    )


def along(q: tuple[float, float], s1: float, s2: float = 0.0) -> np.ndarray:
    """Book (5.1): the point ``s1`` down link 1, then ``s2`` down link 2."""
    q1, q12 = q[0], q[0] + q[1]
    return np.array(
        [s1 * math.sin(q1) + s2 * math.sin(q12), -s1 * math.cos(q1) - s2 * math.cos(q12)]
    )


def centroid(mask: np.ndarray) -> np.ndarray:
    rows, cols = np.nonzero(mask)
    return np.array([cols.mean(), rows.mean()])


def shoot(chromium: str, html: Path, name: str) -> Path:
    ARTIFACTS.mkdir(exist_ok=True)
    png = ARTIFACTS / f"{name}.png"
    before = {p.pid for p in psutil.Process().children(recursive=True)}
    viz.screenshot(html, png, size=SIZE, chromium=chromium, timeout=120)
    shutil.copy(html, ARTIFACTS / f"{name}.html")
    print(f"screenshot: {png}")
    left = [
        p
        for p in psutil.Process().children(recursive=True)
        if p.pid not in before and p.status() != psutil.STATUS_ZOMBIE
    ]
    assert not left, f"Chromium processes left running: {left}"
    return png


def assert_arm_drawn_at(
    png: Path, q: tuple[float, float], camera: viz.Camera | None = None
) -> None:
    blue, orange = classify(png, "link1"), classify(png, "link2")
    # Visible link areas at this scale: ~60 x 20 px (link 1 between the motors) and
    # ~80 x 20 px (link 2): a blank, error or mis-coloured page has none of either.
    assert blue.sum() > 400, f"link 1 (blue) hardly drawn: {blue.sum()} px in {png}"
    assert orange.sum() > 400, f"link 2 (orange) hardly drawn: {orange.sum()} px in {png}"
    g = GEOMETRY
    # The parts of each bar not hidden by the motor housings (and the tip ball) are centred at:
    s1 = (g["shoulder_motor_radius"] + book.L1 - g["elbow_motor_radius"]) / 2
    s2 = (g["elbow_motor_radius"] + book.L2 - g["tip_radius"]) / 2
    expected1 = pixel(along(q, s1), camera)
    expected2 = pixel(along(q, book.L1, s2), camera)
    # 15 px ≈ 4 cm in the plane: perspective on the motors' front faces shifts what they
    # hide by a few px; a wrong pose, mirror or camera moves the centroids by ~100 px or more.
    assert np.linalg.norm(centroid(blue) - expected1) < 15, (centroid(blue), expected1, png)
    assert np.linalg.norm(centroid(orange) - expected2) < 15, (centroid(orange), expected2, png)
    for mask, point in ((blue, expected1), (orange, expected2)):
        c, r = np.round(point).astype(int)
        assert mask[r - 2 : r + 3, c - 2 : c + 3].mean() > 0.8  # the link is solid there
    # The background is neutral: no link colour in the corners of the picture.
    for mask in (blue, orange):
        assert not mask[:60, :60].any() and not mask[-60:, -60:].any()


@pytest.mark.parametrize(
    "q",
    [(math.pi / 4, math.pi / 3), (-2.0, 1.2)],
    ids=["fig5.5-end", "left-up"],
)
def test_exported_page_draws_the_arm_where_it_stands(chromium, tmp_path, q):
    html = viz.export_html(tmp_path / "pelican.html", q=q)
    name = "browser-" + ("fig55" if q[0] > 0 else "left-up")
    assert_arm_drawn_at(shoot(chromium, html, name), q)


def test_exported_animation_renders(chromium, tmp_path):
    # The animation starts at one pose (the static placement) and holds another from 10 ms
    # on: the screenshot shows the held pose only if the page plays the keyframes and they
    # are right. (A later display() would replace the clip: a still is not an animation.)
    q, elsewhere = (1.0, -1.5), (-1.0, 1.5)
    t = np.append(0.0, np.linspace(0.01, 2.0, 9))
    with viz.Viewer() as v:
        v.animate(t, np.vstack([elsewhere, np.tile(q, (9, 1))]), trail=False)
        html = v.export_html(tmp_path / "anim.html")
    assert_arm_drawn_at(shoot(chromium, html, "browser-animation"), q)


# --- framing, the control panel, pictures ---------------------------------------------------


def test_the_workspace_fills_the_picture(chromium, tmp_path):
    """Pointing straight up, the tip nearly touches the top: the reachable disc spans the
    height of the picture (at the former 1 m the tip stopped 15 % of the height short)."""
    q = (math.pi, 0.0)
    html = viz.export_html(tmp_path / "up.html", q=q)
    png = shoot(chromium, html, "browser-workspace-up")
    assert_arm_drawn_at(png, q)
    rows = np.nonzero(classify(png, "tip").any(axis=1))[0]
    assert rows.size and rows.min() < 0.06 * SIZE[1], rows.min()


def _controls_bar(png: Path) -> float:
    """Mean brightness where meshcat's "Open Controls" bar sits (top right, ~245 x 20 px)."""
    rgb = np.asarray(Image.open(png).convert("RGB"), dtype=float) / 255.0
    return float(rgb[2:16, SIZE[0] - 230 : SIZE[0] - 20].mean())


def test_the_control_panel_can_be_hidden(chromium, tmp_path):
    shown = viz.export_html(tmp_path / "shown.html", q=(0.5, 1.0))
    assert _controls_bar(shoot(chromium, shown, "browser-controls")) < 0.3  # a black bar
    hidden = viz.export_html(tmp_path / "hidden.html", q=(0.5, 1.0), controls=False)
    assert _controls_bar(shoot(chromium, hidden, "browser-no-controls")) > 0.8  # background
    png = tmp_path / "hidden-by-screenshot.png"
    viz.screenshot(shown, png, size=SIZE, chromium=chromium, controls=False)
    assert _controls_bar(png) > 0.8


def _picture(argv: list[str], name: str) -> Path:
    ARTIFACTS.mkdir(exist_ok=True)
    png = ARTIFACTS / f"{name}.png"
    before = {p.pid for p in psutil.Process().children(recursive=True)}
    assert main(["picture", *argv, "--out", str(png)]) == 0
    left = [
        p
        for p in psutil.Process().children(recursive=True)
        if p.pid not in before and p.status() != psutil.STATUS_ZOMBIE
    ]
    assert not left, f"processes left running: {left}"
    with Image.open(png) as img:
        assert img.size == SIZE
    print(f"picture: {png}")
    return png


def test_picture_command_fills_the_picture_with_the_arm(chromium):
    q = (0.5, 1.0)
    png = _picture(["--q", str(q[0]), str(q[1])], "picture-fit")
    with viz.Viewer() as v:  # the camera the picture was taken with
        v.display(q)
        camera = v.frame(q, aspect=SIZE[0] / SIZE[1])
    assert_arm_drawn_at(png, q, camera)
    motors = np.asarray(Image.open(png).convert("L"), dtype=float) < 0.45 * 255  # dark grey
    arm = classify(png, "link1") | classify(png, "link2") | classify(png, "tip") | motors
    rows, cols = np.nonzero(arm)
    span = max((cols.max() - cols.min()) / SIZE[0], (rows.max() - rows.min()) / SIZE[1])
    assert span > 0.85, span  # the arm spans the picture, up to the margin
    assert _controls_bar(png) > 0.8


def test_picture_command_at_a_time_of_the_reference(chromium):
    trajectory = pytest.importorskip("pelican_pin.trajectory")
    png = _picture(["--reference", "--time", "1.2", "--framing", "workspace"], "picture-t1.2")
    qd = trajectory.reference(np.array([1.2]))[0][0]
    assert_arm_drawn_at(png, tuple(qd))


def test_picture_command_at_a_time_of_a_saved_simulation(chromium, tmp_path):
    sim = pytest.importorskip("pelican_pin.sim")
    from pelican_pin.control import PDGravity

    run = sim.simulate(
        PDGravity(kp=30.0, kv=[7.0, 3.0], qd=[1.0, -1.0]), [-0.5, 1.0], [0.0, 0.0], 1.0
    )
    run.save_npz(tmp_path / "run.npz")
    argv = ["--from", str(tmp_path / "run.npz"), "--time", "0.4", "--framing", "workspace"]
    png = _picture(argv, "picture-run-0.4")
    t, q = np.asarray(run.t), np.asarray(run.q)
    at = tuple(np.interp(0.4, t, q[:, k]) for k in range(2))
    assert_arm_drawn_at(png, at)
