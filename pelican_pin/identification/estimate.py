"""Least-squares estimation of θ from uniformly sampled ``t``, ``q``, ``τ`` (and optionally ``q̇``).

- ``period`` given (a periodic excitation, whole periods recorded, ``q`` repeating with that
  period within :data:`PERIODIC_TOL`): the periods are averaged, ``q`` is low-passed to
  ``harmonics`` multiples of ``1/period`` and differentiated exactly in the Fourier domain
  (noise-free periodic data then give θ to rounding in the direct form; the energy form adds
  the error of Simpson's rule over its windows, O(h⁴) in the step h: on the noise-free
  excitation, θ 3e-3 off at 100 samples a period, 1e-5 at 400, 1e-9 at 4000, the simulated
  experiment's);
- otherwise: local polynomial (Savitzky-Golay) smoothing and differentiation over
  ``smoothing`` seconds; the edges are dropped.

``form="direct"`` regresses ``τ = Y θ`` (needs ``q̈``); ``form="energy"`` regresses
``φ(t₂) - φ(t₁) = ∫ q̇ᵀ τ dt`` over consecutive ``interval``-second windows (the energy
theorem ``dE/dt = q̇ᵀ τ`` with ``E = φᵀ θ``, no ``q̈``). The direct form weights each joint's
rows by the inverse of its residual RMS (two steps); the energy form is unweighted.

Standard errors assume white torque errors (independent between samples, one variance per
joint, estimated from the residual) and exact ``q``: see :class:`Identification`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import analytic
from .._validate import as_float_array, positive_time
from ..errors import PelicanError
from ..params import STANDARD_GRAVITY, PelicanParams
from .options import FORMS, check_length, check_options, half_window, window_count, window_steps
from .records import Record
from .theta import (
    THETA_NAMES,
    THETA_UNITS,
    Consistency,
    as_gravity,
    as_theta,
    consistency,
    gravity_arm,
)

__all__ = ["FORMS", "Identification", "identify"]

#: How far ``q`` may be from repeating with the given ``period``: the RMS of
#: ``q(t + period) - q(t)`` (one period: of its jump at the seam, :func:`_seam_gap`),
#: relative to the RMS of ``q`` about its mean. Reason: θ comes out biased by about as much,
#: relatively, as this mismatch (measured on the simulated excitation: a period 0.25 % too
#: long gives a 1.9 % mismatch and θ 1.5-1.9 % off; 1 % too long, 7.5 % and 13-26 %), so 1 %
#: holds the bias near the 1 % accuracy stated for 16 noisy periods. Sensor noise alone stays
#: far below: the simulated records give at most 3e-5 (one period; whole periods repeat
#: exactly), q noise of σ rad about 1.4 σ / 0.97 rad (0.7 % at σ = 5e-3; one period of S
#: samples, σ π √(2 harmonics / S) / 0.97 rad).
PERIODIC_TOL = 0.01


@dataclass(frozen=True, eq=False)
class Identification:
    """An estimate of θ; ``condition`` is the condition number of the stacked regressor (SI).

    ``standard_errors`` are the square roots of the diagonal of ``covariance``, which assumes
    the torque errors white (independent between samples, one variance ``σj²`` per joint,
    estimated from the residual; with ``period``, that of the averaged period) and ``q``, ``q̇``
    (and ``q̈``) exact. Direct form: the joint-weighted least-squares covariance. Energy form:
    the sandwich ``(AᵀA)⁻¹ AᵀΩA (AᵀA)⁻¹`` of the unweighted fit, ``Ω`` the covariance of the
    windows' work errors ``∫ q̇ᵀ ε dt`` (window ``k``: ``Σj σj² Σi wki² q̇ij²`` for Simpson
    weights ``wki``, and windows that share samples correlate), ``σj²`` fitted to the squared
    residuals. Neither covers bias: model error, a wrong period, a smoothing window too long.
    """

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
            ref = analytic.base_parameters(params=reference)
        else:
            ref = as_theta(reference)
        return np.abs(self.theta - ref) / np.abs(ref)

    def summary(self, reference: PelicanParams | None = None) -> str:
        """A plain-text table of the estimate (and of the error against ``reference``)."""
        ref = None if reference is None else analytic.base_parameters(params=reference)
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
            self.consistency.verdict(),  # (its implied l1 is the line above, with its error)
        ]
        return "\n".join(lines)


def _uniform_times(t: Any) -> tuple[np.ndarray, float]:
    """``t`` as float64 and the grid's step ``(t[-1] - t[0]) / (N - 1)``; uniform means every
    step within ``1e-6`` of it plus 4 units in the last place of ``max |t|`` in the input's
    float type (float32 stamps of 8 s carry steps off by up to 5e-7 s; float64, 2e-15)."""
    kind = getattr(t, "dtype", None)
    t = as_float_array("t", t)
    if t.ndim != 1:
        raise PelicanError(f"t must be a 1-D array of sample times (N,), got shape {t.shape}")
    if t.size < 2:
        raise PelicanError(f"t must hold at least 2 samples, got {t.size}")
    kind = kind if isinstance(kind, np.dtype) and kind.kind == "f" else np.dtype(float)
    ulp = 4 * float(np.spacing(np.abs(t).max().astype(kind)))  # a step is off by <= 1 ulp
    steps = np.diff(t)
    h = float((t[-1] - t[0]) / (t.size - 1))
    if not (h > 0 and steps.min() > 0 and np.abs(steps - h).max() <= 1e-6 * h + ulp):
        first = float(steps[0])
        tol = 1e-6 * first + ulp
        if t.size > 2 and np.abs(steps[:-1] - first).max() <= tol and first > 0:
            hint = (
                f": all but the last are {first:.6g} s, the last {float(steps[-1]):.6g} s, as in "
                "a run recorded every n steps, which keeps its final state; drop that sample "
                "(t[:-1], q[:-1], tau[:-1])"
            )
        else:
            hint = f"; its steps range from {steps.min():.6g} to {steps.max():.6g} s"
        raise PelicanError(
            "t must be uniformly spaced and increasing (identification differentiates the "
            f"samples){hint}"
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
    q: Any = None,
    tau: Any = None,
    dq: Any = None,
    *,
    form: str = "direct",
    period: float | None = None,
    harmonics: int = 20,
    smoothing: float = 0.1,
    interval: float = 0.1,
    g: float | None = None,
    max_condition: float = 1e4,
    l2: float | None = None,
) -> Identification:
    """Estimate θ from samples ``t`` (N,), ``q``, ``tau`` (N, 2) and optionally ``dq`` (N, 2),
    or from a :class:`~pelican_pin.identification.Record` given in place of ``t``.

    Args:
        t: the sample times, or a record: its ``t``, ``q`` and ``tau`` (not its ``dq``
            unless given as ``dq=record.dq``), and its arm's gravity for ``g`` None.
        g: gravity, m/s² > 0 (the only number ``Y`` reads). None: a record's arm's (its
            ``meta["params"]``, as ``pelican-pin identify`` reads it), else 9.81. An estimate
            at the wrong ``g`` scales θ4 and θ5 and stays consistent: give the record's.
        form: ``"direct"`` (``τ = Y θ``) or ``"energy"`` (``Δφᵀ θ = ∫ q̇ᵀ τ dt``, no ``q̈``).
        period: s; the record then covers whole periods of a periodic motion (Fourier
            differentiation to ``harmonics`` multiples of ``1/period``, an integer >= 1).
            None: local polynomial differentiation over ``smoothing`` s (> 0).
        interval: s (> 0), the integration windows of the energy form. ``harmonics``,
            ``smoothing`` and ``interval`` are checked whether the chosen path uses them or not.
        l2: passed to :func:`~pelican_pin.identification.consistency`.
        max_condition: larger condition numbers raise (a number >= 1, ``math.inf`` to accept
            any).

    The result reports the regressor's condition number, the estimate, its standard errors from
    the residual (:class:`Identification` says what they assume) and its physical consistency.

    Raises:
        PelicanError: wrong shapes or lengths, NaN or inf, a ``tau`` zero throughout (a
            motion without torques fixes θ only up to a factor), non-uniform or too few samples, a
            record that is not whole periods or does not repeat with ``period``
            (:data:`PERIODIC_TOL`), an unknown form, a ``harmonics``, ``smoothing`` or
            ``interval`` not as above (used or not), a ``g`` that is not > 0, a
            ``max_condition`` that is not a number >= 1, or an ill-conditioned regressor (the
            data do not excite every parameter, e.g. a constant pose).
    """
    if isinstance(t, Record):
        if q is not None or tau is not None:
            raise PelicanError("identify takes a Record, or t, q and tau: not both")
        record, (t, q, tau) = t, (t.t, t.q, t.tau)
        if g is None:
            arm = record.meta.get("params")
            g = PelicanParams.from_mapping(arm).g if arm is not None else STANDARD_GRAVITY
            if g <= 0.0:
                raise PelicanError(
                    f"the record's arm has g = {g:g} m/s^2 (its meta params): without gravity "
                    "θ4 and θ5 do not act and cannot be identified; give the g to assume (g=)"
                )
    elif q is None or tau is None:
        raise PelicanError("identify needs t, q and tau (the samples), or a Record as t")
    g = STANDARD_GRAVITY if g is None else g
    # every option, used by the chosen path or not, is checked before the samples
    harmonics, smoothing, interval, max_condition, l2 = check_options(
        form, harmonics, smoothing, interval=interval, max_condition=max_condition, l2=l2
    )
    arm = gravity_arm(as_gravity(g))
    if period is not None:
        period = positive_time("period", period)
    t, h = _uniform_times(t)
    n = t.size
    q, tau = _samples("q", q, n), _samples("tau", tau, n)
    dq = None if dq is None else _samples("dq", dq, n)
    if not tau.any():
        raise PelicanError(
            "tau is zero throughout: τ = Y θ then holds for θ = 0, and a motion without "
            "torques determines θ only up to a factor; record a driven motion (e.g. "
            "identification.EXCITATION)"
        )
    source = q if dq is None else dq
    order = (1 if form == "energy" else 2) - (dq is not None)
    per = check_length(n, h, form=form, period=period, harmonics=harmonics,
                       smoothing=smoothing, interval=interval)  # fmt: skip
    if per is not None:
        assert period is not None
        _check_repeats(q, per, period, h, harmonics)

        def mean(a: np.ndarray) -> np.ndarray:
            return a.reshape(-1, per, 2).mean(axis=0)

        x = _fourier(mean(source), period, harmonics, order)
        qs = x[0] if dq is None else _fourier(mean(q), period, harmonics, 0)[0]
        taus = mean(tau)
        averaged = f"{n // per} period{'' if n // per == 1 else 's'} averaged"
        method = f"{averaged}, Fourier to {harmonics} harmonics"
    else:
        half = half_window(smoothing, h)
        x = _savgol(source, h, half, order)
        qs = x[0] if dq is None else _savgol(q, h, half, 0)[0]
        taus = tau[half : n - half]
        method = f"local quartic fits over {2 * half + 1} samples"
    rates = x[1:] if dq is None else x  # [q̇] or [q̇, q̈]
    if form == "direct":
        a = analytic.regressor(qs, rates[0], rates[1], params=arm, backend="numpy")
        y, windows = taus, None
    else:
        a, y, windows = _energy_rows(qs, rates[0], taus, h, interval, arm, period is not None)
    return _solve(a, y, windows, form, method, max_condition, l2)


def _check_repeats(q: np.ndarray, per: int, period: float, h: float, harmonics: int) -> None:
    """Raise unless ``q`` repeats after ``per`` samples within :data:`PERIODIC_TOL`."""
    if len(q) > per:
        gap, what = q[per:] - q[:-per], "q(t + period) - q(t)"
    else:  # one period: its end must run on into its start
        gap, what = _seam_gap(q, harmonics)[None], "the gap from its end to its start"
    mismatch = float(np.sqrt(np.mean(gap**2)))
    motion = float(np.sqrt(np.mean((q - q.mean(axis=0)) ** 2)))
    if mismatch <= PERIODIC_TOL * motion:
        return
    lag = _repeats_after(q, motion)
    hint = "" if lag is None else f"; it repeats after about {lag * h:.6g} s"
    raise PelicanError(
        f"the record does not repeat with period = {period:g} s: {what} is {mismatch:.3g} rad "
        f"RMS, {100 * mismatch / motion:.3g} % of the motion's RMS {motion:.3g} rad (accepted: "
        f"up to {100 * PERIODIC_TOL:g} %){hint}. Pass the period of the motion, with the "
        "record cut to whole periods of it, or period=None (local differentiation)"
    )


def _seam_gap(q: np.ndarray, harmonics: int) -> np.ndarray:
    """The jump ``G = q(t[0] + period) - q(t[0])`` (2,) of one period ``q`` (S, 2): ``G`` of the
    least-squares fit ``q ≈ (Fourier series to harmonics) + G (t - t[0]) / period`` (a record
    that does not repeat is a periodic part, which jumps at the seam, plus such a drift).
    Zero to rounding for a periodic record of at most ``harmonics`` harmonics, however coarse
    its sampling (extrapolating the end linearly missed by 7 % at 10 samples a second); q
    noise σ gives about ``σ π √(2 harmonics / S)`` (up to ``2 σ √S`` as harmonics nears S/2)."""
    n = len(q)
    keep = min(harmonics, (n - 2) // 2) + 1  # Fourier bins fitted (the drift takes a sample)
    spec = np.fft.rfft(np.arange(n) / n)
    spec[:keep] = 0.0
    ramp = np.fft.irfft(spec, n=n)  # the drift's part outside the Fourier series
    return np.asarray(ramp @ q / (ramp @ ramp))


def _repeats_after(q: np.ndarray, motion: float) -> int | None:
    """The lag (samples) after which ``q`` best repeats within :data:`PERIODIC_TOL`, compared
    over at least a quarter of the record, or None: the first such lag once ``q`` differs."""
    n = len(q)
    x = q - q.mean(axis=0)
    size = 1 << (2 * n).bit_length()  # zero padding: the correlation does not wrap around
    spec = np.fft.rfft(x, size, axis=0)
    corr = np.fft.irfft(spec * spec.conj(), size, axis=0)[:n].sum(axis=1)  # Σ x[k+L]·x[k]
    energy = np.concatenate([[0.0], np.cumsum((x**2).sum(axis=1))])  # Σ_{k<i} |x[k]|²
    lags = np.arange(1, n - (n + 3) // 4 + 1)
    sq = energy[n] - energy[lags] + energy[n - lags] - 2 * corr[lags]
    ratio = np.sqrt(np.maximum(sq, 0.0) / (2 * (n - lags))) / motion
    apart = np.flatnonzero(ratio > 10 * PERIODIC_TOL)
    if not apart.size:
        return None
    close = np.flatnonzero(ratio[apart[0] :] <= PERIODIC_TOL)
    if not close.size:
        return None
    start = apart[0] + close[0]
    stop = start + np.argmax(np.r_[ratio[start:] > PERIODIC_TOL, True])  # the run's end
    return int(lags[start + np.argmin(ratio[start:stop])])


def _energy_rows(
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    h: float,
    interval: float,
    arm: PelicanParams,
    periodic: bool,
) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Rows ``φ(end) - φ(start)`` and ``∫ q̇ᵀ τ dt`` (Simpson) over windows of ``interval``
    (s, checked > 0), and how each window's work error is made of the samples' torque errors:
    the samples (windows, m + 1) it weights, the weights (m + 1,) and ``q̇²`` (samples, 2)."""
    m = window_steps(interval, h)
    n = len(q)
    windows = window_count(n, m, periodic)  # (at least 10: check_length)
    if periodic:  # the averaged period wraps around: append its first samples
        q, dq, tau = (np.concatenate([v, v[:m]]) for v in (q, dq, tau))
    phi = analytic.energy_regressor(q, dq, params=arm, backend="numpy")
    power = np.einsum("ij,ij->i", dq, tau)
    weights = np.ones(m + 1)
    weights[1:-1:2], weights[2:-1:2] = 4.0, 2.0
    starts = np.arange(windows) * m
    work = np.stack([power[s : s + m + 1] @ weights for s in starts]) * (h / 3)
    # the samples each window integrates: wrapped ones are the period's first (the same
    # errors), and the last window overlaps the first when m does not divide the period
    samples = (starts[:, None] + np.arange(m + 1)) % n
    return phi[starts + m] - phi[starts], work, (samples, weights * (h / 3), dq[:n] ** 2)


def _solve(
    a: np.ndarray,
    y: np.ndarray,
    windows: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
    form: str,
    method: str,
    max_condition: float,
    l2: float | None,
) -> Identification:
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
            "excites only the gravity terms), or pass max_condition=math.inf (on the command "
            "line, --max-condition inf) to accept it"
        )
    theta = np.linalg.lstsq(rows, rhs, rcond=None)[0]
    res = (rhs - rows @ theta).reshape(np.shape(y))
    dof = len(rhs) - 5
    if windows is None:  # the direct form: weight each joint by the inverse of its residual RMS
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
    if cond < 1e12 and windows is not None:
        cov = _window_covariance(rows, res, *windows)
    elif cond < 1e12:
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
        consistency=consistency(theta, l2=l2),
    )


def _window_covariance(
    a: np.ndarray, res: np.ndarray, samples: np.ndarray, weights: np.ndarray, speed2: np.ndarray
) -> np.ndarray:
    """The energy form's covariance of θ (see :class:`Identification`): the sandwich
    ``G AᵀΩA G``, ``G = (AᵀA)⁻¹``, with ``Ω = W diag(q̇² σ²) Wᵀ`` for the windows' Simpson
    weights ``W`` (a window's error is ``Σi Wki q̇iᵀ εi``). The ``σj²`` fit ``res² ≈ (1 - hk)
    Ωkk`` (``hk`` the leverage; non-negative, reweighted by the fitted variance, as squared
    Gaussian errors scatter in proportion to it). Measured on the excitation (2 noisy
    periods, 2000 seeds): scatter / mean standard error 0.97-0.99 per component, Fourier or
    local (this covariance), 0.90-1.84 (``s² G``, which took every window's variance equal)."""
    g = np.linalg.inv(a.T @ a)
    lev = np.einsum("ij,jk,ik->i", a, g, a)
    unit = np.einsum("i,kij->kj", weights**2, speed2[samples]) * (1 - lev)[:, None]  # per σj²
    fit = np.ones(len(res))
    for _ in range(4):
        sigma2 = _nonnegative_fit(unit / fit[:, None], res**2 / fit)
        fit = unit @ sigma2
        if not fit.max() > 0:
            break
        fit = np.maximum(fit, 1e-6 * fit.mean())
    idx = samples.ravel()  # Wᵀ A: what each sample's torque error moves in Aᵀ e
    wa = np.stack([np.bincount(idx, (weights * c[:, None]).ravel(), len(speed2)) for c in a.T], 1)
    return g @ ((wa.T * (speed2 @ sigma2)) @ wa) @ g


def _nonnegative_fit(x: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``argmin ‖x s - b‖`` over ``s >= 0`` for ``x`` of two columns (one per joint): scipy's
    ``nnls`` in two lines, so that :func:`identify` needs no optional extra."""
    s = np.linalg.lstsq(x, b, rcond=None)[0]
    if (s >= 0).all():
        return s
    fits = [np.zeros(2), np.zeros(2)]  # else the optimum has a zero: fit each column alone
    for j, col in enumerate(x.T):
        fits[j][j] = max(0.0, float(col @ b) / float(col @ col)) if col @ col > 0 else 0.0
    return min(fits, key=lambda f: float(np.sum((x @ f - b) ** 2)))
