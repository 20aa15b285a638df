"""Text tables of the properties: Table 5.2 beside the recomputed and the tight constants."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["bounds_table"]

_LABELS = {
    "lambda_max": "λMax{M}",
    "lambda_min": "λMin{M}",
    "kM": "kM",
    "kC1": "kC1",
    "kC2": "kC2",
    "kg": "kg",
}

_HEADER = (
    "constant",
    "unit",
    "book",
    "recomputed",
    "tight",
    "tight/recomputed",
    "worst recomputed",
    "worst tight",
)


def _fmt(x: float | None, spec: str = ".6g") -> str:
    return "-" if x is None else format(x, spec)


def bounds_table(table: Mapping[str, Mapping[str, Any]]) -> str:
    """Table 5.2 side by side, as plain text, from the ``"bounds"`` JSON of the verify section
    (:func:`pelican_pin.verify.properties.verify_section`).

    Columns: the book's printed value, the Table 4.1 formula recomputed, the tight constant,
    tight / recomputed, and the worst LHS/RHS on the random pairs for the recomputed and tight
    values.
    """
    rows = [_HEADER]
    for name, e in table.items():
        w = e.get("worst_ratio_random", {})
        rows.append(
            (
                _LABELS.get(name, name),
                e.get("unit", ""),
                _fmt(e.get("book"), "g"),
                _fmt(e.get("recomputed")),
                _fmt(e.get("tight")),
                _fmt(e.get("ratio"), ".3f"),
                _fmt(w.get("book"), ".4f"),
                _fmt(w.get("tight"), ".9f"),
            )
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(_HEADER))]
    lines = ["  ".join(v.ljust(n) for v, n in zip(r, widths)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * n for n in widths))
    pairs = next((e.get("pairs") for e in table.values() if e.get("pairs")), None)
    if pairs:
        lines.append(f"worst = max LHS/RHS of the Chapter 4 inequality over {pairs} seeded pairs")
    return "\n".join(lines)
