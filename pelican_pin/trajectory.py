"""The reference trajectory of Sect. 5.4, eq. (5.7), and what it demands of the arm.

``qd_i(t) = b_i (1 - e^{-2 t³}) + c_i (1 - e^{-2 t³}) sin(ω_i t)`` with ``b = (π/4, π/3)`` rad,
``c = (π/9, π/6)`` rad and ``ω = (4, 3)`` rad/s (Fig. 5.5). Times are in seconds, ``t >= 0``.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._extras import require
from ._io import figure_path, write_figure
from ._validate import as_float_array, as_vectors
from .analytic import AnalyticFace
from .errors import PelicanError
from .params import PELICAN, PELICAN_LIMITS, JointLimits, PelicanParams

__all__ = [
    "OMEGA",
    "B",
    "C",
    "PeakDemands",
    "peak_demands",
    "plot_reference",
    "reference",
    "register_cli",
    "required_torque",
    "verify_section",
]

#: Eq. (5.7): offsets b_i (rad), amplitudes c_i (rad), frequencies ω_i (rad/s).
B = (math.pi / 4, math.pi / 3)
C = (math.pi / 9, math.pi / 6)
OMEGA = (4.0, 3.0)


def _times(t: Any) -> np.ndarray:
    t = as_float_array("t", t)
    if np.any(t < 0):
        raise PelicanError(
            f"t must be >= 0 s (eq. (5.7) starts at t = 0), got a minimum of {float(t.min()):.6g}"
        )
    return t


def reference(
    t: Any,
    b: Any = B,
    c: Any = C,
    omega: Any = OMEGA,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (5.7) and its exact derivatives: ``(qd, dqd, ddqd)``, each of shape ``t.shape + (2,)``.

    With ``s(t) = 1 - e^{-2t³}`` and ``f_i(t) = b_i + c_i sin(ω_i t)``, ``qd = s f``,
    ``q̇d = s' f + s f'``, ``q̈d = s'' f + 2 s' f' + s f''``, where ``s' = 6t² e^{-2t³}`` and
    ``s'' = (12t - 36t⁴) e^{-2t³}``. At ``t = 0`` all three vanish; for large ``t``, ``qd``
    oscillates about ``b`` as ``b + c sin(ω t)``. A scalar ``t`` gives arrays of shape (2,).
    ``b``, ``c``, ``omega`` are pairs (joint 1, joint 2) overriding the book's values.
    """
    t = _times(t)
    b = as_vectors("b", b)
    c = as_vectors("c", c)
    omega = as_vectors("omega", omega)
    if b.ndim != 1 or c.ndim != 1 or omega.ndim != 1:
        raise PelicanError("b, c and omega must each be a pair (joint 1, joint 2), shape (2,)")
    tt = t[..., None]
    e = np.exp(-2.0 * tt**3)
    s = 1.0 - e
    ds = 6.0 * tt**2 * e
    dds = (12.0 * tt - 36.0 * tt**4) * e
    sin, cos = np.sin(omega * tt), np.cos(omega * tt)
    f = b + c * sin
    df = c * omega * cos
    ddf = -c * omega**2 * sin
    return s * f, ds * f + s * df, dds * f + 2.0 * ds * df + s * ddf


def _face(face: Any) -> Any:
    if face is None:
        return AnalyticFace(PELICAN)
    if isinstance(face, PelicanParams):
        return AnalyticFace(face)
    if not hasattr(face, "torque"):
        raise PelicanError(
            f"face must be a face object (AnalyticFace, PinocchioFace), a PelicanParams or None; "
            f"got {type(face).__name__}, which has no torque()"
        )
    return face


def required_torque(t: Any, face: Any = None, **reference_args: Any) -> np.ndarray:
    """Torque ``τ = M(qd) q̈d + C(qd, q̇d) q̇d + g(qd)`` along eq. (5.7), N m, ``t.shape + (2,)``.

    ``face``: None (analytic, Table 5.1), a :class:`~pelican_pin.PelicanParams` or a face (the
    Pinocchio face gives ``rnea``'s torques). ``reference_args`` go to :func:`reference`.
    """
    face = _face(face)
    qd, dqd, ddqd = reference(t, **reference_args)
    return np.asarray(face.torque(qd, dqd, ddqd))


@dataclass(frozen=True)
class PeakDemands:
    """Peak ``|τ_i|`` (N m) and ``|q̇d_i|`` (rad/s) along eq. (5.7) on ``[0, t_final]``.

    ``*_ratio`` are peak / limit per joint (``< 1``: inside the limits); ``t_peak_*`` the times.
    """

    t_final: float
    dt: float
    peak_torque: tuple[float, float]
    peak_speed: tuple[float, float]
    peak_acceleration: tuple[float, float]
    t_peak_torque: tuple[float, float]
    t_peak_speed: tuple[float, float]
    effort_limit: tuple[float, float]
    velocity_limit: tuple[float, float]
    torque_ratio: tuple[float, float]
    speed_ratio: tuple[float, float]

    @property
    def within_limits(self) -> bool:
        return max(*self.torque_ratio, *self.speed_ratio) <= 1.0


def _positive(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise PelicanError(f"{name} must be a number > 0, got {value!r}")
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise PelicanError(f"{name} must be a finite number > 0, got {value!r}")
    return value


def _grid(t_final: Any, dt: Any) -> np.ndarray:
    t_final, dt = _positive("t_final", t_final), _positive("dt", dt)
    if t_final / dt > 1e8:
        raise PelicanError(f"t_final / dt = {t_final / dt:.3g} time steps is too many (max 1e8)")
    n = math.floor(t_final / dt + 1e-9)
    t = np.arange(n + 1) * dt
    return t if t[-1] >= t_final - 1e-12 else np.append(t, t_final)


def _pair(a: np.ndarray) -> tuple[float, float]:
    return float(a[0]), float(a[1])


def peak_demands(
    t_final: float = 10.0,
    dt: float = 1e-3,
    limits: JointLimits = PELICAN_LIMITS,
    face: Any = None,
) -> PeakDemands:
    """Peak torques and speeds of eq. (5.7) on the grid ``0, dt, ..., t_final`` vs ``limits``.

    The grid maximum is within ``O(dt²)`` of the true one (about 1e-5 relative for the default
    step). ``face`` as in :func:`required_torque`.
    """
    if not isinstance(limits, JointLimits):
        raise PelicanError(f"limits must be a JointLimits, got {type(limits).__name__}")
    t = _grid(t_final, dt)
    face = _face(face)
    qd, dqd, ddqd = reference(t)
    tau = np.abs(np.asarray(face.torque(qd, dqd, ddqd)))
    spd, acc = np.abs(dqd), np.abs(ddqd)
    it, iv = tau.argmax(axis=0), spd.argmax(axis=0)
    peak_t, peak_v = tau.max(axis=0), spd.max(axis=0)
    eff, vel = np.array(limits.effort), np.array(limits.velocity)
    return PeakDemands(
        t_final=float(t[-1]),
        dt=float(dt),
        peak_torque=_pair(peak_t),
        peak_speed=_pair(peak_v),
        peak_acceleration=_pair(acc.max(axis=0)),
        t_peak_torque=_pair(t[it]),
        t_peak_speed=_pair(t[iv]),
        effort_limit=_pair(eff),
        velocity_limit=_pair(vel),
        torque_ratio=_pair(peak_t / eff),
        speed_ratio=_pair(peak_v / vel),
    )


# --- pelican-pin verify ----------------------------------------------------------------------------


def verify_section(
    model: Any, samples: int = 2000, seed: int = 0, params: PelicanParams = PELICAN
) -> tuple[list[Any], dict[str, Any]]:
    """Checks for ``pelican-pin verify``: eq. (5.7), its torques (analytic vs ``rnea``), limits.

    ``model`` is the Pinocchio model of ``params``; its ``effortLimit`` and ``velocityLimit``
    (from the URDF) are the limits. ``samples`` seeded random times in [0, 10] s compare the
    analytic torque with ``pinocchio.rnea`` and the derivatives with central differences.
    Returns ``(checks, {"trajectory": ...})``.
    """
    import pinocchio as pin

    from .report import Check

    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise PelicanError(f"samples must be an int >= 1, got {samples!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise PelicanError(f"seed must be an int >= 0, got {seed!r}")
    sec = "trajectory"
    face = AnalyticFace(params)
    rng = np.random.default_rng(seed)
    t = rng.uniform(0.0, 10.0, int(samples))
    qd, dqd, ddqd = reference(t)
    tau = face.torque(qd, dqd, ddqd)
    data = model.createData()
    tau_pin = np.array([pin.rnea(model, data, a, b, c) for a, b, c in zip(qd, dqd, ddqd)])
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

    limits = JointLimits(
        effort=tuple(float(x) for x in model.effortLimit),
        velocity=tuple(float(x) for x in model.velocityLimit),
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
        # Torques are ~10 N m; both evaluations round at ~1e-15 relative: 1e-9 N m is generous.
        Check.of("τ along (5.7): analytic vs rnea", err_rnea, 1e-9, sec, f"{samples} times"),
    ]
    for j, joint in enumerate(("shoulder", "elbow")):
        checks.append(
            Check.of(
                f"peak |τ{j + 1}| along (5.7) <= effort limit ({joint})",
                peaks.peak_torque[j],
                peaks.effort_limit[j],
                sec,
                f"N m, at t = {peaks.t_peak_torque[j]:.3f} s, grid step {peaks.dt:g} s",
            )
        )
    for j, joint in enumerate(("shoulder", "elbow")):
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
            "parameters": {"b": list(B), "c": list(C), "omega": list(OMEGA)},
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
            "samples": int(samples),
        }
    }
    return checks, extra


# --- Fig. 5.5 ---------------------------------------------------------------------------------------


def plot_reference(
    out: str | Path, t_final: float = 10.0, dt: float = 1e-3, dpi: int = 120
) -> Path:
    """Draw Fig. 5.5 (eq. (5.7), both joints, in rad) and the required torques to ``out``.

    The format follows the suffix (``.png``, ``.pdf`` or ``.svg``). The path, the arguments
    and matplotlib (the ``plot`` extra) are checked before anything is computed; the file is
    written atomically. Returns the path written.
    """
    out = figure_path(out, "figure")
    if isinstance(dpi, bool) or not isinstance(dpi, int) or not 20 <= dpi <= 1200:
        raise PelicanError(f"dpi must be an int in [20, 1200], got {dpi!r}")
    t = _grid(t_final, dt)
    require("matplotlib", "plot_reference (pelican-pin plot reference)")
    # A bare Figure renders with Agg and leaves pyplot's global backend and state alone.
    from matplotlib.figure import Figure

    qd, _, _ = reference(t)
    tau = required_torque(t)
    limits = PELICAN_LIMITS.effort
    fig = Figure(figsize=(7.0, 6.0))
    ax_q, ax_t = fig.subplots(2, 1, sharex=True)
    for j, style in enumerate(("-", "--")):
        ax_q.plot(t, qd[:, j], style, label=f"$q_{{d{j + 1}}}$")
        ax_t.plot(
            t,
            tau[:, j],
            style,
            label=f"$\\tau_{j + 1}$ (peak {np.abs(tau[:, j]).max():.2f} N m, "
            f"limit {limits[j]:g} N m)",
        )
    ax_q.set_ylabel("desired position [rad]")
    ax_q.set_title("Reference trajectory, eq. (5.7) (Fig. 5.5)")
    ax_t.set_ylabel("required torque [N m]")
    ax_t.set_xlabel("time t [s]")
    ax_t.set_title("Torque it requires (inverse dynamics, Table 5.1)")
    for ax in (ax_q, ax_t):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    fig.tight_layout()
    return write_figure(out, fig, dpi=dpi)


def _plot_reference_command(args: argparse.Namespace) -> int:
    path = plot_reference(args.out, t_final=args.t_final)
    print(f"wrote {path}")
    return 0


def register_cli(subparsers: Any) -> None:
    """Add ``pelican-pin plot reference --out FILE.png [--t-final T]``."""
    plot = subparsers.add_parser("plot", help="draw a figure of chapter 5 with matplotlib")
    figures = plot.add_subparsers(dest="figure", metavar="FIGURE")
    figures.required = True
    ref = figures.add_parser(
        "reference",
        help="Fig. 5.5: the reference trajectory (5.7) in rad, and the torques it requires",
    )
    ref.add_argument("--out", required=True, help="image file to write (.png, .pdf or .svg)")
    ref.add_argument("--t-final", type=float, default=10.0, help="end time in seconds (default 10)")
    ref.set_defaults(func=_plot_reference_command)
