"""Identities of the Pelican's dynamics (Sect. 5.3): skew-symmetry of ``Ṁ - 2C``, the exercise.

* :func:`skew_residual`, :func:`christoffel_identity_residual`: ``Ṁ - 2C`` is skew-symmetric
  and ``Ṁ = C + Cᵀ`` for the Christoffel ``C`` of (5.3)–(5.4), on any face;
* :func:`exercise_witness`, :func:`exercise_quadratic_form`, :func:`exercise_product_residual`:
  the chapter's exercise, answered (the alternative ``C`` gives the same ``C q̇``, yet ``½Ṁ - C``
  is not skew-symmetric).

Every function returns residuals that vanish (up to rounding) when the identity holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._validate import broadcast_vectors
from ..face import Array, Face, FaceName, as_face
from ..params import PelicanParams

__all__ = [
    "ExerciseWitness",
    "christoffel_identity_residual",
    "exercise_product_residual",
    "exercise_quadratic_form",
    "exercise_witness",
    "skew_residual",
]


def _t(m: Array) -> Array:
    return np.swapaxes(m, -1, -2)


# --- skew-symmetry (Chapter 4 property, checked for the Pelican) ---------------------------------


def skew_residual(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    face: Face | PelicanParams | FaceName | None = None,
    params: PelicanParams | None = None,
) -> Array:
    """``N + Nᵀ`` with ``N = Ṁ(q, q̇) - 2C(q, q̇)``: zero exactly when ``N`` is skew-symmetric.

    For the Christoffel ``C`` (5.3)–(5.4) this vanishes at every state. Shape (..., 2, 2).
    ``face``: None for the analytic face of ``params`` (None: Table 5.1).
    """
    f = as_face(face, params=params)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    n = f.inertia_dot(q, dq) - 2.0 * f.coriolis(q, dq)
    return n + _t(n)


def christoffel_identity_residual(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    face: Face | PelicanParams | FaceName | None = None,
    params: PelicanParams | None = None,
) -> Array:
    """``Ṁ(q, q̇) - (C(q, q̇) + C(q, q̇)ᵀ)``: zero for the Christoffel ``C``; shape (..., 2, 2)."""
    f = as_face(face, params=params)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    c = f.coriolis(q, dq)
    return f.inertia_dot(q, dq) - (c + _t(c))


# --- the chapter's exercise ------------------------------------------------------------------------


@dataclass(frozen=True)
class ExerciseWitness:
    """A state where ``½Ṁ - C_exercise`` is not skew-symmetric.

    ``matrix`` is ``½Ṁ - C_exercise`` there, ``symmetric_part`` its symmetric part (zero for a
    skew-symmetric matrix), ``symmetric_norm`` that part's 2-norm (``m2 l1 lc2`` here),
    ``probe`` a vector with ``probeᵀ matrix probe = symmetric_norm`` (``quadratic_form_probe``),
    and ``quadratic_form`` the value ``q̇ᵀ matrix q̇`` (zero, as at every state).
    """

    q: Array
    dq: Array
    matrix: Array
    symmetric_part: Array
    symmetric_norm: float
    probe: Array
    quadratic_form_probe: float
    quadratic_form: float


def exercise_witness(
    *,
    params: PelicanParams | None = None,
    face: Face | PelicanParams | FaceName | None = None,
) -> ExerciseWitness:
    """Answer to the chapter's exercise: the alternative ``C`` makes ``½Ṁ - C`` non-skew.

    The exercise's ``C`` (``C11 = -2h q̇2``, ``C12 = -h q̇2``, ``C21 = h q̇1``, ``C22 = 0`` with
    ``h = m2 l1 lc2 sin q2``) gives ``C q̇ = [-2h q̇1 q̇2 - h q̇2², h q̇1²]``, the same vector as the
    Christoffel ``C`` of (5.3)–(5.4), so it does characterise the centrifugal and Coriolis forces.
    But ``½Ṁ - C = [[h q̇2, h q̇2/2], [-h q̇1 - h q̇2/2, 0]]`` has the symmetric part
    ``[[h q̇2, -h q̇1/2], [-h q̇1/2, 0]]``, nonzero whenever ``h ≠ 0`` and ``q̇ ≠ 0``: it is
    **not** skew-symmetric. Yet ``q̇ᵀ(½Ṁ - C)q̇ = 0`` at every state, because the quadratic form
    ``½ q̇ᵀṀq̇ - q̇ᵀ(C q̇)`` depends on ``C`` only through the product ``C q̇``, which equals the
    Christoffel one, for which the form vanishes (skew-symmetry; equivalently, the power
    balance ``dK/dt = q̇ᵀ(τ - g)``). Skew-symmetry asks ``xᵀ(½Ṁ - C)x = 0`` for *every* ``x``;
    the exercise's ``C`` only achieves it for ``x = q̇``.

    The witness is ``q = (0, π/2)``, ``q̇ = (0, 1) rad/s``: there ``½Ṁ - C = [[b, b/2], [-b/2, 0]]``
    with ``b = m2 l1 lc2``, symmetric part ``diag(b, 0)``, and ``x = (1, 0)`` gives ``xᵀ(½Ṁ - C)x = b``.
    ``face`` defaults to the analytic face of ``params`` (None: Table 5.1).
    """
    f = as_face(face, params=params)
    q = np.array([0.0, math.pi / 2])
    dq = np.array([0.0, 1.0])
    mat = 0.5 * f.inertia_dot(q, dq) - f.coriolis_exercise(q, dq)
    sym = 0.5 * (mat + mat.T)
    eig, vecs = np.linalg.eigh(sym)
    k = int(np.argmax(np.abs(eig)))
    probe = vecs[:, k]
    return ExerciseWitness(
        q=q,
        dq=dq,
        matrix=mat,
        symmetric_part=sym,
        symmetric_norm=float(np.abs(eig).max()),
        probe=probe,
        quadratic_form_probe=float(probe @ mat @ probe),
        quadratic_form=float(dq @ mat @ dq),
    )


def exercise_quadratic_form(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    face: Face | PelicanParams | FaceName | None = None,
    params: PelicanParams | None = None,
) -> Array:
    """``q̇ᵀ(½Ṁ(q, q̇) - C_exercise(q, q̇))q̇``: zero at every state (see :func:`exercise_witness`).

    Shape (...). ``face``: None for the analytic face of ``params`` (None: Table 5.1).
    """
    f = as_face(face, params=params)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    mat = 0.5 * f.inertia_dot(q, dq) - f.coriolis_exercise(q, dq)
    return np.einsum("...i,...ij,...j->...", dq, mat, dq)


def exercise_product_residual(
    q: ArrayLike,
    dq: ArrayLike,
    *,
    face: Face | PelicanParams | FaceName | None = None,
    params: PelicanParams | None = None,
) -> Array:
    """``C_exercise(q, q̇) q̇ - C(q, q̇) q̇``: zero, both give the centrifugal and Coriolis forces."""
    f = as_face(face, params=params)
    q, dq = broadcast_vectors({"q": q, "dq": dq})
    diff = f.coriolis_exercise(q, dq) - f.coriolis(q, dq)
    return np.einsum("...ij,...j->...i", diff, dq)
