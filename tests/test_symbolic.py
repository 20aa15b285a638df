"""The symbolic face as a package (pelican_pin.symbolic): its API, the optional extra, the time.

The derivation, the proofs and the LaTeX output are tested in test_symbolic_derivation.py,
test_symbolic_proofs.py and test_symbolic_latex.py; the exact algebra they share in
test_symbolic_algebra.py; verify's "derived" section in test_symbolic_derived.py.
"""

import subprocess
import sys

import pytest

from pelican_pin import PelicanError

sp = pytest.importorskip("sympy")
from pelican_pin import symbolic  # noqa: E402


def test_public_api():
    assert symbolic.__all__ == [
        "PARAMETERS", "SLOW_PROOFS", "Derivation", "Proof", "derive", "latex", "prove",
    ]  # fmt: skip
    assert symbolic.PARAMETERS == ("l1", "l2", "lc1", "lc2", "m1", "m2", "I1", "I2", "g")
    assert symbolic.SLOW_PROOFS == ("forward_dynamics_dq", "state_derivative_dx")
    assert isinstance(symbolic.derive(), symbolic.Derivation)
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        symbolic.nonsense


def test_missing_sympy_is_a_pelican_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "sympy", None)  # import sympy now raises ImportError
    for call in (symbolic.derive, symbolic.prove, symbolic.latex):
        with pytest.raises(PelicanError, match=r"pip install 'pelican-pin\[symbolic\]'"):
            call()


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
