"""The registry of the model's quantities: one line each, read by every part of the package.

A :class:`Quantity` names a quantity both faces provide, the formula of
:mod:`pelican_pin.formulas` that the analytic face compiles for it (None for the three that are
not one formula per state: ``is_singular``, ``ik``, ``base_parameters``), the kinds of its
batched arguments (each a ``(..., size)`` array, :data:`SIZES`; ``p`` is a tip target), the
shape of its result per state, and the tolerance ``verify`` allows between the two faces with
the reason for it. :mod:`pelican_pin.analytic` evaluates every formula from this table alone;
:class:`pelican_pin.face.Face` has one method per entry; ``verify`` and the tests walk it.

Adding a quantity is one formula function, one line here, the public function of
:mod:`pelican_pin.analytic` that documents it and its Pinocchio computation in
:mod:`pelican_pin.pin_face`.

Tolerances come from float64 rounding: the faces evaluate the same quantity by different
algorithms (closed form vs recursive spatial algebra), so they differ by a few ulps of its
magnitude over the sampled ranges (angles over the full circle, ``|q̇| <= 3`` rad/s,
``|q̈| <= 30`` rad/s², torques within the effort limits 150/15 N m), times the conditioning of
``M`` (at most 35) where ``M⁻¹`` enters. Each is about 100 times that rounding; a 1 % change of
any parameter moves the quantities by many orders of magnitude more. For another arm ``verify``
multiplies ``tol`` by the factor its ``rounding`` names (:mod:`pelican_pin.verify.tolerances`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Literal, NamedTuple

from . import formulas as F

__all__ = ["FACE_QUANTITIES", "Quantity"]

#: Last-axis length of each argument kind: joint vectors, the state ``x = [q, q̇]``, a target.
SIZES = {"q": 2, "dq": 2, "ddq": 2, "tau": 2, "x": 4, "p": 2}

Group = Literal["kinematics", "dynamics", "energy", "derivatives"]

#: What a quantity's rounding grows with on an arm other than Table 5.1's (see
#: :func:`pelican_pin.verify.tolerances.arm_factors`): the reach (``length``, ``area``), the
#: links' length ratio (``angle``), the size of ``M``, ``C`` and ``g`` (``dynamics``), that size
#: through ``M⁻¹`` and its conditioning (``inverse``, ``acceleration``, ``acceleration_slope``),
#: ``g / l1`` (``regressor``), nothing (``count``).
Rounding = Literal[
    "length", "area", "angle", "count", "dynamics", "inverse", "acceleration",
    "acceleration_slope", "regressor",
]  # fmt: skip


class Quantity(NamedTuple):
    """One quantity of the model (made by :func:`_entry`)."""

    name: str
    group: Group  # the verify section that compares the faces on it
    formula: Callable[..., Any] | None  # the closed form per state; None: not one formula
    args: tuple[str, ...]  # argument kinds; the first is "q" (or "x", whose half is q̇)
    shape: tuple[int, ...]  # result per state: () value, (n,) vector, (n, m) matrix
    tol: float  # largest absolute difference verify allows between the faces (Table 5.1)
    why: str  # the unit and magnitude that set ``tol``
    rounding: Rounding  # what ``tol`` grows with on another arm
    sizes: tuple[int, ...]  # last-axis length of each argument
    ncomp: int  # numbers per state in the result


def _entry(
    name: str,
    group: Group,
    formula: Callable[..., Any] | None,
    args: tuple[str, ...],
    shape: tuple[int, ...],
    tol: float,
    why: str,
    rounding: Rounding,
) -> Quantity:
    """A registry entry; the sizes follow from the argument kinds, ``ncomp`` from the shape."""
    sizes = tuple(SIZES[a] for a in args)
    return Quantity(name, group, formula, args, shape, tol, why, rounding, sizes, math.prod(shape))


_Q, _D = ("q",), ("q", "dq")
_QDA, _QDT, _XT = ("q", "dq", "ddq"), ("q", "dq", "tau"), ("x", "tau")
_M22 = (2, 2)

#: Every quantity both faces provide, in the book's order (Sects. 5.1-5.3), then derivatives.
FACE_QUANTITIES: dict[str, Quantity] = {
    q.name: q
    for q in (
        # kinematics, Sects. 5.1 and 5.2
        _entry(
            "fk", "kinematics", F.fk, _Q, (2,), 1e-13,
            "m; |p| <= 0.52 m, rounding ~1e-16 m", "length",
        ),
        _entry(
            "jacobian", "kinematics", F.jacobian, _Q, _M22, 1e-13,
            "m; entries <= 0.52 m", "length",
        ),
        _entry(
            "jacobian_dot", "kinematics", F.jacobian_dot, _D, _M22, 1e-12,
            "m/s; entries <= 0.52 m x 6 rad/s", "length",
        ),
        _entry(
            "det_jacobian", "kinematics", F.det_jacobian, _Q, (), 1e-13,
            "m²; |det J| <= l1 l2 = 0.068 m²", "area",
        ),
        _entry(
            "is_singular", "kinematics", None, _Q, (), 0.0,
            "count of states where the verdicts differ", "count",
        ),
        _entry(
            "ik", "kinematics", None, ("p",), (2,), 1e-9,
            "rad, both branches; acos amplifies rounding by <= 13 for r >= 0.02 m", "angle",
        ),
        # dynamics (5.3), (5.4)
        _entry(
            "inertia", "dynamics", F.inertia, _Q, _M22, 1e-13,
            "kg m²; entries <= 0.36 kg m²", "dynamics",
        ),
        _entry(
            "inertia_dot", "dynamics", F.inertia_dot, _D, _M22, 1e-12,
            "kg m²/s; ~1e-14 from subtracting dg/dq (~12) in Pinocchio", "dynamics",
        ),
        _entry(
            "coriolis", "dynamics", F.coriolis, _D, _M22, 1e-13,
            "kg m²/s; entries <= 0.08 kg m²/s", "dynamics",
        ),
        _entry(
            "coriolis_exercise", "dynamics", F.coriolis_exercise, _D, _M22, 1e-12,
            "kg m²/s; row 1 comes from Pinocchio's dM/dt", "dynamics",
        ),
        _entry(
            "gravity", "dynamics", F.gravity, _Q, (2,), 1e-12,
            "N m; entries <= 12 N m", "dynamics",
        ),
        _entry(
            "nonlinear_effects", "dynamics", F.nonlinear_effects, _D, (2,), 1e-12,
            "N m; entries <= 13 N m", "dynamics",
        ),
        _entry(
            "torque", "dynamics", F.torque, _QDA, (2,), 1e-11,
            "N m; entries <= 25 N m", "dynamics",
        ),
        _entry(
            "forward_dynamics", "dynamics", F.forward_dynamics, _QDT, (2,), 1e-9,
            "rad/s²; up to 1e4 rad/s², cond(M) <= 35", "acceleration",
        ),
        _entry(
            "state_derivative", "dynamics", F.state_derivative, _XT, (4,), 1e-9,
            "rad/s²; as forward_dynamics", "acceleration",
        ),
        # energies
        _entry(
            "kinetic_energy", "energy", F.kinetic_energy, _D, (), 1e-12,
            "J; K <= 4 J", "dynamics",
        ),
        _entry(
            "potential_energy", "energy", F.potential_energy, _Q, (), 1e-12,
            "J; |U| <= 12 J", "dynamics",
        ),
        _entry(
            "total_energy", "energy", F.total_energy, _D, (), 1e-12,
            "J; |E| <= 16 J", "dynamics",
        ),
        _entry("lagrangian", "energy", F.lagrangian, _D, (), 1e-12, "J; |L| <= 16 J", "dynamics"),
        # derivatives of (5.3)-(5.4), the regressor τ = Y θ and the base parameters θ
        _entry(
            "torque_dq", "derivatives", F.torque_dq, _QDA, _M22, 1e-11,
            "N m/rad; entries <= 15", "dynamics",
        ),
        _entry(
            "torque_dv", "derivatives", F.torque_dv, _D, _M22, 1e-13,
            "N m s/rad; |2 C| <= 2 b (|q̇1| + |q̇2|) = 0.15", "dynamics",
        ),
        _entry(
            "gravity_dq", "derivatives", F.gravity_dq, _Q, _M22, 1e-12,
            "N m/rad; entries <= 12", "dynamics",
        ),
        _entry(
            "coriolis_torque_dq", "derivatives", F.coriolis_torque_dq, _D, _M22, 1e-12,
            "N m/rad; <= 0.33, Pinocchio subtracts dg/dq (12)", "dynamics",
        ),
        _entry(
            "coriolis_torque_dv", "derivatives", F.coriolis_torque_dv, _D, _M22, 1e-13,
            "N m s/rad; as torque_dv", "dynamics",
        ),
        _entry(
            "inertia_inverse", "derivatives", F.inertia_inverse, _Q, _M22, 1e-10,
            "1/(kg m²); entries <= 92 = 1/min λ(M), cond(M) <= 35", "inverse",
        ),
        _entry(
            "forward_dynamics_dq", "derivatives", F.forward_dynamics_dq, _QDT, _M22, 1e-8,
            "1/s²; up to 1e4 (q̈ up to 1e4 rad/s² enters through ∂M/∂q2 q̈), cond(M) <= 35",
            "acceleration_slope",
        ),
        _entry(
            "forward_dynamics_dv", "derivatives", F.forward_dynamics_dv, _D, _M22, 1e-11,
            "1/s; -2 M⁻¹ C, entries <= 15", "acceleration_slope",
        ),
        _entry(
            "state_derivative_dx", "derivatives", F.state_derivative_dx, _XT, (4, 4), 1e-8,
            "as forward_dynamics_dq", "acceleration_slope",
        ),
        _entry(
            "state_derivative_dtau", "derivatives", F.state_derivative_dtau, _XT, (4, 2), 1e-10,
            "as inertia_inverse", "inverse",
        ),
        _entry(
            "regressor", "derivatives", F.regressor, _QDA, (2, 5), 1e-11,
            "rad/s², m/s²; entries <= 120; Pinocchio's b column is divided by l1", "regressor",
        ),
        _entry(
            "energy_regressor", "derivatives", F.energy_regressor, _D, (5,), 1e-12,
            "rad²/s², m/s²; entries <= 18; as regressor", "regressor",
        ),
        _entry(
            "base_parameters", "derivatives", None, (), (5,), 1e-13,
            "kg m², kg m; entries <= 1.2", "dynamics",
        ),
    )
}  # fmt: skip

#: The quantities the analytic face evaluates from one formula per state (compiled or numpy).
QUANTITIES: dict[str, Quantity] = {
    n: q for n, q in FACE_QUANTITIES.items() if q.formula is not None
}
