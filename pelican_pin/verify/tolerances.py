"""How ``verify``'s tolerances, set for Table 5.1's arm, grow for another arm.

The registry's tolerances (:data:`pelican_pin.quantities.FACE_QUANTITIES`) and those of the
properties and trajectory sections are about 100 times the float64 rounding of the book's arm.
On another arm the rounding grows with the magnitudes that enter each quantity, so a tolerance
is the book's times :func:`arm_factors`\\ ``(params)[kind]``, ``kind`` being the quantity's
``rounding``. Each factor is a ratio of this arm's magnitude to the book's, never below 1: a
tolerance is never tighter than the book's. With the ratios ``r_L`` (reach ``l1 + l2``),
``r_I`` (``λMax{M}``), ``r_C`` (``b = m2 l1 lc2``), ``r_G`` (``kg``), ``r_D = max(r_I, r_C,
r_G)``, ``r_inv`` (``1 / λMin{M}``), ``r_κ`` (``λMax / λMin``):

* ``length``: ``r_L``; ``area``: ``r_L²`` (``det J`` from products of Jacobian entries);
* ``angle``: ``(l1/l2 + l2/l1) / 2`` (IK divides ``r² - l1² - l2²`` by ``2 l1 l2``);
* ``dynamics``: ``r_D`` (Pinocchio's recursions sum inertial, Coriolis and gravity terms, and
  ``Ṁ`` subtracts ``∂g/∂q``);
* ``inverse``: ``r_inv r_κ`` (``M⁻¹`` loses ``κ`` ulps of its own size);
* ``acceleration``: ``r_inv r_κ max(1, r_D)`` (``q̈ = M⁻¹ (τ - n)``, the torques ``τ`` fixed);
* ``acceleration_slope``: that times ``max(1, r_inv r_D)`` (``∂q̈`` holds ``M⁻¹`` twice);
* ``regressor``: the ratio of ``g / l1`` (Pinocchio's column of ``b`` is divided by ``l1``);
* ``count``: 1.

Measured on 24 seeded random arms, every parameter up to 100 times Table 5.1's or a hundredth
of it, the faces differ by at most 1.5 % of these tolerances, and a 1 % change of any parameter
exceeds them more than 1,000 times (``tests/test_verify_tolerances.py``); on arms three decades
out, by at most 3 %. There ``M``'s rounding against ``kM`` sets how close the pairs of the
inequalities may be (:func:`pelican_pin.properties.check_bounds` keeps them 1e-5 rad apart),
and an arm on which it would exceed 10 % of a ratio is refused
(:data:`pelican_pin.properties.sampling.MAX_RATIO_TOLERANCE`).
"""

from __future__ import annotations

import math
from typing import get_args

from ..errors import PelicanError
from ..params import PELICAN, PelicanParams
from ..properties import RATIO_TOLERANCE, tight_bounds
from ..properties.sampling import ratio_tolerances
from ..quantities import FACE_QUANTITIES, Rounding

__all__ = ["MAX_CONDITION", "arm_factors", "ratio_factors", "tolerance"]

#: The largest ``λMax / λMin`` of ``M`` verify accepts: beyond it ``M⁻¹`` has no correct digit.
MAX_CONDITION = 1e14


def _sizes(p: PelicanParams) -> dict[str, float]:
    t = tight_bounds(params=p)
    return {
        "L": p.l1 + p.l2,
        "I": t.lambda_max,
        "C": p.m2 * p.l1 * p.lc2,
        "G": t.kg,
        "lmin": t.lambda_min,
        "kappa": t.lambda_max / t.lambda_min,
        "rho": p.l1 / p.l2 + p.l2 / p.l1,  # (2 for the book's l1 = l2)
        "R": p.g / p.l1,
    }


def _ratios(params: PelicanParams) -> dict[str, float]:
    book = _sizes(PELICAN)
    try:
        arm = _sizes(params)
        ratios = {k: arm[k] / book[k] for k in arm}
    except (ArithmeticError, ValueError):  # an overflow, or λMin{M} rounded to 0
        arm, ratios = {"kappa": math.inf}, {}
    # (r_G and g / l1 are 0 without gravity)
    finite = all(math.isfinite(r) and r >= 0.0 for r in ratios.values())
    if not finite or not arm["kappa"] < MAX_CONDITION:
        raise PelicanError(
            f"the arm {params!r} is beyond float64: its inertia matrix, Coriolis or gravity "
            "terms overflow or round to singular (cond(M) = λMax/λMin beyond "
            f"{MAX_CONDITION:g}), so no "
            "comparison of the faces can be trusted; give parameters within a few orders of "
            "magnitude of Table 5.1's"
        )
    return ratios


def arm_factors(params: PelicanParams) -> dict[Rounding, float]:
    """The factor (``>= 1``) of each kind of rounding for the arm ``params`` (all 1: Table 5.1)."""
    kinds: tuple[Rounding, ...] = get_args(Rounding)
    if params == PELICAN:
        return dict.fromkeys(kinds, 1.0)
    r = _ratios(params)
    dyn = max(r["I"], r["C"], r["G"])
    inv = 1.0 / r["lmin"]  # M⁻¹'s size: 1 / λMin{M}
    inverse = inv * r["kappa"]
    acceleration = inverse * max(1.0, dyn)
    raw: dict[Rounding, float] = {
        "length": r["L"],
        "area": r["L"] ** 2,
        "angle": r["rho"],
        "count": 1.0,
        "dynamics": dyn,
        "inverse": inverse,
        "acceleration": acceleration,
        "acceleration_slope": acceleration * max(1.0, inv * dyn),
        "regressor": r["R"],
    }
    return {k: max(1.0, raw[k]) for k in kinds}


def ratio_factors(params: PelicanParams) -> dict[str, float]:
    """The factor (``>= 1``) on :data:`~pelican_pin.properties.RATIO_TOLERANCE` per inequality:
    :func:`pelican_pin.properties.ratio_tolerances` (the one rule, which ``check_bounds`` uses
    too), for an arm float64 holds (else :class:`PelicanError`, as :func:`arm_factors`)."""
    if params != PELICAN:
        _ratios(params)  # refuses an arm beyond float64
    return {n: t / RATIO_TOLERANCE for n, t in ratio_tolerances(params).items()}


def tolerance(name: str, params: PelicanParams) -> float:
    """The registry's tolerance of the quantity ``name`` for the arm ``params``."""
    q = FACE_QUANTITIES[name]
    return q.tol * arm_factors(params)[q.rounding]
