"""The analytic face bound to one arm: :class:`AnalyticFace`, a :class:`pelican_pin.face.Face`."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike

from .._validate import params_or_book
from ..face import Array, IKSolutions
from ..params import PelicanParams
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
from .kinematics import det_jacobian, fk, ik, is_singular, jacobian, jacobian_dot

if TYPE_CHECKING:
    from typing_extensions import Unpack

    from .options import Options

__all__ = ["AnalyticFace"]


class AnalyticFace:
    """The analytic face of one arm: ``AnalyticFace(params).inertia(q)``, a :class:`Face`.

    Each method is the module function of the same name with ``params`` bound (None: Table
    5.1), taking the same options (``out=``, ``workers=``, ``backend=``).
    """

    name = "analytic"

    def __init__(self, params: PelicanParams | None = None) -> None:
        self.params: PelicanParams = params_or_book(params)

    def __repr__(self) -> str:
        return f"AnalyticFace({self.params!r})"

    def fk(self, q: ArrayLike, **options: Unpack[Options]) -> Array:
        return fk(q, params=self.params, **options)

    def jacobian(self, q: ArrayLike, **options: Unpack[Options]) -> Array:
        return jacobian(q, params=self.params, **options)

    def jacobian_dot(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return jacobian_dot(q, dq, params=self.params, **options)

    def det_jacobian(self, q: ArrayLike, **options: Unpack[Options]) -> Array:
        return det_jacobian(q, params=self.params, **options)

    def is_singular(self, q: ArrayLike, *, tol: float = 1e-9) -> np.ndarray:
        return is_singular(q, tol=tol, params=self.params)

    def ik(
        self, p: ArrayLike, *, on_unreachable: Literal["raise", "nan"] = "raise", tol: float = 1e-9
    ) -> IKSolutions:
        return ik(p, params=self.params, on_unreachable=on_unreachable, tol=tol)

    def inertia(self, q: ArrayLike, **options: Unpack[Options]) -> Array:
        return inertia(q, params=self.params, **options)

    def inertia_dot(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return inertia_dot(q, dq, params=self.params, **options)

    def coriolis(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return coriolis(q, dq, params=self.params, **options)

    def coriolis_exercise(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return coriolis_exercise(q, dq, params=self.params, **options)

    def gravity(self, q: ArrayLike, **options: Unpack[Options]) -> Array:
        return gravity(q, params=self.params, **options)

    def nonlinear_effects(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return nonlinear_effects(q, dq, params=self.params, **options)

    def torque(
        self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike, **options: Unpack[Options]
    ) -> Array:
        return torque(q, dq, ddq, params=self.params, **options)

    def forward_dynamics(
        self, q: ArrayLike, dq: ArrayLike, tau: ArrayLike, **options: Unpack[Options]
    ) -> Array:
        return forward_dynamics(q, dq, tau, params=self.params, **options)

    def state_derivative(self, x: ArrayLike, tau: ArrayLike, **options: Unpack[Options]) -> Array:
        return state_derivative(x, tau, params=self.params, **options)

    def kinetic_energy(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return kinetic_energy(q, dq, params=self.params, **options)

    def potential_energy(self, q: ArrayLike, **options: Unpack[Options]) -> Array:
        return potential_energy(q, params=self.params, **options)

    def total_energy(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return total_energy(q, dq, params=self.params, **options)

    def lagrangian(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return lagrangian(q, dq, params=self.params, **options)

    def torque_dq(
        self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike, **options: Unpack[Options]
    ) -> Array:
        return torque_dq(q, dq, ddq, params=self.params, **options)

    def torque_dv(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return torque_dv(q, dq, params=self.params, **options)

    def gravity_dq(self, q: ArrayLike, **options: Unpack[Options]) -> Array:
        return gravity_dq(q, params=self.params, **options)

    def coriolis_torque_dq(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return coriolis_torque_dq(q, dq, params=self.params, **options)

    def coriolis_torque_dv(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return coriolis_torque_dv(q, dq, params=self.params, **options)

    def inertia_inverse(self, q: ArrayLike, **options: Unpack[Options]) -> Array:
        return inertia_inverse(q, params=self.params, **options)

    def forward_dynamics_dq(
        self, q: ArrayLike, dq: ArrayLike, tau: ArrayLike, **options: Unpack[Options]
    ) -> Array:
        return forward_dynamics_dq(q, dq, tau, params=self.params, **options)

    def forward_dynamics_dv(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return forward_dynamics_dv(q, dq, params=self.params, **options)

    def state_derivative_dx(
        self, x: ArrayLike, tau: ArrayLike, **options: Unpack[Options]
    ) -> Array:
        return state_derivative_dx(x, tau, params=self.params, **options)

    def state_derivative_dtau(
        self, x: ArrayLike, tau: ArrayLike, **options: Unpack[Options]
    ) -> Array:
        return state_derivative_dtau(x, tau, params=self.params, **options)

    def regressor(
        self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike, **options: Unpack[Options]
    ) -> Array:
        return regressor(q, dq, ddq, params=self.params, **options)

    def energy_regressor(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return energy_regressor(q, dq, params=self.params, **options)

    def base_parameters(self) -> Array:
        return base_parameters(params=self.params)
