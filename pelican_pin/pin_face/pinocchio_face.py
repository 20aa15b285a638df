"""The Pinocchio face bound to one model: :class:`PinocchioFace`, a :class:`pelican_pin.face.Face`."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike

from .._validate import params_or_book
from ..errors import PelicanError
from ..face import Array, IKSolutions, document_methods
from ..params import PelicanParams
from . import derivatives, dynamics, kinematics
from .context import context

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["PinocchioFace"]


class PinocchioFace:
    """The Pinocchio face of one model: ``PinocchioFace(model).inertia(q)``, a :class:`Face`.

    Each method is the module function of the same name with ``model`` bound.

    Args:
        model: a ``pinocchio.Model`` of the Pelican; None for the default model of ``params``.
        params: selects the default model when ``model`` is None (None: Table 5.1). With a
            model it may only repeat the model's own parameters (else :class:`PelicanError`).

    ``params`` is the arm's parameters: the given ones, or, for a model given alone, the ones
    measured on it (masses, centres of mass, inertias, link lengths and gravity, see
    :func:`pelican_pin.pin_face.context.Context.params`), which whatever reads a face's
    parameters (energies of a simulation, the Table 5.2 constants, tuning) then uses.
    """

    name = "pinocchio"

    def __init__(self, model: pin.Model | None = None, *, params: PelicanParams | None = None):
        import pinocchio as pin

        self.model: pin.Model = context(params, model).model
        self._params = params_or_book(params) if model is None or params is not None else None
        # a model given: as it is now, to tell when it is changed in place (the numbers follow
        # it, context(), and so must params); the default models are shared, never changed
        self._seen = None if model is None else pin.Model(model)

    @property
    def params(self) -> PelicanParams:
        """The arm's parameters: as given, or measured on the model (read on first use, and
        again after the model was changed in place)."""
        if self._seen is not None and self.model != self._seen:
            import pinocchio as pin

            self._params, self._seen = None, pin.Model(self.model)
        if self._params is None:
            self._params = context(None, self.model).params()
        return self._params

    def __repr__(self) -> str:
        try:
            params = repr(self.params)
        except PelicanError as exc:  # a repr never raises: say why there are no parameters
            params = f"<not measurable: {exc}>"
        return f"PinocchioFace(model with nq={self.model.nq}, params={params})"

    def fk(self, q: ArrayLike) -> Array:
        return kinematics.fk(q, model=self.model)

    def jacobian(self, q: ArrayLike) -> Array:
        return kinematics.jacobian(q, model=self.model)

    def jacobian_dot(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return kinematics.jacobian_dot(q, dq, model=self.model)

    def det_jacobian(self, q: ArrayLike) -> Array:
        return kinematics.det_jacobian(q, model=self.model)

    def is_singular(self, q: ArrayLike, *, tol: float = 1e-9) -> np.ndarray:
        return kinematics.is_singular(q, tol=tol, model=self.model)

    def ik(
        self, p: ArrayLike, *, on_unreachable: Literal["raise", "nan"] = "raise", tol: float = 1e-9
    ) -> IKSolutions:
        return kinematics.ik(p, model=self.model, on_unreachable=on_unreachable, tol=tol)

    def inertia(self, q: ArrayLike) -> Array:
        return dynamics.inertia(q, model=self.model)

    def inertia_dot(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return dynamics.inertia_dot(q, dq, model=self.model)

    def coriolis(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return dynamics.coriolis(q, dq, model=self.model)

    def coriolis_exercise(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return dynamics.coriolis_exercise(q, dq, model=self.model)

    def gravity(self, q: ArrayLike) -> Array:
        return dynamics.gravity(q, model=self.model)

    def nonlinear_effects(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return dynamics.nonlinear_effects(q, dq, model=self.model)

    def torque(self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike) -> Array:
        return dynamics.torque(q, dq, ddq, model=self.model)

    def forward_dynamics(self, q: ArrayLike, dq: ArrayLike, tau: ArrayLike) -> Array:
        return dynamics.forward_dynamics(q, dq, tau, model=self.model)

    def state_derivative(self, x: ArrayLike, tau: ArrayLike) -> Array:
        return dynamics.state_derivative(x, tau, model=self.model)

    def kinetic_energy(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return dynamics.kinetic_energy(q, dq, model=self.model)

    def potential_energy(self, q: ArrayLike) -> Array:
        return dynamics.potential_energy(q, model=self.model)

    def total_energy(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return dynamics.total_energy(q, dq, model=self.model)

    def lagrangian(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return dynamics.lagrangian(q, dq, model=self.model)

    def torque_dq(self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike) -> Array:
        return derivatives.torque_dq(q, dq, ddq, model=self.model)

    def torque_dv(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return derivatives.torque_dv(q, dq, model=self.model)

    def gravity_dq(self, q: ArrayLike) -> Array:
        return derivatives.gravity_dq(q, model=self.model)

    def coriolis_torque_dq(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return derivatives.coriolis_torque_dq(q, dq, model=self.model)

    def coriolis_torque_dv(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return derivatives.coriolis_torque_dv(q, dq, model=self.model)

    def inertia_inverse(self, q: ArrayLike) -> Array:
        return derivatives.inertia_inverse(q, model=self.model)

    def forward_dynamics_dq(self, q: ArrayLike, dq: ArrayLike, tau: ArrayLike) -> Array:
        return derivatives.forward_dynamics_dq(q, dq, tau, model=self.model)

    def forward_dynamics_dv(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return derivatives.forward_dynamics_dv(q, dq, model=self.model)

    def state_derivative_dx(self, x: ArrayLike, tau: ArrayLike) -> Array:
        return derivatives.state_derivative_dx(x, tau, model=self.model)

    def state_derivative_dtau(self, x: ArrayLike, tau: ArrayLike) -> Array:
        return derivatives.state_derivative_dtau(x, tau, model=self.model)

    def regressor(self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike) -> Array:
        return derivatives.regressor(q, dq, ddq, model=self.model)

    def energy_regressor(self, q: ArrayLike, dq: ArrayLike) -> Array:
        return derivatives.energy_regressor(q, dq, model=self.model)

    def base_parameters(self) -> Array:
        return derivatives.base_parameters(model=self.model)


document_methods(PinocchioFace, kinematics, dynamics, derivatives)
