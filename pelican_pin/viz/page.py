"""meshcat's static page, rewritten: drawing commands run in order, the control panel hidden.

meshcat's static page hands each drawing command to the viewer through its own
``fetch("data:...")``; those promises settle in any order (a short command can overtake a mesh
of 800 kB), so a later placement could land before an earlier one, or an animation's keyframes
before the pose they replace. :func:`in_order` runs them synchronously instead.
"""

from __future__ import annotations

import re

from ..errors import PelicanError

__all__ = ["hide_controls", "in_order"]

_FETCHED_COMMAND = re.compile(
    r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)\s*'
    r"\.then\(res => res\.arrayBuffer\(\)\)\s*"
    r"\.then\(buffer => viewer\.handle_command_bytearray\(new Uint8Array\(buffer\)\)\);"
)
_IN_ORDER_JS = """function pelicanCommand(b64) {  // one drawing command, now, in page order
    const text = atob(b64);
    const bytes = new Uint8Array(text.length);
    for (let i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
    viewer.handle_command_bytearray(bytes);
}
"""
#: CSS that hides meshcat's control panel (a dat.GUI panel, the "Open Controls" bar).
_HIDE_CONTROLS = "<style>.dg { display: none !important; }</style>"


def in_order(page: str) -> str:
    """meshcat's static ``page`` with its drawing commands run synchronously, in order.

    Each ``fetch`` of a command becomes a call that decodes it and hands it to the viewer at
    once. Raises :class:`PelicanError` if the page holds command fetches of another form (a
    meshcat whose export this does not know).
    """
    found = list(_FETCHED_COMMAND.finditer(page))
    if page.count('fetch("data:application/octet-binary') != len(found):
        raise PelicanError("meshcat's static page has command fetches of an unknown form")
    if not found:
        return page
    first = found[0].start()
    page = page[:first] + _IN_ORDER_JS + page[first:]
    return _FETCHED_COMMAND.sub(lambda m: f'pelicanCommand("{m.group(1)}");', page)


def hide_controls(page: str) -> str:
    """A static ``page`` with meshcat's control panel (the "Open Controls" bar) hidden."""
    if _HIDE_CONTROLS in page:
        return page
    head = page.find("</head>")
    if head < 0:
        return _HIDE_CONTROLS + page
    return page[:head] + _HIDE_CONTROLS + page[head:]
