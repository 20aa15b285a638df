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

Energy: :func:`energy` gives ``E = K + U`` along a run; :func:`power_residual` the balance
``E(t) - E(0) - ∫₀ᵗ q̇ᵀ τ ds`` (zero for the exact solution, since ``dE/dt = q̇ᵀ τ``).

The independent cross-check of this simulator in MuJoCo is :mod:`pelican_pin.mujoco_sim`.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._validate import broadcast_vectors, check_params, positive_time
from .control import Controller, as_controller
from .errors import PelicanError
from .params import PELICAN, PELICAN_LIMITS, JointLimits, PelicanParams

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
        """Write the arrays and the run's settings (JSON in ``meta``) to ``path`` (.npz)."""
        path = Path(path)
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
        try:
            with path.open("wb") as fh:
                np.savez(fh, meta=np.array(json.dumps(meta)), **arrays)
        except OSError as exc:
            raise PelicanError(f"cannot write {path}: {exc}") from exc
        return path

    @classmethod
    def load_npz(cls, path: str | Path) -> SimResult:
        """Read a run written by :meth:`save_npz`."""
        try:
            with np.load(Path(path), allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
        except (OSError, ValueError) as exc:
            raise PelicanError(f"cannot read simulation file {path}: {exc}") from exc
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


class _Monitor:
    """Counts limit exceedances of the commanded torque at the grid instants."""

    def __init__(self, limits: JointLimits, batch: tuple[int, ...]) -> None:
        self.lim = np.array(limits.effort)
        self.count = np.zeros(2, dtype=np.int64)
        self.first = np.full(2, np.nan)
        self.runs = np.zeros(batch, dtype=bool)
        self.batch = batch

    def see(self, t: float, tau_cmd: np.ndarray) -> None:
        over = np.abs(tau_cmd) > self.lim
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
        progress: show a tqdm progress bar (fixed-step methods).

    Returns:
        A :class:`SimResult`; ``result.saturation`` reports the limits' exceedances.

    Raises:
        PelicanError: unknown method or backend, ``dt`` or ``t_final`` not > 0, bad shapes,
            a controller returning the wrong shape, or a run whose state became non-finite.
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
        full_q, full_dq, full_z, full_w = _run_dop853(ctrl, fd, clip, q0, dq0, z0, grid, rtol, atol)
        traj_q, traj_dq, traj_w = full_q[rec], full_dq[rec], full_w[rec]
        traj_z = full_z[rec] if nz else None
        tau_cmd = np.empty((len(rec), *batch, 2))
        i = 0
        for k in range(len(grid)):  # the monitor sees every grid instant, as for rk4/euler
            u = ctrl.evaluate(float(grid[k]), full_q[k], full_dq[k], full_z[k] if nz else None)
            monitor.see(float(grid[k]), u)
            if rec[i] == k:
                tau_cmd[i] = np.broadcast_to(u, (*batch, 2))
                i += 1
    else:
        traj_q, traj_dq, traj_z, traj_w, tau_cmd = _run_fixed(
            ctrl, fd, clip, monitor, q0, dq0, z0, grid, rec, method, progress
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
        meta={"record_every": int(record_every)}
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


def _diverged(t: float) -> PelicanError:
    return PelicanError(
        f"the simulation diverged: the state became NaN or inf near t = {t:.6g} s; use a "
        "smaller dt, method 'rk4' or 'dop853', or check the controller's gains"
    )


def _run_fixed(ctrl, fd, clip, monitor, q, dq, z, grid, rec, method, progress):
    """RK4 or semi-implicit Euler on the augmented state ``(q, q̇, z, W)``.

    ``W`` is the work of the applied torque, ``Ẇ = q̇ᵀτ``, integrated with the same method so
    that ``E - E(0) - W`` measures the integrator's energy error alone. Returns the recorded
    ``q``, ``q̇``, ``z``, ``W`` and commanded torque (the first stage of each step is the
    controller at the grid instant, so nothing is evaluated twice).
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

    def f(t, q, dq, z):
        tau_cmd = evaluate(t, q, dq, z)
        tau = clip(tau_cmd)
        ddq = fd(q, dq, tau)
        pw = dq[..., 0] * tau[..., 0] + dq[..., 1] * tau[..., 1]  # q̇ᵀτ, cheaper than a reduce
        return ddq, (zder(t, q, dq, z) if nz else None), tau_cmd, pw

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=steps, unit="step", desc=f"simulate ({method})", leave=False)
    chunk = max(1, steps // 100)
    j = 0  # next record slot
    k = 0
    # a diverging run overflows on its way to inf: it is detected and reported, not warned about
    with np.errstate(over="ignore", invalid="ignore"):
        try:
            for k in range(steps):
                t, h = float(grid[k]), float(grid[k + 1] - grid[k])
                a1, w1, u1, p1 = f(t, q, dq, z)
                monitor.see(t, u1)
                if rec[j] == k:
                    out_q[j], out_dq[j], out_u[j], out_w[j] = q, dq, u1, w
                    if nz:
                        out_z[j] = z
                    j += 1
                if method == "euler":
                    w = w + h * p1
                    dq = dq + h * a1
                    q = q + h * dq
                    if nz:
                        z = z + h * w1
                else:
                    hh = 0.5 * h
                    v2, zz2 = dq + hh * a1, (z + hh * w1 if nz else None)
                    a2, w2, _, p2 = f(t + hh, q + hh * dq, v2, zz2)
                    v3, zz3 = dq + hh * a2, (z + hh * w2 if nz else None)
                    a3, w3, _, p3 = f(t + hh, q + hh * v2, v3, zz3)
                    v4, zz4 = dq + h * a3, (z + h * w3 if nz else None)
                    a4, w4, _, p4 = f(t + h, q + h * v3, v4, zz4)
                    h6 = h / 6.0
                    q = q + h6 * (dq + 2.0 * v2 + 2.0 * v3 + v4)
                    dq = dq + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
                    w = w + h6 * (p1 + 2.0 * p2 + 2.0 * p3 + p4)
                    if nz:
                        z = z + h6 * (w1 + 2.0 * w2 + 2.0 * w3 + w4)
                if (k + 1) % chunk == 0:
                    if bar is not None:
                        bar.update(chunk)
                    if not (np.isfinite(q).all() and np.isfinite(dq).all()):
                        raise _diverged(float(grid[k + 1]))
            t_end = float(grid[steps])
            u_end = evaluate(t_end, q, dq, z)
            monitor.see(t_end, u_end)
        except PelicanError as exc:
            finite = np.isfinite(q).all() and np.isfinite(dq).all()
            if finite or str(exc).startswith("the simulation diverged"):
                raise
            raise _diverged(float(grid[k])) from exc
        finally:
            if bar is not None:
                bar.close()
    out_q[j], out_dq[j], out_u[j], out_w[j] = q, dq, u_end, w
    if nz:
        out_z[j] = z
    if not (np.isfinite(out_q).all() and np.isfinite(out_dq).all()):
        bad = np.flatnonzero(~np.isfinite(out_q).reshape(n_rec, -1).all(axis=1))
        raise _diverged(float(grid[rec[bad[0]]]) if bad.size else float(grid[-1]))
    return out_q, out_dq, out_z, out_w, out_u


def _run_dop853(ctrl, fd, clip, q0, dq0, z0, grid, rtol, atol):
    """scipy's DOP853 on the flattened batch (one shared adaptive step), output at ``grid``.

    The state is ``(q, q̇, z, W)`` per run, ``W`` the work of the applied torque.
    """
    from scipy.integrate import solve_ivp

    batch = q0.shape[:-1]
    nz = ctrl.state_dim
    width = 5 + nz
    last_t = [float("nan")]

    def unpack(y):
        x = y.reshape(*batch, width)
        return x[..., :2], x[..., 2:4], (x[..., 4 : 4 + nz] if nz else None)

    def rhs(t, y):
        last_t[0] = t
        if not np.isfinite(y).all():
            raise _diverged(t)
        q, dq, z = unpack(y)
        tau = np.broadcast_to(clip(ctrl.evaluate(t, q, dq, z)), (*batch, 2))
        ddq = np.broadcast_to(fd(q, dq, tau), (*batch, 2))
        parts = [dq, ddq]
        if nz:
            parts.append(np.broadcast_to(ctrl.state_derivative(t, q, dq, z), (*batch, nz)))
        parts.append((dq * tau).sum(axis=-1, keepdims=True))
        return np.concatenate(parts, axis=-1).reshape(-1)

    w0 = np.zeros((*batch, 1))
    x0 = np.concatenate([q0, dq0] + ([z0] if nz else []) + [w0], axis=-1).reshape(-1)
    try:
        with np.errstate(over="ignore", invalid="ignore"):  # divergence is detected and reported
            sol = solve_ivp(
                rhs, (0.0, float(grid[-1])), x0, method="DOP853", t_eval=grid, rtol=rtol, atol=atol
            )
    except PelicanError as exc:
        if np.isfinite(last_t[0]) and not str(exc).startswith("the simulation diverged"):
            raise _diverged(last_t[0]) from exc
        raise
    if not sol.success or sol.y.shape[1] != len(grid):
        raise PelicanError(f"the DOP853 reference run failed: {sol.message}")
    x = sol.y.T.reshape(len(grid), *batch, width)
    if not np.isfinite(x).all():
        bad = np.flatnonzero(~np.isfinite(x).reshape(len(grid), -1).all(axis=1))[0]
        raise _diverged(float(grid[bad]))
    return x[..., :2], x[..., 2:4], (x[..., 4 : 4 + nz] if nz else None), x[..., -1]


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
    p.add_argument("--out", metavar="RUN.npz", help="write the run to this .npz file")
    p.add_argument("--plot", metavar="FIG.png", help="plot positions, errors and torques")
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
        saturate=not args.no_saturation,
        progress=steps >= 2000,
    )
    print(f"controller: {res.controller}")
    print(f"{res.steps} steps of {res.dt:g} s ({res.method}, {res.backend} backend)")
    print(f"q(T)   = [{res.q[-1, 0]:+.6f}, {res.q[-1, 1]:+.6f}] rad")
    if res.error is not None:
        e = res.error
        print(f"q~(T)  = [{e[-1, 0]:+.3e}, {e[-1, 1]:+.3e}] rad; max |q~| = {np.abs(e).max():.3e}")
    print(f"max |tau| = [{np.abs(res.tau[:, 0]).max():.3f}, {np.abs(res.tau[:, 1]).max():.3f}] N m")
    print(f"saturation: {res.saturation}")
    if args.out:
        print(f"wrote {res.save_npz(args.out)}")
    if args.plot:
        print(f"wrote {_plot(res, args.plot)}")
    return 0


def _plot(res: SimResult, path: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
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
        f"saturation {'on' if res.saturation.applied else 'off'}"
    )
    for ax in axes:
        ax.grid(True, alpha=0.3)
        if ax.lines:
            ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    out = Path(path)
    try:
        fig.savefig(out, dpi=100)
    except OSError as exc:
        raise PelicanError(f"cannot write {out}: {exc}") from exc
    finally:
        plt.close(fig)
    return out
