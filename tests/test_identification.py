"""The identification package: its public names, and which layer it belongs to.

The parts are tested one file per module: test_identification_theta.py (θ and its physical
consistency), _excitation.py, _records.py, _estimate.py, and _cli.py (`pelican-pin identify`).
"""

import ast
from pathlib import Path

from pelican_pin import identification as I
from pelican_pin.identification import estimate, excitation, records, theta

PACKAGE = Path(I.__file__).parent


def test_the_public_names():
    assert sorted(I.__all__) == sorted(
        [
            "EXCITATION",
            "THETA_NAMES",
            "Consistency",
            "Excitation",
            "ExcitationPeaks",
            "Identification",
            "Record",
            "consistency",
            "design_excitation",
            "identify",
            "simulate_excitation",
            "witness",
        ]
    )
    homes = {
        "consistency": theta,
        "witness": theta,
        "Excitation": excitation,
        "design_excitation": excitation,
        "Record": records,
        "simulate_excitation": records,
        "identify": estimate,
        "Identification": estimate,
    }
    for name, module in homes.items():
        assert getattr(I, name) is getattr(module, name), name
        assert name in module.__all__, name
    assert not hasattr(I, "command")  # the printed report is pelican_pin.cli.identify's


def test_no_module_imports_argparse_or_matplotlib_and_each_is_short():
    for path in sorted(PACKAGE.glob("*.py")):
        text = path.read_text(encoding="utf-8")
        assert len(text.splitlines()) < 500, path.name
        for node in ast.walk(ast.parse(text)):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            assert not [n for n in names if n.split(".")[0] in ("argparse", "matplotlib")], (
                path.name,
                names,
            )
