"""The integrators (pelican_pin.sim.integrators): order, divergence, digital control.

RK4 is fourth order and semi-implicit Euler first; a state that becomes NaN or inf is reported
as divergence with its time and advice; under sample and hold the torque is piecewise constant
and the controller's state is integrated per period.
"""

import itertools
import math
import re

import numpy as np
import pytest
from sim_support import LONG_STEPS

from pelican_pin import PelicanError, control, sim
from pelican_pin.control import PD, PID, PDGravity

KP = np.diag([30.0, 30.0])  # λmin(Kp) = 30 > kg = 23.94 (Table 5.2)
KV = np.diag([7.0, 3.0])
KI = np.diag([70.0, 100.0])
QD = np.array([math.pi / 10, math.pi / 30])


def near_set_point(rng, n, spread=0.4):
    """Starts within ±spread rad of QD: small enough that no torque exceeds 15 N m."""
    return QD + rng.uniform(-spread, spread, (n, 2)), rng.uniform(-1.0, 1.0, (n, 2))


@pytest.fixture(scope="module")
def passive_states():
    rng = np.random.default_rng(5)
    return rng.uniform(-math.pi, math.pi, (6, 2)), rng.uniform(-2.0, 2.0, (6, 2))


def test_rk4_is_fourth_order_and_euler_first(passive_states):
    q0, dq0 = passive_states[0][:2], passive_states[1][:2]
    ref = sim.simulate(control.Passive(), q0, dq0, 0.5, dt=1e-2, method="dop853")
    err = {}
    for method in ("rk4", "euler"):
        for dt in (1e-2, 5e-3):
            res = sim.simulate(control.Passive(), q0, dq0, 0.5, dt=dt, method=method)
            err[method, dt] = np.abs(res.q[-1] - ref.q[-1]).max()
    # halving dt divides the global error by 2^order (16 for RK4, 2 for Euler), ±40 %
    assert 10 < err["rk4", 1e-2] / err["rk4", 5e-3] < 23
    assert 1.4 < err["euler", 1e-2] / err["euler", 5e-3] < 2.8


@LONG_STEPS
def test_divergence_is_an_error_not_nan():
    stiff = PD(1e6, 1.0, QD)  # explicit Euler at 10 ms cannot follow a 1e6 N m/rad spring
    with pytest.raises(PelicanError, match="the simulation diverged"):
        sim.simulate(stiff, [0.0, 0.0], [0.0, 0.0], 5.0, dt=1e-2, method="euler", saturate=False)


# --- divergence: a too-large step says so, when, and what to do ---------------------------------


def diverged_at(message):
    """The time in "the simulation diverged at t = ... s", as a float."""
    found = re.search(r"the simulation diverged at t = ([0-9.e+-]+) s", message)
    assert found, message
    return float(found.group(1))


@pytest.mark.parametrize("face", ["analytic", "pinocchio"])
@pytest.mark.parametrize("method", ["rk4", "euler"])
@LONG_STEPS
def test_a_too_large_step_is_reported_as_divergence(method, face):
    ctrl, dt = PD(KP, KV, QD), 0.2  # the elbow's closed-loop pole (~ -330 /s) needs dt < ~8 ms
    with pytest.raises(PelicanError) as exc:
        sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], 5.0, dt=dt, method=method, face=face)
    message = str(exc.value)
    assert "dt = 0.2 s is too large" in message and "smaller dt (e.g. 0.02 s" in message
    assert "contains NaN or inf" not in message  # not blamed on the input
    t = diverged_at(message)
    # the reported time is the first grid instant whose state is not finite
    assert t > dt
    before = sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], t - dt, dt=dt, method=method, face=face)
    assert np.isfinite(before.q).all() and np.isfinite(before.dq).all()


@pytest.mark.parametrize("method", ["rk4", "euler", "dop853"])
def test_a_blow_up_is_reported_with_its_time_for_every_method(method):
    # finite torque, but one the arm's acceleration overflows on: the state becomes inf
    def kick(t, q, dq):
        return np.full(2, 1e308 if t > 0.05 else 0.0)

    with pytest.raises(PelicanError, match="the simulation diverged at t = ") as exc:
        sim.simulate(kick, [0.0, 0.0], [0.0, 0.0], 0.2, dt=1e-2, method=method, saturate=False)
    assert 0.05 < diverged_at(str(exc.value)) <= 0.08
    assert "dt" in str(exc.value)


# --- digital control: sample and hold -------------------------------------------------------------


def test_sample_and_hold_torque_is_piecewise_constant(rng):
    q0, dq0 = near_set_point(rng, 3)
    ctrl = PDGravity(KP, KV, QD)
    res = sim.simulate(ctrl, q0, dq0, 0.5, dt=1e-3, control_period=1e-2)
    assert res.meta["control_period"] == pytest.approx(1e-2)
    u = res.tau_cmd  # (501, 3, 2): the commanded torque at every grid instant
    held = u[:500].reshape(50, 10, 3, 2)
    assert (held == held[:, :1]).all()  # constant over each period of 10 steps
    assert (np.abs(np.diff(held[:, 0], axis=0)) > 0).any(axis=(1, 2)).all()  # new at each sample
    # each held value is the controller at the sample instant, on the state sampled there
    for i in (0, 70, 490, 500):
        assert np.array_equal(u[i], ctrl.evaluate(res.t[i], res.q[i], res.dq[i], None))
    # continuous control (the default) evaluates the controller at every instant instead
    cont = sim.simulate(ctrl, q0, dq0, 0.5, dt=1e-3)
    assert cont.meta["control_period"] is None
    assert (np.abs(np.diff(cont.tau_cmd[:10], axis=0)) > 0).all()
    # the power balance holds for the held torque too
    assert np.abs(sim.power_residual(res)).max() < 1e-6


def test_sample_and_hold_integrates_the_controller_state_per_period(rng):
    """PID's integral under sample and hold: z grows by T q̃(t_k) over each period (Euler)."""
    q0, dq0 = near_set_point(rng, 2)
    period, dt = 5e-3, 1e-3
    res = sim.simulate(PID(KP, KV, KI, QD), q0, dq0, 0.2, dt=dt, control_period=period)
    k = np.arange(0, 200, 5)
    dz = res.z[k + 5] - res.z[k]
    assert np.abs(dz - period * (QD - res.q[k])).max() < 1e-14
    # the adaptive reference integrates the same sampled-data loop; the difference is RK4's own
    # error at 1 ms (measured 1.1e-10 rad, 16 times less at 0.5 ms), not the hold
    ref = sim.simulate(
        PID(KP, KV, KI, QD), q0, dq0, 0.2, dt=dt, control_period=period, method="dop853"
    )
    assert np.abs(ref.q - res.q).max() < 1e-9 and np.abs(ref.z - res.z).max() < 1e-10
    assert np.abs(ref.tau_cmd - res.tau_cmd).max() < 1e-6


def test_short_control_periods_approach_continuous_control(rng):
    q0, dq0 = near_set_point(rng, 2)
    ctrl, dt = PDGravity(KP, KV, QD), 5e-4
    cont = sim.simulate(ctrl, q0, dq0, 0.5, dt=dt)
    periods = (4e-3, 2e-3, 1e-3, 5e-4)
    errs = [
        np.abs(sim.simulate(ctrl, q0, dq0, 0.5, dt=dt, control_period=p).q - cont.q).max()
        for p in periods
    ]
    # a zero-order hold lags by T/2 on average: the error is O(T), halved with T (measured 2.0x)
    for longer, shorter in itertools.pairwise(errs):
        assert 1.7 < longer / shorter < 2.4
    assert errs[-1] < 0.02 * np.ptp(cont.q)  # at 0.5 ms: within 2 % of the motion


def test_a_long_control_period_destabilises_the_elbow(rng):
    # sampled at 10 ms, the elbow's velocity loop (Kv2 = 3 N m s/rad on ~0.009 kg m²) has
    # T Kv2 / M22 > 2: the held torque overshoots at every sample, although the step is fine
    q0, dq0 = near_set_point(rng, 1)
    ctrl = PDGravity(KP, KV, QD)
    sim.simulate(ctrl, q0, dq0, 1.0, dt=1e-3, control_period=5e-3)  # stable
    with pytest.raises(PelicanError, match=r"the control period 0\.01 s") as exc:
        sim.simulate(ctrl, q0, dq0, 1.0, dt=1e-3, control_period=1e-2, saturate=False)
    assert "shorter control_period" in str(exc.value)


# --- a controller that goes wrong mid-run: named, with the time -----------------------------------


def blamed_at(message):
    """The time in "the controller returned ... at t = ... s" (or "in the step from t = ... s"
    when it was within a step), as a float."""
    found = re.search(
        r"the controller returned .*? (at|in the step from) t = ([0-9.e+-]+) s", message
    )
    assert found, message
    return float(found.group(2)) + (1e-3 if found.group(1) != "at" else 0.0)


@pytest.mark.parametrize("period", [None, 5e-3], ids=["continuous", "sample-and-hold"])
@pytest.mark.parametrize("method", ["rk4", "euler", "dop853"])
@pytest.mark.parametrize(
    ("wrong", "match"),
    [
        (np.zeros(3), r"returned float64 torques of shape \(3,\) .*real torques of shape \(2,\)"),
        (np.zeros((4, 2)), r"returned (float64 torques of shape \(4, 2\)|torques larger than)"),
        (np.full(2, np.nan), "returned NaN or inf torques at t = .* from a finite state"),
    ],
    ids=["three", "larger", "nan"],
)
def test_a_controller_going_wrong_mid_run_is_named_with_its_time(wrong, match, method, period):
    def late(t, q, dq):
        return np.zeros(2) if t < 0.01 else wrong

    with pytest.raises(PelicanError, match=match) as exc:
        sim.simulate(late, [0.0, 0.0], [0.0, 0.0], 0.05, method=method, control_period=period)
    # the first instant it was asked at from 0.01 s on (DOP853 picks its own); the end of the
    # step (dt = 1 ms) in which an RK4 stage broadcast the state beyond the batch
    assert 0.01 - 1e-9 <= blamed_at(str(exc.value)) < (0.02 if method == "dop853" else 0.01 + 1e-9)


def test_a_torque_larger_than_the_batch_within_a_step_names_the_step():
    """Only RK4's later stages see it (t = 0.0105 s): the state grows, the step is named."""

    def mid(t, q, dq):
        return np.zeros((3, 2, 2)) if abs(t - 0.0105) < 1e-9 else np.zeros(2)

    with pytest.raises(PelicanError, match=r"larger than the batch in the step from t = 0\.01 s "
                       r"\(they broadcast the state of shape \(2, 2\) to \(3, 2, 2\)\)"):  # fmt: skip
        sim.simulate(mid, np.zeros((2, 2)), np.zeros((2, 2)), 0.05, dt=1e-3)


@pytest.mark.parametrize("method", ["rk4", "euler", "dop853"])
def test_nan_at_the_last_instant_is_not_recorded(method):
    def last(t, q, dq):
        return np.full(2, np.nan) if t > 0.05 - 1e-12 else np.zeros(2)

    with pytest.raises(PelicanError, match=r"NaN or inf torques at t = 0\.05 s"):
        sim.simulate(last, [0.0, 0.0], [0.0, 0.0], 0.05, method=method)


@pytest.mark.parametrize("method", ["rk4", "dop853"])
@LONG_STEPS
def test_a_step_too_large_is_reported_before_the_state_overflows(method):
    ctrl = PDGravity(kp=30.0, kv=[7.0, 3.0], qd=[math.pi / 10, math.pi / 30])
    if method == "rk4":  # dt = 0.25 s: |q̇| ~ 1e19 rad/s after two steps, no NaN yet
        with pytest.raises(PelicanError, match=r"diverged at t = 0\.5 s .*1e\+06 rad/s"):
            sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], 0.5, dt=0.25)
    else:  # DOP853 adapts its step: the same request is a stable run
        res = sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], 0.5, dt=0.25, method=method)
        np.testing.assert_allclose(res.q[-1], [0.2897, 0.1054], atol=1e-3)
