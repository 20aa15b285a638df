"""The controllers' laws (chapters 6-11 of the book), each written once, as plain arithmetic.

Like :mod:`pelican_pin.formulas`, each law is pure arithmetic on floats or numpy arrays, so the
classes of :mod:`pelican_pin.control` evaluate it on numpy columns (the model terms from their
face, analytic or Pinocchio) and the compiled RK4 stage of :mod:`pelican_pin._rk4` on floats
inside its loop (the model terms from :mod:`pelican_pin.formulas`), with the same numbers.

Arguments: ``gains = (Kp11, Kp12, Kp21, Kp22, Kv11, ..., Ki22)`` (row-major, 12 numbers);
pairs ``e = qd - q``, ``de = q̇d - q̇``, ``ddqd = q̈d``, ``z`` (PID's integral of ``e``);
``m = model terms`` (:class:`Terms`); ``given``: a torque computed elsewhere (see
:func:`given`). Each returns ``(τ1, τ2)``.
"""

from __future__ import annotations

from typing import Any, NamedTuple

__all__ = [
    "Terms",
    "computed_torque",
    "given",
    "pd",
    "pd_desired_gravity",
    "pd_gravity",
    "pd_plus",
    "pid",
]

Pair = tuple[Any, Any]


class Terms(NamedTuple):
    """Model terms at the measured state: ``M(q)`` (``M11, M12, M21, M22``), the nonlinear
    effects ``n = C(q, q̇) q̇ + g(q)``, ``C(q, q̇) q̇d``, ``g(q)``, ``g(qd)``; each law reads the
    ones it needs (the controllers pass None for the others)."""

    M: Any
    n: Any
    Cdqd: Any
    g: Any
    gd: Any


def _k(gains: Any, j: int, x: Pair) -> Pair:
    """``K x`` for the 2×2 gain matrix number ``j`` (0: Kp, 1: Kv, 2: Ki) of ``gains``."""
    b = 4 * j
    return gains[b] * x[0] + gains[b + 1] * x[1], gains[b + 2] * x[0] + gains[b + 3] * x[1]


def pd(gains: Any, e: Pair, de: Pair, ddqd: Pair, z: Pair, m: Terms, given: Pair) -> Pair:
    """PD control (chapter 6): ``τ = Kp q̃ + Kv q̃̇``."""
    p, v = _k(gains, 0, e), _k(gains, 1, de)
    return p[0] + v[0], p[1] + v[1]


def pd_gravity(gains: Any, e: Pair, de: Pair, ddqd: Pair, z: Pair, m: Terms, given: Pair) -> Pair:
    """PD with gravity compensation (chapter 7): ``τ = Kp q̃ + Kv q̃̇ + g(q)``."""
    u = pd(gains, e, de, ddqd, z, m, given)
    return u[0] + m.g[0], u[1] + m.g[1]


def pd_desired_gravity(
    gains: Any, e: Pair, de: Pair, ddqd: Pair, z: Pair, m: Terms, given: Pair
) -> Pair:
    """PD with desired gravity compensation (chapter 8): ``τ = Kp q̃ + Kv q̃̇ + g(qd)``."""
    u = pd(gains, e, de, ddqd, z, m, given)
    return u[0] + m.gd[0], u[1] + m.gd[1]


def pid(gains: Any, e: Pair, de: Pair, ddqd: Pair, z: Pair, m: Terms, given: Pair) -> Pair:
    """PID control (chapter 9): ``τ = Kp q̃ + Kv q̃̇ + Ki ∫q̃``, ``z = ∫q̃`` (``ż = q̃``)."""
    u, i = pd(gains, e, de, ddqd, z, m, given), _k(gains, 2, z)
    return u[0] + i[0], u[1] + i[1]


def pd_plus(gains: Any, e: Pair, de: Pair, ddqd: Pair, z: Pair, m: Terms, given: Pair) -> Pair:
    """PD+ (chapter 11): ``τ = Kp q̃ + Kv q̃̇ + M(q) q̈d + C(q, q̇) q̇d + g(q)``."""
    u = pd(gains, e, de, ddqd, z, m, given)
    M11, M12, M21, M22 = m.M
    f1 = M11 * ddqd[0] + M12 * ddqd[1]
    f2 = M21 * ddqd[0] + M22 * ddqd[1]
    return u[0] + f1 + m.Cdqd[0] + m.g[0], u[1] + f2 + m.Cdqd[1] + m.g[1]


def computed_torque(
    gains: Any, e: Pair, de: Pair, ddqd: Pair, z: Pair, m: Terms, given: Pair
) -> Pair:
    """Computed torque (chapter 10): ``τ = M(q)(q̈d + Kv q̃̇ + Kp q̃) + C(q, q̇) q̇ + g(q)``."""
    v, p = _k(gains, 1, de), _k(gains, 0, e)
    a1, a2 = ddqd[0] + v[0] + p[0], ddqd[1] + v[1] + p[1]
    M11, M12, M21, M22 = m.M
    return M11 * a1 + M12 * a2 + m.n[0], M21 * a1 + M22 * a2 + m.n[1]


def given(gains: Any, e: Pair, de: Pair, ddqd: Pair, z: Pair, m: Terms, given: Pair) -> Pair:
    """A torque computed outside the loop (any other controller, evaluated in Python)."""
    return given
