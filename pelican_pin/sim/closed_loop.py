""":func:`simulate`: the closed loop from a batch of initial states, checked inputs to result."""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .._extras import require
from .._names import did_you_mean
from .._validate import (
    broadcast_vectors,
    count,
    flag,
    limits_or_book,
    params_or_book,
    positive,
    positive_time,
)
from ..control import Controller
from ..control.base import as_controller
from ..errors import PelicanError
from ..face import Face, FaceName, as_face
from ..params import JointLimits, PelicanParams
from ..trajectory import time_grid
from .integrators import Trajectory, run_dop853, run_fixed
from .result import SaturationMonitor, SimResult, frozen
from .rhs import RightHandSide, controller_failed, fits, torque_error
from .stability import step_warning

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["METHODS", "simulate"]

#: The integrators: classic RK4, semi-implicit Euler, scipy's adaptive DOP853.
METHODS = ("rk4", "euler", "dop853")


def simulate(
    controller: Controller | Callable[..., Any],
    q0: ArrayLike,
    dq0: ArrayLike,
    t_final: float,
    *,
    dt: float = 1e-3,
    method: str = "rk4",
    face: Face | PelicanParams | FaceName | None = None,
    params: PelicanParams | None = None,
    model: pin.Model | None = None,
    limits: JointLimits | None = None,
    saturate: bool = True,
    record_every: int = 1,
    control_period: float | None = None,
    rtol: float = 1e-12,
    atol: float = 1e-12,
    progress: bool = False,
) -> SimResult:
    """Simulate the closed loop from ``(q0, dq0)`` (batch shape ``(..., 2)``) to ``t_final``.

    Args:
        controller: a :class:`pelican_pin.control.Controller` or a callable ``u(t, q, dq)``
            returning torques of shape ``(..., 2)`` (evaluated on the whole batch at once).
            A model-based controller computes with its own ``face`` (default Table 5.1),
            whatever arm is simulated: ``PDGravity(..., face=arm)`` to compensate the arm
            simulated, another face to study a model error.
        q0, dq0: initial positions (rad) and velocities (rad/s); batch shapes broadcast.
        t_final: end time, s (> 0). ``dt``: step (> 0), the output grid for ``"dop853"``.
        method: ``"rk4"``, ``"euler"`` (semi-implicit) or ``"dop853"`` (scipy, ``rtol``/``atol``).
        face: the model integrated: None or ``"analytic"`` (the closed form of ``params``),
            ``"pinocchio"`` (``aba`` on ``model``, default the URDF of ``params``; it must
            describe ``params``, which the energy uses), a ``PelicanParams`` (its analytic
            face) or a face object. ``params``, ``model``: None is the book's arm (Table 5.1,
            the shipped URDF); with a face by name they choose its arm, with a face object
            or a ``PelicanParams`` they may only repeat it (two arms: an error).
        limits: effort limits for the saturation (None: the URDF's, 150 / 15 N m);
            ``saturate=False`` only monitors them.
        record_every: keep every n-th step (and the last) to save memory on long batches.
        control_period: None (default): continuous-time control, the controller is evaluated
            at every stage of the integrator. A number ``T`` (s, a whole number of steps
            ``dt``): digital control, the controller is sampled at ``t = 0, T, 2T, ...`` and
            its torque (and state derivative) held until the next sample (zero-order hold).
        progress: show a tqdm progress bar (fixed-step methods). ``saturate`` and ``progress``
            are switches: True or False (a numpy bool too).

    Returns:
        A :class:`SimResult`; ``result.saturation`` reports the limits' exceedances.

    Raises:
        PelicanError: unknown method or face, ``dt`` or ``t_final`` not > 0, a
            ``control_period`` that is not a positive multiple of ``dt`` or not shorter
            than the run (it would sample the controller once), a switch that is not
            True or False, bad shapes, a controller returning the wrong shape or NaN (at
            ``t = 0`` or later: the message gives the time), a run that diverged (its state
            became NaN or inf: the message gives the time and suggests a smaller ``dt``), or
            scipy missing for ``"dop853"``.
    """
    from .. import _engine  # (NO_COMPILE read at every run, like FUSE_AT)
    from . import FUSE_AT, STEP_COST  # read at every run: they may be changed at any time
    from .fused import FusedRK4, arm_vector, compiled_law

    if method not in METHODS:
        raise PelicanError(
            f"unknown method {method!r}{did_you_mean(method, METHODS)}; "
            f"known methods: {', '.join(METHODS)}"
        )
    params_or_book(params)  # checked before any work; the face is built from it below
    limits = limits_or_book(limits)
    saturate, progress = flag("saturate", saturate), flag("progress", progress)
    t_final = positive_time("t_final", t_final)
    dt = positive_time("dt", dt)
    record_every = count("record_every", record_every, 1)
    rtol, atol = positive("rtol", rtol), positive("atol", atol)
    hold = _hold_steps(control_period, dt)
    if method == "dop853":
        require("scipy", "method 'dop853'")
    ctrl = as_controller(controller)
    q0a, dq0a = broadcast_vectors({"q0": q0, "dq0": dq0})
    batch = q0a.shape[:-1]
    q0a, dq0a = np.array(q0a, dtype=float), np.array(dq0a, dtype=float)

    grid = time_grid(t_final=t_final, dt=dt)  # ends on t_final; at most 1e8 steps
    steps = len(grid) - 1
    rec = np.unique(np.append(np.arange(0, steps + 1, record_every), steps))
    if hold is not None and hold >= steps:
        raise PelicanError(
            f"the control period ({hold * dt:g} s) is not shorter than the run ({t_final:g} "
            "s): the controller would be sampled once, at t = 0, and its torque held to the "
            "end (an open loop); use a shorter control period, a longer run, or a controller "
            "returning that constant torque"
        )

    arm = _face(face, params, model)
    nz = int(getattr(ctrl, "state_dim", 0))
    z0 = np.array(ctrl.initial_state(batch), dtype=float) if nz else None
    if z0 is not None and z0.shape != (*batch, nz):
        raise PelicanError(
            f"controller initial_state has shape {z0.shape}, expected {(*batch, nz)}"
        )
    _check_controller_output(ctrl, q0a, dq0a, z0)
    effort = np.array(limits.effort)
    rhs = RightHandSide(ctrl, arm, effort if saturate else None)
    if method != "dop853" and hold is None:  # (DOP853 adapts its step; a held torque is sampled)
        unstable = step_warning(rhs, q0a, dq0a, z0, dt, method)
        if unstable is not None:
            warnings.warn(unstable, RuntimeWarning, stacklevel=2)
    monitor = SaturationMonitor(limits, batch)

    try:
        if method == "dop853":
            full = run_dop853(rhs, q0a, dq0a, z0, grid, rtol, atol, hold, dt)
            run = _on_record(full, rec, rhs, monitor, grid)
        else:
            fused = None
            big = (math.prod(batch) + STEP_COST) * steps >= FUSE_AT and not _engine.NO_COMPILE
            if method == "rk4" and _is_analytic(arm) and big:
                lim = effort if saturate else np.full(2, np.inf)
                law = compiled_law(ctrl, batch) if hold is None else None
                shape, arm_v = q0a.shape, arm_vector(arm)
                fused = FusedRK4(arm_v, np.ascontiguousarray(lim, float), shape, rhs, law)
            run = run_fixed(
                rhs, monitor, q0a, dq0a, z0, grid, rec, method, hold, dt, fused, progress
            )
    except MemoryError:  # numpy's, allocating the records: before the integration starts
        states = math.prod(batch)
        if method == "dop853":  # it keeps every instant of its grid, whatever record_every
            size = len(grid) * states * (9 + nz) * 8
            what, fewer = f"the {len(grid):,} instants of its grid", ""
        else:
            size = len(rec) * states * (9 + nz) * 8
            what, fewer = f"{len(rec):,} records", "record fewer (record_every=), "
        raise PelicanError(
            f"the run does not fit in memory: {what} of {states:,} states need about "
            f"{size / 1e9:.3g} GB; {fewer}shorten t_final or use a larger dt"
        ) from None
    assert run.tau_cmd is not None  # both paths give the commanded torque at the records
    tau = rhs.clip(run.tau_cmd)
    qd = _desired_at(ctrl, grid[rec], batch)
    return SimResult(
        t=frozen(grid[rec]),
        q=frozen(run.q),
        dq=frozen(run.dq),
        tau_cmd=frozen(run.tau_cmd),
        tau=frozen(tau),
        z=None if run.z is None else frozen(run.z),
        qd=None if qd is None else frozen(qd),
        work=frozen(run.work),
        saturation=monitor.result(limits, saturate),
        method=method,
        face=arm.name,
        dt=dt,
        steps=steps,
        params=arm.params,
        limits=limits,
        controller=repr(ctrl),
        meta={
            "record_every": record_every,
            "control_period": None if hold is None else hold * dt,
        }
        | ({"rtol": rtol, "atol": atol} if method == "dop853" else {}),
    )


def _face(
    face: Face | PelicanParams | FaceName | None,
    params: PelicanParams | None,
    model: pin.Model | None,
) -> Face:
    """The face integrated: a name with ``params``/``model``, or a face (or params) as given."""
    if face is None or isinstance(face, str):
        if model is not None and face != "pinocchio":
            raise PelicanError(
                "model= is used by face='pinocchio' only; the analytic face takes params="
            )
        return as_face(face, params=params, model=model)
    return as_face(face, params=params, model=model)  # (they may only repeat its arm)


def _is_analytic(face: Face) -> bool:
    from ..analytic import AnalyticFace

    return isinstance(face, AnalyticFace)


def _on_record(
    full: Trajectory,
    rec: np.ndarray,
    rhs: RightHandSide,
    monitor: SaturationMonitor,
    grid: np.ndarray,
) -> Trajectory:
    """The DOP853 run at the recorded steps, the commanded torque seen at every grid instant
    (checked there: real, finite, of the batch's shape, as rk4 and euler check every stage;
    only the records were, so that NaN between them passed with ``record_every`` > 1)."""
    shape = (*full.q.shape[1:-1], 2)
    tau_cmd = np.empty((len(rec), *shape))
    i = 0
    for k in range(len(grid)):  # the monitor sees every grid instant, as for rk4/euler
        t = float(grid[k])
        if full.tau_cmd is not None:
            u = full.tau_cmd[k]
        else:  # (checked as at every stage)
            z = None if full.z is None else full.z[k]
            u = rhs.sample(t, full.q[k], full.dq[k], z)[0]
        bad = torque_error(t, u, shape)  # (the state is finite: run_dop853 checked it)
        if bad is not None:
            raise bad
        monitor.see(t, u)
        if rec[i] == k:
            tau_cmd[i] = np.broadcast_to(u, shape)
            i += 1
    z = None if full.z is None else full.z[rec]
    return Trajectory(full.q[rec], full.dq[rec], z, full.work[rec], tau_cmd)


def _check_controller_output(
    ctrl: Controller, q0: np.ndarray, dq0: np.ndarray, z0: np.ndarray | None
) -> None:
    try:
        u = np.asarray(ctrl.evaluate(0.0, q0, dq0, z0))
    except PelicanError:
        raise
    except Exception as exc:
        _check_desired_batch(ctrl, q0.shape[:-1])  # numpy's broadcast error, said plainly
        raise controller_failed(0.0, exc) from exc
    want = q0.shape
    if not fits(u, want):
        _check_desired_batch(ctrl, q0.shape[:-1])  # torques of a larger batch: qd's
        raise PelicanError(
            f"the controller must return real torques of shape {want} (or broadcastable to "
            f"it), got {u.dtype} shape {u.shape}"
        )
    if not np.isfinite(u).all():
        raise PelicanError("the controller returned NaN or inf torques at t = 0")
    if z0 is not None:
        dz = np.asarray(ctrl.state_derivative(0.0, q0, dq0, z0))
        try:
            np.broadcast_to(dz, z0.shape)
        except ValueError:
            raise PelicanError(
                f"the controller's state_derivative must have shape {z0.shape}, got {dz.shape}"
            ) from None


def _check_desired_batch(ctrl: Controller, batch: tuple[int, ...]) -> None:
    """After the controller failed at ``t = 0``: raise a :class:`PelicanError` when its desired
    motion ``qd`` has a batch that does not broadcast to that of ``q0`` and ``dq0`` (the
    batch simulated), the likely cause; else return (the caller reports the failure)."""
    try:
        goal = ctrl.desired(0.0)
    except Exception:  # the caller reports the controller's own failure
        return
    if goal is None:
        return
    qd_batch = np.shape(goal[0])[:-1]
    try:
        common = np.broadcast_shapes(qd_batch, batch)
    except ValueError:
        raise PelicanError(
            f"batch shapes do not match: the controller's desired motion qd has batch "
            f"{qd_batch}, q0 and dq0 {batch}; they must broadcast together, qd's batch to "
            "that of q0 and dq0 (the runs simulated)"
        ) from None
    if common != batch:
        raise PelicanError(
            f"batch shapes do not match: the controller's desired motion qd has batch "
            f"{qd_batch}, larger than that of q0 and dq0 {batch}; simulate runs the batch of "
            f"q0 and dq0, so give them the batch {common} (e.g. np.broadcast_to(q0, "
            f"{(*common, 2)}))"
        ) from None


def _desired_at(ctrl: Controller, times: np.ndarray, batch: tuple[int, ...]) -> np.ndarray | None:
    """``qd`` at ``times``, shape ``(T, ..., 2)`` broadcastable against ``(T, *batch, 2)``."""
    if ctrl.desired(float(times[0])) is None:
        return None
    qd = np.stack([np.asarray(_position(ctrl, float(t)), dtype=float) for t in times])
    pad = len(batch) - (qd.ndim - 2)
    return qd.reshape(qd.shape[:1] + (1,) * max(pad, 0) + qd.shape[1:])


def _position(ctrl: Controller, t: float) -> np.ndarray:
    desired = ctrl.desired(t)
    if desired is None:
        raise PelicanError(f"the controller has a desired motion at t = 0 but none at t = {t:g}")
    return desired[0]


def _hold_steps(control_period: float | None, dt: float) -> int | None:
    """Steps per control period (None: continuous control)."""
    if control_period is None:
        return None
    period = positive_time("control_period", control_period)
    n = round(period / dt)
    if n < 1 or abs(n * dt - period) > 1e-9 * period:
        near = ", ".join(
            f"{m * dt:g}"
            for m in sorted({max(1, math.floor(period / dt)), max(1, n), math.ceil(period / dt)})
        )
        raise PelicanError(
            f"control_period must be a whole number of steps dt = {dt:g} s (the torque is "
            f"held over whole steps), got {period:g} s = {period / dt:.6g} dt; "
            f"use e.g. {near} s, or no control period (continuous control)"
        )
    return n
