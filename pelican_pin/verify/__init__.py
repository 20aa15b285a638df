"""``pelican-pin verify``: the analytic face against Pinocchio on a URDF, and the URDF against the book.

Sections (each ``fn(model, samples, seed, params=PELICAN) -> (checks, extras)``, listed in
:data:`SECTIONS`):

- ``faces``: every quantity both faces share, :mod:`pelican_pin.analytic` with ``params``
  (Table 5.1 by default) against :mod:`pelican_pin.pin_face` on the URDF, at ``samples`` seeded
  random states plus hand-picked ones (hanging, horizontal, upright, stretched and bent-over
  singular configurations). The error is the largest absolute difference of any entry.
- ``book``: the URDF's own numbers (masses, centres of mass, inertias, joint placements, tip
  offset, axes, gravity, ``nq``/``nv``) against Table 5.1 as printed, relative tolerance 1e-9,
  so a URDF with any of them 1 % off fails even where the faces could not tell.
- ``properties`` (:func:`pelican_pin.properties.verify_section`): skew-symmetry, the chapter
  exercise, Table 5.2 and its inequalities; ``trajectory``
  (:func:`pelican_pin.trajectory.verify_section`): eq. (5.7), its torques and the limits.
- ``derivatives`` (:func:`pelican_pin.verify_derivatives.derivatives_section`): every name of
  ``analytic.DERIVATIVES`` on both faces, ``∂τ/∂q̈ = M``, Pinocchio's ``Y π = rnea`` and the
  closed-form ``Y θ(URDF) = rnea``.
- ``derived`` (:func:`pelican_pin.symbolic.derived_section`, with the ``symbolic`` extra): the
  formulas of :mod:`pelican_pin.formulas` proven equal, exactly, to the Euler-Lagrange
  derivation from the geometry of Fig. 5.2; skipped, saying so, without sympy.

Any arm (``params`` other than Table 5.1, ``pelican-pin verify --params m2=3.0``): the faces
section compares the closed form *of those parameters* with Pinocchio on the URDF; the same
numbers of the URDF are checked against the given parameters in a section ``params`` instead of
``book``; the book's printed numbers (Table 5.1, and Table 5.2's printed constants) describe
the book's arm only, so those checks are skipped, with the reason in the report's ``skipped``
entry, while Table 5.2's formulas (Table 4.1), the tight bounds and their inequalities are
checked for the given arm. A URDF carries no gravity: the model gets ``params.g``.

Tolerances come from float64 rounding: the two faces evaluate the same expressions in a
different order, so they differ by a few ulps of the quantity's magnitude (and of the
conditioning of ``M`` for the forward dynamics). Each tolerance is about 100 times the worst
rounding expected for the sampled ranges; a 1 % change of any parameter moves the quantities
by many orders of magnitude more.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._io import output_path, write_text
from ..errors import PelicanError
from ..params import PELICAN, PELICAN_LIMITS, STANDARD_GRAVITY, PelicanParams, parse_params
from ..report import Check, Report

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = [
    "HAND_PICKED_Q",
    "SECTIONS",
    "TABLE_5_1",
    "book_section",
    "faces_section",
    "register_cli",
    "run",
]

#: Table 5.1 as printed in the book (SI units), written out here a second time so that the
#: check does not trust :data:`pelican_pin.PELICAN`; ``g`` is the gravity the book uses.
TABLE_5_1 = {
    "l1": 0.26,
    "l2": 0.26,
    "lc1": 0.0983,
    "lc2": 0.0229,
    "m1": 6.5225,
    "m2": 2.0458,
    "I1": 0.1213,
    "I2": 0.0116,
    "g": 9.81,
}

#: Relative tolerance of the book checks: far above float64 rounding of text numbers (1e-16),
#: far below the 1e-2 that a wrong digit in the URDF produces.
BOOK_RTOL = 1e-9

_PI = math.pi
#: Hand-picked configurations: hanging, horizontal, upright, folded, and both kinds of
#: singularity of Fig. 5.4 (stretched out ``q2 = 0``, bent over ``q2 = ±π``).
HAND_PICKED_Q = (
    (0.0, 0.0),
    (_PI / 2, 0.0),
    (-_PI / 2, 0.0),
    (_PI, 0.0),
    (0.0, _PI),
    (0.7, 0.0),
    (-1.2, -_PI),
    (_PI / 2, _PI / 2),
    (_PI / 4, -_PI / 2),
)
# Velocities, accelerations and torques paired with each hand-picked q (rest, unit, mixed).
_HAND_DQ = ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (-2.5, 2.0))
_HAND_DDQ = ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (20.0, -30.0))
_HAND_TAU = ((0.0, 0.0), (150.0, 0.0), (0.0, 15.0), (-150.0, -15.0))

# Sampling ranges of the random states.
_DQ_MAX = 3.0  # rad/s: twice what eq. (5.7) demands (about 1.5 rad/s)
_DDQ_MAX = 30.0  # rad/s²: "tens of rad/s²"
_TARGET_R = (0.02, 0.50)  # m: IK targets, inside the reach 0.52 m, away from acos's ends

# name -> (argument kinds, tolerance, reason). Kinds: q, dq, ddq, tau (joint vectors),
# x (state [q, dq]), p (tip target). Magnitudes are for the sampled ranges.
_CASES: dict[str, tuple[tuple[str, ...], float, str]] = {
    "fk": (("q",), 1e-13, "m; |p| <= 0.52 m, rounding ~1e-16 m"),
    "jacobian": (("q",), 1e-13, "m; entries <= 0.52 m"),
    "jacobian_dot": (("q", "dq"), 1e-12, "m/s; entries <= 0.52 m x 6 rad/s"),
    "det_jacobian": (("q",), 1e-13, "m²; |det J| <= l1 l2 = 0.068 m²"),
    "is_singular": (("q",), 0.0, "count of states where the verdicts differ"),
    "ik": (("p",), 1e-9, "rad, both branches; acos amplifies rounding by <= 13 for r >= 0.02 m"),
    "inertia": (("q",), 1e-13, "kg m²; entries <= 0.36 kg m²"),
    "inertia_dot": (
        ("q", "dq"),
        1e-12,
        "kg m²/s; ~1e-14 from subtracting dg/dq (~12) in Pinocchio",
    ),
    "coriolis": (("q", "dq"), 1e-13, "kg m²/s; entries <= 0.08 kg m²/s"),
    "coriolis_exercise": (("q", "dq"), 1e-12, "kg m²/s; row 1 comes from Pinocchio's dM/dt"),
    "gravity": (("q",), 1e-12, "N m; entries <= 12 N m"),
    "nonlinear_effects": (("q", "dq"), 1e-12, "N m; entries <= 13 N m"),
    "torque": (("q", "dq", "ddq"), 1e-11, "N m; entries <= 25 N m"),
    "forward_dynamics": (("q", "dq", "tau"), 1e-9, "rad/s²; up to 1e4 rad/s², cond(M) <= 35"),
    "state_derivative": (("x", "tau"), 1e-9, "rad/s²; as forward_dynamics"),
    "kinetic_energy": (("q", "dq"), 1e-12, "J; K <= 4 J"),
    "potential_energy": (("q",), 1e-12, "J; |U| <= 12 J"),
    "total_energy": (("q", "dq"), 1e-12, "J; |E| <= 16 J"),
    "lagrangian": (("q", "dq"), 1e-12, "J; |L| <= 16 J"),
}


def _reach(params: PelicanParams) -> Callable[[np.ndarray], np.ndarray]:
    """Maps a radius of the book's workspace ``[0, 0.52]`` m onto ``params``' annulus.

    The identity for the book's arm (``l1 = l2``); for another arm the targets keep their
    relative place between the inner radius ``|l1 - l2|`` and the reach ``l1 + l2``.
    """
    inner = abs(params.l1 - params.l2)
    scale = 2.0 * min(params.l1, params.l2) / (PELICAN.l1 + PELICAN.l2)
    return lambda r: inner + r * scale


def _states(samples: int, seed: int, params: PelicanParams = PELICAN) -> dict[str, np.ndarray]:
    """Random states followed by the hand-picked ones, as named ``(n, 2)`` / ``(n, 4)`` arrays.

    IK targets lie inside the workspace of ``params`` (see :func:`_reach`).
    """
    rng = np.random.default_rng(seed)
    effort = np.asarray(PELICAN_LIMITS.effort)
    rand = {
        "q": rng.uniform(-_PI, _PI, (samples, 2)),  # the full circle
        "dq": rng.uniform(-_DQ_MAX, _DQ_MAX, (samples, 2)),
        "ddq": rng.uniform(-_DDQ_MAX, _DDQ_MAX, (samples, 2)),
        "tau": rng.uniform(-1.0, 1.0, (samples, 2)) * effort,  # within the effort limits
    }
    n_hand = len(HAND_PICKED_Q) * len(_HAND_DQ)
    hand = {
        "q": np.repeat(np.asarray(HAND_PICKED_Q), len(_HAND_DQ), axis=0),
        "dq": np.tile(np.asarray(_HAND_DQ), (len(HAND_PICKED_Q), 1)),
        "ddq": np.tile(np.asarray(_HAND_DDQ), (len(HAND_PICKED_Q), 1)),
        "tau": np.tile(np.asarray(_HAND_TAU), (len(HAND_PICKED_Q), 1)),
    }
    out = {k: np.concatenate([rand[k], hand[k]]) for k in rand}
    out["x"] = np.concatenate([out["q"], out["dq"]], axis=-1)
    # IK targets: uniform over the area of the annulus _TARGET_R, plus the hand-picked tips.
    lo, hi = _TARGET_R
    r = np.sqrt(rng.uniform(lo**2, hi**2, samples))
    phi = rng.uniform(-_PI, _PI, samples)
    hand_p = np.array([(0.0, -0.3), (0.3, 0.0), (0.0, 0.45), (-0.2, -0.2), (0.1, 0.4)])
    if params != PELICAN:  # same directions, radii moved into this arm's annulus
        hand_r = np.hypot(hand_p[:, 0], hand_p[:, 1])
        hand_p = hand_p * (_reach(params)(hand_r) / hand_r)[:, None]
        r = _reach(params)(r)
    out["p"] = np.concatenate([np.stack([r * np.sin(phi), -r * np.cos(phi)], -1), hand_p])
    out["n_hand"] = np.asarray(n_hand)
    return out


def _wrapped(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-π, π), so that π and -π agree."""
    return np.mod(a + _PI, 2 * _PI) - _PI


def _compare(name: str, a: Any, b: Any) -> tuple[float, str]:
    """Largest absolute difference between the faces' results (inf if the shapes differ)."""
    if name == "ik":
        errs = []
        for sa, sb in zip(a, b):
            sa, sb = np.asarray(sa), np.asarray(sb)
            if sa.shape != sb.shape:
                return math.inf, f"shapes differ: {sa.shape} vs {sb.shape}"
            diff = np.abs(_wrapped(sa - sb))
            if np.isnan(diff).any():  # a target the URDF's arm cannot reach
                return math.inf, f"{int(np.isnan(diff).any(axis=-1).sum())} targets unreachable"
            errs.append(float(np.max(diff, initial=0.0)))
        return max(errs), ""
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return math.inf, f"shapes differ: {a.shape} vs {b.shape}"
    if name == "is_singular":
        return float(np.count_nonzero(a != b)), ""
    return float(np.max(np.abs(a - b), initial=0.0)), ""


def faces_section(
    model: pin.Model, samples: int, seed: int, params: PelicanParams = PELICAN
) -> tuple[list[Check], dict]:
    """Analytic face (``params``, Table 5.1 by default) vs Pinocchio face (``model``).

    Every quantity both faces share. The tolerances are set for arms of the Pelican's size
    (lengths, masses and inertias within a few times Table 5.1's).
    """
    from .. import analytic, pin_face

    states = _states(samples, seed, params)
    shared = analytic.FACE_FUNCTIONS
    checks = []
    for name in shared:
        kinds, tol, reason = _CASES[name]
        args = [states[k] for k in kinds]
        # IK targets outside the URDF's reach are a mismatch, not bad input: ask for NaN.
        kw = {"on_unreachable": "nan"} if name == "ik" else {}
        expected = getattr(analytic, name)(*args, params=params, **kw)
        got = getattr(pin_face, name)(*args, model=model, **kw)
        err, why = _compare(name, expected, got)
        checks.append(Check.of(name, err, tol, "faces", why or reason))
    n_hand = int(states["n_hand"])
    extras = {"faces": {"random_states": samples, "hand_picked_states": n_hand, "seed": seed}}
    return checks, extras


def _rel(got: np.ndarray | float, want: np.ndarray | float, scale: float) -> float:
    return float(np.max(np.abs(np.asarray(got, float) - np.asarray(want, float)))) / scale


def book_section(
    model: pin.Model, samples: int, seed: int, params: PelicanParams = PELICAN
) -> tuple[list[Check], dict]:
    """The URDF's numbers against Table 5.1 (relative error, tolerance :data:`BOOK_RTOL`).

    Geometry is measured at ``q = 0`` in ``base_link`` (the book frame), where the arm hangs
    along ``-y``: shoulder at the origin, elbow at ``(0, -l1, 0)``, tip ``l2`` below the elbow,
    centres of mass ``lc1`` below the shoulder and ``lc2`` below the elbow.

    For ``params`` other than Table 5.1 the same numbers are checked against ``params``, in a
    section named ``params``; the check of the package's defaults against the printed table is
    left out (the reason is in the returned ``skipped`` entry).
    """
    import pinocchio as pin

    del samples, seed  # the book's numbers need no sampling
    is_book = params == PELICAN
    t = TABLE_5_1 if is_book else params.as_dict()
    sec = "book" if is_book else "params"
    data = model.createData()
    q0 = np.zeros(model.nq)
    pin.framesForwardKinematics(model, data, q0)
    base = data.oMf[model.getFrameId("base_link")]
    in_base = [base.actInv(data.oMi[j]) for j in (1, 2)]  # joint frames in the book frame
    shoulder, elbow = (m.translation for m in in_base)
    tip = base.actInv(data.oMf[model.getFrameId("tip")]).translation
    coms = [m.act(model.inertias[j].lever) for m, j in zip(in_base, (1, 2))]
    izz = [
        (m.rotation @ model.inertias[j].inertia @ m.rotation.T)[2, 2]
        for m, j in zip(in_base, (1, 2))
    ]
    axes = []
    for m, j in zip(in_base, (1, 2)):
        column = model.joints[j].idx_v
        local = pin.computeJointJacobian(model, data, q0, j)[3:, column]  # axis in joint frame
        axes.append(m.rotation @ local)
    gravity_book = base.rotation.T @ model.gravity.linear
    down = np.array([0.0, -1.0, 0.0])
    rel = "relative error vs Table 5.1" if is_book else "relative error vs the given params"
    rows = [
        (
            "m1 (link 1 mass)",
            _rel(model.inertias[1].mass, t["m1"], t["m1"]),
            f"{rel}: {t['m1']} kg",
        ),
        (
            "m2 (link 2 mass)",
            _rel(model.inertias[2].mass, t["m2"], t["m2"]),
            f"{rel}: {t['m2']} kg",
        ),
        (
            "lc1 (centre of mass 1)",
            _rel(coms[0], t["lc1"] * down, t["lc1"]),
            f"{rel}: {t['lc1']} m below the shoulder at q = 0",
        ),
        (
            "lc2 (centre of mass 2)",
            _rel(coms[1] - elbow, t["lc2"] * down, t["lc2"]),
            f"{rel}: {t['lc2']} m below the elbow at q = 0",
        ),
        (
            "I1 (izz of link 1)",
            _rel(izz[0], t["I1"], t["I1"]),
            f"{rel}: {t['I1']} kg m² at the COM",
        ),
        (
            "I2 (izz of link 2)",
            _rel(izz[1], t["I2"], t["I2"]),
            f"{rel}: {t['I2']} kg m² at the COM",
        ),
        ("shoulder at the origin", _rel(shoulder, np.zeros(3), t["l1"]), "distance / l1"),
        (
            "l1 (elbow placement)",
            _rel(elbow - shoulder, t["l1"] * down, t["l1"]),
            f"{rel}: {t['l1']} m below the shoulder at q = 0",
        ),
        (
            "l2 (tip offset)",
            _rel(tip - elbow, t["l2"] * down, t["l2"]),
            f"{rel}: {t['l2']} m below the elbow at q = 0",
        ),
        (
            "joint axes = +z",
            _rel(np.stack(axes), np.array([0.0, 0.0, 1.0]), 1.0),
            "both axes along +z of base_link",
        ),
        (
            "gravity = -g y",
            _rel(gravity_book, t["g"] * down, t["g"]),
            f"{rel}: {t['g']} m/s² along -y of base_link",
        ),
    ]
    nq_error = abs(model.nq - 2) + abs(model.nv - 2)
    checks = [Check.of("nq = nv = 2", nq_error, 0.0, sec, "two revolute joints")]
    checks += [Check.of(name, err, BOOK_RTOL, sec, detail) for name, err, detail in rows]
    if not is_book:
        why = (
            "the given params are not Table 5.1 (" + _changes(params) + "): the URDF's numbers "
            "are checked against them in section 'params', not against the book's"
        )
        return checks, {"skipped": {"book": why}}
    defaults = PELICAN.as_dict()
    params_err = max(abs(defaults[k] - v) / v for k, v in t.items())
    checks.append(
        Check.of("PELICAN = Table 5.1", params_err, BOOK_RTOL, "book", "the package's defaults")
    )
    return checks, {}


def _changes(params: PelicanParams) -> str:
    """``"m2 = 3 (Table 5.1: 2.0458)"``, for the parameters that differ from the book's."""
    book = PELICAN.as_dict()
    diff = [
        f"{k} = {v:g} (Table 5.1: {book[k]:g})" for k, v in params.as_dict().items() if v != book[k]
    ]
    return ", ".join(diff) or "Table 5.1"


def _properties_section(
    model: pin.Model, samples: int, seed: int, params: PelicanParams = PELICAN
) -> tuple[list[Check], dict]:
    """:func:`pelican_pin.properties.verify_section`; for another arm, without the book's print.

    Table 5.2's printed values belong to the book's arm: for other ``params`` the checks
    "printed vs formula" are left out (reason in ``skipped``), the printed column of the bounds
    table is emptied, and the inequalities use the Table 4.1 formulas evaluated for ``params``.
    """
    from .properties import verify_section

    checks, extra = verify_section(model, samples, seed, params)
    if params == PELICAN:
        return checks, extra
    kept = []
    for c in checks:
        if c.name.startswith("Table 5.2 "):  # "Table 5.2 kM: printed 0.0974 vs formula"
            continue
        if "inequality, book constant" in c.name:
            c = dataclasses.replace(
                c, name=c.name.replace("book constant", "Table 4.1 formula for the given params")
            )
        kept.append(c)
    for entry in extra.get("bounds", {}).values():
        entry["book"] = None
    extra["skipped"] = {
        "Table 5.2 printed values": "the book prints Table 5.2 for Table 5.1's arm only; the "
        "Table 4.1 formulas, the tight bounds and the inequalities are checked for the given "
        "params (" + _changes(params) + ")"
    }
    return kept, extra


def _trajectory_section(
    model: pin.Model, samples: int, seed: int, params: PelicanParams = PELICAN
) -> tuple[list[Check], dict]:
    from .trajectory import verify_section

    return verify_section(model, samples, seed, params)


def _derivatives_section(
    model: pin.Model, samples: int, seed: int, params: PelicanParams = PELICAN
) -> tuple[list[Check], dict]:
    from .derivatives import derivatives_section

    return derivatives_section(model, samples, seed, params)


def _derived_section(
    model: pin.Model,
    samples: int,
    seed: int,
    params: PelicanParams = PELICAN,
    slow: bool = False,
    _done: Any = None,
) -> tuple[list[Check], dict]:
    """The exact proofs of :mod:`pelican_pin.symbolic` (any arm: they hold for every parameter
    value); skipped, with the reason, when sympy is not installed. ``_done``: the result
    computed by a second process while the numeric sections ran (see :func:`run`)."""
    if _done is not None:
        checks, extras = _done
    else:
        from ..symbolic import derived_section

        checks, extras = derived_section(model, samples, seed, slow)
    why = extras.get("derived", {}).pop("skipped", None)
    if why:
        extras["skipped"] = {"derived": why}
    if params != PELICAN:  # the printed Table 5.2 is the book's arm's, as in "properties"
        checks = [c for c in checks if not c.name.startswith("Table 5.2 ")]
    return checks, extras


Section = Callable[..., tuple[list[Check], dict]]

#: The sections ``run`` walks, in order. Each is ``fn(model, samples, seed, params=PELICAN)``;
#: with other ``params`` it checks the URDF against that arm (or says what it skipped).
SECTIONS: list[Section] = [
    faces_section,
    book_section,
    _derivatives_section,
    _properties_section,
    _trajectory_section,
    _derived_section,
]


def _check_count(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise PelicanError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise PelicanError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _derived_in_parallel(slow: bool) -> Any:
    """The derived section computed in a second process (sympy is pure Python: a thread would
    not run beside the numeric sections), or None where processes cannot be forked."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    if "fork" not in multiprocessing.get_all_start_methods():
        return None
    from ..symbolic import derived_section

    pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork"))
    return pool, pool.submit(derived_section, None, 0, 0, slow)


def _result(parallel: Any) -> Any:
    """The second process's result; the process is gone when this returns."""
    pool, future = parallel
    try:
        return future.result()
    finally:
        pool.shutdown(wait=True)


def run(
    urdf: str | Path | None = None,
    samples: int = 1000,
    seed: int = 0,
    *,
    params: Any = None,
    all_proofs: bool = False,
) -> Report:
    """Run every section of :data:`SECTIONS` on the URDF of the arm ``params``.

    Args:
        urdf: the URDF file to check; None: the shipped file for Table 5.1, or the URDF
            generated in memory from ``params`` for another arm.
        all_proofs: also run the slow proofs of the derived section
            (:data:`pelican_pin.symbolic.SLOW_PROOFS`, seconds each; the tests run them).
        params: the arm the URDF should describe: None (Table 5.1), a
            :class:`~pelican_pin.PelicanParams`, a mapping ``{"m2": 3.0}``, ``"m2=3.0 l1=0.3"``
            or a .json/.toml file (see :func:`pelican_pin.params.parse_params`). The URDF's
            model gets ``params.g`` (a URDF carries no gravity).

    Raises:
        PelicanError: ``samples`` < 1, ``seed`` < 0, bad ``params``, or the URDF is missing,
            malformed or not a Pelican arm.
    """
    from ..model import default_model, load_model

    samples = _check_count("samples", samples, 1)
    seed = _check_count("seed", seed, 0)
    if urdf is not None and not isinstance(urdf, (str, Path)):
        raise PelicanError(f"urdf must be a path (str or Path) or None, got {type(urdf).__name__}")
    params = parse_params(params)
    is_book = params == PELICAN
    if urdf is None:
        model = default_model(None if is_book else params)
    else:
        model = load_model(urdf=urdf)
        if params.g != STANDARD_GRAVITY:
            model.gravity.linear = np.array([0.0, 0.0, -params.g])
    start = time.perf_counter()
    report = Report(
        meta={
            "urdf": str(urdf) if urdf is not None else ("shipped" if is_book else "generated"),
            "samples": samples,
            "seed": seed,
            "params": params.as_dict(),
            "params_are_table_5_1": is_book,
        }
    )
    skipped: dict[str, str] = {}
    derived = _derived_in_parallel(all_proofs) if _derived_section in SECTIONS else None
    try:
        for section in SECTIONS:
            # every section takes params= (Table 5.1 by default); the book's run needs none
            extra_args: dict[str, Any] = {} if is_book else {"params": params}
            if section is _derived_section:
                extra_args.update(slow=all_proofs, _done=_result(derived) if derived else None)
            checks, extras = section(model, samples, seed, **extra_args)
            skipped.update(extras.pop("skipped", {}))
            report.add(*checks)
            report.extra.update(extras)
    finally:
        if derived:  # an error before the derived section: stop the second process too
            derived[0].shutdown(wait=True, cancel_futures=True)
    if skipped:
        report.extra["skipped"] = skipped
    report.meta["seconds"] = round(time.perf_counter() - start, 3)
    return report


def _command(args: argparse.Namespace) -> int:
    # Checked before the work: the JSON file's folder and the parameters.
    json_path = output_path(args.json, "the JSON report") if args.json not in (None, "-") else None
    params = parse_params(args.params)
    report = run(
        urdf=args.urdf,
        samples=args.samples,
        seed=args.seed,
        params=params,
        all_proofs=args.all_proofs,
    )
    if args.json == "-":
        sys.stdout.write(report.to_json() + "\n")
        return 0 if report.ok else 1
    is_book = params == PELICAN
    where = args.urdf or (
        "the shipped urdf/pelican.urdf" if is_book else "the URDF generated from the given params"
    )
    against = "the book (Table 5.1)" if is_book else f"the given params ({_changes(params)})"
    print(
        f"pelican-pin verify: {where} against {against}, "
        f"{args.samples} random states (seed {args.seed}) plus hand-picked ones"
    )
    print()
    if "bounds" in report.extra:
        from ..cli.properties import bounds_table

        if is_book:
            print("Table 5.2 (book) beside the recomputed and the tight constants:")
        else:
            print("Table 5.2's formulas (Table 4.1) and the tight constants for the given params:")
        print(bounds_table(report.extra["bounds"]))
        print()
    for name, why in report.extra.get("skipped", {}).items():
        print(f"skipped: {name}: {why}")
    if "skipped" in report.extra:
        print()
    print(report.table())
    statement = report.extra.get("derived", {}).get("statement")
    if statement:
        print(f"\nderived: {statement}")
    failed = [c for c in report.checks if not c.ok]
    for c in failed:
        print(
            f"  FAIL {c.section}: {c.name}: error {c.max_error:.3e} > {c.tolerance:.1e} {c.detail}"
        )
    if json_path is not None:
        try:
            write_text(json_path, report.to_json() + "\n", "the JSON report")
        except OSError as exc:
            raise PelicanError(f"cannot write the JSON report to {args.json}: {exc}") from exc
        print(f"wrote {args.json}")
    return 0 if report.ok else 1


def register_cli(subparsers: Any) -> None:
    """Add ``pelican-pin verify`` to the command line."""
    p = subparsers.add_parser(
        "verify",
        help="check the analytic model against Pinocchio on the URDF, and the URDF against Table 5.1",
        description=(
            "Evaluate every model quantity with the book's closed form and with Pinocchio on the "
            "URDF at seeded random and hand-picked states, check the URDF's numbers against "
            "Table 5.1, then the model's properties (skew-symmetry, Table 5.2) and the reference "
            "trajectory (5.7); print a table. With --params, the same for another arm: the "
            "closed form of those parameters against the URDF, and the URDF's numbers against "
            "them (the book's printed tables are then skipped, with the reason). Exit code 0 "
            "when everything agrees, 1 when a check fails, 2 for bad input (missing or "
            "malformed URDF, bad numbers or parameters, an output folder that does not exist)."
        ),
    )
    p.add_argument("--urdf", metavar="PATH", default=None, help="URDF file (default: shipped)")
    p.add_argument("--samples", metavar="N", type=int, default=1000, help="random states (1000)")
    p.add_argument("--seed", metavar="S", type=int, default=0, help="random seed (0)")
    p.add_argument(
        "--all-proofs",
        action="store_true",
        help="also run the slow exact proofs of the derived section (seconds each)",
    )
    p.add_argument(
        "--params",
        nargs="+",
        default=None,
        metavar="NAME=VALUE|FILE",
        help="the arm the URDF should describe: Table 5.1 with these changes (e.g. m2=3.0 "
        "l1=0.3) or a .json/.toml file of them; without --urdf, the URDF generated from them",
    )
    p.add_argument(
        "--json",
        metavar="FILE",
        nargs="?",
        const="-",
        default=None,
        help="write the report as JSON to FILE (to standard output, without the table, if no FILE)",
    )
    p.set_defaults(func=_command)
