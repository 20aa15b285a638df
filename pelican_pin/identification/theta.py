"""The base parameters θ: their names, physical consistency, and an arm that has them.

Positive ``m1, m2, lc1, lc2, I1, I2, l1`` with ``lc1 <= l1`` produce a given
``θ = [a, b, d, θ4, θ5]`` if and only if ``θ5 > 0``, ``b > 0``, ``d > 0``, ``b² < d (a - d)``
and ``b θ5 < d θ4`` (the proof is in :mod:`pelican_pin.identification`). :func:`consistency`
checks them; :func:`witness` builds one such arm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._numbers import finite_float
from .._validate import as_float_array
from ..errors import PelicanError
from ..params import STANDARD_GRAVITY, PelicanParams

__all__ = ["THETA_NAMES", "THETA_UNITS", "Consistency", "consistency", "witness"]

#: Names and units of the components of θ.
THETA_NAMES = ("a", "b", "d", "m1 lc1 + m2 l1", "m2 lc2")
THETA_UNITS = ("kg m²", "kg m²", "kg m²", "kg m", "kg m")


@dataclass(frozen=True)
class Consistency:
    """Whether positive masses, lengths and inertias produce θ (see the module text).

    ``margins`` holds each condition as a relative margin, positive when it holds (e.g.
    ``1 - b²/(d (a - d))``); ``implied_l1 = b/θ5`` is the link length the dynamics imply.
    """

    ok: bool
    margins: dict[str, float]
    implied_l1: float

    def verdict(self) -> str:
        """``"physically consistent"``, or ``"NOT physically consistent (fails: ...)"``."""
        if self.ok:
            return "physically consistent"
        failed = [k for k, v in self.margins.items() if not v > 0]
        return "NOT physically consistent" + (f" (fails: {', '.join(failed)})" if failed else "")

    def __str__(self) -> str:
        return f"{self.verdict()}; implied l1 = b/θ5 = {self.implied_l1:.6g} m"


def as_theta(theta: Any) -> np.ndarray:
    """``theta`` checked: the 5 finite base parameters ``[a, b, d, θ4, θ5]``, float64."""
    th = as_float_array("theta", theta)
    if th.shape != (5,):
        raise PelicanError(
            f"theta must be the 5 base parameters {list(THETA_NAMES)}, got shape {th.shape}"
        )
    return th


def as_gravity(g: Any, *, zero_ok: bool = False) -> float:
    """``g`` checked: a finite real number of m/s², > 0 (>= 0 with ``zero_ok``); bools and
    strings are refused, not converted."""
    x = finite_float(g)
    if x is None or not (x >= 0 if zero_ok else x > 0):
        bound = ">= 0 (0: no gravity)" if zero_ok else "> 0"
        raise PelicanError(f"g must be a finite number {bound} (gravity, m/s²), got {g!r}")
    return x


def as_length(l2: Any) -> float | None:
    """``l2`` checked: None or a finite real length > 0 (m); bools and strings refused."""
    if l2 is None:
        return None
    x = finite_float(l2)
    if x is None or not x > 0:
        raise PelicanError(f"l2 must be a length > 0 (m) or None, got {l2!r}")
    return x


def gravity_arm(g: float) -> PelicanParams:
    """An arm with gravity ``g``: the regressor reads nothing else of its parameters."""
    return PelicanParams(g=float(g))


def _interval(th: np.ndarray, l2: float | None) -> tuple[float, float, float]:
    """``(l1, lo, hi)``: the implied ``l1`` and the open interval of feasible ``m2``."""
    a, b, d, t4, t5 = th
    l1 = b / t5 if t5 != 0 else math.inf
    lo = t5 * t5 / d if d > 0 else math.inf
    if l2 is not None:
        lo = max(lo, t5 / l2)
    hi = min(t4 / l1, (a - d) / l1**2) if 0 < l1 < math.inf else -math.inf
    return l1, lo, hi


def consistency(theta: Any, *, l2: float | None = None) -> Consistency:
    """Check the conditions of the module text on ``θ = [a, b, d, θ4, θ5]``.

    ``l2`` (m), if given, adds ``lc2 <= l2`` (the centre of mass on link 2).
    """
    th = as_theta(theta)
    l2 = as_length(l2)
    a, b, d, t4, t5 = th
    with np.errstate(divide="ignore", invalid="ignore"):
        margins = {
            "m2 lc2 > 0": 1.0 if t5 > 0 else -1.0,
            "m2 l1 lc2 > 0": 1.0 if b > 0 else -1.0,
            "m2 lc2² + I2 > 0": 1.0 if d > 0 else -1.0,
            "b² < d (a - d)": float(1 - b * b / (d * (a - d))) if d * (a - d) > 0 else -1.0,
            "b θ5 < d θ4": float(1 - b * t5 / (d * t4)) if d * t4 > 0 else -1.0,
        }
    l1, lo, hi = _interval(th, l2)
    if l2 is not None:
        margins["lc2 <= l2"] = float(1 - lo / hi) if hi > 0 and lo < math.inf else -1.0
    ok = all(v > 0 for v in margins.values()) and lo < hi
    return Consistency(bool(ok), margins, float(l1))


def witness(theta: Any, *, g: float = STANDARD_GRAVITY, l2: float | None = None) -> PelicanParams:
    """An arm (positive masses, lengths, inertias) whose base parameters are ``theta``.

    ``m2`` is the geometric mean of its feasible interval, ``lc1`` half the largest value that
    keeps ``I1 > 0`` and ``lc1 <= l1``; ``l2`` defaults to ``max(l1, lc2)`` (it does not enter
    the dynamics); ``g`` (m/s², 0: none) is the arm's gravity, which θ does not hold. Raises
    :class:`PelicanError` when θ is not physically consistent.
    """
    g = as_gravity(g, zero_ok=True)
    check = consistency(theta, l2=l2)
    if not check.ok:
        raise PelicanError(f"no arm has these base parameters: theta is {check}")
    th = as_theta(theta)
    a, _, d, t4, t5 = th
    l1, lo, hi = _interval(th, l2)
    m2 = math.sqrt(lo * hi)
    lc2 = t5 / m2
    mu1 = t4 - m2 * l1  # m1 lc1
    zz1 = a - d - m2 * l1 * l1  # m1 lc1² + I1
    lc1 = min(l1, zz1 / mu1) / 2
    return PelicanParams(
        l1=l1,
        l2=l2 if l2 is not None else max(l1, lc2),
        lc1=lc1,
        lc2=lc2,
        m1=mu1 / lc1,
        m2=m2,
        I1=zz1 - mu1 * lc1,
        I2=d - m2 * lc2 * lc2,
        g=g,
    )
