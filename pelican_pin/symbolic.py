"""The symbolic face: the Pelican's model derived by Euler-Lagrange, and the closed form proven.

:func:`derive` starts from the geometry of Fig. 5.2 (book frame: ``x`` horizontal, ``y`` up,
``q1`` from the downward vertical) and Table 5.1's symbols: it writes the centres of mass, the
energies ``K1`` (5.1), ``K2``, ``U1``, ``U2`` (5.2), applies Lagrange's equations to get the
torques (5.3)-(5.4), and from them ``M``, the Christoffel symbols of the first kind (the matrices
``C1``, ``C2`` of (5.6)), ``C``, ``g``, ``Ṁ``, ``J``, ``J̇``, ``∂τ/∂q``, ``∂τ/∂q̇``, the regressor
``Y`` and the base parameters ``θ`` (``τ = Y θ``). Nothing of :mod:`pelican_pin.formulas` is used.

:func:`prove` evaluates the functions of :mod:`pelican_pin.formulas` on sympy symbols and proves
them equal to the derivation, entry by entry and exactly (polynomials in the sines and cosines,
reduced by ``sin² = 1 - cos²``: zero means identically zero). It also proves the model's
properties on the formulas: ``Ṁ - 2C`` skew-symmetric, ``Ṁ = C + Cᵀ``, ``M = Mᵀ`` positive
definite, the chapter exercise's ``C`` (same ``C q̇``, not skew-symmetric), and Table 5.2 by the
rules of the book's Table 4.1. :func:`latex` writes the results for a notebook or a paper; the
sympy objects of :class:`Derivation` are there for code generation with sympy's printers.

The base parameters are the sums of the monomials of Table 5.1's parameters that multiply the
same function of ``(q, q̇, q̈)`` in ``τ`` (``g`` stays in ``Y``): five, minimal for a regressor
free of masses and lengths. With ``l1`` known, ``m2 l1 lc2 = l1 (m2 lc2)``: four are physically
independent.

sympy is an optional extra (``pip install 'pelican-pin[symbolic]'``), imported inside the
functions; without it they raise :class:`~pelican_pin.errors.PelicanError`.
"""

from __future__ import annotations

import functools
import inspect
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any

from . import formulas
from .errors import PelicanError

if TYPE_CHECKING:
    from .report import Check

__all__ = ["Derivation", "Proof", "derive", "derived_section", "latex", "prove"]

EXTRA = "pip install 'pelican-pin[symbolic]'"
PARAMETERS = ("l1", "l2", "lc1", "lc2", "m1", "m2", "I1", "I2", "g")
_INERTIAL = ("l1", "lc1", "lc2", "m1", "m2", "I1", "I2")  # g stays in the regressor
_N = 2  # degrees of freedom, the n of Table 4.1


def _sympy() -> Any:
    try:
        import sympy
    except ImportError as exc:
        raise PelicanError(f"the symbolic derivation needs sympy: {EXTRA}") from exc
    return sympy


@dataclass(frozen=True, eq=False)
class Derivation:
    """The Pelican's model derived from Fig. 5.2 (sympy expressions, immutable matrices).

    ``p`` holds Table 5.1's symbols (``p.l1`` ... ``p.g``, positive); ``q``, ``dq``, ``ddq`` and
    ``u`` (input torques) the joint symbols. Positions are columns in the book frame; ``tau``
    is Lagrange's equations (5.3)-(5.4) solved for the torques; ``christoffel[k]`` is the
    matrix ``C_{k+1}(q)`` of (5.6), entries ``c_ijk`` with ``C_kj = Σ_i c_ijk q̇_i``;
    ``dtau_dq`` and ``dtau_dv`` are ``∂τ/∂q`` and ``∂τ/∂q̇``; ``τ = Y θ``; ``table_5_2`` the
    constants of Table 5.2 as functions of the parameters (n = 2).
    """

    p: SimpleNamespace
    q: tuple[Any, Any]
    dq: tuple[Any, Any]
    ddq: tuple[Any, Any]
    u: tuple[Any, Any]
    com1: Any
    com2: Any
    tip: Any
    K1: Any
    K2: Any
    U1: Any
    U2: Any
    K: Any
    U: Any
    L: Any
    tau: Any
    M: Any
    christoffel: tuple[Any, Any]
    C: Any
    g: Any
    Mdot: Any
    J: Any
    Jdot: Any
    dtau_dq: Any
    dtau_dv: Any
    Y: Any
    theta: Any
    table_5_2: dict[str, Any]

    def angles(self) -> formulas.Angles:
        """``formulas.Angles`` of sympy's ``sin``/``cos`` of ``q1``, ``q2`` and ``q1 + q2``."""
        sp = _sympy()
        q1, q2 = self.q
        s, c = sp.sin, sp.cos
        return formulas.Angles(s(q1), c(q1), s(q2), c(q2), s(q1 + q2), c(q1 + q2))

    def values(self, params: Any = None) -> dict[Any, Any]:
        """``{symbol: exact rational}`` of a parameter set (Table 5.1 when None), for ``subs``."""
        from .params import PELICAN

        params = PELICAN if params is None else params
        rational = _sympy().Rational
        return {getattr(self.p, n): rational(repr(float(getattr(params, n)))) for n in PARAMETERS}


@dataclass(frozen=True)
class Proof:
    """One exact claim: ``ok`` when proven; ``failed`` names the entries that are not equal."""

    name: str
    statement: str
    ok: bool
    detail: str = ""
    failed: tuple[str, ...] = ()


# --- exact algebra on sines and cosines ----------------------------------------------------------


@functools.cache
def _placeholders() -> tuple[Any, ...]:
    return _sympy().symbols("S1 C1 S2 C2")


def _canon(e: Any, q: tuple[Any, Any]) -> Any:
    """Canonical form: ``sin(q1+q2)`` expanded, ``sin qᵢ = Sᵢ``, ``cos qᵢ = Cᵢ``, ``Sᵢ² = 1 - Cᵢ²``.

    Each power of ``Sᵢ`` is then 0 or 1, so a polynomial in the sines and cosines is
    identically zero exactly when this form is 0. Floats are taken at their exact value.
    """
    sp = _sympy()
    e = sp.sympify(e)
    e = e.xreplace({f: sp.Rational(f) for f in e.atoms(sp.Float)})
    e = sp.expand(sp.expand_trig(e))
    S1, C1, S2, C2 = _placeholders()
    e = e.xreplace({sp.sin(q[0]): S1, sp.cos(q[0]): C1, sp.sin(q[1]): S2, sp.cos(q[1]): C2})
    if e.has(*q):
        raise PelicanError(f"not a polynomial in the sines and cosines of q: {e}")
    out = sp.S.Zero
    for (a, b), coeff in sp.Poly(e, S1, S2).terms():
        out += coeff * S1 ** (a % 2) * S2 ** (b % 2) * (1 - C1**2) ** (a // 2) * (1 - C2**2) ** (b // 2)  # fmt: skip
    return sp.expand(out)


def _from_canon(e: Any, q: tuple[Any, Any]) -> Any:
    sp = _sympy()
    S1, C1, S2, C2 = _placeholders()
    return e.xreplace({S1: sp.sin(q[0]), C1: sp.cos(q[0]), S2: sp.sin(q[1]), C2: sp.cos(q[1])})


def _is_zero(e: Any, q: tuple[Any, Any], rational: bool = False) -> bool:
    """``e`` is identically zero (for a rational function: its numerator)."""
    if rational:  # sines and cosines first made symbols: together() is then far quicker
        sp = _sympy()
        e = sp.sympify(e)
        e = sp.expand_trig(e.xreplace({f: sp.Rational(f) for f in e.atoms(sp.Float)}))
        S1, C1, S2, C2 = _placeholders()
        trig = {sp.sin(q[0]): S1, sp.cos(q[0]): C1, sp.sin(q[1]): S2, sp.cos(q[1]): C2}
        e = _from_canon(sp.fraction(sp.together(e.xreplace(trig)))[0], q)
    return _canon(e, q) == 0


def _tidy(e: Any, by: Sequence[Any] = ()) -> Any:
    """Grouped by ``by`` (default: the sines and cosines), each coefficient factored."""
    sp = _sympy()
    e = sp.expand(e)
    by = list(by) or sorted(e.atoms(sp.sin, sp.cos), key=sp.default_sort_key)
    return sp.collect(e, by, func=sp.factor) if by else sp.factor(e)


# --- the derivation ------------------------------------------------------------------------------


def derive() -> Derivation:
    """The model by Euler-Lagrange from Fig. 5.2's geometry (cached: derived once per process)."""
    _sympy()
    return _derive()


@functools.cache
def _derive() -> Derivation:
    sp = _sympy()
    p = SimpleNamespace(**{n: sp.Symbol(n, positive=True) for n in PARAMETERS})
    q, dq = sp.symbols("q1 q2", real=True), sp.symbols("dq1 dq2", real=True)
    ddq, u = sp.symbols("ddq1 ddq2", real=True), sp.symbols("tau1 tau2", real=True)
    q1, q2 = q
    qv, dqv, ddqv = sp.Matrix(q), sp.Matrix(dq), sp.Matrix(ddq)
    Mat, half = sp.ImmutableMatrix, sp.Rational(1, 2)

    def along(length: Any, angle: Any) -> Any:  # a segment at ``angle`` from the downward -y
        return sp.Matrix([length * sp.sin(angle), -length * sp.cos(angle)])

    com1, elbow = along(p.lc1, q1), along(p.l1, q1)
    com2, tip = elbow + along(p.lc2, q1 + q2), elbow + along(p.l2, q1 + q2)

    def speed2(pos: Any) -> Any:  # vᵀv with v = ∂pos/∂q q̇, sin² + cos² = 1 applied
        v = pos.jacobian(qv) * dqv
        return _from_canon(_canon((v.T * v)[0], q), q)

    masses = (p.m1, p.m2, p.I1, p.I2)
    K1 = _tidy(half * p.m1 * speed2(com1) + half * p.I1 * dq[0] ** 2, masses)  # (5.1)
    K2 = _tidy(half * p.m2 * speed2(com2) + half * p.I2 * (dq[0] + dq[1]) ** 2, masses)
    U1, U2 = p.m1 * p.g * com1[1], sp.expand(p.m2 * p.g * com2[1])  # (5.2), zero at y = 0
    K, U = K1 + K2, U1 + U2
    L = K - U
    # Lagrange's equations (3.4): d/dt ∂L/∂q̇ᵢ - ∂L/∂qᵢ = τᵢ, d/dt by the chain rule.
    tau = []
    for i in range(2):
        pi = sp.diff(L, dq[i])
        ddt = sum(sp.diff(pi, q[j]) * dq[j] + sp.diff(pi, dq[j]) * ddq[j] for j in range(2))
        tau.append(_tidy(ddt - sp.diff(L, q[i])))
    tau_m = sp.Matrix(tau)
    M = tau_m.jacobian(ddqv).applyfunc(lambda e: _tidy(e, masses))
    # Christoffel symbols of the first kind: c_ijk = ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j - ∂M_ij/∂q_k).
    c = {
        (i, j, k): _tidy(half * (M[k, j].diff(q[i]) + M[k, i].diff(q[j]) - M[i, j].diff(q[k])))
        for i in range(2)
        for j in range(2)
        for k in range(2)
    }
    christoffel = tuple(Mat(2, 2, lambda i, j, k=k: c[i, j, k]) for k in range(2))
    C = Mat(2, 2, lambda k, j: _tidy(sum(c[i, j, k] * dq[i] for i in range(2))))

    def dot(A: Any) -> Any:  # d/dt of a matrix of q: Σ_k ∂A/∂q_k q̇_k
        return Mat(*A.shape, lambda i, j: _tidy(sum(A[i, j].diff(qk) * v for qk, v in zip(q, dq))))

    J = Mat(tip.jacobian(qv))
    Y, theta = _regressor(tau, p, q, (*dq, *ddq))
    d = Derivation(
        p=p, q=q, dq=dq, ddq=ddq, u=u, com1=Mat(com1), com2=Mat(com2), tip=Mat(tip),
        K1=K1, K2=K2, U1=U1, U2=U2, K=K, U=U, L=L, tau=Mat(tau_m), M=Mat(M),
        christoffel=christoffel, C=C, g=Mat([_tidy(sp.diff(U, qi)) for qi in q]),
        Mdot=dot(M), J=J, Jdot=dot(J), dtau_dq=Mat(tau_m.jacobian(qv).applyfunc(_tidy)),
        dtau_dv=Mat(tau_m.jacobian(dqv).applyfunc(_tidy)), Y=Y, theta=theta, table_5_2={},
    )  # fmt: skip
    d.table_5_2.update(_table_4_1(d))
    return d


def _regressor(tau: list[Any], p: Any, q: tuple[Any, Any], rates: tuple[Any, ...]) -> tuple[Any, Any]:  # fmt: skip
    """``Y``, ``θ`` with ``τ = Y θ``: the monomials of the parameters grouped by coefficient.

    ``τᵢ = Σ_m m(p) f_mᵢ(q, q̇, q̈, g)``. The reduced row echelon form of the coefficient
    functions ``f_m`` (vectors in the canonical basis) gives a basis ``f_b`` (the columns of
    ``Y``, independent) and ``θ_b = Σ_m R_bm m``; inertial parameters first, gravity last.
    """
    sp = _sympy()
    gens = [getattr(p, n) for n in _INERTIAL]
    polys = [sp.Poly(t, *gens) for t in tau]
    monos = sorted({m for P in polys for m in P.monoms()}, reverse=True)
    fns = [[P.coeff_monomial(m) for P in polys] for m in monos]
    basis = [*_placeholders(), *rates, p.g]
    vectors = [
        {(i, k): v for i, f in enumerate(fs) for k, v in sp.Poly(_canon(f, q), *basis).terms()}
        for fs in fns
    ]
    keys = sorted({k for v in vectors for k in v})
    R, pivots = sp.Matrix(len(keys), len(monos), lambda r, j: vectors[j].get(keys[r], 0)).rref()
    params = [sp.prod([g**e for g, e in zip(gens, m)]) for m in monos]
    cols = [(fns[j], sum(R[r, m] * params[m] for m in range(len(monos)))) for r, j in enumerate(pivots)]  # fmt: skip
    cols.sort(key=lambda col: any(e.has(p.g) for e in col[0]))  # stable: gravity last
    Y = sp.ImmutableMatrix(2, len(cols), lambda i, j: _tidy(cols[j][0][i]))
    return Y, sp.ImmutableMatrix([col[1] for col in cols])


# --- Table 5.2 from Table 4.1's rules ------------------------------------------------------------


def _max_abs(e: Any, q: tuple[Any, Any]) -> Any:
    """``max_q |e(q)|`` for ``e = c0 + Σ cᵢ φᵢ(q)`` (each φ one sine or cosine): ``Σ |cᵢ|``.

    Returned only where it is attained on the grid ``{0, ±π/2, π}²`` (so it is the maximum).
    """
    sp = _sympy()
    e = sp.expand(e)
    trig = list(e.atoms(sp.sin, sp.cos))
    parts = sp.collect(e, trig, evaluate=False) if trig else {sp.S.One: e}
    if any(k != 1 and k not in trig for k in parts) or any(v.has(*q) for v in parts.values()):
        raise PelicanError(f"not a sum of single sines and cosines: {e}")
    bound = sum(sp.Abs(v) for v in parts.values())
    grid = (0, sp.pi / 2, -sp.pi / 2, sp.pi)
    for a in grid:
        for b in grid:
            if sp.expand(sp.Abs(e.subs({q[0]: a, q[1]: b})) - bound) == 0:
                return bound
    raise PelicanError(f"max |{e}| is not attained on the grid")


def _largest(values: Iterable[Any]) -> Any:
    """The largest of expressions in positive parameters (every difference of known sign)."""
    values = list(values)
    for v in values:
        if all(_sympy().expand(v - w).is_nonnegative for w in values):
            return v
    raise PelicanError(f"no provably largest of {values}")


def _table_4_1(d: Derivation) -> dict[str, Any]:
    """Table 5.2 by the rules of Table 4.1 on the derived ``M``, ``c_ijk`` and ``g``."""
    q, n = d.q, _N
    M, g, c = d.M, d.g, d.christoffel
    ij = [(i, j) for i in range(2) for j in range(2)]
    mx = functools.partial(_max_abs, q=q)
    return {
        "lambda_max": n * _largest(mx(M[i, j]) for i, j in ij),
        "kM": n**2 * _largest(mx(M[i, j].diff(qk)) for i, j in ij for qk in q),
        "kC1": n**2 * _largest(mx(ck[i, j]) for ck in c for i, j in ij),
        "kC2": n**3 * _largest(mx(ck[i, j].diff(ql)) for ck in c for i, j in ij for ql in q),
        "kg": n * _largest(mx(g[i].diff(qj)) for i in range(2) for qj in q),
    }


def _book_table_5_2(p: Any, n: int = _N) -> dict[str, Any]:
    """The closed forms the book gives for Table 5.2 (Sect. 5.3)."""
    b = p.m2 * p.l1 * p.lc2
    lam = p.m1 * p.lc1**2 + p.m2 * (p.l1**2 + p.lc2**2 + 2 * p.l1 * p.lc2) + p.I1 + p.I2
    kg = (p.m1 * p.lc1 + p.m2 * p.l1 + p.m2 * p.lc2) * p.g
    return {"lambda_max": n * lam, "kM": n**2 * 2 * b, "kC1": n**2 * b, "kC2": n**3 * b, "kg": n * kg}  # fmt: skip


# --- the proofs ----------------------------------------------------------------------------------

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
    given = {"k": formulas.combinations(d.p), "t": d.angles(), "dq": d.dq, "ddq": d.ddq}
    given.update(tau=d.u, p=d.p, params=d.p)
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


def _equal(name: str, statement: str, got: Sequence[Any], want: Sequence[Any], labels: Sequence[str], q: tuple[Any, Any], rational: bool = False) -> Proof:  # fmt: skip
    """Entry by entry, ``got - want`` is identically zero."""
    n = len(labels)
    if len(got) != n or len(want) != n:
        return Proof(name, statement, False, f"{len(got)} entries, expected {n}", tuple(labels))
    failed = tuple(lab for lab, a, b in zip(labels, got, want) if not _is_zero(a - b, q, rational))
    detail = f"{n} {'entry' if n == 1 else 'entries'} equal exactly"
    if failed:
        detail = f"not equal: {', '.join(failed)} (of {n})"
    return Proof(name, statement, not failed, detail, failed)


def _formula_specs(d: Derivation) -> dict[str, tuple[str, str, list[Any], tuple[int, ...]]]:
    """formula -> (entry label, what it is, derived entries, shape)."""
    sp = _sympy()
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
    sp = _sympy()

    def same(name: str, what: str, want: list[Any], labels: list[str]) -> Proof:
        rational = name in _RATIONAL
        return _equal(
            name, f"formulas.{name} = {what}", _call(d, name), want, labels, d.q, rational
        )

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
    sp = _sympy()
    q, dqv, p = d.q, sp.Matrix(d.dq), d.p
    s2, c2 = sp.sin(q[1]), sp.cos(q[1])
    lab4 = _labels("", (2, 2))

    @functools.cache
    def f(name: str) -> Any:
        return sp.Matrix(2, 2, _call(d, name))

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
        nonzero = [(k, e) for k, e in zip(lab4, ex() + ex().T) if not _is_zero(e, q)]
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
    sp = _sympy()
    p = d.p
    gens = [getattr(p, n) for n in _INERTIAL]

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
        what = "formulas.regressor times formulas.base_parameters = τ, θ of the same span"
        Yf, fn = _call(d, "regressor"), formulas.base_parameters
        first = next(iter(inspect.signature(fn).parameters), "p")
        thf = _flat(fn(formulas.combinations(d.p) if first == "k" else d.p))
        m = len(thf)
        if len(Yf) != 2 * m:
            return Proof("formulas_regressor", what, False, f"{len(Yf)} entries, {m} parameters")
        yt = [sum(Yf[i * m + j] * thf[j] for j in range(m)) for i in range(2)]
        pr = _equal("formulas_regressor", what, yt, list(d.tau), ["τ1", "τ2"], d.q)
        span = rank([*d.theta, *thf]) == 5 == m
        free = not any(sp.sympify(e).has(p.m1, p.m2, p.I1, p.I2) for e in Yf)
        detail = f"{pr.detail}; {m} parameters of the span of θ: {span}; Y free of masses: {free}"
        return Proof("formulas_regressor", what, pr.ok and span and free, detail, pr.failed)

    def energy() -> Proof:
        what = "formulas.energy_regressor times formulas.base_parameters = K + U"
        phi, thf = _call(d, "energy_regressor"), _flat(formulas.base_parameters(d.p))
        e = sum(a * b for a, b in zip(phi, thf))
        return _equal("energy_regressor", what, [e], [d.K + d.U], ["E"], d.q)

    out: dict[str, _Thunk] = {"regressor": regressor, "base_parameters": base}
    if hasattr(formulas, "regressor") and hasattr(formulas, "base_parameters"):
        out["formulas_regressor"] = of_formulas
    if hasattr(formulas, "energy_regressor") and hasattr(formulas, "base_parameters"):
        out["energy_regressor"] = energy
    return out


def _table_proofs(d: Derivation) -> dict[str, _Thunk]:
    """Table 5.2: Table 4.1's rules on the derived model = the book's formulas ≈ the printed."""
    sp = _sympy()
    book = _book_table_5_2(d.p)

    def one(name: str) -> Proof:
        from .properties import BOOK_TABLE_5_2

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


def prove(names: Iterable[str] | None = None) -> list[Proof]:
    """Every proof (or those named), on :mod:`pelican_pin.formulas` as it is at the call.

    Formula proofs are named after the function (``"inertia"``, ``"torque"``, ...; the optional
    ``torque_dq``, ``torque_dv``, ``gravity_dq`` when they exist); the others are
    ``"euler_lagrange"``, ``"hessian"``, ``"christoffel_5_6"``, ``"symmetric"``, ``"skew"``,
    ``"christoffel_identity"``, ``"exercise_product"``, ``"exercise_quadratic_form"``,
    ``"M11_positive"``, ``"detM_positive"``, ``"exercise_witness"``, ``"regressor"``,
    ``"base_parameters"``, ``"formulas_regressor"`` (when formulas has ``regressor`` and
    ``base_parameters``) and ``"table_5_2_<constant>"``.

    Raises:
        PelicanError: sympy is missing, or no proof has one of the ``names``.
    """
    d = derive()
    table: dict[str, _Thunk] = {}
    for group in _GROUPS:
        table.update(group(d))
    chosen = list(table) if names is None else list(names)
    unknown = [n for n in chosen if n not in table]
    if unknown:
        raise PelicanError(f"no proof named {unknown}; the proofs are {list(table)}")
    return [table[n]() for n in chosen]


def _not_covered(d: Derivation) -> list[str]:
    """Functions of :mod:`pelican_pin.formulas` that no proof covers."""
    skip = {"angles", "combinations", "sincos", "coriolis_exercise", "regressor"}
    skip |= {"base_parameters", "forward_dynamics", "state_derivative", "angles_of"}
    skip |= {"energy_regressor"}
    skip |= set(_formula_specs(d))
    return [
        n
        for n, fn in vars(formulas).items()
        if inspect.isfunction(fn) and fn.__module__ == formulas.__name__
        if not n.startswith("_") and n not in skip
    ]


# --- output --------------------------------------------------------------------------------------

_LATEX = {
    "com1": r"p_{c1}(q)", "com2": r"p_{c2}(q)", "tip": r"\varphi(q)",
    "K1": r"K_{1}(q, \dot{q})", "K2": r"K_{2}(q, \dot{q})", "U1": r"U_{1}(q)",
    "U2": r"U_{2}(q)", "K": r"K(q, \dot{q})", "U": r"U(q)", "L": r"L(q, \dot{q})",
    "tau": r"\tau", "M": r"M(q)", "C": r"C(q, \dot{q})", "g": r"g(q)",
    "C1": r"C_{1}(q)", "C2": r"C_{2}(q)", "Mdot": r"\dot{M}(q, \dot{q})", "J": r"J(q)",
    "Jdot": r"\dot{J}(q, \dot{q})", "dtau_dq": r"\frac{\partial \tau}{\partial q}",
    "dtau_dv": r"\frac{\partial \tau}{\partial \dot{q}}", "Y": r"Y(q, \dot{q}, \ddot{q})",
    "theta": r"\theta",
}  # fmt: skip


def latex(what: str | Any | Sequence[str | Any] = ("M", "C", "g")) -> str:
    """LaTeX of derived quantities, one ``lhs = rhs`` equation a line.

    Names: ``"M"``, ``"C"``, ``"g"``, ``"tau"`` (5.3)-(5.4), ``"K1"`` (5.1), ``"K2"``, ``"U1"``,
    ``"U2"`` (5.2), ``"K"``, ``"U"``, ``"L"``, ``"C1"``, ``"C2"`` (5.6), ``"Mdot"``, ``"J"``,
    ``"Jdot"``, ``"com1"``, ``"com2"``, ``"tip"``, ``"dtau_dq"``, ``"dtau_dv"``, ``"Y"``,
    ``"theta"``. A sympy expression or matrix in the derivation's symbols gives its right-hand
    side alone, written with the same symbol names.
    """
    sp = _sympy()
    d = derive()
    items = [what] if isinstance(what, str) or not isinstance(what, (list, tuple)) else what
    unknown = [n for n in items if isinstance(n, str) and n not in _LATEX]
    if unknown:
        raise PelicanError(f"latex: unknown {unknown}; choose from {list(_LATEX)}")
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


#: Proofs that take seconds (sympy cancels large rational functions of cos q2): the test
#: suite runs them; ``verify`` says it left them to the tests unless ``slow=True``.
SLOW_PROOFS = ("forward_dynamics_dq", "state_derivative_dx")


def derived_section(model: Any = None, samples: int = 0, seed: int = 0, slow: bool = False) -> tuple[list[Check], dict[str, Any]]:  # fmt: skip
    """``verify``'s "derived" section: every proof of :func:`prove` as a check.

    The signature of the other sections; ``model``, ``samples`` and ``seed`` are not used (the
    proofs are exact). A check's error counts the entries not proven equal (tolerance 0).
    The proofs of :data:`SLOW_PROOFS` run only with ``slow`` (``extras["derived"]["left"]``
    names them). Without sympy: no checks, and ``extras["derived"]["skipped"]`` says why.
    """
    from .report import Check

    del model, samples, seed
    try:
        sp = _sympy()
    except PelicanError as exc:
        return [], {"derived": {"skipped": str(exc)}}
    start = time.perf_counter()
    d = derive()
    table: dict[str, _Thunk] = {}
    for group in _GROUPS:
        table.update(group(d))
    left = [] if slow else [n for n in SLOW_PROOFS if n in table]
    proofs = prove([n for n in table if n not in left])
    seconds = time.perf_counter() - start
    checks = [
        Check.of(pr.statement, 0.0 if pr.ok else max(len(pr.failed), 1), 0.0, "derived", pr.detail)
        for pr in proofs
    ]
    proven = sum(pr.ok for pr in proofs)
    verdict = "are" if proven == len(proofs) else "are NOT all"
    statement = (
        f"{proven} of {len(proofs)} exact proofs hold: the formulas of pelican_pin.formulas "
    )
    statement += f"{verdict} proven equal to the Euler-Lagrange derivation from Fig. 5.2's geometry"
    if left:
        statement += f" ({', '.join(left)}: by the test suite or --all-proofs, seconds each)"
    extras = {
        "statement": statement,
        "proofs": len(proofs),
        "proven": proven,
        "seconds": round(seconds, 3),
        "sympy": sp.__version__,
        "base_parameters": [str(t) for t in derive().theta],
        "not_covered": _not_covered(derive()),
        "left": left,
    }
    return checks, {"derived": extras}
