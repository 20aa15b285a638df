"""The public API of pelican_pin.properties and the layering of its modules."""

import ast
from pathlib import Path

import pelican_pin
from pelican_pin import properties as P

PACKAGE = Path(pelican_pin.__file__).parent / "properties"

PUBLIC = {
    "BOOK_TABLE_5_2",
    "RATIO_TOLERANCE",
    "Bounds",
    "BoundsCheck",
    "ExerciseWitness",
    "TightBounds",
    "attaining_pairs",
    "bounds",
    "check_bounds",
    "check_bounds_many",
    "christoffel_identity_residual",
    "exercise_product_residual",
    "exercise_quadratic_form",
    "exercise_witness",
    "inequality_ratios",
    "search_bounds",
    "skew_residual",
    "tight_bounds",
}


def test_all_is_the_public_api():
    assert set(P.__all__) == PUBLIC
    assert len(P.__all__) == len(PUBLIC)
    for name in P.__all__:
        assert getattr(P, name) is not None
    assert "verify_section" not in P.__all__ and "bounds_table" not in P.__all__


def test_lazy_attribute_of_the_package():
    assert pelican_pin.properties is P


def _imports(path):
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            yield ("." * node.level) + (node.module or "")


def test_library_modules_stay_below_verify_and_the_command_line():
    files = sorted(PACKAGE.glob("*.py"))
    assert {f.name for f in files} >= {
        "__init__.py",
        "identities.py",
        "constants.py",
        "sampling.py",
    }
    for path in files:
        for name in _imports(path):
            top = name.lstrip(".").split(".")[0]
            assert top not in {"argparse", "matplotlib", "report", "verify", "cli"}, (path, name)
        assert len(path.read_text(encoding="utf-8").splitlines()) < 500, path
