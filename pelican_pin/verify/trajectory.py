"""The ``trajectory`` section of ``pelican-pin verify``: eq. (5.7), its torques and the limits.

The formulas are :mod:`pelican_pin.trajectory`'s; this section checks them three ways: the
reference starts at rest, its derivatives agree with central differences, and the torque it
requires from the analytic face agrees with Pinocchio's ``rnea`` on the URDF. Then the peak
torques and speeds are compared with the URDF's effort and velocity limits.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .. import pin_face
from .._validate import count, params_or_book
from ..face import as_face
from ..params import JointLimits, PelicanParams
from ..report import Check
from ..trajectory import AMPLITUDE, OFFSET, OMEGA, peak_demands, reference
from .tolerances import arm_factors

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["verify_section"]

_JOINTS = ("shoulder", "elbow")


def verify_section(
    model: pin.Model, samples: int = 2000, seed: int = 0, params: PelicanParams | None = None
) -> tuple[list[Check], dict[str, Any]]:
    """Checks for ``pelican-pin verify``: eq. (5.7), its torques (analytic vs ``rnea``), limits.

    ``model`` is the Pinocchio model of ``params`` (None: Table 5.1); its ``effortLimit`` and
    ``velocityLimit`` (from the URDF) are the limits. ``samples`` seeded random times in
    [0, 10] s compare the analytic torque with ``pinocchio.rnea`` and the derivatives with
    central differences. Returns ``(checks, {"trajectory": ...})``.
    """
    samples = count("samples", samples, 1)
    seed = count("seed", seed, 0)
    sec = "trajectory"
    face = as_face(params_or_book(params))
    rng = np.random.default_rng(seed)
    t = rng.uniform(0.0, 10.0, samples)
    qd, dqd, ddqd = reference(t)
    tau = face.torque(qd, dqd, ddqd)
    tau_pin = pin_face.torque(qd, dqd, ddqd, model=model)
    err_rnea = float(np.abs(tau - tau_pin).max())

    # Central differences, step h: truncation h²/6 · |third derivative| (tens to hundreds of
    # rad/s³ and rad/s⁴ here) is below 1e-8, rounding ~1e-16 · |q| / h ≈ 1e-11; measured ~5e-9.
    # 1e-6 passes any correct formula and fails a wrong term (a missing 2 s'f' is ~1 rad/s²).
    h = 1e-5
    tc = t + h  # keep t - h >= 0
    qp, dqp, _ = reference(tc + h)
    qm, dqm, _ = reference(tc - h)
    _, dq0, ddq0 = reference(tc)
    err_fd = float(
        max(np.abs((qp - qm) / (2 * h) - dq0).max(), np.abs((dqp - dqm) / (2 * h) - ddq0).max())
    )
    start = float(np.abs(np.stack(reference(0.0))).max())

    effort, velocity = model.effortLimit, model.velocityLimit
    limits = JointLimits(
        effort=(float(effort[0]), float(effort[1])),
        velocity=(float(velocity[0]), float(velocity[1])),
    )
    peaks = peak_demands(limits=limits, face=face)
    checks = [
        Check.of("(5.7): qd, q̇d, q̈d = 0 at t = 0", start, 1e-15, sec, "exact zeros"),
        Check.of(
            "(5.7): derivatives vs central differences",
            err_fd,
            1e-6,
            sec,
            f"{samples} times, step {h:g} s",
        ),
        # Torques are ~10 N m; both evaluations round at ~1e-15 relative: 1e-9 N m is generous
        # (grown for another arm's magnitudes, :mod:`pelican_pin.verify.tolerances`).
        Check.of(
            "τ along (5.7): analytic vs rnea",
            err_rnea,
            1e-9 * arm_factors(face.params)["dynamics"],
            sec,
            f"{samples} times",
        ),
    ]
    for j, joint in enumerate(_JOINTS):
        checks.append(
            Check.of(
                f"peak |τ{j + 1}| along (5.7) <= effort limit ({joint})",
                peaks.peak_torque[j],
                peaks.effort_limit[j],
                sec,
                f"N m, at t = {peaks.t_peak_torque[j]:.3f} s, grid step {peaks.dt:g} s",
            )
        )
    for j, joint in enumerate(_JOINTS):
        checks.append(
            Check.of(
                f"peak |q̇d{j + 1}| along (5.7) <= velocity limit ({joint})",
                peaks.peak_speed[j],
                peaks.velocity_limit[j],
                sec,
                f"rad/s, at t = {peaks.t_peak_speed[j]:.3f} s",
            )
        )
    extra = {
        "trajectory": {
            "parameters": {"b": list(OFFSET), "c": list(AMPLITUDE), "omega": list(OMEGA)},
            "t_final": peaks.t_final,
            "dt": peaks.dt,
            "peak_torque": list(peaks.peak_torque),
            "t_peak_torque": list(peaks.t_peak_torque),
            "effort_limit": list(peaks.effort_limit),
            "torque_ratio": list(peaks.torque_ratio),
            "peak_speed": list(peaks.peak_speed),
            "t_peak_speed": list(peaks.t_peak_speed),
            "velocity_limit": list(peaks.velocity_limit),
            "speed_ratio": list(peaks.speed_ratio),
            "peak_acceleration": list(peaks.peak_acceleration),
            "within_limits": peaks.within_limits,
            "max_abs_torque_vs_rnea": err_rnea,
            "max_abs_derivative_vs_fd": err_fd,
            "samples": samples,
        }
    }
    return checks, extra
