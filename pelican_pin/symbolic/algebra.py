"""Exact algebra on the sines and cosines of ``q``: the ground the derivation and the proofs share.

Every quantity of the Pelican is a polynomial in ``sin qᵢ``, ``cos qᵢ`` (``sin(q1 + q2)`` and
``cos(q1 + q2)`` expanded by the addition formulas), the rates and the parameters; the entries of
``M⁻¹`` are rational functions of them. :func:`canon` writes such a polynomial in a canonical
form (``sin qᵢ`` and ``cos qᵢ`` replaced by symbols ``Sᵢ``, ``Cᵢ``, and ``Sᵢ² = 1 - Cᵢ²``), in
which it is identically zero exactly when the form is 0: :func:`is_zero` decides equality that
way, exactly (floats are taken at their exact value). :func:`tidy` groups an expression for
reading and for LaTeX.

sympy is an optional extra (``pip install 'pelican-pin[symbolic]'``): :func:`require_sympy`
imports it, or raises :class:`~pelican_pin.errors.PelicanError` naming the extra.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

from ..errors import PelicanError

__all__ = ["EXTRA", "canon", "from_canon", "is_zero", "placeholders", "require_sympy", "tidy"]

#: The command that installs sympy with the package.
EXTRA = "pip install 'pelican-pin[symbolic]'"


def require_sympy() -> Any:
    """The sympy module, or :class:`PelicanError` naming the extra that installs it."""
    try:
        import sympy
    except ImportError as exc:
        raise PelicanError(f"the symbolic derivation needs sympy: {EXTRA}") from exc
    return sympy


@functools.cache
def placeholders() -> tuple[Any, ...]:
    """The symbols ``S1, C1, S2, C2`` that stand for ``sin q1, cos q1, sin q2, cos q2``."""
    return require_sympy().symbols("S1 C1 S2 C2")


def canon(e: Any, q: tuple[Any, Any]) -> Any:
    """Canonical form: ``sin(q1+q2)`` expanded, ``sin qᵢ = Sᵢ``, ``cos qᵢ = Cᵢ``, ``Sᵢ² = 1 - Cᵢ²``.

    Each power of ``Sᵢ`` is then 0 or 1, so a polynomial in the sines and cosines is
    identically zero exactly when this form is 0. Floats are taken at their exact value.
    """
    sp = require_sympy()
    e = sp.sympify(e)
    e = e.xreplace({f: sp.Rational(f) for f in e.atoms(sp.Float)})
    e = sp.expand(sp.expand_trig(e))
    S1, C1, S2, C2 = placeholders()
    e = e.xreplace({sp.sin(q[0]): S1, sp.cos(q[0]): C1, sp.sin(q[1]): S2, sp.cos(q[1]): C2})
    if e.has(*q):
        raise PelicanError(f"not a polynomial in the sines and cosines of q: {e}")
    out = sp.S.Zero
    for (a, b), coeff in sp.Poly(e, S1, S2).terms():
        out += coeff * S1 ** (a % 2) * S2 ** (b % 2) * (1 - C1**2) ** (a // 2) * (1 - C2**2) ** (b // 2)  # fmt: skip
    return sp.expand(out)


def from_canon(e: Any, q: tuple[Any, Any]) -> Any:
    """The sines and cosines of ``q`` back in place of ``S1, C1, S2, C2``."""
    sp = require_sympy()
    S1, C1, S2, C2 = placeholders()
    return e.xreplace({S1: sp.sin(q[0]), C1: sp.cos(q[0]), S2: sp.sin(q[1]), C2: sp.cos(q[1])})


def is_zero(e: Any, q: tuple[Any, Any], *, rational: bool = False) -> bool:
    """``e`` is identically zero (for a rational function: its numerator)."""
    if rational:  # sines and cosines first made symbols: together() is then far quicker
        sp = require_sympy()
        e = sp.sympify(e)
        e = sp.expand_trig(e.xreplace({f: sp.Rational(f) for f in e.atoms(sp.Float)}))
        S1, C1, S2, C2 = placeholders()
        trig = {sp.sin(q[0]): S1, sp.cos(q[0]): C1, sp.sin(q[1]): S2, sp.cos(q[1]): C2}
        e = from_canon(sp.fraction(sp.together(e.xreplace(trig)))[0], q)
    return canon(e, q) == 0


def tidy(e: Any, by: Sequence[Any] = ()) -> Any:
    """Grouped by ``by`` (default: the sines and cosines), each coefficient factored."""
    sp = require_sympy()
    e = sp.expand(e)
    by = list(by) or sorted(e.atoms(sp.sin, sp.cos), key=sp.default_sort_key)
    return sp.collect(e, by, func=sp.factor) if by else sp.factor(e)
