"""Writing a command's text: to standard output, or atomically to a checked file; naming an arm."""

from __future__ import annotations

import sys
from pathlib import Path

from ..params import PELICAN, PelicanParams

__all__ = ["arm_name", "emit"]


def arm_name(params: PelicanParams) -> str:
    """``"Table 5.1"``, or ``"Table 5.1 with m2 = 3, l1 = 0.3"`` for another arm."""
    book = PELICAN.as_dict()
    changed = [f"{k} = {v:g}" for k, v in params.as_dict().items() if v != book[k]]
    return "Table 5.1 with " + ", ".join(changed) if changed else "Table 5.1"


def emit(text: str, out: Path | None, what: str) -> None:
    """``text`` to standard output (``out`` None) or atomically to the checked path ``out``."""
    from .._io import write_text

    if out is None:
        sys.stdout.write(text)
    else:
        write_text(out, text, what)
        print(f"wrote {out}")
