"""The symbolic face (pelican_pin.symbolic): Euler-Lagrange against the closed form, exactly.

The book's printed expressions are typed here once more from chapter 5 (Sect. 5.1; eqs. (5.1),
(5.2), the Lagrangian, (5.3), (5.4); the compact form's M, C, g; (5.6); the exercise's C), and
compared with both the derivation and the package's formulas on sympy symbols. Each proof is
shown to fail when one term of one formula function changes (monkeypatched, never edited).
"""

import functools
import inspect
import math
import subprocess
import sys

import numpy as np
import pytest

import book
from pelican_pin import PelicanError, PelicanParams, analytic, formulas
from states import VARIANT

sp = pytest.importorskip("sympy")
from pelican_pin import symbolic  # noqa: E402

FORMULAS = (
    "fk", "jacobian", "jacobian_dot", "det_jacobian", "inertia", "inertia_dot", "coriolis",
    "gravity", "nonlinear_effects", "torque", "kinetic_energy", "potential_energy",
    "total_energy", "lagrangian", "forward_dynamics", "state_derivative", "angles_of",
)  # fmt: skip
STRUCTURE = (
    "euler_lagrange", "hessian", "christoffel_5_6", "symmetric", "M11_positive",
    "detM_positive", "skew", "christoffel_identity", "exercise_product",
    "exercise_quadratic_form", "exercise_witness", "regressor", "base_parameters",
)  # fmt: skip
TABLE = tuple(f"table_5_2_{n}" for n in ("lambda_max", "kM", "kC1", "kC2", "kg"))


@pytest.fixture(scope="module")
def d():
    return symbolic.derive()


@pytest.fixture(scope="module")
def proofs():
    return {pr.name: pr for pr in symbolic.prove()}


def zero(e, d):
    """Identically zero: floats exact, sin(q1+q2) expanded, sin² replaced by 1 - cos²."""
    e = sp.sympify(e)
    e = sp.expand(sp.expand_trig(e.xreplace({f: sp.Rational(f) for f in e.atoms(sp.Float)})))
    for qi in d.q:
        e = sp.expand(e.subs(sp.sin(qi) ** 2, 1 - sp.cos(qi) ** 2))
    return e == 0


def on_symbols(d, name):
    """formulas.<name> evaluated on the derivation's symbols, as a flat list."""
    args = {"k": formulas.combinations(d.p), "t": d.angles(), "dq": d.dq, "ddq": d.ddq}
    fn = getattr(formulas, name)
    out = fn(*(args[n] for n in inspect.signature(fn).parameters))
    return list(out) if isinstance(out, tuple) else [out]


# --- every proof holds ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", FORMULAS + STRUCTURE + TABLE)
def test_proof_holds(proofs, name):
    pr = proofs[name]
    assert pr.ok, f"{pr.statement}: {pr.detail}"
    assert pr.failed == ()


def test_no_formula_left_unproven(proofs):
    # A function added to formulas.py needs a proof in pelican_pin/symbolic.py.
    _, extras = symbolic.derived_section()
    assert extras["derived"]["not_covered"] == [], "formulas without a proof in symbolic.py"
    assert set(FORMULAS) <= set(proofs)


# --- the book as printed (typed here, not taken from the package) --------------------------------


def book_expressions(d):
    p, (q1, q2), (dq1, dq2), (ddq1, ddq2) = d.p, d.q, d.dq, d.ddq
    m1, m2, l1, l2, lc1, lc2, I1, I2, g = (p.m1, p.m2, p.l1, p.l2, p.lc1, p.lc2, p.I1, p.I2, p.g)
    s, c = sp.sin, sp.cos
    h = m2 * l1 * lc2 * s(q2)
    tau1 = (
        (m1 * lc1**2 + m2 * l1**2 + m2 * lc2**2 + 2 * m2 * l1 * lc2 * c(q2) + I1 + I2) * ddq1
        + (m2 * lc2**2 + m2 * l1 * lc2 * c(q2) + I2) * ddq2
        - 2 * m2 * l1 * lc2 * s(q2) * dq1 * dq2
        - m2 * l1 * lc2 * s(q2) * dq2**2
        + (m1 * lc1 + m2 * l1) * g * s(q1)
        + m2 * g * lc2 * s(q1 + q2)
    )  # (5.3)
    tau2 = (
        (m2 * lc2**2 + m2 * l1 * lc2 * c(q2) + I2) * ddq1
        + (m2 * lc2**2 + I2) * ddq2
        + m2 * l1 * lc2 * s(q2) * dq1**2
        + m2 * g * lc2 * s(q1 + q2)
    )  # (5.4)
    lagrangian = (
        (m1 * lc1**2 + m2 * l1**2) * dq1**2 / 2
        + m2 * lc2**2 * (dq1**2 + 2 * dq1 * dq2 + dq2**2) / 2
        + m2 * l1 * lc2 * c(q2) * (dq1**2 + dq1 * dq2)
        + (m1 * lc1 + m2 * l1) * g * c(q1)
        + m2 * g * lc2 * c(q1 + q2)
        + I1 * dq1**2 / 2
        + I2 * (dq1 + dq2) ** 2 / 2
    )
    return {
        # Sect. 5.1: direct kinematics and the Jacobian
        "tip": ([l1 * s(q1) + l2 * s(q1 + q2), -l1 * c(q1) - l2 * c(q1 + q2)], list(d.tip), "fk"),
        "J": (
            [
                l1 * c(q1) + l2 * c(q1 + q2),
                l2 * c(q1 + q2),
                l1 * s(q1) + l2 * s(q1 + q2),
                l2 * s(q1 + q2),
            ],
            list(d.J),
            "jacobian",
        ),
        # Sect. 5.3.1: the centres of mass, (5.1), K2, (5.2), the Lagrangian, (5.3)-(5.4)
        "com1": ([lc1 * s(q1), -lc1 * c(q1)], list(d.com1), None),
        "com2": (
            [l1 * s(q1) + lc2 * s(q1 + q2), -l1 * c(q1) - lc2 * c(q1 + q2)],
            list(d.com2),
            None,
        ),
        "K1 (5.1)": ([m1 * lc1**2 * dq1**2 / 2 + I1 * dq1**2 / 2], [d.K1], None),
        "K2": (
            [
                m2 / 2 * l1**2 * dq1**2
                + m2 / 2 * lc2**2 * (dq1**2 + 2 * dq1 * dq2 + dq2**2)
                + m2 * l1 * lc2 * (dq1**2 + dq1 * dq2) * c(q2)
                + I2 * (dq1 + dq2) ** 2 / 2
            ],
            [d.K2],
            None,
        ),
        "U1 (5.2)": ([-m1 * lc1 * g * c(q1)], [d.U1], None),
        "U2 (5.2)": ([-m2 * l1 * g * c(q1) - m2 * lc2 * g * c(q1 + q2)], [d.U2], None),
        "L": ([lagrangian], [d.L], "lagrangian"),
        "tau (5.3)-(5.4)": ([tau1, tau2], list(d.tau), None),
        # Sect. 5.3.2: the compact form
        "M": (
            [
                m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c(q2)) + I1 + I2,
                m2 * (lc2**2 + l1 * lc2 * c(q2)) + I2,
                m2 * (lc2**2 + l1 * lc2 * c(q2)) + I2,
                m2 * lc2**2 + I2,
            ],
            list(d.M),
            "inertia",
        ),
        "C": ([-h * dq2, -h * (dq1 + dq2), h * dq1, 0], list(d.C), "coriolis"),
        "g": (
            [
                (m1 * lc1 + m2 * l1) * g * s(q1) + m2 * lc2 * g * s(q1 + q2),
                m2 * lc2 * g * s(q1 + q2),
            ],
            list(d.g),
            "gravity",
        ),
        # (5.6): C(q, q̇) q̇ = [q̇ᵀ C1(q) q̇, q̇ᵀ C2(q) q̇]
        "C1 (5.6)": ([0, -h, -h, -h], list(d.christoffel[0]), None),
        "C2 (5.6)": ([h, 0, 0, 0], list(d.christoffel[1]), None),
        # Sect. 5.3.2, properties: ∂M/∂q2 (∂M/∂q1 = 0)
        "dM/dq2": ([-2 * h, -h, -h, 0], list(d.M.diff(q2)), None),
        # the exercise's C (Problems of chapter 5)
        "C exercise": ([-2 * h * dq2, -h * dq2, h * dq1, 0], None, "coriolis_exercise"),
    }


def test_the_book_as_printed(d):
    wrong = []
    for name, (printed, derived, formula) in book_expressions(d).items():
        if derived is not None:
            wrong += [f"{name}[{i}] derived" for i, (a, b) in enumerate(zip(printed, derived)) if not zero(a - b, d)]  # fmt: skip
            assert len(printed) == len(derived), name
        if formula is not None:
            got = on_symbols(d, formula)
            wrong += [f"{name}[{i}] formulas.{formula}" for i, (a, b) in enumerate(zip(printed, got)) if not zero(a - b, d)]  # fmt: skip
    assert not wrong, wrong
    assert d.M.diff(d.q[0]) == sp.zeros(2, 2)


def test_the_derivation_has_the_expected_shape(d):
    assert d.M.shape == d.C.shape == d.Mdot.shape == d.J.shape == d.Jdot.shape == (2, 2)
    assert d.g.shape == d.tau.shape == d.tip.shape == (2, 1)
    assert d.dtau_dq.shape == d.dtau_dv.shape == (2, 2)
    assert d.Y.shape == (2, 5) and d.theta.shape == (5, 1)
    assert symbolic.derive() is d  # cached
    # ∂τ/∂q̇ and one entry of ∂τ/∂q, differentiated by hand from (5.3)-(5.4).
    h = d.p.m2 * d.p.l1 * d.p.lc2 * sp.sin(d.q[1])
    dq1, dq2 = d.dq
    assert all(zero(a - b, d) for a, b in zip(d.dtau_dv, [-2 * h * dq2, -2 * h * (dq1 + dq2), 2 * h * dq1, 0]))  # fmt: skip
    g = d.p.g
    k2 = d.p.m2 * d.p.lc2 * g
    assert zero(d.dtau_dq[1, 0] - k2 * sp.cos(d.q[0] + d.q[1]), d)


def test_regressor_and_base_parameters(d):
    p = d.p
    theta = [
        p.I1 + p.m1 * p.lc1**2 + p.m2 * p.l1**2,
        p.m2 * p.l1 * p.lc2,
        p.I2 + p.m2 * p.lc2**2,
        p.m1 * p.lc1 + p.m2 * p.l1,
        p.m2 * p.lc2,
    ]
    assert [sp.expand(a - b) for a, b in zip(d.theta, theta)] == [0] * 5
    assert all(zero(a - b, d) for a, b in zip(d.Y * d.theta, d.tau))
    # The columns of Y are independent: a 5×5 minor of Y stacked at three states is not zero.
    q1, q2 = d.q
    states = [(0.3, 1.1, 0.5, -0.7, 2.0, 0.4), (1.2, -0.4, -1.5, 0.2, -1.0, 3.0), (-2.0, 2.5, 0.9, 1.3, 0.1, -2.2)]  # fmt: skip
    rows = []
    for a, b, v1, v2, a1, a2 in states:
        sub = {q1: a, q2: b, d.dq[0]: v1, d.dq[1]: v2, d.ddq[0]: a1, d.ddq[1]: a2, p.g: 9.81}
        rows.append(np.array(d.Y.subs(sub).evalf(), dtype=float))
    assert np.linalg.matrix_rank(np.vstack(rows)) == 5


def test_table_5_2_expressions_and_printed_numbers(d):
    p, n = d.p, 2
    b = p.m2 * p.l1 * p.lc2
    written = {
        "lambda_max": n
        * (p.m1 * p.lc1**2 + p.m2 * (p.l1**2 + p.lc2**2 + 2 * p.l1 * p.lc2) + p.I1 + p.I2),
        "kM": n**2 * 2 * b,
        "kC1": n**2 * b,
        "kC2": n**3 * b,
        "kg": n * (p.m1 * p.lc1 + p.m2 * p.l1 + p.m2 * p.lc2) * p.g,
    }
    for name, expr in written.items():
        assert sp.expand(d.table_5_2[name] - expr) == 0, name
    value = {k: float(v.subs(d.values())) for k, v in d.table_5_2.items()}
    assert round(value["lambda_max"], 4) == book.LAMBDA_MAX_M
    assert round(value["kM"], 4) == book.K_M
    assert round(value["kC1"], 4) == book.K_C1
    assert round(value["kC2"], 4) == book.K_C2
    # kg = 23.9348...: the book prints 23.94, one unit of its last digit away (it rounds to 23.93).
    assert value["kg"] == pytest.approx(23.9348023434, rel=1e-10)
    assert abs(value["kg"] - book.K_G) < 0.01
    assert d.values()[p.lc1] == sp.Rational(983, 10000)  # exact decimals of Table 5.1


# --- each proof can fail -------------------------------------------------------------------------


def broken(name, extra=lambda k, t, *rest: k.b * t.s1, entry=0):
    """formulas.<name> with one term added to one entry of its result (same signature)."""
    original = getattr(formulas, name)

    @functools.wraps(original)
    def wrapper(*args):
        out = original(*args)
        if not isinstance(out, tuple):
            return out + extra(*args)
        return (*out[:entry], out[entry] + extra(*args), *out[entry + 1 :])

    return wrapper


@pytest.mark.parametrize("name", FORMULAS)
def test_a_changed_formula_fails_its_proof(monkeypatch, name):
    if name == "angles_of":  # (s1, c1, s2, c2) -> Angles: a wrong addition formula
        monkeypatch.setattr(formulas, name, broken(name, lambda s1, c1, s2, c2: s1 * s2, 4))
    else:
        monkeypatch.setattr(formulas, name, broken(name))
    [pr] = symbolic.prove([name])
    assert not pr.ok and pr.failed, pr


# The properties, each broken by one changed term: (formula, term added, entry, proofs failing).
BREAKS = {
    "C12 = -h q̇2": ("coriolis", lambda k, t, dq: k.b * t.s2 * dq[0], 1,
                    ["coriolis", "skew", "christoffel_identity", "exercise_product"]),
    "Ṁ11 = -h q̇2": ("inertia_dot", lambda k, t, dq: k.b * t.s2 * dq[1], 0,
                    ["inertia_dot", "skew", "christoffel_identity", "exercise_quadratic_form"]),
    "M11 = 2 b cos q2": ("inertia", lambda k, t: -k.a, 0, ["M11_positive", "detM_positive"]),
    "M12 != M21": ("inertia", lambda k, t: k.b * t.s2, 1, ["inertia", "symmetric"]),
    "C_ex21 = 0": ("coriolis_exercise", lambda k, t, dq: -k.b * t.s2 * dq[0], 2,
                   ["exercise_product", "exercise_quadratic_form"]),
}  # fmt: skip


@pytest.mark.parametrize("case", BREAKS)
def test_a_changed_formula_fails_the_properties(monkeypatch, case):
    name, extra, entry, failing = BREAKS[case]
    monkeypatch.setattr(formulas, name, broken(name, extra, entry))
    results = symbolic.prove(failing)
    assert not any(pr.ok for pr in results), results


def test_a_skew_exercise_matrix_fails_the_witness(monkeypatch):
    monkeypatch.setattr(formulas, "coriolis_exercise", formulas.coriolis)
    [pr] = symbolic.prove(["exercise_witness"])
    assert not pr.ok and "skew-symmetric" in pr.detail


def test_wrong_book_bounds_or_printed_numbers_fail(monkeypatch):
    real = symbolic._book_table_5_2

    def wrong(p, n=2):
        out = real(p, n)
        out["kg"] = n * (p.m1 * p.lc1 + p.m2 * p.l1) * p.g  # the m2 lc2 term dropped
        return out

    monkeypatch.setattr(symbolic, "_book_table_5_2", wrong)
    assert [pr.ok for pr in symbolic.prove(["table_5_2_kg", "table_5_2_kM"])] == [False, True]
    monkeypatch.undo()
    from pelican_pin import properties

    monkeypatch.setitem(properties.BOOK_TABLE_5_2, "kC1", (0.0489, "kg m²", 4))
    [pr] = symbolic.prove(["table_5_2_kC1"])
    assert not pr.ok


def test_optional_formulas_are_proven_when_present(monkeypatch):
    # Derivative and regressor formulas as another module may add them, written out by hand.
    def torque_dq(k, t, dq, ddq):
        w = 2 * dq[0] * dq[1] + dq[1] ** 2
        d12 = -k.b * t.s2 * (2 * ddq[0] + ddq[1]) - k.b * t.c2 * w + k.k2 * t.c12
        d22 = -k.b * t.s2 * ddq[0] + k.b * t.c2 * dq[0] ** 2 + k.k2 * t.c12
        return k.k1 * t.c1 + k.k2 * t.c12, d12, k.k2 * t.c12, d22

    def torque_dv(k, t, dq, ddq):
        h = k.b * t.s2
        return -2 * h * dq[1], -2 * h * (dq[0] + dq[1]), 2 * h * dq[0], 0

    def regressor(p, t, dq, ddq):  # θ = [a, b, d, m1 lc1 + m2 l1, m2 lc2], g in Y
        y12 = t.c2 * (2 * ddq[0] + ddq[1]) - t.s2 * (2 * dq[0] * dq[1] + dq[1] ** 2)
        y22 = t.c2 * ddq[0] + t.s2 * dq[0] ** 2
        g = p.g
        return (ddq[0], y12, ddq[1], g * t.s1, g * t.s12), (0, y22, ddq[0] + ddq[1], 0, g * t.s12)

    def base_parameters(p):
        a = p.m1 * p.lc1**2 + p.m2 * (p.l1**2 + p.lc2**2) + p.I1 + p.I2
        return a, p.m2 * p.l1 * p.lc2, p.m2 * p.lc2**2 + p.I2, p.m1 * p.lc1 + p.m2 * p.l1, p.m2 * p.lc2  # fmt: skip

    for fn in (torque_dq, torque_dv, regressor, base_parameters):
        monkeypatch.setattr(formulas, fn.__name__, fn, raising=False)
    names = ["torque_dq", "torque_dv", "formulas_regressor"]
    for pr in symbolic.prove(names):
        assert pr.ok, pr
    # ... and each fails when one term changes.
    for name in ("torque_dq", "torque_dv"):
        monkeypatch.setattr(formulas, name, broken(name))
    right = regressor

    def wrong_regressor(p, t, dq, ddq):
        row1, row2 = right(p, t, dq, ddq)
        return (row1[0], row1[1], row1[2], p.g * t.c1, row1[4]), row2  # cos for sin in g1

    monkeypatch.setattr(formulas, "regressor", wrong_regressor)
    assert [pr.ok for pr in symbolic.prove(names)] == [False, False, False]


# --- numbers: the lambdified derivation against the analytic face --------------------------------


def lambdified(d, matrix, args):
    funcs = [sp.lambdify(args, e, "numpy") for e in matrix]

    def evaluate(*values):
        shape = np.broadcast(*values).shape
        out = np.stack([np.broadcast_to(np.asarray(f(*values), float), shape) for f in funcs], -1)
        return out.reshape(*shape, *matrix.shape)

    return evaluate


@pytest.mark.parametrize("arm", ["book", "variant"])
def test_lambdified_equals_the_analytic_face(d, arm):
    params = PelicanParams() if arm == "book" else PelicanParams(**VARIANT)
    rng = np.random.default_rng(15)
    q = rng.uniform(-math.pi, math.pi, (200, 2))
    dq = rng.uniform(-3.0, 3.0, (200, 2))
    syms = [getattr(d.p, n) for n in symbolic.PARAMETERS]
    vals = [getattr(params, n) for n in symbolic.PARAMETERS]
    args = [*d.q, *d.dq, *syms]
    cols = [q[:, 0], q[:, 1], dq[:, 0], dq[:, 1], *vals]
    M = lambdified(d, d.M, args)(*cols)
    C = lambdified(d, d.C, args)(*cols)
    g = lambdified(d, d.g, args)(*cols)[..., 0]
    assert np.abs(M - analytic.inertia(q, params=params)).max() < 1e-13
    assert np.abs(C - analytic.coriolis(q, dq, params=params)).max() < 1e-13
    assert np.abs(g - analytic.gravity(q, params=params)).max() < 1e-13


# --- output, the verify section, the optional extra ---------------------------------------------


def test_latex():
    text = symbolic.latex()
    lines = text.splitlines()
    assert [line.split(" = ")[0] for line in lines] == ["M(q)", r"C(q, \dot{q})", "g(q)"]
    assert r"l_{c2}" in text and r"\cos{\left(q_{2} \right)}" in text and r"\dot{q}_{1}" in text
    assert symbolic.latex("theta").startswith(r"\theta = ")
    assert len(symbolic.latex(("tau", "C1", "C2", "Y", "dtau_dq", "K1", "U2")).splitlines()) == 7
    assert symbolic.latex(symbolic.derive().M[1, 1]) == r"I_{2} + l_{c2}^{2} m_{2}"
    with pytest.raises(PelicanError, match="unknown"):
        symbolic.latex("Q")


def test_derived_section():
    from pelican_pin.report import Check

    checks, extras = symbolic.derived_section(None, 10, 0)
    assert checks and all(isinstance(c, Check) and c.section == "derived" for c in checks)
    assert all(c.ok for c in checks), [c for c in checks if not c.ok]
    info = extras["derived"]
    assert info["proven"] == info["proofs"] == len(checks)
    assert "proven equal to the Euler-Lagrange derivation" in info["statement"]
    assert len(info["base_parameters"]) == 5


def test_derived_section_reports_a_failure(monkeypatch):
    monkeypatch.setattr(formulas, "gravity", broken("gravity"))
    checks, extras = symbolic.derived_section()
    bad = [c for c in checks if not c.ok]
    assert [c.name for c in bad][:1] == ["formulas.gravity = g(q) = ∂U/∂q"]
    assert bad[0].max_error == 1  # one entry (g1) not equal
    assert "NOT" in extras["derived"]["statement"]


def test_missing_sympy_is_a_pelican_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "sympy", None)  # import sympy now raises ImportError
    for call in (symbolic.derive, symbolic.prove, symbolic.latex):
        with pytest.raises(PelicanError, match=r"pip install 'pelican-pin\[symbolic\]'"):
            call()
    checks, extras = symbolic.derived_section()
    assert checks == [] and "pelican-pin[symbolic]" in extras["derived"]["skipped"]


def test_unknown_proof_name():
    with pytest.raises(PelicanError, match="no proof named"):
        symbolic.prove(["nonsense"])


def test_import_does_not_load_sympy():
    code = (
        "import sys, pelican_pin, pelican_pin.symbolic, pelican_pin.formulas\n"
        "assert 'sympy' not in sys.modules, 'sympy imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)


def test_timing_of_the_whole_derivation_and_proofs():
    # In a fresh interpreter: importing sympy, the derivation and every proof; printed only.
    code = (
        "import time\n"
        "start = time.perf_counter()\n"
        "from pelican_pin import symbolic\n"
        "symbolic.derive()\n"
        "derived = time.perf_counter() - start\n"
        "proofs = symbolic.prove()\n"
        "total = time.perf_counter() - start\n"
        "assert all(pr.ok for pr in proofs)\n"
        "print(f'import + derive {derived:.2f} s, + {len(proofs)} proofs {total:.2f} s')\n"
    )
    run = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    print("\nsymbolic:", run.stdout.strip())
