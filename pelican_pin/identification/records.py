"""Records of sampled motion for identification, and the simulated excitation experiment.

A :class:`Record` holds ``t``, ``q``, ``tau`` (and optionally ``dq``) as sensors give them;
:func:`simulate_excitation` runs the arm (RK4, 1 ms) along an excitation under a PD controller
with a feed-forward from a deliberately wrong model, and records ``τ`` with Gaussian noise and
``q`` quantised.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import analytic
from .._io import output_path, read_npz, write_bytes
from .._numbers import finite_float
from .._validate import as_float_array, count, params_or_book, positive_time
from ..errors import PelicanError
from ..params import PELICAN, PelicanParams
from .excitation import EXCITATION, Excitation

__all__ = ["Record", "simulate_excitation"]

#: The sensors of the simulated experiment: torque noise (N m per joint) and the position
#: resolution (rad; 2π/2¹⁴, a 4096-line encoder in quadrature).
SIGMA = (0.5, 0.05)
QUANTUM = 2 * math.pi / 2**14


def _noise(sigma: Any, quantum: Any) -> tuple[np.ndarray, float]:
    sig = as_float_array("sigma", sigma)
    if sig.shape != (2,) or (sig < 0).any():
        raise PelicanError(f"sigma must be two standard deviations >= 0 (N m), got {sigma!r}")
    step = finite_float(quantum)  # a real number (numpy scalars too), not a bool
    if step is None or not step >= 0:
        raise PelicanError(f"quantum must be a resolution >= 0 (rad), got {quantum!r}")
    return sig, step


@dataclass(frozen=True, eq=False)
class Record:
    """Sampled motion for identification: ``t`` (N,), ``q`` and ``tau`` (N, 2), ``dq`` or None.

    ``meta`` says how it was made (``params`` of the arm, ``period``, the noise); written to
    and read from ``.npz`` files (:meth:`save_npz`, :meth:`load_npz`, which also reads the
    runs of ``pelican-pin simulate --out``).
    """

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    dq: np.ndarray | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    def save_npz(self, path: str | Path) -> Path:
        """Write the arrays and ``meta`` (JSON) to ``path``."""
        path = output_path(path, "identification record", (".npz",))
        arrays: dict[str, Any] = {"t": self.t, "q": self.q, "tau": self.tau}
        if self.dq is not None:
            arrays["dq"] = self.dq
        try:
            text = json.dumps(self.meta)
        except (TypeError, ValueError, RecursionError) as exc:
            raise PelicanError(
                f"the record's meta must be JSON (numbers, strings, lists, objects), so that "
                f"{str(path)!r} reads back: {exc}"
            ) from None
        buffer = io.BytesIO()
        np.savez(buffer, meta=np.array(text), **arrays)
        try:
            return write_bytes(path, buffer.getvalue(), "identification record")
        except OSError as exc:
            raise PelicanError(f"cannot write {str(path)!r}: {exc}") from exc

    def with_noise(
        self, *, sigma: Sequence[float] = SIGMA, quantum: float = QUANTUM, seed: int = 0
    ) -> Record:
        """A copy as sensors would give it: ``τ`` plus Gaussian noise of standard deviation
        ``sigma`` (N m per joint, seeded by ``seed``), ``q`` rounded to multiples of
        ``quantum`` (rad; 0 keeps it exact)."""
        sig, quantum = _noise(sigma, quantum)
        seed = count("seed", seed, 0)  # (an int: a numpy integer is not JSON)
        rng = np.random.default_rng(seed)
        q = quantum * np.round(self.q / quantum) if quantum > 0 else self.q.copy()
        tau = self.tau + rng.normal(0.0, 1.0, self.tau.shape) * sig
        meta = {**self.meta, "sigma": sig.tolist(), "quantum": quantum, "seed": seed}
        return Record(self.t.copy(), q, tau, None if self.dq is None else self.dq.copy(), meta)

    @classmethod
    def load_npz(cls, path: str | Path) -> Record:
        """Read ``t``, ``q``, ``tau`` (and ``dq``, ``meta`` if present) from an ``.npz`` file."""
        arrays = read_npz(path, "identification record")
        missing = [k for k in ("t", "q", "tau") if k not in arrays]
        if missing:
            raise PelicanError(
                f"{path} lacks the arrays {missing}; an identification record holds t (N,), "
                "q (N, 2) and tau (N, 2), and optionally dq (N, 2)"
            )
        try:
            meta = json.loads(str(arrays["meta"])) if "meta" in arrays else {}
        except ValueError as exc:
            raise PelicanError(f"{path}: its meta entry is not JSON: {exc}") from exc
        _check_meta(path, meta)
        _check_arrays(path, arrays)
        return cls(arrays["t"], arrays["q"], arrays["tau"], arrays.get("dq"), meta)


def _check_arrays(path: str | Path, arrays: dict[str, np.ndarray]) -> None:
    """The shapes of a record's arrays: ``t`` (N,), ``q``, ``tau`` (and ``dq``) of one shape
    ``(N, 2)``, or ``(N, *batch, 2)`` for a file of a batch of runs (the joints last)."""
    t, q = np.shape(arrays["t"]), np.shape(arrays["q"])
    shapes: dict[str, tuple[int, ...]] = {"t": t}
    shapes.update((k, np.shape(arrays[k])) for k in ("q", "tau", "dq") if k in arrays)
    joints = {v for k, v in shapes.items() if k != "t"}
    if len(t) != 1 or len(q) < 2 or q[0] != t[0] or q[-1] != 2 or len(joints) > 1:
        given = ", ".join(f"{k} {v}" for k, v in shapes.items())
        raise PelicanError(
            f"{path}: an identification record holds t (N,) and q, tau (and dq) of one shape "
            f"(N, 2), or (N, *batch, 2) for a batch of runs (the joints last); it has {given}"
        )


def _check_meta(path: str | Path, meta: Any) -> None:
    """The entries of a record's ``meta`` that are read (``params``, ``period``), checked."""
    if not isinstance(meta, dict):
        raise PelicanError(
            f"{path}: its meta entry must be a JSON object (keys such as params, period), got "
            f"a {type(meta).__name__}"
        )
    if "params" in meta:
        names = ", ".join(f.name for f in dataclasses.fields(PelicanParams))
        value = meta["params"]
        try:
            if not isinstance(value, dict):
                raise PelicanError(f"got {value!r}")
            PelicanParams(**value)
        except (TypeError, PelicanError) as exc:
            raise PelicanError(
                f"{path}: its meta key 'params' must be the arm's parameters ({names}, "
                f"numbers): {exc}"
            ) from None
    period = meta.get("period")
    if period is not None and not (
        (x := finite_float(period)) is not None and x > 0 and not isinstance(period, bool)
    ):
        raise PelicanError(
            f"{path}: its meta key 'period' must be a number of seconds > 0 or null, got {period!r}"
        )


#: The longest record :func:`simulate_excitation` makes, in steps of ``dt`` (about 75 bytes a
#: step while it runs: the desired motion and its feed-forward at every RK4 stage).
MAX_STEPS = 10_000_000


def _gains(name: str, value: Any) -> np.ndarray:
    """Two gains >= 0, one per joint (not booleans)."""
    if isinstance(value, (bool, np.bool_)):
        raise PelicanError(f"{name} must be two numbers >= 0 (one per joint), got {value!r}")
    arr = as_float_array(name, value)
    if arr.shape != (2,) or (arr < 0).any():
        raise PelicanError(f"{name} must be two numbers >= 0 (one per joint), got {value!r}")
    return arr


def simulate_excitation(
    excitation: Excitation = EXCITATION,
    *,
    periods: int = 8,
    settle: int = 1,
    dt: float = 1e-3,
    sigma: Sequence[float] = SIGMA,
    quantum: float = QUANTUM,
    seed: int = 0,
    params: PelicanParams | None = None,
    nominal: PelicanParams | None = None,
    kp: Sequence[float] = (400.0, 20.0),
    kv: Sequence[float] = (30.0, 1.0),
) -> Record:
    """Run the arm ``params`` (None: Table 5.1) along ``excitation`` and record it as a sensor
    would.

    Controller (continuous time): ``τ = τ_ff(t) + Kp q̃ + Kv q̃̇`` with the feed-forward
    ``τ_ff`` the inverse dynamics of the desired motion on the ``nominal`` arm (default: Table
    5.1 with both masses 10 % too large, a model before identification). The run starts on the
    desired motion; the first ``settle`` periods are dropped, ``periods`` whole periods kept.
    Recorded: ``q`` rounded to multiples of ``quantum`` (rad; default 2π/2¹⁴, a 4096-line
    encoder in quadrature) and the applied ``τ`` plus Gaussian noise of standard deviation
    ``sigma`` (N m, per joint), seeded by ``seed``; no velocity.
    """
    from .. import sim
    from ..control import FunctionController

    arm = params_or_book(params)
    if not isinstance(excitation, Excitation):
        raise PelicanError(
            f"excitation must be an Excitation (e.g. EXCITATION or design_excitation()), "
            f"got {type(excitation).__name__}"
        )
    periods, settle = count("periods", periods, 1), count("settle", settle, 0)
    dt = positive_time("dt", dt)
    steps = excitation.period / dt
    if not abs(steps - round(steps)) < 1e-9 * steps:
        raise PelicanError(f"dt must divide the period {excitation.period} s, got {dt!r}")
    per = round(steps)
    if (settle + periods) * per > MAX_STEPS:
        raise PelicanError(
            f"{settle + periods} periods ({periods} kept, {settle} to settle) of {per:,} steps "
            f"is {(settle + periods) * per:,} steps; "
            f"at most {MAX_STEPS:,} (about 1 GB of record and feed-forward): fewer periods or "
            "a longer dt"
        )
    # the PD gains: two numbers >= 0 (one per joint), as the law multiplies them entrywise
    kp_, kv_ = (_gains(name, k) for name, k in (("kp", kp), ("kv", kv)))
    _noise(sigma, quantum)  # checked before the run, as is the seed
    count("seed", seed, 0)
    if nominal is None:
        nominal = dataclasses.replace(PELICAN, m1=1.1 * PELICAN.m1, m2=1.1 * PELICAN.m2)
    elif not isinstance(nominal, PelicanParams):  # (else named "params" by the face below)
        raise PelicanError(
            "nominal must be a PelicanParams (the arm of the feed-forward model) or None, got "
            f"{type(nominal).__name__}"
        )
    t_final = (settle + periods) * excitation.period
    # The desired motion and its feed-forward at every RK4 stage (steps of dt/2), in one batch.
    stages = np.arange(2 * (settle + periods) * per + 1) * (dt / 2)
    qd, dqd, ddqd = excitation(stages)
    tau_ff = analytic.torque(qd, dqd, ddqd, params=nominal)

    def law(t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        i = round(t / (dt / 2))
        return tau_ff[i] + kp_ * (qd[i] - q) + kv_ * (dqd[i] - dq)

    ctrl = FunctionController(law, "pd+feedforward")
    run = sim.simulate(ctrl, qd[0], dqd[0], t_final, dt=dt, params=arm)
    keep = slice(settle * per, (settle + periods) * per)
    meta = {
        "params": arm.as_dict(),
        "period": excitation.period,
        "controller": f"PD (kp {kp_.tolist()}, kv {kv_.tolist()}) + feed-forward of nominal",
        "nominal": nominal.as_dict(),
        "saturated": bool(run.saturation.bit),
    }
    clean = Record(
        np.array(run.t[keep]), np.array(run.q[keep]), np.array(run.tau[keep]), None, meta
    )
    return clean.with_noise(sigma=sigma, quantum=quantum, seed=seed)
