"""The analytic face bound to one arm: :class:`AnalyticFace`, a :class:`pelican_pin.face.Face`."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike

from .._validate import params_or_book
from ..face import Array, IKSolutions, document_methods
from ..params import PelicanParams
from . import derivatives, dynamics, kinematics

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
        return kinematics.fk(q, params=self.params, **options)

    def jacobian(self, q: ArrayLike, **options: Unpack[Options]) -> Array:
        return kinematics.jacobian(q, params=self.params, **options)

    def jacobian_dot(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return kinematics.jacobian_dot(q, dq, params=self.params, **options)

    def det_jacobian(self, q: ArrayLike, **options: Unpack[Options]) -> Array:
        return kinematics.det_jacobian(q, params=self.params, **options)

    def is_singular(self, q: ArrayLike, *, tol: float = 1e-9) -> np.ndarray:
        return kinematics.is_singular(q, tol=tol, params=self.params)

    def ik(
        self, p: ArrayLike, *, on_unreachable: Literal["raise", "nan"] = "raise", tol: float = 1e-9
    ) -> IKSolutions:
        return kinematics.ik(p, params=self.params, on_unreachable=on_unreachable, tol=tol)

    def inertia(self, q: ArrayLike, **options: Unpack[Options]) -> Array:
        return dynamics.inertia(q, params=self.params, **options)

    def inertia_dot(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return dynamics.inertia_dot(q, dq, params=self.params, **options)

    def coriolis(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return dynamics.coriolis(q, dq, params=self.params, **options)

    def coriolis_exercise(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return dynamics.coriolis_exercise(q, dq, params=self.params, **options)

    def gravity(self, q: ArrayLike, **options: Unpack[Options]) -> Array:
        return dynamics.gravity(q, params=self.params, **options)

    def nonlinear_effects(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return dynamics.nonlinear_effects(q, dq, params=self.params, **options)

    def torque(
        self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike, **options: Unpack[Options]
    ) -> Array:
        return dynamics.torque(q, dq, ddq, params=self.params, **options)

    def forward_dynamics(
        self, q: ArrayLike, dq: ArrayLike, tau: ArrayLike, **options: Unpack[Options]
    ) -> Array:
        return dynamics.forward_dynamics(q, dq, tau, params=self.params, **options)

    def state_derivative(self, x: ArrayLike, tau: ArrayLike, **options: Unpack[Options]) -> Array:
        return dynamics.state_derivative(x, tau, params=self.params, **options)

    def kinetic_energy(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return dynamics.kinetic_energy(q, dq, params=self.params, **options)

    def potential_energy(self, q: ArrayLike, **options: Unpack[Options]) -> Array:
        return dynamics.potential_energy(q, params=self.params, **options)

    def total_energy(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return dynamics.total_energy(q, dq, params=self.params, **options)

    def lagrangian(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return dynamics.lagrangian(q, dq, params=self.params, **options)

    def torque_dq(
        self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike, **options: Unpack[Options]
    ) -> Array:
        return derivatives.torque_dq(q, dq, ddq, params=self.params, **options)

    def torque_dv(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return derivatives.torque_dv(q, dq, params=self.params, **options)

    def gravity_dq(self, q: ArrayLike, **options: Unpack[Options]) -> Array:
        return derivatives.gravity_dq(q, params=self.params, **options)

    def coriolis_torque_dq(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return derivatives.coriolis_torque_dq(q, dq, params=self.params, **options)

    def coriolis_torque_dv(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return derivatives.coriolis_torque_dv(q, dq, params=self.params, **options)

    def inertia_inverse(self, q: ArrayLike, **options: Unpack[Options]) -> Array:
        return derivatives.inertia_inverse(q, params=self.params, **options)

    def forward_dynamics_dq(
        self, q: ArrayLike, dq: ArrayLike, tau: ArrayLike, **options: Unpack[Options]
    ) -> Array:
        return derivatives.forward_dynamics_dq(q, dq, tau, params=self.params, **options)

    def forward_dynamics_dv(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return derivatives.forward_dynamics_dv(q, dq, params=self.params, **options)

    def state_derivative_dx(
        self, x: ArrayLike, tau: ArrayLike, **options: Unpack[Options]
    ) -> Array:
        return derivatives.state_derivative_dx(x, tau, params=self.params, **options)

    def state_derivative_dtau(
        self, x: ArrayLike, tau: ArrayLike, **options: Unpack[Options]
    ) -> Array:
        return derivatives.state_derivative_dtau(x, tau, params=self.params, **options)

    def regressor(
        self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike, **options: Unpack[Options]
    ) -> Array:
        return derivatives.regressor(q, dq, ddq, params=self.params, **options)

    def energy_regressor(self, q: ArrayLike, dq: ArrayLike, **options: Unpack[Options]) -> Array:
        return derivatives.energy_regressor(q, dq, params=self.params, **options)

    def base_parameters(self) -> Array:
        return derivatives.base_parameters(params=self.params)


document_methods(AnalyticFace, kinematics, dynamics, derivatives)
