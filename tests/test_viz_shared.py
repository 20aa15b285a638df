"""pelican_pin.viz.shared: one viewer per process for show and animate, closed by shutdown."""

from __future__ import annotations

import psutil
import pytest

import viz_support as support
from pelican_pin import PelicanError, viz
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


def test_show_logs_the_url_prints_nothing_and_returns_it(capsys, caplog):
    with caplog.at_level("INFO", logger="pelican_pin.viz"):
        viewer = viz.show(Q)
        again = viz.show(Q)
    try:
        assert capsys.readouterr() == ("", "")  # the library never prints
        logged = [r.getMessage() for r in caplog.records if r.name == "pelican_pin.viz"]
        assert logged == [f"meshcat viewer: {viewer.url}"]  # once: the second call reuses it
        assert again is viewer and viewer.url.startswith("http://127.0.0.1:")
        assert viewer.url in repr(viewer)  # what a notebook or a REPL shows
    finally:
        viz.shutdown()


def test_open_is_checked_and_honoured_when_the_viewer_is_reused(monkeypatch):
    """show(q, open="yes please") on the shared viewer was accepted and opened nothing."""
    import webbrowser

    opened = []
    monkeypatch.setattr(webbrowser, "open", lambda url, *a, **k: opened.append(url) or True)
    try:
        first = viz.show(Q)
        assert opened == []
        for call in (lambda: viz.show(Q, open="yes please"), lambda: viz.animate(
                [0.0, 1.0], [[0.0, 0.0], [1.0, 1.0]], open=1)):  # fmt: skip
            with pytest.raises(PelicanError, match=r"^open must be True or False, got "):
                call()
        assert viz.show(Q, open=True) is first
        assert opened == [first.url]
    finally:
        viz.shutdown()
