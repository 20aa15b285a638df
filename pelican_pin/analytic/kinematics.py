"""Kinematics of the Pelican, batched: direct (Sect. 5.1), Jacobians, singularities, inverse
(Sect. 5.2)."""

from __future__ import annotations

from functools import partial
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from .._dask import ik_lazily, is_dask
from .._engine import evaluate as _evaluate
from .._validate import as_vectors, params_or_book, tolerance
from ..errors import PelicanError
from ..face import IKSolutions
from ..params import PelicanParams
from ..quantities import QUANTITIES as _Q
from .options import Backend, arm

__all__ = ["det_jacobian", "fk", "ik", "is_singular", "jacobian", "jacobian_dot"]


def _vec(a1: np.ndarray, a2: np.ndarray) -> np.ndarray:
    return np.stack(np.broadcast_arrays(a1, a2), -1)


# --- kinematics (Sect. 5.1) -------------------------------------------------------------------


def fk(
    q: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Tip position ``[x, y]`` in the book frame (direct kinematics, Sect. 5.1), shape (..., 2)."""
    return _evaluate(_Q["fk"], (q,), arm(params), out, workers, backend)


def jacobian(
    q: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Analytic Jacobian ``J(q) = ∂φ/∂q`` with ``ẋ = J q̇`` (Sect. 5.1), shape (..., 2, 2)."""
    return _evaluate(_Q["jacobian"], (q,), arm(params), out, workers, backend)


def jacobian_dot(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Time derivative ``J̇(q, q̇)``, so that ``ẍ = J̇ q̇ + J q̈``; shape (..., 2, 2)."""
    return _evaluate(_Q["jacobian_dot"], (q, dq), arm(params), out, workers, backend)


def det_jacobian(
    q: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``det J(q) = l1 l2 sin q2``: zero when stretched out or bent over (Fig. 5.4's pose); shape (...)."""
    return _evaluate(_Q["det_jacobian"], (q,), arm(params), out, workers, backend)


def is_singular(
    q: ArrayLike, *, tol: float = 1e-9, params: PelicanParams | None = None
) -> np.ndarray:
    """True where ``|det J(q)| <= tol · l1 l2`` (``q2`` within about ``tol`` rad of 0 or ±π)."""
    tol = tolerance(tol)
    arm = params_or_book(params)
    return np.abs(det_jacobian(q, params=arm)) <= tol * arm.l1 * arm.l2


def ik(
    p: ArrayLike,
    *,
    params: PelicanParams | None = None,
    on_unreachable: Literal["raise", "nan"] = "raise",
    tol: float = 1e-9,
) -> IKSolutions:
    """Inverse kinematics (Sect. 5.2): both joint solutions reaching tip position ``p``.

    Returns :class:`~pelican_pin.face.IKSolutions` ``(q_pos, q_neg)``, each of shape (..., 2): ``q_pos`` has ``q2 = +acos(c) >= 0``
    (elbow bent counter-clockwise, ``det J >= 0``), ``q_neg`` has ``q2 = -acos(c) <= 0``, with
    ``c = (x² + y² - l1² - l2²) / (2 l1 l2)`` and
    ``q1 = atan2(x, -y) - atan2(l2 sin q2, l1 + l2 cos q2)`` wrapped to ``(-π, π]``.
    On the workspace boundary (``r = l1 + l2`` or ``r = |l1 - l2|``) the two coincide.

    A target outside the annulus ``|l1 - l2| <= r <= l1 + l2`` raises :class:`PelicanError`
    (``on_unreachable="raise"``) or yields NaN rows (``"nan"``, for batches). Targets outside
    by at most ``tol`` (relative to ``2 l1 l2`` in ``c``) are projected onto the boundary.
    A dask target gives two lazy dask arrays (an unreachable target raises when its block is
    computed).
    """
    params = params_or_book(params)
    if on_unreachable not in ("raise", "nan"):
        raise PelicanError(f"on_unreachable must be 'raise' or 'nan', got {on_unreachable!r}")
    tol = tolerance(tol)
    if is_dask(p):
        lazy = ik_lazily(partial(ik, params=params, on_unreachable=on_unreachable, tol=tol), p)
        return IKSolutions(*lazy)
    p = as_vectors("p", p)
    x, y = p[..., 0], p[..., 1]
    l1, l2 = params.l1, params.l2
    with np.errstate(over="ignore", invalid="ignore"):  # a target 1e200 m away: unreachable
        c = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    bad = ~(np.abs(c) <= 1.0 + tol)
    if on_unreachable == "raise" and np.any(bad):
        r = np.hypot(x, y)[bad].ravel()[0]
        where = "" if p.ndim == 1 else f" (first of {int(np.count_nonzero(bad))} bad targets)"
        raise PelicanError(
            f"target p is unreachable{where}: distance {r:.6g} m from the shoulder; reachable "
            f"targets lie in the annulus {abs(l1 - l2):.6g} m <= r <= {l1 + l2:.6g} m "
            "(use on_unreachable='nan' to get NaN for such targets in a batch)"
        )
    # q2 = acos(c), evaluated as 2 atan2(√((l1+l2)² - r²), √(r² - (l1-l2)²)) with both
    # differences factored: the book's acos loses the digits of r² near either boundary (at
    # r = 6e-8 m, fk(ik(p)) was off by 1e-10 m); this form keeps them. Within tol outside,
    # the negative factors are clipped to zero: the target is projected onto the boundary.
    r = np.hypot(x, y)
    with np.errstate(over="ignore", invalid="ignore"):  # (rows beyond reach become NaN below)
        outer = np.maximum((l1 + l2 - r) * (l1 + l2 + r), 0.0)
        inner = np.maximum((r - abs(l1 - l2)) * (r + abs(l1 - l2)), 0.0)
    q2 = 2.0 * np.arctan2(np.sqrt(outer), np.sqrt(inner))
    base = np.arctan2(x, -y)
    out = []
    for sign in (1.0, -1.0):
        q2s = sign * q2
        q1 = base - np.arctan2(l2 * np.sin(q2s), l1 + l2 * np.cos(q2s))
        q1 = np.pi - np.mod(np.pi - q1, 2.0 * np.pi)  # wrap to (-π, π]; np.mod of a tiny
        q1 = np.where(q1 > -np.pi, q1, np.pi)  # negative number rounds to 2π, leaving -π
        sol = _vec(q1, q2s)
        if np.any(bad):
            sol = np.where(bad[..., None], np.nan, sol)
        out.append(sol)
    return IKSolutions(out[0], out[1])
