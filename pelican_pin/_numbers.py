"""What counts as a number in the package's input checks, written once for every module."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["finite_float", "is_real", "shortest"]


def is_real(value: Any) -> bool:
    """A real number: ``int``, ``float`` or a numpy integer/floating scalar, not a bool."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


def finite_float(value: Any) -> float | None:
    """``value`` as a finite float, or None: not a real number, NaN, inf, or an int too large
    for a float (``float(10**400)`` overflows)."""
    if not is_real(value):
        return None
    try:
        x = float(value)
    except OverflowError:
        return None
    return x if math.isfinite(x) else None


def shortest(value: float) -> str:
    """``value`` short (``3``, ``2.0458``), with all its digits when six do not hold it
    (``2.0458001`` printed as ``2.0458``, the book's value, though it differs)."""
    short = f"{value:g}"
    return short if float(short) == value else repr(value)
