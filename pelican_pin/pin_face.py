"""Face 2: the Pelican's model quantities computed by Pinocchio on the URDF, in the book frame.

Every function has the name and signature of its twin in :mod:`pelican_pin.analytic` plus the
keyword ``model``: a ``pinocchio.Model`` of the Pelican (e.g. from :func:`pelican_pin.load_model`
on another URDF). With ``model=None`` the model is the cached shipped file
(:func:`pelican_pin.default_model`) when ``params`` equals :data:`PELICAN`, else the cached
in-memory variant ``default_model(params)``. When a model is given, ``params`` is only
validated: every number comes from the model.

Batches follow the analytic face: arguments of shape ``(..., 2)`` broadcast together, results
have the same batch shape, a single state gives ``(2,)`` / ``(2, 2)`` arrays and numpy scalars,
bad input raises :class:`PelicanError` naming the argument. States are evaluated one by one in a
Python loop (this face is the reference, not the fast path). Each model has one cached
``pinocchio.Data``.

How each quantity is obtained (``base_link`` is the book frame, ``tip`` the end effector):

- ``fk``: placement of ``tip`` relative to ``base_link`` (``x``, ``y`` of its translation).
- ``jacobian``: ``computeFrameJacobian(..., LOCAL_WORLD_ALIGNED)`` of ``tip``, linear rows rotated
  into ``base_link``, in-plane rows; ``det_jacobian``/``is_singular`` from that matrix.
- ``jacobian_dot``: ``computeJointJacobiansTimeVariation`` + ``getFrameJacobianTimeVariation``
  (``LOCAL_WORLD_ALIGNED``), rotated likewise (``base_link`` does not move).
- ``inertia``: ``crba``; ``coriolis``: ``computeCoriolisMatrix`` (the Christoffel ``C``);
  ``gravity``: ``computeGeneralizedGravity``; ``nonlinear_effects``: ``nonLinearEffects``;
  ``torque``: ``rnea``; ``forward_dynamics`` and ``state_derivative``: ``aba``.
- ``inertia_dot``: from the RNEA derivatives. ``rnea(q, 0, e_j) = M(q) e_j + g(q)``, so
  ``∂rnea/∂q (q, 0, e_j) - ∂g/∂q (q)`` (``computeRNEADerivatives`` minus
  ``computeGeneralizedGravityDerivatives``) is ``∂(M e_j)/∂q`` exactly, and column ``j`` of
  ``Ṁ = Σ_k ∂M/∂q_k q̇_k`` is that matrix times ``q̇``. No closed form and no ``C + Cᵀ``.
- ``coriolis_exercise``: the exercise's matrix has the first row of ``Ṁ`` and the second row of
  the Christoffel ``C``. Both rows are built from Pinocchio (``Ṁ`` as above, ``C`` from
  ``computeCoriolisMatrix``). Why the product ``C q̇`` is unchanged: the Christoffel row 1 of
  ``C q̇`` is ``(Ṁ q̇)_1 - ½ q̇ᵀ (∂M/∂q_1) q̇`` and ``M`` does not depend on ``q_1`` (turning the
  whole arm about the shoulder changes no relative configuration).
- energies: ``computeKineticEnergy``, ``computePotentialEnergy`` (zero at ``y = 0`` of
  ``base_link``, as in (5.2)), ``computeMechanicalEnergy``.
- ``ik``: pure kinematics; it delegates to :func:`pelican_pin.analytic.ik` with the link
  lengths measured on the model (shoulder to elbow, elbow to ``tip``, at ``q = 0``).

The derivatives and the regressor (:data:`DERIVATIVES`, the names of
:data:`pelican_pin.analytic.DERIVATIVES`):

- ``torque_dq``, ``torque_dv``: ``computeRNEADerivatives`` (its ``dtau_da`` is ``crba``'s ``M``);
  ``gravity_dq``: ``computeGeneralizedGravityDerivatives``; ``coriolis_torque_dq``: the RNEA
  derivative at ``q̈ = 0`` minus the gravity derivative, ``coriolis_torque_dv``: the RNEA
  derivative in ``q̇`` (gravity does not depend on ``q̇``).
- ``inertia_inverse``: ``computeMinverse``; ``forward_dynamics_dq``/``_dv`` and
  ``state_derivative_dx``/``_dtau``: ``computeABADerivatives`` (``ddq_dq``, ``ddq_dv``,
  ``ddq_dtau``).
- ``regressor``: ``computeJointTorqueRegressor`` (2 × 20: ten dynamic parameters per body,
  ``[m, m c, I about the joint origin]``) mapped onto ``θ``. The book's arm has each centre of
  mass on its link line; along the unit vector ``u`` from joint to next joint (``tip`` for
  link 2) and about the joint axis ``z``, the columns of the first moment ``m c·u`` and of the
  axial moment ``zᵀ I z`` are ``Y_pin e``. With ``θ = [a, b, d, θ4, θ5]``:
  ``a = ZZ1 + ZZ2 + m2 l1²``, ``b = l1 MX2``, ``d = ZZ2``, ``θ4 = MX1 + m2 l1``, ``θ5 = MX2``,
  so ``Y_a = Y_ZZ1``, ``Y_d = Y_ZZ2 - Y_ZZ1``, ``Y_θ4 = Y_MX1``, and ``Y_MX2 = l1 Y_b + Y_θ5``
  splits by ``Y_θ5 = g sin(q1+q2) [1, 1]`` being the column at rest (``q̇ = q̈ = 0``), where
  ``Y_b`` vanishes. ``l1`` is measured on the model.
- ``energy_regressor``: ``computeKineticEnergyRegressor`` + ``computePotentialEnergyRegressor``
  mapped the same way (``φ_b`` vanishes at ``q̇ = 0``).
- ``base_parameters``: from ``model.inertias[i].toDynamicParameters()`` by the same map.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from . import analytic
from ._validate import as_vectors, broadcast_vectors, check_params
from .errors import PelicanError
from .model import _check_structure, default_model
from .params import PELICAN, PelicanParams

if TYPE_CHECKING:  # pinocchio is imported when a model is first used
    import pinocchio as pin

__all__ = [
    "DERIVATIVES",
    "FUNCTIONS",
    "PinocchioFace",
    "base_parameters",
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
    "ik",
    "inertia",
    "inertia_dot",
    "inertia_inverse",
    "is_singular",
    "jacobian",
    "jacobian_dot",
    "kinetic_energy",
    "lagrangian",
    "nonlinear_effects",
    "potential_energy",
    "regressor",
    "state_derivative",
    "state_derivative_dtau",
    "state_derivative_dx",
    "torque",
    "torque_dq",
    "torque_dv",
    "total_energy",
]

#: The model quantities this face computes (the names it shares with the analytic face).
FUNCTIONS = analytic.FACE_FUNCTIONS
#: The derivatives, the regressor and the base parameters (``analytic.DERIVATIVES``).
DERIVATIVES = analytic.DERIVATIVES
_BOUND = frozenset(FUNCTIONS + DERIVATIVES)


class _Context:
    """One model with its ``Data``, frame ids, the book frame's rotation and the link lengths."""

    def __init__(self, model: pin.Model) -> None:
        import pinocchio as pin

        self.pin = pin
        self.model = model
        self.data = model.createData()
        self.base = model.getFrameId("base_link")
        self.tip = model.getFrameId("tip")
        if model.frames[self.base].parentJoint != 0:
            raise PelicanError(
                "model is not a Pelican arm: its frame 'base_link' moves with joint "
                f"'{model.names[model.frames[self.base].parentJoint]}'; the book frame must be "
                "fixed to the world"
            )
        # base_link hangs from the universe: its placement in the world is a constant.
        self.world_base = model.frames[self.base].placement
        self.rot_t = np.array(self.world_base.rotation).T  # world -> book frame
        # Link lengths, from the placements themselves when the chain is the usual one (exact:
        # no rotation rounding enters, which matters for IK targets on the workspace boundary).
        tip_frame = model.frames[self.tip]
        if model.parents[2] == 1 and tip_frame.parentJoint == 2:
            self.l1 = float(np.linalg.norm(model.jointPlacements[2].translation))
            self.l2 = float(np.linalg.norm(tip_frame.placement.translation))
        else:
            pin.framesForwardKinematics(model, self.data, np.zeros(model.nq))
            shoulder, elbow = (np.array(self.data.oMi[j].translation) for j in (1, 2))
            tip = np.array(self.data.oMf[self.tip].translation)
            self.l1 = float(np.linalg.norm(elbow - shoulder))
            self.l2 = float(np.linalg.norm(tip - elbow))
        self._kin_params: PelicanParams | None = None
        self._directions: tuple[np.ndarray, np.ndarray] | None = None

    def directions(self) -> tuple[np.ndarray, np.ndarray]:
        """Per body (rows), the directions ``e = ∂π/∂p`` in the ten dynamic parameters ``π``
        of the book's first moment ``p = m c·u`` (``u`` along the link) and axial moment
        ``p = zᵀ I z`` (``z`` the joint axis): ``Y_pin[:, body] @ e`` is ``p``'s column."""
        if self._directions is None:
            pin, model = self.pin, self.model
            q0 = np.zeros(model.nq)
            pin.framesForwardKinematics(model, self.data, q0)
            ends = [self.data.oMi[2].translation, self.data.oMf[self.tip].translation]
            first, axial = np.zeros((2, 10)), np.zeros((2, 10))
            for i, joint in enumerate((1, 2)):
                placement = self.data.oMi[joint]
                u = placement.rotation.T @ (ends[i] - placement.translation)
                first[i, 1:4] = u / np.linalg.norm(u)
                column = model.joints[joint].idx_v
                z = pin.computeJointJacobian(model, self.data, q0, joint)[3:, column]
                z = z / np.linalg.norm(z)
                # [Ixx, Ixy, Iyy, Ixz, Iyz, Izz]: the entries of z zᵀ, so that π · e = zᵀ I z.
                axial[i, 4:] = [
                    z[0] ** 2,
                    z[0] * z[1],
                    z[1] ** 2,
                    z[0] * z[2],
                    z[1] * z[2],
                    z[2] ** 2,
                ]
            self._directions = (first, axial)
        return self._directions

    def kin_params(self) -> PelicanParams:
        """Parameters carrying this model's link lengths, for the closed-form IK (5.2)."""
        if self._kin_params is None:
            try:
                # Only l1 and l2 enter the IK; the centres of mass are set to valid values.
                self._kin_params = PelicanParams(l1=self.l1, l2=self.l2, lc1=self.l1, lc2=self.l2)
            except PelicanError as exc:
                raise PelicanError(f"model has unusable link lengths for the IK: {exc}") from exc
        return self._kin_params


_CACHE: OrderedDict[int, _Context] = OrderedDict()
_CACHE_SIZE = 32


def _context(params: Any, model: Any) -> _Context:
    """The cached context of ``model``, or of the default model for ``params``."""
    check_params(params)
    if model is None:
        model = default_model() if params == PELICAN else default_model(params)
    else:
        import pinocchio as pin

        if not isinstance(model, pin.Model):
            raise PelicanError(
                f"model must be a pinocchio.Model (e.g. pelican_pin.load_model()) or None, "
                f"got {type(model).__name__}"
            )
    ctx = _CACHE.get(id(model))
    if ctx is not None and ctx.model is model:
        _CACHE.move_to_end(id(model))
        return ctx
    _check_structure(model, "model")
    ctx = _Context(model)
    _CACHE[id(model)] = ctx
    if len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return ctx


def _evaluate(
    per_state: Callable[..., Any], arrays: list[np.ndarray], tail: tuple[int, ...]
) -> np.ndarray:
    """Apply ``per_state`` to every state of the broadcast ``arrays``; shape ``batch + tail``."""
    batch = arrays[0].shape[:-1]
    flat = [np.ascontiguousarray(a.reshape(-1, a.shape[-1])) for a in arrays]
    n = flat[0].shape[0]
    out = np.empty((n, *tail))
    for i in range(n):
        out[i] = per_state(*(f[i] for f in flat))
    out = out.reshape(batch + tail)
    return out[()] if out.ndim == 0 else out


def _check_tol(tol: Any) -> None:
    number = isinstance(tol, (int, float, np.integer, np.floating)) and not isinstance(tol, bool)
    if not (number and np.isfinite(tol) and tol >= 0):
        raise PelicanError(f"tol must be a finite number >= 0, got {tol!r}")


# --- kinematics (5.1), (5.2) ---------------------------------------------------------------


def _fk_one(ctx: _Context, q: np.ndarray) -> np.ndarray:
    pin = ctx.pin
    pin.forwardKinematics(ctx.model, ctx.data, q)
    placement = pin.updateFramePlacement(ctx.model, ctx.data, ctx.tip)
    return (ctx.world_base.actInv(placement).translation)[:2]


def _jacobian_one(ctx: _Context, q: np.ndarray) -> np.ndarray:
    pin = ctx.pin
    jac = pin.computeFrameJacobian(ctx.model, ctx.data, q, ctx.tip, pin.LOCAL_WORLD_ALIGNED)
    return (ctx.rot_t @ jac[:3])[:2]


def fk(q: np.ndarray, params: PelicanParams = PELICAN, *, model: pin.Model | None = None):
    """Tip position ``[x, y]`` in the book frame (Sect. 5.1), from Pinocchio; shape (..., 2)."""
    ctx = _context(params, model)
    q = as_vectors("q", q)
    return _evaluate(lambda qi: _fk_one(ctx, qi), [q], (2,))


def jacobian(q: np.ndarray, params: PelicanParams = PELICAN, *, model: pin.Model | None = None):
    """Jacobian ``J(q)`` with ``ẋ = J q̇`` (Sect. 5.1): in-plane rows of the tip's
    ``LOCAL_WORLD_ALIGNED`` frame Jacobian, in the book frame; shape (..., 2, 2)."""
    ctx = _context(params, model)
    q = as_vectors("q", q)
    return _evaluate(lambda qi: _jacobian_one(ctx, qi), [q], (2, 2))


def jacobian_dot(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """``J̇(q, q̇)`` (``ẍ = J̇ q̇ + J q̈``) from Pinocchio's Jacobian time variation; (..., 2, 2)."""
    ctx = _context(params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    pin = ctx.pin

    def one(qi: np.ndarray, dqi: np.ndarray) -> np.ndarray:
        pin.computeJointJacobiansTimeVariation(ctx.model, ctx.data, qi, dqi)
        djac = pin.getFrameJacobianTimeVariation(
            ctx.model, ctx.data, ctx.tip, pin.LOCAL_WORLD_ALIGNED
        )
        return (ctx.rot_t @ djac[:3])[:2]

    return _evaluate(one, [q, dq], (2, 2))


def det_jacobian(q: np.ndarray, params: PelicanParams = PELICAN, *, model: pin.Model | None = None):
    """Determinant of the Pinocchio Jacobian (``l1 l2 sin q2`` in the book, Fig. 5.4); (...)."""
    ctx = _context(params, model)
    q = as_vectors("q", q)

    def one(qi: np.ndarray) -> float:
        j = _jacobian_one(ctx, qi)
        return j[0, 0] * j[1, 1] - j[0, 1] * j[1, 0]

    return _evaluate(one, [q], ())


def is_singular(
    q: np.ndarray,
    tol: float = 1e-9,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """True where ``|det J(q)| <= tol · l1 l2`` (``l1``, ``l2`` measured on the model)."""
    _check_tol(tol)
    ctx = _context(params, model)
    return np.abs(det_jacobian(q, params, model=ctx.model)) <= tol * ctx.l1 * ctx.l2


def ik(
    p: np.ndarray,
    params: PelicanParams = PELICAN,
    on_unreachable: Literal["raise", "nan"] = "raise",
    tol: float = 1e-9,
    *,
    model: pin.Model | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Inverse kinematics (Sect. 5.2), ``(q_pos, q_neg)`` as in :func:`pelican_pin.analytic.ik`.

    Pure kinematics: the closed form of the analytic face evaluated with the link lengths
    measured on the model (so a URDF with another ``l1`` or ``l2`` gives other angles).
    """
    ctx = _context(params, model)
    return analytic.ik(p, ctx.kin_params(), on_unreachable=on_unreachable, tol=tol)


# --- dynamics (5.3), (5.4), compact form -------------------------------------------------------


def _inertia_dot_one(ctx: _Context, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    pin = ctx.pin
    zero = np.zeros(2)
    dg_dq = np.array(pin.computeGeneralizedGravityDerivatives(ctx.model, ctx.data, q))
    out = np.empty((2, 2))
    for j in range(2):
        unit = np.zeros(2)
        unit[j] = 1.0
        # ∂/∂q of rnea(q, 0, e_j) = M(q) e_j + g(q); the copy matters (the result is a view).
        dtau_dq = np.array(pin.computeRNEADerivatives(ctx.model, ctx.data, q, zero, unit)[0])
        out[:, j] = (dtau_dq - dg_dq) @ dq
    return out


def inertia(q: np.ndarray, params: PelicanParams = PELICAN, *, model: pin.Model | None = None):
    """Inertia matrix ``M(q)`` from ``crba`` (compact form of (5.3)–(5.4)); (..., 2, 2)."""
    ctx = _context(params, model)
    q = as_vectors("q", q)
    return _evaluate(lambda qi: ctx.pin.crba(ctx.model, ctx.data, qi), [q], (2, 2))


def inertia_dot(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """``Ṁ(q, q̇) = Σ_k ∂M/∂q_k q̇_k`` from the RNEA derivatives (see the module text)."""
    ctx = _context(params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    return _evaluate(lambda qi, dqi: _inertia_dot_one(ctx, qi, dqi), [q, dq], (2, 2))


def coriolis(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """Christoffel ``C(q, q̇)`` from ``computeCoriolisMatrix``; shape (..., 2, 2)."""
    ctx = _context(params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    pin = ctx.pin
    return _evaluate(
        lambda qi, dqi: pin.computeCoriolisMatrix(ctx.model, ctx.data, qi, dqi), [q, dq], (2, 2)
    )


def coriolis_exercise(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """The chapter exercise's ``C``: row 1 of Pinocchio's ``Ṁ``, row 2 of its Christoffel ``C``.

    Same ``C q̇`` as :func:`coriolis` because ``M`` does not depend on ``q1``; see the module text.
    """
    ctx = _context(params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    pin = ctx.pin

    def one(qi: np.ndarray, dqi: np.ndarray) -> np.ndarray:
        christoffel = np.array(pin.computeCoriolisMatrix(ctx.model, ctx.data, qi, dqi))
        return np.stack([_inertia_dot_one(ctx, qi, dqi)[0], christoffel[1]])

    return _evaluate(one, [q, dq], (2, 2))


def gravity(q: np.ndarray, params: PelicanParams = PELICAN, *, model: pin.Model | None = None):
    """Gravity torques ``g(q)`` from ``computeGeneralizedGravity``; shape (..., 2)."""
    ctx = _context(params, model)
    q = as_vectors("q", q)
    return _evaluate(
        lambda qi: ctx.pin.computeGeneralizedGravity(ctx.model, ctx.data, qi), [q], (2,)
    )


def nonlinear_effects(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """``C(q, q̇) q̇ + g(q)`` from ``nonLinearEffects``; shape (..., 2)."""
    ctx = _context(params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    return _evaluate(
        lambda qi, dqi: ctx.pin.nonLinearEffects(ctx.model, ctx.data, qi, dqi), [q, dq], (2,)
    )


def torque(
    q: np.ndarray,
    dq: np.ndarray,
    ddq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """Inverse dynamics ``τ = M q̈ + C q̇ + g`` (5.3)–(5.4) from ``rnea``; shape (..., 2)."""
    ctx = _context(params, model)
    q, dq, ddq = broadcast_vectors({"q": q, "dq": dq, "ddq": ddq})
    return _evaluate(
        lambda qi, dqi, ai: ctx.pin.rnea(ctx.model, ctx.data, qi, dqi, ai), [q, dq, ddq], (2,)
    )


def forward_dynamics(
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """Forward dynamics ``q̈ = M⁻¹ (τ - C q̇ - g)`` from ``aba``; shape (..., 2)."""
    ctx = _context(params, model)
    q, dq, tau = broadcast_vectors({"q": q, "dq": dq, "tau": tau})
    return _evaluate(
        lambda qi, dqi, ti: ctx.pin.aba(ctx.model, ctx.data, qi, dqi, ti), [q, dq, tau], (2,)
    )


def state_derivative(
    x: np.ndarray,
    tau: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """``d/dt [q; q̇] = [q̇; aba(q, q̇, τ)]`` with ``x = [q, q̇]``; shape (..., 4)."""
    ctx = _context(params, model)
    x, tau = broadcast_vectors({"x": x, "tau": tau}, sizes={"x": 4})
    pin = ctx.pin

    def one(xi: np.ndarray, ti: np.ndarray) -> np.ndarray:
        return np.concatenate([xi[2:], pin.aba(ctx.model, ctx.data, xi[:2], xi[2:], ti)])

    return _evaluate(one, [x, tau], (4,))


# --- energies (5.1), (5.2) ----------------------------------------------------------------------


def kinetic_energy(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """Kinetic energy ``K = ½ q̇ᵀ M q̇`` from ``computeKineticEnergy``, J; shape (...)."""
    ctx = _context(params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    return _evaluate(
        lambda qi, dqi: ctx.pin.computeKineticEnergy(ctx.model, ctx.data, qi, dqi), [q, dq], ()
    )


def potential_energy(
    q: np.ndarray, params: PelicanParams = PELICAN, *, model: pin.Model | None = None
):
    """Potential energy (5.2) from ``computePotentialEnergy`` (zero at ``y = 0``), J; (...)."""
    ctx = _context(params, model)
    q = as_vectors("q", q)
    return _evaluate(lambda qi: ctx.pin.computePotentialEnergy(ctx.model, ctx.data, qi), [q], ())


def total_energy(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """Total energy ``K + U`` from ``computeMechanicalEnergy``, J; shape (...)."""
    ctx = _context(params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    return _evaluate(
        lambda qi, dqi: ctx.pin.computeMechanicalEnergy(ctx.model, ctx.data, qi, dqi), [q, dq], ()
    )


def lagrangian(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """Lagrangian ``L = K - U`` (Sect. 5.3) from Pinocchio's energies, J; shape (...)."""
    ctx = _context(params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    pin = ctx.pin

    def one(qi: np.ndarray, dqi: np.ndarray) -> float:
        kinetic = pin.computeKineticEnergy(ctx.model, ctx.data, qi, dqi)
        return kinetic - pin.computePotentialEnergy(ctx.model, ctx.data, qi)

    return _evaluate(one, [q, dq], ())


# --- derivatives (computeRNEADerivatives, computeABADerivatives, ...) and the regressor ----------


def _rnea_derivatives(ctx: _Context, q: np.ndarray, v: np.ndarray, a: np.ndarray):
    """Copies of ``(∂τ/∂q, ∂τ/∂q̇, ∂τ/∂q̈)`` (Pinocchio returns views into its ``Data``)."""
    out = ctx.pin.computeRNEADerivatives(ctx.model, ctx.data, q, v, a)
    return tuple(np.array(m) for m in out)


def _aba_derivatives(ctx: _Context, q: np.ndarray, v: np.ndarray, tau: np.ndarray):
    """Copies of ``(∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ)``, the last made symmetric from its upper triangle."""
    dq, dv, dtau = (
        np.array(m) for m in ctx.pin.computeABADerivatives(ctx.model, ctx.data, q, v, tau)
    )
    return dq, dv, np.triu(dtau) + np.triu(dtau, 1).T


def torque_dq(
    q: np.ndarray,
    dq: np.ndarray,
    ddq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """``∂τ/∂q`` (5.3)–(5.4) from ``computeRNEADerivatives``; shape (..., 2, 2)."""
    ctx = _context(params, model)
    q, dq, ddq = broadcast_vectors({"q": q, "dq": dq, "ddq": ddq})
    return _evaluate(lambda qi, vi, ai: _rnea_derivatives(ctx, qi, vi, ai)[0], [q, dq, ddq], (2, 2))


def torque_dv(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """``∂τ/∂q̇`` from ``computeRNEADerivatives`` (at ``q̈ = 0``; it does not depend on ``q̈``)."""
    ctx = _context(params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    zero = np.zeros(2)
    return _evaluate(lambda qi, vi: _rnea_derivatives(ctx, qi, vi, zero)[1], [q, dq], (2, 2))


def gravity_dq(q: np.ndarray, params: PelicanParams = PELICAN, *, model: pin.Model | None = None):
    """``∂g/∂q`` (5.4) from ``computeGeneralizedGravityDerivatives``; shape (..., 2, 2)."""
    ctx = _context(params, model)
    q = as_vectors("q", q)
    pin = ctx.pin
    return _evaluate(
        lambda qi: np.array(pin.computeGeneralizedGravityDerivatives(ctx.model, ctx.data, qi)),
        [q],
        (2, 2),
    )


def coriolis_torque_dq(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """``∂(C q̇)/∂q``: ``∂rnea/∂q`` at ``q̈ = 0`` minus ``∂g/∂q``, both from Pinocchio; (..., 2, 2)."""
    ctx = _context(params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    pin, zero = ctx.pin, np.zeros(2)

    def one(qi: np.ndarray, vi: np.ndarray) -> np.ndarray:
        dg = np.array(pin.computeGeneralizedGravityDerivatives(ctx.model, ctx.data, qi))
        return _rnea_derivatives(ctx, qi, vi, zero)[0] - dg

    return _evaluate(one, [q, dq], (2, 2))


def coriolis_torque_dv(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """``∂(C q̇)/∂q̇``: ``∂rnea/∂q̇`` (gravity does not depend on ``q̇``); shape (..., 2, 2)."""
    return torque_dv(q, dq, params, model=model)


def inertia_inverse(
    q: np.ndarray, params: PelicanParams = PELICAN, *, model: pin.Model | None = None
):
    """``M(q)⁻¹`` from ``computeMinverse`` (its upper triangle, mirrored); shape (..., 2, 2)."""
    ctx = _context(params, model)
    q = as_vectors("q", q)

    def one(qi: np.ndarray) -> np.ndarray:
        m = np.array(ctx.pin.computeMinverse(ctx.model, ctx.data, qi))
        return np.triu(m) + np.triu(m, 1).T

    return _evaluate(one, [q], (2, 2))


def forward_dynamics_dq(
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """``∂q̈/∂q`` from ``computeABADerivatives``; shape (..., 2, 2)."""
    ctx = _context(params, model)
    q, dq, tau = broadcast_vectors({"q": q, "dq": dq, "tau": tau})
    return _evaluate(lambda qi, vi, ti: _aba_derivatives(ctx, qi, vi, ti)[0], [q, dq, tau], (2, 2))


def forward_dynamics_dv(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """``∂q̈/∂q̇`` from ``computeABADerivatives`` (at ``τ = 0``; it does not depend on ``τ``)."""
    ctx = _context(params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    zero = np.zeros(2)
    return _evaluate(lambda qi, vi: _aba_derivatives(ctx, qi, vi, zero)[1], [q, dq], (2, 2))


def state_derivative_dx(
    x: np.ndarray,
    tau: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """``∂f/∂x = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]]`` from ``computeABADerivatives``; (..., 4, 4)."""
    ctx = _context(params, model)
    x, tau = broadcast_vectors({"x": x, "tau": tau}, sizes={"x": 4})

    def one(xi: np.ndarray, ti: np.ndarray) -> np.ndarray:
        dq, dv, _ = _aba_derivatives(ctx, xi[:2], xi[2:], ti)
        return np.block([[np.zeros((2, 2)), np.eye(2)], [dq, dv]])

    return _evaluate(one, [x, tau], (4, 4))


def state_derivative_dtau(
    x: np.ndarray,
    tau: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """``∂f/∂τ = [[0], [∂q̈/∂τ]]`` from ``computeABADerivatives``; shape (..., 4, 2)."""
    ctx = _context(params, model)
    x, tau = broadcast_vectors({"x": x, "tau": tau}, sizes={"x": 4})

    def one(xi: np.ndarray, ti: np.ndarray) -> np.ndarray:
        return np.vstack([np.zeros((2, 2)), _aba_derivatives(ctx, xi[:2], xi[2:], ti)[2]])

    return _evaluate(one, [x, tau], (4, 2))


def _to_theta(ctx: _Context, full: Any, at_rest: Any) -> np.ndarray:
    """Columns ``[a, b, d, θ4, θ5]`` from a Pinocchio regressor (``(..., 20)`` rows) at a state
    and at the same ``q`` at rest (see the module text)."""
    first, axial = ctx.directions()
    full, at_rest = np.asarray(full), np.asarray(at_rest)
    zz1, zz2 = full[..., :10] @ axial[0], full[..., 10:] @ axial[1]
    mx1, mx2 = full[..., :10] @ first[0], full[..., 10:] @ first[1]
    theta5 = at_rest[..., 10:] @ first[1]
    return np.stack([zz1, (mx2 - theta5) / ctx.l1, zz2 - zz1, mx1, theta5], -1)


def regressor(
    q: np.ndarray,
    dq: np.ndarray,
    ddq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """``Y`` with ``τ = Y θ`` from ``computeJointTorqueRegressor`` mapped onto ``θ``; (..., 2, 5)."""
    ctx = _context(params, model)
    q, dq, ddq = broadcast_vectors({"q": q, "dq": dq, "ddq": ddq})
    pin, zero = ctx.pin, np.zeros(2)

    def one(qi: np.ndarray, vi: np.ndarray, ai: np.ndarray) -> np.ndarray:
        full = np.array(pin.computeJointTorqueRegressor(ctx.model, ctx.data, qi, vi, ai))
        rest = np.array(pin.computeJointTorqueRegressor(ctx.model, ctx.data, qi, zero, zero))
        return _to_theta(ctx, full, rest)

    return _evaluate(one, [q, dq, ddq], (2, 5))


def energy_regressor(
    q: np.ndarray,
    dq: np.ndarray,
    params: PelicanParams = PELICAN,
    *,
    model: pin.Model | None = None,
):
    """``φ`` with ``E = φᵀ θ`` from Pinocchio's kinetic and potential energy regressors; (..., 5)."""
    ctx = _context(params, model)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    pin, zero = ctx.pin, np.zeros(2)

    def energy(qi: np.ndarray, vi: np.ndarray) -> np.ndarray:
        kinetic = np.array(pin.computeKineticEnergyRegressor(ctx.model, ctx.data, qi, vi))
        return kinetic + np.array(pin.computePotentialEnergyRegressor(ctx.model, ctx.data, qi))

    return _evaluate(lambda qi, vi: _to_theta(ctx, energy(qi, vi), energy(qi, zero)), [q, dq], (5,))


def base_parameters(params: PelicanParams = PELICAN, *, model: pin.Model | None = None):
    """``θ = [a, b, d, m1 lc1 + m2 l1, m2 lc2]`` from the model's inertias; shape (5,).

    From each body's dynamic parameters ``π`` (``toDynamicParameters``): the axial moments
    ``ZZ1``, ``ZZ2`` about the joints, the first moments ``MX1``, ``MX2`` along the links, ``m2``
    and the measured ``l1``. Components of the centres of mass off the link lines, which the
    book's model has not, are not represented (then ``regressor @ θ`` differs from ``torque``).
    """
    ctx = _context(params, model)
    first, axial = ctx.directions()
    pi1, pi2 = (np.array(ctx.model.inertias[j].toDynamicParameters()) for j in (1, 2))
    # zᵀ I z counts each product of inertia twice; the column directions count it once.
    twice = np.array([1.0, 1, 1, 1, 1, 2, 1, 2, 2, 1])
    zz1, zz2 = pi1 @ (axial[0] * twice), pi2 @ (axial[1] * twice)
    mx1, mx2 = pi1 @ first[0], pi2 @ first[1]
    m2, l1 = pi2[0], ctx.l1
    return np.array([zz1 + zz2 + m2 * l1**2, l1 * mx2, zz2, mx1 + m2 * l1, mx2])


class PinocchioFace:
    """The Pinocchio face bound to one model: ``PinocchioFace(model).inertia(q)``.

    Has every function of :data:`FUNCTIONS` and :data:`DERIVATIVES` as a method without
    ``params``/``model``, like :class:`pelican_pin.analytic.AnalyticFace`, so code written
    against a face runs on either.

    Args:
        model: a ``pinocchio.Model`` of the Pelican; None for the default model of ``params``.
        params: selects the default model when ``model`` is None (otherwise only validated).
    """

    def __init__(self, model: pin.Model | None = None, params: PelicanParams = PELICAN) -> None:
        ctx = _context(params, model)
        self.model = ctx.model
        self.params = params
        self.name = "pinocchio"

    def __getattr__(self, name: str):
        if name in _BOUND:
            fn = globals()[name]
            model = self.model
            params = self.params

            def bound(*args, **kwargs):
                return fn(*args, params=params, model=model, **kwargs)

            bound.__name__ = name
            bound.__doc__ = fn.__doc__
            return bound
        raise AttributeError(name)

    def __dir__(self) -> list[str]:
        return sorted(set(super().__dir__()) | _BOUND)

    def __repr__(self) -> str:
        return f"PinocchioFace(model with nq={self.model.nq}, params={self.params!r})"
