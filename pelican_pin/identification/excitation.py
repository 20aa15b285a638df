"""Excitation trajectories: finite Fourier series that make the regressor well conditioned.

:data:`EXCITATION`, a five-harmonic series of period 4 s, was designed by
:func:`design_excitation` with its defaults: the coefficients minimise the condition number of
``Y`` stacked over a period, within ``|q| <= 2.6`` rad, ``|q̇| <= 0.8 · 2π`` rad/s and 80 % of
the 150/15 N m torque limits. It is fixed here: the optimiser's local optimum depends on the
scipy and BLAS versions, so a new run gives a nearby design, not these digits.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from .. import analytic
from .._validate import as_float_array, count, params_or_book, positive_time
from ..errors import PelicanError
from ..params import STANDARD_GRAVITY, PelicanParams
from ..trajectory import Motion
from .theta import as_gravity, gravity_arm

__all__ = ["EXCITATION", "Excitation", "ExcitationPeaks", "design_excitation"]


class ExcitationPeaks(NamedTuple):
    """Largest ``|q|`` (rad), ``|q̇|`` (rad/s) and ``|τ|`` (N m) per joint, each of shape (2,)."""

    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray


Amplitudes = tuple[tuple[float, ...], tuple[float, ...]]

#: The fewest samples per period whose stacked ``Y`` (two rows each) has the five rows that a
#: condition number of its five columns needs (with fewer, the SVD drops a singular value).
MIN_SAMPLES = 3

#: The most samples per period :meth:`Excitation.samples`, :meth:`~Excitation.condition`,
#: :meth:`~Excitation.peaks` and :func:`design_excitation` take: a period's motion, torques
#: and regressor hold about 72 + 32 L bytes a sample for L harmonics (measured: 232 for the
#: five of :data:`EXCITATION`), so 1e7 samples need about 2.3 GB and some 10 s; more is a
#: typo, refused before any work (10**10 asked numpy for 75 GB at once).
MAX_SAMPLES = 10_000_000


@dataclass(frozen=True)
class Excitation:
    """A finite Fourier series ``q(t) = offset + Σ_l [cos_l cos(l ω t) + sin_l sin(l ω t)]``,
    ``ω = 2π/period``, ``l = 1..L``; ``cos``/``sin`` are ``(2, L)`` amplitudes in rad.

    Calling it, ``exc(t)``, gives the :class:`~pelican_pin.trajectory.Motion` ``(q, q̇, q̈)``,
    each of shape ``t.shape + (2,)``, so it serves as the desired motion of a controller of
    :mod:`pelican_pin.control`.
    """

    period: float
    offset: tuple[float, float]
    cos: Amplitudes
    sin: Amplitudes

    def __post_init__(self) -> None:
        positive_time("period", self.period)
        shapes = [np.shape(as_float_array(n, getattr(self, n))) for n in ("cos", "sin")]
        offset = np.shape(as_float_array("offset", self.offset))
        if offset != (2,) or shapes[0] != shapes[1] or len(shapes[0]) != 2 or shapes[0][0] != 2:
            raise PelicanError(
                f"Excitation needs an offset of 2 angles and cos, sin amplitudes of one shape "
                f"(2, L); got offset {offset}, cos {shapes[0]}, sin {shapes[1]}"
            )

    def __call__(self, t: Any) -> Motion:
        t = as_float_array("t", t)
        w = 2 * math.pi / self.period * np.arange(1, len(self.cos[0]) + 1)
        phase = t[..., None] * w
        c, s = np.cos(phase), np.sin(phase)
        A, B = np.asarray(self.cos), np.asarray(self.sin)
        q = np.asarray(self.offset) + c @ A.T + s @ B.T
        dq = (s * -w) @ A.T + (c * w) @ B.T
        ddq = (c * -(w * w)) @ A.T + (s * -(w * w)) @ B.T
        return Motion(q, dq, ddq)

    def samples(self, *, per_period: int = 200) -> np.ndarray:
        """``per_period`` (an integer from 1 to :data:`MAX_SAMPLES`) uniform sample times over
        one period, s."""
        per_period = count("per_period", per_period, 1, MAX_SAMPLES)
        return np.arange(per_period) * (self.period / per_period)

    def condition(self, *, per_period: int = 200, g: float = STANDARD_GRAVITY) -> float:
        """Condition number of ``Y`` stacked over one period of the motion (SI units), at
        ``per_period`` samples (>= 3: two rows each, five columns; at most
        :data:`MAX_SAMPLES`); ``g`` > 0, m/s²."""
        per_period = count("per_period", per_period, MIN_SAMPLES, MAX_SAMPLES)
        arm = gravity_arm(as_gravity(g))
        q, dq, ddq = self(self.samples(per_period=per_period))
        y = analytic.regressor(q, dq, ddq, params=arm, backend="numpy")
        return float(np.linalg.cond(y.reshape(-1, 5)))

    def peaks(
        self, *, params: PelicanParams | None = None, per_period: int = 2000
    ) -> ExcitationPeaks:
        """Largest ``|q|``, ``|q̇|``, ``|τ|`` per joint over a period (inverse dynamics of
        ``params``, None: Table 5.1) at ``per_period`` samples (1 to :data:`MAX_SAMPLES`)."""
        arm = params_or_book(params)
        q, dq, ddq = self(self.samples(per_period=per_period))  # checks 1 <= per_period <= max
        tau = analytic.torque(q, dq, ddq, params=arm, backend="numpy")
        return ExcitationPeaks(*(np.abs(v).max(axis=0) for v in (q, dq, tau)))


#: How far past a limit a design may end and still count as feasible (rad, rad/s, or a
#: fraction of the torque limit): SLSQP ends on an active limit to rounding, by a few ulps
#: either side, and which side changed with the BLAS's threads (so did the seeds kept).
FEASIBLE_TOL = 1e-9


def _as_excitation(x: np.ndarray, period: float, harmonics: int) -> Excitation:
    c = x[2 : 2 + 2 * harmonics].reshape(2, harmonics)
    s = x[2 + 2 * harmonics :].reshape(2, harmonics)
    return Excitation(
        period,
        (float(x[0]), float(x[1])),
        (tuple(c[0].tolist()), tuple(c[1].tolist())),
        (tuple(s[0].tolist()), tuple(s[1].tolist())),
    )


def _canonical(x: np.ndarray) -> np.ndarray:
    """``x`` or ``-x``, the one whose shoulder offset is <= 0 (as :data:`EXCITATION`'s).

    ``q(t)`` and ``-q(t)`` are one excitation mirrored: τ is odd in ``(q, q̇, q̈)`` (``cos q2``
    is even; ``sin q1``, ``sin(q1 + q2)`` and the Coriolis terms odd), so ``Y`` changes sign
    and its condition number and every limit stay. SLSQP ends on either image as its path
    follows the BLAS's rounding (two CPUs ended the default design on the two images)."""
    return -x if x[0] > 0 else x


#: The shipped excitation: a design of :func:`design_excitation` with its defaults (the best
#: of its six seeds, seed 3), rounded to 1e-6 rad and fixed. Re-run with scipy 1.17.1, the
#: design ends at a nearby optimum (coefficients within 0.06 rad, condition number 1.108
#: against this one's 1.1075): SLSQP's path depends on the scipy and BLAS versions and the
#: CPU (on one, seed 4 ends best, on a mirrored and time-shifted copy of it, with the same
#: offsets and amplitudes within 0.016 rad and condition number: see :func:`_canonical`).
#: Condition number of ``Y`` about 1.1; peaks about 2.5 / 1.8 rad, 3.4 / 2.9 rad/s,
#: 15 / 0.63 N m (shoulder / elbow) for Table 5.1.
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


def _limit(name: str, value: Any, unit: str) -> float | np.ndarray:
    """A limit of :func:`design_excitation`: a finite number > 0, or a pair of them (one per
    joint, as a float64 array of shape (2,)); else a :class:`PelicanError`."""
    try:
        arr: np.ndarray | None = as_float_array(name, value)
    except PelicanError:  # not numbers, NaN or inf
        arr = None
    if arr is not None and arr.shape in ((), (2,)) and (arr > 0).all():
        return float(arr) if arr.ndim == 0 else arr
    got = f"shape {arr.shape}" if arr is not None and arr.size > 10 else repr(value)
    raise PelicanError(
        f"{name} must be a finite number > 0 ({unit}) or a pair of them (joint 1, joint 2), "
        f"got {got}"
    )


def _seeds(seeds: Any) -> list[int]:
    """The random starts of :func:`design_excitation`: a non-empty sequence of integers >= 0."""
    if isinstance(seeds, np.ndarray) and seeds.ndim == 1:
        seeds = seeds.tolist()
    if isinstance(seeds, (str, bytes)) or not isinstance(seeds, Sequence) or not len(seeds):
        raise PelicanError(
            "seeds must be a non-empty sequence of integers >= 0 (the random starts, e.g. "
            f"range(6)), got {seeds!r}"
        )
    return [count(f"seeds[{i}]", seed, 0) for i, seed in enumerate(seeds)]


def design_excitation(
    *,
    period: float = 4.0,
    harmonics: int = 5,
    params: PelicanParams | None = None,
    q_max: float | Sequence[float] = 2.6,
    dq_max: float | Sequence[float] = 0.8 * 2 * math.pi,
    tau_max: float | Sequence[float] = (120.0, 12.0),
    seeds: Sequence[int] = range(6),
    per_period: int = 200,
) -> Excitation:
    """Minimise ``log cond(Y)`` over the Fourier coefficients (SLSQP, scipy), from random
    starts ``seeds`` (a non-empty sequence of integers >= 0), subject to ``|q| <= q_max``,
    ``|q̇| <= dq_max``, ``|τ| <= tau_max`` (inverse dynamics of ``params``, an arm with
    g > 0; None: Table 5.1) at ``per_period`` samples (3 to :data:`MAX_SAMPLES`); the best
    feasible result, or its mirror image ``-q(t)`` (the same condition and peaks), whichever
    has the shoulder's offset <= 0.

    Each limit is a finite number > 0 (rad, rad/s, N m) or a pair of them (joint 1, joint 2).
    Every argument is checked before the optimisation starts (else a :class:`PelicanError`).
    It takes a while: about 2 s a seed on 2 cores (13 s with the default six).
    """
    from .._extras import require

    arm = params_or_book(params)
    if not arm.g > 0:
        raise PelicanError(
            f"design_excitation needs an arm with gravity (g > 0), got g = {arm.g:g} m/s²: "
            "without it θ4 and θ5 do not act on τ, and no motion makes the regressor "
            "well conditioned"
        )
    period, harmonics = positive_time("period", period), count("harmonics", harmonics, 1)
    per_period = count("per_period", per_period, MIN_SAMPLES, MAX_SAMPLES)
    q_lim = _limit("q_max", q_max, "rad")
    dq_lim = _limit("dq_max", dq_max, "rad/s")
    tau_lim = _limit("tau_max", tau_max, "N m")
    starts = _seeds(seeds)
    optimize = require("scipy.optimize", "design_excitation")
    n = 2 + 4 * harmonics
    t = np.arange(per_period) * (period / per_period)
    regressor_arm = gravity_arm(arm.g)

    def motion(x: np.ndarray) -> Motion:
        return _as_excitation(x, period, harmonics)(t)

    def objective(x: np.ndarray) -> float:
        q, dq, ddq = motion(x)
        y = analytic.regressor(q, dq, ddq, params=regressor_arm, backend="numpy")
        return float(np.log(np.linalg.cond(y.reshape(-1, 5))))

    def constraints(x: np.ndarray) -> np.ndarray:
        q, dq, ddq = motion(x)
        tau = analytic.torque(q, dq, ddq, params=arm, backend="numpy")
        return np.concatenate(
            [
                (q_lim - np.abs(q)).ravel(),
                (dq_lim - np.abs(dq)).ravel(),
                (1 - np.abs(tau) / tau_lim).ravel(),
            ]
        )

    best: tuple[float, np.ndarray] | None = None
    scale = np.tile(np.arange(1, harmonics + 1), 4)
    for seed in starts:
        rng = np.random.default_rng(seed)
        x0 = np.concatenate([rng.uniform(-0.5, 0.5, 2), rng.normal(0, 0.3, n - 2) / scale])
        res = optimize.minimize(
            objective,
            x0,
            method="SLSQP",
            constraints=[{"type": "ineq", "fun": constraints}],
            options={"maxiter": 300},
        )
        if constraints(res.x).min() >= -FEASIBLE_TOL and (best is None or res.fun < best[0]):
            best = (float(res.fun), res.x)
    if best is None:
        raise PelicanError("no feasible excitation found; loosen the limits or add seeds")
    return _as_excitation(_canonical(best[1]), period, harmonics)
