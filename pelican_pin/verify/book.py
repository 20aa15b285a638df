"""The ``book`` section of ``pelican-pin verify``: the URDF's own numbers against Table 5.1.

Masses, centres of mass, inertias, joint placements, tip offset, axes, gravity and
``nq``/``nv`` of the model, against Table 5.1 as printed (relative tolerance
:data:`BOOK_RTOL`), so a URDF with any of them 1 % off fails even where the faces could not
tell. For another arm the same numbers are checked against its parameters, in a section
``params``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..params import PELICAN, PelicanParams
from ..report import Check

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["BOOK_RTOL", "TABLE_5_1", "book_section"]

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


def _rel(got: np.ndarray | float, want: np.ndarray | float, scale: float) -> float:
    return float(np.max(np.abs(np.asarray(got, float) - np.asarray(want, float)))) / scale


def book_section(
    model: pin.Model, samples: int, seed: int, params: PelicanParams = PELICAN
) -> tuple[list[Check], dict[str, Any]]:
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
    # A centre of mass is undefined without mass: inf, not the lever Pinocchio keeps (7e63 m
    # was printed for a mass of -2 kg).
    coms = [
        m.act(model.inertias[j].lever) if model.inertias[j].mass > 0 else np.full(3, np.inf)
        for m, j in zip(in_base, (1, 2))
    ]
    izz = [
        (m.rotation @ model.inertias[j].inertia @ m.rotation.T)[2, 2]
        for m, j in zip(in_base, (1, 2))
    ]
    axes = []
    for m, j in zip(in_base, (1, 2)):
        column = model.joints[j].idx_v
        local = pin.computeJointJacobian(model, data, q0, j)[3:, column]  # axis in joint frame
        axes.append(m.rotation @ local)
    # Lengths and centres of mass in the arm's plane (x, y of base_link): links may sit in
    # layers along the joint axes, which the planar dynamics do not see (README, the form check)
    shoulder, elbow, tip = shoulder[:2], elbow[:2], tip[:2]
    coms = [c[:2] for c in coms]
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
            _rel(coms[0], t["lc1"] * down[:2], t["lc1"]),
            f"{rel}: {t['lc1']} m below the shoulder at q = 0",
        ),
        (
            "lc2 (centre of mass 2)",
            _rel(coms[1] - elbow, t["lc2"] * down[:2], t["lc2"]),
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
        (
            "shoulder at the origin",
            _rel(shoulder, np.zeros(2), t["l1"]),
            "distance in the plane / l1",
        ),
        (
            "l1 (elbow placement)",
            _rel(elbow - shoulder, t["l1"] * down[:2], t["l1"]),
            f"{rel}: {t['l1']} m below the shoulder at q = 0",
        ),
        (
            "l2 (tip offset)",
            _rel(tip - elbow, t["l2"] * down[:2], t["l2"]),
            f"{rel}: {t['l2']} m below the elbow at q = 0",
        ),
        (
            "joint axes = +z",
            _rel(np.stack(axes), np.array([0.0, 0.0, 1.0]), 1.0),
            "both axes along +z of base_link",
        ),
        (
            "gravity = -g y",
            _rel(gravity_book, t["g"] * down, t["g"] if t["g"] > 0 else 1.0),
            f"{rel}: {t['g']} m/s² along -y of base_link"
            + ("" if t["g"] > 0 else " (g = 0: the error in m/s²)"),
        ),
    ]
    nq_error = abs(model.nq - 2) + abs(model.nv - 2)
    checks = [Check.of("nq = nv = 2", nq_error, 0.0, sec, "two revolute joints")]
    checks += [Check.of(name, err, BOOK_RTOL, sec, detail) for name, err, detail in rows]
    if not is_book:
        why = (
            "the given params are not Table 5.1 (" + params.changes() + "): the URDF's numbers "
            "are checked against them in section 'params', not against the book's"
        )
        return checks, {"skipped": {"book": why}}
    defaults = PELICAN.as_dict()
    params_err = max(abs(defaults[k] - v) / v for k, v in t.items())
    checks.append(
        Check.of("PELICAN = Table 5.1", params_err, BOOK_RTOL, "book", "the package's defaults")
    )
    return checks, {}
