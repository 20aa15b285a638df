"""Closed-loop simulation of the Pelican: ``M(q) q̈ + C(q, q̇) q̇ + g(q) = sat(u(t, q, q̇))``.

:func:`simulate` integrates the state-space form of Sect. 5.3, ``d/dt [q; q̇] =
[q̇; M⁻¹(τ - C q̇ - g)]``, for a batch of initial states at once, under a controller from
:mod:`pelican_pin.control` (or any callable ``u(t, q, dq) -> τ``). Torques are clipped at the
URDF's effort limits (150 N m shoulder, 15 N m elbow) unless ``saturate=False``; the result
says when and where the limits bite. Joint position and velocity limits are *not* enforced
(neither Pinocchio's ``aba`` nor the book's model has them).

Backends: ``"analytic"`` (the closed form, batched numpy) and ``"pinocchio"`` (``pinocchio.aba``
on the URDF, called per state in a Python loop over the batch). Methods: ``"rk4"`` (classic
fixed step), ``"euler"`` (semi-implicit: ``q̇`` first, then ``q`` with the new ``q̇``) and
``"dop853"`` (scipy's adaptive 8th order, for reference runs; ``dt`` is then the output grid).

Control: by default the controller is a *continuous-time* law: it is evaluated at every
stage of every step (four times per RK4 step, at every right-hand side DOP853 asks for), as in
the book's analysis. ``control_period=T`` makes it *digital* (sample and hold, the way such arms
run): it is evaluated at ``t = 0, T, 2T, ...`` on the state sampled there, and the torque and the
derivative of the controller's state are held constant until the next sample (a zero-order
hold; a controller state such as PID's integral is then updated by forward Euler over each
period). ``T`` must be a whole number of steps ``dt``.

Divergence: a state that becomes NaN or inf stops the run with a :class:`PelicanError` saying
when, and suggesting a smaller ``dt``.

Energy: :func:`energy` gives ``E = K + U`` along a run; :func:`power_residual` the balance
``E(t) - E(0) - ∫₀ᵗ q̇ᵀ τ ds`` (zero for the exact solution, since ``dE/dt = q̇ᵀ τ``).

The independent cross-check of this simulator in MuJoCo is :mod:`pelican_pin.mujoco_sim`.
"""

from __future__ import annotations

import argparse
import io
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._extras import require
from ._io import figure_path, output_path, write_bytes, write_figure
from ._validate import broadcast_vectors, check_params, positive_time
from .control import Controller, as_controller
from .errors import PelicanError
from .params import PELICAN, PELICAN_LIMITS, JointLimits, PelicanParams, parse_params

__all__ = [
    "BACKENDS",
    "METHODS",
    "Saturation",
    "SimResult",
    "energy",
    "power",
    "power_residual",
    "register_cli",
    "simulate",
]

METHODS = ("rk4", "euler", "dop853")
BACKENDS = ("analytic", "pinocchio")

Dynamics = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


# --- results ------------------------------------------------------------------------------------


def _frozen(a: np.ndarray | None) -> np.ndarray | None:
    if a is None:
        return None
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Saturation:
    """Where the commanded torque exceeded the effort limits, counted on the time grid.

    ``count[j]``: grid instants ``t_k = k dt`` (every step, recorded or not) times runs at
    which ``|τ_cmd,j| > limit_j``; ``first_time[j]``: the earliest such ``t_k`` (NaN if never);
    ``runs``: per run (batch shape), whether it ever exceeded. ``applied`` says whether the
    torque was clipped (``saturate=True``) or only monitored.
    """

    limits: tuple[float, float]
    applied: bool
    count: tuple[int, int]
    first_time: tuple[float, float]
    runs: np.ndarray

    @property
    def bit(self) -> bool:
        """True when the limits were exceeded at least once."""
        return bool(sum(self.count) > 0)

    def __str__(self) -> str:
        if not self.bit:
            return f"torque limits {self.limits} N m never reached"
        verb = "clipped" if self.applied else "exceeded (not clipped)"
        parts = [
            f"{name}: {n} samples from t = {t:.4g} s"
            for name, n, t in zip(("shoulder", "elbow"), self.count, self.first_time)
            if n
        ]
        return (
            f"torque {verb} at limits {self.limits} N m in {int(np.count_nonzero(self.runs))}"
            f" of {self.runs.size} runs; " + "; ".join(parts)
        )


@dataclass(frozen=True, eq=False)
class SimResult:
    """One (batched) run. Arrays have time first: ``q[k]`` is the state at ``t[k]``.

    ``q``, ``dq``, ``tau_cmd`` (controller output), ``tau`` (applied, after saturation) have
    shape ``(T, *batch, 2)``; ``z`` (controller state) ``(T, *batch, state_dim)`` or None;
    ``qd`` the desired position at ``t`` (broadcastable to ``q``) or None; ``work``
    ``W(t) = ∫₀ᵗ q̇ᵀτ ds`` of the applied torque, integrated with the state, ``(T, *batch)``.
    ``meta`` holds ``record_every``, ``control_period`` (None: continuous control; else the
    sample-and-hold period, s) and, for ``"dop853"``, ``rtol`` and ``atol``.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    tau_cmd: np.ndarray
    tau: np.ndarray
    z: np.ndarray | None
    qd: np.ndarray | None
    work: np.ndarray
    saturation: Saturation
    method: str
    backend: str
    dt: float
    steps: int
    params: PelicanParams = PELICAN
    limits: JointLimits = PELICAN_LIMITS
    controller: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def batch_shape(self) -> tuple[int, ...]:
        return self.q.shape[1:-1]

    @property
    def error(self) -> np.ndarray | None:
        """``q̃ = qd - q`` at the recorded times, or None without a desired motion."""
        return None if self.qd is None else self.qd - self.q

    def save_npz(self, path: str | Path) -> Path:
        """Write the arrays and the run's settings (JSON in ``meta``) to ``path`` (.npz).

        The folder must exist; the file is written atomically (no half-written file).
        """
        path = output_path(path, "simulation file")
        arrays: dict[str, np.ndarray] = {
            "t": self.t,
            "q": self.q,
            "dq": self.dq,
            "tau_cmd": self.tau_cmd,
            "tau": self.tau,
            "work": self.work,
            "saturation_runs": self.saturation.runs,
            "energy": energy(self),
        }
        if self.z is not None:
            arrays["z"] = self.z
        if self.qd is not None:
            arrays["qd"] = self.qd
        meta = {
            "method": self.method,
            "backend": self.backend,
            "dt": self.dt,
            "steps": self.steps,
            "params": self.params.as_dict(),
            "limits": {
                "effort": self.limits.effort,
                "velocity": self.limits.velocity,
                "lower": self.limits.lower,
                "upper": self.limits.upper,
            },
            "controller": self.controller,
            "saturation": {
                "limits": self.saturation.limits,
                "applied": self.saturation.applied,
                "count": self.saturation.count,
                "first_time": self.saturation.first_time,
            },
            **self.meta,
        }
        buffer = io.BytesIO()
        np.savez(buffer, meta=np.array(json.dumps(meta)), **arrays)
        try:
            return write_bytes(path, buffer.getvalue(), "simulation file")
        except OSError as exc:
            raise PelicanError(f"cannot write simulation file {str(path)!r}: {exc}") from exc

    @classmethod
    def load_npz(cls, path: str | Path) -> SimResult:
        """Read a run written by :meth:`save_npz`."""
        from ._io import read_npz

        arrays = read_npz(path, "simulation file")
        if "meta" not in arrays:
            raise PelicanError(f"{path} is not a pelican-pin simulation file (no meta entry)")
        meta = json.loads(str(arrays["meta"]))
        sat = meta["saturation"]
        known = {"method", "backend", "dt", "steps", "params", "limits", "controller", "saturation"}
        return cls(
            t=_frozen(arrays["t"]),
            q=_frozen(arrays["q"]),
            dq=_frozen(arrays["dq"]),
            tau_cmd=_frozen(arrays["tau_cmd"]),
            tau=_frozen(arrays["tau"]),
            z=_frozen(arrays.get("z")),
            qd=_frozen(arrays.get("qd")),
            work=_frozen(arrays["work"]),
            saturation=Saturation(
                tuple(sat["limits"]),
                bool(sat["applied"]),
                tuple(int(c) for c in sat["count"]),
                tuple(float(x) for x in sat["first_time"]),
                _frozen(arrays["saturation_runs"]),
            ),
            method=meta["method"],
            backend=meta["backend"],
            dt=float(meta["dt"]),
            steps=int(meta["steps"]),
            params=PelicanParams(**meta["params"]),
            limits=JointLimits(**{k: tuple(v) for k, v in meta["limits"].items()}),
            controller=meta["controller"],
            meta={k: v for k, v in meta.items() if k not in known},
        )


# --- energy -------------------------------------------------------------------------------------


def energy(result: SimResult) -> np.ndarray:
    """Total energy ``E = ½ q̇ᵀ M q̇ + U`` (Sect. 5.3) at the recorded times, shape (T, *batch)."""
    from . import analytic

    _check_result(result)
    return analytic.total_energy(result.q, result.dq, result.params)


def power(result: SimResult) -> np.ndarray:
    """Power delivered by the applied torque, ``q̇ᵀ τ``, shape (T, *batch)."""
    _check_result(result)
    return np.einsum("...i,...i->...", result.dq, result.tau)


def power_residual(result: SimResult) -> np.ndarray:
    """Energy balance ``E(t) - E(0) - ∫₀ᵗ q̇ᵀ τ ds``, J, shape (T, *batch).

    Zero for the exact solution: ``dE/dt = q̇ᵀ τ`` (the Christoffel ``C`` makes ``Ṁ - 2C``
    skew-symmetric, so ``C`` does no work). The work integral is ``result.work``, integrated
    with the state by the run's own method, so the residual is the integrator's energy error
    (``O(dt⁴)`` for RK4), not a quadrature error of the recorded samples.
    """
    _check_result(result)
    e = energy(result)
    return e - e[0] - result.work


def _check_result(result: Any) -> None:
    if not isinstance(result, SimResult):
        raise PelicanError(f"expected a SimResult from simulate(), got {type(result).__name__}")


# --- dynamics backends --------------------------------------------------------------------------


def _analytic_dynamics(params: PelicanParams) -> Dynamics:
    from .analytic import forward_dynamics

    def fd(q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return forward_dynamics(q, dq, tau, params)

    return fd


def _pinocchio_dynamics(params: PelicanParams, model: Any) -> Dynamics:
    """``pinocchio.aba`` per state. Called directly, not through ``pin_face``, so the only
    per-state cost is the ``aba`` call and a Python loop iteration (no re-validation)."""
    import pinocchio as pin

    from .model import default_model

    if model is None:
        model = default_model(None if params == PELICAN else params)
    elif not isinstance(model, pin.Model) or model.nq != 2 or model.nv != 2:
        raise PelicanError(
            f"model must be a pinocchio.Model of the Pelican (nq = nv = 2), got {model!r}"
        )
    data = model.createData()
    aba = pin.aba

    def fd(q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        shape = np.broadcast_shapes(q.shape, dq.shape, tau.shape)
        qf = np.ascontiguousarray(np.broadcast_to(q, shape)).reshape(-1, 2)
        vf = np.ascontiguousarray(np.broadcast_to(dq, shape)).reshape(-1, 2)
        tf = np.ascontiguousarray(np.broadcast_to(tau, shape)).reshape(-1, 2)
        out = np.empty_like(qf)
        for i in range(qf.shape[0]):
            out[i] = aba(model, data, qf[i], vf[i], tf[i])
        return out.reshape(shape)

    return fd


# --- simulate -----------------------------------------------------------------------------------


#: Runs of at least this many state-steps (batch size × steps) on the analytic backend with
#: RK4 take the compiled passes of :mod:`pelican_pin._rk4` (compiled once, cached on disk:
#: a few seconds the first time); smaller runs stay on numpy, which needs no compiler.
FUSE_AT = 1_000_000


class _Monitor:
    """Counts limit exceedances of the commanded torque at the grid instants."""

    def __init__(self, limits: JointLimits, batch: tuple[int, ...]) -> None:
        self.lim = np.array(limits.effort)
        self.count = np.zeros(2, dtype=np.int64)
        self.first = np.full(2, np.nan)
        self.runs = np.zeros(batch, dtype=bool)
        self.batch = batch
        # the limits repeated over the batch: numpy compares two (N, 2) arrays ~4x faster than
        # an (N, 2) array with a (2,) one, and this runs at every step
        self.full = np.ascontiguousarray(np.broadcast_to(self.lim, (*batch, 2)))

    def see(self, t: float, tau_cmd: np.ndarray) -> None:
        lim = self.full if np.shape(tau_cmd) == self.full.shape else self.lim
        over = np.abs(tau_cmd) > lim
        if over.any():
            over = np.broadcast_to(over, (*self.batch, 2))
            per_joint = over.reshape(-1, 2).sum(axis=0)
            self.count += per_joint
            self.first = np.where(np.isnan(self.first) & (per_joint > 0), t, self.first)
            self.runs |= over.any(axis=-1)

    def result(self, limits: JointLimits, applied: bool) -> Saturation:
        return Saturation(
            limits=limits.effort,
            applied=applied,
            count=(int(self.count[0]), int(self.count[1])),
            first_time=(float(self.first[0]), float(self.first[1])),
            runs=_frozen(self.runs),
        )


def simulate(
    controller: Controller | Callable[..., Any],
    q0: Any,
    dq0: Any,
    t_final: float,
    dt: float = 1e-3,
    method: str = "rk4",
    backend: str = "analytic",
    params: PelicanParams = PELICAN,
    limits: JointLimits = PELICAN_LIMITS,
    saturate: bool = True,
    model: Any = None,
    *,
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
        q0, dq0: initial positions (rad) and velocities (rad/s); batch shapes broadcast.
        t_final: end time, s (> 0). ``dt``: step (> 0), the output grid for ``"dop853"``.
        method: ``"rk4"``, ``"euler"`` (semi-implicit) or ``"dop853"`` (scipy, ``rtol``/``atol``).
        backend: ``"analytic"`` (closed form) or ``"pinocchio"`` (``aba`` on ``model``, default
            the URDF of ``params``; it must describe ``params``, which the energy uses).
        limits: effort limits for the saturation; ``saturate=False`` only monitors them.
        record_every: keep every n-th step (and the last) to save memory on long batches.
        control_period: None (default): continuous-time control, the controller is evaluated
            at every stage of the integrator. A number ``T`` (s, a whole number of steps
            ``dt``): digital control, the controller is sampled at ``t = 0, T, 2T, ...`` and
            its torque (and state derivative) held until the next sample (zero-order hold).
        progress: show a tqdm progress bar (fixed-step methods).

    Returns:
        A :class:`SimResult`; ``result.saturation`` reports the limits' exceedances.

    Raises:
        PelicanError: unknown method or backend, ``dt`` or ``t_final`` not > 0, a
            ``control_period`` that is not a positive multiple of ``dt``, bad shapes, a
            controller returning the wrong shape, a run that diverged (its state became NaN
            or inf: the message gives the time and suggests a smaller ``dt``), or scipy
            missing for ``"dop853"``.
    """
    if method not in METHODS:
        raise PelicanError(f"unknown method {method!r}; known methods: {', '.join(METHODS)}")
    if backend not in BACKENDS:
        raise PelicanError(f"unknown backend {backend!r}; known backends: {', '.join(BACKENDS)}")
    check_params(params)
    if not isinstance(limits, JointLimits):
        raise PelicanError(f"limits must be a JointLimits, got {type(limits).__name__}")
    t_final = positive_time("t_final", t_final)
    dt = positive_time("dt", dt)
    if (
        isinstance(record_every, bool)
        or not isinstance(record_every, (int, np.integer))
        or record_every < 1
    ):
        raise PelicanError(f"record_every must be an integer >= 1, got {record_every!r}")
    for name, tol in (("rtol", rtol), ("atol", atol)):
        if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol > 0):
            raise PelicanError(f"{name} must be a number > 0, got {tol!r}")
    hold = _hold_steps(control_period, dt)
    if method == "dop853":
        require("scipy", "method 'dop853'")
    ctrl = as_controller(controller)
    q0, dq0 = broadcast_vectors({"q0": q0, "dq0": dq0})
    batch = q0.shape[:-1]
    q0, dq0 = np.array(q0, dtype=float), np.array(dq0, dtype=float)

    steps = max(1, math.ceil(t_final / dt - 1e-9))
    grid = np.minimum(np.arange(steps + 1) * dt, t_final)
    grid[-1] = t_final
    rec = np.unique(np.append(np.arange(0, steps + 1, record_every), steps))

    if backend == "analytic" and model is not None:
        raise PelicanError(
            "model= is used by backend='pinocchio' only; the analytic backend takes params="
        )
    fd = _analytic_dynamics(params) if backend == "analytic" else _pinocchio_dynamics(params, model)
    nz = int(getattr(ctrl, "state_dim", 0))
    z0 = np.array(ctrl.initial_state(batch), dtype=float) if nz else None
    if nz and z0.shape != (*batch, nz):
        raise PelicanError(
            f"controller initial_state has shape {z0.shape}, expected {(*batch, nz)}"
        )
    _check_controller_output(ctrl, q0, dq0, z0)
    lim = np.array(limits.effort)
    clip = (lambda u: np.clip(u, -lim, lim)) if saturate else (lambda u: u)
    monitor = _Monitor(limits, batch)

    if method == "dop853":
        full_q, full_dq, full_z, full_w, held_u = _run_dop853(
            ctrl, fd, clip, q0, dq0, z0, grid, rtol, atol, hold, dt
        )
        traj_q, traj_dq, traj_w = full_q[rec], full_dq[rec], full_w[rec]
        traj_z = full_z[rec] if nz else None
        tau_cmd = np.empty((len(rec), *batch, 2))
        i = 0
        for k in range(len(grid)):  # the monitor sees every grid instant, as for rk4/euler
            if held_u is not None:
                u = held_u[k]
            else:
                u = ctrl.evaluate(float(grid[k]), full_q[k], full_dq[k], full_z[k] if nz else None)
            monitor.see(float(grid[k]), u)
            if rec[i] == k:
                tau_cmd[i] = np.broadcast_to(u, (*batch, 2))
                i += 1
    else:
        fused = None
        if backend == "analytic" and math.prod(batch) * steps >= FUSE_AT:
            from ._engine import constants

            effort = lim if saturate else np.full(2, np.inf)
            law = _compiled_law(ctrl, batch)
            fused = (constants(params)[1], np.ascontiguousarray(effort, dtype=float), law)
        traj_q, traj_dq, traj_z, traj_w, tau_cmd = _run_fixed(
            ctrl, fd, clip, monitor, q0, dq0, z0, grid, rec, method, progress, hold, dt, fused
        )
    tau = clip(tau_cmd)
    qd = _desired_at(ctrl, grid[rec], batch)
    return SimResult(
        t=_frozen(grid[rec]),
        q=_frozen(traj_q),
        dq=_frozen(traj_dq),
        tau_cmd=_frozen(tau_cmd),
        tau=_frozen(tau),
        z=_frozen(traj_z) if nz else None,
        qd=_frozen(qd),
        work=_frozen(traj_w),
        saturation=monitor.result(limits, saturate),
        method=method,
        backend=backend,
        dt=dt,
        steps=steps,
        params=params,
        limits=limits,
        controller=repr(ctrl),
        meta={
            "record_every": int(record_every),
            "control_period": _period(hold, dt),
        }
        | ({"rtol": rtol, "atol": atol} if method == "dop853" else {}),
    )


def _check_controller_output(
    ctrl: Controller, q0: np.ndarray, dq0: np.ndarray, z0: np.ndarray | None
) -> None:
    try:
        u = np.asarray(ctrl.evaluate(0.0, q0, dq0, z0))
    except PelicanError:
        raise
    except Exception as exc:
        raise PelicanError(f"the controller failed at t = 0: {type(exc).__name__}: {exc}") from exc
    want = q0.shape
    try:
        ok = np.broadcast_shapes(u.shape, want) == want
    except ValueError:
        ok = False
    if not ok or u.dtype.kind not in "iuf":
        raise PelicanError(
            f"the controller must return real torques of shape {want} (or broadcastable to "
            f"it), got {u.dtype} shape {u.shape}"
        )
    if not np.isfinite(u).all():
        raise PelicanError("the controller returned NaN or inf torques at t = 0")
    if ctrl.state_dim:
        dz = np.asarray(ctrl.state_derivative(0.0, q0, dq0, z0))
        try:
            np.broadcast_to(dz, z0.shape)
        except ValueError:
            raise PelicanError(
                f"the controller's state_derivative must have shape {z0.shape}, got {dz.shape}"
            ) from None


def _desired_at(ctrl: Controller, times: np.ndarray, batch: tuple[int, ...]) -> np.ndarray | None:
    """``qd`` at ``times``, shape ``(T, ..., 2)`` broadcastable against ``(T, *batch, 2)``."""
    if ctrl.desired(float(times[0])) is None:
        return None
    qd = np.stack([np.asarray(ctrl.desired(float(t))[0], dtype=float) for t in times])
    pad = len(batch) - (qd.ndim - 2)
    return qd.reshape(qd.shape[:1] + (1,) * max(pad, 0) + qd.shape[1:])


def _hold_steps(control_period: Any, dt: float) -> int | None:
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
            f"use e.g. {near} s, or None for continuous control"
        )
    return n


def _period(hold: int | None, dt: float) -> float | None:
    return None if hold is None else hold * dt


def _compiled_law(ctrl: Any, batch: tuple[int, ...]) -> tuple[Any, np.ndarray, np.ndarray] | None:
    """``(law, controller's parameter vector, gains)`` when ``ctrl`` can run inside the
    compiled RK4 passes: a controller of :mod:`pelican_pin.control` with a law of
    :mod:`pelican_pin.laws`, on the analytic face, whose desired motion is one state or one per
    run of the batch; else None (it then runs in Python at each stage)."""
    from ._engine import constants
    from .analytic import AnalyticFace

    law = getattr(type(ctrl), "law", None)
    face = getattr(ctrl, "face", None)
    if law is None or not isinstance(face, AnalyticFace):
        return None
    ref = ctrl.desired(0.0)
    if ref is None or any(np.shape(x) not in ((2,), (*batch, 2)) for x in ref):
        return None
    gains = np.zeros(12)
    for j, name in enumerate(("kp", "kv", "ki")):
        if hasattr(ctrl, name):
            gains[4 * j : 4 * j + 4] = np.asarray(getattr(ctrl, name), dtype=float).reshape(4)
    gains.flags.writeable = False
    return law, constants(face.params)[1], gains


class _FusedRK4:
    """RK4 steps whose stages are one compiled pass each (:mod:`pelican_pin._rk4`).

    With ``law`` (a controller of :mod:`pelican_pin.control` on the analytic face: its
    :mod:`pelican_pin.laws` function, gains and model parameters) the controller runs inside
    the pass too; otherwise it runs in Python at each stage and the pass takes its torque.
    """

    def __init__(self, fused, shape, sample, nz, ctrl, law) -> None:
        from . import laws
        from ._rk4 import stage

        self.vec, self.lim = fused
        self.shape, self.sample, self.nz, self.ctrl = shape, sample, nz, ctrl
        self.law = law
        self.rs = 0
        if law:
            ref = ctrl.desired(0.0)
            self.rs = 0 if np.size(ref[0]) == 2 else 2
        self.kernels = stage(law[0] if law else laws.given, self.rs)
        n = math.prod(shape)
        self.acc = [np.empty(n // 2) for _ in range(7)]  # the RK4 sums
        self.a = [np.empty(n) for _ in range(3)]  # stage states (two sets, alternating)
        self.b = [np.empty(n) for _ in range(3)]
        self.next = [np.empty(n), np.empty(n), np.empty(n // 2), np.empty(n)]  # the next step
        self.zero = np.zeros(n)
        self.nogains = np.zeros(12)
        self.u1 = np.empty(n)

    def _u(self, u: Any) -> np.ndarray:
        if type(u) is np.ndarray and u.shape == self.shape and u.dtype == np.float64:
            return u.reshape(-1)  # a view when contiguous (the usual controller output)
        return np.ascontiguousarray(np.broadcast_to(u, self.shape), dtype=float).reshape(-1)

    def _ref(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        qd, dqd, ddqd = self.ctrl.desired(t)
        flat = [np.ascontiguousarray(x, dtype=float).reshape(-1) for x in (qd, dqd, ddqd)]
        return flat[0], flat[1], flat[2]

    def step(self, t, h, q, dq, z, w, u1=None, dz1=None, held=None):
        """One step from ``(q, q̇, z, W)``; returns the next state and the torque commanded at
        ``t`` (from the law, or ``u1`` given)."""
        (first, middle, last), lim, nz, shape = self.kernels, self.lim, self.nz, self.shape
        law, acc, sample = self.law, self.acc, self.sample
        kp = self.vec
        kc, gains = (law[1], law[2]) if law else (kp, self.nogains)
        (qa, dqa, za), (qb, dqb, zb) = self.a, self.b
        q0, dq0, w0 = q.reshape(-1), dq.reshape(-1), w.reshape(-1)
        z0 = z.reshape(-1) if nz else self.zero
        qn, dqn, wn, zn = self.next
        hh, h6 = 0.5 * h, h / 6.0
        ref = self._ref(t) if law else (self.zero, self.zero, self.zero)
        mid = self._ref(t + hh) if law else ref
        end = self._ref(t + h) if law else ref

        def run(kern, qs, dqs, zs, u, r, c, wgt, outs):
            return kern(kp, kc, gains, qs, dqs, zs, u, *r, lim, c, wgt, q0, dq0, w0, z0, *acc,
                        *outs, self.u1)  # fmt: skip

        def torque(ts, qs, dqs, zs, dz_prev, c):
            if law:
                return self.zero, None
            zz = (z + c * dz_prev) if nz else None
            u, dz = sample(ts, qs.reshape(shape), dqs.reshape(shape), zz) if held is None else held
            return self._u(u), dz

        u, dz = (self.zero, None) if law else (self._u(u1), dz1)
        bad = run(first, q0, dq0, z0, u, ref, hh, 1.0, (qa, dqa, wn, za))
        u, dz2 = torque(t + hh, qa, dqa, za, dz, hh)
        bad |= run(middle, qa, dqa, za, u, mid, hh, 2.0, (qb, dqb, wn, zb))
        u, dz3 = torque(t + hh, qb, dqb, zb, dz2, hh)
        bad |= run(middle, qb, dqb, zb, u, mid, h, 2.0, (qa, dqa, wn, za))
        u, dz4 = torque(t + h, qa, dqa, za, dz3, h)
        bad |= run(last, qa, dqa, za, u, end, h6, 1.0, (qn, dqn, wn, zn))
        if nz and not law:
            z = z + h6 * (dz1 + 2.0 * dz2 + 2.0 * dz3 + dz4)
        elif nz:
            z = zn.reshape(z.shape).copy()
        if bad:
            raise _NonFiniteError
        self.next = [q0, dq0, w0, zn if z0 is self.zero else z0]
        u_cmd = self.u1.reshape(shape).copy() if law else u1
        return qn.reshape(shape), dqn.reshape(shape), z, wn.reshape(w.shape), u_cmd


class _NonFiniteError(Exception):
    """A right-hand side met a NaN or inf state (internal; reported by :func:`_diverged`)."""


def _finite(*arrays: np.ndarray | None) -> bool:
    return all(a is None or bool(np.isfinite(a).all()) for a in arrays)


def _diverged(t: float, method: str, dt: float, period: float | None = None) -> PelicanError:
    """The error for a run whose state became NaN or inf near ``t``."""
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
        f"the simulation diverged at t = {t:.6g} s (the state became NaN or inf; method "
        f"{method!r}): {advice}"
    )


def _run_fixed(ctrl, fd, clip, monitor, q, dq, z, grid, rec, method, progress, hold, dt, fused):
    """RK4 or semi-implicit Euler on the augmented state ``(q, q̇, z, W)``.

    ``W`` is the work of the applied torque, ``Ẇ = q̇ᵀτ``, integrated with the same method so
    that ``E - E(0) - W`` measures the integrator's energy error alone. Returns the recorded
    ``q``, ``q̇``, ``z``, ``W`` and commanded torque (the first stage of each step is the
    controller at the grid instant, so nothing is evaluated twice). ``hold``: steps per
    control period (sample and hold), or None for continuous control. ``fused``: for RK4 on
    the analytic backend, ``(vector of the arm's combinations, effort limits)``: each stage is
    then one compiled pass (:mod:`pelican_pin._rk4`), with the same numbers.
    """
    batch = q.shape[:-1]
    nz = ctrl.state_dim
    n_rec = len(rec)
    out_q = np.empty((n_rec, *batch, 2))
    out_dq = np.empty((n_rec, *batch, 2))
    out_u = np.empty((n_rec, *batch, 2))
    out_w = np.empty((n_rec, *batch))
    out_z = np.empty((n_rec, *batch, nz)) if nz else None
    evaluate = ctrl.evaluate
    zder = ctrl.state_derivative
    steps = len(grid) - 1
    w = np.zeros(batch)

    def sample(t, q, dq, z):
        return evaluate(t, q, dq, z), (zder(t, q, dq, z) if nz else None)

    def f(t, q, dq, z, held):
        try:
            tau_cmd, dz = sample(t, q, dq, z) if held is None else held
            tau = clip(tau_cmd)
            ddq = fd(q, dq, tau)
        except Exception:  # a NaN stage state is divergence, whoever noticed it
            if _finite(q, dq, z):
                raise
            raise _NonFiniteError from None
        pw = dq[..., 0] * tau[..., 0] + dq[..., 1] * tau[..., 1]  # q̇ᵀτ, cheaper than a reduce
        return ddq, dz, tau_cmd, pw

    rk4 = None
    if fused is not None and method == "rk4":
        vec, lim, law = fused
        rk4 = _FusedRK4((vec, lim), q.shape, sample, nz, ctrl, law if hold is None else None)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=steps, unit="step", desc=f"simulate ({method})", leave=False)
    chunk = max(1, steps // 100)
    j = 0  # next record slot
    k = 0
    held = None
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
                    if nz:
                        out_z[j] = z
                    j += 1
                if rk4 is not None:
                    q, dq, z, w = nxt[:4]
                elif method == "euler":
                    w = w + h * p1
                    dq = dq + h * a1
                    q = q + h * dq
                    if nz:
                        z = z + h * w1
                else:
                    hh = 0.5 * h
                    v2, zz2 = dq + hh * a1, (z + hh * w1 if nz else None)
                    a2, w2, _, p2 = f(t + hh, q + hh * dq, v2, zz2, held)
                    v3, zz3 = dq + hh * a2, (z + hh * w2 if nz else None)
                    a3, w3, _, p3 = f(t + hh, q + hh * v2, v3, zz3, held)
                    v4, zz4 = dq + h * a3, (z + h * w3 if nz else None)
                    a4, w4, _, p4 = f(t + h, q + h * v3, v4, zz4, held)
                    h6 = h / 6.0
                    q = q + h6 * (dq + 2.0 * v2 + 2.0 * v3 + v4)
                    dq = dq + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
                    w = w + h6 * (p1 + 2.0 * p2 + 2.0 * p3 + p4)
                    if nz:
                        z = z + h6 * (w1 + 2.0 * w2 + 2.0 * w3 + w4)
                if rk4 is None and not _finite(q, dq):  # every step (the fused passes check
                    # their own): the report gives the time of the blow-up
                    raise _NonFiniteError
                if bar is not None and (k + 1) % chunk == 0:
                    bar.update(chunk)
            t_end = float(grid[steps])
            # with sample and hold, the last sample's torque may still be held at t_final
            held_at_end = hold is not None and steps % hold
            u_end = held[0] if held_at_end else evaluate(t_end, q, dq, z)
            monitor.see(t_end, u_end)
        except _NonFiniteError:
            # the step from grid[k] (whose state was finite) produced the NaN or inf
            raise _diverged(float(grid[k + 1]), method, dt, _period(hold, dt)) from None
        finally:
            if bar is not None:
                bar.close()
    out_q[j], out_dq[j], out_u[j], out_w[j] = q, dq, u_end, w
    if nz:
        out_z[j] = z
    return out_q, out_dq, out_z, out_w, out_u


def _run_dop853(ctrl, fd, clip, q0, dq0, z0, grid, rtol, atol, hold, dt):
    """scipy's DOP853 on the flattened batch (one shared adaptive step), output at ``grid``.

    The state is ``(q, q̇, z, W)`` per run, ``W`` the work of the applied torque. With ``hold``
    (steps per control period) each period is integrated on its own, the controller's torque
    and state derivative held at their values at the period's first instant. Returns ``q``,
    ``q̇``, ``z``, ``W`` at the grid and the held torques at the grid (None if continuous).
    """
    from scipy.integrate import solve_ivp

    batch = q0.shape[:-1]
    nz = ctrl.state_dim
    width = 5 + nz
    steps = len(grid) - 1

    def unpack(y):
        x = y.reshape(*batch, width)
        return x[..., :2], x[..., 2:4], (x[..., 4 : 4 + nz] if nz else None)

    def sample(t, y):
        q, dq, z = unpack(y)
        return ctrl.evaluate(t, q, dq, z), (ctrl.state_derivative(t, q, dq, z) if nz else None)

    def rhs(t, y, held):
        if not np.isfinite(y).all():
            raise _NonFiniteError(t)
        q, dq, _ = unpack(y)
        tau_cmd, dz = sample(t, y) if held is None else held
        tau = np.broadcast_to(clip(tau_cmd), (*batch, 2))
        ddq = np.broadcast_to(fd(q, dq, tau), (*batch, 2))
        parts = [dq, ddq]
        if nz:
            parts.append(np.broadcast_to(dz, (*batch, nz)))
        parts.append((dq * tau).sum(axis=-1, keepdims=True))
        return np.concatenate(parts, axis=-1).reshape(-1)

    w0 = np.zeros((*batch, 1))
    y = np.concatenate([q0, dq0] + ([z0] if nz else []) + [w0], axis=-1).reshape(-1)
    period = steps if hold is None else hold
    x = np.empty((len(grid), y.size))
    x[0] = y
    held_u = None if hold is None else np.empty((len(grid), *batch, 2))
    with np.errstate(over="ignore", invalid="ignore"):  # divergence is detected and reported
        for s in range(0, steps, period):
            e = min(s + period, steps)
            held = None
            if hold is not None:
                tau_cmd, dz = sample(float(grid[s]), y)
                held = (np.broadcast_to(tau_cmd, (*batch, 2)), dz)
                held_u[s:e] = held[0]
            try:
                sol = solve_ivp(
                    rhs,
                    (float(grid[s]), float(grid[e])),
                    y,
                    method="DOP853",
                    t_eval=grid[s : e + 1],
                    rtol=rtol,
                    atol=atol,
                    args=(held,),
                )
            except _NonFiniteError as exc:
                raise _diverged(float(exc.args[0]), "dop853", dt, _period(hold, dt)) from None
            if not sol.success or sol.y.shape[1] != e - s + 1:
                raise PelicanError(f"the DOP853 reference run failed: {sol.message}")
            x[s : e + 1] = sol.y.T
            y = sol.y[:, -1]
            if not np.isfinite(y).all():
                bad = np.flatnonzero(~np.isfinite(sol.y).all(axis=0))[0]
                raise _diverged(float(grid[s + bad]), "dop853", dt, _period(hold, dt))
    if held_u is not None:
        if steps % hold:
            held_u[steps] = held_u[steps - 1]  # the last sample's torque is still held
        else:
            held_u[steps] = np.broadcast_to(sample(float(grid[steps]), y)[0], (*batch, 2))
    x = x.reshape(len(grid), *batch, width)
    return x[..., :2], x[..., 2:4], (x[..., 4 : 4 + nz] if nz else None), x[..., -1], held_u


# --- command line -------------------------------------------------------------------------------

_DEFAULT_SET_POINT = (math.pi / 10, math.pi / 30)


def register_cli(subparsers: Any) -> None:
    """Add ``pelican-pin simulate`` to the CLI."""
    from .control import CONTROLLERS

    p = subparsers.add_parser(
        "simulate",
        help="simulate a joint-space controller on the Pelican",
        description=(
            "Simulate the Pelican under one of the book's joint-space controllers. Known "
            f"controllers: {', '.join(CONTROLLERS)}. Regulators default to the set point "
            f"--qd {_DEFAULT_SET_POINT[0]:.6g} {_DEFAULT_SET_POINT[1]:.6g}; pd-plus and "
            "computed-torque default to the reference trajectory (5.7)."
        ),
    )
    p.add_argument("--controller", default="pd-gravity", metavar="NAME", help="controller name")
    goal = p.add_mutually_exclusive_group()
    goal.add_argument("--qd", nargs=2, type=float, metavar=("Q1", "Q2"), help="set point, rad")
    goal.add_argument("--reference", action="store_true", help="track the trajectory (5.7)")
    for gain, unit in (("kp", "N m/rad"), ("kv", "N m s/rad"), ("ki", "N m/(rad s)")):
        p.add_argument(
            f"--{gain}", nargs="+", type=float, metavar="K", help=f"gain, {unit}: 1 or 2 numbers"
        )
    p.add_argument("--q0", nargs=2, type=float, default=(0.0, 0.0), metavar=("Q1", "Q2"))
    p.add_argument("--dq0", nargs=2, type=float, default=(0.0, 0.0), metavar=("V1", "V2"))
    p.add_argument("--t", type=float, default=5.0, metavar="T", help="duration, s (default 5)")
    p.add_argument("--dt", type=float, default=1e-3, metavar="DT", help="step, s (default 1e-3)")
    p.add_argument("--method", default="rk4", help=f"one of {', '.join(METHODS)}")
    p.add_argument("--backend", default="analytic", help=f"one of {', '.join(BACKENDS)}")
    p.add_argument("--no-saturation", action="store_true", help="do not clip the torques")
    p.add_argument(
        "--control-period",
        type=float,
        default=None,
        metavar="T",
        help="digital control: sample the controller every T s (a multiple of --dt) and hold "
        "its torque in between (default: continuous, evaluated at every integrator stage)",
    )
    p.add_argument(
        "--params",
        nargs="+",
        default=None,
        metavar="NAME=VALUE|FILE",
        help="simulate another arm: Table 5.1 with these changes (e.g. m2=3.0, or a .json/.toml "
        "file of them)",
    )
    p.add_argument("--out", metavar="RUN.npz", help="write the run to this .npz file")
    p.add_argument(
        "--plot", metavar="FIG.png", help="plot positions, errors and torques (.png, .pdf, .svg)"
    )
    p.set_defaults(func=_simulate_command)


def _gain_arg(name: str, values: list[float] | None) -> Any:
    if values is None:
        return None
    if len(values) not in (1, 2):
        raise PelicanError(f"--{name} takes 1 or 2 numbers (diagonal gains), got {len(values)}")
    return values[0] if len(values) == 1 else values


def _simulate_command(args: argparse.Namespace) -> int:
    from .control import CONTROLLERS, make_controller

    if args.controller not in CONTROLLERS:
        raise PelicanError(
            f"unknown controller {args.controller!r}; known controllers: {', '.join(CONTROLLERS)}"
        )
    # Everything that can fail without simulating is checked first: outputs, extras, params.
    out = output_path(args.out, "simulation file (--out)") if args.out else None
    fig = None
    if args.plot:
        fig = figure_path(args.plot, "figure (--plot)")
        require("matplotlib", "simulate --plot")
    params = parse_params(args.params)
    _, needs_set_point = CONTROLLERS[args.controller]
    if args.qd is not None:
        qd = np.array(args.qd)
    elif args.reference or not needs_set_point:
        qd = None
    else:
        qd = np.array(_DEFAULT_SET_POINT)
    ctrl = make_controller(
        args.controller,
        kp=_gain_arg("kp", args.kp),
        kv=_gain_arg("kv", args.kv),
        ki=_gain_arg("ki", args.ki),
        qd=qd,
    )
    steps = math.ceil(args.t / args.dt) if args.t > 0 and args.dt > 0 else 0
    res = simulate(
        ctrl,
        args.q0,
        args.dq0,
        args.t,
        dt=args.dt,
        method=args.method,
        backend=args.backend,
        params=params,
        saturate=not args.no_saturation,
        control_period=args.control_period,
        progress=steps >= 2000,
    )
    print(f"controller: {res.controller}")
    if args.control_period is None:
        print("control: continuous (the controller is evaluated at every integrator stage)")
    else:
        hold = round(args.control_period / res.dt)
        print(f"control: sample and hold every {args.control_period:g} s ({hold} steps)")
    if params != PELICAN:
        changed = {k: v for k, v in params.as_dict().items() if v != PELICAN.as_dict()[k]}
        print("arm: Table 5.1 with " + ", ".join(f"{k} = {v:g}" for k, v in changed.items()))
    print(f"{res.steps} steps of {res.dt:g} s ({res.method}, {res.backend} backend)")
    print(f"q(T)   = [{res.q[-1, 0]:+.6f}, {res.q[-1, 1]:+.6f}] rad")
    if res.error is not None:
        e = res.error
        print(f"q~(T)  = [{e[-1, 0]:+.3e}, {e[-1, 1]:+.3e}] rad; max |q~| = {np.abs(e).max():.3e}")
    print(f"max |tau| = [{np.abs(res.tau[:, 0]).max():.3f}, {np.abs(res.tau[:, 1]).max():.3f}] N m")
    print(f"saturation: {res.saturation}")
    if out is not None:
        print(f"wrote {res.save_npz(out)}")
    if fig is not None:
        print(f"wrote {_plot(res, fig)}")
    return 0


def _plot(res: SimResult, path: str | Path) -> Path:
    """Positions, errors and torques of a run, written atomically to ``path``."""
    require("matplotlib", "simulate --plot")
    # A bare Figure renders with Agg and leaves pyplot's global backend and state alone.
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 8))
    axes = fig.subplots(3, 1, sharex=True)
    colours = ("tab:blue", "tab:orange")
    for j, c in enumerate(colours):
        axes[0].plot(res.t, res.q[:, j], color=c, label=f"q{j + 1}")
        if res.qd is not None:
            axes[0].plot(res.t, np.broadcast_to(res.qd, res.q.shape)[:, j], "--", color=c,
                         label=f"qd{j + 1}")  # fmt: skip
            axes[1].plot(res.t, res.error[:, j], color=c, label=f"q~{j + 1}")
        axes[2].plot(res.t, res.tau[:, j], color=c, label=f"tau{j + 1} applied")
        axes[2].plot(res.t, res.tau_cmd[:, j], ":", color=c, label=f"tau{j + 1} commanded")
    peak = max(float(np.abs(res.tau_cmd).max()), 1e-3)
    for j, c in enumerate(colours):  # draw a limit only where the torque comes near it
        if res.limits.effort[j] < 1.5 * peak:
            for s in (-1, 1):
                axes[2].axhline(s * res.limits.effort[j], color=c, lw=0.8, ls="-.")
    top = 1.1 * max([peak] + [e for e in res.limits.effort if e < 1.5 * peak])
    axes[2].set_ylim(-top, top)
    axes[0].set_ylabel("position [rad]")
    axes[1].set_ylabel("error qd - q [rad]")
    axes[2].set_ylabel("torque [N m]")
    axes[2].set_xlabel("t [s]")
    axes[0].set_title(
        f"{res.controller.split('(')[0]}: {res.method}, {res.backend} backend, "
        f"saturation {'on' if res.saturation.applied else 'off'}, "
        + (
            "continuous control"
            if res.meta.get("control_period") is None
            else f"control every {res.meta['control_period']:g} s"
        )
    )
    for ax in axes:
        ax.grid(True, alpha=0.3)
        if ax.lines:
            ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return write_figure(path, fig, dpi=100, what="figure (--plot)")
