"""The Chapter 4 inequalities on seeded random pairs (pelican_pin.properties.sampling)."""

import math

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
    "call",
    [
        lambda: P.check_bounds(samples=0),
        lambda: P.check_bounds(samples=True),
        lambda: P.check_bounds(seed=-1),
        lambda: P.check_bounds(constants="loose"),
        lambda: P.check_bounds(params="PELICAN"),
        lambda: P.check_bounds(samples=10, face=object()),
        lambda: P.check_bounds_many("book", samples=10),
        lambda: P.check_bounds_many(None, samples=10),
        lambda: P.inequality_ratios(
            P.bounds(), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(3)
        ),
        lambda: P.inequality_ratios({"kM": 1}, *([np.zeros(2)] * 5)),
    ],
)
def test_bad_input_raises_pelican_error(call):
    with pytest.raises(PelicanError):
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
def test_an_arm_whose_inequalities_float64_cannot_sample_is_refused(changes):
    arm = PELICAN.replace(**changes)
    with pytest.raises(PelicanError, match=r"float64 rounds the kM inequality's ratios by up to "
                       r"[\d.]+, more than 0\.1, so a sampled check cannot tell"):  # fmt: skip
        P.check_bounds(params=arm, samples=100)
    from pelican_pin import verify

    with pytest.raises(PelicanError, match=r"cannot tell whether it holds"):
        verify.run(params=arm, samples=10)


def test_the_book_s_verdict_is_unchanged():
    check = P.check_bounds(constants="tight", samples=20_000)
    assert check.tolerances == dict.fromkeys(check.tolerances, P.RATIO_TOLERANCE) and check.ok
