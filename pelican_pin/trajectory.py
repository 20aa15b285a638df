"""The reference trajectory of Sect. 5.4, eq. (5.7), and what it demands of the arm.

``qd_i(t) = b_i (1 - e^{-2 t³}) + c_i (1 - e^{-2 t³}) sin(ω_i t)`` with offsets
``b = (π/4, π/3)`` rad, amplitudes ``c = (π/9, π/6)`` rad and frequencies ``ω = (4, 3)`` rad/s
(Fig. 5.5). Times are in seconds, ``t >= 0``. The check of these formulas against Pinocchio is
:mod:`pelican_pin.verify.trajectory`; Fig. 5.5 is drawn by ``pelican-pin plot reference``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ._validate import as_float_array, as_vectors, limits_or_book, positive_time
from .errors import PelicanError
from .face import as_face
from .params import JointLimits

if TYPE_CHECKING:
    from .face import Face, FaceName
    from .params import PelicanParams

__all__ = [
    "AMPLITUDE",
    "OFFSET",
    "OMEGA",
    "Motion",
    "PeakDemands",
    "peak_demands",
    "reference",
    "required_torque",
    "time_grid",
]

#: Eq. (5.7): the offsets ``b_i`` (rad), the values ``qd`` settles about (joint 1, joint 2).
OFFSET = (math.pi / 4, math.pi / 3)
#: Eq. (5.7): the amplitudes ``c_i`` (rad) of the oscillation about the offsets.
AMPLITUDE = (math.pi / 9, math.pi / 6)
#: Eq. (5.7): the frequencies ``ω_i`` (rad/s) of the oscillation.
OMEGA = (4.0, 3.0)


class Motion(NamedTuple):
    """A motion and its exact derivatives, each of shape ``t.shape + (2,)``."""

    q: np.ndarray  # rad
    dq: np.ndarray  # rad/s
    ddq: np.ndarray  # rad/s²


def _times(t: Any) -> np.ndarray:
    t = as_float_array("t", t)
    if np.any(t < 0):
        raise PelicanError(
            f"t must be >= 0 s (eq. (5.7) starts at t = 0), got a minimum of {float(t.min()):.6g}"
        )
    return t


def reference(t: Any, *, b: Any = OFFSET, c: Any = AMPLITUDE, omega: Any = OMEGA) -> Motion:
    """Eq. (5.7) and its exact derivatives: ``(qd, q̇d, q̈d)``, each of shape ``t.shape + (2,)``.

    With ``s(t) = 1 - e^{-2t³}`` and ``f_i(t) = b_i + c_i sin(ω_i t)``, ``qd = s f``,
    ``q̇d = s' f + s f'``, ``q̈d = s'' f + 2 s' f' + s f''``, where ``s' = 6t² e^{-2t³}`` and
    ``s'' = (12t - 36t⁴) e^{-2t³}``. At ``t = 0`` all three vanish; for large ``t``, ``qd``
    oscillates about ``b`` as ``b + c sin(ω t)``. A scalar ``t`` gives arrays of shape (2,).
    ``b``, ``c``, ``omega`` are pairs (joint 1, joint 2) overriding the book's values
    (:data:`OFFSET`, :data:`AMPLITUDE`, :data:`OMEGA`).
    """
    t = _times(t)
    b = as_vectors("b", b)
    c = as_vectors("c", c)
    omega = as_vectors("omega", omega)
    if b.ndim != 1 or c.ndim != 1 or omega.ndim != 1:
        raise PelicanError("b, c and omega must each be a pair (joint 1, joint 2), shape (2,)")
    return _motion(t[..., None], b, c, omega)


def book_reference(t: float) -> Motion:
    """Eq. (5.7) with the book's constants at one time ``t >= 0`` s, a float, unchecked: the
    controllers' default desired motion, evaluated at every stage of a simulation. The same
    bits as ``reference(t)`` (the same numpy loops, on the same one-element array)."""
    return _motion(np.array([t]), *_BOOK)


_BOOK = tuple(np.array(v) for v in (OFFSET, AMPLITUDE, OMEGA))


def _motion(tt: np.ndarray, b: np.ndarray, c: np.ndarray, omega: np.ndarray) -> Motion:
    """Eq. (5.7) at times ``tt`` with a trailing axis ``(..., 1)`` (no checks)."""
    # e^{-2t³} is exactly 0 from t = 7.2 s: the envelope's time stops at 10 s, the same bits,
    # so that t⁴ e^{-2t³} is 0, not inf · 0 = NaN, at any later time
    te = np.minimum(tt, 10.0)
    e = np.exp(-2.0 * te**3)
    s = 1.0 - e
    ds = 6.0 * te**2 * e
    dds = (12.0 * te - 36.0 * te**4) * e
    sin, cos = np.sin(omega * tt), np.cos(omega * tt)
    f = b + c * sin
    df = c * omega * cos
    ddf = -c * omega**2 * sin
    return Motion(s * f, ds * f + s * df, dds * f + 2.0 * ds * df + s * ddf)


def required_torque(
    t: Any,
    *,
    face: Face | PelicanParams | FaceName | None = None,
    params: PelicanParams | None = None,
    b: Any = OFFSET,
    c: Any = AMPLITUDE,
    omega: Any = OMEGA,
) -> np.ndarray:
    """Torque ``τ = M(qd) q̈d + C(qd, q̇d) q̇d + g(qd)`` along eq. (5.7), N m, ``t.shape + (2,)``.

    ``face``, ``params``: as :func:`pelican_pin.face.as_face` takes them: None (analytic, of
    ``params``, default Table 5.1), a :class:`~pelican_pin.PelicanParams`, ``"analytic"``,
    ``"pinocchio"`` or a face object (the Pinocchio face gives ``rnea``'s torques), which
    ``params`` may only repeat. ``b``, ``c``, ``omega`` go to :func:`reference`.
    """
    arm = as_face(face, params=params)
    qd, dqd, ddqd = reference(t, b=b, c=c, omega=omega)
    return np.asarray(arm.torque(qd, dqd, ddqd))


def time_grid(*, t_final: float = 10.0, dt: float = 1e-3) -> np.ndarray:
    """The sample times ``0, dt, 2 dt, ..., t_final`` (s): always from 0 to ``t_final`` (the
    last step may be shorter; a ``t_final`` shorter than ``dt`` gives ``[0, t_final]``)."""
    t_final, dt = positive_time("t_final", t_final), positive_time("dt", dt)
    if t_final / dt > 1e8:
        raise PelicanError(f"t_final / dt = {t_final / dt:.3g} time steps is too many (max 1e8)")
    t = np.arange(math.floor(t_final / dt) + 1) * dt
    # the last step lands on t_final, up to rounding; a t_final shorter than dt (even within
    # rounding of 0) is one short step: t = 0 is never overwritten
    if len(t) > 1 and t_final - t[-1] <= 1e-9 * dt:
        t[-1] = t_final
        return t
    return np.append(t, t_final)  # a shorter last step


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


def _pair(a: np.ndarray) -> tuple[float, float]:
    return float(a[0]), float(a[1])


def peak_demands(
    *,
    t_final: float = 10.0,
    dt: float = 1e-3,
    limits: JointLimits | None = None,
    face: Face | PelicanParams | FaceName | None = None,
    params: PelicanParams | None = None,
    b: Any = OFFSET,
    c: Any = AMPLITUDE,
    omega: Any = OMEGA,
) -> PeakDemands:
    """Peak torques and speeds of eq. (5.7) on :func:`time_grid` ``(t_final, dt)`` vs ``limits``.

    ``limits`` None: the Pelican's (:data:`pelican_pin.PELICAN_LIMITS`). The grid maximum is
    within ``O(dt²)`` of the true one (about 1e-5 relative for the default step). ``face`` and
    ``params`` as in :func:`required_torque`; ``b``, ``c``, ``omega`` go to :func:`reference`.
    """
    limits = limits_or_book(limits)
    t = time_grid(t_final=t_final, dt=dt)
    arm = as_face(face, params=params)
    qd, dqd, ddqd = reference(t, b=b, c=c, omega=omega)
    tau = np.abs(np.asarray(arm.torque(qd, dqd, ddqd)))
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
