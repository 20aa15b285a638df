"""Input checks shared by the faces: shapes, dtypes, finiteness, with errors naming the argument."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ._numbers import finite_float
from .errors import PelicanError
from .params import PELICAN, PELICAN_LIMITS, JointLimits, PelicanParams

__all__ = [
    "allocation_error",
    "as_float_array",
    "as_vectors",
    "broadcast_vectors",
    "check_params",
    "count",
    "flag",
    "limits_or_book",
    "params_or_book",
    "positive",
    "positive_time",
    "shape_error",
    "tolerance",
]


def as_float_array(name: str, value: Any) -> np.ndarray:
    """``value`` as a float64 array; rejects non-numeric, complex, boolean, NaN and inf.

    Integers and float32 are upcast to float64 (the documented rule: every result is float64).
    """
    if type(value) is np.ndarray:
        arr = value
    elif isinstance(value, np.ma.MaskedArray):  # its entries under the mask are not data
        if np.ma.getmaskarray(value).any():
            raise PelicanError(
                f"{name} is a masked array with masked entries; give the entries to use as a "
                "plain array (numpy.ma.compressed, or filled with numbers you choose)"
            )
        arr = np.asarray(value.data)
    else:
        try:
            arr = np.asarray(value)  # also a plain ndarray from a subclass (np.matrix, ...)
        except (ValueError, TypeError) as exc:  # ragged lists and the like
            raise PelicanError(
                f"{name} must be a numeric array, got {type(value).__name__}: {exc}"
            ) from exc
    kind = arr.dtype.kind
    if kind == "O":  # numpy keeps Python ints beyond 64 bits (10**30) as objects
        arr = _python_numbers(name, arr)
        kind = arr.dtype.kind
    if kind not in "iuf":
        what = {"b": "a boolean", "c": "a complex", "O": "an object", "U": "a string",
                "S": "a bytes"}.get(kind, f"a {arr.dtype}")  # fmt: skip
        raise PelicanError(f"{name} must hold real numbers (int or float), got {what} array")
    arr = arr.astype(np.float64, copy=False)
    if not _all_finite(arr):
        if arr.ndim == 0:  # one number: it has no entries
            raise PelicanError(f"{name} must be a finite number, got {float(arr)!r}")
        raise PelicanError(f"{name} contains NaN or inf; every entry must be finite")
    return arr


#: Arrays up to this size are checked entry by entry; larger ones by their sum first.
_SMALL = 4096


def _all_finite(arr: np.ndarray) -> bool:
    """Every entry is finite. A large array: its sum is finite when every entry is (no
    temporary array; finite entries may still overflow the sum, silently: a finite input is no
    error, and numpy's warnings are not shown); a small one, as fast, entry by entry
    (the warning switched off costs more than the check)."""
    if arr.size <= _SMALL:
        return bool(np.isfinite(arr).all())
    with np.errstate(over="ignore", invalid="ignore"):  # (inf - inf in the sum: NaN)
        total = arr.sum()
    return bool(np.isfinite(total) or np.isfinite(arr).all())


def _python_numbers(name: str, arr: np.ndarray) -> np.ndarray:
    """An object array of Python ints and floats (not bools) as float64; any other object
    array as it is (refused by the caller). An int beyond float64 is refused here."""
    values = arr.ravel().tolist()
    if not values or not all(type(v) in (int, float) for v in values):
        return arr
    try:
        return np.array([float(v) for v in values]).reshape(arr.shape)
    except OverflowError:
        raise PelicanError(
            f"{name} holds an integer too large for float64 (at most about 1.8e308); every "
            "entry must be a finite real number"
        ) from None


def shape_error(name: str, size: int, shape: tuple[int, ...]) -> PelicanError:
    """The error for an argument ``name`` whose last axis is not ``size`` long, saying what the
    last axis holds: the state ``x = [q, q̇]``, a tip target ``p``, or one value per joint."""
    # (x is the state only when 4 long: inequality_ratios' x, y are joint vectors)
    holds = {("x", 4): "the state [q1, q2, q̇1, q̇2]", ("p", 2): "the tip's x, y"}.get((name, size))
    if holds is None:
        holds = "joint 1, joint 2" if size == 2 else f"{size} values"
    return PelicanError(
        f"{name} must have shape (..., {size}) (last axis: {holds}), got shape {shape}"
    )


def as_vectors(name: str, value: Any, size: int = 2) -> np.ndarray:
    """``value`` as a float64 array of shape ``(..., size)``."""
    arr = as_float_array(name, value)
    if arr.ndim == 0 or arr.shape[-1] != size:
        raise shape_error(name, size, arr.shape)
    return arr


def broadcast_vectors(
    named: dict[str, Any], size: int = 2, sizes: dict[str, int] | None = None
) -> list[np.ndarray]:
    """Check each ``(..., size)`` array and broadcast their batch shapes together.

    ``sizes`` gives another last-axis length for some names (``{"x": 4}`` for a state).
    """
    sizes = sizes or {}
    arrays = [as_vectors(name, value, sizes.get(name, size)) for name, value in named.items()]
    try:
        batch = np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
    except ValueError:
        shapes = ", ".join(f"{n} {a.shape}" for n, a in zip(named, arrays))
        raise PelicanError(
            f"batch shapes do not match: {shapes}; the leading axes must be equal or broadcastable"
        ) from None
    return [np.broadcast_to(a, (*batch, a.shape[-1])) for a in arrays]


def allocation_error(batch: tuple[int, ...], per_state: int) -> PelicanError:
    """The error for a batch of states (``per_state`` floats each) numpy could not allocate:
    how much memory it needed, where numpy's ``MemoryError`` would come from deep inside the
    call (a broadcast of (1e5, 1) with (1, 1e5) states)."""
    n = math.prod(batch)
    return PelicanError(
        f"the batch of shape {batch} ({n:,} states) needs about "
        f"{n * per_state * 8 / 1e9:.3g} GB for its inputs and results, more than this machine "
        "can allocate: split it into smaller batches (or pass dask arrays)"
    )


def check_params(params: Any) -> None:
    """Raise unless ``params`` is a :class:`PelicanParams`."""
    if not isinstance(params, PelicanParams):
        raise PelicanError(f"params must be a PelicanParams, got {type(params).__name__}")


def positive_time(name: str, value: Any) -> float:
    """``value`` as a float, which must be a finite number of seconds > 0."""
    arr = as_float_array(name, value)
    if arr.ndim != 0 or not float(arr) > 0.0:
        raise PelicanError(f"{name} must be a number > 0 (seconds), got {value!r}")
    return float(arr)


def count(name: str, value: Any, minimum: int, maximum: int | None = None) -> int:
    """``value`` as an int, which must be an integer (not a bool) ``>= minimum`` (and
    ``<= maximum`` when given, a size the machine can hold)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise PelicanError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if maximum is not None and value > maximum:
        raise PelicanError(f"{name} must be an integer <= {maximum:,}, got {value!r}")
    return int(value)


def flag(name: str, value: Any) -> bool:
    """``value`` checked as a switch: True or False (a numpy bool too), never a truthy other."""
    if not isinstance(value, (bool, np.bool_)):
        raise PelicanError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def positive(name: str, value: Any, unit: str = "") -> float:
    """``value`` as a float, which must be a finite number > 0 (``unit``, e.g. ``" (seconds)"``,
    is said in the message)."""
    x = finite_float(value)
    if x is None or not x > 0:
        raise PelicanError(f"{name} must be a finite number > 0{unit}, got {value!r}")
    return x


def tolerance(tol: Any, name: str = "tol") -> float:
    """``tol`` as a float, which must be a finite number >= 0."""
    x = finite_float(tol)
    if x is None or not x >= 0:
        raise PelicanError(f"{name} must be a finite number >= 0, got {tol!r}")
    return x


def params_or_book(params: Any) -> PelicanParams:
    """``params`` checked, with None meaning the book's arm (Table 5.1)."""
    if params is None:
        return PELICAN
    check_params(params)
    return params


def limits_or_book(limits: Any) -> JointLimits:
    """``limits`` checked, with None meaning the shipped URDF's (:data:`PELICAN_LIMITS`)."""
    if limits is None:
        return PELICAN_LIMITS
    if not isinstance(limits, JointLimits):
        raise PelicanError(f"limits must be a JointLimits, got {type(limits).__name__}")
    return limits
