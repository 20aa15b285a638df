"""Writing a command's text: to standard output, or atomically to a checked file."""

from __future__ import annotations

import sys
from pathlib import Path

__all__ = ["emit"]


def emit(text: str, out: Path | None, what: str) -> None:
    """``text`` to standard output (``out`` None) or atomically to the checked path ``out``."""
    from .._io import write_text

    if out is None:
        sys.stdout.write(text)
    else:
        write_text(out, text, what)
        print(f"wrote {out}")
