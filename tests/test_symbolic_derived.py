"""verify's "derived" section (pelican_pin.verify.derived): the symbolic proofs as checks."""

import functools
import sys

import pytest

from pelican_pin import formulas
from pelican_pin.verify.derived import derived_section

sp = pytest.importorskip("sympy")
from pelican_pin import symbolic  # noqa: E402


def broken(name):
    """formulas.<name> with ``b sin q1`` added to the first entry of its result."""
    original = getattr(formulas, name)

    @functools.wraps(original)
    def wrapper(k, t, *rest):
        out = original(k, t, *rest)
        return (out[0] + k.b * t.s1, *out[1:])

    return wrapper


def test_derived_section():
    from pelican_pin.report import Check

    checks, extras = derived_section(None, 10, 0)
    assert checks and all(isinstance(c, Check) and c.section == "derived" for c in checks)
    assert all(c.ok for c in checks), [c for c in checks if not c.ok]
    info = extras["derived"]
    assert info["proven"] == info["proofs"] == len(checks)
    assert "proven equal to the Euler-Lagrange derivation" in info["statement"]
    assert len(info["base_parameters"]) == 5
    assert info["not_covered"] == [], "formulas without a proof in symbolic/proofs.py"
    assert info["left"] == list(symbolic.SLOW_PROOFS)
    assert "by the test suite or --all-proofs" in info["statement"]


def test_derived_section_reports_a_failure(monkeypatch):
    monkeypatch.setattr(formulas, "gravity", broken("gravity"))
    checks, extras = derived_section()
    bad = [c for c in checks if not c.ok]
    assert [c.name for c in bad][:1] == ["formulas.gravity = g(q) = ∂U/∂q"]
    assert bad[0].max_error == 1  # one entry (g1) not equal
    assert "NOT" in extras["derived"]["statement"]


def test_the_slow_proofs_are_read_at_the_call(monkeypatch):
    slow = (*symbolic.SLOW_PROOFS, "torque", "no such proof")
    monkeypatch.setattr(symbolic, "SLOW_PROOFS", slow)
    checks, extras = derived_section()
    assert extras["derived"]["left"] == [*slow[:-1]]
    assert not any(c.name.startswith("formulas.torque = ") for c in checks)
    # with slow=True every proof is asked for (recorded here, not run: they take seconds)
    asked = []
    monkeypatch.setattr(symbolic, "prove", lambda names: asked.extend(names) or [])
    checks, extras = derived_section(slow=True)
    assert extras["derived"]["left"] == [] and checks == []
    assert asked == symbolic.proofs.proof_names()


def test_without_sympy_the_section_is_skipped_saying_why(monkeypatch):
    monkeypatch.setitem(sys.modules, "sympy", None)  # import sympy now raises ImportError
    checks, extras = derived_section()
    assert checks == [] and "pelican-pin[symbolic]" in extras["derived"]["skipped"]
