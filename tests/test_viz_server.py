"""pelican_pin.viz.server: the meshcat server on 127.0.0.1 only, and always stopped.

It stops when its viewer closes, at interpreter exit, and when its parent process is killed
(its own watchdog). meshcat's own ``meshcat-server`` would serve its page on every interface.
"""

from __future__ import annotations

import signal
import time
import urllib.request

import numpy as np
import psutil
import pytest

import book
import viz_support as support
from pelican_pin import PelicanError, viz
from pelican_pin.viz.server import LOOPBACK, Server, ask_web_url
from viz_support import (
    Q,
    book_point,
    commands,
    free_port,
    last_transform,
    listening_ports,
    our_servers,
    port_of,
    run_python,
    wait_gone,
)

# Fixtures of viz_support, active in this module (no_server_left: autouse)
no_server_left = support.no_server_left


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


def test_attach_without_a_server_fails_fast():
    start = time.monotonic()
    with pytest.raises(PelicanError, match="no meshcat server answers"):
        viz.Viewer(zmq_url=f"tcp://127.0.0.1:{free_port()}")
    assert time.monotonic() - start < 10


def test_server_stops_at_exit_when_never_closed():
    done = run_python(
        """
        from pelican_pin import viz
        v = viz.Viewer()
        print(v.server_pid, flush=True)
        """
    )
    assert done.returncode == 0, done.stderr
    assert wait_gone(int(done.stdout.split()[-1]), within=5)


def test_server_stops_when_its_parent_is_killed():
    done = run_python(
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
    assert wait_gone(int(done.stdout.split()[-1]), within=10)


def test_the_server_imports_nothing_from_the_current_folder(tmp_path, monkeypatch):
    # `python -c` put the current folder first on the server's path: a tornado.py where the
    # user ran `pelican-pin view` was imported and run in place of the library
    for name in ("tornado", "zmq", "meshcat"):
        (tmp_path / f"{name}.py").write_text(
            f"open({str(tmp_path / (name + '.ran'))!r}, 'w').close()\nraise SystemExit(3)\n"
        )
    monkeypatch.chdir(tmp_path)
    server = Server()
    try:
        assert server.alive() and ask_web_url(server.zmq_url) == server.web_url
    finally:
        server.stop()
    assert not list(tmp_path.glob("*.ran"))


def test_a_server_alone_answers_on_loopback_and_stops_once():
    server = Server()
    try:
        assert server.alive() and server.zmq_url.startswith(f"tcp://{LOOPBACK}:")
        assert ask_web_url(server.zmq_url) == server.web_url
        assert server.web_url.startswith(f"http://{LOOPBACK}:")
    finally:
        server.stop()
    assert not server.alive()
    server.stop()  # twice is harmless
    with pytest.raises(PelicanError, match="zmq_url must be a ZeroMQ address"):
        ask_web_url("http://127.0.0.1:7000")
