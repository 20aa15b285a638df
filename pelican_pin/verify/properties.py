"""The ``properties`` section of ``pelican-pin verify``: skew-symmetry, the exercise, Table 5.2.

:func:`verify_section` turns the results of :mod:`pelican_pin.properties` into named checks
(:class:`pelican_pin.report.Check`) with their tolerances and reasons, plus the JSON sections
``bounds``, ``skew`` and ``exercise`` (``bounds`` is what
:func:`pelican_pin.cli.properties.bounds_table` prints).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .._validate import count, params_or_book
from ..face import Array, Face, as_face
from ..params import PelicanParams
from ..properties import (
    BOOK_TABLE_5_2,
    RATIO_TOLERANCE,
    check_bounds_many,
    christoffel_identity_residual,
    exercise_product_residual,
    exercise_quadratic_form,
    exercise_witness,
    skew_residual,
    tight_bounds,
)
from ..properties import bounds as book_bounds
from ..report import Check
from .tolerances import arm_factors, ratio_factors

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["SectionResult", "verify_section"]

_SECTION = "properties"

# Ṁ and C are ~m2 l1 lc2 |q̇| ≈ 0.1 here; float64 rounding is ~1e-17 and Pinocchio's
# recursive algorithms (Ṁ from the RNEA derivatives) reach ~3e-14. 1e-11 leaves room and
# still fails any wrong term, which would be ~1e-2.
_TOL_IDENTITY = 1e-11
# q̇ᵀ(½Ṁ - C_ex)q̇ is a sum of terms ~b |q̇|³ <= 0.012 · (2π√2)³ ≈ 8: rounding ~1e-14.
_TOL_QUADRATIC_FORM = 1e-10
# Both grow with the arm's dynamics factor, the ratios' tolerance with their own factors
# (:mod:`pelican_pin.verify.tolerances`); for Table 5.1 every factor is 1.


class SectionResult(NamedTuple):
    """The checks of a verify section and the JSON sections it adds to the report."""

    checks: list[Check]
    extra: dict[str, Any]


def _skew(faces: dict[str, Face], q: Array, dq: Array, params: PelicanParams) -> SectionResult:
    samples = len(q)
    tol = _TOL_IDENTITY * arm_factors(params)["dynamics"]
    checks: list[Check] = []
    skew: dict[str, Any] = {"states": samples}
    for name, f in faces.items():
        s = float(np.abs(skew_residual(q, dq, face=f)).max())
        i = float(np.abs(christoffel_identity_residual(q, dq, face=f)).max())
        skew[f"{name}_max_residual"] = s
        skew[f"{name}_identity_max_residual"] = i
        checks.append(
            Check.of(f"Ṁ - 2C skew-symmetric ({name})", s, tol, _SECTION, f"{samples} states")
        )
        checks.append(Check.of(f"Ṁ = C + Cᵀ ({name})", i, tol, _SECTION, f"{samples} states"))
    return SectionResult(checks, skew)


def _exercise(faces: dict[str, Face], q: Array, dq: Array, params: PelicanParams) -> SectionResult:
    samples = len(q)
    b = params.m2 * params.l1 * params.lc2
    dyn = arm_factors(params)["dynamics"]
    tol, tol_quadratic = _TOL_IDENTITY * dyn, _TOL_QUADRATIC_FORM * dyn
    checks: list[Check] = []
    exercise: dict[str, Any] = {"skew_symmetric": False, "states": samples}
    for name, f in faces.items():
        wit = exercise_witness(face=f)
        qf = float(np.abs(exercise_quadratic_form(q, dq, face=f)).max())
        prod = float(np.abs(exercise_product_residual(q, dq, face=f)).max())
        checks.append(
            Check.of(
                f"exercise: ½Ṁ - C_ex not skew, witness ({name})",
                abs(wit.symmetric_norm - b),
                tol,
                _SECTION,
                f"q={wit.q.tolist()}, dq={wit.dq.tolist()}: symmetric part norm "
                f"{wit.symmetric_norm:.6g} = m2 l1 lc2 != 0",
            )
        )
        checks.append(
            Check.of(
                f"exercise: C_ex q̇ = C q̇ ({name})",
                prod,
                tol,
                _SECTION,
                f"{samples} states",
            )
        )
        checks.append(
            Check.of(
                f"exercise: q̇ᵀ(½Ṁ - C_ex)q̇ = 0 ({name})",
                qf,
                tol_quadratic,
                _SECTION,
                f"{samples} states",
            )
        )
        exercise[name] = {
            "quadratic_form_zero": bool(qf <= tol_quadratic),
            "max_abs_quadratic_form": qf,
            "max_abs_product_difference": prod,
            "witness": {
                "q": wit.q.tolist(),
                "dq": wit.dq.tolist(),
                "half_mdot_minus_c": wit.matrix.tolist(),
                "symmetric_part": wit.symmetric_part.tolist(),
                "symmetric_norm": wit.symmetric_norm,
                "probe": wit.probe.tolist(),
                "probe_quadratic_form": wit.quadratic_form_probe,
                "dq_quadratic_form": wit.quadratic_form,
            },
        }
    return SectionResult(checks, exercise)


def _table(face: Face, pairs: int, seed: int, params: PelicanParams) -> SectionResult:
    """Table 5.2 printed vs recomputed, and both constant sets on the same seeded pairs."""
    book, tight = book_bounds(params=params), tight_bounds(params=params)
    res_book, res_tight = check_bounds_many(
        [book, tight], samples=pairs, seed=seed, params=params, face=face
    )
    worst_book, worst_tight = res_book.ratios(), res_tight.ratios()
    ratio_tol = {n: 1.0 + RATIO_TOLERANCE * f for n, f in ratio_factors(params).items()}
    recomputed_all: dict[str, float] = book.as_dict()
    checks: list[Check] = []
    table: dict[str, Any] = {}
    for name, t in tight.as_dict().items():
        printed = BOOK_TABLE_5_2.get(name)
        recomputed = recomputed_all.get(name)
        table[name] = {
            "book": printed[0] if printed else None,
            "recomputed": recomputed,
            "tight": t,
            "ratio": t / recomputed if recomputed else None,
            "worst_ratio_random": {"book": worst_book[name], "tight": worst_tight[name]},
            "unit": printed[1] if printed else "kg m²",
            "pairs": pairs,
        }
        if printed is not None and recomputed is not None:
            value, unit, dec = printed
            checks.append(
                Check.of(
                    f"Table 5.2 {name}: printed {value:g} vs formula",
                    abs(recomputed - value),
                    10.0**-dec,
                    _SECTION,
                    f"recomputed {recomputed:.6g} {unit}, rounds to {round(recomputed, dec):.{dec}f}; "
                    "tolerance one unit in the last printed digit",
                )
            )
            checks.append(
                Check.of(
                    f"{name} inequality, book constant: worst LHS/RHS",
                    _measured(worst_book[name]),
                    ratio_tol[name],
                    _SECTION,
                    f"{pairs} seeded pairs",
                )
            )
        tight_worst = _measured(worst_tight[name])
        checks.append(
            Check.of(
                f"{name} inequality, tight constant: worst LHS/RHS",
                tight_worst,
                ratio_tol[name],
                _SECTION,
                f"{pairs} seeded pairs; tight value {t:.6g}",
            )
        )
        vanishes = t == 0.0  # kg without gravity: LHS = RHS = 0, nothing to lower
        checks.append(
            Check.of(
                f"{name} tight constant attained: 1 - worst LHS/RHS",
                0.0 if vanishes else max(0.0, 1.0 - tight_worst),  # > 1 is the check above
                1e-6,
                _SECTION,
                "the constant is 0: its inequality's sides vanish"
                if vanishes
                else "pairs near the maximisers approach the bound (it cannot be lowered)",
            )
        )
    return SectionResult(checks, table)


def _measured(ratio: float | None) -> float:
    """A worst ratio, NaN (a failing check) where the constant set had none to measure."""
    return math.nan if ratio is None else ratio


def verify_section(
    model: pin.Model,
    samples: int = 2000,
    seed: int = 0,
    params: PelicanParams | None = None,
    *,
    pairs: int = 100_000,
) -> SectionResult:
    """Checks for ``pelican-pin verify``: skew-symmetry, the exercise, Table 5.2, inequalities.

    ``model`` is the Pinocchio model of ``params`` (None: Table 5.1); ``samples`` random states
    are used for the identities, on both faces, and ``pairs`` for the inequalities, on the
    analytic face. Returns the checks and ``extra``, holding the JSON keys ``bounds``, ``skew``
    and ``exercise``.
    """
    p = params_or_book(params)
    samples = count("samples", samples, 1)
    seed = count("seed", seed, 0)
    pairs = count("pairs", pairs, 1)
    rng = np.random.default_rng(seed)
    q = rng.uniform(-math.pi, math.pi, (samples, 2))
    dq = rng.uniform(-2 * math.pi, 2 * math.pi, (samples, 2))
    # The Pinocchio face of a given model is that model's arm: where it is not ``params``, the
    # identities still hold on it and the checks against ``params``' numbers show the difference.
    pin_params = p if model is None else None
    faces = {
        "analytic": as_face(p),
        "pinocchio": as_face("pinocchio", params=pin_params, model=model),
    }
    skew = _skew(faces, q, dq, p)
    exercise = _exercise(faces, q, dq, p)
    table = _table(faces["analytic"], pairs, seed, p)
    return SectionResult(
        [*skew.checks, *exercise.checks, *table.checks],
        {"bounds": table.extra, "skew": skew.extra, "exercise": exercise.extra},
    )
