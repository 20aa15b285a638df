"""LaTeX of the derived model, for a notebook or a paper (``pelican-pin latex``).

:func:`latex` writes derived quantities of :func:`~pelican_pin.symbolic.derive` as
``lhs = rhs`` equations in the book's notation (``l_{c1}``, ``\\dot{q}_{1}``, ...). For code
generation, sympy's own printers (``sympy.ccode``, ``sympy.pycode``, ...) take the sympy
objects of :class:`~pelican_pin.symbolic.Derivation` directly.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from .._names import did_you_mean
from ..errors import PelicanError
from .algebra import require_sympy
from .derivation import PARAMETERS, derive

__all__ = ["NAMES", "latex"]

_LATEX = {
    "com1": r"p_{c1}(q)", "com2": r"p_{c2}(q)", "tip": r"\phi(q)",
    "K1": r"K_{1}(q, \dot{q})", "K2": r"K_{2}(q, \dot{q})", "U1": r"U_{1}(q)",
    "U2": r"U_{2}(q)", "K": r"K(q, \dot{q})", "U": r"U(q)", "L": r"L(q, \dot{q})",
    "tau": r"\tau", "M": r"M(q)", "C": r"C(q, \dot{q})", "g": r"g(q)",
    "C1": r"C_{1}(q)", "C2": r"C_{2}(q)", "Mdot": r"\dot{M}(q, \dot{q})", "J": r"J(q)",
    "Jdot": r"\dot{J}(q, \dot{q})", "dtau_dq": r"\frac{\partial \tau}{\partial q}",
    "dtau_dv": r"\frac{\partial \tau}{\partial \dot{q}}", "Y": r"Y(q, \dot{q}, \ddot{q})",
    "theta": r"\theta",
}  # fmt: skip

#: The names :func:`latex` knows (the command line's choices).
NAMES = tuple(_LATEX)

#: The book's symbol of each derived quantity that has a proof and a function of the faces:
#: ``latex("M")`` writes what ``prove(["inertia"])`` proves (each names the other when missed).
PROOF_OF = {
    "M": "inertia", "C": "coriolis", "g": "gravity", "tau": "torque", "K": "kinetic_energy",
    "U": "potential_energy", "L": "lagrangian", "Mdot": "inertia_dot", "J": "jacobian",
    "Jdot": "jacobian_dot", "tip": "fk", "dtau_dq": "torque_dq", "dtau_dv": "torque_dv",
    "Y": "regressor", "theta": "base_parameters",
}  # fmt: skip


def other_name(name: str, table: dict[str, str]) -> str:
    """The hint ``" ('M' is 'inertia' here)"`` for a name of the other vocabulary, or ""
    (``table``: one direction of :data:`PROOF_OF`)."""
    return f" ({name!r} is {table[name]!r} here)" if name in table else ""


def _items(sp: Any, what: Any) -> list[Any]:
    """``what`` as a list of known names and sympy objects, or :class:`PelicanError`."""
    items = list(what) if isinstance(what, (list, tuple)) else [what]
    accepted = (
        f"a name from {list(_LATEX)}, a sympy expression or matrix, or a non-empty list or "
        f"tuple of them"
    )
    if not items:
        raise PelicanError(
            f"latex: nothing to write (empty {type(what).__name__}); give {accepted}"
        )
    unknown = [n for n in items if isinstance(n, str) and n not in _LATEX]
    if unknown:
        hint = did_you_mean(unknown[0], _LATEX) if len(unknown) == 1 else ""
        symbols = {proof: symbol for symbol, proof in PROOF_OF.items()}
        hint += "".join(other_name(n, symbols) for n in unknown)
        raise PelicanError(
            f"latex: unknown {unknown}{hint}; choose {accepted.replace('a name', 'names')}"
        )
    for n in items:
        if not isinstance(n, (str, sp.Basic, sp.MatrixBase)):
            raise PelicanError(f"latex: cannot write {n!r} ({type(n).__name__}); give {accepted}")
    return items


def latex(what: str | Any | Sequence[str | Any] = ("M", "C", "g")) -> str:
    """LaTeX of derived quantities, one ``lhs = rhs`` equation a line.

    Names: ``"M"``, ``"C"``, ``"g"``, ``"tau"`` (5.3)-(5.4), ``"K1"`` (5.1), ``"K2"``, ``"U1"``,
    ``"U2"`` (5.2), ``"K"``, ``"U"``, ``"L"``, ``"C1"``, ``"C2"`` (5.6), ``"Mdot"``, ``"J"``,
    ``"Jdot"``, ``"com1"``, ``"com2"``, ``"tip"``, ``"dtau_dq"``, ``"dtau_dv"``, ``"Y"``,
    ``"theta"``. A sympy expression or matrix in the derivation's symbols gives its right-hand
    side alone, written with the same symbol names. ``what``: one of these, or a non-empty list
    or tuple of them.

    Raises:
        PelicanError: sympy is missing, or ``what`` is anything else (an unknown name, a
        number, None, a set, a nested or empty list, ...).
    """
    sp = require_sympy()
    items = _items(sp, what)
    d = derive()
    tex = {"lc1": "l_{c1}", "lc2": "l_{c2}", "g": "g"}
    symbol_names = {getattr(d.p, n): tex.get(n, f"{n[0]}_{{{n[1:]}}}") for n in PARAMETERS}
    for i in range(2):
        symbol_names[d.q[i]] = f"q_{{{i + 1}}}"
        symbol_names[d.dq[i]] = rf"\dot{{q}}_{{{i + 1}}}"
        symbol_names[d.ddq[i]] = rf"\ddot{{q}}_{{{i + 1}}}"
        symbol_names[d.u[i]] = rf"\tau_{{{i + 1}}}"

    def tex_of(obj: Any) -> str:
        return sp.latex(obj, symbol_names=symbol_names, mat_delim="[")

    lines = []
    for n in items:
        if not isinstance(n, str):
            lines.append(tex_of(n))
            continue
        obj = d.christoffel[int(n[1]) - 1] if n in ("C1", "C2") else getattr(d, n)
        lines.append(f"{_LATEX[n]} = {tex_of(obj)}")
    return "\n".join(lines)
