"""Identification of the base parameters: consistency, excitation, estimates, bad input.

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
"""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import book
import states
from pelican_pin import PELICAN, PelicanError, PelicanParams, sim
from pelican_pin import analytic as A
from pelican_pin import identification as I
from pelican_pin.control import make_controller

THETA = A.base_parameters()
VARIANT = PelicanParams(**states.VARIANT)
EXC = I.EXCITATION
H = 1e-3
SIGMA = (0.5, 0.05)
QUANTUM = 2 * math.pi / 2**14
PER = round(EXC.period / H)  # samples per period
PROPERTY = settings(max_examples=200, derandomize=True, database=None, deadline=None)


def exact(periods=2, params=PELICAN):
    """Noise-free samples of the excitation and the torques it takes (inverse dynamics)."""
    t = np.arange(periods * PER) * H
    q, dq, ddq = EXC(t)
    return t, q, dq, A.torque(q, dq, ddq, params)


@pytest.fixture(scope="module")
def clean():
    """16 periods of the simulated experiment, before the sensors (σ = 0, exact q)."""
    return I.simulate_excitation(periods=16, sigma=(0.0, 0.0), quantum=0.0)


# --- physical consistency ------------------------------------------------------------------------


@pytest.mark.parametrize("params", [PELICAN, VARIANT], ids=["table-5.1", "variant"])
def test_table_5_1_and_the_variant_are_consistent(params):
    check = I.consistency(A.base_parameters(params))
    assert check.ok and all(v > 0 for v in check.margins.values())
    assert check.implied_l1 == pytest.approx(params.l1, rel=1e-14)
    assert "physically consistent" in str(check)


def test_which_parameters_are_identifiable():
    """Another arm with Table 5.1's θ: same torques at every state, other m1, m2, lc1, lc2, I1,
    I2. Only the combinations in θ (and l1 = b/θ5) are identifiable; l2 does not enter."""
    other = I.witness(THETA, g=book.G, l2=book.L2)
    assert other.l1 == pytest.approx(book.L1, rel=1e-14)
    np.testing.assert_allclose(A.base_parameters(other), THETA, rtol=1e-13)
    for name in ("m1", "m2", "lc1", "lc2", "I1", "I2"):
        assert abs(getattr(other, name) / book.TABLE_5_1[name] - 1) > 0.05, name
    rng = np.random.default_rng(3)
    q, dq, ddq = (states.make_arg(k, (500,), rng) for k in ("q", "dq", "ddq"))
    np.testing.assert_allclose(A.torque(q, dq, ddq, other), A.torque(q, dq, ddq), atol=1e-12)


def test_each_condition_fails_on_its_own():
    a, b, d, t4, t5 = THETA
    cases = {
        "m2 lc2 > 0": [a, -b, d, t4, -t5],  # l1 = b/θ5 still positive
        "m2 l1 lc2 > 0": [a, -b, d, t4, t5],
        "m2 lc2² + I2 > 0": [a, b, -d, t4, t5],
        "b² < d (a - d)": [a, math.sqrt(1.01 * d * (a - d)), d, t4 * 10, t5 * 10],
        "b θ5 < d θ4": [a, b, d, 0.99 * b * t5 / d, t5],
    }
    for cond, theta in cases.items():
        check = I.consistency(theta)
        assert not check.ok, cond
        assert check.margins[cond] <= 0, (cond, check.margins)
        assert cond in str(check)
        with pytest.raises(PelicanError, match="no arm has these base parameters"):
            I.witness(theta)
    # a known l2 adds lc2 <= l2: with l2 below θ5²... the centre of mass cannot fit
    assert I.consistency(THETA, l2=book.L2).ok
    assert not I.consistency(THETA, l2=0.002).ok


@PROPERTY
@given(
    m=st.tuples(*[st.floats(0.01, 20.0)] * 2),
    lc=st.tuples(*[st.floats(0.001, 1.0)] * 2),
    inertia=st.tuples(*[st.floats(1e-5, 1.0)] * 2),
    l1=st.floats(0.01, 1.0),
)
def test_every_arm_is_consistent_and_has_a_witness(m, lc, inertia, l1):
    """Necessity: any positive arm's θ passes; sufficiency: the witness reproduces θ."""
    arm = PelicanParams(
        l1=l1, l2=1.0, lc1=min(lc[0], l1), lc2=lc[1], m1=m[0], m2=m[1], I1=inertia[0], I2=inertia[1]
    )
    theta = A.base_parameters(arm)
    assert I.consistency(theta).ok
    other = I.witness(theta)
    np.testing.assert_allclose(A.base_parameters(other), theta, rtol=1e-9)
    assert other.l1 == pytest.approx(l1, rel=1e-12)


def test_consistency_rejects_bad_input():
    with pytest.raises(PelicanError, match="theta must be the 5 base parameters"):
        I.consistency([1.0, 2.0])
    with pytest.raises(PelicanError, match="theta contains NaN"):
        I.consistency([1.0, np.nan, 1.0, 1.0, 1.0])
    with pytest.raises(PelicanError, match="l2 must be a length > 0"):
        I.consistency(THETA, l2=-1.0)


# --- the excitation ----------------------------------------------------------------------------


def test_the_excitation_stays_within_the_limits_and_is_well_conditioned():
    peaks = EXC.peaks(per_period=8000)
    assert (peaks["q"] <= 2.6 + 1e-6).all() and (peaks["q"] < math.pi).all()
    assert (peaks["dq"] <= 0.8 * 2 * math.pi).all()
    assert (peaks["tau"] <= 0.8 * np.asarray(book.TAU_MAX)).all()
    assert EXC.condition() < 1.2
    assert EXC.condition(per_period=4000) < 1.2
    # periodic, and its derivatives are those of q
    t = np.linspace(0.0, 4.0, 41)
    q, dq, ddq = EXC(t)
    np.testing.assert_allclose(EXC(t + EXC.period)[0], q, atol=1e-12)
    fd = (EXC(t + 1e-6)[0] - EXC(t - 1e-6)[0]) / 2e-6
    np.testing.assert_allclose(fd, dq, atol=1e-8)
    fd = (EXC(t + 1e-6)[1] - EXC(t - 1e-6)[1]) / 2e-6
    np.testing.assert_allclose(fd, ddq, atol=1e-7)


def test_design_excitation_returns_a_feasible_trajectory():
    exc = I.design_excitation(seeds=(2,))
    peaks = exc.peaks(per_period=400)
    assert (peaks["q"] <= 2.6 + 1e-6).all() and (peaks["tau"] <= [120.0 + 1e-6, 12.0 + 1e-6]).all()
    assert exc.condition() < 2.0


@pytest.mark.slow
def test_design_excitation_reproduces_the_shipped_one():
    assert I.design_excitation().condition() == pytest.approx(EXC.condition(), rel=1e-3)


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
        theta = A.base_parameters(params)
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
    rec = clean.with_noise(sigma, QUANTUM, seed)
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
        ((t, q, tau), {"period": 4.0, "harmonics": 5000}, "harmonics must be <"),
        ((t, q, tau), {"period": 4.0, "harmonics": 0}, "harmonics must be an integer >= 1"),
        ((t, q, tau), {"smoothing": 0.0}, "smoothing must be a number > 0"),
        ((t, q, tau), {"form": "energy", "interval": "long"}, "interval must be a number > 0"),
    ]
    for args, kw, match in cases:
        with pytest.raises(PelicanError, match=match):
            I.identify(*args, **kw)


def test_bad_noise_and_runs(clean):
    with pytest.raises(PelicanError, match="sigma must be two standard deviations"):
        clean.with_noise((1.0,), QUANTUM)
    with pytest.raises(PelicanError, match="quantum must be a resolution"):
        clean.with_noise(SIGMA, -1.0)
    with pytest.raises(PelicanError, match="seed must be an integer"):
        clean.with_noise(SIGMA, QUANTUM, seed=-2)
    with pytest.raises(PelicanError, match="periods must be an integer >= 1"):
        I.simulate_excitation(periods=0)
    with pytest.raises(PelicanError, match="dt must divide the period"):
        I.simulate_excitation(periods=1, dt=0.0007)


# --- records and the command ---------------------------------------------------------------------


def test_records_round_trip_and_the_command(tmp_path, clean):
    rec = clean.with_noise(SIGMA, QUANTUM, seed=1)
    path = rec.save_npz(tmp_path / "run.npz")
    back = I.Record.load_npz(path)
    for name in ("t", "q", "tau"):
        np.testing.assert_array_equal(getattr(back, name), getattr(rec, name))
    assert back.meta == json.loads(json.dumps(rec.meta))
    text = I.command(path)
    assert "condition number of the regressor" in text and "physically consistent" in text
    assert "16 periods averaged" in text and "rel. error" in text
    assert "energy form" in I.command(path, form="energy")
    assert "local quartic fits" in I.command(path, period=None)
    with pytest.raises(PelicanError, match="has no dq array"):
        I.command(path, use_dq=True)


def test_the_command_simulates_the_excitation(tmp_path):
    text = I.command(tmp_path / "excite.npz", excite=True, periods=2, seed=4)
    assert (tmp_path / "excite.npz").is_file()
    assert text.startswith("simulated 2 periods of the excitation")
    assert "2 periods averaged" in text


def test_the_command_reads_a_simulation_run(tmp_path):
    """``pelican-pin simulate --out`` files hold t, q, tau and dq: computed torque along the
    reference trajectory (5.7), identified from q (local differentiation) or from q and q̇."""
    ctrl = make_controller("computed-torque")
    run = sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], 3.0)
    path = run.save_npz(tmp_path / "track.npz")
    for kw in ({}, {"use_dq": True, "form": "energy"}):
        text = I.command(path, **kw)
        assert "condition number of the regressor" in text and "rel. error" in text
    bad = tmp_path / "bad.npz"
    np.savez(bad, t=np.arange(3.0))
    with pytest.raises(PelicanError, match=r"lacks the arrays \['q', 'tau'\]"):
        I.command(bad)
    with pytest.raises(PelicanError, match="cannot read"):
        I.command(tmp_path / "missing.npz")
