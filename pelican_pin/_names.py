"""One "did you mean" for every lookup of a name: a parameter, a quantity, a controller, ..."""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = ["did_you_mean"]


def did_you_mean(name: object, known: Iterable[str]) -> str:
    """`` (did you mean 'M'?)`` for the known name closest to ``name``, or ``""``.

    The same name in another case comes first (``m`` → ``M``), then difflib's closest match
    (ratio ≥ 0.5); anything not a string has no suggestion.
    """
    if not isinstance(name, str):
        return ""
    known = list(known)
    same = [k for k in known if k.lower() == name.lower()]
    match = same or difflib.get_close_matches(name, known, n=1, cutoff=0.5)
    return f" (did you mean {match[0]!r}?)" if match else ""
