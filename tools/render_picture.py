"""Render docs/pelican.png: the arm drawn by pelican_pin.viz, photographed by headless Chromium.

The arm stands at ``q = b = (π/4, π/3)``, the centre the reference (5.7) oscillates about, with
the tip's path along (5.7) over 0-10 s drawn as a line. Everything is the library's own: the
static meshcat page, the framing that fits the arm and the path (``Viewer.frame``), the hidden
control panel and the screenshot (``Viewer.screenshot``).

    python tools/render_picture.py [--out docs/pelican.png]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from pelican_pin import PelicanError, viz
from pelican_pin.trajectory import reference

ROOT = Path(__file__).resolve().parent.parent
SIZE = (560, 600)  # px: the arm and the path fill a slightly tall picture


def render(out: Path) -> Path:
    """Draw the picture into ``out`` (PNG) and return it."""
    q = np.array([math.pi / 4, math.pi / 3])
    qd = reference(np.linspace(0.0, 10.0, 1001)).q
    with viz.Viewer() as viewer:
        viewer.draw_path(qd)
        viewer.display(q)
        viewer.frame(q, aspect=SIZE[0] / SIZE[1])
        return viewer.screenshot(out, size=SIZE, controls=False)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "pelican.png")
    args = parser.parse_args(argv)
    try:
        out = render(args.out)
    except PelicanError as exc:
        print(f"render_picture: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {out} ({out.stat().st_size / 1e3:.0f} kB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
