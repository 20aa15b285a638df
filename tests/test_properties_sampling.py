"""The Chapter 4 inequalities on seeded random pairs (pelican_pin.properties.sampling)."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pelican_pin import PELICAN, PelicanError, PelicanParams
from pelican_pin import properties as P

NAMES = ("lambda_max", "lambda_min", "kM", "kC1", "kC2", "kg")


@pytest.fixture(scope="module")
def pin_face(model):
    from pelican_pin.pin_face import PinocchioFace

    return PinocchioFace(model)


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


def test_single_state_ratios_are_numpy_scalars(rng):
    # One set of vectors gives numpy scalars (as the faces return), a batch arrays, same values.
    args = [rng.standard_normal(2) for _ in range(5)]
    for k in (P.bounds(), P.tight_bounds()):
        one = P.inequality_ratios(k, *args)
        batch = P.inequality_ratios(k, *(a[None, :] for a in args))
        assert set(one) == set(batch)
        for name, r in one.items():
            assert isinstance(r, np.float64) and not isinstance(r, np.ndarray), (name, type(r))
            assert isinstance(batch[name], np.ndarray) and batch[name].shape == (1,), name
            assert r == batch[name][0], name


def test_check_bounds_is_seeded_and_reports_the_worst_pair():
    a = P.check_bounds(samples=5000, seed=5, constants="tight")
    b = P.check_bounds(samples=5000, seed=5, constants="tight")
    c = P.check_bounds(samples=5000, seed=6, constants="tight")
    assert a.ratios() == b.ratios()
    assert a.ratios() != c.ratios()
    for name in NAMES:
        pair = a.worst_pairs[name]
        assert P.inequality_ratios(a.constants, **pair)[name] == pytest.approx(getattr(a, name))


def test_check_bounds_many_is_check_bounds_on_the_same_pairs():
    book_k, tight = P.check_bounds_many(["book", "tight"], samples=3000, seed=4)
    assert book_k.ratios() == P.check_bounds(samples=3000, seed=4, constants="book").ratios()
    assert tight.ratios() == P.check_bounds(samples=3000, seed=4, constants="tight").ratios()
    assert book_k.constants == P.bounds() and tight.constants == P.tight_bounds()
    assert P.check_bounds_many([], samples=10) == []


def test_check_bounds_on_the_pinocchio_face(pin_face):
    res = P.check_bounds(samples=3000, seed=2, constants="tight", face=pin_face)
    assert res.ok
    assert res.worst >= 1 - 1e-6


def test_check_bounds_faces_by_name_and_by_params():
    other = PELICAN.replace(m2=2 * PELICAN.m2)
    by_params = P.check_bounds(samples=2000, seed=1, constants="tight", params=other)
    by_face = P.check_bounds(
        samples=2000, seed=1, constants=P.tight_bounds(params=other), params=other, face=other
    )
    assert by_params.ratios() == by_face.ratios()
    named = P.check_bounds(samples=2000, seed=1, constants="tight", face="analytic")
    assert named.ratios() == P.check_bounds(samples=2000, seed=1, constants="tight").ratios()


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
    book_k, tight = P.bounds(params=params), P.tight_bounds(params=params)
    for name in ("lambda_max", "kM", "kC1", "kC2", "kg"):
        assert getattr(tight, name) <= getattr(book_k, name) * (1 + 1e-12), name
    assert 0 < tight.lambda_min <= tight.lambda_max
    res = P.check_bounds(samples=4000, seed=1, constants=tight, params=params)
    assert res.ok, res.ratios()
    res = P.check_bounds(samples=4000, seed=1, constants=book_k, params=params)
    assert res.ok, res.ratios()


# --- bad input --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: P.check_bounds(samples=0), r"samples must be an integer >= 1, got 0"),
        (lambda: P.check_bounds(samples=True), r"samples must be an integer >= 1, got True"),
        (lambda: P.check_bounds(seed=-1), r"seed must be an integer >= 0, got \-1"),
        (lambda: P.check_bounds(constants="loose"), r"constants must be None or 'book'"),
        (lambda: P.check_bounds(params="PELICAN"), r"params must be a PelicanParams, got str"),
        (lambda: P.check_bounds(samples=10, face=object()), r"object lacks params"),
        (
            lambda: P.check_bounds_many("book", samples=10),
            r"constants must be a sequence of constant sets \(e\.g\. \['book', 'tight'\]\), got 'book'",
        ),
        (
            lambda: P.check_bounds_many(None, samples=10),
            r"constant sets \(e\.g\. \['book', 'tight'\]\), got None",
        ),
        (
            lambda: P.inequality_ratios(
                P.bounds(), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(3)
            ),
            r"w must have shape \(\.\.\., 2\)",
        ),
        (
            lambda: P.inequality_ratios({"kM": 1}, *([np.zeros(2)] * 5)),
            r"constants must be None or 'book' \(Table 4\.1 formulas\), 'tight', a Bounds or a "
            r"TightBounds; got \{'kM': 1\}",
        ),
    ],
)
def test_bad_input_raises_pelican_error(call, match):
    with pytest.raises(PelicanError, match=match):
        call()


def test_options_are_keyword_only():
    with pytest.raises(TypeError):
        P.check_bounds(1000)
    with pytest.raises(TypeError):
        P.inequality_ratios(P.bounds(), *([np.zeros(2)] * 5), PELICAN)


def test_samples_have_a_maximum():
    from pelican_pin.properties import sampling

    assert sampling.MAX_SAMPLES == 10_000_000
    for many in (sampling.MAX_SAMPLES + 1, 10**13):  # 10**13 used to raise MemoryError
        with pytest.raises(PelicanError, match=r"samples must be an integer <= 10,000,000, got"):
            P.check_bounds(samples=many)
        with pytest.raises(PelicanError, match=r"samples must be an integer <= 10,000,000"):
            P.check_bounds_many(["book"], samples=many)


@pytest.mark.parametrize("bad", [5, 2.5, P.bounds, object()])
def test_check_bounds_many_wants_a_sequence(bad):
    # 5 used to raise TypeError: 'int' object is not iterable
    with pytest.raises(PelicanError, match=r"constants must be a sequence of constant sets"):
        P.check_bounds_many(bad, samples=10)
    with pytest.raises(PelicanError, match=r"constants must be a sequence of constant sets"):
        P.check_bounds_many(P.bounds(), samples=10)
    assert [r.ok for r in P.check_bounds_many(("book", "tight"), samples=100)] == [True, True]
    assert [r.ok for r in P.check_bounds_many(iter(["book"]), samples=100)] == [True]


# Arms whose M is large against its change: M(x) z - M(y) z rounds in ulps of M. The check's
# verdict used the book's tolerance, 1e-9, and called valid tight constants violated.
@pytest.mark.parametrize(
    "changes", [{"lc2": 1e-6}, {"lc2": 1e-9}, {"m2": 1e-6, "I2": 1e-9}]
)  # fmt: skip
def test_the_verdict_allows_the_rounding_of_the_arm(changes):
    from pelican_pin.properties.sampling import ratio_tolerances

    arm = PELICAN.replace(**changes)
    check = P.check_bounds(params=arm, constants="tight", samples=20_000)
    assert check.kM > 1.0 + P.RATIO_TOLERANCE  # rounding alone (the constant is exact)
    assert check.ok and check.tolerances == ratio_tolerances(arm)
    assert check.kM - 1.0 < check.tolerances["kM"] < 0.1
    # one rule: verify's factors are these tolerances over the book's
    from pelican_pin.verify.tolerances import ratio_factors

    assert ratio_factors(arm) == {k: t / P.RATIO_TOLERANCE for k, t in check.tolerances.items()}
    # and the tight constants are still attained (the pairs are no more than 1e-5 rad apart)
    assert min(v for v in check.ratios().values() if v is not None) > 1.0 - 1e-6


@pytest.mark.parametrize("changes", [{"m2": 1e-9}, {"lc1": 1e-12, "lc2": 1e-12}])
def test_an_arm_whose_inequalities_float64_cannot_sample_is_refused(changes, monkeypatch):
    from pelican_pin.properties import sampling

    arm = PELICAN.replace(**changes)
    # refused before the pairs are drawn (it came after 4.9 s of work at 3e6 samples)
    monkeypatch.setattr(sampling, "_sample_pairs", lambda *a: pytest.fail("sampled first"))
    with pytest.raises(PelicanError, match=r"float64 rounds the kM inequality's ratios by up to "
                       r"[\d.]+, more than 0\.1, so a sampled check cannot tell"):  # fmt: skip
        P.check_bounds(params=arm, samples=100)
    from pelican_pin import verify

    with pytest.raises(PelicanError, match=r"cannot tell whether it holds"):
        verify.run(params=arm, samples=10)


def test_the_book_s_verdict_is_unchanged():
    check = P.check_bounds(constants="tight", samples=20_000)
    assert check.tolerances == dict.fromkeys(check.tolerances, P.RATIO_TOLERANCE) and check.ok


# --- the documented constants, the verdict and the defaults ---------------------------------------


def test_the_documented_constants():
    from pelican_pin.properties import sampling

    assert P.RATIO_TOLERANCE == sampling.RATIO_TOLERANCE == 1e-9
    assert sampling.MAX_RATIO_TOLERANCE == 0.1
    # _BOOK_SPREAD is λMax{M} / kM of Table 5.1 with the tight constants (12.29; Table 5.2's
    # constants give 7.38), as its comment says
    tight, book_k = P.tight_bounds(), P.bounds()
    assert pytest.approx(tight.lambda_max / tight.kM, rel=1e-12) == sampling._BOOK_SPREAD
    assert round(sampling._BOOK_SPREAD, 2) == 12.29
    assert round(book_k.lambda_max / book_k.kM, 2) == 7.38


def test_the_defaults_are_100k_pairs_of_seed_0_and_one_sample_is_enough():
    res = P.check_bounds()
    assert (res.samples, res.seed) == (100_000, 0)
    (many,) = P.check_bounds_many(["book"])
    assert (many.samples, many.seed) == (100_000, 0) and many.ratios() == res.ratios()
    # samples: "an integer from 1": one pair (a perturbed maximiser) is a valid check
    for which in ("book", "tight"):
        one = P.check_bounds(samples=1, seed=0, constants=which)
        assert one.samples == 1 and one.ok
    assert [r.samples for r in P.check_bounds_many(["book", "tight"], samples=1)] == [1, 1]


def test_zero_over_zero_holds_and_a_positive_side_over_zero_is_violated():
    # x = y, z = v, z = 0: both sides of every inequality are 0, which holds (ratio 0)
    x = np.array([0.3, -1.2])
    zero = np.zeros(2)
    for k in (P.bounds(), P.tight_bounds()):
        r = P.inequality_ratios(k, x, x, zero, zero, np.array([0.5, 2.0]))
        assert all(v == 0.0 for v in r.values()), r
        r = P.inequality_ratios(k, x, x, np.array([1.0, -0.5]), np.array([1.0, -0.5]), zero)
        assert (r["kM"], r["kC2"], r["kg"]) == (0.0, 0.0, 0.0), r
    # constants of a weightless arm (kg = 0) on Table 5.1's: gravity differs between any two
    # states of different q, so kg's inequality fails there (ratio inf) even when
    # ‖g(x) - g(y)‖ is small (< 1 N m), and holds at x = y (ratio 0)
    from pelican_pin.face import as_face

    book = as_face(None)
    weightless = P.bounds(params=PELICAN.replace(g=0.0))
    assert weightless.kg == 0.0
    for step in (1e-3, 1e-6):
        y = x + step
        r = P.inequality_ratios(weightless, x, y, zero, zero, zero)
        assert r["kg"] == math.inf, (step, r)
        assert 0.0 < np.linalg.norm(book.gravity(x) - book.gravity(y)) < 1.0
    assert P.inequality_ratios(weightless, x, x, zero, zero, zero)["kg"] == 0.0


@pytest.mark.parametrize("size", [1e160, 1e-170, 1e-300, 1e300])
def test_the_ratios_do_not_depend_on_the_vectors_sizes(size, rng):
    """Each inequality is homogeneous in ``z, v`` (together) and in ``w``: vectors of 1e160
    overflowed ``zᵀMz`` (NaN ratios, numpy warnings), of 1e-170 underflowed (ratios of 0, read
    as "holds"). Scaled, they give the unit vectors' ratios to rounding: the scaling divides by
    a number that is not a power of 2, a few ulps of each term; a small ratio (kM's 1e-4 here)
    is a difference of terms the size of its bound, so the rounding is 1e-15 absolute."""
    x, y = rng.uniform(-np.pi, np.pi, (2, 5, 2))
    z, v, w = rng.normal(size=(3, 5, 2))
    for k in (P.bounds(), "tight"):
        want = P.inequality_ratios(k, x, y, z, v, w)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            got = P.inequality_ratios(k, x, y, size * z, size * v, w)
            other = P.inequality_ratios(k, x, y, z, v, size * w)
        for name in want:
            np.testing.assert_allclose(got[name], want[name], rtol=1e-14, atol=1e-15, err_msg=name)
            np.testing.assert_allclose(other[name], want[name], rtol=1e-14, atol=1e-15)
        assert min(r.min() for r in want.values()) > 1e-5  # (the ratios compared are not 0)


def test_inequality_ratios_take_the_constants_check_bounds_takes(rng):
    x, y = rng.uniform(-np.pi, np.pi, (2, 3, 2))
    z, v, w = rng.normal(size=(3, 3, 2))
    arm = PELICAN.replace(m2=3.0)
    for name, k in (("book", P.bounds(params=arm)), (None, P.bounds(params=arm)),
                    ("tight", P.tight_bounds(params=arm))):  # fmt: skip
        got = P.inequality_ratios(name, x, y, z, v, w, params=arm)  # the face's arm's constants
        want = P.inequality_ratios(k, x, y, z, v, w, params=arm)
        assert got.keys() == want.keys()
        for key in want:
            np.testing.assert_array_equal(got[key], want[key])
    assert "lambda_min" not in P.inequality_ratios("book", x, y, z, v, w)


def test_no_constant_set_draws_no_pairs(monkeypatch):
    from pelican_pin.properties import sampling

    def no_sampling(*args, **kwargs):
        raise AssertionError("pairs drawn for no constant set")

    monkeypatch.setattr(sampling, "_sample_pairs", no_sampling)
    assert P.check_bounds_many([], samples=10) == []
    with pytest.raises(PelicanError, match="samples must be"):  # (still checked first)
        P.check_bounds_many([], samples=0)


def test_the_verdict_is_each_ratio_at_most_1_within_its_tolerance():
    import dataclasses

    res = P.check_bounds(samples=2000, seed=3, constants="tight")
    assert res.ok
    tol = res.tolerances["kM"]
    assert dataclasses.replace(res, kM=1.0 + tol).ok
    for above in (1.0 + 2 * tol, 1.01, 1.5, 1.9):
        assert not dataclasses.replace(res, kM=above).ok, above
    # a constant 10 % too small is caught by the sampled pairs
    small = dataclasses.replace(P.tight_bounds(), kM=0.9 * P.tight_bounds().kM)
    check = P.check_bounds(samples=2000, seed=3, constants=small)
    assert not check.ok and check.kM == pytest.approx(1 / 0.9, rel=1e-6)


# --- the tolerance rule ------------------------------------------------------------------------------


def _documented_tolerances(p):
    """ratio_tolerances' docstring: lambda_min's factor is κ = λMax/λMin over the book's, kM's
    λMax / b (b = m2 l1 lc2) over the book's, the others 1; never below 1."""
    t, t0 = P.tight_bounds(params=p), P.tight_bounds(params=PELICAN)
    kappa = (t.lambda_max / t.lambda_min) / (t0.lambda_max / t0.lambda_min)
    size = (t.lambda_max / (p.m2 * p.l1 * p.lc2)) / (
        t0.lambda_max / (PELICAN.m2 * PELICAN.l1 * PELICAN.lc2)
    )
    tol = dict.fromkeys(NAMES, 1e-9)
    tol["lambda_min"] = 1e-9 * max(1.0, kappa)
    tol["kM"] = 1e-9 * max(1.0, size)
    return tol


@pytest.mark.parametrize(
    "changes",
    [
        {"g": 5.0},  # the same M: every factor is 1
        {"I2": 1e-4},  # cond(M) 16 times the book's, λMax / b a little lower
        {"I1": 2 * PELICAN.I1},  # both grow a little
        {"l1": 0.13, "lc2": 1e-3},  # b 46 times smaller
        {"m2": 0.5, "l1": 0.4},  # b of its own, λMax / b below the book's
    ],
)
def test_ratio_tolerances_follow_the_documented_rule(changes):
    from pelican_pin.properties.sampling import ratio_tolerances

    arm = PELICAN.replace(**changes)
    expected = _documented_tolerances(arm)
    got = ratio_tolerances(arm)
    assert set(got) == set(NAMES)
    assert got == pytest.approx(expected, rel=1e-12)
    for name in ("lambda_max", "kC1", "kC2", "kg"):
        assert got[name] == P.RATIO_TOLERANCE, name
    assert min(got.values()) == P.RATIO_TOLERANCE  # never below the book's
    if changes == {"g": 5.0}:
        assert got == ratio_tolerances(PELICAN) == dict.fromkeys(NAMES, 1e-9)
    if "I2" in changes:
        assert got["lambda_min"] > 10 * P.RATIO_TOLERANCE and got["kM"] == P.RATIO_TOLERANCE
    if "lc2" in changes:
        assert got["kM"] > 10 * P.RATIO_TOLERANCE


# --- the closest separation (_closest) -----------------------------------------------------------


def _spread_over_the_book_s(p):
    from pelican_pin.properties.sampling import _BOOK_SPREAD

    t = P.tight_bounds(params=p)
    return t.lambda_max / t.kM / _BOOK_SPREAD


def _arm_with_spread(excess):
    """Table 5.1's arm with I1 raised until λMax / kM is ``1 + excess`` times the book's."""
    slope = (_spread_over_the_book_s(PELICAN.replace(I1=PELICAN.I1 * (1 + 1e-6))) - 1) / 1e-6
    arm = PELICAN.replace(I1=PELICAN.I1 * (1 + excess / slope))
    assert _spread_over_the_book_s(arm) - 1 == pytest.approx(excess, rel=0.05)
    return arm


def test_the_closest_separation_is_0_up_to_the_book_s_spread_and_1e_5_beyond():
    from pelican_pin.properties.sampling import _closest

    heavier = {n: 3.0 * getattr(PELICAN, n) for n in ("m1", "m2", "I1", "I2")}
    lighter = {n: 0.37 * getattr(PELICAN, n) for n in ("m1", "m2", "I1", "I2")}
    # the book's spread (also on arms whose masses and inertias are scaled: the same up to
    # rounding) or less: no floor
    for arm in (PELICAN, PELICAN.replace(**heavier), PELICAN.replace(**lighter)):
        assert _spread_over_the_book_s(arm) == pytest.approx(1.0, abs=1e-14)
        assert _closest(arm) == 0.0
    below = PELICAN.replace(I2=1e-4)
    assert _spread_over_the_book_s(below) < 0.97 and _closest(below) == 0.0
    # beyond it (by more than rounding): 1e-5 rad, whatever the size of kM (all are < 1 here)
    for arm in (
        _arm_with_spread(1.5e-9),
        PELICAN.replace(I1=2 * PELICAN.I1),  # 1.33 times the book's
        PELICAN.replace(l1=0.13, lc2=1e-3),  # 29 times
        PELICAN.replace(lc2=1e-6),  # 21,000 times
    ):
        assert _spread_over_the_book_s(arm) > 1.0 + 1e-9
        assert P.tight_bounds(params=arm).kM < 1.0
        assert _closest(arm) == 1e-5, arm


def test_an_arm_whose_km_underflows_is_refused_not_divided_by_zero():
    from pelican_pin.properties.sampling import _closest

    arm = PELICAN.replace(m2=1e-200, lc2=1e-150)  # b = m2 l1 lc2 underflows to 0
    assert P.tight_bounds(params=arm).kM == 0.0
    assert _closest(arm) == 0.0
    with pytest.raises(PelicanError, match=r"λMax\{M\} is inf times b = m2 l1 lc2"):
        P.check_bounds(params=arm, samples=10)


# --- the sampled pairs (_sample_pairs) ---------------------------------------------------------------

EULER = 0.5772156649015329
LN10 = math.log(10.0)


def _log10_moments(lo, hi, k):
    """Mean and standard deviation of ``log10(s ‖N‖)`` for ``s`` log-uniform on
    ``[10**lo, 10**hi]`` and ``N`` a standard normal k-vector (k even), independent:
    ``ln ‖N‖² = ln χ²_k`` has mean ``ψ(k/2) + ln 2`` and variance ``ψ'(k/2)``."""
    h = k // 2
    digamma = sum(1.0 / j for j in range(1, h)) - EULER
    trigamma = math.pi**2 / 6 - sum(1.0 / j**2 for j in range(1, h))
    mean = (lo + hi) / 2 + 0.5 * (digamma + math.log(2.0)) / LN10
    var = (hi - lo) ** 2 / 12 + 0.25 * trigamma / LN10**2
    return mean, math.sqrt(var)


@pytest.fixture(scope="module")
def book_pairs():
    from pelican_pin.properties.sampling import _sample_pairs

    return _sample_pairs(100_000, 0, PELICAN)


@pytest.fixture(scope="module")
def witnesses():
    wit = P.attaining_pairs()
    names = list(wit)
    return names, np.array([np.concatenate([wit[n][a] for a in "xyzvw"]) for n in names])


def _nearest_witness(pairs, witnesses):
    """Per sample: the index of the nearest maximiser of attaining_pairs (in the 10 numbers
    x, y, z, v, w) and the distance to it."""
    _, table = witnesses
    flat = np.concatenate(pairs, axis=1)
    d = np.linalg.norm(flat[:, None, :] - table[None], axis=-1)
    return d.argmin(axis=1), d.min(axis=1)


def test_half_the_pairs_are_uniform_states_with_gaussian_vectors(book_pairs):
    x, y, z, v, w = (a[:50_000] for a in book_pairs)
    for q in (x, y):
        assert q.min() >= -math.pi and q.max() <= math.pi
        for c in (0, 1):  # each joint covers [-π, π]: both ends, and flat in between
            assert q[:, c].min() < -math.pi + 1e-3 and q[:, c].max() > math.pi - 1e-3
            hist, _ = np.histogram(q[:, c], bins=8, range=(-math.pi, math.pi))
            assert np.all(np.abs(hist / len(q) - 1 / 8) < 0.01), hist
    assert abs(np.corrcoef(x[:, 1], y[:, 1])[0, 1]) < 0.02  # x and y independent
    for a in (z, v, w):
        assert np.all(np.abs(a.mean(axis=0)) < 0.02) and np.all(np.abs(a.std(axis=0) - 1) < 0.02)
    assert abs(np.corrcoef(z[:, 0], v[:, 0])[0, 1]) < 0.02  # v not tied to z here


def test_the_pairs_are_half_uniform_a_quarter_close_a_quarter_perturbed_maximisers(
    book_pairs, witnesses
):
    _, dist = _nearest_witness(book_pairs, witnesses)
    assert np.all(dist[75_000:] < 0.02)  # the last quarter: maximisers, perturbed
    assert np.all(dist[:75_000] > 0.1)  # the others: none near a maximiser
    x, y, z, v, _ = book_pairs
    sep, vz = np.hypot(*(y - x).T), np.hypot(*(v - z).T)
    assert np.all(sep[50_000:75_000] < 1.0) and np.all(vz[50_000:75_000] < 1.0)  # close
    assert np.mean(sep[:50_000] < 1.0) < 0.1 and np.mean(vz[:50_000] < 1.0) < 0.3  # not close
    # the split of any count: samples // 2 uniform, samples // 4 close, the rest maximisers
    from pelican_pin.properties.sampling import _sample_pairs

    for n in (1, 2, 3, 7, 10, 103):
        pairs = _sample_pairs(n, 5, PELICAN)
        assert all(a.shape == (n, 2) for a in pairs)
        _, dist = _nearest_witness(pairs, witnesses)
        first = n // 2 + n // 4
        assert np.all(dist[first:] < 0.02) and np.all(dist[:first] > 0.1), n


def test_close_pairs_are_separated_log_uniformly_from_1e_4_to_1e_1(book_pairs):
    # y - x and v - z: a scale log-uniform in [1e-4, 1e-1] (one per pair) times a Gaussian
    # 2-vector, the two scales independent
    x, y, z, v, _ = (a[50_000:75_000] for a in book_pairs)
    mean, std = _log10_moments(-4, -1, 2)
    for d in (y - x, v - z):
        s = np.log10(np.hypot(d[:, 0], d[:, 1]))
        assert s.mean() == pytest.approx(mean, abs=0.03)  # 5 standard errors
        assert s.std() == pytest.approx(std, abs=0.02)
        assert s.min() > -6.5 and s.max() < -0.2
        # one scale per pair: the two coordinates' logs are correlated (0.6) through it
        assert np.corrcoef(np.log(np.abs(d[:, 0])), np.log(np.abs(d[:, 1])))[0, 1] > 0.4
    sy, sv = np.log10(np.hypot(*(y - x).T)), np.log10(np.hypot(*(v - z).T))
    assert abs(np.corrcoef(sy, sv)[0, 1]) < 0.03


def test_perturbed_maximisers_take_every_maximiser_with_one_log_uniform_scale(
    book_pairs, witnesses
):
    names, table = witnesses
    pairs = [a[75_000:] for a in book_pairs]
    idx, _ = _nearest_witness(pairs, witnesses)
    # every maximiser of attaining_pairs, equally often (4167 each, a standard error of 60)
    counts = np.bincount(idx, minlength=len(names))
    assert np.all(np.abs(counts / len(idx) - 1 / len(names)) < 0.01), dict(zip(names, counts))
    dev = np.concatenate(pairs, axis=1) - table[idx]  # x, y, z, v, w deviations
    # v moves with z, so z - v is the maximiser's (v = z for kC2)
    np.testing.assert_allclose(dev[:, 6:8], dev[:, 4:6], rtol=0, atol=1e-15)
    # one scale per sample, log-uniform in [1e-7, 1e-3], times Gaussian deviations of x, y, z, w
    noise = np.concatenate([dev[:, 0:6], dev[:, 8:10]], axis=1)
    s = np.log10(np.linalg.norm(noise, axis=1))
    mean, std = _log10_moments(-7, -3, 8)
    assert s.mean() == pytest.approx(mean, abs=0.04)  # 5.5 standard errors
    assert s.std() == pytest.approx(std, abs=0.02)
    assert np.abs(noise).max() < 1e-2 and s.min() > -8.5
    # the same scale in all eight numbers of a sample: their logs are correlated (0.85)
    logs = np.log10(np.abs(noise))
    assert np.corrcoef(logs[:, 0], logs[:, 1])[0, 1] > 0.75
    assert np.corrcoef(logs[:, 0], logs[:, 7])[0, 1] > 0.75


def test_seed_0_draws_these_pairs():
    # A regression pin: the pairs of a seed are part of every seeded result (worst_pairs, the
    # figures of check_bounds(seed=0)); a change of the sampler changes them on purpose only.
    # The perturbed maximiser is pinned by its deviation (the witness's eigenvector signs are
    # LAPACK's choice).
    from pelican_pin.properties.sampling import _sample_pairs

    x, y, z, v, w = _sample_pairs(4, 0, PELICAN)
    pinned = {
        "x": [[0.860555661425, -1.44647273760], [-2.88414841001, -3.03774645687],
              [1.96833496412, 2.59341977861]],
        "y": [[0.274103905401, 2.73364066070], [1.98456641048, -3.12438614956],
              [1.97618178071, 2.60039558398]],
        "z": [[-0.544258982857, -0.316300156369], [0.411630536374, 1.04251336944],
              [-0.128534662944, 1.36646347055]],
        "v": [[0.903470181652, 0.0940122977609], [-0.743499249354, -0.921725376258],
              [-0.128261710810, 1.36613946194]],
        "w": [[-0.159225009914, 0.540845584686], [0.214659122506, 0.355372709040],
              [-0.653828609418, -0.129613633693]],
    }  # fmt: skip
    for key, arr in zip("xyzvw", (x, y, z, v, w)):
        np.testing.assert_allclose(arr[:3], pinned[key], rtol=1e-10, err_msg=key)
    wit = P.attaining_pairs()["lambda_min"]
    deviation = {
        "x": [5.6029320760639e-05, 4.0898614863788e-05],
        "y": [1.1114228525044e-05, -3.7577687555651e-05],
        "z": [-1.3851977305161e-07, 2.0415815281953e-05],
        "w": [-4.0066951919861e-05, 1.2287961906059e-05],
    }
    deviation["v"] = deviation["z"]
    for key, arr in zip("xyzvw", (x, y, z, v, w)):
        np.testing.assert_allclose(arr[3] - wit[key], deviation[key], rtol=1e-8, err_msg=key)


# --- no pair closer than the arm's rounding allows ----------------------------------------------


def test_pairs_closer_than_the_floor_are_moved_out_to_it_along_y_minus_x(monkeypatch):
    from pelican_pin.properties import sampling

    arm = PELICAN.replace(lc2=1e-6)
    assert sampling._closest(arm) == 1e-5
    x, y, z, v, w = sampling._sample_pairs(20_000, 1, arm)
    monkeypatch.setattr(sampling, "_closest", lambda params: 0.0)  # the pairs before the floor
    x0, y0, z0, v0, w0 = sampling._sample_pairs(20_000, 1, arm)
    for a, a0 in ((x, x0), (z, z0), (v, v0), (w, w0)):
        np.testing.assert_array_equal(a, a0)
    step0 = y0 - x0
    near = np.hypot(step0[:, 0], step0[:, 1]) < 1e-5
    assert near.sum() > 500  # perturbed maximisers with x = y: many start closer
    np.testing.assert_array_equal(y[~near], y0[~near])  # the others do not move
    step = y[near] - x[near]
    norm = np.hypot(step[:, 0], step[:, 1])
    np.testing.assert_allclose(norm, 1e-5, rtol=1e-9)  # moved out to the floor exactly
    unit0 = step0[near] / np.hypot(step0[near, 0], step0[near, 1])[:, None]
    np.testing.assert_allclose(step / norm[:, None], unit0, atol=1e-6)  # along y - x
    assert np.hypot(*(y - x).T).min() >= 1e-5 * (1 - 1e-9)


class _ZeroNormals:
    """A generator whose normal draws are all 0 (its uniform and integer draws are numpy's):
    close pairs and perturbed maximisers with x = y then have y = x exactly."""

    def __init__(self, seed, _make=np.random.default_rng):
        self._rng = _make(seed)

    def uniform(self, *args):
        return self._rng.uniform(*args)

    def integers(self, *args):
        return self._rng.integers(*args)

    def standard_normal(self, size):
        return np.zeros(size)


def test_a_pair_with_y_equal_to_x_is_moved_out_along_q2(monkeypatch):
    from pelican_pin.properties import sampling

    monkeypatch.setattr(sampling.np.random, "default_rng", _ZeroNormals)
    x, y, *_ = sampling._sample_pairs(40, 2, PELICAN)  # no floor on the book's arm
    same = np.all(x == y, axis=1)
    assert np.all(same[20:30]) and not np.any(same[:20])  # the close pairs are y = x
    arm = PELICAN.replace(lc2=1e-6)
    x, y, *_ = sampling._sample_pairs(40, 2, arm)
    np.testing.assert_array_equal(y[same], x[same] + np.array([0.0, 1e-5]))
    assert same.sum() > 10  # the close pairs and the maximisers of lambda_max, lambda_min, kC1
