"""The book's joint-space controllers as small, composable callables ``τ = u(t, q, q̇)``.

Kelly, Santibáñez and Loría test every controller of their later chapters on the Pelican
(chapter 5). The position error is ``q̃ = qd - q`` and ``q̃̇ = q̇d - q̇`` (the book's sign).

====================  ==========================================================  =======
class                 control law                                                 chapter
====================  ==========================================================  =======
``PD``                ``Kp q̃ + Kv q̃̇``                                             6
``PDGravity``         ``Kp q̃ + Kv q̃̇ + g(q)``                                      7
``PDDesiredGravity``  ``Kp q̃ + Kv q̃̇ + g(qd)``                                     8
``PID``               ``Kp q̃ + Kv q̃̇ + Ki ∫₀ᵗ q̃ ds`` (integral as controller state)  9
``ComputedTorque``    ``M(q)(q̈d + Kv q̃̇ + Kp q̃) + C(q, q̇) q̇ + g(q)``              10
``PDPlus``            ``Kp q̃ + Kv q̃̇ + M(q) q̈d + C(q, q̇) q̇d + g(q)``              11
====================  ==========================================================  =======

Gains are a scalar (``k I``), two numbers (a diagonal matrix) or a 2×2 matrix; every theorem
these controllers come with asks for symmetric positive definite gains, so anything else
raises :class:`PelicanError`. The desired motion ``qd`` is a constant ``(..., 2)`` array (a
regulation set point; its derivatives are zero) or a callable ``t -> (qd, q̇d, q̈d)``;
tracking controllers default to the reference trajectory (5.7).

Controllers are batched: ``t`` is a scalar time, ``q`` and ``dq`` have shape ``(..., 2)``.
Model terms come from a *face* (``face=``, anything :func:`pelican_pin.face.as_face` takes:
None for the analytic face of Table 5.1, ``"analytic"``, ``"pinocchio"``, a ``PelicanParams``
or a face object).

A controller with internal state (the PID integral) declares ``state_dim > 0``; then
``u(t, q, dq, z)`` takes the state and ``u.state_derivative(t, q, dq, z)`` gives ``ż``.
:func:`pelican_pin.sim.simulate` integrates ``z`` with the arm (an augmented state), so RK4
and DOP853 keep their order. Controllers add: ``PD(...) + GravityCompensation()`` is
``PDGravity(...)``.

A regulator's ``tuning()`` (``PD``, ``PDDesiredGravity``, ``PID``) checks the book's
sufficient conditions on its gains with the constants of Table 5.2
(``pelican_pin.properties.bounds``) or the tight ones (``tight=True``): a :class:`TuningCheck`,
or a :class:`PIDTuning` of two. The same checks on gains alone are the functions of
:mod:`~pelican_pin.control.tuning`.

Modules: :mod:`~pelican_pin.control.gains` (gains, desired motions),
:mod:`~pelican_pin.control.base` (the protocol, sums, functions, the fixed laws),
:mod:`~pelican_pin.control.controllers` (the book's six), :mod:`~pelican_pin.control.tuning` (the
conditions), :mod:`~pelican_pin.control.registry` (by name, for the command line).
"""

from __future__ import annotations

from .base import Controller, FunctionController, GravityCompensation, Passive, Sum
from .controllers import PD, PID, ComputedTorque, PDDesiredGravity, PDGravity, PDPlus
from .registry import make_controller
from .tuning import PIDTuning, TuningCheck

__all__ = [
    "PD",
    "PID",
    "ComputedTorque",
    "Controller",
    "FunctionController",
    "GravityCompensation",
    "PDDesiredGravity",
    "PDGravity",
    "PDPlus",
    "PIDTuning",
    "Passive",
    "Sum",
    "TuningCheck",
    "make_controller",
]
