"""The ``derivatives`` section of ``pelican-pin verify``: derivatives and regressor, both faces.

:func:`derivatives_section` evaluates every quantity of the ``derivatives`` group of
:data:`pelican_pin.quantities.FACE_QUANTITIES` with the book's closed form (Table 5.1) and with
Pinocchio on the URDF (``model``) at the states of :func:`pelican_pin.verify.states.sampled_states`
(seeded random states plus the hand-picked poses), and reports the largest absolute difference
of any entry, against the registry's tolerance. Three more checks tie the regressor and
the RNEA derivatives to Pinocchio's own algorithms: ``∂τ/∂q̈`` of ``computeRNEADerivatives``
against the closed-form ``M``; ``computeJointTorqueRegressor`` times the model's dynamic
parameters against ``rnea``; the closed-form ``Y`` times the model's base parameters against
``rnea``.

The tolerances and their reasons are in :mod:`pelican_pin.quantities`; for an arm other than
Table 5.1's they grow as :mod:`pelican_pin.verify.tolerances` says.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..params import PELICAN, PelicanParams
from ..pin_face.context import per_state
from ..quantities import FACE_QUANTITIES
from ..report import Check
from .faces import _compare, _why
from .states import sampled_states
from .tolerances import arm_factors

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["derivatives_section"]


def derivatives_section(
    model: pin.Model, samples: int, seed: int, params: PelicanParams = PELICAN
) -> tuple[list[Check], dict[str, Any]]:
    """Analytic face (``params``, Table 5.1 by default) vs Pinocchio face (``model``) for every
    derivative, the regressor and the base parameters, plus three ties to Pinocchio's
    algorithms. The tolerances are the book arm's grown for ``params``' magnitudes (like the faces
    section's, :mod:`pelican_pin.verify.tolerances`)."""
    import pinocchio as pin

    from .. import analytic, pin_face

    states = sampled_states(samples, seed, params)
    factors = arm_factors(params)
    dyn = factors["dynamics"]
    checks = []
    for name, qty in FACE_QUANTITIES.items():
        if qty.group != "derivatives":
            continue
        args = [states[k] for k in qty.args]
        want = getattr(analytic, name)(*args, params=params)
        got = getattr(pin_face, name)(*args, model=model)
        err, why = _compare(name, want, got)
        factor = factors[qty.rounding]
        checks.append(
            Check.of(name, err, qty.tol * factor, "derivatives", why or _why(qty.why, factor))
        )

    q, dq, ddq = states["q"], states["dq"], states["ddq"]
    data = model.createData()
    dtau_da = per_state(
        lambda *s: pin.computeRNEADerivatives(model, data, *s)[2], [q, dq, ddq], (2, 2)
    )
    err, why = _compare("", analytic.inertia(q, params=params), dtau_da)
    checks.append(
        Check.of(
            "torque_da = inertia",
            err,
            1e-13 * dyn,
            "derivatives",
            why or _why("kg m²; entries <= 0.36", dyn),
        )
    )
    pi = np.concatenate([model.inertias[j].toDynamicParameters() for j in (1, 2)])
    rnea = pin_face.torque(q, dq, ddq, model=model)
    y_pin = per_state(
        lambda *s: pin.computeJointTorqueRegressor(model, data, *s), [q, dq, ddq], (2, 20)
    )
    err, why = _compare("", y_pin @ pi, rnea)
    checks.append(
        Check.of(
            "Pinocchio Y π = rnea",
            err,
            1e-11 * dyn,
            "derivatives",
            why or _why("N m; entries <= 25", dyn),
        )
    )
    theta = pin_face.base_parameters(model=model)
    y = analytic.regressor(q, dq, ddq, params=params)
    err, why = _compare("", np.einsum("...ij,j->...i", y, theta), rnea)
    checks.append(
        Check.of(
            "Y θ(URDF) = rnea",
            err,
            1e-11 * dyn,
            "derivatives",
            why or _why("N m; closed-form Y, θ from the model's inertias", dyn),
        )
    )
    extras = {
        "derivatives": {
            "random_states": samples,
            "hand_picked_states": int(states["n_hand"]),
            "seed": seed,
            "base_parameters": theta.tolist(),
        }
    }
    return checks, extras
