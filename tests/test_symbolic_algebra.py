"""The exact algebra of the symbolic face (pelican_pin.symbolic.algebra) on small cases."""

import sys

import pytest

from pelican_pin import PelicanError

sp = pytest.importorskip("sympy")
from pelican_pin.symbolic import algebra  # noqa: E402

q1, q2 = sp.symbols("q1 q2", real=True)
Q = (q1, q2)
s, c = sp.sin, sp.cos


def test_identities_are_zero():
    assert algebra.is_zero(s(q1) ** 2 + c(q1) ** 2 - 1, Q)
    assert algebra.is_zero(s(q1 + q2) - s(q1) * c(q2) - c(q1) * s(q2), Q)
    assert algebra.is_zero(c(q1 + q2) - c(q1) * c(q2) + s(q1) * s(q2), Q)
    assert algebra.is_zero(s(q2) ** 4 - (1 - c(q2) ** 2) ** 2, Q)
    assert algebra.is_zero(sp.Float(0.5) * s(q1) - s(q1) / 2, Q)  # floats at their exact value


def test_what_is_not_zero_is_not():
    assert not algebra.is_zero(s(q1) ** 2 - c(q1) ** 2, Q)
    assert not algebra.is_zero(s(q1 + q2) - s(q1) * c(q2), Q)


def test_canonical_form():
    S1, _, S2, C2 = algebra.placeholders()
    assert algebra.canon(s(q2) ** 3, Q) == sp.expand(S2 * (1 - C2**2))
    assert algebra.from_canon(S1 * C2, Q) == s(q1) * c(q2)
    with pytest.raises(PelicanError, match="not a polynomial in the sines and cosines"):
        algebra.canon(q1 * s(q1), Q)


def test_rational_functions_by_their_numerators():
    den = 2 + c(q2)
    e = (s(q2) ** 2 + c(q2) ** 2) / den - 1 / den
    assert algebra.is_zero(e, Q, rational=True)
    assert not algebra.is_zero(c(q2) / den, Q, rational=True)


def test_tidy_groups_by_the_sines_and_cosines():
    a, b = sp.symbols("a b", positive=True)
    e = algebra.tidy(a * c(q2) + b * c(q2) + a * b)
    assert e == a * b + (a + b) * c(q2)
    assert algebra.tidy(a**2 * b + a * b, (b,)) == a * b * (a + 1)  # the coefficient factored
    assert algebra.tidy(a**2 + 2 * a + 1) == (a + 1) ** 2  # no sine or cosine: factored


def test_without_sympy(monkeypatch):
    monkeypatch.setitem(sys.modules, "sympy", None)
    with pytest.raises(PelicanError, match=r"needs sympy: pip install 'pelican-pin\[symbolic\]'"):
        algebra.require_sympy()
    assert algebra.EXTRA == "pip install 'pelican-pin[symbolic]'"
