"""Gains and desired motions of the controllers, and the batched products their laws use."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validate import as_float_array, as_vectors, broadcast_vectors
from ..errors import PelicanError

__all__ = ["Desired", "bmv", "check_time", "desired_motion", "full", "gain_matrix"]

#: A desired motion: ``t -> (qd, q̇d, q̈d)``, three ``(..., 2)`` arrays.
Desired = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]


def gain_matrix(name: str, value: ArrayLike, spd: bool = True) -> np.ndarray:
    """A 2×2 gain matrix from a scalar (``k I``), two numbers (diagonal) or a 2×2 matrix.

    With ``spd`` (the default) the matrix must be symmetric positive definite, as the
    stability proofs of chapters 6–11 require; otherwise :class:`PelicanError` says why.
    """
    arr = as_float_array(name, value)
    if arr.ndim == 0:
        k = float(arr) * np.eye(2)
    elif arr.shape == (2,):
        k = np.diag(arr)
    elif arr.shape == (2, 2):
        k = arr.copy()
    else:
        raise PelicanError(
            f"{name} must be a scalar, two numbers (a diagonal matrix) or a 2x2 matrix, "
            f"got shape {arr.shape}"
        )
    if spd:
        scale = max(float(np.abs(k).max()), 1e-300)
        if np.abs(k - k.T).max() > 1e-12 * scale:
            raise PelicanError(
                f"{name} must be symmetric (the book's stability proofs need a symmetric "
                f"positive definite gain), got {k.tolist()}"
            )
        k = 0.5 * (k + k.T)
        eig = np.linalg.eigvalsh(k)
        if eig[0] <= 0.0:
            raise PelicanError(
                f"{name} must be positive definite (the book's stability proofs need it), "
                f"its eigenvalues are {eig.tolist()}"
            )
    k.setflags(write=False)
    return k


def _const_vector(name: str, value: ArrayLike) -> np.ndarray:
    arr = as_vectors(name, value).copy()
    arr.setflags(write=False)
    return arr


def desired_motion(qd: ArrayLike | Desired | None = None) -> tuple[Desired, bool]:
    """``(fn, constant)`` with ``fn(t) -> (qd, q̇d, q̈d)`` for a set point, a callable or (5.7).

    ``qd`` may be None (the reference trajectory (5.7) from :mod:`pelican_pin.trajectory`),
    a constant ``(..., 2)`` array (zero derivatives), or a callable ``t -> (qd, q̇d, q̈d)``
    returning three ``(..., 2)`` arrays for a scalar ``t`` (checked once at ``t = 0``).
    """
    if qd is None:
        from ..trajectory import book_reference

        def fn(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            if t < 0.0:  # (the controllers have checked that t is one finite number)
                raise PelicanError(f"t must be >= 0 s (eq. (5.7) starts at t = 0), got {t:.6g}")
            return book_reference(t)

        _check_desired(fn, "the reference trajectory (5.7)")
        return fn, False
    if callable(qd):
        _check_desired(qd, "qd")
        return qd, False
    pos = _const_vector("qd", qd)
    zero = np.zeros_like(pos)
    zero.setflags(write=False)

    def const(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return pos, zero, zero

    return const, True


def _check_desired(fn: Desired, what: str) -> None:
    try:
        out = fn(0.0)
    except PelicanError:
        raise
    except Exception as exc:
        raise PelicanError(f"{what} failed when called at t = 0: {exc}") from exc
    if not (isinstance(out, tuple) and len(out) == 3):
        raise PelicanError(
            f"{what} must return a tuple (qd, dqd, ddqd) of (..., 2) arrays, got {type(out).__name__}"
        )
    broadcast_vectors({"qd": out[0], "dqd": out[1], "ddqd": out[2]})


_TILES: dict[tuple[bytes, tuple[int, ...]], np.ndarray] = {}


def full(a: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """``a`` of shape (2,) repeated to ``shape`` (..., 2), cached: numpy's loops over a (2,)
    operand broadcast against an (N, 2) batch are about 4x slower than over two (N, 2) arrays,
    and a controller in a simulation meets the same batch shape at every stage."""
    if a.shape == shape or a.ndim != 1:
        return a
    key = (a.tobytes(), shape)
    tile = _TILES.get(key)
    if tile is None:
        if len(_TILES) > 64:
            _TILES.clear()
        tile = np.broadcast_to(a, shape).copy()
        tile.flags.writeable = False
        _TILES[key] = tile
    return tile


def bmv(m: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``M x`` for batches ``M`` (..., 2, 2) and ``x`` (..., 2)."""
    return (m @ x[..., None])[..., 0]


def check_time(t: Any) -> float:
    """``t`` as a float: one scalar time, shared by the whole batch."""
    arr = as_float_array("t", t)
    if arr.ndim != 0:
        raise PelicanError(
            f"t must be a scalar time (the whole batch shares it), got shape {arr.shape}"
        )
    return float(arr)
