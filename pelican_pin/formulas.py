"""The book's closed-form model of the Pelican, each formula written once (Kelly et al., ch. 5).

One plain function per quantity, pure arithmetic on the parameter combinations ``k``
(:func:`combinations`) and the sines and cosines ``t`` of the joint angles (:class:`Angles`),
named like the book's (Sects. 5.1-5.3), kinematics first. Velocity-like arguments are pairs ``(v1, v2)``.
Matrices come back as their entries in row-major order (``M11, M12, M21, M22``), vectors as
their components, energies as one value.

Nothing here imports numpy, numba or sympy, and nothing branches on a value, so the same
function runs on floats inside the compiled loops of :mod:`pelican_pin.analytic`, on numpy
arrays (its no-compile path), and on sympy symbols (the symbolic derivation proves these
functions equal to Euler-Lagrange). Integer literals (``2 * b``) keep sympy's arithmetic exact.

The parameter combinations (Table 5.1's symbols; ``h(q) = b sin q2``, Sect. 5.3):

- ``a = m1 lc1² + m2 (l1² + lc2²) + I1 + I2``, so that ``M11 = a + 2 b cos q2``;
- ``b = m2 l1 lc2``;
- ``d = m2 lc2² + I2``, so that ``M22 = d`` and ``M12 = d + b cos q2``;
- ``k1 = (m1 lc1 + m2 l1) g`` and ``k2 = m2 lc2 g``, the gravity terms, and ``g`` itself
  (the regressor keeps ``g`` in ``Y``).

The last section has the derivatives of (5.3)-(5.4) that linearisation, DDP/iLQR and MPC use,
and the regressor ``τ = Y(q, q̇, q̈) θ`` on the base parameters
``θ = [a, b, d, m1 lc1 + m2 l1, m2 lc2]`` (:func:`base_parameters`).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

__all__ = [
    "Angles",
    "Combinations",
    "angles",
    "base_parameters",
    "combinations",
    "coriolis",
    "coriolis_exercise",
    "coriolis_torque_dq",
    "coriolis_torque_dv",
    "det_jacobian",
    "energy_regressor",
    "fk",
    "forward_dynamics",
    "forward_dynamics_dq",
    "forward_dynamics_dv",
    "gravity",
    "gravity_dq",
    "inertia",
    "inertia_dot",
    "inertia_inverse",
    "jacobian",
    "jacobian_dot",
    "kinetic_energy",
    "lagrangian",
    "nonlinear_effects",
    "potential_energy",
    "regressor",
    "sincos",
    "state_derivative",
    "state_derivative_dtau",
    "state_derivative_dx",
    "torque",
    "torque_dq",
    "torque_dv",
    "total_energy",
]


class Combinations(NamedTuple):
    """The combinations of Table 5.1 that the formulas read (see the module docstring)."""

    l1: Any
    l2: Any
    a: Any
    b: Any
    d: Any
    k1: Any
    k2: Any
    g: Any


def combinations(p: Any) -> Combinations:
    """The :class:`Combinations` of a parameter set (anything with Table 5.1's attributes)."""
    a, b, d, beta1, beta2 = base_parameters(p)
    return Combinations(l1=p.l1, l2=p.l2, a=a, b=b, d=d, k1=beta1 * p.g, k2=beta2 * p.g, g=p.g)


class Angles(NamedTuple):
    """Sines and cosines of ``q1``, ``q2`` and ``q1 + q2``."""

    s1: Any
    c1: Any
    s2: Any
    c2: Any
    s12: Any
    c12: Any


# --- sine and cosine in plain arithmetic ---------------------------------------------------------
# Cody-Waite reduction by π/2 in four parts, then the Taylor series of sin to r¹⁵ and of cos to
# r¹⁶ on |r| <= π/4 (truncation below 5e-17). No branch and no library call: LLVM vectorises it
# inside a compiled loop (numba's math.sin does not vectorise here), and numpy evaluates the
# very same operations on arrays, so the two paths give the same bits (the loops fuse no
# multiply-adds); both are within 2 ulps of the C library.

#: Largest |q| (rad) :func:`sincos` is accurate for; larger angles take numpy's sin and cos.
LIMIT = 1.0e6
# π/2 = P1 + P2 + P3 + P4, P1, P2 and P3 with 29 significant bits: k·P1, k·P2 and k·P3 are
# exact for |k| < 2^24, and |k| <= LIMIT · 2/π < 2^20; P4 is the rest, rounded. Near a zero of
# sin or cos, r is tiny and the last subtraction is the only rounding, with or without fused
# multiply-adds (three parts cost up to 2e3 ulps there, at |x| ~ 6e5).
_P1 = float.fromhex("0x1.921fb54000000p+0")
_P2 = float.fromhex("0x1.10b4611800000p-30")
_P3 = float.fromhex("0x1.313198a000000p-61")
_P4 = float.fromhex("0x1.701b839a25205p-92")
_TWO_OVER_PI = float.fromhex("0x1.45f306dc9c883p-1")
_ROUND = 6755399441055744.0  # 1.5 · 2^52: (x + _ROUND) - _ROUND is x rounded to an integer
_S0, _S1, _S2, _S3, _S4, _S5, _S6 = ((-1) ** j / math.factorial(2 * j + 1) for j in range(1, 8))
_C0, _C1, _C2, _C3, _C4, _C5, _C6 = ((-1) ** j / math.factorial(2 * j) for j in range(2, 9))


def sincos(x: Any) -> tuple[Any, Any]:
    """``(sin x, cos x)`` for ``|x| <= LIMIT``, within 2 ulps of the C library, zeros included."""
    k = (x * _TWO_OVER_PI + _ROUND) - _ROUND  # the nearest quadrant
    r = (((x - k * _P1) - k * _P2) - k * _P3) - k * _P4  # |r| <= π/4
    z = r * r
    s = r + r * z * (_S0 + z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6))))))
    c = 1.0 - 0.5 * z + z * z * (_C0 + z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6))))))  # fmt: skip
    # The quadrant m = k mod 4 in {0, 1, 2, 3} as m = 2 half + odd, by exact roundings:
    # (k - 1.5)/4 and (m - 0.5)/2 are never halfway between two integers.
    m = k - 4.0 * (((k - 1.5) * 0.25 + _ROUND) - _ROUND)
    half = ((m - 0.5) * 0.5 + _ROUND) - _ROUND
    odd = m - 2.0 * half
    even = 1.0 - odd
    # sin x = s, c, -s, -c and cos x = c, -s, -c, s for m = 0, 1, 2, 3 (one product is 0 exactly).
    sin_x = (s * even + c * odd) * (1.0 - 2.0 * half)
    cos_x = (c * even + s * odd) * (1.0 - 2.0 * (half + odd - 2.0 * half * odd))
    return sin_x, cos_x


def angles(q1: Any, q2: Any) -> Angles:
    """:class:`Angles` of a state, by :func:`sincos`."""
    s1, c1 = sincos(q1)
    s2, c2 = sincos(q2)
    return angles_of(s1, c1, s2, c2)


def angles_of(s1: Any, c1: Any, s2: Any, c2: Any) -> Angles:
    """:class:`Angles` from the sines and cosines of ``q1``, ``q2``: ``q1 + q2`` by the addition
    formulas (cheaper than a third reduction, and the sum of the exact angles)."""
    return Angles(s1, c1, s2, c2, s1 * c2 + c1 * s2, c1 * c2 - s1 * s2)


# --- kinematics (Sect. 5.1, 5.2) ------------------------------------------------------------------


def fk(k: Combinations, t: Angles) -> tuple[Any, Any]:
    """Direct kinematics (Sect. 5.1): the tip ``x = l1 sin q1 + l2 sin(q1+q2)``, ``y = -l1 cos q1 - l2 cos(q1+q2)``."""
    x = k.l1 * t.s1 + k.l2 * t.s12
    y = -k.l1 * t.c1 - k.l2 * t.c12
    return x, y


def jacobian(k: Combinations, t: Angles) -> tuple[Any, Any, Any, Any]:
    """Analytic Jacobian ``J(q) = ∂φ/∂q`` (Sect. 5.1)."""
    J11 = k.l1 * t.c1 + k.l2 * t.c12
    J12 = k.l2 * t.c12
    J21 = k.l1 * t.s1 + k.l2 * t.s12
    J22 = k.l2 * t.s12
    return J11, J12, J21, J22


def jacobian_dot(k: Combinations, t: Angles, dq: tuple[Any, Any]) -> tuple[Any, Any, Any, Any]:
    """``J̇(q, q̇)``, the time derivative of ``J``, so that ``ẍ = J̇ q̇ + J q̈``."""
    dq1, dq2 = dq
    dq12 = dq1 + dq2
    Jd11 = -k.l1 * t.s1 * dq1 - k.l2 * t.s12 * dq12
    Jd12 = -k.l2 * t.s12 * dq12
    Jd21 = k.l1 * t.c1 * dq1 + k.l2 * t.c12 * dq12
    Jd22 = k.l2 * t.c12 * dq12
    return Jd11, Jd12, Jd21, Jd22


def det_jacobian(k: Combinations, t: Angles) -> Any:
    """``det J(q) = l1 l2 sin q2``, zero when stretched out or bent over (the latter: Fig. 5.4)."""
    return k.l1 * k.l2 * t.s2


# --- dynamics (5.3), (5.4) -----------------------------------------------------------------------


def inertia(k: Combinations, t: Angles) -> tuple[Any, Any, Any, Any]:
    """Inertia matrix ``M(q)`` ((5.3)-(5.4), Sect. 5.3.2)."""
    M11 = k.a + 2 * k.b * t.c2
    M12 = k.d + k.b * t.c2
    M21 = M12
    M22 = k.d
    return M11, M12, M21, M22


def inertia_dot(k: Combinations, t: Angles, dq: tuple[Any, Any]) -> tuple[Any, Any, Any, Any]:
    """``Ṁ(q, q̇) = ∂M/∂q2 q̇2``: ``Ṁ11 = -2 h q̇2``, ``Ṁ12 = Ṁ21 = -h q̇2``, ``Ṁ22 = 0``."""
    h = k.b * t.s2
    Md11 = -2 * h * dq[1]
    Md12 = -h * dq[1]
    Md21 = Md12
    Md22 = 0.0
    return Md11, Md12, Md21, Md22


def coriolis(k: Combinations, t: Angles, dq: tuple[Any, Any]) -> tuple[Any, Any, Any, Any]:
    """Centrifugal and Coriolis matrix ``C(q, q̇)`` from the Christoffel symbols (5.6)."""
    dq1, dq2 = dq
    h = k.b * t.s2
    C11 = -h * dq2
    C12 = -h * (dq1 + dq2)
    C21 = h * dq1
    C22 = 0.0
    return C11, C12, C21, C22


def coriolis_exercise(k: Combinations, t: Angles, dq: tuple[Any, Any]) -> tuple[Any, Any, Any, Any]:
    """The chapter exercise's ``C``: the same ``C q̇`` as (5.3)-(5.4), but ``½Ṁ - C`` not skew."""
    dq1, dq2 = dq
    h = k.b * t.s2
    C11 = -2 * h * dq2
    C12 = -h * dq2
    C21 = h * dq1
    C22 = 0.0
    return C11, C12, C21, C22


def gravity(k: Combinations, t: Angles) -> tuple[Any, Any]:
    """Gravity torques ``g(q) = ∂U/∂q`` ((5.3)-(5.4); ``g(q)`` of the compact form, Sect. 5.3.2)."""
    g1 = k.k1 * t.s1 + k.k2 * t.s12
    g2 = k.k2 * t.s12
    return g1, g2


def nonlinear_effects(k: Combinations, t: Angles, dq: tuple[Any, Any]) -> tuple[Any, Any]:
    """``C(q, q̇) q̇ + g(q)``, Pinocchio's ``nonLinearEffects``."""
    dq1, dq2 = dq
    C11, C12, C21, C22 = coriolis(k, t, dq)
    g1, g2 = gravity(k, t)
    n1 = C11 * dq1 + C12 * dq2 + g1
    n2 = C21 * dq1 + C22 * dq2 + g2
    return n1, n2


def torque(
    k: Combinations, t: Angles, dq: tuple[Any, Any], ddq: tuple[Any, Any]
) -> tuple[Any, Any]:
    """Inverse dynamics, the compact form of (5.3)-(5.4): ``τ = M(q) q̈ + C(q, q̇) q̇ + g(q)``."""
    ddq1, ddq2 = ddq
    M11, M12, M21, M22 = inertia(k, t)
    n1, n2 = nonlinear_effects(k, t, dq)
    tau1 = M11 * ddq1 + M12 * ddq2 + n1
    tau2 = M21 * ddq1 + M22 * ddq2 + n2
    return tau1, tau2


def forward_dynamics(
    k: Combinations, t: Angles, dq: tuple[Any, Any], tau: tuple[Any, Any]
) -> tuple[Any, Any]:
    """``q̈ = M(q)⁻¹ (τ - C(q, q̇) q̇ - g(q))``, the 2×2 inverse in closed form, divided through
    by ``M22`` as in :func:`inertia_inverse`."""
    M11, M12, M21, M22 = inertia(k, t)
    n1, n2 = nonlinear_effects(k, t, dq)
    r1 = tau[0] - n1
    r2 = tau[1] - n2
    s = M11 - M12 * (M21 / M22)  # det M / M22
    ddq1 = (r1 - M12 / M22 * r2) / s
    ddq2 = (M11 / M22 * r2 - M21 / M22 * r1) / s
    return ddq1, ddq2


def state_derivative(
    k: Combinations, t: Angles, dq: tuple[Any, Any], tau: tuple[Any, Any]
) -> tuple[Any, Any, Any, Any]:
    """The state-space form ``d/dt [q; q̇] = [q̇; M⁻¹(τ - C q̇ - g)]``."""
    ddq1, ddq2 = forward_dynamics(k, t, dq, tau)
    return dq[0], dq[1], ddq1, ddq2


# --- energies (Sect. 5.3) ------------------------------------------------------------------------


def kinetic_energy(k: Combinations, t: Angles, dq: tuple[Any, Any]) -> Any:
    """Kinetic energy ``K = ½ q̇ᵀ M(q) q̇``."""
    dq1, dq2 = dq
    M11, M12, M21, M22 = inertia(k, t)
    return (dq1 * (M11 * dq1 + M12 * dq2) + dq2 * (M21 * dq1 + M22 * dq2)) / 2


def potential_energy(k: Combinations, t: Angles) -> Any:
    """Potential energy ``U = -(m1 lc1 + m2 l1) g cos q1 - m2 lc2 g cos(q1+q2)`` (zero at y = 0)."""
    return -k.k1 * t.c1 - k.k2 * t.c12


def total_energy(k: Combinations, t: Angles, dq: tuple[Any, Any]) -> Any:
    """Total mechanical energy ``E = K + U``."""
    return kinetic_energy(k, t, dq) + potential_energy(k, t)


def lagrangian(k: Combinations, t: Angles, dq: tuple[Any, Any]) -> Any:
    """The Lagrangian ``L = K - U`` (Sect. 5.3)."""
    return kinetic_energy(k, t, dq) - potential_energy(k, t)


# --- derivatives of (5.3)-(5.4) ------------------------------------------------------------------
# Row-major Jacobians: entry (i, j) is ∂(component i)/∂(argument j). M and C depend on q only
# through q2 (h = b sin q2, whose derivative is b cos q2); g through q1 and q1 + q2.


def gravity_dq(k: Combinations, t: Angles) -> tuple[Any, Any, Any, Any]:
    """``∂g/∂q`` of (5.3)-(5.4): ``[[k1 cos q1 + k2 cos q12, k2 cos q12], [k2 cos q12, k2 cos q12]]``."""
    G11 = k.k1 * t.c1 + k.k2 * t.c12
    G12 = k.k2 * t.c12
    return G11, G12, G12, G12


def coriolis_torque_dq(
    k: Combinations, t: Angles, dq: tuple[Any, Any]
) -> tuple[Any, Any, Any, Any]:
    """``∂(C(q, q̇) q̇)/∂q`` of (5.3)-(5.4): ``C q̇ = h [-(2 q̇1 q̇2 + q̇2²), q̇1²]``, ``∂h/∂q2 = b cos q2``."""
    dq1, dq2 = dq
    h_q2 = k.b * t.c2
    return 0.0, -h_q2 * (2 * dq1 * dq2 + dq2 * dq2), 0.0, h_q2 * dq1 * dq1


def coriolis_torque_dv(
    k: Combinations, t: Angles, dq: tuple[Any, Any]
) -> tuple[Any, Any, Any, Any]:
    """``∂(C(q, q̇) q̇)/∂q̇ = 2 C(q, q̇)``: the Christoffel ``C`` of (5.6) is linear in ``q̇`` and
    ``C(q, v) w = C(q, w) v`` (its symbols are symmetric), so ``C q̇`` is a quadratic form."""
    C11, C12, C21, C22 = coriolis(k, t, dq)
    return 2 * C11, 2 * C12, 2 * C21, 2 * C22


def torque_dq(
    k: Combinations, t: Angles, dq: tuple[Any, Any], ddq: tuple[Any, Any]
) -> tuple[Any, Any, Any, Any]:
    """``∂τ/∂q`` of ``τ = M q̈ + C q̇ + g``: ``(∂M/∂q2) q̈`` in column 2, plus the two above."""
    ddq1, ddq2 = ddq
    D11, D12, D21, D22 = coriolis_torque_dq(k, t, dq)
    G11, G12, G21, G22 = gravity_dq(k, t)
    # Ṁ at q̇ = (0, 1) is ∂M/∂q2 (M does not depend on q1).
    N11, N12, N21, N22 = inertia_dot(k, t, (0, 1))
    return (
        G11 + D11,
        G12 + D12 + N11 * ddq1 + N12 * ddq2,
        G21 + D21,
        G22 + D22 + N21 * ddq1 + N22 * ddq2,
    )


def torque_dv(k: Combinations, t: Angles, dq: tuple[Any, Any]) -> tuple[Any, Any, Any, Any]:
    """``∂τ/∂q̇ = ∂(C q̇)/∂q̇ = 2 C(q, q̇)`` (``∂τ/∂q̈`` is ``M(q)``, :func:`inertia`)."""
    return coriolis_torque_dv(k, t, dq)


def inertia_inverse(k: Combinations, t: Angles) -> tuple[Any, Any, Any, Any]:
    """``M(q)⁻¹`` ((5.3)-(5.4)), the 2×2 inverse in closed form; it is also ``∂q̈/∂τ``.

    ``M⁻¹ = [[M22, -M12], [-M21, M11]] / det M``, with every entry divided by ``M22 > 0``
    first: ``s = det M / M22 = M11 - M12 M21 / M22`` (the Schur complement of ``M22``) forms
    no product of two entries of ``M``, which overflows or underflows float64 on arms of
    extreme scale (masses of 1e160 or 1e-160 kg) where the entries themselves do not."""
    M11, M12, M21, M22 = inertia(k, t)
    s = M11 - M12 * (M21 / M22)  # det M / M22
    return 1.0 / s, -(M12 / M22) / s, -(M21 / M22) / s, (M11 / M22) / s


def forward_dynamics_dq(
    k: Combinations, t: Angles, dq: tuple[Any, Any], tau: tuple[Any, Any]
) -> tuple[Any, Any, Any, Any]:
    """``∂q̈/∂q = -M⁻¹ ∂τ/∂q``, at the ``q̈`` of :func:`forward_dynamics` (``τ`` held fixed)."""
    return _minus_product(
        inertia_inverse(k, t), torque_dq(k, t, dq, forward_dynamics(k, t, dq, tau))
    )


def forward_dynamics_dv(
    k: Combinations, t: Angles, dq: tuple[Any, Any]
) -> tuple[Any, Any, Any, Any]:
    """``∂q̈/∂q̇ = -M⁻¹ ∂τ/∂q̇ = -2 M⁻¹ C(q, q̇)``; it does not depend on ``τ``."""
    return _minus_product(inertia_inverse(k, t), torque_dv(k, t, dq))


def _minus_product(
    W: tuple[Any, Any, Any, Any], D: tuple[Any, Any, Any, Any]
) -> tuple[Any, Any, Any, Any]:
    """``-W D`` for two 2×2 matrices given by their entries in row-major order."""
    W11, W12, W21, W22 = W
    D11, D12, D21, D22 = D
    return (
        -(W11 * D11 + W12 * D21),
        -(W11 * D12 + W12 * D22),
        -(W21 * D11 + W22 * D21),
        -(W21 * D12 + W22 * D22),
    )


def state_derivative_dx(
    k: Combinations, t: Angles, dq: tuple[Any, Any], tau: tuple[Any, Any]
) -> tuple[Any, ...]:
    """``∂f/∂x`` (4×4) of the state-space form ``f = [q̇; q̈]``: ``[[0, I], [∂q̈/∂q, ∂q̈/∂q̇]]``."""
    A11, A12, A21, A22 = forward_dynamics_dq(k, t, dq, tau)
    B11, B12, B21, B22 = forward_dynamics_dv(k, t, dq)
    return (
        0.0, 0.0, 1.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        A11, A12, B11, B12,
        A21, A22, B21, B22,
    )  # fmt: skip


def state_derivative_dtau(
    k: Combinations, t: Angles, dq: tuple[Any, Any], tau: tuple[Any, Any]
) -> tuple[Any, ...]:
    """``∂f/∂τ`` (4×2) of the state-space form: ``[[0], [M⁻¹]]`` (``dq`` and ``τ`` unused)."""
    W11, W12, W21, W22 = inertia_inverse(k, t)
    return 0.0, 0.0, 0.0, 0.0, W11, W12, W21, W22


# --- the regressor: τ = Y(q, q̇, q̈) θ ------------------------------------------------------------
# θ = [a, b, d, m1 lc1 + m2 l1, m2 lc2]: every coefficient of (5.3)-(5.4) is one of them (times g
# for the gravity terms), so Y holds only sines, cosines, q̇, q̈ and g, no mass nor length.


def base_parameters(p: Any) -> tuple[Any, Any, Any, Any, Any]:
    """``θ = [a, b, d, m1 lc1 + m2 l1, m2 lc2]`` of a parameter set (Table 5.1's attributes):
    ``a = m1 lc1² + m2 (l1² + lc2²) + I1 + I2``, ``b = m2 l1 lc2``, ``d = m2 lc2² + I2``."""
    a = p.m1 * p.lc1**2 + p.m2 * (p.l1**2 + p.lc2**2) + p.I1 + p.I2
    b = p.m2 * p.l1 * p.lc2
    d = p.m2 * p.lc2**2 + p.I2
    return a, b, d, p.m1 * p.lc1 + p.m2 * p.l1, p.m2 * p.lc2


def regressor(
    k: Combinations, t: Angles, dq: tuple[Any, Any], ddq: tuple[Any, Any]
) -> tuple[Any, ...]:
    """``Y(q, q̇, q̈)`` (2×5) with ``τ = Y θ`` (5.3)-(5.4), ``θ`` as in :func:`base_parameters`."""
    dq1, dq2 = dq
    ddq1, ddq2 = ddq
    Y12 = t.c2 * (2 * ddq1 + ddq2) - t.s2 * (2 * dq1 * dq2 + dq2 * dq2)
    Y22 = t.c2 * ddq1 + t.s2 * dq1 * dq1
    g = k.g
    return (
        ddq1, Y12, ddq2, g * t.s1, g * t.s12,
        0.0, Y22, ddq1 + ddq2, 0.0, g * t.s12,
    )  # fmt: skip


def energy_regressor(k: Combinations, t: Angles, dq: tuple[Any, Any]) -> tuple[Any, ...]:
    """``φ(q, q̇)`` (5 entries) with ``E = K + U = φᵀ θ``; ``dE/dt = q̇ᵀ τ`` needs no ``q̈``."""
    dq1, dq2 = dq
    g = k.g
    # K = ½ a q̇1² + b cos q2 q̇1 (q̇1 + q̇2) + ½ d q̇2 (2 q̇1 + q̇2), U = -g (θ4 cos q1 + θ5 cos q12).
    return dq1 * dq1 / 2, t.c2 * dq1 * (dq1 + dq2), dq2 * (2 * dq1 + dq2) / 2, -g * t.c1, -g * t.c12
