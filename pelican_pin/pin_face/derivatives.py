"""Derivatives, regressor and base parameters through Pinocchio's derivative algorithms."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .._validate import as_vectors, broadcast_vectors
from ..face import Array
from ..params import PelicanParams
from .context import Context, context, is_dask, lazily, per_state

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = [
    "base_parameters",
    "coriolis_torque_dq",
    "coriolis_torque_dv",
    "energy_regressor",
    "forward_dynamics_dq",
    "forward_dynamics_dv",
    "gravity_dq",
    "inertia_inverse",
    "regressor",
    "state_derivative_dtau",
    "state_derivative_dx",
    "torque_dq",
    "torque_dv",
]


# --- derivatives (computeRNEADerivatives, computeABADerivatives, ...) and the regressor ----------


def _rnea_derivatives(ctx: Context, q: np.ndarray, v: np.ndarray, a: np.ndarray):
    """Copies of ``(∂τ/∂q, ∂τ/∂q̇, ∂τ/∂q̈)`` (Pinocchio returns views into its ``Data``)."""
    out = ctx.pin.computeRNEADerivatives(ctx.model, ctx.data, q, v, a)
    return tuple(np.array(m) for m in out)


def _aba_derivatives(ctx: Context, q: np.ndarray, v: np.ndarray, tau: np.ndarray):
    """Copies of ``(∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ)``, the last made symmetric from its upper triangle."""
    dq, dv, dtau = (
        np.array(m) for m in ctx.pin.computeABADerivatives(ctx.model, ctx.data, q, v, tau)
    )
    return dq, dv, np.triu(dtau) + np.triu(dtau, 1).T


def torque_dq(
    q: ArrayLike,
    dq: ArrayLike,
    ddq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """``∂τ/∂q`` (5.3)–(5.4) from ``computeRNEADerivatives``; shape (..., 2, 2)."""
    ctx = context(params, model)
    if is_dask(q, dq, ddq):
        return lazily(torque_dq, (q, dq, ddq), params, model)
    q, dq, ddq = broadcast_vectors({"q": q, "dq": dq, "ddq": ddq})
    return per_state(lambda qi, vi, ai: _rnea_derivatives(ctx, qi, vi, ai)[0], [q, dq, ddq], (2, 2))


def torque_dv(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """``∂τ/∂q̇`` from ``computeRNEADerivatives`` (at ``q̈ = 0``; it does not depend on ``q̈``)."""
    ctx = context(params, model)
    if is_dask(q, dq):
        return lazily(torque_dv, (q, dq), params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    zero = np.zeros(2)
    return per_state(lambda qi, vi: _rnea_derivatives(ctx, qi, vi, zero)[1], [q, dq], (2, 2))


def gravity_dq(
    q: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """``∂g/∂q`` (5.3)–(5.4) from ``computeGeneralizedGravityDerivatives``; shape (..., 2, 2)."""
    ctx = context(params, model)
    if is_dask(q):
        return lazily(gravity_dq, (q,), params, model)
    q = as_vectors("q", q)
    pin = ctx.pin
    return per_state(
        lambda qi: np.array(pin.computeGeneralizedGravityDerivatives(ctx.model, ctx.data, qi)),
        [q],
        (2, 2),
    )


def coriolis_torque_dq(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """``∂(C q̇)/∂q``: ``∂rnea/∂q`` at ``q̈ = 0`` minus ``∂g/∂q``, both from Pinocchio; (..., 2, 2)."""
    ctx = context(params, model)
    if is_dask(q, dq):
        return lazily(coriolis_torque_dq, (q, dq), params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    pin, zero = ctx.pin, np.zeros(2)

    def one(qi: np.ndarray, vi: np.ndarray) -> np.ndarray:
        dg = np.array(pin.computeGeneralizedGravityDerivatives(ctx.model, ctx.data, qi))
        return _rnea_derivatives(ctx, qi, vi, zero)[0] - dg

    return per_state(one, [q, dq], (2, 2))


def coriolis_torque_dv(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """``∂(C q̇)/∂q̇``: ``∂rnea/∂q̇`` (gravity does not depend on ``q̇``); shape (..., 2, 2)."""
    return torque_dv(q, dq, params=params, model=model)


def inertia_inverse(
    q: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """``M(q)⁻¹`` from ``computeMinverse`` (its upper triangle, mirrored); shape (..., 2, 2)."""
    ctx = context(params, model)
    if is_dask(q):
        return lazily(inertia_inverse, (q,), params, model)
    q = as_vectors("q", q)

    def one(qi: np.ndarray) -> np.ndarray:
        m = np.array(ctx.pin.computeMinverse(ctx.model, ctx.data, qi))
        return np.triu(m) + np.triu(m, 1).T

    return per_state(one, [q], (2, 2))


def forward_dynamics_dq(
    q: ArrayLike,
    dq: ArrayLike,
    tau: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """``∂q̈/∂q`` from ``computeABADerivatives``; shape (..., 2, 2)."""
    ctx = context(params, model)
    if is_dask(q, dq, tau):
        return lazily(forward_dynamics_dq, (q, dq, tau), params, model)
    q, dq, tau = broadcast_vectors({"q": q, "dq": dq, "tau": tau})
    return per_state(lambda qi, vi, ti: _aba_derivatives(ctx, qi, vi, ti)[0], [q, dq, tau], (2, 2))


def forward_dynamics_dv(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """``∂q̈/∂q̇`` from ``computeABADerivatives`` (at ``τ = 0``; it does not depend on ``τ``)."""
    ctx = context(params, model)
    if is_dask(q, dq):
        return lazily(forward_dynamics_dv, (q, dq), params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    zero = np.zeros(2)
    return per_state(lambda qi, vi: _aba_derivatives(ctx, qi, vi, zero)[1], [q, dq], (2, 2))


def state_derivative_dx(
    x: ArrayLike,
    tau: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """``∂f/∂x = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]]`` from ``computeABADerivatives``; (..., 4, 4)."""
    ctx = context(params, model)
    if is_dask(x, tau):
        return lazily(state_derivative_dx, (x, tau), params, model)
    x, tau = broadcast_vectors({"x": x, "tau": tau}, sizes={"x": 4})

    def one(xi: np.ndarray, ti: np.ndarray) -> np.ndarray:
        dq, dv, _ = _aba_derivatives(ctx, xi[:2], xi[2:], ti)
        return np.block([[np.zeros((2, 2)), np.eye(2)], [dq, dv]])

    return per_state(one, [x, tau], (4, 4))


def state_derivative_dtau(
    x: ArrayLike,
    tau: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """``∂f/∂τ = [[0], [∂q̈/∂τ]]`` from ``computeABADerivatives``; shape (..., 4, 2)."""
    ctx = context(params, model)
    if is_dask(x, tau):
        return lazily(state_derivative_dtau, (x, tau), params, model)
    x, tau = broadcast_vectors({"x": x, "tau": tau}, sizes={"x": 4})

    def one(xi: np.ndarray, ti: np.ndarray) -> np.ndarray:
        return np.vstack([np.zeros((2, 2)), _aba_derivatives(ctx, xi[:2], xi[2:], ti)[2]])

    return per_state(one, [x, tau], (4, 2))


def _to_theta(ctx: Context, full: Any, at_rest: Any) -> np.ndarray:
    """Columns ``[a, b, d, θ4, θ5]`` from a Pinocchio regressor (``(..., 20)`` rows) at a state
    and at the same ``q`` at rest (see the module text)."""
    first, axial = ctx.directions()
    full, at_rest = np.asarray(full), np.asarray(at_rest)
    zz1, zz2 = full[..., :10] @ axial[0], full[..., 10:] @ axial[1]
    mx1, mx2 = full[..., :10] @ first[0], full[..., 10:] @ first[1]
    theta5 = at_rest[..., 10:] @ first[1]
    return np.stack([zz1, (mx2 - theta5) / ctx.l1, zz2 - zz1, mx1, theta5], -1)


def regressor(
    q: ArrayLike,
    dq: ArrayLike,
    ddq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """``Y`` with ``τ = Y θ`` from ``computeJointTorqueRegressor`` mapped onto ``θ``; (..., 2, 5)."""
    ctx = context(params, model)
    if is_dask(q, dq, ddq):
        return lazily(regressor, (q, dq, ddq), params, model)
    q, dq, ddq = broadcast_vectors({"q": q, "dq": dq, "ddq": ddq})
    pin, zero = ctx.pin, np.zeros(2)

    def one(qi: np.ndarray, vi: np.ndarray, ai: np.ndarray) -> np.ndarray:
        full = np.array(pin.computeJointTorqueRegressor(ctx.model, ctx.data, qi, vi, ai))
        rest = np.array(pin.computeJointTorqueRegressor(ctx.model, ctx.data, qi, zero, zero))
        return _to_theta(ctx, full, rest)

    return per_state(one, [q, dq, ddq], (2, 5))


def energy_regressor(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """``φ`` with ``E = φᵀ θ`` from Pinocchio's kinetic and potential energy regressors; (..., 5)."""
    ctx = context(params, model)
    if is_dask(q, dq):
        return lazily(energy_regressor, (q, dq), params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    pin, zero = ctx.pin, np.zeros(2)

    def energy(qi: np.ndarray, vi: np.ndarray) -> np.ndarray:
        kinetic = np.array(pin.computeKineticEnergyRegressor(ctx.model, ctx.data, qi, vi))
        return kinetic + np.array(pin.computePotentialEnergyRegressor(ctx.model, ctx.data, qi))

    return per_state(lambda qi, vi: _to_theta(ctx, energy(qi, vi), energy(qi, zero)), [q, dq], (5,))


def base_parameters(
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """``θ = [a, b, d, m1 lc1 + m2 l1, m2 lc2]`` from the model's inertias; shape (5,).

    From each body's dynamic parameters ``π`` (``toDynamicParameters``): the axial moments
    ``ZZ1``, ``ZZ2`` about the joints, the first moments ``MX1``, ``MX2`` along the links, ``m2``
    and the measured ``l1``. Components of the centres of mass off the link lines, which the
    book's model has not, are not represented (then ``regressor @ θ`` differs from ``torque``).
    """
    ctx = context(params, model)
    first, axial = ctx.directions()
    pi1, pi2 = (np.array(ctx.model.inertias[j].toDynamicParameters()) for j in (1, 2))
    # zᵀ I z counts each product of inertia twice; the column directions count it once.
    twice = np.array([1.0, 1, 1, 1, 1, 2, 1, 2, 2, 1])
    zz1, zz2 = pi1 @ (axial[0] * twice), pi2 @ (axial[1] * twice)
    mx1, mx2 = pi1 @ first[0], pi2 @ first[1]
    m2, l1 = pi2[0], ctx.l1
    return np.array([zz1 + zz2 + m2 * l1**2, l1 * mx2, zz2, mx1 + m2 * l1, mx2])
