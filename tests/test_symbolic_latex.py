"""LaTeX of the derived model (pelican_pin.symbolic.latex), as ``pelican-pin latex`` writes it."""

import pytest

from pelican_pin import PelicanError

sp = pytest.importorskip("sympy")
from pelican_pin import symbolic  # noqa: E402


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
    with pytest.raises(PelicanError, match=r"^latex: unknown \['m'\] \(did you mean 'M'\?\)"):
        symbolic.latex("m")


def test_latex_takes_names_and_sympy_objects_in_a_list_or_tuple():
    d = symbolic.derive()
    lines = symbolic.latex(["g", d.M[1, 1], sp.Matrix(d.M)]).splitlines()
    assert lines[0].startswith("g(q) = ")
    assert lines[1] == r"I_{2} + l_{c2}^{2} m_{2}"
    assert lines[2] == symbolic.latex(d.M) == symbolic.latex("M").split(" = ", 1)[1]


@pytest.mark.parametrize(
    "what",
    [["M", 3], ("M", None), {"M"}, None, 3, 2.5, [], (), ["M", ["C"]], {"M": 1}, ["M", "Q"]],
    ids=repr,
)
def test_latex_refuses_what_it_does_not_document(what):
    # Before: ["M", 3] wrote a line "3", {"M"} a LaTeX set, None "\text{None}".
    with pytest.raises(PelicanError, match=r"latex: .*'Mdot'.*a sympy expression or matrix"):
        symbolic.latex(what)


def test_the_tip_is_the_book_s_phi():
    """The chapter writes the direct kinematics ϕ(q1, q2) (U+03D5, TeX's \\phi), not φ."""
    assert r"\phi(q) = " in symbolic.latex("tip") and r"\varphi" not in symbolic.latex("tip")


def test_the_command_names_only_the_names_a_command_takes(capsys):
    """`pelican-pin latex Mx` offered "a sympy expression or matrix, or a non-empty list or
    tuple of them", which no command line can give."""
    from pelican_pin.cli import main

    assert main(["latex", "Mx"]) == 2
    err = capsys.readouterr().err
    assert "unknown ['Mx'] (did you mean 'M'?); choose names from ['com1'," in err
    assert "sympy" not in err and "latex: unknown" not in err


def test_each_vocabulary_names_the_other_s_word():
    """``prove("M")`` and ``latex("inertia")`` said only "unknown": the book's symbols are
    latex's names, the faces' quantities the proofs' (PROOF_OF maps one to the other)."""
    from pelican_pin.symbolic.latex import NAMES, PROOF_OF
    from pelican_pin.symbolic.proofs import proof_names

    assert set(PROOF_OF) <= set(NAMES) and set(PROOF_OF.values()) <= set(proof_names())
    assert (
        PROOF_OF["M"] == "inertia" and PROOF_OF["tau"] == "torque" and PROOF_OF["Y"] == "regressor"
    )
    with pytest.raises(PelicanError, match=r"^no proof named \['M'\] \('M' is 'inertia' here\);"):
        symbolic.prove("M")
    with pytest.raises(PelicanError, match=r"unknown \['inertia'\] \('inertia' is 'M' here\);"):
        symbolic.latex(["inertia"])
    with pytest.raises(PelicanError, match=r"unknown \['nope'\]; choose"):  # no hint to give
        symbolic.latex("nope")
