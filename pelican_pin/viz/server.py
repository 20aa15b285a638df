"""The meshcat server a viewer starts: a subprocess serving on 127.0.0.1 only, stopped once.

meshcat has a helper for this, ``meshcat.servers.zmqserver.start_zmq_server_as_subprocess``; it
is not used because it cannot bind the web server to the loopback address. It runs
``python -m meshcat.servers.zmqserver``, whose ``main`` calls tornado's ``app.listen(port)``
with no address (every IPv4 and IPv6 interface) and has no option to change that. The helper
also reads the two URL lines with no time limit, never drains the server's output pipes
afterwards (the server logs every websocket on stderr and would block once the pipe is full),
stops the server only from ``atexit``, and leaves it running when Python is killed.

So the subprocess here runs meshcat's own bridge, ``ZMQWebSocketBridge``, with its HTTP
``listen`` pinned to 127.0.0.1 (its ZeroMQ socket already is), and prints the two lines
``zmq_url=...`` and ``web_url=...`` as meshcat's server does. A :class:`Server` is stopped by
:meth:`Server.stop` (terminate, wait, kill if it ignores the request), at interpreter exit,
and -- should Python die without either -- by the subprocess itself: a watchdog thread ends it
once its parent process is gone.
"""

from __future__ import annotations

import atexit
import os
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import IO, Any

from ..errors import PelicanError

__all__ = ["LOOPBACK", "Server", "ask_web_url"]

#: The only address a server started by this package listens on.
LOOPBACK = "127.0.0.1"

_START_TIMEOUT = 30.0  # s; a cold start imports tornado and zmq
_STOP_TIMEOUT = 5.0  # s to wait after terminate, then after kill
_WATCH_PERIOD = 0.5  # s between the watchdog's looks at the parent
_ASK_TIMEOUT_MS = 3000  # a live server answers "url" in milliseconds


def _serve_loopback(parent_pid: int) -> None:
    """Body of the server subprocess: meshcat's bridge, with its web server on 127.0.0.1.

    A watchdog thread ends the process when its parent is gone, so no server outlives Python.
    """
    from functools import partial

    from meshcat.servers import zmqserver

    class _LoopbackBridge(zmqserver.ZMQWebSocketBridge):
        def make_app(self) -> Any:
            app = super().make_app()
            app.listen = partial(app.listen, address=LOOPBACK)
            return app

    def watchdog() -> None:
        while os.getppid() == parent_pid:
            time.sleep(_WATCH_PERIOD)
        os._exit(0)

    threading.Thread(target=watchdog, daemon=True).start()
    bridge = _LoopbackBridge(host=LOOPBACK)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    bridge.run()


class Server:
    """A meshcat server subprocess owned by this process (started, then stopped exactly once).

    ``zmq_url`` is its ZeroMQ address and ``web_url`` its web page, both on 127.0.0.1; ``pid``
    its process id. Raises :class:`PelicanError` if the server does not start in time.
    """

    def __init__(self) -> None:
        package_parent = str(Path(__file__).resolve().parents[2])
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(
            p for p in (package_parent, env.get("PYTHONPATH", "")) if p
        )
        # No current folder on its path (-P, and an empty PYTHONPATH entry dropped): a
        # tornado.py or zmq.py where the user runs would be imported, and run, in its place.
        code = (
            "import sys; sys.path = [p for p in sys.path if p not in ('', '.')]; "
            f"from pelican_pin.viz.server import _serve_loopback; _serve_loopback({os.getpid()})"
        )
        # A new session: Ctrl-C in a terminal (or a notebook interrupt) reaches this process,
        # which then stops the server in order, instead of killing the server underneath it.
        self.proc = subprocess.Popen(
            [sys.executable, "-u", "-P", "-c", code],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            env=env,
            start_new_session=True,
        )
        self.pid = self.proc.pid
        lines: queue.Queue[str | None] = queue.Queue()
        threading.Thread(target=self._drain, args=(self.proc.stdout, lines), daemon=True).start()
        try:
            found = self._read_urls(lines)
        except BaseException:
            self.stop()
            raise
        self.zmq_url, self.web_url = found["zmq_url"], found["web_url"]
        _LIVE_SERVERS.add(self)

    def _read_urls(self, lines: queue.Queue[str | None]) -> dict[str, str]:
        found: dict[str, str] = {}
        deadline = time.monotonic() + _START_TIMEOUT
        while len(found) < 2:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise PelicanError(
                    f"the meshcat server did not start within {_START_TIMEOUT:.0f} s"
                )
            try:
                line = lines.get(timeout=remaining)
            except queue.Empty:
                continue
            if line is None:
                raise PelicanError(
                    f"the meshcat server exited at start-up (exit code {self.proc.wait()}); "
                    "check that meshcat is installed (pip install meshcat)"
                )
            key, _, value = line.partition("=")
            if key in ("zmq_url", "web_url"):
                found[key] = value
        return found

    @staticmethod
    def _drain(stream: IO[bytes], lines: queue.Queue[str | None]) -> None:
        # Read the two URL lines, then keep the pipe empty so the server never blocks on it.
        for raw in stream:
            lines.put(raw.decode("utf-8", "replace").strip())
        lines.put(None)

    def alive(self) -> bool:
        """True while the subprocess runs."""
        return self.proc.poll() is None

    def stop(self) -> None:
        """Terminate the server and wait for it (kill it if it ignores the request)."""
        _LIVE_SERVERS.discard(self)
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=_STOP_TIMEOUT)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=_STOP_TIMEOUT)
        if self.proc.stdout is not None:
            self.proc.stdout.close()


_LIVE_SERVERS: set[Server] = set()


@atexit.register
def _stop_all_servers() -> None:
    for server in list(_LIVE_SERVERS):
        server.stop()


def ask_web_url(zmq_url: str) -> str:
    """The web URL of the meshcat server at ``zmq_url``, or :class:`PelicanError` if none answers."""
    import zmq

    if not isinstance(zmq_url, str) or not zmq_url.startswith(("tcp://", "ipc://")):
        raise PelicanError(
            f"zmq_url must be a ZeroMQ address such as 'tcp://127.0.0.1:6000', got {zmq_url!r}"
        )
    sock: zmq.Socket[bytes] = zmq.Context.instance().socket(zmq.REQ)
    sock.setsockopt(zmq.LINGER, 0)
    sock.setsockopt(zmq.RCVTIMEO, _ASK_TIMEOUT_MS)
    try:
        sock.connect(zmq_url)
        sock.send(b"url")
        return sock.recv().decode("utf-8")
    except zmq.Again:
        raise PelicanError(
            f"no meshcat server answers at {zmq_url} (start one with `meshcat-server`, "
            "or leave zmq_url (--zmq-url) unset to let the viewer start its own)"
        ) from None
    except zmq.ZMQError as exc:
        raise PelicanError(f"cannot connect to the meshcat server at {zmq_url!r}: {exc}") from None
    finally:
        sock.close()
