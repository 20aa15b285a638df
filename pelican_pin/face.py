"""What a *face* is: the model's quantities behind one typed interface, and :func:`as_face`.

A face evaluates every quantity of :data:`pelican_pin.quantities.FACE_QUANTITIES` for one arm:
:class:`pelican_pin.AnalyticFace` with the book's closed form (Sects. 5.1-5.3),
:class:`pelican_pin.PinocchioFace` with Pinocchio on a URDF. Both are :class:`Face`, so code
written against a face (verify, properties, control, sim, identification) runs on either, and
``verify`` compares them quantity by quantity. Every method takes batched arrays ``(..., n)``
and returns batched results, like the module functions of :mod:`pelican_pin.analytic`.
"""

from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING, Any, Literal, NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._names import did_you_mean
from .errors import PelicanError
from .params import PelicanParams

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["Face", "IKSolutions", "as_face"]

#: A float64 array: every quantity's result (a numpy scalar for one state's energy).
Array = NDArray[np.float64]


class IKSolutions(NamedTuple):
    """Both joint solutions of the inverse kinematics (Sect. 5.2), each of shape (..., 2)."""

    q_pos: Array  # q2 = +acos(c) >= 0: elbow bent counter-clockwise, det J >= 0
    q_neg: Array  # q2 = -acos(c) <= 0


@runtime_checkable
class Face(Protocol):
    """The quantities of the Pelican, by their names in the book (Sects. 5.1-5.3)."""

    name: str

    @property
    def params(self) -> PelicanParams:
        """The arm's parameters (Table 5.1's symbols); a Pinocchio face measures its model's."""
        ...

    # kinematics, Sects. 5.1 and 5.2
    def fk(self, q: ArrayLike) -> Array: ...
    def jacobian(self, q: ArrayLike) -> Array: ...
    def jacobian_dot(self, q: ArrayLike, dq: ArrayLike) -> Array: ...
    def det_jacobian(self, q: ArrayLike) -> Array: ...
    def is_singular(self, q: ArrayLike, *, tol: float = 1e-9) -> NDArray[np.bool_]: ...
    def ik(
        self, p: ArrayLike, *, on_unreachable: Literal["raise", "nan"] = "raise", tol: float = 1e-9
    ) -> IKSolutions: ...

    # dynamics (5.3), (5.4)
    def inertia(self, q: ArrayLike) -> Array: ...
    def inertia_dot(self, q: ArrayLike, dq: ArrayLike) -> Array: ...
    def coriolis(self, q: ArrayLike, dq: ArrayLike) -> Array: ...
    def coriolis_exercise(self, q: ArrayLike, dq: ArrayLike) -> Array: ...
    def gravity(self, q: ArrayLike) -> Array: ...
    def nonlinear_effects(self, q: ArrayLike, dq: ArrayLike) -> Array: ...
    def torque(self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike) -> Array: ...
    def forward_dynamics(self, q: ArrayLike, dq: ArrayLike, tau: ArrayLike) -> Array: ...
    def state_derivative(self, x: ArrayLike, tau: ArrayLike) -> Array: ...

    # energies
    def kinetic_energy(self, q: ArrayLike, dq: ArrayLike) -> Array: ...
    def potential_energy(self, q: ArrayLike) -> Array: ...
    def total_energy(self, q: ArrayLike, dq: ArrayLike) -> Array: ...
    def lagrangian(self, q: ArrayLike, dq: ArrayLike) -> Array: ...

    # derivatives, the regressor τ = Y θ and the base parameters θ
    def torque_dq(self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike) -> Array: ...
    def torque_dv(self, q: ArrayLike, dq: ArrayLike) -> Array: ...
    def gravity_dq(self, q: ArrayLike) -> Array: ...
    def coriolis_torque_dq(self, q: ArrayLike, dq: ArrayLike) -> Array: ...
    def coriolis_torque_dv(self, q: ArrayLike, dq: ArrayLike) -> Array: ...
    def inertia_inverse(self, q: ArrayLike) -> Array: ...
    def forward_dynamics_dq(self, q: ArrayLike, dq: ArrayLike, tau: ArrayLike) -> Array: ...
    def forward_dynamics_dv(self, q: ArrayLike, dq: ArrayLike) -> Array: ...
    def state_derivative_dx(self, x: ArrayLike, tau: ArrayLike) -> Array: ...
    def state_derivative_dtau(self, x: ArrayLike, tau: ArrayLike) -> Array: ...
    def regressor(self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike) -> Array: ...
    def energy_regressor(self, q: ArrayLike, dq: ArrayLike) -> Array: ...
    def base_parameters(self) -> Array: ...


#: The names ``as_face`` accepts for the two faces.
FaceName = Literal["analytic", "pinocchio"]
#: What every function taking ``face=`` accepts (see :func:`as_face`).
FaceLike = Face | PelicanParams | FaceName | None


def as_face(
    face: FaceLike = None,
    *,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
) -> Face:
    """The face to use, from what a caller gave.

    - None or ``"analytic"``: the analytic face of ``params`` (None: Table 5.1);
    - a :class:`PelicanParams`: the analytic face of those parameters;
    - ``"pinocchio"``: the Pinocchio face of ``model`` (None: the default model of ``params``);
    - a face object (anything with every method of :class:`Face`): itself.

    A face object or a :class:`PelicanParams` already says which arm: ``params`` and ``model``
    may then only repeat it (the same parameters, the face's own model), so that no caller
    reads one arm's constants for another arm's face. Anything else raises
    :class:`PelicanError` saying what is accepted.
    """
    from .analytic import AnalyticFace
    from .pin_face import PinocchioFace

    if isinstance(face, PelicanParams):
        _check_same_arm(face, params, "face=PelicanParams(...)")
        if model is not None:
            raise PelicanError(_MODEL_WITHOUT_PINOCCHIO)
        return AnalyticFace(face)
    if face is None or isinstance(face, str):
        if face in (None, "analytic"):
            if model is not None:
                raise PelicanError(_MODEL_WITHOUT_PINOCCHIO)
            return AnalyticFace(params)
        if face == "pinocchio":
            return PinocchioFace(model, params=params)
        raise PelicanError(
            "face must be None, 'analytic', 'pinocchio', a PelicanParams, or a face, got "
            f"{face!r}{did_you_mean(face, ('analytic', 'pinocchio'))}"
        )
    if isinstance(face, type):  # a class has the protocol's members too, as functions
        raise PelicanError(
            "face must be None, 'analytic', 'pinocchio', a PelicanParams, or a face object "
            f"(an instance, e.g. PinocchioFace()), got the class {face.__name__}"
        )
    # The package's faces first: the protocol check reads every member, and a Pinocchio face
    # measures its ``params`` only when they are read (a model not of the book's form has none).
    if isinstance(face, (AnalyticFace, PinocchioFace, Face)):  # in this order
        if params is not None:  # (a face's params may be measured, so read only if needed)
            _check_same_arm(face.params, params, f"face={type(face).__name__}(...)")
        if model is not None and getattr(face, "model", None) is not model:
            raise PelicanError(
                f"model= and face={type(face).__name__}(...) describe two arms: give the model "
                "to the face (PinocchioFace(model)) or pass face='pinocchio' with model="
            )
        return face
    missing = _missing_methods(face)
    raise PelicanError(
        "face must be None, 'analytic', 'pinocchio', a PelicanParams, or a face object "
        f"(AnalyticFace, PinocchioFace); {type(face).__name__} lacks {', '.join(missing)}"
    )


#: Relative agreement of two parameter sets taken as the same arm: a URDF written from
#: ``params`` and read by Pinocchio gives them back within a few ulps (Pinocchio merges the
#: massless ``tip`` body into link 2, rounding its centre of mass), far below any real change.
SAME_ARM_RTOL = 1e-12


def differences(a: PelicanParams, b: PelicanParams) -> list[str]:
    """The parameters in which ``a`` and ``b`` differ by more than :data:`SAME_ARM_RTOL`."""
    ad, bd = a.as_dict(), b.as_dict()
    return [
        f"{k} = {ad[k]!r} vs {bd[k]!r}"
        for k in ad
        if abs(ad[k] - bd[k]) > SAME_ARM_RTOL * max(abs(ad[k]), abs(bd[k]))
    ]


def same_arm(a: PelicanParams, b: PelicanParams) -> bool:
    """Whether ``a`` and ``b`` are one arm, every parameter within :data:`SAME_ARM_RTOL`."""
    return not differences(a, b)


_MODEL_WITHOUT_PINOCCHIO = (
    "model= is used by the Pinocchio face only (face='pinocchio'); the analytic face takes params="
)


def _check_same_arm(arm: PelicanParams, params: Any, what: str) -> None:
    if params is None:
        return
    if not isinstance(params, PelicanParams):
        raise PelicanError(f"params must be a PelicanParams, got {type(params).__name__}")
    if not same_arm(arm, params):
        raise PelicanError(
            f"params= and {what} describe two arms (face vs params: "
            f"{', '.join(differences(arm, params))}); give one of them"
        )


def _missing_methods(obj: Any) -> list[str]:
    """The members of :class:`Face` that ``obj`` does not have (for the error message)."""
    members = [n for n in Face.__dict__ if not n.startswith("_")]
    members += list(Face.__annotations__)
    return [n for n in dict.fromkeys(members) if not hasattr(obj, n)]


def document_methods(cls: type, *modules: ModuleType) -> None:
    """Give each quantity method of the face class ``cls`` the docstring of its module function.

    A face's methods bind the functions of the same name in ``modules``, so ``help()`` and a
    notebook's tooltip show the function's docstring (its equation and result shape) on either.
    """
    for name in [n for n, v in vars(Face).items() if callable(v) and not n.startswith("_")]:
        method = getattr(cls, name, None)
        source = next((getattr(m, name) for m in modules if hasattr(m, name)), None)
        if method is None or source is None:
            raise TypeError(f"{cls.__name__}.{name} has no module function to document it")
        method.__doc__ = source.__doc__
