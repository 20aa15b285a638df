"""The Pinocchio face bound to one model: :class:`PinocchioFace`, a :class:`pelican_pin.face.Face`."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike

from .._validate import params_or_book
from ..face import Array, IKSolutions
from ..params import PelicanParams
from .context import context
from .derivatives import (
    base_parameters,
    coriolis_torque_dq,
    coriolis_torque_dv,
    energy_regressor,
    forward_dynamics_dq,
    forward_dynamics_dv,
    gravity_dq,
    inertia_inverse,
    regressor,
    state_derivative_dtau,
    state_derivative_dx,
    torque_dq,
    torque_dv,
)
from .dynamics import (
    coriolis,
    coriolis_exercise,
    forward_dynamics,
    gravity,
    inertia,
    inertia_dot,
    kinetic_energy,
    lagrangian,
    nonlinear_effects,
    potential_energy,
    state_derivative,
    torque,
    total_energy,
)
from .kinematics import (
    det_jacobian,
    fk,
    ik,
    is_singular,
    jacobian,
    jacobian_dot,
)

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["PinocchioFace"]


class PinocchioFace:
    """The Pinocchio face of one model: ``PinocchioFace(model).inertia(q)``, a :class:`Face`.

    Each method is the module function of the same name with ``model`` and ``params`` bound.

    Args:
        model: a ``pinocchio.Model`` of the Pelican; None for the default model of ``params``.
        params: selects the default model when ``model`` is None (None: Table 5.1); otherwise
            only validated, every number comes from the model.
    """

    name = "pinocchio"

    def __init__(self, model: pin.Model | None = None, *, params: PelicanParams | None = None):
        self.params: PelicanParams = params_or_book(params)
        self.model: pin.Model = context(self.params, model).model

    def __repr__(self) -> str:
        return f"PinocchioFace(model with nq={self.model.nq}, params={self.params!r})"

    def fk(self, q: ArrayLike) -> Array:
        return fk(q, params=self.params, model=self.model)

    def jacobian(self, q: ArrayLike) -> Array:
        return jacobian(q, params=self.params, model=self.model)

    def jacobian_dot(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return jacobian_dot(q, dq, params=self.params, model=self.model)

    def det_jacobian(self, q: ArrayLike) -> Array:
        return det_jacobian(q, params=self.params, model=self.model)

    def is_singular(self, q: ArrayLike, *, tol: float = 1e-9) -> np.ndarray:
        return is_singular(q, tol=tol, params=self.params, model=self.model)

    def ik(
        self, p: ArrayLike, *, on_unreachable: Literal["raise", "nan"] = "raise", tol: float = 1e-9
    ) -> IKSolutions:
        return ik(p, params=self.params, model=self.model, on_unreachable=on_unreachable, tol=tol)

    def inertia(self, q: ArrayLike) -> Array:
        return inertia(q, params=self.params, model=self.model)

    def inertia_dot(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return inertia_dot(q, dq, params=self.params, model=self.model)

    def coriolis(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return coriolis(q, dq, params=self.params, model=self.model)

    def coriolis_exercise(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return coriolis_exercise(q, dq, params=self.params, model=self.model)

    def gravity(self, q: ArrayLike) -> Array:
        return gravity(q, params=self.params, model=self.model)

    def nonlinear_effects(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return nonlinear_effects(q, dq, params=self.params, model=self.model)

    def torque(self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike) -> Array:
        return torque(q, dq, ddq, params=self.params, model=self.model)

    def forward_dynamics(self, q: ArrayLike, dq: ArrayLike, tau: ArrayLike) -> Array:
        return forward_dynamics(q, dq, tau, params=self.params, model=self.model)

    def state_derivative(self, x: ArrayLike, tau: ArrayLike) -> Array:
        return state_derivative(x, tau, params=self.params, model=self.model)

    def kinetic_energy(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return kinetic_energy(q, dq, params=self.params, model=self.model)

    def potential_energy(self, q: ArrayLike) -> Array:
        return potential_energy(q, params=self.params, model=self.model)

    def total_energy(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return total_energy(q, dq, params=self.params, model=self.model)

    def lagrangian(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return lagrangian(q, dq, params=self.params, model=self.model)

    def torque_dq(self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike) -> Array:
        return torque_dq(q, dq, ddq, params=self.params, model=self.model)

    def torque_dv(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return torque_dv(q, dq, params=self.params, model=self.model)

    def gravity_dq(self, q: ArrayLike) -> Array:
        return gravity_dq(q, params=self.params, model=self.model)

    def coriolis_torque_dq(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return coriolis_torque_dq(q, dq, params=self.params, model=self.model)

    def coriolis_torque_dv(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return coriolis_torque_dv(q, dq, params=self.params, model=self.model)

    def inertia_inverse(self, q: ArrayLike) -> Array:
        return inertia_inverse(q, params=self.params, model=self.model)

    def forward_dynamics_dq(self, q: ArrayLike, dq: ArrayLike, tau: ArrayLike) -> Array:
        return forward_dynamics_dq(q, dq, tau, params=self.params, model=self.model)

    def forward_dynamics_dv(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return forward_dynamics_dv(q, dq, params=self.params, model=self.model)

    def state_derivative_dx(self, x: ArrayLike, tau: ArrayLike) -> Array:
        return state_derivative_dx(x, tau, params=self.params, model=self.model)

    def state_derivative_dtau(self, x: ArrayLike, tau: ArrayLike) -> Array:
        return state_derivative_dtau(x, tau, params=self.params, model=self.model)

    def regressor(self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike) -> Array:
        return regressor(q, dq, ddq, params=self.params, model=self.model)

    def energy_regressor(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return energy_regressor(q, dq, params=self.params, model=self.model)

    def base_parameters(self) -> Array:
        return base_parameters(params=self.params, model=self.model)
