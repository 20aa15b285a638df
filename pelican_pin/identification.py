"""Identification of the Pelican's base parameters from sampled motion, by least squares.

**The base parameters.** Every coefficient of the model (5.3)-(5.4) is one of
``θ = [a, b, d, θ4, θ5]`` (times ``g`` for gravity), with ``a = m1 lc1² + m2 (l1² + lc2²) + I1
+ I2``, ``b = m2 l1 lc2``, ``d = m2 lc2² + I2``, ``θ4 = m1 lc1 + m2 l1``, ``θ5 = m2 lc2``. So
``τ = Y(q, q̇, q̈) θ`` (:func:`pelican_pin.analytic.regressor`) with a ``Y`` that holds no mass,
length nor inertia, and the five columns of ``Y`` are independent functions: θ is a minimal set
for the book's model read as "the coefficients of (5.3)-(5.4)". Two remarks decide what the five
numbers mean:

- ``b = l1 θ5`` for every arm. Treating ``b`` as a free coefficient is what makes the set
  five (and ``Y`` free of ``l1``); the data then *measure* ``l1 = b/θ5``, a check against the
  kinematics. An arm whose ``l1`` is known has only four independent dynamic parameters
  (``a``, ``d``, ``θ4``, ``θ5``).
- Of Table 5.1's eight numbers, ``l2`` does not enter the dynamics at all, ``l1`` is identified
  as ``b/θ5``, and the six masses, centres of mass and inertias enter only through ``a``,
  ``d``, ``θ4``, ``θ5``: none of them is identifiable alone (:func:`witness` builds other arms
  with the same θ, hence the same torques at every state).

Pinocchio's ``computeJointTorqueRegressor`` parametrises each body by its ten inertial
parameters; for this planar arm its stacked columns have rank 6, not 5: besides the four
directions the book's arms share with θ, it has the two first moments *across* the links
(centres of mass off the link lines, which the book's model has not), and it lacks the fifth
direction of θ, ``b`` apart from ``θ5`` (a change of ``l1``, which a given URDF cannot make).

**Physical consistency.** Positive ``m1, m2, lc1, lc2, I1, I2, l1`` with ``lc1 <= l1`` produce
a given θ if and only if (:func:`consistency`)
``θ5 > 0``, ``b > 0``, ``d > 0``, ``b² < d (a - d)`` and ``b θ5 < d θ4``.
Necessity: ``d (a - d) - b² = (m2 lc2² + I2)(m1 lc1² + I1) + I2 m2 l1² > 0`` (it is
``min_q det M(q)``) and ``d θ4 - b θ5 = m1 lc1 (m2 lc2² + I2) + I2 m2 l1 > 0``. Sufficiency:
with ``l1 = b/θ5`` any ``m2`` in ``(θ5²/d, min(θ4/l1, (a - d)/l1²))``, an interval that is not
empty exactly under the two inequalities, gives ``lc2 = θ5/m2``, ``I2 = d - m2 lc2² > 0``,
``m1 lc1 = θ4 - m2 l1 > 0`` and ``m1 lc1² + I1 = a - d - m2 l1² > 0``; a small ``lc1`` leaves
``I1 > 0``. A known ``l2`` (``lc2 <= l2``) narrows the interval to ``m2 >= θ5/l2``.

**Estimation** (:func:`identify`): from uniformly sampled ``t, q, τ`` (and optionally ``q̇``),

- ``period`` given (a periodic excitation, whole periods recorded): the periods are averaged,
  ``q`` is low-passed to ``harmonics`` multiples of ``1/period`` and differentiated exactly
  in the Fourier domain (noise-free periodic data then give θ to rounding);
- otherwise: local polynomial (Savitzky-Golay) smoothing and differentiation over
  ``smoothing`` seconds; the edges are dropped.

``form="direct"`` regresses ``τ = Y θ`` (needs ``q̈``); ``form="energy"`` regresses
``φ(t₂) - φ(t₁) = ∫ q̇ᵀ τ dt`` over consecutive ``interval``-second windows (the energy
theorem ``dE/dt = q̇ᵀ τ`` with ``E = φᵀ θ``, no ``q̈``). The direct form weights each joint's
rows by the inverse of its residual RMS (two steps). The result reports the regressor's
condition number (an ill-conditioned one, e.g. a constant pose, raises
:class:`PelicanError` rather than returning numbers), the estimate, its standard errors from the
residual, and the consistency above.

**Excitation** (:data:`EXCITATION`): a five-harmonic Fourier series of period 4 s whose
coefficients minimise the condition number of ``Y`` (:func:`design_excitation`), within
``|q| <= 2.6`` rad, ``|q̇| <= 0.8 · 2π`` rad/s and 80 % of the 150/15 N m torque limits.
:func:`simulate_excitation` runs the arm (RK4, 1 ms) under a PD controller with a feed-forward
from a deliberately wrong model, and records ``τ`` with Gaussian noise and ``q`` quantised.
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

from . import analytic
from ._validate import as_float_array, check_params
from .errors import PelicanError
from .params import PELICAN, STANDARD_GRAVITY, PelicanParams

__all__ = [
    "EXCITATION",
    "THETA_NAMES",
    "Consistency",
    "Excitation",
    "Identification",
    "Record",
    "command",
    "consistency",
    "design_excitation",
    "identify",
    "simulate_excitation",
    "witness",
]

#: Names and units of the components of θ.
THETA_NAMES = ("a", "b", "d", "m1 lc1 + m2 l1", "m2 lc2")
THETA_UNITS = ("kg m²", "kg m²", "kg m²", "kg m", "kg m")
FORMS = ("direct", "energy")


def _positive(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise PelicanError(f"{name} must be a number > 0 (seconds), got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise PelicanError(f"{name} must be a number > 0 (seconds), got {value!r}")
    return float(value)


def _count(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise PelicanError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _noise(sigma: Any, quantum: Any) -> tuple[np.ndarray, float]:
    sig = as_float_array("sigma", sigma)
    if sig.shape != (2,) or (sig < 0).any():
        raise PelicanError(f"sigma must be two standard deviations >= 0 (N m), got {sigma!r}")
    if isinstance(quantum, bool) or not (
        isinstance(quantum, (int, float)) and math.isfinite(quantum) and quantum >= 0
    ):
        raise PelicanError(f"quantum must be a resolution >= 0 (rad), got {quantum!r}")
    return sig, float(quantum)


# --- physical consistency ---------------------------------------------------------------------


@dataclass(frozen=True)
class Consistency:
    """Whether positive masses, lengths and inertias produce θ (see the module text).

    ``margins`` holds each condition as a relative margin, positive when it holds (e.g.
    ``1 - b²/(d (a - d))``); ``implied_l1 = b/θ5`` is the link length the dynamics imply.
    """

    ok: bool
    margins: dict[str, float]
    implied_l1: float

    def __str__(self) -> str:
        verdict = "physically consistent" if self.ok else "NOT physically consistent"
        failed = [k for k, v in self.margins.items() if not v > 0]
        why = f" (fails: {', '.join(failed)})" if failed else ""
        return f"{verdict}{why}; implied l1 = b/θ5 = {self.implied_l1:.6g} m"


def _theta(theta: Any) -> np.ndarray:
    th = as_float_array("theta", theta)
    if th.shape != (5,):
        raise PelicanError(
            f"theta must be the 5 base parameters {list(THETA_NAMES)}, got shape {th.shape}"
        )
    return th


def _interval(th: np.ndarray, l2: float | None) -> tuple[float, float, float]:
    """``(l1, lo, hi)``: the implied ``l1`` and the open interval of feasible ``m2``."""
    a, b, d, t4, t5 = th
    l1 = b / t5 if t5 != 0 else math.inf
    lo = t5 * t5 / d if d > 0 else math.inf
    if l2 is not None:
        lo = max(lo, t5 / l2)
    hi = min(t4 / l1, (a - d) / l1**2) if 0 < l1 < math.inf else -math.inf
    return l1, lo, hi


def consistency(theta: Any, l2: float | None = None) -> Consistency:
    """Check the conditions of the module text on ``θ = [a, b, d, θ4, θ5]``.

    ``l2`` (m), if given, adds ``lc2 <= l2`` (the centre of mass on link 2).
    """
    th = _theta(theta)
    if l2 is not None and not (isinstance(l2, (int, float)) and math.isfinite(l2) and l2 > 0):
        raise PelicanError(f"l2 must be a length > 0 (m) or None, got {l2!r}")
    a, b, d, t4, t5 = th
    with np.errstate(divide="ignore", invalid="ignore"):
        margins = {
            "m2 lc2 > 0": 1.0 if t5 > 0 else -1.0,
            "m2 l1 lc2 > 0": 1.0 if b > 0 else -1.0,
            "m2 lc2² + I2 > 0": 1.0 if d > 0 else -1.0,
            "b² < d (a - d)": float(1 - b * b / (d * (a - d))) if d * (a - d) > 0 else -1.0,
            "b θ5 < d θ4": float(1 - b * t5 / (d * t4)) if d * t4 > 0 else -1.0,
        }
    l1, lo, hi = _interval(th, l2)
    if l2 is not None:
        margins["lc2 <= l2"] = float(1 - lo / hi) if hi > 0 and lo < math.inf else -1.0
    ok = all(v > 0 for v in margins.values()) and lo < hi
    return Consistency(bool(ok), margins, float(l1))


def witness(theta: Any, g: float = STANDARD_GRAVITY, l2: float | None = None) -> PelicanParams:
    """An arm (positive masses, lengths, inertias) whose base parameters are ``theta``.

    ``m2`` is the geometric mean of its feasible interval, ``lc1`` half the largest value that
    keeps ``I1 > 0`` and ``lc1 <= l1``; ``l2`` defaults to ``max(l1, lc2)`` (it does not enter
    the dynamics). Raises :class:`PelicanError` when θ is not physically consistent.
    """
    check = consistency(theta, l2)
    if not check.ok:
        raise PelicanError(f"no arm has these base parameters: theta is {check}")
    th = _theta(theta)
    a, _, d, t4, t5 = th
    l1, lo, hi = _interval(th, l2)
    m2 = math.sqrt(lo * hi)
    lc2 = t5 / m2
    mu1 = t4 - m2 * l1  # m1 lc1
    zz1 = a - d - m2 * l1 * l1  # m1 lc1² + I1
    lc1 = min(l1, zz1 / mu1) / 2
    return PelicanParams(
        l1=l1,
        l2=l2 if l2 is not None else max(l1, lc2),
        lc1=lc1,
        lc2=lc2,
        m1=mu1 / lc1,
        m2=m2,
        I1=zz1 - mu1 * lc1,
        I2=d - m2 * lc2 * lc2,
        g=g,
    )


# --- the excitation trajectory ----------------------------------------------------------------


@dataclass(frozen=True)
class Excitation:
    """A finite Fourier series ``q(t) = offset + Σ_l [cos_l cos(l ω t) + sin_l sin(l ω t)]``,
    ``ω = 2π/period``, ``l = 1..L``; ``cos``/``sin`` are ``(2, L)`` amplitudes in rad.

    Calling it, ``exc(t)``, gives ``(q, q̇, q̈)`` of shape ``t.shape + (2,)``, so it serves as
    the desired motion of a controller of :mod:`pelican_pin.control`.
    """

    period: float
    offset: tuple[float, float]
    cos: tuple[tuple[float, ...], tuple[float, ...]]
    sin: tuple[tuple[float, ...], tuple[float, ...]]

    def __post_init__(self) -> None:
        _positive("period", self.period)
        shapes = [np.shape(as_float_array(n, getattr(self, n))) for n in ("cos", "sin")]
        offset = np.shape(as_float_array("offset", self.offset))
        if offset != (2,) or shapes[0] != shapes[1] or len(shapes[0]) != 2 or shapes[0][0] != 2:
            raise PelicanError(
                f"Excitation needs an offset of 2 angles and cos, sin amplitudes of one shape "
                f"(2, L); got offset {offset}, cos {shapes[0]}, sin {shapes[1]}"
            )

    def __call__(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = as_float_array("t", t)
        w = 2 * math.pi / self.period * np.arange(1, len(self.cos[0]) + 1)
        phase = t[..., None] * w
        c, s = np.cos(phase), np.sin(phase)
        A, B = np.asarray(self.cos), np.asarray(self.sin)
        q = np.asarray(self.offset) + c @ A.T + s @ B.T
        dq = (s * -w) @ A.T + (c * w) @ B.T
        ddq = (c * -(w * w)) @ A.T + (s * -(w * w)) @ B.T
        return q, dq, ddq

    def samples(self, per_period: int = 200) -> np.ndarray:
        """``per_period`` uniform sample times over one period, s."""
        return np.arange(per_period) * (self.period / per_period)

    def condition(self, per_period: int = 200, g: float = STANDARD_GRAVITY) -> float:
        """Condition number of ``Y`` stacked over one period of the motion (SI units)."""
        q, dq, ddq = self(self.samples(per_period))
        y = analytic.regressor(q, dq, ddq, _gravity(g), backend="numpy")
        return float(np.linalg.cond(y.reshape(-1, 5)))

    def peaks(self, params: PelicanParams = PELICAN, per_period: int = 2000) -> dict[str, Any]:
        """Largest ``|q|``, ``|q̇|``, ``|τ|`` per joint over a period (inverse dynamics)."""
        q, dq, ddq = self(self.samples(per_period))
        tau = analytic.torque(q, dq, ddq, params, backend="numpy")
        return {k: np.abs(v).max(axis=0) for k, v in (("q", q), ("dq", dq), ("tau", tau))}


def _as_excitation(x: np.ndarray, period: float, harmonics: int) -> Excitation:
    c = x[2 : 2 + 2 * harmonics].reshape(2, harmonics)
    s = x[2 + 2 * harmonics :].reshape(2, harmonics)
    return Excitation(
        period,
        (float(x[0]), float(x[1])),
        tuple(map(tuple, c.tolist())),
        tuple(map(tuple, s.tolist())),
    )


#: The shipped excitation: :func:`design_excitation` with its defaults (seed 3 of 6),
#: rounded to 1e-6 rad. Condition number of ``Y`` about 1.1; peaks about 2.5 / 1.8 rad,
#: 3.4 / 2.9 rad/s, 15 / 0.63 N m (shoulder / elbow) for Table 5.1.
EXCITATION = Excitation(
    period=4.0,
    offset=(-1.575106, 0.003059),
    cos=(
        (0.217963, -0.008118, 0.347476, 0.007531, -0.078188),
        (-0.40198, 0.000067, -0.033614, -0.000803, 0.006435),
    ),
    sin=(
        (0.591133, -0.017936, 0.027427, -0.005131, -0.12138),
        (1.755534, 0.006636, -0.017765, 0.000928, 0.015674),
    ),
)


def design_excitation(
    period: float = 4.0,
    harmonics: int = 5,
    params: PelicanParams = PELICAN,
    *,
    q_max: float = 2.6,
    dq_max: float = 0.8 * 2 * math.pi,
    tau_max: Sequence[float] = (120.0, 12.0),
    seeds: Sequence[int] = range(6),
    per_period: int = 200,
) -> Excitation:
    """Minimise ``log cond(Y)`` over the Fourier coefficients (SLSQP, scipy), from random
    starts ``seeds``, subject to ``|q| <= q_max``, ``|q̇| <= dq_max``, ``|τ| <= tau_max``
    (inverse dynamics of ``params``) at ``per_period`` samples; the best feasible result.
    """
    from ._extras import require

    optimize = require("scipy.optimize", "design_excitation")
    check_params(params)
    period, harmonics = _positive("period", period), _count("harmonics", harmonics, 1)
    n = 2 + 4 * harmonics
    t = np.arange(per_period) * (period / per_period)
    tau_lim = np.asarray(tau_max, dtype=float)

    def motion(x: np.ndarray) -> tuple[np.ndarray, ...]:
        return _as_excitation(x, period, harmonics)(t)

    def objective(x: np.ndarray) -> float:
        y = analytic.regressor(*motion(x), _gravity(params.g), backend="numpy")
        return float(np.log(np.linalg.cond(y.reshape(-1, 5))))

    def constraints(x: np.ndarray) -> np.ndarray:
        q, dq, ddq = motion(x)
        tau = analytic.torque(q, dq, ddq, params, backend="numpy")
        return np.concatenate(
            [
                (q_max - np.abs(q)).ravel(),
                (dq_max - np.abs(dq)).ravel(),
                (1 - np.abs(tau) / tau_lim).ravel(),
            ]
        )

    best: tuple[float, np.ndarray] | None = None
    scale = np.tile(np.arange(1, harmonics + 1), 4)
    for seed in seeds:
        rng = np.random.default_rng(seed)
        x0 = np.concatenate([rng.uniform(-0.5, 0.5, 2), rng.normal(0, 0.3, n - 2) / scale])
        res = optimize.minimize(
            objective,
            x0,
            method="SLSQP",
            constraints=[{"type": "ineq", "fun": constraints}],
            options={"maxiter": 300},
        )
        if constraints(res.x).min() >= 0 and (best is None or res.fun < best[0]):
            best = (float(res.fun), res.x)
    if best is None:
        raise PelicanError("no feasible excitation found; loosen the limits or add seeds")
    return _as_excitation(best[1], period, harmonics)


def _gravity(g: float) -> PelicanParams:
    """An arm with gravity ``g``: the regressor reads nothing else of its parameters."""
    return PelicanParams(g=float(g))


# --- the demonstration run -----------------------------------------------------------------------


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
        from ._io import output_path, write_bytes

        path = output_path(path, "identification record")
        arrays = {"t": self.t, "q": self.q, "tau": self.tau}
        if self.dq is not None:
            arrays["dq"] = self.dq
        buffer = io.BytesIO()
        np.savez(buffer, meta=np.array(json.dumps(self.meta)), **arrays)
        try:
            return write_bytes(path, buffer.getvalue(), "identification record")
        except OSError as exc:
            raise PelicanError(f"cannot write {str(path)!r}: {exc}") from exc

    def with_noise(self, sigma: Sequence[float], quantum: float, seed: int = 0) -> Record:
        """A copy as sensors would give it: ``τ`` plus Gaussian noise of standard deviation
        ``sigma`` (N m per joint, seeded by ``seed``), ``q`` rounded to multiples of
        ``quantum`` (rad; 0 keeps it exact)."""
        sig, quantum = _noise(sigma, quantum)
        rng = np.random.default_rng(_count("seed", seed, 0))
        q = quantum * np.round(self.q / quantum) if quantum > 0 else self.q.copy()
        tau = self.tau + rng.normal(0.0, 1.0, self.tau.shape) * sig
        meta = {**self.meta, "sigma": sig.tolist(), "quantum": quantum, "seed": seed}
        return Record(self.t.copy(), q, tau, None if self.dq is None else self.dq.copy(), meta)

    @classmethod
    def load_npz(cls, path: str | Path) -> Record:
        """Read ``t``, ``q``, ``tau`` (and ``dq``, ``meta`` if present) from an ``.npz`` file."""
        from ._io import read_npz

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
        return cls(arrays["t"], arrays["q"], arrays["tau"], arrays.get("dq"), meta)


def simulate_excitation(
    excitation: Excitation = EXCITATION,
    periods: int = 8,
    *,
    settle: int = 1,
    dt: float = 1e-3,
    sigma: Sequence[float] = (0.5, 0.05),
    quantum: float = 2 * math.pi / 2**14,
    seed: int = 0,
    params: PelicanParams = PELICAN,
    nominal: PelicanParams | None = None,
    kp: Sequence[float] = (400.0, 20.0),
    kv: Sequence[float] = (30.0, 1.0),
) -> Record:
    """Run the arm ``params`` along ``excitation`` and record it as a sensor would.

    Controller (continuous time): ``τ = τ_ff(t) + Kp q̃ + Kv q̃̇`` with the feed-forward
    ``τ_ff`` the inverse dynamics of the desired motion on the ``nominal`` arm (default: Table
    5.1 with both masses 10 % too large, a model before identification). The run starts on the
    desired motion; the first ``settle`` periods are dropped, ``periods`` whole periods kept.
    Recorded: ``q`` rounded to multiples of ``quantum`` (rad; default 2π/2¹⁴, a 4096-line
    encoder in quadrature) and the applied ``τ`` plus Gaussian noise of standard deviation
    ``sigma`` (N m, per joint), seeded by ``seed``; no velocity.
    """
    from . import sim
    from .control import FunctionController

    check_params(params)
    periods, settle = _count("periods", periods, 1), _count("settle", settle, 0)
    steps = excitation.period / dt
    if not (dt > 0 and abs(steps - round(steps)) < 1e-9 * steps):
        raise PelicanError(f"dt must divide the period {excitation.period} s, got {dt!r}")
    per = round(steps)
    _noise(sigma, quantum)  # checked before the run
    nominal = nominal or dataclasses.replace(PELICAN, m1=1.1 * PELICAN.m1, m2=1.1 * PELICAN.m2)
    t_final = (settle + periods) * excitation.period
    # The desired motion and its feed-forward at every RK4 stage (steps of dt/2), in one batch.
    stages = np.arange(2 * (settle + periods) * per + 1) * (dt / 2)
    qd, dqd, ddqd = excitation(stages)
    tau_ff = analytic.torque(qd, dqd, ddqd, nominal)
    kp_, kv_ = np.asarray(kp, float), np.asarray(kv, float)

    def law(t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        i = round(t / (dt / 2))
        return tau_ff[i] + kp_ * (qd[i] - q) + kv_ * (dqd[i] - dq)

    ctrl = FunctionController(law, "pd+feedforward")
    run = sim.simulate(ctrl, qd[0], dqd[0], t_final, dt=dt, params=params)
    keep = slice(settle * per, (settle + periods) * per)
    meta = {
        "params": params.as_dict(),
        "period": excitation.period,
        "controller": f"PD (kp {kp_.tolist()}, kv {kv_.tolist()}) + feed-forward of nominal",
        "nominal": nominal.as_dict(),
        "saturated": bool(run.saturation.bit),
    }
    clean = Record(
        np.array(run.t[keep]), np.array(run.q[keep]), np.array(run.tau[keep]), None, meta
    )
    return clean.with_noise(sigma, quantum, seed)


# --- estimation ----------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Identification:
    """An estimate of θ. ``standard_errors`` come from the residual (``covariance``);
    ``condition`` is the condition number of the stacked regressor (SI units)."""

    theta: np.ndarray
    standard_errors: np.ndarray
    covariance: np.ndarray
    condition: float
    residual_rms: np.ndarray
    rows: int
    form: str
    method: str
    consistency: Consistency

    @property
    def implied_l1(self) -> tuple[float, float]:
        """``(b/θ5, its standard error)`` (first-order propagation), m."""
        b, t5 = self.theta[1], self.theta[4]
        grad = np.array([0.0, 1 / t5, 0.0, 0.0, -b / t5**2])
        return float(b / t5), float(np.sqrt(grad @ self.covariance @ grad))

    def relative_error(self, reference: PelicanParams | Any) -> np.ndarray:
        """``|θ̂ - θ| / |θ|`` per component against an arm or a θ."""
        if isinstance(reference, PelicanParams):
            ref = analytic.base_parameters(reference)
        else:
            ref = _theta(reference)
        return np.abs(self.theta - ref) / np.abs(ref)

    def summary(self, reference: PelicanParams | None = None) -> str:
        """A plain-text table of the estimate (and of the error against ``reference``)."""
        ref = None if reference is None else analytic.base_parameters(reference)
        head = f"{'parameter':16s} {'estimate':>13s} {'std error':>10s}"
        head += "" if ref is None else f" {'true':>13s} {'rel. error':>10s}"
        lines = [f"base parameters, {self.form} form ({self.method}), {self.rows} rows", head]
        for j, (name, unit) in enumerate(zip(THETA_NAMES, THETA_UNITS)):
            row = f"{name:16s} {self.theta[j]:13.6e} {self.standard_errors[j]:10.2e}"
            if ref is not None:
                row += f" {ref[j]:13.6e} {abs(self.theta[j] - ref[j]) / abs(ref[j]):10.2e}"
            lines.append(f"{row}  {unit}")
        l1, l1_se = self.implied_l1
        rms = ", ".join(f"{r:.3g}" for r in self.residual_rms)
        lines += [
            f"condition number of the regressor: {self.condition:.4g}",
            f"residual RMS: {rms} ({'N m per joint' if self.form == 'direct' else 'J'})",
            f"implied l1 = b/θ5 = {l1:.6g} ± {l1_se:.2g} m",
            f"{self.consistency}",
        ]
        return "\n".join(lines)


def _uniform_times(t: Any) -> tuple[np.ndarray, float]:
    t = as_float_array("t", t)
    if t.ndim != 1:
        raise PelicanError(f"t must be a 1-D array of sample times (N,), got shape {t.shape}")
    if t.size < 2:
        raise PelicanError(f"t must hold at least 2 samples, got {t.size}")
    steps = np.diff(t)
    h = float(np.mean(steps))
    if not h > 0 or np.abs(steps - h).max() > 1e-6 * h:
        raise PelicanError(
            "t must be uniformly spaced and increasing (identification differentiates the "
            f"samples); its steps range from {steps.min():.6g} to {steps.max():.6g} s"
        )
    return t, h


def _samples(name: str, value: Any, n: int) -> np.ndarray:
    arr = as_float_array(name, value)
    if arr.shape != (n, 2):
        raise PelicanError(
            f"{name} must have shape (N, 2) = ({n}, 2), one row per sample time, got {arr.shape}"
        )
    return arr


def _fourier(x: np.ndarray, period: float, harmonics: int, order: int) -> list[np.ndarray]:
    """``x`` (S, 2) over one period, low-passed to ``harmonics``; derivatives 0..order."""
    n = len(x)
    spec = np.fft.rfft(x, axis=0)
    spec[harmonics + 1 :] = 0.0
    w = 2 * math.pi / period * np.arange(spec.shape[0])[:, None]
    return [np.fft.irfft(spec * (1j * w) ** k, n=n, axis=0) for k in range(order + 1)]


def _savgol(x: np.ndarray, h: float, half: int, order: int) -> list[np.ndarray]:
    """Local polynomial (degree 4) values and derivatives 0..order at the window centres."""
    offsets = np.arange(-half, half + 1, dtype=float)
    fit = np.linalg.pinv(np.vander(offsets, 5, increasing=True))  # coefficients of x^0..x^4
    windows = np.lib.stride_tricks.sliding_window_view(x, 2 * half + 1, axis=0)  # (n', 2, W)
    return [windows @ fit[k] * (math.factorial(k) / h**k) for k in range(order + 1)]


def identify(
    t: Any,
    q: Any,
    tau: Any,
    dq: Any = None,
    *,
    form: str = "direct",
    period: float | None = None,
    harmonics: int = 20,
    smoothing: float = 0.1,
    interval: float = 0.1,
    g: float = STANDARD_GRAVITY,
    max_condition: float = 1e4,
    l2: float | None = None,
) -> Identification:
    """Estimate θ from samples ``t`` (N,), ``q``, ``tau`` (N, 2) and optionally ``dq`` (N, 2).

    Args:
        form: ``"direct"`` (``τ = Y θ``) or ``"energy"`` (``Δφᵀ θ = ∫ q̇ᵀ τ dt``, no ``q̈``).
        period: s; the record then covers whole periods of a periodic motion (Fourier
            differentiation to ``harmonics`` multiples of ``1/period``). None: local
            polynomial differentiation over ``smoothing`` s.
        interval: s, the integration windows of the energy form.
        g: gravity, m/s² (the only number ``Y`` reads). ``l2``: passed to :func:`consistency`.
        max_condition: larger condition numbers raise (``math.inf`` to accept any).

    Raises:
        PelicanError: wrong shapes or lengths, NaN or inf, non-uniform or too few samples, a
            record that is not whole periods, an unknown form, or an ill-conditioned regressor
            (the data do not excite every parameter, e.g. a constant pose).
    """
    if form not in FORMS:
        raise PelicanError(f"form must be one of {FORMS}, got {form!r}")
    t, h = _uniform_times(t)
    n = t.size
    q, tau = _samples("q", q, n), _samples("tau", tau, n)
    dq = None if dq is None else _samples("dq", dq, n)
    source = q if dq is None else dq
    order = (1 if form == "energy" else 2) - (dq is not None)
    if period is not None:
        period = _positive("period", period)
        per = period / h
        if abs(per - round(per)) > 1e-6 * per or n % round(per) or n < round(per):
            raise PelicanError(
                f"with period = {period:g} s the record must hold whole periods of "
                f"{per:.6g} samples; it has {n} samples of {h:.6g} s"
            )
        per = round(per)
        harmonics = _count("harmonics", harmonics, 1)
        if 2 * harmonics + 1 > per:
            raise PelicanError(f"harmonics must be < {per // 2} for {per} samples per period")
        mean = lambda a: a.reshape(-1, per, 2).mean(axis=0)  # noqa: E731
        x = _fourier(mean(source), period, harmonics, order)
        qs = x[0] if dq is None else _fourier(mean(q), period, harmonics, 0)[0]
        taus = mean(tau)
        method = f"{n // per} periods averaged, Fourier to {harmonics} harmonics"
    else:
        half = max(3, round(_positive("smoothing", smoothing) / (2 * h)))
        if n < 2 * half + 11:
            raise PelicanError(
                f"too few samples: {n}; local differentiation over {2 * half + 1} samples "
                f"needs at least {2 * half + 11}"
            )
        x = _savgol(source, h, half, order)
        qs = x[0] if dq is None else _savgol(q, h, half, 0)[0]
        taus = tau[half : n - half]
        method = f"local quartic fits over {2 * half + 1} samples"
    rates = x[1:] if dq is None else x  # [q̇] or [q̇, q̈]
    arm = _gravity(g)
    if form == "direct":
        a = analytic.regressor(qs, rates[0], rates[1], arm, backend="numpy")
        y, groups = taus, True
    else:
        a, y = _energy_rows(qs, rates[0], taus, h, interval, arm, periodic=period is not None)
        groups = False
    return _solve(a, y, groups, form, method, max_condition, l2)


def _energy_rows(q, dq, tau, h, interval, arm, periodic):
    """Rows ``φ(end) - φ(start)`` and ``∫ q̇ᵀ τ dt`` (Simpson) over windows of ``interval``."""
    m = 2 * max(1, round(_positive("interval", interval) / (2 * h)))  # even: Simpson
    if periodic:  # the averaged period wraps around: append its first samples
        q, dq, tau = (np.concatenate([v, v[:m]]) for v in (q, dq, tau))
    count = (len(q) - 1) // m
    if count < 10:
        raise PelicanError(
            f"too few samples for the energy form: {count} windows of {m} samples; it needs "
            "at least 10 (a longer record or a shorter interval)"
        )
    phi = analytic.energy_regressor(q, dq, arm, backend="numpy")
    power = np.einsum("ij,ij->i", dq, tau)
    weights = np.ones(m + 1)
    weights[1:-1:2], weights[2:-1:2] = 4.0, 2.0
    starts = np.arange(count) * m
    work = np.stack([power[s : s + m + 1] @ weights for s in starts]) * (h / 3)
    return phi[starts + m] - phi[starts], work


def _solve(a, y, groups, form, method, max_condition, l2) -> Identification:
    rows = a.reshape(-1, 5)
    rhs = np.asarray(y).reshape(-1)
    if len(rhs) < 10:
        raise PelicanError(f"too few samples: {len(rhs)} equations for 5 parameters; need >= 10")
    sv = np.linalg.svd(rows, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    if not cond <= max_condition:
        _, _, vt = np.linalg.svd(rows, full_matrices=False)
        weak = ", ".join(f"{v:+.2f} {nm}" for v, nm in zip(vt[-1], THETA_NAMES) if abs(v) > 0.05)
        raise PelicanError(
            f"the data do not excite every base parameter: the regressor's condition number is "
            f"{cond:.3g} > max_condition = {max_condition:g}; the least excited direction of θ is "
            f"{weak}. Record a richer motion (e.g. identification.EXCITATION; a constant pose "
            "excites only the gravity terms), or pass max_condition=math.inf to accept it"
        )
    theta = np.linalg.lstsq(rows, rhs, rcond=None)[0]
    res = (rhs - rows @ theta).reshape(np.shape(y))
    dof = len(rhs) - 5
    if groups:  # weight each joint by the inverse of its residual RMS
        rms = np.sqrt((res**2).sum(axis=0) / (dof / 2))
        if (rms > 0).all():
            w = np.broadcast_to(1 / rms, np.shape(y)).reshape(-1)
            theta = np.linalg.lstsq(rows * w[:, None], rhs * w, rcond=None)[0]
            res = (rhs - rows @ theta).reshape(np.shape(y))
        else:
            w = np.ones_like(rhs)
        rms = np.sqrt((res**2).sum(axis=0) / (dof / 2))
    else:
        w = np.ones_like(rhs)
        rms = np.array([math.sqrt(float(res @ res) / dof)])
    weighted = rows * w[:, None]
    s2 = float(((res.reshape(-1) * w) ** 2).sum()) / dof
    if cond < 1e12:
        cov = s2 * np.linalg.inv(weighted.T @ weighted)
    else:  # accepted with max_condition = inf: some direction of θ is not determined at all
        cov = np.full((5, 5), math.inf)
    return Identification(
        theta=theta,
        standard_errors=np.sqrt(np.diag(cov)),
        covariance=cov,
        condition=cond,
        residual_rms=np.atleast_1d(rms),
        rows=len(rhs),
        form=form,
        method=method,
        consistency=consistency(theta, l2),
    )


# --- the command -------------------------------------------------------------------------------


def command(
    path: str | Path,
    *,
    excite: bool = False,
    periods: int = 8,
    sigma: Sequence[float] = (0.5, 0.05),
    quantum: float = 2 * math.pi / 2**14,
    seed: int = 0,
    form: str = "direct",
    period: float | str | None = "auto",
    harmonics: int = 20,
    smoothing: float = 0.1,
    use_dq: bool = False,
) -> str:
    """``pelican-pin identify RUN.npz``: what to print.

    With ``excite``, first simulate :data:`EXCITATION` (:func:`simulate_excitation`) and write
    the record to ``path``. ``period``: seconds, ``"auto"`` (the record's own period, from its
    ``meta``, if it has one, else local differentiation) or ``"none"``/None (local). The arm in the record's ``meta`` (``params``), if
    any, is the reference of the error column.
    """
    lines = []
    if excite:
        from ._io import output_path

        output_path(path, "identification record")  # before the simulation, not after
        rec = simulate_excitation(periods=periods, sigma=sigma, quantum=quantum, seed=seed)
        lines.append(
            f"simulated {periods} periods of the excitation ({EXCITATION.period:g} s, condition "
            f"number {EXCITATION.condition():.3g}): torque noise sigma = {list(rec.meta['sigma'])} "
            f"N m, q quantised to {quantum:.3g} rad; wrote {rec.save_npz(path)}"
        )
    else:
        rec = Record.load_npz(path)
    if rec.q.ndim != 2:
        raise PelicanError(
            f"{path} holds a batch of runs (q has shape {rec.q.shape}); identify takes one run"
        )
    if isinstance(period, str):
        word = period.strip().lower()
        if word == "auto":
            period = rec.meta.get("period")
        elif word == "none":
            period = None
        else:
            try:
                period = float(word)
            except ValueError:
                raise PelicanError(
                    f"period must be a number of seconds, 'auto' or 'none', got {period!r}"
                ) from None
    reference = PelicanParams(**rec.meta["params"]) if "params" in rec.meta else None
    g = reference.g if reference is not None else STANDARD_GRAVITY
    if use_dq and rec.dq is None:
        raise PelicanError(f"{path} has no dq array (use it without --use-dq)")
    est = identify(
        rec.t,
        rec.q,
        rec.tau,
        rec.dq if use_dq else None,
        form=form,
        period=None if period is None else float(period),
        harmonics=harmonics,
        smoothing=smoothing,
        g=g,
    )
    lines.append(est.summary(reference))
    return "\n".join(lines)
