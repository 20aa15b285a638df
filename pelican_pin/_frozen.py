"""Read-only arrays: results, gains and set points are frozen, and stay so through pickle."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["frozen", "unpickle_frozen"]


def frozen(a: np.ndarray) -> np.ndarray:
    """``a`` as a contiguous read-only array."""
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


def unpickle_frozen(obj: Any, state: dict[str, Any]) -> None:
    """``obj.__setstate__(state)`` for an object whose arrays are read-only: pickle keeps an
    array's data, not its flags, so the arrays of ``state`` (and of its tuples) are frozen
    again before they are restored."""
    for value in state.values():
        for a in value if isinstance(value, tuple) else (value,):
            if isinstance(a, np.ndarray):
                a.setflags(write=False)
    obj.__dict__.update(state)
