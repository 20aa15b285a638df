"""Skew-symmetry, the chapter's exercise, Table 5.2 and the tight bounds (pelican_pin.properties)."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import book
import pelican_pin
from pelican_pin import PELICAN, AnalyticFace, PelicanError, PelicanParams
from pelican_pin import properties as P

# m2 l1 lc2, the factor of every Coriolis term, from the book's Table 5.1 (hand-computed here).
B = book.M2 * book.L1 * book.LC2
NAMES = ("lambda_max", "lambda_min", "kM", "kC1", "kC2", "kg")


def states(rng, n, dq_max=2 * math.pi):
    return rng.uniform(-math.pi, math.pi, (n, 2)), rng.uniform(-dq_max, dq_max, (n, 2))


@pytest.fixture(scope="module")
def pin_face(model):
    from pelican_pin.pin_face import PinocchioFace

    return PinocchioFace(model)


# --- Table 5.2 ------------------------------------------------------------------------------------


def test_table_5_2_to_the_printed_digits():
    k = P.bounds()
    # The book prints four decimals for the inertia-like constants: they round exactly.
    assert round(k.lambda_max, 4) == book.LAMBDA_MAX_M == 0.7193
    assert round(k.kM, 4) == book.K_M == 0.0974
    assert round(k.kC1, 4) == book.K_C1 == 0.0487
    assert round(k.kC2, 4) == book.K_C2 == 0.0974
    # kg: the formula gives 23.9348, which rounds to 23.93; the book prints 23.94 (it rounded
    # 23.935). Within one unit of the printed last digit, not within half of one.
    assert k.kg == pytest.approx(23.9348023434, rel=1e-10)
    assert round(k.kg, 2) == 23.93
    assert abs(k.kg - book.K_G) < 0.01


def test_table_5_2_written_out_and_from_the_formulas():
    k = P.bounds()
    written = {
        "lambda_max": 0.71931,
        "kM": 0.097446,
        "kC1": 0.048723,
        "kC2": 0.097446,
        "kg": 23.935,
    }
    for name, value in written.items():
        assert getattr(k, name) == pytest.approx(value, rel=2e-5), name  # 5 significant figures
    n = 2
    lam = n * (
        book.M1 * book.LC1**2
        + book.M2 * (book.L1**2 + book.LC2**2 + 2 * book.L1 * book.LC2)
        + book.I1
        + book.I2
    )
    kg = n * (book.M1 * book.LC1 + book.M2 * book.L1 + book.M2 * book.LC2) * book.G
    assert k.lambda_max == pytest.approx(lam, rel=1e-14)
    assert k.kM == pytest.approx(n**2 * 2 * B, rel=1e-14)
    assert k.kC1 == pytest.approx(n**2 * B, rel=1e-14)
    assert k.kC2 == pytest.approx(n**3 * B, rel=1e-14)
    assert k.kg == pytest.approx(kg, rel=1e-14)


def test_bounds_other_parameter_sets_by_hand():
    # Uniform unit rods: l = 1, lc = 0.5, m = 1, I = 1/12, g = 10; m2 l1 lc2 = 0.5.
    rods = PelicanParams(l1=1, l2=1, lc1=0.5, lc2=0.5, m1=1, m2=1, I1=1 / 12, I2=1 / 12, g=10)
    # max M11 = 0.25 + (1 + 0.25 + 1) + 1/6 = 8/3
    k = P.bounds(rods)
    assert k.lambda_max == pytest.approx(16 / 3, rel=1e-14)
    assert (k.kM, k.kC1, k.kC2) == pytest.approx((4.0, 2.0, 4.0), rel=1e-14)
    assert k.kg == pytest.approx(40.0, rel=1e-14)  # 2 (0.5 + 1 + 0.5) 10
    k3 = P.bounds(rods, n=3)
    assert k3.lambda_max == pytest.approx(8.0, rel=1e-14)
    assert (k3.kM, k3.kC1, k3.kC2, k3.kg) == pytest.approx((9.0, 4.5, 13.5, 60.0), rel=1e-14)
    # Another arm: m2 l1 lc2 = 2 · 0.5 · 0.1 = 0.1; max M11 = 0.12 + 2 (0.25 + 0.01 + 0.1) + 0.07.
    other = PelicanParams(l1=0.5, l2=0.4, lc1=0.2, lc2=0.1, m1=3, m2=2, I1=0.05, I2=0.02, g=9.81)
    k = P.bounds(other)
    assert k.lambda_max == pytest.approx(1.82, rel=1e-14)
    assert (k.kM, k.kC1, k.kC2) == pytest.approx((0.8, 0.4, 0.8), rel=1e-14)
    assert k.kg == pytest.approx(2 * (0.6 + 1.0 + 0.2) * 9.81, rel=1e-14)


def test_results_are_frozen():
    k = P.bounds()
    with pytest.raises(AttributeError):
        k.kM = 1.0
    with pytest.raises(AttributeError):
        P.tight_bounds().lambda_min = 1.0
    assert set(P.tight_bounds().as_dict()) == set(NAMES)


# --- tight constants --------------------------------------------------------------------------------


def test_tight_inertia_eigenvalues_against_a_dense_eigvalsh_scan():
    t = P.tight_bounds()
    assert t.lambda_max == pytest.approx(0.3614, abs=5e-5)  # PELICAN.md
    assert t.lambda_min == pytest.approx(0.0109, abs=5e-5)
    q2 = np.linspace(-math.pi, math.pi, 200_001)
    eig = np.linalg.eigvalsh(AnalyticFace().inertia(np.stack([np.zeros_like(q2), q2], -1)))
    # The grid contains q2 = 0, the extremum: both must agree to rounding.
    assert eig[:, 1].max() == pytest.approx(t.lambda_max, rel=1e-13)
    assert eig[:, 0].min() == pytest.approx(t.lambda_min, rel=1e-11)
    assert eig[:, 1].max() <= t.lambda_max * (1 + 1e-13)
    assert eig[:, 0].min() >= t.lambda_min * (1 - 1e-11)


def test_tight_closed_forms_written_out():
    t = P.tight_bounds()
    assert t.kM == pytest.approx((1 + math.sqrt(2)) * B, rel=1e-14)
    # σ* = max over unit z of ‖(-2 z1 z2 - z2², z1²)‖, brute force on a fine circle.
    th = np.linspace(0, math.pi, 2_000_001)
    z1, z2 = np.cos(th), np.sin(th)
    sigma = np.hypot(2 * z1 * z2 + z2**2, z1**2).max()
    assert sigma == pytest.approx(1.6444905289849, rel=1e-12)
    assert t.kC1 == pytest.approx(sigma * B, rel=1e-12)
    assert t.kC2 == t.kC1
    alpha = (book.M1 * book.LC1 + book.M2 * book.L1) * book.G
    beta = book.M2 * book.LC2 * book.G
    assert t.kg == pytest.approx((alpha + 2 * beta + math.hypot(alpha, 2 * beta)) / 2, rel=1e-14)
    assert t.kg == pytest.approx(11.9857, abs=1e-4)


@pytest.mark.parametrize(
    "params",
    [PELICAN, PelicanParams(l1=0.5, l2=0.4, lc1=0.2, lc2=0.1, m1=3, m2=2, I1=0.05, I2=0.02)],
    ids=["table-5.1", "other-arm"],
)
def test_tight_closed_form_equals_the_numerical_search(params):
    exact = P.tight_bounds(params)
    found = P.search_bounds(params)
    for name in NAMES:
        # The search's finite differences are accurate to ~1e-10 relative (stated: 1e-9).
        assert getattr(found, name) == pytest.approx(getattr(exact, name), rel=1e-9), name


def test_tight_search_on_the_pinocchio_face(pin_face):
    exact = P.tight_bounds()
    found = P.search_bounds(pin_face, grid=33)  # a coarse grid: the refinement does the rest
    for name in NAMES:
        assert getattr(found, name) == pytest.approx(getattr(exact, name), rel=1e-8), name


def test_tight_constants_are_attained():
    t = P.tight_bounds()
    delta = 1e-4
    for name, args in P.attaining_pairs(delta=delta).items():
        r = P.inequality_ratios(t, **args)[name]
        # 1 - δ²/6 ≈ 1 - 1.7e-9 for the suprema approached as y → x, 1 for the maxima.
        assert 1 - 2e-9 <= r <= 1 + 1e-12, (name, r)


def test_lowering_any_tight_constant_breaks_its_inequality():
    t = P.tight_bounds()
    for name in ("lambda_max", "kM", "kC1", "kC2", "kg"):
        lower = P.TightBounds(**{**t.as_dict(), name: getattr(t, name) * (1 - 1e-6)})
        res = P.check_bounds(samples=20_000, seed=3, constants=lower)
        assert getattr(res, name) > 1 + 5e-7, name
    higher = P.TightBounds(**{**t.as_dict(), "lambda_min": t.lambda_min * (1 + 1e-6)})
    assert P.check_bounds(samples=20_000, seed=3, constants=higher).lambda_min > 1 + 5e-7


# --- the inequalities on random pairs ---------------------------------------------------------------


@pytest.mark.parametrize("which", ["book", "tight"])
def test_check_bounds_100k_pairs(which):
    res = P.check_bounds(samples=100_000, seed=11, constants=which)
    assert res.samples == 100_000
    ratios = {k: v for k, v in res.ratios().items() if v is not None}
    assert all(r <= 1 + P.RATIO_TOLERANCE for r in ratios.values()), ratios
    if which == "tight":
        assert set(ratios) == set(NAMES)
        assert min(ratios.values()) >= 1 - 1e-6, ratios  # the tight constants are approached
    else:
        assert res.lambda_min is None
        # How conservative the book is (tight / book): λ 0.502, kM 0.302, kC1 0.411, kg 0.501.
        assert max(ratios.values()) < 0.52, ratios
        assert res.kM == pytest.approx(0.3018, abs=1e-3)
    assert res.ok


def test_inequalities_on_independent_uniform_pairs(rng):
    # Pairs drawn here, not by check_bounds: 200k uniform states, Gaussian vectors at random
    # scales, a third of them with y, v close to x, z. Every ratio stays <= 1 for both sets.
    n = 200_000
    x = rng.uniform(-2 * math.pi, 2 * math.pi, (n, 2))
    y = rng.uniform(-2 * math.pi, 2 * math.pi, (n, 2))
    near = slice(0, n // 3)
    y[near] = x[near] + 1e-3 * rng.standard_normal((n // 3, 2))
    z, v, w = (rng.standard_normal((n, 2)) * 10 ** rng.uniform(-2, 2, (n, 1)) for _ in range(3))
    v[near] = z[near] * (1 + 1e-3 * rng.standard_normal((n // 3, 1)))
    for k in (P.bounds(), P.tight_bounds()):
        for name, r in P.inequality_ratios(k, x, y, z, v, w).items():
            assert r.shape == (n,)
            assert r.max() <= 1 + 1e-9, (type(k).__name__, name, r.max())


def test_check_bounds_is_seeded_and_reports_the_worst_pair():
    a = P.check_bounds(samples=5000, seed=5, constants="tight")
    b = P.check_bounds(samples=5000, seed=5, constants="tight")
    c = P.check_bounds(samples=5000, seed=6, constants="tight")
    assert a.ratios() == b.ratios()
    assert a.ratios() != c.ratios()
    for name in NAMES:
        pair = a.worst_pairs[name]
        assert P.inequality_ratios(a.constants, **pair)[name] == pytest.approx(getattr(a, name))


def test_check_bounds_on_the_pinocchio_face(pin_face):
    res = P.check_bounds(samples=3000, seed=2, constants="tight", face=pin_face)
    assert res.ok
    assert res.worst >= 1 - 1e-6


settings_small = settings(max_examples=25, deadline=None)
positive = st.floats(0.05, 5.0)


@st.composite
def arms(draw):
    l1, l2 = draw(positive), draw(positive)
    return PelicanParams(
        l1=l1,
        l2=l2,
        lc1=l1 * draw(st.floats(0.05, 1.0)),
        lc2=l2 * draw(st.floats(0.05, 1.0)),
        m1=draw(positive),
        m2=draw(positive),
        I1=draw(st.floats(1e-3, 1.0)),
        I2=draw(st.floats(1e-3, 1.0)),
        # no gravity, or a physical one (subnormal g only tests float underflow)
        g=draw(st.one_of(st.just(0.0), st.floats(0.1, 20.0))),
    )


@settings_small
@given(arms())
def test_tight_bounds_hold_and_the_book_dominates_for_any_arm(params):
    book_k, tight = P.bounds(params), P.tight_bounds(params)
    for name in ("lambda_max", "kM", "kC1", "kC2", "kg"):
        assert getattr(tight, name) <= getattr(book_k, name) * (1 + 1e-12), name
    assert 0 < tight.lambda_min <= tight.lambda_max
    res = P.check_bounds(samples=4000, seed=1, constants=tight, params=params)
    assert res.ok, res.ratios()
    res = P.check_bounds(samples=4000, seed=1, constants=book_k, params=params)
    assert res.ok, res.ratios()


# --- skew-symmetry ----------------------------------------------------------------------------------


def test_skew_symmetry_analytic(rng):
    q, dq = states(rng, 5000)
    r = P.skew_residual(q, dq)
    assert r.shape == (5000, 2, 2)
    # Entries of Ṁ - 2C are ≲ 0.2 here; exact cancellation leaves float64 rounding only.
    assert np.abs(r).max() <= 1e-15
    assert np.abs(P.christoffel_identity_residual(q, dq, PELICAN)).max() <= 1e-15
    # N itself is not zero: the property is about N + Nᵀ, not a trivially vanishing N.
    n = AnalyticFace().inertia_dot(q, dq) - 2 * AnalyticFace().coriolis(q, dq)
    assert np.abs(n).max() > 1e-2


def test_skew_symmetry_pinocchio_face(rng, pin_face):
    q, dq = states(rng, 1000)
    # Pinocchio's recursive algorithms round at ~1e-14 for entries of ~0.1.
    assert np.abs(P.skew_residual(q, dq, pin_face)).max() <= 1e-11
    assert np.abs(P.christoffel_identity_residual(q, dq, pin_face)).max() <= 1e-11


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
    class ExerciseFace:  # the exercise's C in place of the Christoffel one
        def __init__(self):
            self._a = AnalyticFace()
            self.inertia, self.inertia_dot, self.gravity = (
                self._a.inertia,
                self._a.inertia_dot,
                self._a.gravity,
            )
            self.coriolis = self._a.coriolis_exercise

    q, dq = states(rng, 1000)
    r = P.skew_residual(q, dq, ExerciseFace())
    assert np.abs(r).max() > 1e-2
    assert np.abs(P.christoffel_identity_residual(q, dq, ExerciseFace())).max() > 1e-2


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
        P.exercise_quadratic_form(np.zeros(2), np.ones(2), NoExercise())


# --- bad input --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "call",
    [
        lambda: P.skew_residual(np.zeros(3), np.zeros(2)),
        lambda: P.skew_residual(np.zeros((4, 2)), np.zeros((3, 2))),
        lambda: P.skew_residual([np.nan, 0], [0, 0]),
        lambda: P.skew_residual(np.zeros(2), np.zeros(2), face="analytic"),
        lambda: P.christoffel_identity_residual("q", np.zeros(2)),
        lambda: P.bounds(n=0),
        lambda: P.bounds(n=2.5),
        lambda: P.bounds(params={"l1": 1}),
        lambda: P.tight_bounds("PELICAN"),
        lambda: P.check_bounds(samples=0),
        lambda: P.check_bounds(samples=True),
        lambda: P.check_bounds(seed=-1),
        lambda: P.check_bounds(constants="loose"),
        lambda: P.inequality_ratios(
            P.bounds(), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(3)
        ),
        lambda: P.inequality_ratios({"kM": 1}, *([np.zeros(2)] * 5)),
        lambda: P.attaining_pairs(delta=0),
        lambda: P.search_bounds(grid=4),
        lambda: P.exercise_witness(face=object()),
    ],
)
def test_bad_input_raises_pelican_error(call):
    with pytest.raises(PelicanError):
        call()


# --- pelican-pin verify -----------------------------------------------------------------------------


def test_verify_section(model):
    checks, extra = P.verify_section(model, 1000, 0)
    failed = [c for c in checks if not c.ok]
    assert not failed, failed
    assert set(extra) == {"bounds", "skew", "exercise"}
    bounds = extra["bounds"]
    assert set(bounds) == set(NAMES)
    printed = {
        "lambda_max": book.LAMBDA_MAX_M,
        "kM": book.K_M,
        "kC1": book.K_C1,
        "kC2": book.K_C2,
        "kg": book.K_G,
    }
    for name, value in printed.items():
        entry = bounds[name]
        assert set(entry) >= {"book", "recomputed", "tight", "ratio", "worst_ratio_random"}
        assert entry["book"] == value
        assert entry["ratio"] == pytest.approx(entry["tight"] / entry["recomputed"])
        assert entry["worst_ratio_random"]["book"] <= 1
    assert bounds["lambda_min"]["book"] is None
    assert bounds["lambda_min"]["tight"] == pytest.approx(0.0109, abs=5e-5)
    assert extra["exercise"]["skew_symmetric"] is False
    assert extra["exercise"]["analytic"]["witness"]["symmetric_norm"] == pytest.approx(B)
    assert extra["exercise"]["pinocchio"]["quadratic_form_zero"] is True
    json.dumps(extra, allow_nan=False)  # plain JSON types only
    names = " ".join(c.name for c in checks)
    for needle in (
        "skew-symmetric (analytic)",
        "skew-symmetric (pinocchio)",
        "Ṁ = C + Cᵀ",
        "Table 5.2 kg",
    ):
        assert needle in names


def test_bounds_table(model):
    _, extra = P.verify_section(model, 100, 0, pairs=2000)
    text = P.bounds_table(extra["bounds"])
    lines = text.splitlines()
    assert lines[0].split()[:5] == ["constant", "unit", "book", "recomputed", "tight"]
    kg = next(line for line in lines if line.startswith("kg "))
    assert "23.94" in kg and "23.9348" in kg and "11.9857" in kg
    assert "2000 seeded pairs" in lines[-1]


def test_verify_section_fails_for_a_wrong_model():
    # An arm with twice the m2: the book's printed Table 5.2 no longer matches the recomputed
    # constants, so those checks fail; skew-symmetry holds for any arm, so those still pass.
    heavy = PELICAN.replace(m2=2 * PELICAN.m2)
    checks, _ = P.verify_section(pelican_pin.load_model(params=heavy), 200, 0, params=heavy)
    table = {c.name: c.ok for c in checks if c.name.startswith("Table 5.2")}
    assert table and not all(table.values())
    assert all(c.ok for c in checks if "skew" in c.name)
