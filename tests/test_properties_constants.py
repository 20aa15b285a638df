"""Table 5.2, the tight bounds and their numerical search (pelican_pin.properties.constants)."""

import json
import math

import numpy as np
import pytest

import book
from pelican_pin import PELICAN, AnalyticFace, PelicanError, PelicanParams
from pelican_pin import properties as P
from pelican_pin.properties import constants as PC

# m2 l1 lc2, the factor of every Coriolis term, from the book's Table 5.1 (hand-computed here).
B = book.M2 * book.L1 * book.LC2
NAMES = ("lambda_max", "lambda_min", "kM", "kC1", "kC2", "kg")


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


def test_book_table_as_printed():
    printed = {
        "lambda_max": (book.LAMBDA_MAX_M, "kg m²", 4),
        "kM": (book.K_M, "kg m²", 4),
        "kC1": (book.K_C1, "kg m²", 4),
        "kC2": (book.K_C2, "kg m²", 4),
        "kg": (book.K_G, "kg m²/s²", 2),
    }
    assert {k: tuple(v) for k, v in P.BOOK_TABLE_5_2.items()} == printed
    assert P.BOOK_TABLE_5_2["kg"].decimals == 2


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
    k = P.bounds(params=rods)
    assert k.lambda_max == pytest.approx(16 / 3, rel=1e-14)
    assert (k.kM, k.kC1, k.kC2) == pytest.approx((4.0, 2.0, 4.0), rel=1e-14)
    assert k.kg == pytest.approx(40.0, rel=1e-14)  # 2 (0.5 + 1 + 0.5) 10
    k3 = P.bounds(params=rods, n=3)
    assert k3.lambda_max == pytest.approx(8.0, rel=1e-14)
    assert (k3.kM, k3.kC1, k3.kC2, k3.kg) == pytest.approx((9.0, 4.5, 13.5, 60.0), rel=1e-14)
    # Another arm: m2 l1 lc2 = 2 · 0.5 · 0.1 = 0.1; max M11 = 0.12 + 2 (0.25 + 0.01 + 0.1) + 0.07.
    other = PelicanParams(l1=0.5, l2=0.4, lc1=0.2, lc2=0.1, m1=3, m2=2, I1=0.05, I2=0.02, g=9.81)
    k = P.bounds(params=other)
    assert k.lambda_max == pytest.approx(1.82, rel=1e-14)
    assert (k.kM, k.kC1, k.kC2) == pytest.approx((0.8, 0.4, 0.8), rel=1e-14)
    assert k.kg == pytest.approx(2 * (0.6 + 1.0 + 0.2) * 9.81, rel=1e-14)


def test_none_means_the_book_arm():
    assert P.bounds(params=None) == P.bounds(params=PELICAN)
    assert P.tight_bounds(params=None) == P.tight_bounds(params=PELICAN)


def test_results_are_frozen():
    k = P.bounds()
    with pytest.raises(AttributeError):
        k.kM = 1.0
    with pytest.raises(AttributeError):
        P.tight_bounds().lambda_min = 1.0
    assert set(P.tight_bounds().as_dict()) == set(NAMES)
    assert PC.NAMES == NAMES


def test_options_are_keyword_only():
    with pytest.raises(TypeError):
        P.bounds(PELICAN)
    with pytest.raises(TypeError):
        P.tight_bounds(PELICAN)
    with pytest.raises(TypeError):
        P.search_bounds(PELICAN)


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
    [
        PELICAN,
        PelicanParams(l1=0.5, l2=0.4, lc1=0.2, lc2=0.1, m1=3, m2=2, I1=0.05, I2=0.02),
        # M large against its change: central differences gave kM 2.3 times too large
        PELICAN.replace(lc1=1e-12, lc2=1e-12),
        PELICAN.replace(m2=1e-9),
        # every term tiny: the squares of the 2x2 norms underflowed to kM = kC = kg = 0
        PELICAN.replace(m1=1e-300, m2=1e-300, I1=1e-300, I2=1e-300),
    ],
    ids=["table-5.1", "other-arm", "lc-1e-12", "m2-1e-9", "masses-1e-300"],
)
def test_tight_closed_form_equals_the_numerical_search(params):
    exact = P.tight_bounds(params=params)
    found = P.search_bounds(params=params)
    for name in NAMES:
        # the face's own derivatives and a refinement to ~1e-12: a few ulps on any arm
        assert getattr(found, name) == pytest.approx(getattr(exact, name), rel=1e-12), name


def test_tight_lambda_min_of_an_ill_conditioned_arm_to_its_last_digits():
    """λMin as the difference mean - radius lost κ = λMax/λMin ≈ 1e6 ulps (4.3e-10 relative,
    and above the true minimum, so not a lower bound); det M / λMax keeps them."""
    from decimal import Decimal, getcontext

    getcontext().prec = 50
    arm = PelicanParams(l1=1.0, l2=1.0, lc1=0.5, lc2=0.5, m1=1e-6, m2=1.0, I1=1e-6, I2=1e-6)
    v = {k: Decimal(x) for k, x in arm.as_dict().items()}  # the floats' exact values
    lows = []
    for c in (1, -1):  # (5.3)'s M at q2 = 0 and π, in exact decimal arithmetic
        m11 = v["m1"] * v["lc1"] ** 2 + v["m2"] * (
            v["l1"] ** 2 + v["lc2"] ** 2 + 2 * v["l1"] * v["lc2"] * c
        ) + v["I1"] + v["I2"]  # fmt: skip
        m12 = v["m2"] * (v["lc2"] ** 2 + v["l1"] * v["lc2"] * c) + v["I2"]
        m22 = v["m2"] * v["lc2"] ** 2 + v["I2"]
        lows.append((m11 + m22) / 2 - (((m11 - m22) / 2) ** 2 + m12**2).sqrt())
    exact = float(min(lows))
    assert P.tight_bounds(params=arm).lambda_min == pytest.approx(exact, rel=4e-16)
    # the search reads the face's M: κ ≈ 1.9e6 ulps (2.2e-16 each) of it, as its docstring says
    kappa = P.tight_bounds(params=arm).lambda_max / exact
    found = P.search_bounds(params=arm, grid=64).lambda_min
    assert found == pytest.approx(exact, rel=kappa * 2.2e-16 * 2)


def test_tight_search_on_the_pinocchio_face(pin_face):
    exact = P.tight_bounds()
    found = P.search_bounds(face=pin_face, grid=33)  # a coarse grid: the refinement does the rest
    for name in NAMES:  # (Pinocchio's derivatives: 3e-14 relative)
        assert getattr(found, name) == pytest.approx(getattr(exact, name), rel=1e-12), name


def test_tight_constants_are_attained():
    t = P.tight_bounds()
    delta = 1e-4
    for name, args in P.attaining_pairs(delta=delta).items():
        r = P.inequality_ratios(t, **args)[name]
        # 1 - δ²/6 ≈ 1 - 1.7e-9 for the suprema approached as y → x, 1 for the maxima.
        assert 1 - 2e-9 <= r <= 1 + 1e-12, (name, r)


@pytest.mark.parametrize("delta", [1e-4, 1e-2, 0.1])
def test_attaining_pairs_meet_their_documented_bound(delta):
    # The documented ratios (attaining_pairs' docstring), up to rounding 1e-15 / δ: 1 for the
    # maxima, sin δ / δ for kM and kC2, >= sin(m δ) / (m δ) for kg, m = |e1 + e2| <= √2 with e
    # the top eigenvector of ∂g/∂q at q = 0, written out from Table 5.1 here.
    t, tol = P.tight_bounds(), 1e-15 / delta
    alpha = (book.M1 * book.LC1 + book.M2 * book.L1) * book.G
    beta = book.M2 * book.LC2 * book.G
    e = np.linalg.eigh(np.array([[alpha + beta, beta], [beta, beta]]))[1][:, 1]
    m = abs(e[0] + e[1])
    assert m == pytest.approx(1.039, abs=5e-4) and abs(e[0]) <= m <= math.sqrt(2)
    sinc = math.sin(delta) / delta
    floor = {"kg": math.sin(m * delta) / (m * delta), "kM": sinc, "kC2": sinc}
    pairs = P.attaining_pairs(delta=delta)
    assert set(pairs) == set(NAMES)
    for name, args in pairs.items():
        r = float(P.inequality_ratios(t, **args)[name])
        low = floor.get(name, 1.0)
        assert low - tol <= r <= 1 + tol, (name, r, low)
        assert r >= math.sin(math.sqrt(2) * delta) / (math.sqrt(2) * delta) - tol, name
        if name in ("kM", "kC2"):  # exactly sin δ / δ: the pair is 2δ apart, not more
            assert r <= sinc + tol, (name, r)
    # The bound once documented, 1 - δ²/6 for all, is false for kg (m > 1).
    if delta >= 1e-2:
        assert P.inequality_ratios(t, **pairs["kg"])["kg"] < 1 - delta**2 / 6


def test_attaining_pairs_take_numpy_scalars():
    ref = P.attaining_pairs(delta=float(np.float32(1e-4)))
    for delta, same in ((np.float32(1e-4), ref), (np.float64(0.1), P.attaining_pairs(delta=0.1))):
        got = P.attaining_pairs(delta=delta)
        for name, args in got.items():
            for key, a in args.items():
                assert a.dtype == np.float64 and np.array_equal(a, same[name][key]), (name, key)
    assert P.attaining_pairs(delta=np.float64(0.1))["kM"]["x"][1] == pytest.approx(
        math.pi / 2 + 0.1
    )


def test_bounds_refuse_fewer_than_two_joints():
    # n = 1 gives constants below the tight ones (kg 11.967 < 11.986): not bounds for the arm.
    for n in (1, np.int64(1), 0):
        with pytest.raises(PelicanError, match=r"must be an integer >= 2.*Pelican has 2 joints"):
            P.bounds(n=n)


def test_bounds_with_more_joints_are_valid_and_looser():
    two = P.bounds()
    for n in (3, np.int64(4)):
        k = P.bounds(n=n)
        assert all(
            getattr(k, f) > getattr(two, f) for f in ("lambda_max", "kM", "kC1", "kC2", "kg")
        )
        res = P.check_bounds(samples=20_000, seed=0, constants=k)
        assert res.ok and res.worst < 0.35, res.ratios()
    assert P.bounds(n=np.int64(3)) == P.bounds(n=3)


def test_lowering_any_tight_constant_breaks_its_inequality():
    t = P.tight_bounds()
    for name in ("lambda_max", "kM", "kC1", "kC2", "kg"):
        lower = P.TightBounds(**{**t.as_dict(), name: getattr(t, name) * (1 - 1e-6)})
        res = P.check_bounds(samples=20_000, seed=3, constants=lower)
        assert getattr(res, name) > 1 + 5e-7, name
    higher = P.TightBounds(**{**t.as_dict(), "lambda_min": t.lambda_min * (1 + 1e-6)})
    assert P.check_bounds(samples=20_000, seed=3, constants=higher).lambda_min > 1 + 5e-7


# --- bad input --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: P.bounds(n=0), r"must be an integer >= 2, got 0:"),
        (lambda: P.bounds(n=1), r"must be an integer >= 2, got 1:"),
        (lambda: P.bounds(n=2.0), r"must be an integer >= 2, got 2\.0:"),
        (lambda: P.bounds(n=2.5), r"must be an integer >= 2, got 2\.5:"),
        (lambda: P.bounds(n=True), r"must be an integer >= 2, got True:"),
        (lambda: P.bounds(params={"l1": 1}), r"params must be a PelicanParams, got dict"),
        (lambda: P.tight_bounds(params="PELICAN"), r"params must be a PelicanParams, got str"),
        (lambda: P.attaining_pairs(delta=0), r"scalar\), got 0$"),
        (lambda: P.attaining_pairs(delta=0.2), r"scalar\), got 0\.2$"),
        (lambda: P.attaining_pairs(delta=np.float64(0.2)), r"scalar\), got np\.float64\(0\.2\)$"),
        (lambda: P.attaining_pairs(delta=np.bool_(True)), r"scalar\), got np\.True_$"),
        (lambda: P.attaining_pairs(delta=True), r"scalar\), got True$"),
        (lambda: P.attaining_pairs(delta="0.01"), r"scalar\), got '0\.01'$"),
        (lambda: P.attaining_pairs(delta=math.nan), r"scalar\), got nan$"),
        (lambda: P.attaining_pairs(delta=None), r"scalar\), got None$"),
        (lambda: P.attaining_pairs(params=1.0), r"params must be a PelicanParams, got float"),
        (
            lambda: P.search_bounds(grid=4),
            r"grid \(points per searched axis\) must be an integer >= 16, got 4",
        ),
        (lambda: P.search_bounds(face="urdf"), r"a face, got 'urdf'"),
    ],
)
def test_bad_input_raises_pelican_error(call, match):
    with pytest.raises(PelicanError, match=match):
        call()


def test_error_messages_name_the_argument():
    with pytest.raises(PelicanError, match=r"n \(number of joints in the Table 4.1 formulas\)"):
        P.bounds(n=0)
    with pytest.raises(PelicanError, match=r"grid \(points per searched axis\) must be"):
        P.search_bounds(grid=4)
    with pytest.raises(PelicanError, match=r"delta must be a number in \(0, 0.1\]"):
        P.attaining_pairs(delta=1.0)


# --- the constants themselves, and the largest counts --------------------------------------------

BOOK_VALUES = dict(lambda_max=0.7193, kM=0.0974, kC1=0.0487, kC2=0.0974, kg=23.94)


@pytest.mark.parametrize("field", NAMES)
@pytest.mark.parametrize(
    "bad",
    [
        math.nan,
        math.inf,
        -math.inf,
        -1e-12,
        -1,
        "0.5",
        None,
        True,
        pytest.param(10**400, id="10**400"),
    ],
)
def test_bound_constants_are_finite_numbers_at_least_zero(field, bad):
    """NaN, negative, string or None constants used to be stored: the ratios then said inf and
    check_bounds(...).ok False, a verdict on the constants rather than on the arm."""
    tight = {"lambda_min": 0.0109, **BOOK_VALUES}
    with pytest.raises(
        PelicanError,
        match=rf"TightBounds\.{field} must be a finite real number >= 0.*got {re_escape(bad)}",
    ):
        P.TightBounds(**{**tight, field: bad})
    if field != "lambda_min":
        with pytest.raises(
            PelicanError, match=rf"^Bounds\.{field} must be a finite real number >= 0"
        ):
            P.Bounds(**{**BOOK_VALUES, field: bad})


def re_escape(value):
    import re

    return re.escape(repr(value))


def test_bound_constants_take_zero_ints_and_numpy_scalars():
    assert P.Bounds(0, 0, 0, 0, 0).as_dict() == dict.fromkeys(BOOK_VALUES, 0)
    k = P.Bounds(np.float64(0.7), np.int64(1), 0.5, 0.25, np.float32(2.0))
    # kept as Python floats: as_dict() gave back an np.int64 and an np.float32 (json.dumps
    # refuses the float32), for fields typed float
    assert k.as_dict() == {"lambda_max": 0.7, "kM": 1.0, "kC1": 0.5, "kC2": 0.25, "kg": 2.0}
    assert all(type(v) is float for v in k.as_dict().values())
    json.dumps(k.as_dict())
    assert P.Bounds(**P.bounds().as_dict()) == P.bounds()
    assert P.TightBounds(**P.tight_bounds().as_dict()) == P.tight_bounds()
    # the package's own constructions: no gravity gives kg = 0, which is valid
    flat = PELICAN.replace(g=0.0)
    assert P.bounds(params=flat).kg == 0.0 and P.tight_bounds(params=flat).kg == 0.0
    assert P.bounds(n=PC.MAX_JOINTS).kC2 == pytest.approx(PC.MAX_JOINTS**3 * B, rel=1e-3)


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning", "ignore:invalid:RuntimeWarning")
def test_constants_that_overflow_are_refused_with_their_origin():
    huge = PELICAN.replace(I1=8e307, I2=8e307)  # valid parameters (M finite), the bounds overflow
    with pytest.raises(
        PelicanError,
        match=r"Bounds\.lambda_max .* got inf: the constant of the Table 4\.1 formulas is not a valid bound",
    ):
        P.bounds(params=huge)
    with pytest.raises(
        PelicanError, match=r"TightBounds\.lambda_max .* got inf: the closed-form tight"
    ):
        P.tight_bounds(params=huge)


def test_counts_have_a_maximum():
    # n = 10**200 used to raise OverflowError, grid = 10**7 MemoryError (728 TiB)
    for n in (PC.MAX_JOINTS + 1, 10**200):
        with pytest.raises(
            PelicanError, match=r"must be an integer <= 1,000, got .*up to n = 1000"
        ):
            P.bounds(n=n)
    for grid in (PC.MAX_GRID + 1, 10**7):
        with pytest.raises(
            PelicanError, match=r"grid \(points per searched axis\) must be an integer <= 4,096"
        ):
            P.search_bounds(grid=grid)
