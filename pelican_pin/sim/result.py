"""What a run returns: :class:`SimResult` (with its ``.npz`` file), :class:`Saturation`, energy.

:func:`energy` gives ``E = K + U`` along a run; :func:`power_residual` the balance
``E(t) - E(0) - ∫₀ᵗ q̇ᵀ τ ds`` (zero for the exact solution, since ``dE/dt = q̇ᵀ τ``).
"""

from __future__ import annotations

import io
import json
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from .._frozen import frozen, unpickle_frozen
from .._io import output_path, read_npz, write_bytes
from .._numbers import finite_float
from ..errors import PelicanError
from ..params import PELICAN, PELICAN_LIMITS, JointLimits, PelicanParams

__all__ = [
    "Saturation",
    "SaturationMonitor",
    "SimResult",
    "energy",
    "frozen",
    "power",
    "power_residual",
]


def _frozen_or_none(a: np.ndarray | None) -> np.ndarray | None:
    return None if a is None else frozen(a)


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

    def __setstate__(self, state: dict[str, Any]) -> None:
        unpickle_frozen(self, state)


class SaturationMonitor:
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
        """Count the exceedances of the torque commanded at the grid instant ``t``."""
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
            runs=frozen(self.runs),
        )


@dataclass(frozen=True, eq=False)
class SimResult:
    """One (batched) run. Arrays have time first: ``q[k]`` is the state at ``t[k]``.

    ``q``, ``dq``, ``tau_cmd`` (controller output), ``tau`` (applied, after saturation) have
    shape ``(T, *batch, 2)``; ``z`` (controller state) ``(T, *batch, state_dim)`` or None;
    ``qd`` the desired position at ``t`` (broadcastable to ``q``) or None; ``work``
    ``W(t) = ∫₀ᵗ q̇ᵀτ ds`` of the applied torque, integrated with the state, ``(T, *batch)``.
    ``face`` names the model that was integrated (``"analytic"``, ``"pinocchio"``, or
    ``"mujoco"`` for :func:`pelican_pin.mujoco_sim.mujoco_simulate`). ``meta`` holds
    ``record_every``, ``control_period`` (None: continuous control; else the sample-and-hold
    period, s) and, for ``"dop853"``, ``rtol`` and ``atol``.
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
    face: str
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
        path = output_path(path, "simulation file", (".npz",))
        arrays: dict[str, Any] = {  # Any: numpy's stub types savez's **arrays as its flags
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
            "face": self.face,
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

    def __setstate__(self, state: dict[str, Any]) -> None:
        unpickle_frozen(self, state)

    @classmethod
    def load_npz(cls, path: str | Path) -> SimResult:
        """Read a run written by :meth:`save_npz` (files that say ``backend`` for ``face`` too).

        Every entry is checked (the meta settings' types and values, the arrays' shapes
        against ``t`` and ``q``): a file that is not such a run, or was altered, raises a
        :class:`PelicanError` naming the file and the entry.
        """
        if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)) or str(path) == "":
            raise PelicanError(
                f"simulation file must be a file path (str or os.PathLike), got {path!r}"
            )
        arrays = read_npz(path, "simulation file")
        if "meta" not in arrays:
            raise PelicanError(f"{path} is not a pelican-pin simulation file (no meta entry)")
        try:
            meta = json.loads(str(arrays["meta"]))
        except (ValueError, RecursionError) as exc:  # (JSON nested past Python's recursion)
            raise PelicanError(f"{path}: its meta entry is not JSON: {exc}") from exc
        _check_entries(path, arrays, meta)
        _check_arrays(path, arrays)
        entry = _MetaReader(path)
        sat = meta["saturation"]
        known = {
            *("method", "face", "backend", "dt", "steps"),
            *("params", "limits", "controller", "saturation"),
        }
        face = "face" if "face" in meta else "backend" if "backend" in meta else None
        saturation = (
            entry.pair("saturation.limits", sat["limits"], _positive_number, "numbers > 0 (N m)"),
            entry.value("saturation.applied", sat["applied"], _switch, "true or false"),
            entry.pair("saturation.count", sat["count"], _count, "integers >= 0"),
            entry.pair(
                "saturation.first_time", sat["first_time"], _time_or_nan, "times >= 0 (s) or NaN"
            ),
        )
        method = entry.value("method", meta["method"], _text, "a string")
        face_name = "" if face is None else entry.value(face, meta[face], _text, "a string")
        dt = entry.value("dt", meta["dt"], _positive_number, "a number > 0 (s)")
        steps = entry.value("steps", meta["steps"], _count, "an integer >= 0")
        params = entry.params(meta["params"])
        limits = entry.limits(meta["limits"])
        controller = entry.value("controller", meta["controller"], _text, "a string")
        for key, ok, what in _OPTIONAL:  # the settings save_npz writes when they apply
            if key in meta:
                entry.value(key, meta[key], ok, what)
        return cls(
            t=frozen(arrays["t"]),
            q=frozen(arrays["q"]),
            dq=frozen(arrays["dq"]),
            tau_cmd=frozen(arrays["tau_cmd"]),
            tau=frozen(arrays["tau"]),
            z=_frozen_or_none(arrays.get("z")),
            qd=_frozen_or_none(arrays.get("qd")),
            work=frozen(arrays["work"]),
            saturation=Saturation(
                (float(saturation[0][0]), float(saturation[0][1])),
                bool(saturation[1]),
                (int(saturation[2][0]), int(saturation[2][1])),
                (float(saturation[3][0]), float(saturation[3][1])),
                frozen(arrays["saturation_runs"]),
            ),
            method=method,
            face=face_name,
            dt=float(dt),
            steps=int(steps),
            params=params,
            limits=limits,
            controller=controller,
            meta={k: v for k, v in meta.items() if k not in known},
        )


#: What :meth:`SimResult.save_npz` always writes: arrays, and keys of the ``meta`` JSON.
_ARRAYS = ("t", "q", "dq", "tau_cmd", "tau", "work", "saturation_runs")
_META = ("method", "dt", "steps", "params", "limits", "controller", "saturation")
_SATURATION = ("limits", "applied", "count", "first_time")


def _check_entries(path: str | Path, arrays: dict[str, np.ndarray], meta: Any) -> None:
    """Raise unless the file has every entry of a simulation file, saying which it lacks."""
    if not isinstance(meta, dict):
        raise PelicanError(
            f"{path} is not a pelican-pin simulation file: its meta entry is a JSON "
            f"{type(meta).__name__}, not an object of the run's settings"
        )
    sat = meta.get("saturation", {})
    keys = [k for k in _META if k not in meta]
    keys += [f"saturation.{k}" for k in _SATURATION if not isinstance(sat, dict) or k not in sat]
    missing = {"arrays": [k for k in _ARRAYS if k not in arrays], "meta keys": keys}
    lacks = " and ".join(f"the {what} {names}" for what, names in missing.items() if names)
    if lacks:
        raise PelicanError(
            f"{path} is not a pelican-pin simulation file: it lacks {lacks}; a "
            "simulation file (SimResult.save_npz, pelican-pin simulate --out) holds the arrays "
            f"{', '.join(_ARRAYS)} and a meta entry (JSON) with {', '.join(_META)}"
        )


def _not_valid(path: str | Path, entry: str, what: str) -> PelicanError:
    return PelicanError(
        f"{path} is not a valid simulation file: {entry} {what}; the file was altered or not "
        "written by SimResult.save_npz (pelican-pin simulate --out)"
    )


def _check_arrays(path: str | Path, arrays: dict[str, np.ndarray]) -> None:
    """Raise unless the arrays have the dtypes and shapes of one run: ``t`` (T,), ``q``,
    ``dq``, ``tau_cmd``, ``tau`` (T, *batch, 2), ``work`` (T, *batch), ``saturation_runs``
    (batch), ``z`` (T, *batch, state_dim) and ``qd`` (broadcastable to ``q``) if present."""
    for name in (*_ARRAYS, "z", "qd"):  # (energy is written for readers, not read)
        value = arrays.get(name)
        if value is None:
            continue
        kinds, what = ("b", "booleans") if name == "saturation_runs" else ("iuf", "real numbers")
        if value.dtype.kind not in kinds:
            raise _not_valid(path, f"the array {name!r}", f"must hold {what}, got {value.dtype}")
    t, q = arrays["t"], arrays["q"]
    if t.ndim != 1 or t.size == 0:
        raise _not_valid(path, "the array 't'", f"must have shape (T,), T >= 1, got {t.shape}")
    if not np.isfinite(t).all():
        k = int(np.argmin(np.isfinite(t)))
        raise _not_valid(path, "the array 't'", f"must hold finite times, got t[{k}] = {t[k]}")
    later = np.diff(t) > 0
    if not later.all():
        k = int(np.argmin(later))
        raise _not_valid(
            path,
            "the array 't'",
            f"must increase, got t[{k}] = {float(t[k]):g} s, t[{k + 1}] = {float(t[k + 1]):g} s",
        )
    if q.ndim < 2 or q.shape[0] != t.size or q.shape[-1] != 2:
        raise _not_valid(
            path,
            "the array 'q'",
            f"must have shape (T, *batch, 2) with T = {t.size} (as t), got {q.shape}",
        )
    finite = np.isfinite(q).reshape(t.size, -1).all(axis=-1)
    if not finite.all():  # save_npz refuses them; simulate stops a run that diverges
        k = int(np.argmin(finite))
        raise _not_valid(
            path, "the array 'q'", f"must hold finite angles, got NaN or inf at t = {t[k]:g} s"
        )
    batch = q.shape[1:-1]
    expected: dict[str, tuple[int, ...]] = {
        "dq": q.shape,
        "tau_cmd": q.shape,
        "tau": q.shape,
        "work": q.shape[:-1],
        "saturation_runs": batch,
    }
    if batch == () and arrays["saturation_runs"].shape == (1,):
        expected["saturation_runs"] = (1,)  # frozen() (ascontiguousarray) made () one entry
    for name, shape in expected.items():
        if arrays[name].shape != shape:
            raise _not_valid(
                path,
                f"the array {name!r}",
                f"must have shape {shape} (t is {t.shape}, q {q.shape}), got {arrays[name].shape}",
            )
    z = arrays.get("z")
    if z is not None and (z.ndim != q.ndim or z.shape[:-1] != q.shape[:-1]):
        raise _not_valid(
            path,
            "the array 'z'",
            f"must have shape ({', '.join(map(str, q.shape[:-1]))}, state_dim) (t is "
            f"{t.shape}, q {q.shape}), got {z.shape}",
        )
    qd = arrays.get("qd")
    if qd is not None:
        try:
            fits = (
                qd.ndim >= 2
                and qd.shape[0] == t.size
                and np.broadcast_shapes(qd.shape, q.shape) == q.shape
            )
        except ValueError:
            fits = False
        if not fits:
            raise _not_valid(
                path,
                "the array 'qd'",
                f"must have shape (T, ..., 2), T = {t.size}, "
                f"broadcastable to q {q.shape}, got {qd.shape}",
            )


def _text(value: Any) -> bool:
    return isinstance(value, str)


def _positive_number(value: Any) -> bool:
    x = finite_float(value)
    return x is not None and x > 0


def _count(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


#: The meta settings of some runs (``simulate``'s ``record_every``, ``control_period``, and
#: DOP853's ``rtol``, ``atol``), each checked when a file has it.
_OPTIONAL: tuple[tuple[str, Callable[[Any], bool], str], ...] = (
    ("record_every", lambda v: _count(v) and v >= 1, "an integer >= 1"),
    ("control_period", lambda v: v is None or _positive_number(v), "null or a number > 0 (s)"),
    ("rtol", lambda v: _positive_number(v), "a number > 0"),
    ("atol", lambda v: _positive_number(v), "a number > 0"),
)


def _switch(value: Any) -> bool:
    return isinstance(value, bool)


def _time_or_nan(value: Any) -> bool:
    x = finite_float(value)
    return (x is not None and x >= 0) or (isinstance(value, float) and math.isnan(value))


class _MetaReader:
    """The settings of a simulation file's meta entry, each checked, named in the error."""

    def __init__(self, path: str | Path) -> None:
        self.path = path

    def value(self, key: str, value: Any, ok: Callable[[Any], bool], what: str) -> Any:
        if not ok(value):
            raise _not_valid(self.path, f"its meta key {key!r}", f"must be {what}, got {value!r}")
        return value

    def pair(self, key: str, value: Any, ok: Callable[[Any], bool], what: str) -> list[Any]:
        if not (isinstance(value, list) and len(value) == 2 and all(ok(v) for v in value)):
            raise _not_valid(
                self.path,
                f"its meta key {key!r}",
                f"must be a pair of {what} (shoulder, elbow), got {value!r}",
            )
        return value

    def params(self, value: Any) -> PelicanParams:
        return self._made(
            "params", value, PelicanParams, "the arm's parameters {} (numbers)", "is not an arm"
        )

    def limits(self, value: Any) -> JointLimits:
        return self._made("limits", value, JointLimits, "the pairs {}", "is not valid")

    def _made(self, key: str, value: Any, cls: Any, holds: str, invalid: str) -> Any:
        """``cls(**value)`` for the meta key ``key``: an object with exactly ``cls``' fields."""
        names = [f.name for f in fields(cls)]
        if not (isinstance(value, dict) and sorted(value) == sorted(names)):
            raise _not_valid(
                self.path,
                f"its meta key {key!r}",
                f"must be an object of {holds.format(', '.join(names))}, got {value!r}",
            )
        try:
            return cls(**value)
        except PelicanError as exc:
            raise _not_valid(self.path, f"its meta key {key!r}", f"{invalid}: {exc}") from None


def energy(result: SimResult) -> np.ndarray:
    """Total energy ``E = ½ q̇ᵀ M q̇ + U`` (Sect. 5.3) at the recorded times, shape (T, *batch)."""
    from .. import analytic

    _check_result(result)
    return analytic.total_energy(result.q, result.dq, params=result.params)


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
