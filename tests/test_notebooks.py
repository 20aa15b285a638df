"""Every notebook in notebooks/ is stored without outputs and runs top to bottom.

Each notebook asserts what it shows (agreements below tolerance, limits respected, ...), so a
notebook that runs without error has also checked its claims. Notebooks execute with nbclient
in a fresh kernel of this interpreter (a kernel spec of its own: a user's ``python3`` spec may
name another Python), with notebooks/ as working directory.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import nbformat
import psutil
import pytest

NOTEBOOK_DIR = Path(__file__).resolve().parent.parent / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
TOUR = (
    "01-kinematics",
    "02-dynamics",
    "03-properties",
    "04-reference-trajectory",
    "05-meshcat",
)
CELL_TIMEOUT = 300  # s per cell: generous for a loaded 2-core machine; cells take ~1 s


def test_the_tour_is_there():
    names = {p.stem for p in NOTEBOOKS}
    missing = [n for n in TOUR if n not in names]
    assert not missing, f"notebooks missing from {NOTEBOOK_DIR}: {missing}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_stored_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code, f"{path.name} has no code cells"
    dirty = [
        i
        for i, c in enumerate(nb.cells)
        if c.cell_type == "code" and (c.outputs or c.execution_count is not None)
    ]
    assert not dirty, f"{path.name}: cells {dirty} hold outputs or execution counts; clear them"
    assert any("assert" in c.source for c in code), f"{path.name} asserts nothing"


def _kernel_children() -> set[int]:
    return {p.pid for p in psutil.Process().children(recursive=True)}


def _meshcat_servers() -> set[int]:
    """Every meshcat server of the package on the machine, whoever its parent: a server that
    outlives its kernel is re-parented to init (its own session, as viz.server starts it), out
    of reach of the children of this process. The live servers of the suite's other workers
    (pytest -n: this process's siblings and their children) are theirs, not a notebook's."""
    others = _other_workers()
    found = set()
    for proc in psutil.process_iter(["cmdline"]):
        if any("_serve_loopback" in part for part in proc.info["cmdline"] or ()):
            try:
                if not others & {p.pid for p in proc.parents()}:
                    found.add(proc.pid)
            except psutil.NoSuchProcess:
                pass
    return found


def _other_workers() -> set[int]:
    """The pids of the other pytest-xdist workers of this run (none when run alone)."""
    if not os.environ.get("PYTEST_XDIST_WORKER"):
        return set()
    me = psutil.Process()
    return {p.pid for p in me.parent().children() if p.pid != me.pid}


def _servers_left(before: set[int], grace: float = 5.0) -> list[int]:
    """The servers started since ``before`` still running after ``grace`` s (a server whose
    parent is gone stops itself within about 0.5 s: its watchdog)."""
    deadline = time.monotonic() + grace
    while (left := sorted(_meshcat_servers() - before)) and time.monotonic() < deadline:
        time.sleep(0.1)
    return left


def _kernel(folder: Path):
    """A kernel manager whose only spec runs ``sys.executable``: this test's interpreter."""
    from jupyter_client import KernelManager
    from jupyter_client.kernelspec import KernelSpecManager

    spec = folder / "pelican-pin"
    spec.mkdir()
    argv = [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"]
    spec.joinpath("kernel.json").write_text(
        json.dumps({"argv": argv, "display_name": "pelican-pin tests", "language": "python"})
    )
    specs = KernelSpecManager(kernel_dirs=[str(folder)], ensure_native_kernel=False)
    return KernelManager(kernel_name="pelican-pin", kernel_spec_manager=specs)


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_executes_top_to_bottom(path, tmp_path):
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError

    before, servers = _kernel_children(), _meshcat_servers()
    nb = nbformat.read(path, as_version=4)
    # first, a cell that proves which Python runs the notebook
    nb.cells.insert(
        0, nbformat.v4.new_code_cell(f"import sys\nassert sys.executable == {sys.executable!r}")
    )
    km = _kernel(tmp_path)
    client = NotebookClient(
        nb, timeout=CELL_TIMEOUT, km=km, resources={"metadata": {"path": str(NOTEBOOK_DIR)}}
    )
    try:
        client.execute()
    except CellExecutionError as exc:
        pytest.fail(f"{path.name} failed:\n{exc}", pytrace=False)
    finally:
        if km.has_kernel:  # (a kernel manager given to nbclient is not shut down by it)
            km.shutdown_kernel()
    # The kernel is shut down; nothing it started (a meshcat server, ...) remains.
    left = [
        p
        for p in psutil.Process().children(recursive=True)
        if p.pid not in before and p.status() != psutil.STATUS_ZOMBIE
    ]
    assert not left, f"{path.name} left processes running: {[p.cmdline() for p in left]}"
    assert not _servers_left(servers), f"{path.name} left a meshcat server running"
