"""Writing a command's text: to standard output, or atomically to a checked file; naming an arm."""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from .._numbers import shortest
from ..errors import PelicanError
from ..params import PELICAN, PelicanParams, names_a_file

__all__ = ["arm_name", "emit", "params_files", "run_index"]


def arm_name(params: PelicanParams) -> str:
    """``"Table 5.1"``, or ``"Table 5.1 with m2 = 3, l1 = 0.3"`` for another arm."""
    book = PELICAN.as_dict()
    changed = [f"{k} = {shortest(v)}" for k, v in params.as_dict().items() if v != book[k]]
    return "Table 5.1 with " + ", ".join(changed) if changed else "Table 5.1"


def params_files(values: Sequence[str] | None) -> dict[str, str]:
    """The files among ``--params`` values (as :func:`~pelican_pin.params.parse_params` tells
    them from pairs), each once, keyed for :func:`pelican_pin._io.distinct` (``"--params
    NAME"``): none may be an output too."""
    files: dict[str, str] = {}
    seen = set()
    for value in values or ():
        key = os.path.realpath(Path(value).expanduser()) if names_a_file(value) else None
        if key is not None and key not in seen:  # (one file read twice is no clash)
            seen.add(key)
            files[f"--params {value}"] = value
    return files


def run_index(path: object, batch: tuple[int, ...], run: int | None) -> int | None:
    """The run ``--run K`` of a file whose runs form the batch ``batch`` (() for one run): its
    index into the flattened batch, None for a file of one run; else the error saying how to
    choose."""
    if batch:
        runs = math.prod(batch)
        if run is None or not 0 <= run < runs:
            raise PelicanError(
                f"{path} holds a batch of {runs} runs (shape {batch}); choose one with "
                f"--run K, 0 <= K < {runs}" + ("" if run is None else f" (got {run})")
            )
        return run
    if run not in (None, 0):
        raise PelicanError(f"{path} holds a single run; --run {run} does not exist")
    return None


def emit(text: str, out: Path | None, what: str) -> None:
    """``text`` to standard output (``out`` None) or atomically to the checked path ``out``."""
    from .._io import write_text

    if out is None:
        sys.stdout.write(text)
    else:
        write_text(out, text, what)
        print(f"wrote {out}")
