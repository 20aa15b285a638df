"""Kinematics through Pinocchio in the book frame: fk, Jacobians, singularities (Sect. 5.1), IK
(Sect. 5.2)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike

from .. import analytic
from .._validate import as_vectors, broadcast_vectors, tolerance
from ..face import Array, IKSolutions
from ..params import PelicanParams
from .context import Context, context, is_dask, lazily, per_state

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = [
    "det_jacobian",
    "fk",
    "ik",
    "is_singular",
    "jacobian",
    "jacobian_dot",
]


# --- kinematics (Sects. 5.1, 5.2) ----------------------------------------------------------


def _fk_one(ctx: Context, q: np.ndarray) -> np.ndarray:
    pin = ctx.pin
    pin.forwardKinematics(ctx.model, ctx.data, q)
    placement = pin.updateFramePlacement(ctx.model, ctx.data, ctx.tip)
    return (ctx.world_base.actInv(placement).translation)[:2]


def _jacobian_one(ctx: Context, q: np.ndarray) -> np.ndarray:
    pin = ctx.pin
    jac = pin.computeFrameJacobian(ctx.model, ctx.data, q, ctx.tip, pin.LOCAL_WORLD_ALIGNED)
    return (ctx.rot_t @ jac[:3])[:2]


def fk(
    q: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """Tip position ``[x, y]`` in the book frame (Sect. 5.1), from Pinocchio; shape (..., 2)."""
    ctx = context(params, model)
    if is_dask(q):
        return lazily(fk, (q,), params, model)
    q = as_vectors("q", q)
    return per_state(lambda qi: _fk_one(ctx, qi), [q], (2,))


def jacobian(
    q: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """Jacobian ``J(q)`` with ``ẋ = J q̇`` (Sect. 5.1): in-plane rows of the tip's
    ``LOCAL_WORLD_ALIGNED`` frame Jacobian, in the book frame; shape (..., 2, 2)."""
    ctx = context(params, model)
    if is_dask(q):
        return lazily(jacobian, (q,), params, model)
    q = as_vectors("q", q)
    return per_state(lambda qi: _jacobian_one(ctx, qi), [q], (2, 2))


def jacobian_dot(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """``J̇(q, q̇)`` (``ẍ = J̇ q̇ + J q̈``) from Pinocchio's Jacobian time variation; (..., 2, 2)."""
    ctx = context(params, model)
    if is_dask(q, dq):
        return lazily(jacobian_dot, (q, dq), params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    pin = ctx.pin

    def one(qi: np.ndarray, dqi: np.ndarray) -> np.ndarray:
        pin.computeJointJacobiansTimeVariation(ctx.model, ctx.data, qi, dqi)
        djac = pin.getFrameJacobianTimeVariation(
            ctx.model, ctx.data, ctx.tip, pin.LOCAL_WORLD_ALIGNED
        )
        return (ctx.rot_t @ djac[:3])[:2]

    return per_state(one, [q, dq], (2, 2))


def det_jacobian(
    q: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """Determinant of the Pinocchio Jacobian (``l1 l2 sin q2`` in the book, Fig. 5.4); (...)."""
    ctx = context(params, model)
    if is_dask(q):
        return lazily(det_jacobian, (q,), params, model)
    q = as_vectors("q", q)

    def one(qi: np.ndarray) -> float:
        j = _jacobian_one(ctx, qi)
        return j[0, 0] * j[1, 1] - j[0, 1] * j[1, 0]

    return per_state(one, [q], ())


def is_singular(
    q: ArrayLike,
    *,
    tol: float = 1e-9,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> np.ndarray:
    """True where ``|det J(q)| <= tol · l1 l2`` (``l1``, ``l2`` measured on the model)."""
    tol = tolerance(tol)
    ctx = context(params, model)
    return np.abs(det_jacobian(q, model=ctx.model)) <= tol * ctx.l1 * ctx.l2


def ik(
    p: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
    on_unreachable: Literal["raise", "nan"] = "raise",
    tol: float = 1e-9,
) -> IKSolutions:
    """Inverse kinematics (Sect. 5.2), ``(q_pos, q_neg)`` as in :func:`pelican_pin.analytic.ik`.

    Pure kinematics: the closed form of the analytic face evaluated with the link lengths
    measured on the model (so a URDF with another ``l1`` or ``l2`` gives other angles).
    """
    ctx = context(params, model)
    return analytic.ik(p, params=ctx.kin_params(), on_unreachable=on_unreachable, tol=tol)
