"""pelican_pin.viz.shared: one viewer per process for show and animate, closed by shutdown."""

from __future__ import annotations

import psutil

import viz_support as support
from pelican_pin import viz
from viz_support import Q

# Fixtures of viz_support, active in this module (no_server_left: autouse)
no_server_left = support.no_server_left


def test_show_reuses_one_viewer_and_shutdown_stops_it():
    first = viz.show(Q)
    second = viz.show([0.1, 0.2], frames=True)
    assert first is second and first.alive()
    pid = first.server_pid
    third = viz.animate([0.0, 0.5, 1.0], [[0, 0], [0.5, 0.5], [1.0, 1.0]])
    assert third is first
    viz.shutdown()
    assert first.closed and not psutil.pid_exists(pid)
