"""Estimates of the base parameters from sampled motion (identification.estimate).

Noise-free data must give θ to 1e-9 (direct form, periodic record: the Fourier derivatives of
a finite Fourier series are exact, measured 2e-14); the energy form integrates the power by
Simpson's rule over 0.1 s windows of 1 ms samples, whose error ``(h ω)⁴/180`` with ``ω`` up to
8 rad/s is about 1e-10 of the work (bound 1e-8; measured 1e-9). Local polynomial
differentiation (no period given) is limited by the quartic fit's truncation over its 0.1 s
window: bound 1e-4 for the direct form (measured 4e-5), 1e-3 for the energy form (measured
2e-4; differences of energies over 0.1 s amplify the error of q̇).

Noisy data are a simulated run (the book's arm under PD plus a feed-forward from a model with
10 % heavier links, RK4 at 1 ms) recorded with torque noise ``σ = (0.5, 0.05)`` N m and ``q``
quantised to ``2π/2¹⁴`` rad, seeded. Stated bound: with 16 periods (64 s, 64 000 samples)
every component of θ within 1 % (the largest relative standard error there is 0.3 %, of
``b``; measured: at most 0.5 % over five seeds), and each component within 5 of its own
standard errors. The error shrinks like ``1/√(periods)`` (the periods are averaged): from 1 to
16 periods the standard errors fall by 4 (± 20 %) and the RMS error over five seeds by more
than 2.5; four times the noise gives three to five times the error.

The standard errors are checked against the scatter of θ over seeded noise draws: the ratio
of the sample standard deviation over n runs to the mean reported standard error is 1 within
the sampling error of a standard deviation, ``1/√(2(n-1))`` relative, plus the few-% bias of
standard errors estimated from 40 to 80 windows (energy form; measured over 2000 seeds,
0.97-0.99 per component, where ``s²(AᵀA)⁻¹`` gave 0.90-1.84) or 8000 rows (direct form).
"""

import math
import re
import warnings

import numpy as np
import pytest

import book
import states
from pelican_pin import PELICAN, PelicanError, PelicanParams
from pelican_pin import analytic as A
from pelican_pin import identification as I
from pelican_pin.identification import estimate
from pelican_pin.identification.estimate import FORMS
from pelican_pin.identification.records import Record

THETA = A.base_parameters()
VARIANT = PelicanParams(**states.VARIANT)
EXC = I.EXCITATION
H = 1e-3
SIGMA = (0.5, 0.05)
QUANTUM = 2 * math.pi / 2**14
PER = round(EXC.period / H)  # samples per period


def exact(periods=2, params=PELICAN):
    """Noise-free samples of the excitation and the torques it takes (inverse dynamics)."""
    t = np.arange(periods * PER) * H
    q, dq, ddq = EXC(t)
    return t, q, dq, A.torque(q, dq, ddq, params=params)


@pytest.fixture(scope="module")
def clean():
    """16 periods of the simulated experiment, before the sensors (σ = 0, exact q)."""
    return I.simulate_excitation(periods=16, sigma=(0.0, 0.0), quantum=0.0)


# --- noise-free estimates ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kw", "bound"),
    [
        pytest.param({"period": EXC.period}, 1e-9, id="direct-fourier"),
        pytest.param({"period": EXC.period, "form": "energy"}, 1e-8, id="energy-fourier"),
        pytest.param({}, 1e-4, id="direct-local"),
        pytest.param({"form": "energy"}, 1e-3, id="energy-local"),
    ],
)
@pytest.mark.parametrize("with_dq", [False, True], ids=["q", "q-and-dq"])
def test_noise_free_data_recover_theta(kw, bound, with_dq):
    for params in (PELICAN, VARIANT):
        t, q, dq, tau = exact(params=params)
        est = I.identify(t, q, tau, dq if with_dq else None, g=params.g, **kw)
        theta = A.base_parameters(params=params)
        assert est.relative_error(theta).max() < bound
        assert est.consistency.ok
        assert est.condition < 3.0


def test_noise_free_simulation_recovers_theta(clean):
    """The simulated arm's record (its motion is not exactly the excitation: the controller's
    model is wrong) gives θ to the integrator's accuracy."""
    est = I.identify(clean.t, clean.q, clean.tau, period=EXC.period)
    assert est.relative_error(THETA).max() < 1e-6
    est = I.identify(clean.t, clean.q, clean.tau, period=EXC.period, form="energy")
    assert est.relative_error(THETA).max() < 1e-5
    assert clean.meta["saturated"] is False


# --- noisy estimates -----------------------------------------------------------------------------


def noisy(clean, periods, seed, sigma=SIGMA):
    rec = clean.with_noise(sigma=sigma, quantum=QUANTUM, seed=seed)
    n = periods * PER
    return I.identify(rec.t[:n], rec.q[:n], rec.tau[:n], period=EXC.period)


def test_noisy_data_recover_theta_within_the_stated_bound(clean):
    for seed in range(3):
        est = noisy(clean, 16, seed)
        err = np.abs(est.theta - THETA)
        assert (err / np.abs(THETA)).max() < 0.01, (seed, err / np.abs(THETA))
        assert (err / est.standard_errors).max() < 5.0, (seed, err / est.standard_errors)
        assert est.consistency.ok
        assert est.implied_l1[0] == pytest.approx(book.L1, abs=5 * est.implied_l1[1])
        # the residual is the torque noise, averaged over the periods
        np.testing.assert_allclose(est.residual_rms, np.array(SIGMA) / 4, rtol=0.1)


def test_the_error_shrinks_as_the_data_grow(clean):
    def spread(periods, sigma=SIGMA):
        """RMS over five seeds and the five components of the relative error, and the
        median relative standard errors."""
        fits = [noisy(clean, periods, s, sigma) for s in range(5)]
        errs = np.array([f.relative_error(THETA) for f in fits])
        ses = np.median([f.standard_errors / THETA for f in fits], axis=0)
        return float(np.sqrt((errs**2).mean())), ses

    short, se_short = spread(1)
    long, se_long = spread(16)
    # the periods are averaged: standard errors fall like 1/√16, and so do the errors
    np.testing.assert_allclose(se_short / se_long, 4.0, rtol=0.2)
    assert long < short / 2.5, (short, long)
    # and they grow linearly with the noise
    louder, _ = spread(16, (2.0, 0.2))
    assert 3.0 < louder / long < 5.0, (long, louder)


# --- standard errors ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("runs", "kw"),
    [
        pytest.param(1000, {"form": "energy", "period": EXC.period}, id="energy-fourier"),
        pytest.param(500, {"form": "energy"}, id="energy-local"),
        pytest.param(300, {"period": EXC.period}, id="direct-fourier"),
    ],
)
def test_standard_errors_match_the_scatter_of_the_estimates(runs, kw):
    """The energy form's windows carry work errors of unequal variance (``∫ q̇² σ²`` over each):
    ``s²(AᵀA)⁻¹``, which took them equal, reported standard errors off by up to 1.8 times
    (here 1.47, 1.47, 0.89, 1.84, 1.09 with a period, 1.40, 1.38, 0.79, 1.68, 1.03 locally;
    now 0.96-1.00 and 0.92-0.98; the direct form's 0.99-1.09 are unchanged)."""
    t, q, _, tau = exact(2)
    rec = Record(t, q, tau)
    fits = [
        I.identify(r.t, r.q, r.tau, **kw) for r in (rec.with_noise(seed=s) for s in range(runs))
    ]
    thetas = np.array([f.theta for f in fits])
    ratio = thetas.std(axis=0, ddof=1) / np.mean([f.standard_errors for f in fits], axis=0)
    band = 0.05 + 4 / math.sqrt(2 * (runs - 1))  # 0.14, 0.18, 0.21: bias + 4 sampling σ
    assert (np.abs(ratio - 1) < band).all(), (ratio, band)
    assert np.abs(thetas.mean(axis=0) - THETA).max() < 1e-3 * np.abs(THETA).max()  # no bias
    np.testing.assert_allclose(fits[0].standard_errors, np.sqrt(np.diag(fits[0].covariance)))


# --- ill-conditioned data ------------------------------------------------------------------------


def test_a_constant_pose_is_reported_not_returned():
    t = np.arange(2000) * H
    q = np.tile([0.7, -0.4], (2000, 1))
    tau = np.tile(A.gravity([0.7, -0.4]), (2000, 1))
    for kw in ({}, {"form": "energy"}, {"period": 1.0}):
        with pytest.raises(PelicanError, match="do not excite every base parameter"):
            I.identify(t, q, tau, **kw)
    est = I.identify(t, q, tau, max_condition=math.inf)
    assert not est.condition < 1e12
    assert not np.isfinite(est.standard_errors).all() or est.standard_errors.max() > 1e3


def test_one_joint_moving_is_ill_conditioned():
    t = np.arange(4000) * H
    q = np.stack([np.full_like(t, 0.3), 0.5 * np.sin(2 * math.pi * t)], -1)
    dq = np.stack([0 * t, math.pi * np.cos(2 * math.pi * t)], -1)
    ddq = np.stack([0 * t, -2 * math.pi**2 * np.sin(2 * math.pi * t)], -1)
    tau = A.torque(q, dq, ddq)
    with pytest.raises(PelicanError, match=r"condition number is .* least excited direction"):
        I.identify(t, q, tau, period=1.0)


def test_options_are_keyword_only():
    t, q, dq, tau = exact(1)
    with pytest.raises(TypeError):
        I.identify(t, q, tau, dq, "energy")


# --- bad input -----------------------------------------------------------------------------------


def test_bad_input_raises_pelican_error():
    t, q, dq, tau = exact(1)
    cases = [
        ((t[:, None], q, tau), {}, "t must be a 1-D array"),
        ((t[:1], q[:1], tau[:1]), {}, "at least 2 samples"),
        ((t, q[:, :1], tau), {}, r"q must have shape \(N, 2\)"),
        ((t, q, tau[:-1]), {}, r"tau must have shape \(N, 2\) = \(4000, 2\)"),
        ((t, q, tau, dq[:10]), {}, r"dq must have shape"),
        ((t, q, np.where(tau == tau[5, 1], np.nan, tau)), {}, "tau contains NaN or inf"),
        ((t, q.tolist(), [["a", "b"]] * len(t)), {}, "tau must hold real numbers"),
        ((np.r_[t[:-1], t[-1] + 1.0], q, tau), {}, "uniformly spaced"),
        ((t[::-1], q, tau), {}, "uniformly spaced and increasing"),
        ((t[:30], q[:30], tau[:30]), {}, "too few samples"),
        ((t[:30], q[:30], tau[:30]), {"form": "energy", "smoothing": 0.005}, "too few samples"),
        ((t, q, tau), {"form": "power"}, "form must be one of"),
        ((t, q, tau), {"period": 3.0}, "whole periods"),
        ((t, q, tau), {"period": -1.0}, "period must be a number > 0"),
        ((t, q, tau), {"period": 4.0, "harmonics": 5000}, "harmonics must be <= 1999 for 4000"),
        ((t, q, tau), {"period": 4.0, "harmonics": 0}, "harmonics must be an integer >= 1"),
        ((t, q, tau), {"smoothing": 0.0}, "smoothing must be a number > 0"),
        ((t, q, tau), {"form": "energy", "interval": -0.1}, "interval must be a number > 0"),
        ((t, q, tau), {"form": "energy", "interval": "long"}, "interval must hold real numbers"),
    ]
    for args, kw, match in cases:
        with pytest.raises(PelicanError, match=match):
            I.identify(*args, **kw)


def test_g_and_max_condition_are_checked_before_any_work():
    t, q, _, tau = exact(1)
    for g in ("9.81", -1, 0.0, True, math.nan, math.inf):
        with pytest.raises(PelicanError, match=r"^g must be a finite number > 0 \(gravity, m/s²\)"):
            I.identify(t, q, tau, period=EXC.period, g=g)
    none = I.identify(t, q, tau, period=EXC.period, g=None)  # None: 9.81 for arrays
    np.testing.assert_array_equal(none.theta, I.identify(t, q, tau, period=EXC.period).theta)
    assert none.theta[3] == pytest.approx(THETA[3], rel=1e-9)
    for bad in (True, "0.26", -1.0):  # l2 too: before the estimation, not after it
        with pytest.raises(PelicanError, match=r"^l2 must be a length > 0"):
            I.identify(t, q[:, :1], tau, period=EXC.period, l2=bad)
    for bad in ("1e4", True, 0.5, 0, math.nan, -math.inf, None):
        with pytest.raises(PelicanError, match=r"^max_condition must be a number >= 1 .*got"):
            I.identify(t, q, tau, period=EXC.period, max_condition=bad)
    # checked first: before the samples (here of the wrong shape) are even looked at
    with pytest.raises(PelicanError, match=r"^g must be"):
        I.identify(t, q[:, :1], tau, g="9.81")
    # numpy scalars are numbers: the same estimate as with Python floats
    ref = I.identify(t, q, tau, period=EXC.period, g=9.81, max_condition=1e4)
    est = I.identify(t, q, tau, period=EXC.period, g=np.float64(9.81), max_condition=np.int64(9))
    np.testing.assert_array_equal(est.theta, ref.theta)
    with pytest.raises(PelicanError, match=r"max_condition = 1\.01"):  # the check still applies
        I.identify(t, q, tau, period=EXC.period, max_condition=1.01)


def test_options_the_chosen_path_does_not_use_are_checked_too(monkeypatch):
    """harmonics (periodic path), smoothing (local path) and interval (energy form) are
    checked up front whichever path runs: a bad one used to pass silently when unused."""

    def must_not_run(*args, **kwargs):
        raise AssertionError("looked at the samples before checking the options")

    t, q, _, tau = exact(1)
    paths = [{}, {"period": EXC.period}, {"form": "energy"}, {"form": "energy", "period": 4.0}]
    bad = [
        ({"harmonics": 0}, r"^harmonics must be an integer >= 1, got 0"),
        ({"harmonics": "x"}, r"^harmonics must be an integer >= 1, got 'x'"),
        ({"harmonics": 2.0}, r"^harmonics must be an integer >= 1"),
        ({"harmonics": True}, r"^harmonics must be an integer >= 1"),
        ({"smoothing": -1}, r"^smoothing must be a number > 0"),
        ({"smoothing": "x"}, r"^smoothing must hold real numbers"),
        ({"smoothing": math.nan}, r"^smoothing must be a finite number, got nan$"),
        ({"interval": -1}, r"^interval must be a number > 0"),
        ({"interval": None}, r"^interval must hold real numbers"),
        ({"interval": [0.1, 0.2]}, r"^interval must be a number > 0"),
        ({"period": "4"}, r"^period must hold real numbers"),
    ]
    monkeypatch.setattr(estimate, "_uniform_times", must_not_run)
    for path in paths:
        for kw, match in bad:
            with pytest.raises(PelicanError, match=match):
                I.identify(t, q, tau, **{**path, **kw})
    monkeypatch.undo()
    # unused valid options change nothing: the same estimate as with the defaults
    ref = I.identify(t, q, tau, period=EXC.period)
    est = I.identify(t, q, tau, period=EXC.period, smoothing=0.3, interval=np.float32(0.2))
    np.testing.assert_array_equal(est.theta, ref.theta)


def test_numpy_scalars_are_numbers_for_every_option():
    """A float32 max_condition warned of an overflow (compared with float64's maximum); numpy
    scalars give the same estimate as the equal Python numbers, without a warning."""
    t, q, _, tau = exact(1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ref = I.identify(t, q, tau, period=EXC.period, max_condition=1e4, harmonics=20)
        est = I.identify(
            t,
            q,
            tau,
            period=np.float32(4.0),
            max_condition=np.float32(1e4),
            harmonics=np.int64(20),
        )
        inf = I.identify(t, q, tau, period=EXC.period, max_condition=np.float32(math.inf))
        huge = I.identify(t, q, tau, period=EXC.period, max_condition=10**400)
        energy = I.identify(
            t, q, tau, form="energy", interval=np.float64(0.1), smoothing=np.float32(0.1)
        )
    np.testing.assert_array_equal(est.theta, ref.theta)
    np.testing.assert_array_equal(inf.theta, ref.theta)
    np.testing.assert_array_equal(huge.theta, ref.theta)
    np.testing.assert_array_equal(energy.theta, I.identify(t, q, tau, form="energy").theta)
    with pytest.raises(PelicanError, match=r"max_condition = 1\.01"):  # float32 still checked
        I.identify(t, q, tau, period=EXC.period, max_condition=np.float32(1.01))


# --- a period the record does not repeat with ------------------------------------------------


@pytest.fixture(scope="module")
def sensed(clean):
    """The 16 periods of ``clean`` as the sensors give them (seed 0)."""
    return clean.with_noise(sigma=SIGMA, quantum=QUANTUM, seed=0)


@pytest.mark.parametrize(
    ("samples", "period", "match"),
    [
        # the reported case: one 4 s period called two 2 s periods (θ off by up to 330 times)
        pytest.param(PER, 2.0, r"q\(t \+ period\) - q\(t\) is 1\.95 rad RMS, 200 %", id="half"),
        pytest.param(8 * PER, 2.0, "repeats after about 4 s", id="half-8-periods"),
        pytest.param(3 * PER, 6.0, "repeats after about 4 s", id="one-and-a-half"),
        pytest.param(8 * 4040, 4.04, "repeats after about 4 s", id="1-percent-long"),
        pytest.param(8 * 3960, 3.96, "repeats after about 4 s", id="1-percent-short"),
        pytest.param(4040, 4.04, "the gap from its end to its start", id="1-percent-one-period"),
        # 0.25 % long: a mismatch of 1.9 %, θ off by 1.5 % (more than the stated 1 %)
        pytest.param(8 * 4010, 4.01, r"1\.86 % of the motion's RMS", id="quarter-percent"),
    ],
)
def test_a_period_the_record_does_not_repeat_with_is_refused(
    sensed, monkeypatch, samples, period, match
):
    def must_not_run(*args, **kwargs):
        raise AssertionError("differentiated before checking the period")

    rec = (sensed.t[:samples], sensed.q[:samples], sensed.tau[:samples])
    monkeypatch.setattr(estimate, "_fourier", must_not_run)
    for form in FORMS:
        with pytest.raises(PelicanError, match="does not repeat with period") as info:
            I.identify(*rec, period=period, form=form)
        assert re.search(match, str(info.value)), str(info.value)
        assert "period=None" in str(info.value)
    monkeypatch.undo()
    I.identify(*rec)  # the data are fine without a period: local differentiation


def test_the_period_check_lets_sensor_noise_and_tiny_period_errors_through(sensed):
    # the sensors' noise is far inside the tolerance (see PERIODIC_TOL): 2e-5 for one period
    # (the fitted jump at its seam), 0 for more (the quantised motion repeats exactly)
    for samples in (PER, 2 * PER, 16 * PER):
        q = sensed.q[:samples]
        gap = q[PER:] - q[:-PER] if samples > PER else estimate._seam_gap(q, 20)[None]
        mismatch = np.sqrt(np.mean(gap**2)) / np.sqrt(np.mean((q - q.mean(0)) ** 2))
        assert mismatch < estimate.PERIODIC_TOL / 300, (samples, mismatch)
    # independent position noise of 1 mrad (an encoder whose readings do not repeat)
    rng = np.random.default_rng(11)
    q = sensed.q[: 4 * PER] + rng.normal(0.0, 1e-3, (4 * PER, 2))
    est = I.identify(sensed.t[: 4 * PER], q, sensed.tau[: 4 * PER], period=EXC.period)
    assert est.relative_error(THETA).max() < 0.01
    # a period 0.1 % long (a 0.74 % mismatch) passes, and θ stays within the stated 1 %
    n = 8 * 4004
    est = I.identify(sensed.t[:n], sensed.q[:n], sensed.tau[:n], period=4.004)
    assert est.relative_error(THETA).max() < 0.01
    # a motion with a longer true period: 8 s is a period of the 4 s excitation too
    est = I.identify(sensed.t, sensed.q, sensed.tau, period=2 * EXC.period)
    assert est.relative_error(THETA).max() < 0.01


def test_a_record_whose_last_step_is_short_is_told_to_drop_it():
    """A run saved with record_every = 7 keeps its final state 2 ms after the one before: the
    message said only that the steps range from 0.002 to 0.007 s."""
    t = np.r_[np.arange(0.0, 5.0, 0.007), 5.0]
    q = np.zeros((t.size, 2))
    with pytest.raises(PelicanError, match=r"all but the last are 0\.007 s, the last 0\.002 s, "
                       r"as in a run recorded every n steps.*drop that sample \(t\[:-1\]"):  # fmt: skip
        I.identify(t, q, q)
    t[3] += 1e-3
    with pytest.raises(PelicanError, match=r"; its steps range from 0\.002 to 0\.008 s$"):
        I.identify(t, q, q)


# --- coarse sampling: one period, and the repeat check ------------------------------------------


def coarse(h, periods=1, period=EXC.period):
    """``periods`` periods of ``period`` s of the excitation sampled every ``h`` s, exactly."""
    t = np.arange(round(periods * period / h)) * h
    m = EXC(t)
    return t, m.q, A.torque(*m)


@pytest.mark.parametrize(("h", "harmonics"), [(0.1, 19), (0.2, 9), (0.1, 5)])
def test_one_coarsely_sampled_exact_period_is_accepted(h, harmonics):
    """One period at 10 samples a second was refused: extrapolating its end linearly missed its
    start by 6.7 % of the motion. The gap is now fitted (a Fourier series plus a drift), zero
    to rounding for any sampling that holds the five harmonics; θ as from two periods."""
    t, q, tau = coarse(h)
    assert np.abs(estimate._seam_gap(q, harmonics)).max() < 1e-12
    one = I.identify(t, q, tau, period=EXC.period, harmonics=harmonics)
    assert one.relative_error(THETA).max() < 1e-12
    two = I.identify(*coarse(h, 2), period=EXC.period, harmonics=harmonics)
    np.testing.assert_allclose(one.theta, two.theta, rtol=1e-12)
    I.identify(t, q, tau, period=EXC.period, harmonics=harmonics, form="energy")  # accepted


@pytest.mark.parametrize(
    ("period", "change", "match"),
    [
        pytest.param(
            1.05 * EXC.period, None, r"is 0\.406 rad RMS, 42\.6 % of", id="5-percent-long"
        ),
        pytest.param(
            0.95 * EXC.period, None, r"is 0\.388 rad RMS, 39\.3 % of", id="5-percent-short"
        ),
        # a drift of (0.01, 0.03) rad over the period: a gap of √((0.01² + 0.03²)/2) RMS
        pytest.param(EXC.period, (0.01, 0.03), r"is 0\.0224 rad RMS", id="drift"),
    ],
)
def test_one_coarse_period_that_does_not_repeat_is_still_refused(period, change, match):
    t, q, tau = coarse(0.1, period=period)
    if change is not None:
        q = q + np.outer(t / period, change)
    for form in FORMS:
        with pytest.raises(PelicanError, match="does not repeat with period") as info:
            I.identify(t, q, tau, period=period, harmonics=18, form=form)
        assert "the gap from its end to its start" in str(info.value)
        assert re.search(match, str(info.value)), str(info.value)
    # a tenth of the drift (0.22 % of the motion) passes
    if change is not None:
        I.identify(t, q - 0.9 * np.outer(t / period, change), tau, period=period, harmonics=18)


# --- float32 time stamps -----------------------------------------------------------------------


@pytest.mark.parametrize("kw", [{"period": EXC.period}, {}, {"form": "energy"}], ids=str)
def test_float32_stamps_of_a_uniform_grid_are_accepted(kw):
    """float32 stamps of 1 ms over 8 s carry steps off by up to 5e-7 s (the rounding of t):
    they were refused as not uniform. The tolerance now adds 4 ulps of max |t| in the input's
    type; the step is the grid's, (t[-1] - t[0]) / (N - 1), within 1e-7 of 1 ms."""
    t, q, _, tau = exact(2)
    t32 = t.astype(np.float32)
    assert np.ptp(np.diff(t32.astype(float))) > 1e-6 * H  # the old test's tolerance
    assert estimate._uniform_times(t32)[1] == pytest.approx(H, rel=1e-7)
    ref = I.identify(t, q, tau, **kw)
    est = I.identify(t32, q, tau, **kw)
    np.testing.assert_allclose(est.theta, ref.theta, rtol=1e-6)


def test_non_uniform_stamps_are_still_refused():
    t, q, _, tau = exact(2)
    jitter = np.random.default_rng(4).normal(0.0, 1e-8, t.shape)  # 1e-5 of a step: float64 sees it
    with pytest.raises(PelicanError, match=r"uniformly spaced.*; its steps range from 0\.00099"):
        I.identify(t + jitter, q, tau, period=EXC.period)
    t32 = t.astype(np.float32)
    t32[4000:] += np.float32(2e-5)  # one step 2 % long: 40 ulps of float32 at 8 s
    with pytest.raises(
        PelicanError,
        match=r"uniformly spaced.*; its steps range from 0\.000999\d* to 0\.00101\d* s$",
    ):
        I.identify(t32, q, tau, period=EXC.period)
    # float16 stamps are 4 ms apart at 8 s: many steps are 0
    with pytest.raises(PelicanError, match="uniformly spaced and increasing"):
        I.identify(t.astype(np.float16), q, tau)


def test_the_energy_form_on_noise_free_periods_has_simpson_s_error_as_documented():
    """The direct form gives θ to rounding on a noise-free period; the energy form adds
    Simpson's O(h⁴) error over its windows, the figures the module's docstring gives
    (3e-3 at 100 samples a period, 1e-5 at 400, 1e-9 at 4000)."""
    theta = A.base_parameters()
    errors = {}
    for per in (100, 400, 4000):
        t = np.arange(per) * (I.EXCITATION.period / per)
        q, dq, ddq = I.EXCITATION(t)
        tau = A.torque(q, dq, ddq)
        direct = I.identify(t, q, tau, period=I.EXCITATION.period)
        assert direct.relative_error(theta).max() < 1e-13
        energy = I.identify(t, q, tau, form="energy", period=I.EXCITATION.period)
        errors[per] = energy.relative_error(theta).max()
    assert 2e-3 < errors[100] < 4e-3 and 0.5e-5 < errors[400] < 2e-5
    assert 0.5e-9 < errors[4000] < 2e-9
    assert 200 < errors[100] / errors[400] < 350  # h⁴: 256 times smaller at h / 4


def test_a_record_gives_its_samples_and_its_arm_s_gravity():
    """identify(rec.t, rec.q, rec.tau) of a lunar record assumed 9.81: θ4 and θ5 came out
    83 % off and "physically consistent". identify(rec) reads g from the record's arm."""
    moon = PELICAN.replace(g=1.62)
    rec = I.simulate_excitation(periods=2, params=moon, sigma=(0.0, 0.0), quantum=0.0)
    m1, m2, l1, lc1, lc2 = book.M1, book.M2, book.L1, book.LC1, book.LC2  # Table 5.1
    a = m1 * lc1**2 + m2 * (l1**2 + lc2**2) + book.I1 + book.I2
    theta = np.array([a, m2 * l1 * lc2, m2 * lc2**2 + book.I2, m1 * lc1 + m2 * l1, m2 * lc2])
    got = I.identify(rec, period=4.0).theta  # (θ holds no g: Y's gravity columns do)
    np.testing.assert_allclose(got, theta, rtol=1e-6)  # noise-free, Fourier: 1e-9 above
    assumed = I.identify(rec.t, rec.q, rec.tau, period=4.0).theta  # arrays: g = 9.81
    assert abs(assumed[3] / theta[3] - 1.62 / 9.81) < 1e-3  # θ4 scaled by the wrong g
    np.testing.assert_array_equal(I.identify(rec, period=4.0, g=9.81).theta, assumed)
    with pytest.raises(PelicanError, match=r"^identify takes a Record, or t, q and tau: not both"):
        I.identify(rec, rec.q, rec.tau)
    with pytest.raises(PelicanError, match=r"^identify needs t, q and tau \(the samples\)"):
        I.identify(rec.t, rec.q)
    flat = Record(rec.t, rec.q, rec.tau, meta={"params": PELICAN.replace(g=0.0).as_dict()})
    with pytest.raises(PelicanError, match=r"the record's arm has g = 0 m/s\^2 .* \(g=\)$"):
        I.identify(flat, period=4.0)
