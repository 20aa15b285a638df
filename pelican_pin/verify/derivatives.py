"""The ``derivatives`` section of ``pelican-pin verify``: derivatives and regressor, both faces.

:func:`derivatives_section` evaluates every name of :data:`pelican_pin.analytic.DERIVATIVES`
with the book's closed form (Table 5.1) and with Pinocchio on the URDF (``model``) at seeded
random states plus the hand-picked poses of :data:`pelican_pin.verify.HAND_PICKED_Q`, and
reports the largest absolute difference of any entry. Three more checks tie the regressor and
the RNEA derivatives to Pinocchio's own algorithms: ``∂τ/∂q̈`` of ``computeRNEADerivatives``
against the closed-form ``M``; ``computeJointTorqueRegressor`` times the model's dynamic
parameters against ``rnea``; the closed-form ``Y`` times the model's base parameters against
``rnea``.

Tolerances: the two faces compute the same numbers by different algorithms (closed form vs
recursive spatial algebra), so they differ by a few ulps of each entry's magnitude, times the
conditioning of ``M`` (at most 35) where ``M⁻¹`` enters. Each tolerance is about 100 times the
worst rounding expected over the sampled ranges (angles over the full circle, ``|q̇| <= 3``
rad/s, ``|q̈| <= 30`` rad/s², torques within 150/15 N m); a 1 % change of any parameter moves
these quantities by many orders of magnitude more.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..params import PELICAN, PELICAN_LIMITS, PelicanParams
from ..report import Check

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["CASES", "derivatives_section"]

#: name -> (argument kinds, absolute tolerance, unit and magnitude that set it).
CASES: dict[str, tuple[tuple[str, ...], float, str]] = {
    "torque_dq": (("q", "dq", "ddq"), 1e-11, "N m/rad; entries <= 15"),
    "torque_dv": (("q", "dq"), 1e-13, "N m s/rad; |2 C| <= 2 b (|q̇1| + |q̇2|) = 0.15"),
    "gravity_dq": (("q",), 1e-12, "N m/rad; entries <= 12"),
    "coriolis_torque_dq": (("q", "dq"), 1e-12, "N m/rad; <= 0.33, Pinocchio subtracts dg/dq (12)"),
    "coriolis_torque_dv": (("q", "dq"), 1e-13, "N m s/rad; as torque_dv"),
    "inertia_inverse": (("q",), 1e-10, "1/(kg m²); entries <= 92 = 1/min λ(M), cond(M) <= 35"),
    "forward_dynamics_dq": (
        ("q", "dq", "tau"),
        1e-8,
        "1/s²; up to 1e4 (q̈ up to 1e4 rad/s² enters through ∂M/∂q2 q̈), cond(M) <= 35",
    ),
    "forward_dynamics_dv": (("q", "dq"), 1e-11, "1/s; -2 M⁻¹ C, entries <= 15"),
    "state_derivative_dx": (("x", "tau"), 1e-8, "as forward_dynamics_dq"),
    "state_derivative_dtau": (("x", "tau"), 1e-10, "as inertia_inverse"),
    "regressor": (("q", "dq", "ddq"), 1e-11, "rad/s², m/s²; entries <= 120"),
    "energy_regressor": (("q", "dq"), 1e-12, "rad²/s², m/s²; entries <= 18"),
    "base_parameters": ((), 1e-13, "kg m², kg m; entries <= 1.2"),
}

_DQ_MAX, _DDQ_MAX = 3.0, 30.0
_HAND_DQ = ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (-2.5, 2.0))
_HAND_DDQ = ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (20.0, -30.0))
_HAND_TAU = ((0.0, 0.0), (150.0, 0.0), (0.0, 15.0), (-150.0, -15.0))


def _states(samples: int, seed: int) -> dict[str, np.ndarray]:
    """Random states followed by the hand-picked poses, each with four motions."""
    from . import HAND_PICKED_Q

    rng = np.random.default_rng(seed)
    effort = np.asarray(PELICAN_LIMITS.effort)
    rand = {
        "q": rng.uniform(-np.pi, np.pi, (samples, 2)),
        "dq": rng.uniform(-_DQ_MAX, _DQ_MAX, (samples, 2)),
        "ddq": rng.uniform(-_DDQ_MAX, _DDQ_MAX, (samples, 2)),
        "tau": rng.uniform(-1.0, 1.0, (samples, 2)) * effort,
    }
    k = len(_HAND_DQ)
    hand = {
        "q": np.repeat(np.asarray(HAND_PICKED_Q), k, axis=0),
        "dq": np.tile(np.asarray(_HAND_DQ), (len(HAND_PICKED_Q), 1)),
        "ddq": np.tile(np.asarray(_HAND_DDQ), (len(HAND_PICKED_Q), 1)),
        "tau": np.tile(np.asarray(_HAND_TAU), (len(HAND_PICKED_Q), 1)),
    }
    out = {name: np.concatenate([rand[name], hand[name]]) for name in rand}
    out["x"] = np.concatenate([out["q"], out["dq"]], axis=-1)
    return out


def _error(a: Any, b: Any) -> tuple[float, str]:
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return float("inf"), f"shapes differ: {a.shape} vs {b.shape}"
    return float(np.max(np.abs(a - b), initial=0.0)), ""


def derivatives_section(
    model: pin.Model, samples: int, seed: int, params: PelicanParams = PELICAN
) -> tuple[list[Check], dict]:
    """Analytic face (``params``, Table 5.1 by default) vs Pinocchio face (``model``) for every
    derivative, the regressor and the base parameters, plus three ties to Pinocchio's
    algorithms. The tolerances are sized for the book's arm (like the faces section's)."""
    import pinocchio as pin

    from .. import analytic, pin_face

    states = _states(samples, seed)
    checks = []
    for name in analytic.DERIVATIVES:
        kinds, tol, reason = CASES[name]
        args = [states[k] for k in kinds]
        want = getattr(analytic, name)(*args, params=params)
        got = getattr(pin_face, name)(*args, model=model)
        err, why = _error(want, got)
        checks.append(Check.of(name, err, tol, "derivatives", why or reason))

    q, dq, ddq = states["q"], states["dq"], states["ddq"]
    data = model.createData()
    dtau_da = np.stack(
        [np.array(pin.computeRNEADerivatives(model, data, *s)[2]) for s in zip(q, dq, ddq)]
    )
    err, why = _error(analytic.inertia(q, params), dtau_da)
    checks.append(
        Check.of("torque_da = inertia", err, 1e-13, "derivatives", why or "kg m²; entries <= 0.36")
    )
    pi = np.concatenate([model.inertias[j].toDynamicParameters() for j in (1, 2)])
    rnea = pin_face.torque(q, dq, ddq, model=model)
    y_pin = np.stack(
        [np.array(pin.computeJointTorqueRegressor(model, data, *s)) for s in zip(q, dq, ddq)]
    )
    err, why = _error(y_pin @ pi, rnea)
    checks.append(
        Check.of("Pinocchio Y π = rnea", err, 1e-11, "derivatives", why or "N m; entries <= 25")
    )
    theta = pin_face.base_parameters(model=model)
    y = analytic.regressor(q, dq, ddq, params)
    err, why = _error(np.einsum("...ij,j->...i", y, theta), rnea)
    checks.append(
        Check.of(
            "Y θ(URDF) = rnea",
            err,
            1e-11,
            "derivatives",
            why or "N m; closed-form Y, θ from the model's inertias",
        )
    )
    extras = {
        "derivatives": {
            "random_states": samples,
            "hand_picked_states": len(q) - samples,
            "seed": seed,
            "base_parameters": theta.tolist(),
        }
    }
    return checks, extras
