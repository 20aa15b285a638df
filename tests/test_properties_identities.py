"""Skew-symmetry of Ṁ - 2C and the chapter's exercise (pelican_pin.properties.identities)."""

import math

import numpy as np
import pytest

import book
from pelican_pin import PELICAN, AnalyticFace, PelicanError
from pelican_pin import properties as P

# m2 l1 lc2, the factor of every Coriolis term, from the book's Table 5.1 (hand-computed here).
B = book.M2 * book.L1 * book.LC2


def states(rng, n, dq_max=2 * math.pi):
    return rng.uniform(-math.pi, math.pi, (n, 2)), rng.uniform(-dq_max, dq_max, (n, 2))


@pytest.fixture(scope="module")
def pin_face(model):
    from pelican_pin.pin_face import PinocchioFace

    return PinocchioFace(model)


class ExerciseFace(AnalyticFace):
    """The analytic face with the exercise's C in place of the Christoffel one."""

    def coriolis(self, q, dq, **options):
        return self.coriolis_exercise(q, dq, **options)


# --- skew-symmetry ----------------------------------------------------------------------------------


def test_skew_symmetry_analytic(rng):
    q, dq = states(rng, 5000)
    r = P.skew_residual(q, dq)
    assert r.shape == (5000, 2, 2)
    # Entries of Ṁ - 2C are ≲ 0.2 here; exact cancellation leaves float64 rounding only.
    assert np.abs(r).max() <= 1e-15
    assert np.abs(P.christoffel_identity_residual(q, dq, face=PELICAN)).max() <= 1e-15
    # N itself is not zero: the property is about N + Nᵀ, not a trivially vanishing N.
    n = AnalyticFace().inertia_dot(q, dq) - 2 * AnalyticFace().coriolis(q, dq)
    assert np.abs(n).max() > 1e-2


def test_skew_symmetry_pinocchio_face(rng, pin_face):
    q, dq = states(rng, 1000)
    # Pinocchio's recursive algorithms round at ~1e-14 for entries of ~0.1.
    assert np.abs(P.skew_residual(q, dq, face=pin_face)).max() <= 1e-11
    assert np.abs(P.christoffel_identity_residual(q, dq, face=pin_face)).max() <= 1e-11


def test_skew_symmetry_pinocchio_by_name(rng, model):
    q, dq = states(rng, 200)
    assert np.abs(P.skew_residual(q, dq, face="pinocchio")).max() <= 1e-11


def test_skew_symmetry_raw_pinocchio(rng, model):
    import pinocchio as pin

    # Independent of pin_face: C from computeCoriolisMatrix, Ṁ as a central difference of crba
    # along q̇ (Ṁ = d/dt M(q + t q̇)); step 1e-6: truncation ~1e-13, rounding ~4e-11.
    data = model.createData()
    q, dq = states(rng, 1000)
    h = 1e-6
    worst = worst_id = 0.0
    for qi, dqi in zip(q, dq):
        mdot = (pin.crba(model, data, qi + h * dqi) - pin.crba(model, data, qi - h * dqi)) / (2 * h)
        c = np.array(pin.computeCoriolisMatrix(model, data, qi, dqi))
        n = mdot - 2 * c
        worst = max(worst, np.abs(n + n.T).max())
        worst_id = max(worst_id, np.abs(mdot - c - c.T).max())
    assert worst <= 1e-8
    assert worst_id <= 1e-8


def test_skew_residual_detects_a_wrong_coriolis_matrix(rng):
    q, dq = states(rng, 1000)
    r = P.skew_residual(q, dq, face=ExerciseFace())
    assert np.abs(r).max() > 1e-2
    assert np.abs(P.christoffel_identity_residual(q, dq, face=ExerciseFace())).max() > 1e-2


# --- the exercise -----------------------------------------------------------------------------------


def test_exercise_witness():
    w = P.exercise_witness()
    assert w.q.tolist() == [0.0, math.pi / 2]
    assert w.dq.tolist() == [0.0, 1.0]
    expected = np.array([[B, B / 2], [-B / 2, 0.0]])  # ½Ṁ - C_ex at the witness, by hand
    np.testing.assert_allclose(w.matrix, expected, rtol=1e-14, atol=1e-18)
    np.testing.assert_allclose(w.symmetric_part, np.diag([B, 0.0]), rtol=1e-14, atol=1e-18)
    assert w.symmetric_norm == pytest.approx(B, rel=1e-14)
    assert abs(w.quadratic_form_probe) == pytest.approx(B, rel=1e-14)  # xᵀ(½Ṁ - C)x ≠ 0 ...
    assert w.quadratic_form == 0.0  # ... but q̇ᵀ(½Ṁ - C)q̇ = 0


def test_exercise_witness_on_the_pinocchio_face(pin_face):
    w = P.exercise_witness(face=pin_face)
    assert w.symmetric_norm == pytest.approx(B, rel=1e-10)
    assert abs(w.quadratic_form) <= 1e-14


def test_exercise_witness_for_another_arm():
    heavy = PELICAN.replace(m2=2 * PELICAN.m2)
    assert P.exercise_witness(params=heavy).symmetric_norm == pytest.approx(2 * B, rel=1e-14)
    with pytest.raises(AttributeError):
        P.exercise_witness().symmetric_norm = 0.0


def test_exercise_quadratic_form_vanishes_everywhere(rng):
    q, dq = states(rng, 10_000)
    qf = P.exercise_quadratic_form(q, dq)
    assert qf.shape == (10_000,)
    # Terms are ~B |q̇|³ ≲ 8; rounding leaves ~1e-15.
    assert np.abs(qf).max() <= 1e-12
    assert np.abs(P.exercise_product_residual(q, dq)).max() <= 1e-15
    # ... although ½Ṁ - C_ex is not skew-symmetric at almost all of these states.
    a = AnalyticFace()
    m = 0.5 * a.inertia_dot(q, dq) - a.coriolis_exercise(q, dq)
    sym = np.abs(m + np.swapaxes(m, -1, -2)).max(axis=(-1, -2))
    assert np.mean(sym > 1e-4) > 0.95
    # A generic vector x, not q̇, sees the symmetric part.
    x = rng.standard_normal((10_000, 2))
    assert np.abs(np.einsum("...i,...ij,...j->...", x, m, x)).max() > 1e-2


def test_exercise_quadratic_form_needs_coriolis_exercise(rng):
    class NoExercise:
        inertia = inertia_dot = coriolis = gravity = staticmethod(lambda *a: None)

    with pytest.raises(PelicanError, match="coriolis_exercise"):
        P.exercise_quadratic_form(np.zeros(2), np.ones(2), face=NoExercise())


# --- bad input --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (
            lambda: P.skew_residual(np.zeros(3), np.zeros(2)),
            r"q must have shape \(\.\.\., 2\) \(last axis: joint 1, joint 2\), got shape \(3,\)",
        ),
        (
            lambda: P.skew_residual(np.zeros((4, 2)), np.zeros((3, 2))),
            r"batch shapes do not match: q \(4, 2\), dq \(3, 2\)",
        ),
        (lambda: P.skew_residual([np.nan, 0], [0, 0]), r"q contains NaN or inf"),
        (lambda: P.skew_residual(np.zeros(2), np.zeros(2), face="urdf"), r"a face, got 'urdf'"),
        (lambda: P.skew_residual(np.zeros(2), np.zeros(2), face=object()), r"object lacks params"),
        (lambda: P.christoffel_identity_residual("q", np.zeros(2)), r"q must hold real numbers"),
        (
            lambda: P.exercise_product_residual(np.zeros(2), np.zeros(5)),
            r"dq must have shape \(\.\.\., 2\) \(last axis: joint 1, joint 2\), got shape \(5,\)",
        ),
        (lambda: P.exercise_witness(face=object()), r"object lacks params"),
        (lambda: P.exercise_witness(params="PELICAN"), r"params must be a PelicanParams, got str"),
    ],
)
def test_bad_input_raises_pelican_error(call, match):
    with pytest.raises(PelicanError, match=match):
        call()


def test_face_is_keyword_only():
    with pytest.raises(TypeError):
        P.skew_residual(np.zeros(2), np.zeros(2), PELICAN)
    with pytest.raises(TypeError):
        P.exercise_witness(PELICAN)


@pytest.mark.parametrize(
    "fn",
    [
        P.skew_residual,
        P.christoffel_identity_residual,
        P.exercise_quadratic_form,
        P.exercise_product_residual,
    ],
    ids=lambda f: f.__name__,
)
def test_the_identities_take_params_as_the_other_functions_do(fn):
    """They took face= only: params= (the README's convention) was a TypeError."""
    arm = PELICAN.replace(m2=3.0, lc2=0.1)
    q, dq = np.random.default_rng(3).uniform(-2, 2, (2, 20, 2))
    np.testing.assert_array_equal(fn(q, dq, params=arm), fn(q, dq, face=arm))
    with pytest.raises(PelicanError, match=r"m2 = 3\.0 vs 2\.0458"):
        fn(q, dq, face=arm, params=PELICAN)
    ratios = P.inequality_ratios(P.tight_bounds(params=arm), q, q[::-1], dq, dq, dq, params=arm)
    assert max(float(r.max()) for r in ratios.values()) <= 1.0 + 1e-9
