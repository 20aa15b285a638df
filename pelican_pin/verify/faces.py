"""The ``faces`` section of ``pelican-pin verify``: the analytic face against Pinocchio.

Every quantity of :data:`pelican_pin.quantities.FACE_QUANTITIES` outside the derivatives
(kinematics, dynamics, energies), :mod:`pelican_pin.analytic` with ``params`` (Table 5.1 by
default) against :mod:`pelican_pin.pin_face` on the URDF, at seeded random states plus the
hand-picked ones of :data:`pelican_pin.verify.states.HAND_PICKED_Q` (hanging, horizontal,
upright, stretched and bent-over singular configurations). The error is the largest absolute
difference of any entry; the tolerance and its reason are the registry's.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..params import PELICAN, PelicanParams
from ..quantities import FACE_QUANTITIES
from ..report import Check
from .states import sampled_states
from .tolerances import arm_factors

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["faces_section"]

_PI = math.pi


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


def _why(why: str, factor: float) -> str:
    """The registry's reason for a tolerance, and the factor this arm put on it."""
    return why if factor == 1.0 else f"{why}; ×{factor:.3g} for this arm's size"


def faces_section(
    model: pin.Model, samples: int, seed: int, params: PelicanParams = PELICAN
) -> tuple[list[Check], dict[str, Any]]:
    """Analytic face (``params``, Table 5.1 by default) vs Pinocchio face (``model``).

    Every quantity both faces share, with the registry's tolerances grown for ``params``'
    magnitudes (:mod:`pelican_pin.verify.tolerances`).
    """
    from .. import analytic, pin_face

    states = sampled_states(samples, seed, params)
    factors = arm_factors(params)
    checks = []
    for name, qty in FACE_QUANTITIES.items():
        if qty.group == "derivatives":
            continue
        args = [states[k] for k in qty.args]
        # IK targets outside the URDF's reach are a mismatch, not bad input: ask for NaN.
        kw = {"on_unreachable": "nan"} if name == "ik" else {}
        expected = getattr(analytic, name)(*args, params=params, **kw)
        got = getattr(pin_face, name)(*args, model=model, **kw)
        err, why = _compare(name, expected, got)
        factor = factors[qty.rounding]
        checks.append(Check.of(name, err, qty.tol * factor, "faces", why or _why(qty.why, factor)))
    n_hand = int(states["n_hand"])
    extras = {"faces": {"random_states": samples, "hand_picked_states": n_hand, "seed": seed}}
    return checks, extras
