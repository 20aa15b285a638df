"""pelican_pin.viz, the package: its short public API, and nothing heavy or command-line in it.

The modules have their own test files: test_viz_server.py, test_viz_viewer.py,
test_viz_framing.py, test_viz_page.py, test_viz_inputs.py, test_viz_shared.py,
test_viz_export.py, test_viz_screenshots.py; the commands, test_viz_cli.py.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pelican_pin
from pelican_pin import viz

PUBLIC = {
    "Camera",
    "Viewer",
    "animate",
    "export_html",
    "picture",
    "pose_at",
    "screenshot",
    "show",
    "shutdown",
}


def test_the_public_api_is_short_and_resolves():
    assert set(viz.__all__) == PUBLIC
    assert all(callable(getattr(viz, name)) for name in viz.__all__)
    assert pelican_pin.viz is viz


def test_importing_viz_stays_light():
    code = (
        "import sys, pelican_pin.viz, pelican_pin.cli.viz; "
        "heavy = [m for m in ('meshcat', 'pinocchio', 'zmq', 'tornado', 'matplotlib') "
        "if m in sys.modules]; print(','.join(heavy))"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert run.stdout.strip() == ""


def test_the_library_has_no_command_line_or_plots():
    """argparse and matplotlib belong to pelican_pin.cli; the viz modules import neither."""
    folder = Path(viz.__file__).parent
    for source in sorted(folder.glob("*.py")):
        for node in ast.walk(ast.parse(source.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            else:
                continue
            roots = {n.split(".")[0] for n in names}
            assert not roots & {"argparse", "matplotlib"}, (source.name, names)
