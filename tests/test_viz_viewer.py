"""pelican_pin.viz.viewer: a viewer attached to another's server, its options, the tip's path."""

from __future__ import annotations

import numpy as np
import psutil
import pytest

import viz_support as support
from pelican_pin import PelicanError, PelicanParams, viz
from viz_support import Q, book_point

# Fixtures of viz_support, active in this module (no_server_left: autouse)
no_server_left = support.no_server_left


def test_attach_to_a_running_server_leaves_it_running():
    with viz.Viewer() as owner:
        guest = viz.Viewer(zmq_url=owner.zmq_url)
        assert not guest.owns_server and guest.server_pid is None
        assert guest.url == owner.url
        guest.display(Q)
        guest.close()
        assert owner.alive() and psutil.pid_exists(owner.server_pid)
        owner.display([0.0, 0.0])  # the server still answers


def test_a_viewer_whose_server_died_says_so_at_once():
    """Every call waited for zmq's 20 s timeout, then said the server stopped answering."""
    import signal

    with viz.Viewer() as v:
        pid = v.server_pid
        psutil.Process(pid).send_signal(signal.SIGKILL)
        psutil.Process(pid).wait(10)  # (reaped by the viewer's server handle, or gone)
        assert not v.alive()
        for call in (lambda: v.display(Q), lambda: v.static_html()):
            with pytest.raises(
                PelicanError,
                match=rf"^the meshcat server this viewer started \(pid {pid}\) has stopped; close",
            ):
                call()


def test_every_call_on_a_closed_viewer_says_it_is_closed(tmp_path, monkeypatch):
    """Its screenshot looked for Chromium first: without one it said "no Chromium found"."""
    from pelican_pin.viz import screenshots

    monkeypatch.setattr(screenshots, "find_chromium", lambda: None)
    v = viz.Viewer()
    v.close()
    calls = {
        "display": lambda: v.display(Q),
        "draw_path": lambda: v.draw_path(np.zeros((3, 2))),
        "animate": lambda: v.animate([0.0, 1.0], np.zeros((2, 2))),
        "set_camera": lambda: v.set_camera(1.0),
        "static_html": lambda: v.static_html(),
        "export_html": lambda: v.export_html(tmp_path / "x.html"),
        "screenshot": lambda: v.screenshot(tmp_path / "x.png"),
    }
    for name, call in calls.items():
        with pytest.raises(PelicanError, match=r"^this viewer is closed; create a new Viewer$"):
            call()
            pytest.fail(f"{name} ran on a closed viewer")
    assert not v.alive() and list(tmp_path.iterdir()) == []


def test_tip_positions_are_the_books_kinematics():
    q = np.array([Q, [0.0, 0.0], [-2.0, 1.2]])
    with viz.Viewer(params=PelicanParams(l1=0.4, l2=0.2, lc1=0.15, lc2=0.05)) as v:
        assert np.allclose(v.tip_positions(q), book_point(q, 0.4, 0.2), atol=1e-12)
        v.set_camera(1.5, center=(0.1, -0.2), fov=40.0)
        assert v.camera == viz.Camera((0.1, -0.2), 1.5, 40.0)
        with pytest.raises(PelicanError, match="fov"):
            v.set_camera(1.0, fov=180.0)
        with pytest.raises(PelicanError, match="repetitions"):
            v.animate([0.0, 1.0], np.zeros((2, 2)), repetitions=0)
    assert repr(v).startswith("<pelican_pin.viz.Viewer closed")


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


def _clips(v: viz.Viewer) -> list[dict]:
    return [c for c in support.commands(v.static_html()) if c["type"] == "set_animation"]


def _paths(v: viz.Viewer) -> int:
    cmds = support.commands(v.static_html())
    return sum(c["type"] == "set_object" and c["path"] == "/meshcat/pelican/path" for c in cmds)


def test_a_still_replaces_the_animation_and_its_path():
    # After animate(), display(q) left the clip and its path in the scene: the exported page
    # replayed the old motion and ended at its last pose, not at q, and frame(q) framed the
    # old path too; animate(trail=False) kept the first animation's path.
    t = np.linspace(0.0, 2.0, 61)
    q = np.stack([np.linspace(0.0, 1.5, 61), np.linspace(0.0, 1.0, 61)], -1)
    with viz.Viewer() as v:
        v.animate(t, q)
        (clip,) = _clips(v)
        assert clip["animations"] and _paths(v) == 1
        v.display([-1.0, -0.5])
        *_, last = _clips(v)
        assert last["animations"] == [] and _paths(v) == 0  # no clip, no path: the still
        tip = support.last_transform(
            support.commands(v.static_html()), "/meshcat/pelican/visuals/tip_0"
        )
        assert np.allclose(tip[:3, 3], book_point(np.array([-1.0, -0.5]), 0.26, 0.26), atol=1e-12)
        alone = v.frame([-1.0, -0.5])
        v.animate(t, q)
        v.animate(t[:31], -q[:31], trail=False)  # the first one's path goes with its clip
        assert _paths(v) == 0 and _clips(v)[-1]["animations"]
        v.display([-1.0, -0.5])
        assert v.frame([-1.0, -0.5]) == alone
        v.draw_path(q)  # a path drawn on its own stays with a still
        v.display(q[30])
        assert _paths(v) == 1


def test_animate_passes_play_and_repetitions_to_the_page():
    t = np.linspace(0.0, 1.0, 11)
    q = np.stack([t, -t], -1)
    with viz.Viewer() as v:
        v.animate(t, q)
        assert _clips(v)[-1]["options"] == {"play": True, "repetitions": 1}  # the defaults
        v.animate(t, q, play=False, repetitions=3)
        assert _clips(v)[-1]["options"] == {"play": False, "repetitions": 3}


def test_frame_triads_shown_after_a_pose_are_placed_at_it():
    # displayFrames made the triads at the world origin: shown after display(q), they sat
    # there until the next display
    q = np.array([0.7, -1.1])
    with viz.Viewer() as v:
        v.display(q)
        v.set_options(frames=True)
        cmds = support.commands(v.static_html())
    tip = [c for c in cmds if c["type"] == "set_transform" and c["path"].endswith("frames/tip")]
    assert tip, "the tip triad is never placed"
    placed = np.array(tip[-1]["matrix"], dtype=float).reshape(4, 4).T
    assert np.allclose(placed[:3, 3], book_point(q, 0.26, 0.26), atol=1e-12)


def test_an_attached_viewer_sets_its_own_lens_and_clears_another_s_clip():
    # a guest sent the field of view and the look-at point only when they differed from
    # meshcat's defaults, so it kept the owner's (fov 30, off-centre) and the owner's clip
    t = np.linspace(0.0, 1.0, 11)
    with viz.Viewer() as owner:
        owner.animate(t, np.stack([t, -t], -1))
        owner.set_camera(0.9, center=(0.2, 0.05), fov=30.0)
        guest = viz.Viewer(zmq_url=owner.zmq_url)
        try:
            cmds = support.commands(guest.static_html())
            center, distance, fov = support.camera_of(cmds)
            assert (tuple(center), distance, fov) == (
                guest.camera.center,
                guest.camera.distance,
                guest.camera.fov,
            )
            assert guest.camera.center == (0.0, 0.0) and fov == 75.0
            assert _clips(guest)[-1]["animations"] == [] and _paths(guest) == 0
        finally:
            guest.close()
