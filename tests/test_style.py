"""The code stays formatted, lint-clean and type-checked (ruff and mypy, configured in
pyproject.toml), and ships its type information (``py.typed``)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def _ruff() -> list[str]:
    exe = Path(sys.executable).with_name("ruff")
    if exe.exists():
        return [str(exe)]
    found = shutil.which("ruff")
    if found is None:
        pytest.skip("ruff is not installed (it comes with the 'dev' extra)")
    return [found]


@pytest.mark.parametrize("args", [["check", "."], ["format", "--check", "."]])
def test_ruff(args):
    run = subprocess.run([*_ruff(), *args], cwd=REPO, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


def test_mypy_finds_no_type_errors():
    exe = Path(sys.executable).with_name("mypy")
    if not exe.exists():
        pytest.skip("mypy is not installed (it comes with the 'dev' extra)")
    run = subprocess.run([str(exe)], cwd=REPO, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


def test_the_package_says_it_is_typed():
    assert (REPO / "pelican_pin" / "py.typed").is_file()


def _library_modules():
    """Every module of the package but the command line (``pelican_pin/cli/``)."""
    package = REPO / "pelican_pin"
    return [p for p in sorted(package.rglob("*.py")) if "cli" not in p.relative_to(package).parts]


def test_library_modules_never_import_argparse_or_matplotlib():
    import ast

    offenders = []
    for path in _library_modules():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            for name in names:
                if name.split(".")[0] in ("argparse", "matplotlib"):
                    offenders.append(f"{path.relative_to(REPO)}:{node.lineno} imports {name}")
    assert not offenders, offenders


def test_library_modules_never_print():
    """Below the command line nothing prints: results are returned, messages logged.

    The one exception is the meshcat server's own process (``viz/server.py``), whose stdout is
    how it tells its parent the URLs it bound."""
    import ast

    offenders = []
    for path in _library_modules():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "print":
                offenders.append(f"{path.relative_to(REPO)}:{node.lineno}")
    assert offenders == [
        "pelican_pin/viz/server.py:66",
        "pelican_pin/viz/server.py:67",
    ], offenders


def test_every_module_is_short_enough_to_read_in_one_sitting():
    long = {}
    for path in sorted((REPO / "pelican_pin").rglob("*.py")):
        lines = len(path.read_text(encoding="utf-8").splitlines())
        if lines > 500:
            long[str(path.relative_to(REPO))] = lines
    assert not long, long
