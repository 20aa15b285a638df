"""Pictures of a saved page: headless Chromium draws it (software WebGL) and writes a PNG.

This is what ``pelican-pin picture``, :func:`pelican_pin.viz.picture` and
:meth:`pelican_pin.viz.Viewer.screenshot` photograph with, so it ships with the package.
Chromium runs with a fresh temporary profile and no network services, in its own process
group, which is killed when it is done or out of time.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from .._io import distinct, output_path, write_bytes
from .._validate import count, flag, positive_time
from ..errors import PelicanError
from .page import hide_controls

__all__ = [
    "BUDGET_MS",
    "CHROMIUM_NAMES",
    "chromium_path",
    "find_chromium",
    "render",
    "screenshot",
    "window_size",
]

#: Executable names tried, in order, by :func:`find_chromium`.
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
#: Virtual time a page is given to draw before the picture is taken, ms.
BUDGET_MS = 5000
#: The least ``budget_ms`` taken: Chromium never ends at 0 (it waited for ``timeout``), and
#: hung 3 times in 5 at 1 ms.
MIN_BUDGET_MS = 100


def find_chromium() -> str | None:
    """Path of a Chromium (or Chrome) executable on ``PATH``, or None."""
    for name in CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


def chromium_path(chromium: str | None) -> str:
    """``chromium``, or the one :func:`find_chromium` finds; :class:`PelicanError` if none."""
    if chromium is not None:  # a given one must be there: checked before any page is built
        found = shutil.which(chromium) if isinstance(chromium, (str, os.PathLike)) else None
        if found is None:
            raise PelicanError(
                f"chromium {chromium!r} is not an executable file (give the path of a Chromium "
                "or Chrome executable, or None to find one on PATH)"
            )
        return found
    exe = find_chromium()
    if exe is None:
        raise PelicanError(
            f"no Chromium found on PATH (tried {', '.join(CHROMIUM_NAMES)}); install one, "
            "e.g. `apt-get install chromium` (Debian; `make browser` does it)"
        )
    return exe


def window_size(size: Any) -> tuple[int, int]:
    """``size`` checked as a (width, height) tuple (or list) of ints in 16..8192, px."""
    if (
        not isinstance(size, (tuple, list))
        or len(size) != 2
        or not all(
            isinstance(v, (int, np.integer)) and not isinstance(v, bool) and 16 <= v <= 8192
            for v in size
        )
    ):
        raise PelicanError(
            "size (--size WIDTH HEIGHT) must be (width, height), two ints in 16..8192, "
            f"got {size!r}"
        )
    return int(size[0]), int(size[1])


def render(exe: str, page: Path, size: tuple[int, int], budget_ms: int, timeout: float) -> bytes:
    """The PNG bytes of ``page`` drawn by the Chromium ``exe`` (see :func:`screenshot`)."""
    import signal

    with tempfile.TemporaryDirectory(prefix="pelican-chromium-") as tmp:
        shot = Path(tmp) / "shot.png"
        cmd = [
            exe,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--no-first-run",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={Path(tmp) / 'profile'}",
            f"--window-size={size[0]},{size[1]}",
            f"--virtual-time-budget={budget_ms}",
            f"--screenshot={shot}",
            page.as_uri(),
        ]
        proc = subprocess.Popen(
            cmd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            start_new_session=True,
        )
        try:
            _, err = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
            raise PelicanError(f"Chromium did not finish within {timeout:g} s") from None
        finally:
            if hasattr(os, "killpg"):  # helper processes Chromium may leave in its group
                with contextlib.suppress(ProcessLookupError, PermissionError):
                    os.killpg(proc.pid, signal.SIGKILL)
        if proc.returncode != 0 or not shot.is_file():
            tail = "\n".join(err.decode("utf-8", "replace").strip().splitlines()[-5:])
            raise PelicanError(
                f"Chromium failed (exit code {proc.returncode}) and wrote no screenshot"
                + (f": {tail}" if tail else f" ({exe} may not be a Chromium)")
            )
        return shot.read_bytes()


def screenshot(
    html_path: str | os.PathLike[str],
    png_path: str | os.PathLike[str],
    *,
    size: tuple[int, int] = (800, 600),
    budget_ms: int = BUDGET_MS,
    timeout: float = 120.0,
    chromium: str | None = None,
    controls: bool = True,
) -> Path:
    """Render a page written by :func:`~pelican_pin.viz.export_html` in headless Chromium and
    save a PNG.

    Chromium runs with a fresh temporary profile, no network services, software WebGL, and
    ``budget_ms`` of virtual time for the page to draw (at least :data:`MIN_BUDGET_MS`); it is
    killed (its whole process group) after ``timeout`` seconds. The PNG is written atomically,
    to a ``.png`` file; ``controls=False`` hides meshcat's control panel (in a copy of the
    page). The sandbox is off (``--no-sandbox``) so that it runs as root in containers: render
    only pages you wrote yourself.
    """
    exe = chromium_path(chromium)
    page = Path(html_path).resolve() if isinstance(html_path, (str, os.PathLike)) else None
    if page is None or not page.is_file():
        raise PelicanError(f"html_path must be an existing HTML file, got {html_path!r}")
    target = output_path(png_path, "PNG file", (".png",))
    distinct(html_path=page, png_path=target)  # never the PNG over its own page
    size = window_size(size)
    budget_ms = count("budget_ms", budget_ms, MIN_BUDGET_MS)
    timeout = positive_time("timeout", timeout)
    if flag("controls", controls):
        return write_bytes(target, render(exe, page, size, budget_ms, timeout), "PNG file")
    with tempfile.TemporaryDirectory(prefix="pelican-page-") as tmp:
        copy = Path(tmp) / page.name
        copy.write_text(hide_controls(page.read_text(encoding="utf-8")), encoding="utf-8")
        png = render(exe, copy, size, budget_ms, timeout)
    return write_bytes(target, png, "PNG file")
