"""``pelican-pin verify``: the analytic face against Pinocchio on a URDF, and the URDF against the book.

:func:`run` walks :data:`SECTIONS`, each ``fn(model, samples, seed, params=PELICAN) -> (checks,
extras)`` in its own module of this package, and returns a :class:`~pelican_pin.report.Report`
(the command line, :mod:`pelican_pin.cli.verify`, prints it):

- ``faces`` (:mod:`.faces`): every quantity of the registry
  (:data:`pelican_pin.quantities.FACE_QUANTITIES`) outside the derivatives, the analytic face
  with ``params`` against the Pinocchio face on the URDF, at the states of :mod:`.states`
  (seeded random ones plus hanging, horizontal, upright, stretched and bent-over poses).
- ``book`` (:mod:`.book`): the URDF's own numbers (masses, centres of mass, inertias, joint
  placements, tip offset, axes, gravity, ``nq``/``nv``) against Table 5.1 as printed, relative
  tolerance 1e-9, so a URDF with any of them 1 % off fails even where the faces could not tell.
- ``derivatives`` (:mod:`.derivatives`): the registry's derivatives group on both faces,
  ``∂τ/∂q̈ = M``, Pinocchio's ``Y π = rnea`` and the closed-form ``Y θ(URDF) = rnea``.
- ``properties`` (:mod:`.properties`): skew-symmetry, the chapter exercise, Table 5.2 and its
  inequalities; ``trajectory`` (:mod:`.trajectory`): eq. (5.7), its torques and the limits.
- ``derived`` (:mod:`.derived`, with the ``symbolic`` extra): the formulas of
  :mod:`pelican_pin.formulas` proven equal, exactly, to the Euler-Lagrange derivation from the
  geometry of Fig. 5.2, computed in a second process while the numeric sections run; skipped,
  saying so, without sympy.

Any arm (``params`` other than Table 5.1, ``pelican-pin verify --params m2=3.0``): the faces
section compares the closed form *of those parameters* with Pinocchio on the URDF; the same
numbers of the URDF are checked against the given parameters in a section ``params`` instead of
``book``; the book's printed numbers (Table 5.1, and Table 5.2's printed constants) describe
the book's arm only, so those checks are skipped, with the reason in the report's ``skipped``
entry, while Table 5.2's formulas (Table 4.1), the tight bounds and their inequalities are
checked for the given arm. A URDF carries no gravity: the model gets ``params.g``.

The tolerances of the faces and derivatives sections, with their reasons, are the registry's.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._validate import count, flag
from ..errors import PelicanError
from ..params import PELICAN, STANDARD_GRAVITY, PelicanParams, parse_params
from ..report import Check, Report
from .book import book_section
from .faces import faces_section
from .tolerances import arm_factors, ratio_factors

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["SECTIONS", "run"]


def _properties_section(
    model: pin.Model, samples: int, seed: int, params: PelicanParams = PELICAN
) -> tuple[list[Check], dict]:
    """:func:`pelican_pin.verify.properties.verify_section`; for another arm, without the book's print.

    Table 5.2's printed values belong to the book's arm: for other ``params`` the checks
    "printed vs formula" are left out (reason in ``skipped``), the printed column of the bounds
    table is emptied, and the inequalities use the Table 4.1 formulas evaluated for ``params``.
    """
    from .properties import verify_section

    checks, extra = verify_section(model, samples, seed, params=params)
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
        "params (" + params.changes() + ")"
    }
    return kept, extra


def _trajectory_section(
    model: pin.Model, samples: int, seed: int, params: PelicanParams = PELICAN
) -> tuple[list[Check], dict]:
    from .trajectory import verify_section

    return verify_section(model, samples, seed, params=params)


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
        from .derived import derived_section

        checks, extras = derived_section(model, samples, seed, slow=slow)
    why = extras.get("derived", {}).pop("skipped", None)
    if why:
        extras["skipped"] = {"derived": why}
    table = [c for c in checks if c.name.startswith("Table 5.2 ")]
    if params != PELICAN and table:  # the printed Table 5.2 is the book's arm's, as in
        checks = [c for c in checks if c not in table]  # "properties": shown for it only
        why = (
            f"{len(table)} of the exact proofs are of the printed Table 5.2, which is Table 5.1's "
            "arm's, not the given params': they are not shown"
        )
        extras.setdefault("skipped", {})["derived: the printed Table 5.2"] = why
        info = extras.get("derived", {})
        if "statement" in info:
            info["statement"] += f"; {len(table)} of them, of the printed Table 5.2, not shown"
    return checks, extras


Section = Callable[..., tuple[list[Check], dict]]

#: The sections ``run`` walks, in order. Each is ``fn(model, samples, seed, params=PELICAN)``;
#: with other ``params`` it checks the URDF against that arm (or says what it skipped).
#: The largest ``samples`` :func:`run` takes.
MAX_SAMPLES = 10_000_000

SECTIONS: list[Section] = [
    faces_section,
    book_section,
    _derivatives_section,
    _properties_section,
    _trajectory_section,
    _derived_section,
]


#: The sections that compare with the Pinocchio face, by the name of their checks' section.
_NEED_THE_FACE: dict[Section, str] = {
    faces_section: "faces",
    _derivatives_section: "derivatives",
    _properties_section: "properties",
    _trajectory_section: "trajectory",
}


def _generated(urdf: str | Path | None, params: PelicanParams) -> bool:
    """Whether the URDF is the one generated from ``params`` (in memory, or a file holding
    exactly :func:`~pelican_pin.urdf_string` of them, as ``pelican-pin urdf --params`` writes)."""
    from ..urdf import urdf_string

    if urdf is None:
        return True
    try:
        return Path(urdf).expanduser().read_text(encoding="utf-8") == urdf_string(params)
    except (OSError, UnicodeDecodeError):  # (it loaded: it is readable)
        return False


_LIMITS_NOT_THIS_ARMS = (
    "the URDF generated from params (in memory, or a file pelican-pin urdf --params wrote) "
    "carries the Pelican's motor limits (150 / 15 N m, "
    "2π rad/s), not this arm's; the peaks are in the report's trajectory entry, and a URDF "
    "with the arm's own limits (--urdf) is checked against them"
)


def _form_problem(model: pin.Model) -> str:
    """Why the Pinocchio face refuses ``model`` (not of the book's form), or ``""``."""
    from ..pin_face.context import context

    try:
        context(None, model)
    except PelicanError as exc:
        return str(exc)
    return ""


def _derived_in_parallel(slow: bool) -> Any:
    """The derived section computed in a second process (sympy is pure Python: a thread would
    not run beside the numeric sections), or None where processes cannot be forked."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    if "fork" not in multiprocessing.get_all_start_methods():
        return None
    from .derived import derived_section

    pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork"))
    return pool, pool.submit(derived_section, None, 0, 0, slow=slow)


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
        PelicanError: ``samples`` < 1 or > :data:`MAX_SAMPLES`, ``seed`` < 0, an
            ``all_proofs`` that is not True or False, bad ``params``,
            or the URDF is missing, malformed or not a chain of two revolute joints (one of
            that structure whose numbers or form differ from the book's gives failed checks).
    """
    from ..model import _load_model, default_model

    # At most 1e7 states: about 90 µs a state here (the Pinocchio face loops over them), so a
    # quarter of an hour and a few GB; more is a typo, refused before any work.
    samples = count("samples", samples, 1, MAX_SAMPLES)
    seed = count("seed", seed, 0)
    all_proofs = flag("all_proofs", all_proofs)
    if urdf is not None and not isinstance(urdf, (str, Path)):
        raise PelicanError(f"urdf must be a path (str or Path) or None, got {type(urdf).__name__}")
    params = parse_params(params)
    arm_factors(params)  # an arm beyond float64 is refused before any work
    ratio_factors(params)  # (also one whose inequalities float64 cannot sample)
    is_book = params == PELICAN
    if urdf is None:
        model = default_model(None if is_book else params)
    else:
        model = _load_model(None, urdf, physical=False)  # a link no body has: failed checks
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
    not_of_form = _form_problem(model)
    derived = _derived_in_parallel(all_proofs) if _derived_section in SECTIONS else None
    try:
        for section in SECTIONS:
            if not_of_form and section in _NEED_THE_FACE:
                # the Pinocchio face refuses such a model: one failing check says why
                name = _NEED_THE_FACE[section]
                report.add(Check.of("Pinocchio face of the URDF", math.inf, 0.0, name, not_of_form))
                continue
            # every section takes params= (Table 5.1 by default); the book's run needs none
            extra_args: dict[str, Any] = {} if is_book else {"params": params}
            if section is _derived_section:
                extra_args.update(slow=all_proofs, _done=_result(derived) if derived else None)
            checks, extras = section(model, samples, seed, **extra_args)
            if section is _trajectory_section and not is_book and _generated(urdf, params):
                checks = [c for c in checks if not c.name.startswith("peak |")]
                skipped["(5.7)'s peaks against the joint limits"] = _LIMITS_NOT_THIS_ARMS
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
