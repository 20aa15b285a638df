"""Derivatives of (5.3)-(5.4), the regressor ``τ = Y θ`` and the base parameters θ, batched."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .. import formulas as _F
from .._engine import evaluate as _evaluate
from .._validate import params_or_book
from ..params import PelicanParams
from ..quantities import QUANTITIES as _Q
from .options import Backend, arm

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


# --- derivatives of (5.3)-(5.4): linearisation, DDP/iLQR, MPC ------------------------------------
# Each Jacobian is (..., n, m): entry (i, j) is ∂(component i)/∂(argument j). ∂τ/∂q̈ is
# inertia(q); ∂q̈/∂τ is inertia_inverse(q).


def torque_dq(
    q: ArrayLike,
    dq: ArrayLike,
    ddq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``∂τ/∂q`` of ``τ = M q̈ + C q̇ + g`` (5.3)–(5.4) at ``(q, q̇, q̈)``, shape (..., 2, 2)."""
    return _evaluate(_Q["torque_dq"], (q, dq, ddq), arm(params), out, workers, backend)


def torque_dv(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``∂τ/∂q̇ = 2 C(q, q̇)`` (``C q̇`` is a quadratic form in ``q̇``), shape (..., 2, 2)."""
    return _evaluate(_Q["torque_dv"], (q, dq), arm(params), out, workers, backend)


def gravity_dq(
    q: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``∂g/∂q`` (5.3)–(5.4), symmetric (``g = ∂U/∂q``), shape (..., 2, 2)."""
    return _evaluate(_Q["gravity_dq"], (q,), arm(params), out, workers, backend)


def coriolis_torque_dq(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``∂(C(q, q̇) q̇)/∂q``: Coriolis and centrifugal torques, differentiated in ``q``; (..., 2, 2)."""
    return _evaluate(_Q["coriolis_torque_dq"], (q, dq), arm(params), out, workers, backend)


def coriolis_torque_dv(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``∂(C(q, q̇) q̇)/∂q̇ = 2 C(q, q̇)``, shape (..., 2, 2)."""
    return _evaluate(_Q["coriolis_torque_dv"], (q, dq), arm(params), out, workers, backend)


def inertia_inverse(
    q: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``M(q)⁻¹`` (closed-form 2×2 inverse), which is also ``∂q̈/∂τ``; shape (..., 2, 2)."""
    return _evaluate(_Q["inertia_inverse"], (q,), arm(params), out, workers, backend)


def forward_dynamics_dq(
    q: ArrayLike,
    dq: ArrayLike,
    tau: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``∂q̈/∂q = -M⁻¹ ∂τ/∂q`` at ``q̈ = forward_dynamics(q, q̇, τ)``, shape (..., 2, 2)."""
    return _evaluate(_Q["forward_dynamics_dq"], (q, dq, tau), arm(params), out, workers, backend)


def forward_dynamics_dv(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``∂q̈/∂q̇ = -2 M⁻¹ C(q, q̇)`` (independent of ``τ``), shape (..., 2, 2)."""
    return _evaluate(_Q["forward_dynamics_dv"], (q, dq), arm(params), out, workers, backend)


def state_derivative_dx(
    x: ArrayLike,
    tau: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``A = ∂f/∂x`` of ``f(x, τ) = state_derivative(x, τ)``, ``x = [q, q̇]``: ``[[0, I], [∂q̈/∂q, ∂q̈/∂q̇]]``,
    shape (..., 4, 4); with :func:`state_derivative_dtau`, the linearisation ``ẋ ≈ A x + B τ``.
    """
    return _evaluate(_Q["state_derivative_dx"], (x, tau), arm(params), out, workers, backend)


def state_derivative_dtau(
    x: ArrayLike,
    tau: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``B = ∂f/∂τ = [[0], [M⁻¹]]`` of the state-space form, shape (..., 4, 2) (``τ`` unused)."""
    return _evaluate(_Q["state_derivative_dtau"], (x, tau), arm(params), out, workers, backend)


# --- the regressor: τ = Y(q, q̇, q̈) θ --------------------------------------------------------------


def base_parameters(*, params: PelicanParams | None = None) -> np.ndarray:
    """The 5 base parameters ``θ = [a, b, d, m1 lc1 + m2 l1, m2 lc2]`` of an arm, shape (5,).

    ``a = m1 lc1² + m2 (l1² + lc2²) + I1 + I2`` (kg m²), ``b = m2 l1 lc2`` (kg m²),
    ``d = m2 lc2² + I2`` (kg m²), then the first moments (kg m) whose product with ``g`` gives
    the gravity torques (5.3)–(5.4). :func:`regressor` times ``θ`` is :func:`torque`; see
    :mod:`pelican_pin.identification` for why these five, and which arms they describe.
    """
    return np.array(_F.base_parameters(params_or_book(params)), dtype=float)


def regressor(
    q: ArrayLike,
    dq: ArrayLike,
    ddq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``Y(q, q̇, q̈)`` with ``τ = Y θ`` (5.3)–(5.4), ``θ`` = :func:`base_parameters`; (..., 2, 5).

    ``Y`` holds only sines and cosines of ``q``, ``q̇``, ``q̈`` and ``g`` (from ``params``): no
    mass, length or inertia, so one ``Y`` serves every arm of the same gravity.
    """
    return _evaluate(_Q["regressor"], (q, dq, ddq), arm(params), out, workers, backend)


def energy_regressor(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``φ(q, q̇)`` with ``E = K + U = φᵀ θ``, shape (..., 5): the acceleration-free form.

    ``dE/dt = q̇ᵀ τ``, so ``(φ(t₂) - φ(t₁))ᵀ θ = ∫ q̇ᵀ τ dt`` needs positions, velocities and
    torques only. ``φ = [q̇1²/2, cos q2 q̇1 (q̇1 + q̇2), q̇2 (2 q̇1 + q̇2)/2, -g cos q1, -g cos(q1 + q2)]``.
    """
    return _evaluate(_Q["energy_regressor"], (q, dq), arm(params), out, workers, backend)
