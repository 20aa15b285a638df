"""The registry of the model's batched quantities: one line each.

A :class:`Quantity` names the formula of :mod:`pelican_pin.formulas`, the kinds of its batched
arguments (each a ``(..., size)`` array, :data:`SIZES`) and the shape of its result per state.
:mod:`pelican_pin.analytic` evaluates every entry (compiled loops or plain numpy) from this
table alone. Adding a quantity is one formula function, one line here and the public function
in :mod:`pelican_pin.analytic` that documents it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

from . import formulas as F

__all__ = ["QUANTITIES", "SIZES", "Quantity", "quantity"]

#: Last-axis length of each argument kind: joint vectors, and the state ``x = [q, q̇]``.
SIZES = {"q": 2, "dq": 2, "ddq": 2, "tau": 2, "x": 4}


class Quantity(NamedTuple):
    """One batched quantity of the model (made by :func:`quantity`)."""

    name: str
    formula: Callable[..., Any]
    args: tuple[str, ...]  # argument kinds; the first is "q" (or "x", whose half is q̇)
    shape: tuple[int, ...]  # result per state: () value, (n,) vector, (n, m) matrix
    sizes: tuple[int, ...]  # last-axis length of each argument
    ncomp: int  # numbers per state in the result


def quantity(
    name: str, formula: Callable[..., Any], args: tuple[str, ...], shape: tuple[int, ...]
) -> Quantity:
    """A registry entry; the sizes follow from the argument kinds, ``ncomp`` from the shape."""
    return Quantity(name, formula, args, shape, tuple(SIZES[a] for a in args), math.prod(shape))


QUANTITIES: dict[str, Quantity] = {
    q.name: q
    for q in (
        quantity("fk", F.fk, ("q",), (2,)),
        quantity("jacobian", F.jacobian, ("q",), (2, 2)),
        quantity("jacobian_dot", F.jacobian_dot, ("q", "dq"), (2, 2)),
        quantity("det_jacobian", F.det_jacobian, ("q",), ()),
        quantity("inertia", F.inertia, ("q",), (2, 2)),
        quantity("inertia_dot", F.inertia_dot, ("q", "dq"), (2, 2)),
        quantity("coriolis", F.coriolis, ("q", "dq"), (2, 2)),
        quantity("coriolis_exercise", F.coriolis_exercise, ("q", "dq"), (2, 2)),
        quantity("gravity", F.gravity, ("q",), (2,)),
        quantity("nonlinear_effects", F.nonlinear_effects, ("q", "dq"), (2,)),
        quantity("torque", F.torque, ("q", "dq", "ddq"), (2,)),
        quantity("forward_dynamics", F.forward_dynamics, ("q", "dq", "tau"), (2,)),
        quantity("state_derivative", F.state_derivative, ("x", "tau"), (4,)),
        quantity("kinetic_energy", F.kinetic_energy, ("q", "dq"), ()),
        quantity("potential_energy", F.potential_energy, ("q",), ()),
        quantity("total_energy", F.total_energy, ("q", "dq"), ()),
        quantity("lagrangian", F.lagrangian, ("q", "dq"), ()),
        # derivatives of (5.3)-(5.4) and the regressor
        quantity("torque_dq", F.torque_dq, ("q", "dq", "ddq"), (2, 2)),
        quantity("torque_dv", F.torque_dv, ("q", "dq"), (2, 2)),
        quantity("gravity_dq", F.gravity_dq, ("q",), (2, 2)),
        quantity("coriolis_torque_dq", F.coriolis_torque_dq, ("q", "dq"), (2, 2)),
        quantity("coriolis_torque_dv", F.coriolis_torque_dv, ("q", "dq"), (2, 2)),
        quantity("inertia_inverse", F.inertia_inverse, ("q",), (2, 2)),
        quantity("forward_dynamics_dq", F.forward_dynamics_dq, ("q", "dq", "tau"), (2, 2)),
        quantity("forward_dynamics_dv", F.forward_dynamics_dv, ("q", "dq"), (2, 2)),
        quantity("state_derivative_dx", F.state_derivative_dx, ("x", "tau"), (4, 4)),
        quantity("state_derivative_dtau", F.state_derivative_dtau, ("x", "tau"), (4, 2)),
        quantity("regressor", F.regressor, ("q", "dq", "ddq"), (2, 5)),
        quantity("energy_regressor", F.energy_regressor, ("q", "dq"), (5,)),
    )
}
