"""The closed form proven: :mod:`pelican_pin.formulas` on sympy symbols equals the derivation.

:func:`prove` evaluates the functions of :mod:`pelican_pin.formulas` on sympy symbols and proves
them equal to :func:`~pelican_pin.symbolic.derive`'s Euler-Lagrange derivation, entry by entry
and exactly (polynomials in the sines and cosines, reduced by ``sin² = 1 - cos²``: zero means
identically zero; the entries of ``M⁻¹`` by their numerators). It also proves the model's
properties on the formulas: ``Ṁ - 2C`` skew-symmetric, ``Ṁ = C + Cᵀ``, ``M = Mᵀ`` positive
definite, the chapter exercise's ``C`` (same ``C q̇``, not skew-symmetric), the regressor
``τ = Y θ`` with its five base parameters, and Table 5.2 by the rules of the book's Table 4.1
against the book's closed forms and its printed numbers. Each proof is a :class:`Proof`.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from .. import formulas
from .._names import did_you_mean
from ..errors import PelicanError
from .algebra import is_zero, require_sympy
from .derivation import DOF, INERTIAL_PARAMETERS, Derivation, derive

__all__ = ["SLOW_PROOFS", "Proof", "not_covered", "proof_names", "prove"]


@dataclass(frozen=True)
class Proof:
    """One exact claim: ``ok`` when proven; ``failed`` names the entries that are not equal."""

    name: str
    statement: str
    ok: bool
    detail: str = ""
    failed: tuple[str, ...] = ()


def _book_table_5_2(p: Any, n: int = DOF) -> dict[str, Any]:
    """The closed forms the book gives for Table 5.2 (Sect. 5.3)."""
    b = p.m2 * p.l1 * p.lc2
    lam = p.m1 * p.lc1**2 + p.m2 * (p.l1**2 + p.lc2**2 + 2 * p.l1 * p.lc2) + p.I1 + p.I2
    kg = (p.m1 * p.lc1 + p.m2 * p.l1 + p.m2 * p.lc2) * p.g
    return {"lambda_max": n * lam, "kM": n**2 * 2 * b, "kC1": n**2 * b, "kC2": n**3 * b, "kg": n * kg}  # fmt: skip


_Thunk = Callable[[], Proof]


def _flat(x: Any) -> list[Any]:
    """Entries of nested tuples, lists or sympy matrices, row-major."""
    if hasattr(x, "tolist") and hasattr(x, "shape"):
        x = x.tolist()
    if isinstance(x, (tuple, list)):
        return [e for item in x for e in _flat(item)]
    return [x]


def _call(d: Derivation, name: str) -> list[Any]:
    """``formulas.<name>`` on symbols, arguments chosen by name (k, t, dq, ddq, tau, p)."""
    fn = getattr(formulas, name)
    given: dict[str, Any] = {"k": formulas.combinations(d.p), "t": d.angles(), "dq": d.dq}
    given.update(ddq=d.ddq, tau=d.u, p=d.p, params=d.p)
    names = list(inspect.signature(fn).parameters)
    if any(n not in given for n in names):
        raise PelicanError(f"formulas.{name}{inspect.signature(fn)}: no symbolic arguments")
    return _flat(fn(*(given[n] for n in names)))


def _labels(label: str, shape: tuple[int, ...]) -> list[str]:
    if shape == (1,):
        return [label]
    if len(shape) == 1:
        return [f"{label}{i + 1}" for i in range(shape[0])]
    return [f"{label}{i + 1}{j + 1}" for i in range(shape[0]) for j in range(shape[1])]


def _equal(name: str, statement: str, got: Sequence[Any], want: Sequence[Any], labels: Sequence[str], q: tuple[Any, Any], *, rational: bool = False) -> Proof:  # fmt: skip
    """Entry by entry, ``got - want`` is identically zero."""
    n = len(labels)
    if len(got) != n or len(want) != n:
        return Proof(name, statement, False, f"{len(got)} entries, expected {n}", tuple(labels))
    failed = tuple(
        lab for lab, a, b in zip(labels, got, want) if not is_zero(a - b, q, rational=rational)
    )
    detail = f"{n} {'entry' if n == 1 else 'entries'} equal exactly"
    if failed:
        detail = f"not equal: {', '.join(failed)} (of {n})"
    return Proof(name, statement, not failed, detail, failed)


def _exercise(d: Derivation) -> list[Any]:
    """The chapter exercise's ``C`` from the derived ``M``: ``h = -½ ∂M11/∂q2`` (``b sin q2``)."""
    h = -d.M[0, 0].diff(d.q[1]) / 2
    dq1, dq2 = d.dq
    return [-2 * h * dq2, -h * dq2, h * dq1, 0]


def _formula_specs(d: Derivation) -> dict[str, tuple[str, str, list[Any], tuple[int, ...]]]:
    """formula -> (entry label, what it is, derived entries, shape)."""
    sp = require_sympy()
    cqd = d.C * sp.Matrix(d.dq)
    n = cqd + d.g
    minv = d.M.inv()
    ddq = minv * (sp.Matrix(d.u) - n)
    f = sp.Matrix([*d.dq, *ddq])
    return {
        "fk": ("x", "the tip of Fig. 5.2 (Sect. 5.1)", list(d.tip), (2,)),
        "jacobian": ("J", "J(q) = ∂φ/∂q (Sect. 5.1)", list(d.J), (2, 2)),
        "jacobian_dot": ("J̇", "J̇ = Σ ∂J/∂q_k q̇_k", list(d.Jdot), (2, 2)),
        "det_jacobian": ("det J", "det J(q)", [d.J.det()], (1,)),
        "inertia": ("M", "M(q) of (5.3)-(5.4)", list(d.M), (2, 2)),
        "inertia_dot": ("Ṁ", "Ṁ = Σ ∂M/∂q_k q̇_k", list(d.Mdot), (2, 2)),
        "coriolis_exercise": ("C_ex", "the exercise's C: [[-2h q̇2, -h q̇2], [h q̇1, 0]], "
                              "h = -½ ∂M11/∂q2", _exercise(d), (2, 2)),
        "coriolis": ("C", "C(q, q̇) from the Christoffel symbols", list(d.C), (2, 2)),
        "gravity": ("g", "g(q) = ∂U/∂q", list(d.g), (2,)),
        "nonlinear_effects": ("n", "C(q, q̇) q̇ + g(q)", list(n), (2,)),
        "torque": ("τ", "τ of Lagrange's equations (5.3)-(5.4)", list(d.tau), (2,)),
        "kinetic_energy": ("K", "K = K1 + K2, K1 of (5.1)", [d.K], (1,)),
        "potential_energy": ("U", "U = U1 + U2 of (5.2)", [d.U], (1,)),
        "total_energy": ("E", "E = K + U", [d.K + d.U], (1,)),
        "lagrangian": ("L", "L = K - U", [d.L], (1,)),
        # optional formulas (derivatives), with Pinocchio's names dtau_dq, dtau_dv
        "torque_dq": ("∂τ/∂q", "∂τ/∂q of (5.3)-(5.4)", list(d.dtau_dq), (2, 2)),
        "torque_dv": ("∂τ/∂q̇", "∂τ/∂q̇ of (5.3)-(5.4)", list(d.dtau_dv), (2, 2)),
        "gravity_dq": ("∂g/∂q", "∂g/∂q", list(d.g.jacobian(d.q)), (2, 2)),
        "coriolis_torque_dq": ("∂(Cq̇)/∂q", "∂(C q̇)/∂q", list(cqd.jacobian(d.q)), (2, 2)),
        "coriolis_torque_dv": ("∂(Cq̇)/∂q̇", "∂(C q̇)/∂q̇", list(cqd.jacobian(d.dq)), (2, 2)),
        "inertia_inverse": ("M⁻¹", "M(q)⁻¹", list(minv), (2, 2)),
        "forward_dynamics_dq": ("∂q̈/∂q", "∂/∂q of M⁻¹(τ - C q̇ - g)", list(ddq.jacobian(d.q)), (2, 2)),
        "forward_dynamics_dv": ("∂q̈/∂q̇", "∂/∂q̇ of M⁻¹(τ - C q̇ - g)", list(ddq.jacobian(d.dq)), (2, 2)),
        "state_derivative_dx": ("A", "∂f/∂x, f = [q̇; q̈]", list(f.jacobian([*d.q, *d.dq])), (4, 4)),
        "state_derivative_dtau": ("B", "∂f/∂τ, f = [q̇; q̈]", list(f.jacobian(d.u)), (4, 2)),
    }  # fmt: skip


#: Formulas with entries of M⁻¹ (rational functions of cos q2): compared by their numerators.
_RATIONAL = {
    "inertia_inverse", "forward_dynamics_dq", "forward_dynamics_dv", "state_derivative_dx",
    "state_derivative_dtau",
}  # fmt: skip


def _formula_proofs(d: Derivation) -> dict[str, _Thunk]:
    """Each function of :mod:`pelican_pin.formulas` (that exists) against the derivation."""
    sp = require_sympy()

    def same(name: str, what: str, want: list[Any], labels: list[str]) -> Proof:
        got, rational = _call(d, name), name in _RATIONAL
        return _equal(name, f"formulas.{name} = {what}", got, want, labels, d.q, rational=rational)

    def solves(name: str) -> Proof:  # M q̈ + C q̇ + g = τ with the formula's q̈
        got = _call(d, name)
        ddq = got[2:4] if name == "state_derivative" else got[0:2]
        res = list(d.M * sp.Matrix(ddq) + d.C * sp.Matrix(d.dq) + d.g - sp.Matrix(d.u))
        if name == "state_derivative":
            res += [got[0] - d.dq[0], got[1] - d.dq[1]]
        labels = ["row 1", "row 2", "q̇1", "q̇2"][: len(res)]
        what = f"formulas.{name} solves M q̈ + C q̇ + g = τ"
        return _equal(name, what, res, [0] * len(res), labels, d.q, rational=True)

    out: dict[str, _Thunk] = {
        name: functools.partial(same, name, what, want, _labels(label, shape))
        for name, (label, what, want, shape) in _formula_specs(d).items()
        if hasattr(formulas, name)
    }
    for name in ("forward_dynamics", "state_derivative"):
        if hasattr(formulas, name):
            out[name] = functools.partial(solves, name)

    def addition() -> Proof:  # the addition formulas for sin(q1 + q2), cos(q1 + q2)
        t = d.angles()
        got = list(formulas.angles_of(t.s1, t.c1, t.s2, t.c2))
        what = "formulas.angles_of = the sines and cosines of q1, q2, q1 + q2"
        return _equal("angles_of", what, got, list(t), list(t._fields), d.q)

    if hasattr(formulas, "angles_of"):
        out["angles_of"] = addition
    return out


def _structure_proofs(d: Derivation) -> dict[str, _Thunk]:
    """The derivation's consistency, and the model's properties on the formulas."""
    sp = require_sympy()
    q, dqv, p = d.q, sp.Matrix(d.dq), d.p
    s2, c2 = sp.sin(q[1]), sp.cos(q[1])
    lab4 = _labels("", (2, 2))

    @functools.cache
    def f(name: str) -> Any:
        entries = _call(d, name)
        if len(entries) != 4:
            raise ValueError(f"formulas.{name} gives {len(entries)} entries, a 2x2 matrix 4")
        return sp.Matrix(2, 2, entries)

    def ex() -> Any:  # ½Ṁ - C_ex
        return f("inertia_dot") / 2 - f("coriolis_exercise")

    def skew() -> list[Any]:
        N = f("inertia_dot") - 2 * f("coriolis")
        return list(N + N.T)

    # name -> (statement, got, want, labels); got and want are called when the proof runs
    eqs: dict[str, tuple[str, Callable[[], list[Any]], Callable[[], list[Any]], list[str]]] = {
        "euler_lagrange": ("Lagrange's equations give τ = M q̈ + C q̇ + g, C of the Christoffel symbols",
                           lambda: list(d.M * sp.Matrix(d.ddq) + d.C * dqv + d.g), lambda: list(d.tau), ["τ1", "τ2"]),
        "hessian": ("M = ∂²K/∂q̇², the Hessian of K",
                    lambda: list(sp.hessian(d.K, d.dq)), lambda: list(d.M), _labels("M", (2, 2))),
        "christoffel_5_6": ("C q̇ = (q̇ᵀ C1 q̇, q̇ᵀ C2 q̇), the form (5.6)",
                            lambda: [(dqv.T * ck * dqv)[0] for ck in d.christoffel], lambda: list(d.C * dqv), ["1", "2"]),
        "symmetric": ("formulas.inertia: M = Mᵀ", lambda: list(f("inertia")), lambda: list(f("inertia").T), lab4),
        "skew": ("Ṁ - 2C is skew-symmetric: N + Nᵀ = 0", skew, lambda: [0] * 4, lab4),
        "christoffel_identity": ("Ṁ = C + Cᵀ", lambda: list(f("inertia_dot")), lambda: list(f("coriolis") + f("coriolis").T), lab4),
        "exercise_product": ("exercise: C_ex q̇ = C q̇",
                             lambda: list(f("coriolis_exercise") * dqv), lambda: list(f("coriolis") * dqv), ["1", "2"]),
        "exercise_quadratic_form": ("exercise: q̇ᵀ(½Ṁ - C_ex) q̇ = 0",
                                    lambda: [(dqv.T * ex() * dqv)[0]], lambda: [0], ["q̇ᵀ(½Ṁ - C_ex)q̇"]),
    }  # fmt: skip

    def equal(name: str) -> Proof:
        statement, got, want, labels = eqs[name]
        return _equal(name, statement, got(), want(), labels, q)

    # Positive definite: the leading minors M11 and det M as sums of positive terms.
    m11 = p.m1 * p.lc1**2 + p.I1 + p.I2 + p.m2 * ((p.l1 + p.lc2 * c2) ** 2 + (p.lc2 * s2) ** 2)
    det = (p.m1 * p.lc1**2 + p.I1) * (p.m2 * p.lc2**2 + p.I2) + p.m2 * p.l1**2 * p.I2
    det += (p.m2 * p.l1 * p.lc2 * s2) ** 2
    minors = {"M11_positive": ("M11", lambda: f("inertia")[0, 0], m11)}
    minors["detM_positive"] = ("det M", lambda: f("inertia").det(), det)

    def positive(name: str) -> Proof:
        what, got, form = minors[name]
        pr = _equal(name, "", [got()], [form], [what], q)
        pos = bool(form.is_positive)
        detail = f"{what} = {form}: {pr.detail}; every term positive for positive parameters: {pos}"
        statement = f"formulas.inertia: {what} > 0, a sum of positive terms"
        return Proof(name, statement, pr.ok and pos, detail, pr.failed)

    def witness() -> Proof:  # an entry of the symmetric part of ½Ṁ - C_ex that is not zero
        what = "exercise: ½Ṁ - C_ex (so Ṁ - 2C_ex) is not skew-symmetric"
        nonzero = [(k, e) for k, e in zip(lab4, ex() + ex().T) if not is_zero(e, q)]
        if not nonzero:
            return Proof("exercise_witness", what, False, "½Ṁ - C_ex is skew-symmetric")
        k, e = nonzero[0]
        at = sp.simplify(e.subs({q[0]: 0, q[1]: sp.pi / 2, d.dq[0]: 0, d.dq[1]: 1}))
        detail = f"entry {k} of (½Ṁ - C_ex) + (½Ṁ - C_ex)ᵀ = {sp.factor(e)}, "
        detail += f"which is {at} at q = (0, π/2), q̇ = (0, 1)"
        return Proof("exercise_witness", what, bool(at.is_nonzero), detail)

    out: dict[str, _Thunk] = {n: functools.partial(equal, n) for n in eqs}
    out.update({n: functools.partial(positive, n) for n in minors})
    out["exercise_witness"] = witness
    return out


def _regressor_proofs(d: Derivation) -> dict[str, _Thunk]:
    """``τ = Y θ`` with 5 independent base parameters (and the formulas' regressor, if any)."""
    sp = require_sympy()
    p = d.p
    gens = [getattr(p, n) for n in INERTIAL_PARAMETERS]

    def rank(exprs: Sequence[Any]) -> int:  # of the coefficients on the parameter monomials
        polys = [sp.Poly(e, *gens) for e in exprs]
        monos = sorted({m for P in polys for m in P.monoms()})
        return sp.Matrix([[P.coeff_monomial(m) for m in monos] for P in polys]).rank()

    def regressor() -> Proof:
        pr = _equal("regressor", "τ = Y θ", list(d.Y * d.theta), list(d.tau), ["τ1", "τ2"], d.q)
        return Proof(pr.name, pr.statement, pr.ok, f"θ = {list(d.theta)}: {pr.detail}", pr.failed)

    def base() -> Proof:
        free, r = not any(e.has(*gens) for e in d.Y), rank(list(d.theta))
        ok = free and r == len(d.theta) == 5 and d.Y.shape == (2, 5)
        detail = f"{len(d.theta)} base parameters, linearly independent (rank {r}); Y free of "
        detail += f"masses and lengths: {free}; columns of Y independent (reduced row echelon)"
        return Proof("base_parameters", "θ is a minimal set of 5 base parameters", ok, detail)

    def of_formulas() -> Proof:
        what = "formulas.regressor times formulas.base_parameters = τ, θ the derivation's"
        Yf, fn = _call(d, "regressor"), formulas.base_parameters
        first = next(iter(inspect.signature(fn).parameters), "p")
        thf = _flat(fn(formulas.combinations(d.p) if first == "k" else d.p))
        m = len(thf)
        if len(Yf) != 2 * m:
            return Proof("formulas_regressor", what, False, f"{len(Yf)} entries, {m} parameters")
        yt = [sum(Yf[i * m + j] * thf[j] for j in range(m)) for i in range(2)]
        pr = _equal("formulas_regressor", what, yt, list(d.tau), ["τ1", "τ2"], d.q)
        same = m == 5 and all(sp.expand(a - b) == 0 for a, b in zip(thf, d.theta))
        free = not any(sp.sympify(e).has(*gens) for e in Yf)
        detail = f"{pr.detail}; {m} parameters, the derivation's θ: {same}; Y free of masses "
        detail += f"and lengths: {free}"
        return Proof("formulas_regressor", what, pr.ok and same and free, detail, pr.failed)

    def energy() -> Proof:
        what = "formulas.energy_regressor times formulas.base_parameters = K + U"
        phi, thf = _call(d, "energy_regressor"), _flat(formulas.base_parameters(d.p))
        if len(phi) != 5 or len(thf) != 5:
            detail = f"{len(phi)} entries of φ, {len(thf)} parameters, expected 5 and 5"
            return Proof("energy_regressor", what, False, detail, ("E",))
        e = sum(a * b for a, b in zip(phi, thf))
        pr = _equal("energy_regressor", what, [e], [d.K + d.U], ["E"], d.q)
        same = all(sp.expand(a - b) == 0 for a, b in zip(thf, d.theta))
        free = not any(sp.sympify(x).has(*gens) for x in phi)
        detail = f"{pr.detail}; the derivation's θ: {same}; φ free of masses and lengths: {free}"
        return Proof("energy_regressor", what, pr.ok and same and free, detail, pr.failed)

    out: dict[str, _Thunk] = {"regressor": regressor, "base_parameters": base}
    if hasattr(formulas, "regressor") and hasattr(formulas, "base_parameters"):
        out["formulas_regressor"] = of_formulas
    if hasattr(formulas, "energy_regressor") and hasattr(formulas, "base_parameters"):
        out["energy_regressor"] = energy
    return out


def _table_proofs(d: Derivation) -> dict[str, _Thunk]:
    """Table 5.2: Table 4.1's rules on the derived model = the book's formulas ≈ the printed."""
    sp = require_sympy()
    book = _book_table_5_2(d.p)

    def one(name: str) -> Proof:
        from ..properties import BOOK_TABLE_5_2

        printed, unit, dec = BOOK_TABLE_5_2[name]
        same = sp.expand(d.table_5_2[name] - book[name]) == 0
        exact = d.table_5_2[name].subs(d.values())
        value, rounded = float(exact), float(sp.Float(exact, 30).round(dec))
        ok = same and abs(value - printed) <= 10.0**-dec * (1 + 1e-12)
        detail = f"the rule of Table 4.1 on the derived model = {book[name]}, the book's formula: {same}; "
        detail += f"at Table 5.1 {value:.10g} {unit}, rounds to {rounded:.{dec}f}, printed "
        detail += f"{printed:.{dec}f} (tolerance one unit of the last printed digit)"
        statement = f"Table 5.2 {name}: Table 4.1 on the derived model, printed {printed:g}"
        return Proof(f"table_5_2_{name}", statement, ok, detail)

    return {f"table_5_2_{n}": functools.partial(one, n) for n in d.table_5_2}


_GROUPS = (_formula_proofs, _structure_proofs, _regressor_proofs, _table_proofs)

#: Proofs that take seconds (sympy cancels large rational functions of cos q2): the test
#: suite runs them; ``verify`` says it left them to the tests unless ``slow=True``.
SLOW_PROOFS = ("forward_dynamics_dq", "state_derivative_dx")


def _table(d: Derivation) -> dict[str, _Thunk]:
    """Every proof by name, not yet run, on :mod:`pelican_pin.formulas` as it is now."""
    table: dict[str, _Thunk] = {}
    for group in _GROUPS:
        table.update(group(d))
    return table


def proof_names() -> list[str]:
    """The names of every proof, in the order :func:`prove` runs them (none is run)."""
    return list(_table(derive()))


def _names(names: Iterable[str] | str | None) -> list[str] | None:
    """``names`` as a list of strings (one string: a list of one), or :class:`PelicanError`."""
    if names is None:
        return None
    if isinstance(names, str):
        return [names]
    what = "a proof name or an iterable of proof names (proof_names() lists them)"
    try:
        if isinstance(names, (bytes, bytearray)):
            raise TypeError
        chosen = list(names)
    except TypeError:
        raise PelicanError(f"names must be {what}, got {names!r}") from None
    bad = [n for n in chosen if not isinstance(n, str)]
    if bad:
        raise PelicanError(f"names must be {what}; not strings: {bad!r}")
    return chosen


def prove(names: Iterable[str] | str | None = None) -> list[Proof]:
    """Every proof (or those named), on :mod:`pelican_pin.formulas` as it is at the call.

    Formula proofs are named after the function of :mod:`pelican_pin.formulas` they prove
    (``"inertia"``, ``"torque"``, ``"forward_dynamics_dq"``, ...); the others state identities
    (``"euler_lagrange"``, ``"skew"``, ``"christoffel_identity"``, ``"regressor"``,
    ``"base_parameters"``, ``"formulas_regressor"``, ``"table_5_2_<constant>"``, ...).
    :func:`proof_names` lists them all, in order. One name is a list of one.

    A proof that cannot run (a formula that does not evaluate on sympy symbols) is a failed
    :class:`Proof` saying why.

    Raises:
        PelicanError: sympy is missing, ``names`` is empty, an item of it is not a string, or
        no proof has one of the ``names``.
    """
    require_sympy()
    given = _names(names)
    table = _table(derive())
    chosen = list(table) if given is None else given
    if not chosen:
        raise PelicanError(
            "names is empty: no proof would run; give None (every proof), a proof name or "
            "proof names (proof_names() lists them)"
        )
    unknown = [n for n in chosen if n not in table]
    if unknown:
        from .latex import PROOF_OF, other_name

        hint = did_you_mean(unknown[0], table) if len(unknown) == 1 else ""
        hint += "".join(other_name(n, PROOF_OF) for n in unknown)
        raise PelicanError(f"no proof named {unknown}{hint}; the proofs are {list(table)}")
    return [_run(n, table[n]) for n in chosen]


def _run(name: str, thunk: _Thunk) -> Proof:
    """One proof; a formula that cannot be evaluated on symbols (a float-only function, a
    branch on a value, entries of the wrong number) fails it, saying why."""
    try:
        return thunk()
    except Exception as exc:
        detail = f"cannot be evaluated on sympy symbols: {type(exc).__name__}: {exc}"
        return Proof(name, f"{name}: the proof could not run", False, detail, (name,))


def not_covered() -> list[str]:
    """Functions of :mod:`pelican_pin.formulas` that no proof covers (a new one needs a proof)."""
    d = derive()
    skip = {"angles", "combinations", "sincos", "regressor"}
    skip |= {"base_parameters", "forward_dynamics", "state_derivative", "angles_of"}
    skip |= {"energy_regressor"}
    skip |= set(_formula_specs(d))
    return [
        n
        for n, fn in vars(formulas).items()
        if inspect.isfunction(fn) and fn.__module__ == formulas.__name__
        if not n.startswith("_") and n not in skip
    ]
