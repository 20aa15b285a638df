"""pelican_pin.viz.page: meshcat's static page with its commands in order, its panel hidden."""

from __future__ import annotations

import base64

import pytest
import umsgpack

from pelican_pin import PelicanError
from pelican_pin.viz.page import hide_controls, in_order
from viz_support import commands


def _meshcat_page(payloads: list[bytes]) -> str:
    """A page in meshcat's export form: one fetch per command."""
    fetches = "".join(
        f'fetch("data:application/octet-binary;base64,{base64.b64encode(p).decode()}")\n'
        "    .then(res => res.arrayBuffer())\n"
        "    .then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));\n"
        for p in payloads
    )
    return f"<script>var viewer = new MeshCat.Viewer(x);\n{fetches}</script>"


def test_commands_run_in_the_order_given():
    """meshcat's fetches settle in any order (in headless Chromium an 800 kB mesh was seen
    to land after a later placement); the page runs them synchronously, in order."""
    payloads = [umsgpack.packb({"type": "set_transform", "k": k}) for k in range(5)]
    page = in_order(_meshcat_page(payloads))
    assert "fetch(" not in page and page.count("function pelicanCommand(") == 1
    assert [c["k"] for c in commands(page)] == list(range(5))
    assert page.index("function pelicanCommand(") < page.index('pelicanCommand("')
    assert in_order("<p>no commands</p>") == "<p>no commands</p>"
    other = _meshcat_page(payloads[:1]).replace("res.arrayBuffer()", "res.blob()")
    with pytest.raises(PelicanError, match="command fetches of an unknown form"):
        in_order(other)


def test_hide_controls_once_and_before_the_head_ends():
    style = ".dg { display: none !important; }"
    assert hide_controls(hide_controls("<head></head>")).count(style) == 1
    assert hide_controls("<head></head>").index(style) < hide_controls("<head></head>").index(
        "</head>"
    )
    assert hide_controls("<p>no head</p>").startswith(f"<style>{style}</style>")
