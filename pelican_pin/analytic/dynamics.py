"""Dynamics of the Pelican, batched: M, C, g, τ (5.3), (5.4), forward dynamics, energies."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._engine import evaluate as _evaluate
from ..params import PelicanParams
from ..quantities import QUANTITIES as _Q
from .options import Backend, arm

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


# --- dynamics (5.3), (5.4), compact form --------------------------------------------------------


def inertia(
    q: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Inertia matrix ``M(q)`` (compact form of (5.3)–(5.4)), shape (..., 2, 2)."""
    return _evaluate(_Q["inertia"], (q,), arm(params), out, workers, backend)


def inertia_dot(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``Ṁ(q, q̇) = Σ_k ∂M/∂q_k q̇_k``: ``Ṁ11 = -2h q̇2``, ``Ṁ12 = Ṁ21 = -h q̇2``, ``Ṁ22 = 0``."""
    return _evaluate(_Q["inertia_dot"], (q, dq), arm(params), out, workers, backend)


def coriolis(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Centrifugal and Coriolis matrix ``C(q, q̇)`` from the Christoffel symbols, (..., 2, 2).

    ``C11 = -h q̇2``, ``C12 = -h (q̇1 + q̇2)``, ``C21 = h q̇1``, ``C22 = 0``; ``Ṁ - 2C`` is
    skew-symmetric and ``Ṁ = C + Cᵀ``.
    """
    return _evaluate(_Q["coriolis"], (q, dq), arm(params), out, workers, backend)


def coriolis_exercise(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """The chapter exercise's alternative ``C``: same ``C q̇``, but ``½Ṁ - C`` not skew-symmetric.

    ``C11 = -2h q̇2``, ``C12 = -h q̇2``, ``C21 = h q̇1``, ``C22 = 0``.
    """
    return _evaluate(_Q["coriolis_exercise"], (q, dq), arm(params), out, workers, backend)


def gravity(
    q: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Gravity torques ``g(q) = ∂U/∂q`` (5.3)–(5.4), shape (..., 2)."""
    return _evaluate(_Q["gravity"], (q,), arm(params), out, workers, backend)


def nonlinear_effects(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``C(q, q̇) q̇ + g(q)``, shape (..., 2) (Pinocchio's ``nonLinearEffects``)."""
    return _evaluate(_Q["nonlinear_effects"], (q, dq), arm(params), out, workers, backend)


def torque(
    q: ArrayLike,
    dq: ArrayLike,
    ddq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Inverse dynamics ``τ = M(q) q̈ + C(q, q̇) q̇ + g(q)`` (5.3)–(5.4), shape (..., 2)."""
    return _evaluate(_Q["torque"], (q, dq, ddq), arm(params), out, workers, backend)


def forward_dynamics(
    q: ArrayLike,
    dq: ArrayLike,
    tau: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Forward dynamics ``q̈ = M(q)⁻¹ (τ - C(q, q̇) q̇ - g(q))``, shape (..., 2).

    ``M`` is 2×2 and positive definite, so the solve is the closed-form inverse.
    """
    return _evaluate(_Q["forward_dynamics"], (q, dq, tau), arm(params), out, workers, backend)


def state_derivative(
    x: ArrayLike,
    tau: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """State-space form ``d/dt [q; q̇] = [q̇; M⁻¹(τ - C q̇ - g)]`` with ``x = [q, q̇]``, (..., 4)."""
    return _evaluate(_Q["state_derivative"], (x, tau), arm(params), out, workers, backend)


# --- energies (5.1), (5.2) ----------------------------------------------------------------------


def kinetic_energy(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Kinetic energy ``K = ½ q̇ᵀ M(q) q̇``, J, shape (...)."""
    return _evaluate(_Q["kinetic_energy"], (q, dq), arm(params), out, workers, backend)


def potential_energy(
    q: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Potential energy ``U = -(m1 lc1 + m2 l1) g cos q1 - m2 lc2 g cos(q1+q2)`` (zero at y = 0)."""
    return _evaluate(_Q["potential_energy"], (q,), arm(params), out, workers, backend)


def total_energy(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Total mechanical energy ``E = K + U``, J, shape (...)."""
    return _evaluate(_Q["total_energy"], (q, dq), arm(params), out, workers, backend)


def lagrangian(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    params: PelicanParams | None = None,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Lagrangian ``L = K - U`` (Sect. 5.3), J, shape (...)."""
    return _evaluate(_Q["lagrangian"], (q, dq), arm(params), out, workers, backend)
