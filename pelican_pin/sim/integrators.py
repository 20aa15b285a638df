"""The integrators of the closed loop: fixed-step RK4 and semi-implicit Euler, and DOP853.

All of them integrate the augmented state ``(q, q̇, z, W)`` of :mod:`pelican_pin.sim.rhs` with
its one right-hand side. ``hold`` (steps per control period) makes the control digital: the
controller is sampled at the period's first instant and its torque and ``ż`` held until the
next sample (a zero-order hold); None evaluates it at every stage (continuous control).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from .._rk4 import MAX_SPEED
from ..errors import PelicanError
from .fused import FusedRK4
from .result import SaturationMonitor
from .rhs import (
    Held,
    NonFiniteError,
    RightHandSide,
    controller_failed,
    diverged,
    torque_error,
)

__all__ = ["Trajectory", "run_dop853", "run_fixed"]


class Trajectory(NamedTuple):
    """An integrator's output at the recorded instants: ``q``, ``q̇``, ``z`` (None when the
    controller is stateless), ``W``, and the commanded torque (for DOP853 under continuous
    control, None: the caller evaluates the controller on the grid)."""

    q: np.ndarray
    dq: np.ndarray
    z: np.ndarray | None
    work: np.ndarray
    tau_cmd: np.ndarray | None


def _period(hold: int | None, dt: float) -> float | None:
    return None if hold is None else hold * dt


def run_fixed(
    rhs: RightHandSide,
    monitor: SaturationMonitor,
    q: np.ndarray,
    dq: np.ndarray,
    z: np.ndarray | None,
    grid: np.ndarray,
    rec: np.ndarray,
    method: str,
    hold: int | None,
    dt: float,
    fused: FusedRK4 | None = None,
    progress: bool = False,
) -> Trajectory:
    """RK4 or semi-implicit Euler (``q̇`` first, then ``q`` with the new ``q̇``) over ``grid``.

    ``W`` is integrated with the same method, so that ``E - E(0) - W`` measures the
    integrator's energy error alone. Records the steps ``rec`` (and the commanded torque there:
    the first stage of each step is the controller at the grid instant, so nothing is evaluated
    twice); ``monitor`` sees the commanded torque at every grid instant. ``fused``: RK4 steps
    whose stages are compiled passes (:mod:`pelican_pin.sim.fused`), with the numbers of this
    step on numpy's arithmetic (see :mod:`pelican_pin.sim` on reproducibility).
    """
    batch = q.shape[:-1]
    shape = q.shape
    nz = rhs.nz
    n_rec = len(rec)
    out_q = np.empty((n_rec, *batch, 2))
    out_dq = np.empty((n_rec, *batch, 2))
    out_u = np.empty((n_rec, *batch, 2))
    out_w = np.empty((n_rec, *batch))
    out_z = np.empty((n_rec, *batch, nz)) if nz else None
    sample, f = rhs.sample, rhs
    steps = len(grid) - 1
    w = np.zeros(batch)
    rk4 = fused if method == "rk4" else None
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=steps, unit="step", desc=f"simulate ({method})", leave=False)
    chunk = max(1, steps // 100)
    j = 0  # next record slot
    k = 0
    held: Held | None = None
    u1: Any = None
    # a diverging run overflows on its way to inf: it is detected and reported, not warned about
    with np.errstate(over="ignore", invalid="ignore"):
        try:
            for k in range(steps):
                t, h = float(grid[k]), float(grid[k + 1] - grid[k])
                if hold is not None and k % hold == 0:
                    held = sample(t, q, dq, z)
                if rk4 is not None and rk4.law:  # the controller runs inside the passes
                    nxt = rk4.step(t, h, q, dq, z, w)
                    u1 = nxt[4]
                elif rk4 is not None:
                    u1, w1 = sample(t, q, dq, z) if held is None else held
                    nxt = rk4.step(t, h, q, dq, z, w, u1, w1, held)
                else:
                    a1, w1, u1, p1 = f(t, q, dq, z, held)
                monitor.see(t, u1)
                if rec[j] == k:
                    out_q[j], out_dq[j], out_u[j], out_w[j] = q, dq, u1, w
                    if out_z is not None:
                        out_z[j] = z
                    j += 1
                if rk4 is not None:
                    q, dq, z, w = nxt[:4]
                elif method == "euler":
                    w = w + h * p1
                    dq = dq + h * a1
                    q = q + h * dq
                    if z is not None and w1 is not None:
                        z = z + h * w1
                else:
                    q, dq, z, w = _rk4_step(f, t, h, q, dq, z, w, held, a1, w1, p1)
                # every step (the fused passes check their own): the report gives the time of
                # the blow-up, or of torques that broadcast the state beyond the batch (finite()
                # inlined: that saves more than the shape test costs, ~0.3 us against 0.08 us)
                if rk4 is None and (
                    dq.shape != shape
                    or not (np.isfinite(q).all() and (np.abs(dq) <= MAX_SPEED).all())
                ):
                    if dq.shape != shape:
                        raise _grown(float(grid[k]), shape, dq.shape)
                    raise NonFiniteError
                if bar is not None and (k + 1) % chunk == 0:
                    bar.update(chunk)
            t_end = float(grid[steps])
            # with sample and hold, the last sample's torque may still be held at t_final
            if held is not None and hold is not None and steps % hold:
                u_end = held[0]
            else:
                try:
                    u_end = rhs.controller.evaluate(t_end, q, dq, z)
                except PelicanError:
                    raise
                except Exception as exc:
                    raise controller_failed(t_end, exc) from exc
                bad = torque_error(t_end, u_end, shape)  # once: no stage checks this one
                if bad is not None:
                    raise bad
            monitor.see(t_end, u_end)
        except NonFiniteError:
            # the step from grid[k] (whose state was finite) produced the NaN or inf
            raise diverged(float(grid[k + 1]), method, dt, _period(hold, dt)) from None
        except PelicanError:
            raise
        except ValueError:
            # numpy's, recording or monitoring a torque larger than the batch (no stage fails)
            bad = None if u1 is None else torque_error(float(grid[k]), u1, shape)
            if bad is None:
                raise
            raise bad from None
        finally:
            if bar is not None:
                bar.close()
    out_q[j], out_dq[j], out_u[j], out_w[j] = q, dq, u_end, w
    if out_z is not None:
        out_z[j] = z
    return Trajectory(out_q, out_dq, out_z, out_w, out_u)


def _grown(t: float, shape: tuple[int, ...], grown: tuple[int, ...]) -> PelicanError:
    """The error for a step from ``t`` whose torques broadcast the state beyond its shape."""
    return PelicanError(
        f"the controller returned torques larger than the batch in the step from t = {t:.6g} s "
        f"(they broadcast the state of shape {shape} to {grown}); it must return real torques "
        f"of shape {shape} (or broadcastable to it) at every instant, as it did at t = 0"
    )


def _rk4_step(
    f: RightHandSide,
    t: float,
    h: float,
    q: np.ndarray,
    dq: np.ndarray,
    z: np.ndarray | None,
    w: np.ndarray,
    held: Held | None,
    a1: np.ndarray,
    w1: np.ndarray | None,
    p1: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
    """The classic RK4 step from ``(q, q̇, z, W)`` at ``t``, given its first stage."""
    hh = 0.5 * h
    v2 = dq + hh * a1
    zz2 = z + hh * w1 if z is not None and w1 is not None else None
    a2, w2, _, p2 = f(t + hh, q + hh * dq, v2, zz2, held)
    v3 = dq + hh * a2
    zz3 = z + hh * w2 if z is not None and w2 is not None else None
    a3, w3, _, p3 = f(t + hh, q + hh * v2, v3, zz3, held)
    v4 = dq + h * a3
    zz4 = z + h * w3 if z is not None and w3 is not None else None
    a4, w4, _, p4 = f(t + h, q + h * v3, v4, zz4, held)
    h6 = h / 6.0
    q = q + h6 * (dq + 2.0 * v2 + 2.0 * v3 + v4)
    dq = dq + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    w = w + h6 * (p1 + 2.0 * p2 + 2.0 * p3 + p4)
    if z is not None and w1 is not None and w2 is not None and w3 is not None and w4 is not None:
        z = z + h6 * (w1 + 2.0 * w2 + 2.0 * w3 + w4)
    return q, dq, z, w


def run_dop853(
    rhs: RightHandSide,
    q0: np.ndarray,
    dq0: np.ndarray,
    z0: np.ndarray | None,
    grid: np.ndarray,
    rtol: float,
    atol: float,
    hold: int | None,
    dt: float,
) -> Trajectory:
    """scipy's DOP853 on the flattened batch (one shared adaptive step), output at ``grid``.

    With ``hold`` each control period is integrated on its own, the controller's torque and
    state derivative held at their values at the period's first instant. Returns the state
    at every grid instant, and the held torques there (None under continuous control).
    """
    from scipy.integrate import solve_ivp

    batch = q0.shape[:-1]
    nz = rhs.nz
    width = 5 + nz
    steps = len(grid) - 1

    def unpack(y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        x = y.reshape(*batch, width)
        return x[..., :2], x[..., 2:4], (x[..., 4 : 4 + nz] if nz else None)

    def derivative(t: float, y: np.ndarray, held: Held | None) -> np.ndarray:
        if not np.isfinite(y).all():
            raise NonFiniteError(t)
        q, dq, z = unpack(y)
        if not (np.abs(dq) <= MAX_SPEED).all():  # blown up, though still finite
            raise NonFiniteError(t)
        ddq, dz, u, pw = rhs(t, q, dq, z, held)
        try:
            parts = [dq, np.broadcast_to(ddq, (*batch, 2))]
            if dz is not None:
                parts.append(np.broadcast_to(dz, (*batch, nz)))
            parts.append(np.broadcast_to(pw, batch)[..., None])
        except ValueError:  # a torque larger than the batch broadcast q̈ beyond it
            bad = torque_error(t, u, (*batch, 2))
            if bad is None:
                raise
            raise bad from None
        return np.concatenate(parts, axis=-1).reshape(-1)

    def sample(k: int, y: np.ndarray) -> Held:
        """The held torque and ``ż`` sampled at ``grid[k]`` (a finite state), checked."""
        tau_cmd, dz = rhs.sample(float(grid[k]), *unpack(y))
        bad = torque_error(float(grid[k]), tau_cmd, (*batch, 2))  # once per control period
        if bad is not None:
            raise bad
        return np.broadcast_to(tau_cmd, (*batch, 2)), dz

    w0 = np.zeros((*batch, 1))
    y = np.concatenate([q0, dq0] + ([z0] if z0 is not None else []) + [w0], axis=-1).reshape(-1)
    period = steps if hold is None else hold
    x = np.empty((len(grid), y.size))
    x[0] = y
    held_u = None if hold is None else np.empty((len(grid), *batch, 2))
    with np.errstate(over="ignore", invalid="ignore"):  # divergence is detected and reported
        for s in range(0, steps, period):
            e = min(s + period, steps)
            held = None
            if held_u is not None:
                held = sample(s, y)
                held_u[s:e] = held[0]
            try:
                sol = solve_ivp(
                    derivative,
                    (float(grid[s]), float(grid[e])),
                    y,
                    method="DOP853",
                    t_eval=grid[s : e + 1],
                    rtol=rtol,
                    atol=atol,
                    args=(held,),
                )
            except NonFiniteError as exc:
                raise diverged(float(exc.args[0]), "dop853", dt, _period(hold, dt)) from None
            if not sol.success or sol.y.shape[1] != e - s + 1:
                raise PelicanError(f"the DOP853 reference run failed: {sol.message}")
            x[s : e + 1] = sol.y.T
            y = sol.y[:, -1]
            cols = sol.y.reshape(-1, width, sol.y.shape[1])
            fine = np.isfinite(cols).all(axis=(0, 1)) & (np.abs(cols[:, 2:4]) <= MAX_SPEED).all(
                axis=(0, 1)
            )
            if not fine[-1]:
                bad = np.flatnonzero(~fine)[0]
                raise diverged(float(grid[s + bad]), "dop853", dt, _period(hold, dt))
    if held_u is not None and hold is not None:
        if steps % hold:
            held_u[steps] = held_u[steps - 1]  # the last sample's torque is still held
        else:
            held_u[steps] = sample(steps, y)[0]
    x = x.reshape(len(grid), *batch, width)
    z = x[..., 4 : 4 + nz] if nz else None
    return Trajectory(x[..., :2], x[..., 2:4], z, x[..., -1], held_u)
