"""The closed loop's one right-hand side, which every integrator of :mod:`pelican_pin.sim` calls.

The state is augmented: ``(q, q̇, z, W)`` with ``z`` the controller's state (PID's integral)
and ``W`` the work of the applied torque, so that ``E - E(0) - W`` measures the integrator's
energy error alone. Its derivative is the state-space form of Sect. 5.3 with the controller
closed around it::

    τ = sat(u(t, q, q̇, z))      q̈ = M(q)⁻¹ (τ - C(q, q̇) q̇ - g(q))      ż = u.state_derivative
    d/dt (q, q̇, z, W) = (q̇, q̈, ż, q̇ᵀ τ)

Under sample and hold (digital control) the controller's torque and ``ż`` are given, held from
the last sample, instead of evaluated. A state that is not finite ends the run: the integrators
turn :class:`NonFiniteError` into the :class:`PelicanError` of :func:`diverged`. A controller
whose torques are of the wrong shape, or NaN or inf at a finite state, is reported by
:func:`torque_error` with the time; both are looked for only once something failed.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from .._rk4 import MAX_SPEED
from ..control import Controller
from ..errors import PelicanError
from ..face import Face

__all__ = [
    "Held",
    "NonFiniteError",
    "RightHandSide",
    "Stage",
    "controller_failed",
    "diverged",
    "finite",
    "fits",
    "torque_error",
]

#: A held sample: the controller's torque and state derivative (None when stateless).
Held = tuple[np.ndarray, np.ndarray | None]


class Stage(NamedTuple):
    """The right-hand side at one state: ``q̈``, ``ż`` (None when stateless), the commanded
    torque (before saturation) and the power ``q̇ᵀτ`` of the applied one."""

    ddq: np.ndarray
    dz: np.ndarray | None
    tau_cmd: np.ndarray
    power: np.ndarray


class NonFiniteError(Exception):
    """The right-hand side met a NaN or inf state; ``args[0]``, when given, is its time."""


def finite(*arrays: np.ndarray | None) -> bool:
    """True when every entry of every array (None skipped) is finite."""
    return all(a is None or bool(np.isfinite(a).all()) for a in arrays)


def fits(u: np.ndarray, want: tuple[int, ...]) -> bool:
    """True when ``u`` holds real numbers, a pair (joint 1, joint 2) per state or one for the
    batch, and broadcasts to the shape ``want`` (not beyond): as a controller's call checks."""
    if u.dtype.kind not in "iuf" or u.ndim == 0 or u.shape[-1] != 2:
        return False
    try:
        return np.broadcast_shapes(u.shape, want) == want
    except ValueError:
        return False


def shape_error(t: float, u: Any, want: tuple[int, ...]) -> PelicanError | None:
    """The error for torques ``u`` that the controller returned at ``t`` and that are not real
    and broadcastable to ``want``; None when they are."""
    try:
        arr = np.asarray(u)
        what = f"{arr.dtype} torques of shape {arr.shape}"
    except (ValueError, TypeError):  # ragged lists and the like
        arr, what = np.asarray(None), f"a {type(u).__name__} that is not an array"
    if not fits(arr, want):
        return PelicanError(
            f"the controller returned {what} at t = {t:.6g} s; it must return real torques of "
            f"shape {want} (or broadcastable to it) at every instant, as it did at t = 0"
        )
    return None


def torque_error(t: float, u: Any, want: tuple[int, ...]) -> PelicanError | None:
    """The error for torques ``u`` that the controller returned at ``t`` (at a finite state)
    and that are not real, finite and broadcastable to ``want``; None when they are."""
    bad = shape_error(t, u, want)
    if bad is not None:
        return bad
    if not np.isfinite(np.asarray(u)).all():
        return PelicanError(
            f"the controller returned NaN or inf torques at t = {t:.6g} s, from a finite state; "
            "it must return finite torques, N m (if it overflowed on a state grown huge, the run "
            "diverged: try a smaller dt)"
        )
    return None


class RightHandSide:
    """``d/dt (q, q̇, z, W)`` of the closed loop of ``controller`` on ``face``.

    ``effort``: the torque limits (clipped), or None to apply the commanded torque as it is.
    """

    def __init__(self, controller: Controller, face: Face, effort: np.ndarray | None) -> None:
        self.controller = controller
        self.nz = controller.state_dim
        self.effort = effort
        self._evaluate = controller.evaluate
        self._state_derivative = controller.state_derivative
        self._forward_dynamics = face.forward_dynamics

    def sample(self, t: float, q: np.ndarray, dq: np.ndarray, z: np.ndarray | None) -> Held:
        """The controller's torque and ``ż`` at ``(t, q, q̇, z)``: what sample and hold holds,
        and what every stage evaluates. Checked alike on every path: a controller raising at a
        finite state gives :func:`controller_failed`'s error (at a state not finite,
        :class:`NonFiniteError`: divergence); torques that are not pairs broadcastable to the
        batch, or a ``ż`` not of ``z``'s shape, a :class:`PelicanError` naming ``t``. NaN
        torques are left to the caller (divergence or the controller's fault)."""
        try:
            u = self._evaluate(t, q, dq, z)
            dz = self._state_derivative(t, q, dq, z) if self.nz else None
        except Exception as exc:
            if not finite(q, dq, z):
                raise NonFiniteError(t) from None
            if isinstance(exc, PelicanError):
                raise
            raise controller_failed(t, exc) from exc
        if not (type(u) is np.ndarray and u.dtype.kind == "f" and u.shape[-1:] == (2,)):
            bad = shape_error(t, u, q.shape)  # (a scalar was broadcast over both joints)
            if bad is not None:
                raise bad
        if dz is not None and not (
            type(dz) is np.ndarray and z is not None and dz.shape == z.shape
        ):
            _check_state_derivative(t, dz, z)
        return u, dz

    def clip(self, tau_cmd: np.ndarray) -> np.ndarray:
        """The applied torque: ``tau_cmd`` clipped to the effort limits (if they apply)."""
        lim = self.effort
        return tau_cmd if lim is None else np.clip(tau_cmd, -lim, lim)

    def __call__(
        self,
        t: float,
        q: np.ndarray,
        dq: np.ndarray,
        z: np.ndarray | None,
        held: Held | None = None,
    ) -> Stage:
        """The derivative at ``(t, q, q̇, z)``; ``held``: the sampled torque and ``ż`` to use.

        Raises :class:`NonFiniteError` (with ``t``) when the controller or the dynamics fail
        on a state that is not finite: that is divergence, whoever noticed it. At a finite
        state, torques of the wrong shape or NaN raise :func:`torque_error`'s error.
        """
        tau_cmd, dz = self.sample(t, q, dq, z) if held is None else held
        try:
            tau = self.clip(tau_cmd)
            ddq = self._forward_dynamics(q, dq, tau)
        except Exception:
            if not finite(q, dq, z):
                raise NonFiniteError(t) from None
            bad = torque_error(t, tau_cmd, q.shape)  # only now: no cost while all is well
            if bad is None:
                raise
            raise bad from None
        pw = dq[..., 0] * tau[..., 0] + dq[..., 1] * tau[..., 1]  # q̇ᵀτ, cheaper than a reduce
        return Stage(ddq, dz, tau_cmd, pw)


def _check_state_derivative(t: float, dz: Any, z: np.ndarray | None) -> None:
    """Raise unless the controller's ``ż`` at ``t`` broadcasts to the shape of its state."""
    want = None if z is None else z.shape
    try:
        np.broadcast_to(np.asarray(dz, dtype=float), want)  # type: ignore[arg-type]
        return
    except (ValueError, TypeError):
        pass
    raise PelicanError(
        f"the controller's state_derivative returned shape {np.shape(dz)} at t = {t:.6g} s; it "
        f"must return shape {want} (the batch and state_dim) at every instant, as at t = 0"
    )


def controller_failed(t: float, exc: Exception) -> PelicanError:
    """The error for a controller that raised ``exc`` at ``t``, at a finite state."""
    return PelicanError(f"the controller failed at t = {t:.6g} s: {type(exc).__name__}: {exc}")


def diverged(t: float, method: str, dt: float, period: float | None = None) -> PelicanError:
    """The error for a run whose state became NaN or inf, or a joint speed passed
    :data:`pelican_pin._rk4.MAX_SPEED`, near ``t``."""
    if period is not None:
        advice = (
            f"the control period {period:g} s (sample and hold) or the step dt = {dt:g} s is "
            "too long for this controller: a sampled loop goes unstable when the period is "
            "long against the closed loop's fastest mode; use a shorter control_period "
            "(--control-period), a smaller dt (--dt), or lower the controller's gains"
        )
    elif method == "dop853":
        advice = (
            f"DOP853 adapts its own step (dt = {dt:g} s is only the output grid), so the closed "
            "loop itself blows up: check the controller's gains and the torque limits, or "
            "compare with method 'rk4' at a small dt"
        )
    else:
        advice = (
            f"the step dt = {dt:g} s is too large for this arm and controller: use a smaller "
            f"dt (e.g. {dt / 10:g} s; --dt on the command line)"
            + (", or method 'rk4'" if method == "euler" else "")
            + ", or lower the controller's gains"
        )
    return PelicanError(
        f"the simulation diverged at t = {t:.6g} s (the state became NaN or inf, or a joint "
        f"speed passed {MAX_SPEED:g} rad/s; method {method!r}): {advice}"
    )
