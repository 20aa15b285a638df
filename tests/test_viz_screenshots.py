"""pelican_pin.viz.screenshots: Chromium found or refused, its arguments checked.

Real pictures are taken in test_browser.py (slow, needs Chromium).
"""

from __future__ import annotations

import numpy as np
import pytest

from pelican_pin import PelicanError, viz
from pelican_pin.viz import screenshots


def test_screenshot_rejects_bad_input(tmp_path):
    with pytest.raises(PelicanError, match="html_path"):
        viz.screenshot(tmp_path / "missing.html", tmp_path / "x.png", chromium="/bin/true")
    page = tmp_path / "p.html"
    page.write_text("<html></html>")
    with pytest.raises(PelicanError, match="size"):
        viz.screenshot(page, tmp_path / "x.png", size=(0, 600), chromium="/bin/true")
    with pytest.raises(PelicanError, match="Chromium failed"):
        viz.screenshot(page, tmp_path / "x.png", chromium="/bin/false")
    # a program that exits 0 without a picture said "Chromium failed (exit code 0): "
    with pytest.raises(
        PelicanError,
        match=r"^Chromium failed \(exit code 0\) and wrote no screenshot \(/bin/true may not be a",
    ):
        viz.screenshot(page, tmp_path / "x.png", chromium="/bin/true")
    # at 0 ms Chromium never ended (the call waited for its timeout, 120 s)
    for budget in (0, 99):
        with pytest.raises(
            PelicanError, match=rf"^budget_ms must be an integer >= 100, got {budget}"
        ):
            viz.screenshot(page, tmp_path / "x.png", budget_ms=budget, chromium="/bin/true")
    assert screenshots.MIN_BUDGET_MS == 100
    assert not (tmp_path / "x.png").exists()


def test_screenshot_writes_only_a_png_and_never_over_its_page(tmp_path):
    # screenshot(page, "shot.jpg") wrote PNG bytes into a .jpg; screenshot(p, p) wrote the PNG
    # over the page it rendered
    page = tmp_path / "p.html"
    page.write_text("<html></html>")
    with pytest.raises(PelicanError, match=r"PNG file .*shot\.jpg.* must end in \.png"):
        viz.screenshot(page, tmp_path / "shot.jpg", chromium="/bin/true")
    with pytest.raises(PelicanError, match=r"must end in \.png"):
        viz.screenshot(page, page, chromium="/bin/true")
    odd = tmp_path / "page.png"  # a page named .png, photographed onto itself
    odd.write_text("<html></html>")
    with pytest.raises(PelicanError, match=r"^html_path and png_path name the same file"):
        viz.screenshot(odd, odd, chromium="/bin/true")
    assert page.read_text() == odd.read_text() == "<html></html>"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.html", "page.png"]


def test_chromium_is_looked_up_or_named(monkeypatch):
    monkeypatch.setattr(screenshots, "find_chromium", lambda: None)
    assert screenshots.chromium_path("/bin/true") == "/bin/true"  # given: used, if it runs
    for missing in ("/opt/no-such-chromium", 3):  # refused before any page is built
        with pytest.raises(PelicanError, match=r"chromium .* is not an executable file"):
            screenshots.chromium_path(missing)
    with pytest.raises(PelicanError, match="no Chromium found on PATH"):
        screenshots.chromium_path(None)
    assert screenshots.window_size((640, 480)) == (640, 480)
    assert screenshots.window_size([640, np.int64(480)]) == (640, 480)  # a list was refused
    for bad in ((640,), [640, 480, 3], (8, 600), (640, True), "640x480", np.array([640, 480])):
        with pytest.raises(PelicanError, match=r"^size \(--size WIDTH HEIGHT\) must be \(width"):
            screenshots.window_size(bad)
