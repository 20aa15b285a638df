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

__all__ = ["QUANTITIES", "SIZES", "Quantity"]

#: Last-axis length of each argument kind: joint vectors, and the state ``x = [q, q̇]``.
SIZES = {"q": 2, "dq": 2, "ddq": 2, "tau": 2, "x": 4}


class Quantity(NamedTuple):
    """One batched quantity of the model."""

    name: str
    formula: Callable[..., Any]
    args: tuple[str, ...]  # argument kinds; the first is "q" (or "x", whose half is q̇)
    shape: tuple[int, ...]  # result per state: () value, (n,) vector, (n, m) matrix

    @property
    def sizes(self) -> tuple[int, ...]:
        return tuple(SIZES[a] for a in self.args)

    @property
    def ncomp(self) -> int:
        """Numbers per state in the result."""
        return math.prod(self.shape)


QUANTITIES: dict[str, Quantity] = {
    q.name: q
    for q in (
        Quantity("fk", F.fk, ("q",), (2,)),
        Quantity("jacobian", F.jacobian, ("q",), (2, 2)),
        Quantity("jacobian_dot", F.jacobian_dot, ("q", "dq"), (2, 2)),
        Quantity("det_jacobian", F.det_jacobian, ("q",), ()),
        Quantity("inertia", F.inertia, ("q",), (2, 2)),
        Quantity("inertia_dot", F.inertia_dot, ("q", "dq"), (2, 2)),
        Quantity("coriolis", F.coriolis, ("q", "dq"), (2, 2)),
        Quantity("coriolis_exercise", F.coriolis_exercise, ("q", "dq"), (2, 2)),
        Quantity("gravity", F.gravity, ("q",), (2,)),
        Quantity("nonlinear_effects", F.nonlinear_effects, ("q", "dq"), (2,)),
        Quantity("torque", F.torque, ("q", "dq", "ddq"), (2,)),
        Quantity("forward_dynamics", F.forward_dynamics, ("q", "dq", "tau"), (2,)),
        Quantity("state_derivative", F.state_derivative, ("x", "tau"), (4,)),
        Quantity("kinetic_energy", F.kinetic_energy, ("q", "dq"), ()),
        Quantity("potential_energy", F.potential_energy, ("q",), ()),
        Quantity("total_energy", F.total_energy, ("q", "dq"), ()),
        Quantity("lagrangian", F.lagrangian, ("q", "dq"), ()),
    )
}
