"""Face 2: the Pelican's model quantities computed by Pinocchio on the URDF, in the book frame.

Every function has the name and state arguments of its twin in :mod:`pelican_pin.analytic`
(one per entry of :data:`pelican_pin.quantities.FACE_QUANTITIES`) and the keyword-only
``params`` and ``model``, but not the analytic face's evaluation options (``out=``,
``workers=``, ``backend=``); code written against :class:`pelican_pin.face.Face` passes none.
``model`` is a ``pinocchio.Model`` of the Pelican (e.g. from :func:`pelican_pin.load_model` on
another URDF). With ``model=None`` the model is the cached shipped file
(:func:`pelican_pin.default_model`) when ``params`` equals :data:`PELICAN`, else the cached
in-memory variant ``default_model(params)`` (``params=None`` is Table 5.1). With a model,
every number comes from the model, and ``params``, if given, must be the model's own (else
:class:`PelicanError`: the two would describe two arms). :class:`PinocchioFace` binds
``model`` and has every function as a method (a :class:`pelican_pin.face.Face`); its
``params`` are the model's, measured on it.

Batches follow the analytic face: arguments of shape ``(..., 2)`` broadcast together, results
have the same batch shape, a single state gives ``(2,)`` / ``(2, 2)`` arrays and numpy scalars,
bad input raises :class:`PelicanError` naming the argument. States are evaluated one by one in a
Python loop (this face is the reference, not the fast path). Each model has one cached
``pinocchio.Data`` per thread (each thread keeps its own contexts).

As on the analytic face, a dask array argument gives a lazy dask array (the optional ``dask``
extra; ``is_singular`` too): bad shapes, ``params`` and ``model`` raise at once, and each block
is this face's in-memory call on the matching blocks, so ``compute()`` gives the in-memory
numbers bit for bit (and raises there on NaN). ``ik`` takes a dask target as
:func:`pelican_pin.analytic.ik` does. A given model travels with the graph (``pinocchio.Model``
pickles: workers in other processes, as with ``distributed``, get a copy) and is read when the
blocks are computed: do not change it in place before then.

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

The derivatives and the regressor (the ``derivatives`` group of the registry):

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
from .pinocchio_face import PinocchioFace

__all__ = [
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
