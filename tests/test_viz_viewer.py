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
