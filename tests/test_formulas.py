"""The formula module: the sine and cosine, and one function on floats, arrays and in loops.

The formulas themselves are checked against the book (tests/book.py, written out independently)
through the analytic face in test_analytic.py and test_fast.py, and proven equal to the
Euler-Lagrange derivation in test_symbolic_derivation.py and test_symbolic_proofs.py.
"""

import math

import numpy as np
import pytest

import book
from pelican_pin import PELICAN, formulas
from pelican_pin import analytic as A
from pelican_pin.quantities import QUANTITIES, SIZES

# --- sincos: plain arithmetic that vectorises ------------------------------------------------------


def angles_to_test():
    rng = np.random.default_rng(5)
    return np.concatenate(
        [
            np.arange(-4000, 4001) * (math.pi / 2),  # the multiples of π/2 (their float values)
            np.arange(-636_600, 636_601, 97) * (math.pi / 2),  # ... up to 1e6 rad
            np.arange(-40, 41) * (math.pi / 4),
            [0.0, -0.0, 5e-324, 1e-300, 1e6, -1e6, np.nextafter(1e6, 0), 3 * math.pi / 2],
            rng.uniform(-10, 10, 20000),
            rng.uniform(-1e6, 1e6, 20000),
            rng.normal(0, 1e-8, 2000),
        ]
    )


def ulps(got, want):
    """Error in units of the last place of ``want``."""
    return np.abs(got - want) / np.spacing(np.abs(want))


def test_sincos_is_within_2_ulps_of_the_c_library_up_to_1e6_rad():
    """Cody-Waite reduction in four parts and Taylor series to r¹⁵/r¹⁶: at most 2 ulps
    everywhere, the zeros of sin and cos included (at the float multiples of π/2 the values are
    tiny, k · 6e-17, and the reduction keeps their digits); the absolute error is at most
    2.2e-16.
    The reference is the C library's sin and cos (numpy's own SIMD versions may differ from
    it by ulps on some processors)."""
    x = angles_to_test()
    s, c = formulas.sincos(x)
    want_s = np.array([math.sin(v) for v in x])
    want_c = np.array([math.cos(v) for v in x])
    assert ulps(s, want_s).max() <= 2
    assert ulps(c, want_c).max() <= 2
    assert np.abs(s - want_s).max() <= 2.3e-16
    assert np.abs(c - want_c).max() <= 2.3e-16
    big_s, big_c = np.abs(want_s) > 1e-3, np.abs(want_c) > 1e-3
    assert ulps(s[big_s], want_s[big_s]).max() <= 2
    assert ulps(c[big_c], want_c[big_c]).max() <= 2
    np.testing.assert_allclose(s, np.sin(x), rtol=0, atol=3e-16)
    np.testing.assert_allclose(c, np.cos(x), rtol=0, atol=3e-16)
    assert formulas.sincos(0.0) == (0.0, 1.0)


def test_sincos_is_the_same_on_floats_and_arrays():
    x = angles_to_test()[::97]
    s, c = formulas.sincos(x)
    for xi, si, ci in zip(x, s, c):
        assert formulas.sincos(float(xi)) == (si, ci)


def test_compiled_sincos_gives_the_bits_of_the_python_one():
    """The same function compiled as it is written (no fused multiply-adds) gives the numpy
    path's bits, as the quantities' loops do (tests/test_fast.py)."""
    numba = pytest.importorskip("numba")
    from pelican_pin import _numba

    _numba._register()

    @numba.njit
    def loop(x, s, c):
        for i in range(x.size):
            s[i], c[i] = formulas.sincos(x[i])

    x = angles_to_test()
    s, c = np.empty_like(x), np.empty_like(x)
    loop(x, s, c)
    want_s, want_c = formulas.sincos(x)
    np.testing.assert_array_equal(s, want_s)
    np.testing.assert_array_equal(c, want_c)


def test_angles_of_the_sum_come_from_the_addition_formulas():
    rng = np.random.default_rng(7)
    q1, q2 = rng.uniform(-7, 7, (2, 5000))
    t = formulas.angles(q1, q2)
    np.testing.assert_allclose(t.s12, np.sin(q1 + q2), rtol=0, atol=1e-15)
    np.testing.assert_allclose(t.c12, np.cos(q1 + q2), rtol=0, atol=1e-15)


# --- the formulas are plain arithmetic ----------------------------------------------------------


def test_combinations_from_table_5_1():
    k = formulas.combinations(PELICAN)
    a = book.M1 * book.LC1**2 + book.M2 * (book.L1**2 + book.LC2**2) + book.I1 + book.I2
    assert k.a == pytest.approx(a, rel=1e-15)
    assert k.b == pytest.approx(book.M2 * book.L1 * book.LC2, rel=1e-15)
    assert k.d == pytest.approx(book.M2 * book.LC2**2 + book.I2, rel=1e-15)
    assert k.k1 == pytest.approx((book.M1 * book.LC1 + book.M2 * book.L1) * book.G, rel=1e-15)
    assert k.k2 == pytest.approx(book.M2 * book.LC2 * book.G, rel=1e-15)
    assert (k.l1, k.l2) == (book.L1, book.L2)


@pytest.mark.parametrize("name", list(QUANTITIES))
def test_each_formula_gives_the_same_numbers_on_floats_and_on_arrays(name):
    """One function, two kinds of numbers: a state of floats is an element of the batch."""
    qty = QUANTITIES[name]
    rng = np.random.default_rng(11)
    args = [rng.uniform(-3, 3, (50, SIZES[kind])) for kind in qty.args]
    k = formulas.combinations(PELICAN)

    def vectors(cols):
        vs = [(cols[0][2], cols[0][3])] if len(cols[0]) == 4 else []
        return vs + [(c[0], c[1]) for c in cols[1:]]

    batch = qty.formula(
        k, formulas.angles(args[0][:, 0], args[0][:, 1]), *vectors([a.T for a in args])
    )
    batch = np.broadcast_arrays(*np.atleast_1d(*batch)) if qty.ncomp > 1 else [batch]
    for i in (0, 17, 49):
        one = [a[i].tolist() for a in args]
        got = qty.formula(k, formulas.angles(one[0][0], one[0][1]), *vectors(one))
        got = got if qty.ncomp > 1 else (got,)
        assert all(isinstance(v, float) for v in got)
        assert list(got) == [float(np.broadcast_to(b, (50,))[i]) for b in batch]
        np.testing.assert_array_equal(
            np.reshape(got, qty.shape), getattr(A, name)(*[a[i] for a in args], backend="numpy")
        )


def test_at_rest_and_with_a_still_elbow_torque_is_the_book_s():
    """q̇ = 0 (and q̇2 = 0 alone): exact zeros in the velocity terms must stay zeros."""
    rng = np.random.default_rng(3)
    q = rng.uniform(-3, 3, (200, 2))
    ddq = rng.uniform(-20, 20, (200, 2))
    s1, s2, c2 = np.sin(q[:, 0]), np.sin(q[:, 1]), np.cos(q[:, 1])
    s12 = np.sin(q[:, 0] + q[:, 1])
    m11 = book.M1 * book.LC1**2 + book.M2 * (book.L1**2 + book.LC2**2 + 2 * book.L1 * book.LC2 * c2) + book.I1 + book.I2  # fmt: skip
    m12 = book.M2 * (book.LC2**2 + book.L1 * book.LC2 * c2) + book.I2
    m22 = book.M2 * book.LC2**2 + book.I2
    g2 = book.M2 * book.LC2 * book.G * s12
    g1 = (book.M1 * book.LC1 + book.M2 * book.L1) * book.G * s1 + g2
    h = book.M2 * book.L1 * book.LC2 * s2
    for dq1 in (0.0, 2.5):
        dq = np.stack([np.full(200, dq1), np.zeros(200)], -1)  # q̇2 = 0
        want = np.stack(
            [m11 * ddq[:, 0] + m12 * ddq[:, 1] + g1, m12 * ddq[:, 0] + m22 * ddq[:, 1] + h * dq1**2 + g2],
            -1,
        )  # fmt: skip
        for backend in ("numpy", "numba"):
            got = A.torque(q, dq, ddq, backend=backend)
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
