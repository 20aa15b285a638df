"""Face 1: the book's closed-form model of the Pelican (Kelly et al., chapter 5), batched.

Every function takes numpy arrays (or anything array-like, or dask arrays) with a leading batch
shape ``(..., 2)``; batch shapes of several arguments broadcast. Results are float64 with the
same batch shape: ``(..., 2)`` vectors, ``(..., 2, 2)`` matrices, ``(...)`` energies (a numpy
scalar for a single state). Integers and float32 are upcast to float64. Bad input (wrong last
axis, unbroadcastable batches, NaN/inf, non-numeric) raises :class:`PelicanError` naming the
argument. Positions, velocities and Jacobians are in the book frame (``x`` horizontal, ``y`` up).

Each function evaluates one formula of :mod:`pelican_pin.formulas` (the book's equations,
written once), listed in :mod:`pelican_pin.quantities`. Keyword arguments (all but :func:`ik`
and :func:`is_singular`):

- ``out=``: a writeable, C-contiguous float64 array of the result's shape to write into (it is
  returned); anything else raises :class:`PelicanError`. It may overlap an input.
- ``workers=``: threads sharing a large batch (default 1); the numbers do not depend on it.
- ``backend=``: ``"auto"`` (default): a quantity is compiled by numba (cached on disk) once its
  calls have covered about a million states (one large call, or 5,000 single states; see
  :mod:`pelican_pin._engine`), and from then on every call of it, single states included, runs
  the compiled loop; before that, and with ``"numpy"``, the same formula runs on numpy arrays
  without compiling. :func:`precompile` compiles ahead. ``"numba"`` compiles at once. All paths give the same bits:
  the sines and cosines are :func:`pelican_pin.formulas.sincos` (within 5 ulps of the C library's for
  ``|q| <= 1e6`` rad; beyond that numpy's own are used).

The derivatives of the model (``torque_dq``, ``forward_dynamics_dq``, ``state_derivative_dx``,
...), the regressor ``τ = Y θ`` and :func:`base_parameters` are listed in :data:`DERIVATIVES`;
they work the same way and have twins on the Pinocchio face.

A dask array argument gives a lazy dask array (the optional ``dask`` extra), whose blocks are
evaluated as above. Strided, Fortran-ordered, reversed and broadcast inputs give the same
numbers as contiguous ones (they are copied to contiguous memory first).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from . import formulas as _F
from ._engine import compile_now as _compile_now
from ._engine import evaluate as _evaluate
from ._validate import as_vectors, check_params
from .errors import PelicanError
from .params import PELICAN, PelicanParams
from .quantities import QUANTITIES as _Q

__all__ = [
    "AnalyticFace",
    "coriolis",
    "coriolis_exercise",
    "det_jacobian",
    "fk",
    "forward_dynamics",
    "gravity",
    "ik",
    "inertia",
    "inertia_dot",
    "is_singular",
    "jacobian",
    "jacobian_dot",
    "kinetic_energy",
    "lagrangian",
    "nonlinear_effects",
    "potential_energy",
    "precompile",
    "state_derivative",
    "torque",
    "total_energy",
]

Backend = Literal["auto", "numba", "numpy"]


def _vec(a1: np.ndarray, a2: np.ndarray) -> np.ndarray:
    return np.stack(np.broadcast_arrays(a1, a2), -1)


# --- kinematics (5.1) -------------------------------------------------------------------------


def fk(
    q: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Tip position ``[x, y]`` in the book frame (direct kinematics, Sect. 5.1), shape (..., 2)."""
    return _evaluate(_Q["fk"], (q,), params, out, workers, backend)


def jacobian(
    q: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Analytic Jacobian ``J(q) = ∂φ/∂q`` with ``ẋ = J q̇`` (Sect. 5.1), shape (..., 2, 2)."""
    return _evaluate(_Q["jacobian"], (q,), params, out, workers, backend)


def jacobian_dot(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Time derivative ``J̇(q, q̇)``, so that ``ẍ = J̇ q̇ + J q̈``; shape (..., 2, 2)."""
    return _evaluate(_Q["jacobian_dot"], (q, dq), params, out, workers, backend)


def det_jacobian(
    q: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``det J(q) = l1 l2 sin q2``: zero when stretched out or bent over (Fig. 5.4); shape (...)."""
    return _evaluate(_Q["det_jacobian"], (q,), params, out, workers, backend)


def is_singular(q: np.ndarray, tol: float = 1e-9, params: PelicanParams = PELICAN) -> np.ndarray:
    """True where ``|det J(q)| <= tol · l1 l2`` (``q2`` within about ``tol`` rad of 0 or ±π)."""
    if isinstance(tol, bool) or not (
        isinstance(tol, (int, float, np.integer, np.floating)) and np.isfinite(tol) and tol >= 0
    ):
        raise PelicanError(f"tol must be a finite number >= 0, got {tol!r}")
    return np.abs(det_jacobian(q, params)) <= tol * params.l1 * params.l2


def ik(
    p: np.ndarray,
    params: PelicanParams = PELICAN,
    on_unreachable: Literal["raise", "nan"] = "raise",
    tol: float = 1e-9,
) -> tuple[np.ndarray, np.ndarray]:
    """Inverse kinematics (Sect. 5.2): both joint solutions reaching tip position ``p``.

    Returns ``(q_pos, q_neg)``, each of shape (..., 2): ``q_pos`` has ``q2 = +acos(c) >= 0``
    (elbow bent counter-clockwise, ``det J >= 0``), ``q_neg`` has ``q2 = -acos(c) <= 0``, with
    ``c = (x² + y² - l1² - l2²) / (2 l1 l2)`` and
    ``q1 = atan2(x, -y) - atan2(l2 sin q2, l1 + l2 cos q2)`` wrapped to ``(-π, π]``.
    On the workspace boundary (``r = l1 + l2`` or ``r = |l1 - l2|``) the two coincide.

    A target outside the annulus ``|l1 - l2| <= r <= l1 + l2`` raises :class:`PelicanError`
    (``on_unreachable="raise"``) or yields NaN rows (``"nan"``, for batches). Targets outside
    by at most ``tol`` (relative to ``2 l1 l2`` in ``c``) are projected onto the boundary.
    """
    check_params(params)
    if on_unreachable not in ("raise", "nan"):
        raise PelicanError(f"on_unreachable must be 'raise' or 'nan', got {on_unreachable!r}")
    if isinstance(tol, bool) or not (
        isinstance(tol, (int, float, np.integer, np.floating)) and np.isfinite(tol) and tol >= 0
    ):
        raise PelicanError(f"tol must be a finite number >= 0, got {tol!r}")
    p = as_vectors("p", p)
    x, y = p[..., 0], p[..., 1]
    l1, l2 = params.l1, params.l2
    c = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    bad = np.abs(c) > 1.0 + tol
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
    outer = np.maximum((l1 + l2 - r) * (l1 + l2 + r), 0.0)
    inner = np.maximum((r - abs(l1 - l2)) * (r + abs(l1 - l2)), 0.0)
    q2 = 2.0 * np.arctan2(np.sqrt(outer), np.sqrt(inner))
    base = np.arctan2(x, -y)
    out = []
    for sign in (1.0, -1.0):
        q2s = sign * q2
        q1 = base - np.arctan2(l2 * np.sin(q2s), l1 + l2 * np.cos(q2s))
        q1 = np.pi - np.mod(np.pi - q1, 2.0 * np.pi)  # wrap to (-π, π]
        sol = _vec(q1, q2s)
        if np.any(bad):
            sol = np.where(bad[..., None], np.nan, sol)
        out.append(sol)
    return out[0], out[1]


# --- dynamics (5.3), (5.4), compact form --------------------------------------------------------


def inertia(
    q: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Inertia matrix ``M(q)`` (compact form of (5.3)–(5.4)), shape (..., 2, 2)."""
    return _evaluate(_Q["inertia"], (q,), params, out, workers, backend)


def inertia_dot(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``Ṁ(q, q̇) = Σ_k ∂M/∂q_k q̇_k``: ``Ṁ11 = -2h q̇2``, ``Ṁ12 = Ṁ21 = -h q̇2``, ``Ṁ22 = 0``."""
    return _evaluate(_Q["inertia_dot"], (q, dq), params, out, workers, backend)


def coriolis(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Centrifugal and Coriolis matrix ``C(q, q̇)`` from the Christoffel symbols, (..., 2, 2).

    ``C11 = -h q̇2``, ``C12 = -h (q̇1 + q̇2)``, ``C21 = h q̇1``, ``C22 = 0``; ``Ṁ - 2C`` is
    skew-symmetric and ``Ṁ = C + Cᵀ``.
    """
    return _evaluate(_Q["coriolis"], (q, dq), params, out, workers, backend)


def coriolis_exercise(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """The chapter exercise's alternative ``C``: same ``C q̇``, but ``½Ṁ - C`` not skew-symmetric.

    ``C11 = -2h q̇2``, ``C12 = -h q̇2``, ``C21 = h q̇1``, ``C22 = 0``.
    """
    return _evaluate(_Q["coriolis_exercise"], (q, dq), params, out, workers, backend)


def gravity(
    q: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Gravity torques ``g(q) = ∂U/∂q`` (5.3)–(5.4), shape (..., 2)."""
    return _evaluate(_Q["gravity"], (q,), params, out, workers, backend)


def nonlinear_effects(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``C(q, q̇) q̇ + g(q)``, shape (..., 2) (Pinocchio's ``nonLinearEffects``)."""
    return _evaluate(_Q["nonlinear_effects"], (q, dq), params, out, workers, backend)


def torque(
    q: np.ndarray,
    dq: np.ndarray,
    ddq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Inverse dynamics ``τ = M(q) q̈ + C(q, q̇) q̇ + g(q)`` (5.3)–(5.4), shape (..., 2)."""
    return _evaluate(_Q["torque"], (q, dq, ddq), params, out, workers, backend)


def forward_dynamics(
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Forward dynamics ``q̈ = M(q)⁻¹ (τ - C(q, q̇) q̇ - g(q))``, shape (..., 2).

    ``M`` is 2×2 and positive definite, so the solve is the closed-form inverse.
    """
    return _evaluate(_Q["forward_dynamics"], (q, dq, tau), params, out, workers, backend)


def state_derivative(
    x: np.ndarray,
    tau: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """State-space form ``d/dt [q; q̇] = [q̇; M⁻¹(τ - C q̇ - g)]`` with ``x = [q, q̇]``, (..., 4)."""
    return _evaluate(_Q["state_derivative"], (x, tau), params, out, workers, backend)


# --- energies (5.1), (5.2) ----------------------------------------------------------------------


def kinetic_energy(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Kinetic energy ``K = ½ q̇ᵀ M(q) q̇``, J, shape (...)."""
    return _evaluate(_Q["kinetic_energy"], (q, dq), params, out, workers, backend)


def potential_energy(
    q: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Potential energy ``U = -(m1 lc1 + m2 l1) g cos q1 - m2 lc2 g cos(q1+q2)`` (zero at y = 0)."""
    return _evaluate(_Q["potential_energy"], (q,), params, out, workers, backend)


def total_energy(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Total mechanical energy ``E = K + U``, J, shape (...)."""
    return _evaluate(_Q["total_energy"], (q, dq), params, out, workers, backend)


def lagrangian(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """Lagrangian ``L = K - U`` (Sect. 5.3), J, shape (...)."""
    return _evaluate(_Q["lagrangian"], (q, dq), params, out, workers, backend)


# --- derivatives of (5.3)-(5.4): linearisation, DDP/iLQR, MPC ------------------------------------
# Each Jacobian is (..., n, m): entry (i, j) is ∂(component i)/∂(argument j). ∂τ/∂q̈ is
# inertia(q); ∂q̈/∂τ is inertia_inverse(q).


def torque_dq(
    q: np.ndarray,
    dq: np.ndarray,
    ddq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``∂τ/∂q`` of ``τ = M q̈ + C q̇ + g`` (5.3)–(5.4) at ``(q, q̇, q̈)``, shape (..., 2, 2)."""
    return _evaluate(_Q["torque_dq"], (q, dq, ddq), params, out, workers, backend)


def torque_dv(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``∂τ/∂q̇ = 2 C(q, q̇)`` (``C q̇`` is a quadratic form in ``q̇``), shape (..., 2, 2)."""
    return _evaluate(_Q["torque_dv"], (q, dq), params, out, workers, backend)


def gravity_dq(
    q: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``∂g/∂q`` (5.4), symmetric (``g = ∂U/∂q``), shape (..., 2, 2)."""
    return _evaluate(_Q["gravity_dq"], (q,), params, out, workers, backend)


def coriolis_torque_dq(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``∂(C(q, q̇) q̇)/∂q``: Coriolis and centrifugal torques, differentiated in ``q``; (..., 2, 2)."""
    return _evaluate(_Q["coriolis_torque_dq"], (q, dq), params, out, workers, backend)


def coriolis_torque_dv(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``∂(C(q, q̇) q̇)/∂q̇ = 2 C(q, q̇)``, shape (..., 2, 2)."""
    return _evaluate(_Q["coriolis_torque_dv"], (q, dq), params, out, workers, backend)


def inertia_inverse(
    q: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``M(q)⁻¹`` (closed-form 2×2 inverse), which is also ``∂q̈/∂τ``; shape (..., 2, 2)."""
    return _evaluate(_Q["inertia_inverse"], (q,), params, out, workers, backend)


def forward_dynamics_dq(
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``∂q̈/∂q = -M⁻¹ ∂τ/∂q`` at ``q̈ = forward_dynamics(q, q̇, τ)``, shape (..., 2, 2)."""
    return _evaluate(_Q["forward_dynamics_dq"], (q, dq, tau), params, out, workers, backend)


def forward_dynamics_dv(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``∂q̈/∂q̇ = -2 M⁻¹ C(q, q̇)`` (independent of ``τ``), shape (..., 2, 2)."""
    return _evaluate(_Q["forward_dynamics_dv"], (q, dq), params, out, workers, backend)


def state_derivative_dx(
    x: np.ndarray,
    tau: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``A = ∂f/∂x`` of ``f(x, τ) = state_derivative(x, τ)``, ``x = [q, q̇]``: ``[[0, I], [∂q̈/∂q, ∂q̈/∂q̇]]``,
    shape (..., 4, 4); with :func:`state_derivative_dtau`, the linearisation ``ẋ ≈ A x + B τ``.
    """
    return _evaluate(_Q["state_derivative_dx"], (x, tau), params, out, workers, backend)


def state_derivative_dtau(
    x: np.ndarray,
    tau: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``B = ∂f/∂τ = [[0], [M⁻¹]]`` of the state-space form, shape (..., 4, 2) (``τ`` unused)."""
    return _evaluate(_Q["state_derivative_dtau"], (x, tau), params, out, workers, backend)


# --- the regressor: τ = Y(q, q̇, q̈) θ --------------------------------------------------------------


def base_parameters(params: PelicanParams = PELICAN) -> np.ndarray:
    """The 5 base parameters ``θ = [a, b, d, m1 lc1 + m2 l1, m2 lc2]`` of an arm, shape (5,).

    ``a = m1 lc1² + m2 (l1² + lc2²) + I1 + I2`` (kg m²), ``b = m2 l1 lc2`` (kg m²),
    ``d = m2 lc2² + I2`` (kg m²), then the first moments (kg m) whose product with ``g`` gives
    the gravity torques (5.4). :func:`regressor` times ``θ`` is :func:`torque`; see
    :mod:`pelican_pin.identification` for why these five, and which arms they describe.
    """
    check_params(params)
    return np.array(_F.base_parameters(params), dtype=float)


def regressor(
    q: np.ndarray,
    dq: np.ndarray,
    ddq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``Y(q, q̇, q̈)`` with ``τ = Y θ`` (5.3)–(5.4), ``θ`` = :func:`base_parameters`; (..., 2, 5).

    ``Y`` holds only sines and cosines of ``q``, ``q̇``, ``q̈`` and ``g`` (from ``params``): no
    mass, length or inertia, so one ``Y`` serves every arm of the same gravity.
    """
    return _evaluate(_Q["regressor"], (q, dq, ddq), params, out, workers, backend)


def energy_regressor(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: Backend = "auto",
) -> np.ndarray:
    """``φ(q, q̇)`` with ``E = K + U = φᵀ θ``, shape (..., 5): the acceleration-free form.

    ``dE/dt = q̇ᵀ τ``, so ``(φ(t₂) - φ(t₁))ᵀ θ = ∫ q̇ᵀ τ dt`` needs positions, velocities and
    torques only. ``φ = [q̇1²/2, cos q2 q̇1 (q̇1 + q̇2), q̇2 (2 q̇1 + q̇2)/2, -g cos q1, -g cos(q1 + q2)]``.
    """
    return _evaluate(_Q["energy_regressor"], (q, dq), params, out, workers, backend)


def precompile(*names: str) -> None:
    """Compile (or load from numba's disk cache) the loops of ``names``, default all, now."""
    unknown = [n for n in names if n not in _Q]
    if unknown:
        raise PelicanError(f"unknown quantities {unknown}; known: {', '.join(_Q)}")
    for name in names or tuple(_Q):
        _compile_now(_Q[name])


class AnalyticFace:
    """The analytic face bound to one parameter set: ``AnalyticFace(p).inertia(q)``.

    Has every function of this module that takes ``params`` as a method without it, so code
    written against a face (verify, properties, sim) runs on either face.
    """

    def __init__(self, params: PelicanParams = PELICAN) -> None:
        check_params(params)
        self.params = params
        self.name = "analytic"

    def __getattr__(self, name: str):
        if name in _FACE_FUNCTIONS:
            fn = globals()[name]
            params = self.params

            def bound(*args, **kwargs):
                return fn(*args, params=params, **kwargs)

            bound.__name__ = name
            bound.__doc__ = fn.__doc__
            return bound
        raise AttributeError(name)

    def __repr__(self) -> str:
        return f"AnalyticFace({self.params!r})"


#: The model quantities every face provides, in a fixed order: the functions of ``__all__``
#: but ``AnalyticFace`` (``pin_face.FUNCTIONS`` is this tuple).
FACE_FUNCTIONS = (
    "fk",
    "jacobian",
    "jacobian_dot",
    "det_jacobian",
    "is_singular",
    "ik",
    "inertia",
    "inertia_dot",
    "coriolis",
    "coriolis_exercise",
    "gravity",
    "nonlinear_effects",
    "torque",
    "forward_dynamics",
    "state_derivative",
    "kinetic_energy",
    "potential_energy",
    "total_energy",
    "lagrangian",
)
#: The derivatives, the regressor and the base parameters (issue: algorithm prototyping), on
#: both faces with the same names and signatures; checked by
#: :func:`pelican_pin.verify_derivatives.derivatives_section`.
DERIVATIVES = (
    "torque_dq",
    "torque_dv",
    "gravity_dq",
    "coriolis_torque_dq",
    "coriolis_torque_dv",
    "inertia_inverse",
    "forward_dynamics_dq",
    "forward_dynamics_dv",
    "state_derivative_dx",
    "state_derivative_dtau",
    "regressor",
    "energy_regressor",
    "base_parameters",
)
_FACE_FUNCTIONS = frozenset(FACE_FUNCTIONS + DERIVATIVES)
