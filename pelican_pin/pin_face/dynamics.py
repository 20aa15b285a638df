"""Dynamics through Pinocchio: crba, computeCoriolisMatrix, rnea, aba, energies (5.3), (5.4)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .._validate import as_vectors, broadcast_vectors
from ..face import Array
from ..params import PelicanParams
from .context import Context, context, is_dask, lazily, per_state

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = [
    "coriolis",
    "coriolis_exercise",
    "forward_dynamics",
    "gravity",
    "inertia",
    "inertia_dot",
    "kinetic_energy",
    "lagrangian",
    "nonlinear_effects",
    "potential_energy",
    "state_derivative",
    "torque",
    "total_energy",
]


# --- dynamics (5.3), (5.4), compact form -------------------------------------------------------


def _inertia_dot_one(ctx: Context, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    pin = ctx.pin
    zero = np.zeros(2)
    dg_dq = np.array(pin.computeGeneralizedGravityDerivatives(ctx.model, ctx.data, q))
    out = np.empty((2, 2))
    for j in range(2):
        unit = np.zeros(2)
        unit[j] = 1.0
        # ∂/∂q of rnea(q, 0, e_j) = M(q) e_j + g(q); the copy matters (the result is a view).
        dtau_dq = np.array(pin.computeRNEADerivatives(ctx.model, ctx.data, q, zero, unit)[0])
        out[:, j] = (dtau_dq - dg_dq) @ dq
    return out


def inertia(
    q: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """Inertia matrix ``M(q)`` from ``crba`` (compact form of (5.3)–(5.4)); (..., 2, 2)."""
    ctx = context(params, model)
    if is_dask(q):
        return lazily(inertia, (q,), params, model)
    q = as_vectors("q", q)
    return per_state(lambda qi: ctx.pin.crba(ctx.model, ctx.data, qi), [q], (2, 2))


def inertia_dot(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """``Ṁ(q, q̇) = Σ_k ∂M/∂q_k q̇_k`` from the RNEA derivatives (see the module text)."""
    ctx = context(params, model)
    if is_dask(q, dq):
        return lazily(inertia_dot, (q, dq), params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    return per_state(lambda qi, dqi: _inertia_dot_one(ctx, qi, dqi), [q, dq], (2, 2))


def coriolis(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """Christoffel ``C(q, q̇)`` from ``computeCoriolisMatrix``; shape (..., 2, 2)."""
    ctx = context(params, model)
    if is_dask(q, dq):
        return lazily(coriolis, (q, dq), params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    pin = ctx.pin
    return per_state(
        lambda qi, dqi: pin.computeCoriolisMatrix(ctx.model, ctx.data, qi, dqi), [q, dq], (2, 2)
    )


def coriolis_exercise(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """The chapter exercise's ``C``: row 1 of Pinocchio's ``Ṁ``, row 2 of its Christoffel ``C``.

    Same ``C q̇`` as :func:`coriolis` because ``M`` does not depend on ``q1``; see the module text.
    """
    ctx = context(params, model)
    if is_dask(q, dq):
        return lazily(coriolis_exercise, (q, dq), params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    pin = ctx.pin

    def one(qi: np.ndarray, dqi: np.ndarray) -> np.ndarray:
        christoffel = np.array(pin.computeCoriolisMatrix(ctx.model, ctx.data, qi, dqi))
        return np.stack([_inertia_dot_one(ctx, qi, dqi)[0], christoffel[1]])

    return per_state(one, [q, dq], (2, 2))


def gravity(
    q: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """Gravity torques ``g(q)`` from ``computeGeneralizedGravity``; shape (..., 2)."""
    ctx = context(params, model)
    if is_dask(q):
        return lazily(gravity, (q,), params, model)
    q = as_vectors("q", q)
    return per_state(
        lambda qi: ctx.pin.computeGeneralizedGravity(ctx.model, ctx.data, qi), [q], (2,)
    )


def nonlinear_effects(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """``C(q, q̇) q̇ + g(q)`` from ``nonLinearEffects``; shape (..., 2)."""
    ctx = context(params, model)
    if is_dask(q, dq):
        return lazily(nonlinear_effects, (q, dq), params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    return per_state(
        lambda qi, dqi: ctx.pin.nonLinearEffects(ctx.model, ctx.data, qi, dqi), [q, dq], (2,)
    )


def torque(
    q: ArrayLike,
    dq: ArrayLike,
    ddq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """Inverse dynamics ``τ = M q̈ + C q̇ + g`` (5.3)–(5.4) from ``rnea``; shape (..., 2)."""
    ctx = context(params, model)
    if is_dask(q, dq, ddq):
        return lazily(torque, (q, dq, ddq), params, model)
    q, dq, ddq = broadcast_vectors({"q": q, "dq": dq, "ddq": ddq})
    return per_state(
        lambda qi, dqi, ai: ctx.pin.rnea(ctx.model, ctx.data, qi, dqi, ai), [q, dq, ddq], (2,)
    )


def forward_dynamics(
    q: ArrayLike,
    dq: ArrayLike,
    tau: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """Forward dynamics ``q̈ = M⁻¹ (τ - C q̇ - g)`` from ``aba``; shape (..., 2)."""
    ctx = context(params, model)
    if is_dask(q, dq, tau):
        return lazily(forward_dynamics, (q, dq, tau), params, model)
    q, dq, tau = broadcast_vectors({"q": q, "dq": dq, "tau": tau})
    return per_state(
        lambda qi, dqi, ti: ctx.pin.aba(ctx.model, ctx.data, qi, dqi, ti), [q, dq, tau], (2,)
    )


def state_derivative(
    x: ArrayLike,
    tau: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """``d/dt [q; q̇] = [q̇; aba(q, q̇, τ)]`` with ``x = [q, q̇]``; shape (..., 4)."""
    ctx = context(params, model)
    if is_dask(x, tau):
        return lazily(state_derivative, (x, tau), params, model)
    x, tau = broadcast_vectors({"x": x, "tau": tau}, sizes={"x": 4})
    pin = ctx.pin

    def one(xi: np.ndarray, ti: np.ndarray) -> np.ndarray:
        return np.concatenate([xi[2:], pin.aba(ctx.model, ctx.data, xi[:2], xi[2:], ti)])

    return per_state(one, [x, tau], (4,))


# --- energies (5.1), (5.2) ----------------------------------------------------------------------


def kinetic_energy(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """Kinetic energy ``K = ½ q̇ᵀ M q̇`` from ``computeKineticEnergy``, J; shape (...)."""
    ctx = context(params, model)
    if is_dask(q, dq):
        return lazily(kinetic_energy, (q, dq), params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    return per_state(
        lambda qi, dqi: ctx.pin.computeKineticEnergy(ctx.model, ctx.data, qi, dqi), [q, dq], ()
    )


def potential_energy(
    q: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """Potential energy (5.2) from ``computePotentialEnergy``, zero at ``y = 0`` of
    ``base_link`` wherever the model places it in the world, J; shape (...)."""
    ctx = context(params, model)
    if is_dask(q):
        return lazily(potential_energy, (q,), params, model)
    q = as_vectors("q", q)
    return per_state(
        lambda qi: ctx.pin.computePotentialEnergy(ctx.model, ctx.data, qi) + ctx.u_base, [q], ()
    )


def total_energy(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """Total energy ``K + U`` from ``computeMechanicalEnergy``, J; shape (...)."""
    ctx = context(params, model)
    if is_dask(q, dq):
        return lazily(total_energy, (q, dq), params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    return per_state(
        lambda qi, dqi: ctx.pin.computeMechanicalEnergy(ctx.model, ctx.data, qi, dqi) + ctx.u_base,
        [q, dq],
        (),
    )


def lagrangian(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Array:
    """Lagrangian ``L = K - U`` (Sect. 5.3) from Pinocchio's energies, J; shape (...)."""
    ctx = context(params, model)
    if is_dask(q, dq):
        return lazily(lagrangian, (q, dq), params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    pin = ctx.pin

    def one(qi: np.ndarray, dqi: np.ndarray) -> float:
        kinetic = pin.computeKineticEnergy(ctx.model, ctx.data, qi, dqi)
        return kinetic - (pin.computePotentialEnergy(ctx.model, ctx.data, qi) + ctx.u_base)

    return per_state(one, [q, dq], ())
