"""Identification of the Pelican's base parameters from sampled motion, by least squares.

**The base parameters.** Every coefficient of the model (5.3)-(5.4) is one of
``θ = [a, b, d, θ4, θ5]`` (times ``g`` for gravity), with ``a = m1 lc1² + m2 (l1² + lc2²) + I1
+ I2``, ``b = m2 l1 lc2``, ``d = m2 lc2² + I2``, ``θ4 = m1 lc1 + m2 l1``, ``θ5 = m2 lc2``. So
``τ = Y(q, q̇, q̈) θ`` (:func:`pelican_pin.analytic.regressor`) with a ``Y`` that holds no mass,
length nor inertia, and the five columns of ``Y`` are independent functions: θ is a minimal set
for the book's model read as "the coefficients of (5.3)-(5.4)". Two remarks decide what the five
numbers mean:

- ``b = l1 θ5`` for every arm. Treating ``b`` as a free coefficient is what makes the set
  five (and ``Y`` free of ``l1``); the data then *measure* ``l1 = b/θ5``, a check against the
  kinematics. An arm whose ``l1`` is known has only four independent dynamic parameters
  (``a``, ``d``, ``θ4``, ``θ5``).
- Of Table 5.1's eight numbers, ``l2`` does not enter the dynamics at all, ``l1`` is identified
  as ``b/θ5``, and the six masses, centres of mass and inertias enter only through ``a``,
  ``d``, ``θ4``, ``θ5``: none of them is identifiable alone (:func:`witness` builds other arms
  with the same θ, hence the same torques at every state).

Pinocchio's ``computeJointTorqueRegressor`` parametrises each body by its ten inertial
parameters; for this planar arm its stacked columns have rank 6, not 5: besides the four
directions the book's arms share with θ, it has the two first moments *across* the links
(centres of mass off the link lines, which the book's model has not), and it lacks the fifth
direction of θ, ``b`` apart from ``θ5`` (a change of ``l1``, which a given URDF cannot make).

**Physical consistency.** Positive ``m1, m2, lc1, lc2, I1, I2, l1`` with ``lc1 <= l1`` produce
a given θ if and only if (:func:`consistency`)
``θ5 > 0``, ``b > 0``, ``d > 0``, ``b² < d (a - d)`` and ``b θ5 < d θ4``.
Necessity: ``d (a - d) - b² = (m2 lc2² + I2)(m1 lc1² + I1) + I2 m2 l1² > 0`` (it is
``min_q det M(q)``) and ``d θ4 - b θ5 = m1 lc1 (m2 lc2² + I2) + I2 m2 l1 > 0``. Sufficiency:
with ``l1 = b/θ5`` any ``m2`` in ``(θ5²/d, min(θ4/l1, (a - d)/l1²))``, an interval that is not
empty exactly under the two inequalities, gives ``lc2 = θ5/m2``, ``I2 = d - m2 lc2² > 0``,
``m1 lc1 = θ4 - m2 l1 > 0`` and ``m1 lc1² + I1 = a - d - m2 l1² > 0``; a small ``lc1`` leaves
``I1 > 0``. A known ``l2`` (``lc2 <= l2``) narrows the interval to ``m2 >= θ5/l2``.

**Estimation** (:func:`identify`, :mod:`~pelican_pin.identification.estimate`): least squares
on uniformly sampled ``t, q, τ`` (and optionally ``q̇``), in the direct form ``τ = Y θ`` or the
energy form (no ``q̈``). The result (:class:`Identification`) reports the regressor's condition
number (an ill-conditioned one, e.g. a constant pose, raises :class:`PelicanError` rather than
returning numbers), the estimate, its standard errors from the residual, and the consistency
above.

**Excitation** (:data:`EXCITATION`, :mod:`~pelican_pin.identification.excitation`): a
five-harmonic Fourier series of period 4 s whose coefficients minimise the condition number of
``Y`` (:func:`design_excitation`), within ``|q| <= 2.6`` rad, ``|q̇| <= 0.8 · 2π`` rad/s and
80 % of the 150/15 N m torque limits. :func:`simulate_excitation`
(:mod:`~pelican_pin.identification.records`) runs the arm (RK4, 1 ms) under a PD controller
with a feed-forward from a deliberately wrong model, and records ``τ`` with Gaussian noise and
``q`` quantised, as a :class:`Record`. ``pelican-pin identify`` (:mod:`pelican_pin.cli.identify`)
runs the whole experiment and prints the estimate.
"""

from __future__ import annotations

from .estimate import Identification, identify
from .excitation import EXCITATION, Excitation, ExcitationPeaks, design_excitation
from .records import Record, simulate_excitation
from .theta import THETA_NAMES, Consistency, consistency, witness

__all__ = [
    "EXCITATION",
    "THETA_NAMES",
    "Consistency",
    "Excitation",
    "ExcitationPeaks",
    "Identification",
    "Record",
    "consistency",
    "design_excitation",
    "identify",
    "simulate_excitation",
    "witness",
]
