"""Properties of the Pelican model (Sect. 5.3): the facts controller proofs lean on, checked.

* :mod:`~pelican_pin.properties.identities`: ``Ṁ - 2C`` is skew-symmetric and ``Ṁ = C + Cᵀ``
  for the Christoffel ``C``; the chapter's exercise, answered;
* :mod:`~pelican_pin.properties.constants`: Table 5.2 from the book's Table 4.1 formulas, the
  tight constants in closed form, and a numerical search for them;
* :mod:`~pelican_pin.properties.sampling`: every Chapter 4 inequality on seeded random (and
  adversarial) pairs.

Norms: every ``‖·‖`` is the Euclidean norm of a vector; matrix norms are the induced 2-norm
(largest singular value). The inequalities, for all states ``x, y`` and vectors ``z, v, w``::

    λMin{M} ‖z‖² <= zᵀ M(x) z <= λMax{M} ‖z‖²
    ‖M(x) z - M(y) z‖            <= kM ‖x - y‖ ‖z‖
    ‖C(x, z) w‖                  <= kC1 ‖z‖ ‖w‖
    ‖C(x, z) w - C(y, v) w‖      <= kC1 ‖z - v‖ ‖w‖ + kC2 ‖x - y‖ ‖w‖ ‖z‖
    ‖g(x) - g(y)‖                <= kg ‖x - y‖

Where a ``face`` is accepted it is anything :func:`pelican_pin.face.as_face` takes: a face
object (:class:`pelican_pin.AnalyticFace`, ``pelican_pin.pin_face.PinocchioFace``), a
:class:`~pelican_pin.PelicanParams` (its analytic face), ``"analytic"``/``"pinocchio"``, or
``None`` (the analytic face of ``params``; ``params`` None is the book's arm, Table 5.1).
"""

from __future__ import annotations

from .constants import (
    BOOK_TABLE_5_2,
    Bounds,
    TightBounds,
    attaining_pairs,
    bounds,
    search_bounds,
    tight_bounds,
)
from .identities import (
    ExerciseWitness,
    christoffel_identity_residual,
    exercise_product_residual,
    exercise_quadratic_form,
    exercise_witness,
    skew_residual,
)
from .sampling import (
    RATIO_TOLERANCE,
    BoundsCheck,
    check_bounds,
    check_bounds_many,
    inequality_ratios,
)

__all__ = [
    "BOOK_TABLE_5_2",
    "RATIO_TOLERANCE",
    "Bounds",
    "BoundsCheck",
    "ExerciseWitness",
    "TightBounds",
    "attaining_pairs",
    "bounds",
    "check_bounds",
    "check_bounds_many",
    "christoffel_identity_residual",
    "exercise_product_residual",
    "exercise_quadratic_form",
    "exercise_witness",
    "inequality_ratios",
    "search_bounds",
    "skew_residual",
    "tight_bounds",
]
