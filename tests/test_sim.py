"""Closed-loop simulation (pelican_pin.sim.simulate): energy, the book's stability results,
saturation, the faces, and the checks of its arguments.

Each closed-loop test checks a statement of the theory (chapters 6-10 of the book, on the
Pelican of chapter 5), not merely that a run finishes. Seeds are fixed; tolerances are stated.
"""

import math
import re

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import fsolve
from sim_support import LONG_STEPS

import book
from pelican_pin import PELICAN, PelicanError, analytic, control, sim, trajectory
from pelican_pin.control import (
    PD,
    PID,
    ComputedTorque,
    FunctionController,
    PDDesiredGravity,
    PDGravity,
    PDPlus,
)

KP = np.diag([30.0, 30.0])  # λmin(Kp) = 30 > kg = 23.94 (Table 5.2)
KV = np.diag([7.0, 3.0])
KI = np.diag([70.0, 100.0])
QD = np.array([math.pi / 10, math.pi / 30])
# the energy of the arm at rest hanging down, U(0) = -(m1 lc1 + m2 l1 + m2 lc2) g
U_REST = -(book.M1 * book.LC1 + book.M2 * book.L1 + book.M2 * book.LC2) * book.G


def ref_5_7(t):
    """Eq. (5.7) and its derivatives, written out from the book's constants."""
    b, c, w = np.array(book.B), np.array(book.C), np.array(book.OMEGA)
    e = math.exp(-2 * t**3)
    s, ds, dds = 1 - e, 6 * t**2 * e, (12 * t - 36 * t**4) * e
    sn, cs = np.sin(w * t), np.cos(w * t)
    return (
        s * (b + c * sn),
        ds * (b + c * sn) + s * c * w * cs,
        dds * (b + c * sn) + 2 * ds * c * w * cs - s * c * w**2 * sn,
    )


def near_set_point(rng, n, spread=0.4):
    """Starts within ±spread rad of QD: small enough that no torque exceeds 15 N m."""
    return QD + rng.uniform(-spread, spread, (n, 2)), rng.uniform(-1.0, 1.0, (n, 2))


# --- energy ------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def passive_states():
    rng = np.random.default_rng(5)
    return rng.uniform(-math.pi, math.pi, (6, 2)), rng.uniform(-2.0, 2.0, (6, 2))


@pytest.mark.parametrize(
    "method, bound",
    [
        # RK4's energy error is O(dt⁴) and drifts; measured 1.5e-9 relative over 10 s
        ("rk4", 1e-8),
        # DOP853 at rtol = atol = 1e-12: measured 4e-11
        ("dop853", 1e-9),
        # semi-implicit Euler is symplectic: its energy error stays bounded at O(dt), no drift
        ("euler", 5e-2),
    ],
)
def test_passive_motion_conserves_energy(passive_states, method, bound):
    q0, dq0 = passive_states
    res = sim.simulate(control.Passive(), q0, dq0, 10.0, dt=1e-3, method=method)
    e = sim.energy(res)
    # drift relative to the energy above the hanging rest state (E's zero is arbitrary)
    drift = np.abs(e - e[0]).max(axis=0) / (e[0] - U_REST)
    assert drift.max() < bound
    assert not res.tau.any() and not res.saturation.bit
    # the motion is not trivial: every run swings through more than a radian
    assert (np.ptp(res.q, axis=0) > 1.0).any(axis=-1).all()


@pytest.mark.parametrize(
    "method, bound",
    [
        # RK4 at 1 ms: the elbow's fast closed-loop mode (pole ≈ -330 /s with Kv2 = 3 on the
        # elbow's ~0.009 kg m²) has h|λ| ≈ 0.3, where RK4 loses ~(hλ)⁵/120 per step: measured
        # 2e-5 J of work ~4 J
        ("rk4", 2e-4),
        ("dop853", 1e-9),  # rtol = atol = 1e-12: measured 3e-13 J
    ],
)
def test_power_balance_under_control(method, bound):
    """dE/dt = q̇ᵀτ: E(t) - E(0) equals the work of the applied (here also clipped) torque."""
    rng = np.random.default_rng(11)
    q0, dq0 = near_set_point(rng, 4, spread=1.0)
    res = sim.simulate(PDGravity(KP, KV, QD), q0, dq0, 1.0, method=method)
    assert res.saturation.bit  # clipped torques do work too, and are what W integrates
    assert np.abs(res.work).max() > 0.5  # the controller does real work (J)
    assert np.abs(sim.power_residual(res)).max() < bound
    assert np.abs(sim.power(res)).max() > 1.0


# --- the faces agree; batches ---------------------------------------------------------------------


def test_faces_agree(rng):
    q0 = rng.uniform(-math.pi, math.pi, (5, 2))
    dq0 = rng.uniform(-2.0, 2.0, (5, 2))
    ctrl = PDGravity(KP, KV, QD)
    a = sim.simulate(ctrl, q0, dq0, 1.0, face="analytic")
    p = sim.simulate(ctrl, q0, dq0, 1.0, face="pinocchio")
    # the two forward dynamics agree to ~1e-14 per call; 1000 steps of a (mildly chaotic)
    # arm amplify that by at most e^(λ·1 s) with λ ≈ 2 /s: 1e-10 is ample
    assert np.abs(a.q - p.q).max() < 1e-10
    assert np.abs(a.dq - p.dq).max() < 1e-9
    assert p.face == "pinocchio" and a.face == "analytic"


def test_batch_equals_single_runs(rng):
    q0 = rng.uniform(-1.0, 1.0, (2, 3, 2))
    dq0 = np.zeros(2)  # broadcast against q0
    ctrl = PDGravity(KP, KV, QD)
    batch = sim.simulate(ctrl, q0, dq0, 0.2)
    assert batch.q.shape == (201, 2, 3, 2) and batch.batch_shape == (2, 3)
    for i, j in [(0, 0), (1, 2)]:
        one = sim.simulate(ctrl, q0[i, j], dq0, 0.2)
        assert one.q.shape == (201, 2)
        assert np.abs(one.q - batch.q[:, i, j]).max() < 1e-14
        assert np.abs(one.tau - batch.tau[:, i, j]).max() < 1e-12


def test_record_every_subsamples_the_same_run(rng):
    q0, dq0 = near_set_point(rng, 3)
    ctrl = PID(KP, KV, KI, QD)
    full = sim.simulate(ctrl, q0, dq0, 0.2)
    sub = sim.simulate(ctrl, q0, dq0, 0.2, record_every=20)
    assert np.array_equal(sub.t, full.t[::20])
    assert np.array_equal(sub.q, full.q[::20]) and np.array_equal(sub.z, full.z[::20])
    assert np.array_equal(sub.tau_cmd, full.tau_cmd[::20])
    assert np.array_equal(sub.work, full.work[::20])
    odd = sim.simulate(ctrl, q0, dq0, 0.25, record_every=100)
    assert np.allclose(odd.t, [0.0, 0.1, 0.2, 0.25])  # the last step is always kept


# --- the book's regulators -----------------------------------------------------------------------


def test_pd_gravity_converges_and_lyapunov_decreases(rng):
    """Chapter 7: V = ½q̇ᵀMq̇ + ½q̃ᵀKp q̃ has V̇ = -q̇ᵀKv q̇ <= 0 and q̃ → 0."""
    q0, dq0 = near_set_point(rng, 12)
    ctrl = PDGravity(KP, KV, QD)
    res = sim.simulate(ctrl, q0, dq0, 3.0, saturate=False)
    assert not res.saturation.bit  # the theory is for the unsaturated loop
    err = np.abs(res.error).max(axis=(1, 2))
    # slowest linearised mode ≈ e^(-5.7 t): from 0.4 rad to below 1e-6 rad by t = 3 s
    assert err[0] > 0.1 and err[-1] < 1e-6
    v = ctrl.lyapunov(0.0, res.q, res.dq)
    # V never increases: per step V drops by ~dt q̇ᵀKv q̇ while RK4's error in V is ~1e-5 of
    # that drop (h|λ| ≈ 0.3 on the fastest mode); allow 1e-12 of V(0) for roundoff at the end
    assert (np.diff(v, axis=0) <= 1e-12 * v[0]).all()
    assert (v[-1] < 1e-10 * v[0]).all()  # and it goes to zero with the error


def test_pd_settles_where_kp_error_balances_gravity(rng):
    """Chapter 6: without gravity compensation the arm settles at Kp (qd - q) = g(q)."""
    q0, dq0 = near_set_point(rng, 6)
    res = sim.simulate(PD(KP, KV, QD), q0, dq0, 3.0, saturate=False, record_every=100)

    def gravity(q):  # written out from Table 5.1
        a = (book.M1 * book.LC1 + book.M2 * book.L1) * book.G
        b = book.M2 * book.LC2 * book.G
        return np.array([a * math.sin(q[0]) + b * math.sin(q[0] + q[1]), b * math.sin(q[0] + q[1])])

    q_eq = fsolve(lambda q: KP @ (QD - q) - gravity(q), QD, xtol=1e-14)
    assert np.linalg.norm(QD - q_eq) > 0.05  # a real steady-state offset
    assert np.abs(res.q[-1] - q_eq).max() < 1e-6  # every start, one equilibrium (λmin(Kp) > kg)
    assert np.abs(res.dq[-1]).max() < 1e-6


def test_pd_desired_gravity_reaches_qd(rng):
    """Chapter 8: with λmin(Kp) > kg, q = qd is the globally asymptotically stable equilibrium."""
    assert PDDesiredGravity(KP, KV, QD).tuning().holds
    q0, dq0 = near_set_point(rng, 6)
    res = sim.simulate(PDDesiredGravity(KP, KV, QD), q0, dq0, 3.0, saturate=False)
    assert np.abs(res.error[-1]).max() < 1e-6


def test_pid_integral_supplies_gravity(rng):
    """Chapter 9: the integral state makes q → qd, with Ki ∫q̃ → g(qd) at the equilibrium."""
    q0, dq0 = near_set_point(rng, 3, spread=0.2)
    ctrl = PID(KP, KV, KI, QD)
    # slowest closed-loop mode ≈ e^(-2.9 t): 0.2 rad to ~4e-7 rad by t = 5 s
    res = sim.simulate(ctrl, q0, dq0, 5.0, saturate=False, record_every=100)
    assert res.z.shape == (51, 3, 2)
    assert np.abs(res.error[0]).max() > 0.1 and np.abs(res.error[-1]).max() < 1e-6
    # Ki z - g(qd) = g(q) - g(qd) + M q̈ + C q̇ - Kp q̃ - Kv q̃̇: all of order 1e-6 by t = 5 s
    assert np.abs(res.z[-1] @ KI.T - analytic.gravity(QD)).max() < 1e-4
    assert np.abs(analytic.gravity(QD)).max() > 3.0  # the integral really carries gravity (N m)
    # the augmented state works with the adaptive integrator too
    ref = sim.simulate(ctrl, q0, dq0, 1.0, method="dop853", record_every=1000)
    rk4 = sim.simulate(ctrl, q0, dq0, 1.0, record_every=1000)
    assert np.abs(ref.z - rk4.z).max() < 1e-9 and np.abs(ref.q - rk4.q).max() < 1e-9


# --- tracking ----------------------------------------------------------------------------------


@pytest.mark.parametrize("face", ["analytic", "pinocchio"])
def test_computed_torque_error_follows_the_linear_loop(face):
    """Chapter 10: on (5.7) the error obeys ë + Kv ė + Kp e = 0: e(t) = expm(A t) e(0)."""
    kp, kv = np.array([[100.0, 10.0], [10.0, 60.0]]), np.array([[20.0, 0.0], [0.0, 12.0]])
    q0, dq0 = np.array([0.15, -0.2]), np.array([0.3, 0.5])
    res = sim.simulate(ComputedTorque(kp, kv, ref_5_7), q0, dq0, 2.0, face=face)
    assert not res.saturation.bit  # (5.7) is chosen to stay clear of saturation
    qd0, dqd0, _ = ref_5_7(0.0)
    x0 = np.concatenate([qd0 - q0, dqd0 - dq0])
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-kp, -kv]])
    expected = np.array([expm(a * t) @ x0 for t in res.t[::50]])
    # RK4 at 1 ms on a loop with poles up to ~-12 /s: global error ~1e-11 (measured 1.5e-11)
    assert np.abs(res.error[::50] - expected[:, :2]).max() < 1e-8
    assert np.abs(res.error[0]).max() > 0.1  # started off the trajectory


def test_default_tracking_reference_is_5_7():
    res = sim.simulate(ComputedTorque(100.0, 20.0), [0.0, 0.0], [0.0, 0.0], 0.5, record_every=50)
    assert np.allclose(res.qd, np.array([ref_5_7(t)[0] for t in res.t]), atol=1e-12)
    # (5.7) starts at rest at q = 0: starting there, the error stays at roundoff
    assert np.abs(res.error).max() < 1e-10


def test_pd_plus_tracks_5_7(rng):
    q0 = rng.uniform(-0.3, 0.3, (4, 2))
    # the error decays like e^(-6 t): from 0.3 rad to ~2e-7 rad by t = 2.5 s
    res = sim.simulate(PDPlus(KP, KV), q0, np.zeros(2), 2.5, record_every=100)
    assert np.abs(res.error[0]).max() > 0.1
    assert np.abs(res.error[-1]).max() < 1e-6


# --- saturation --------------------------------------------------------------------------------


def test_saturation_clips_and_reports():
    lim = np.array(book.TAU_MAX)
    big_step = np.array([1.5, 1.0])  # Kp q̃2 = 30 N m > 15 N m at the elbow from t = 0
    ctrl = PDGravity(KP, KV, big_step)
    q0 = np.zeros((2, 2))
    q0[1] = big_step - 0.05  # second run starts near the goal and never saturates
    res = sim.simulate(ctrl, q0, np.zeros(2), 1.0)
    assert (np.abs(res.tau) <= lim).all()
    assert np.array_equal(res.tau, np.clip(res.tau_cmd, -lim, lim))
    sat = res.saturation
    assert sat.bit and sat.applied
    assert sat.count[1] > 0 and sat.first_time[1] == 0.0
    assert sat.count[0] == 0 and math.isnan(sat.first_time[0])  # 45 N m < 150 N m
    assert sat.runs.tolist() == [True, False]
    assert "elbow" in str(sat) and "1 of 2 runs" in str(sat)
    # monitoring without clipping: same exceedances at t = 0, commanded torque applied
    free = sim.simulate(ctrl, q0, np.zeros(2), 1.0, saturate=False)
    assert not free.saturation.applied and free.saturation.bit
    assert np.array_equal(free.tau, free.tau_cmd) and np.abs(free.tau[:, 0, 1]).max() > 15.0
    assert np.abs(free.q - res.q).max() > 1e-3  # clipping changed the motion
    # the count is over every grid instant, recorded or not
    sparse = sim.simulate(ctrl, q0, np.zeros(2), 1.0, record_every=100)
    assert sparse.saturation.count == sat.count
    # instants times runs: two runs clipping alike count twice one, and every recorded
    # exceedance of the commanded torque counts
    one = sim.simulate(ctrl, np.zeros(2), np.zeros(2), 1.0).saturation.count
    three = sim.simulate(ctrl, np.array([[0.0, 0.0], [0.0, 0.0], q0[1]]), np.zeros(2), 1.0)
    assert one[1] > 0 and three.saturation.count == (0, 2 * one[1])
    assert three.saturation.count == tuple((np.abs(three.tau_cmd) > lim).sum(axis=(0, 1)))


def test_no_saturation_reported_when_within_limits(rng):
    q0, dq0 = near_set_point(rng, 3)
    res = sim.simulate(PDGravity(KP, KV, QD), q0, dq0, 0.5)
    assert not res.saturation.bit and res.saturation.count == (0, 0)
    assert "never reached" in str(res.saturation)


def test_face_takes_params_a_face_object_or_the_arm_of_a_name(rng, model):
    """The same arm given four ways gives the same run; another arm another run."""
    from pelican_pin.pin_face import PinocchioFace

    q0, dq0 = near_set_point(rng, 2)
    ctrl = PDGravity(KP, KV, QD)
    book_arm = sim.simulate(ctrl, q0, dq0, 0.2)
    for face in (PELICAN, analytic.AnalyticFace(PELICAN)):
        assert np.array_equal(sim.simulate(ctrl, q0, dq0, 0.2, face=face).q, book_arm.q)
    pin = sim.simulate(ctrl, q0, dq0, 0.2, face=PinocchioFace(model))
    assert pin.face == "pinocchio" and np.abs(pin.q - book_arm.q).max() < 1e-12
    heavy = PELICAN.replace(m2=3.0)
    by_params = sim.simulate(ctrl, q0, dq0, 0.2, params=heavy)
    assert by_params.params == heavy and np.abs(by_params.q - book_arm.q).max() > 1e-3
    assert np.array_equal(sim.simulate(ctrl, q0, dq0, 0.2, face=heavy).q, by_params.q)
    on_pin = sim.simulate(ctrl, q0, dq0, 0.2, face="pinocchio", params=heavy)
    assert on_pin.params == heavy and np.abs(on_pin.q - by_params.q).max() < 1e-12


def test_options_are_keyword_only():
    with pytest.raises(TypeError):
        sim.simulate(control.Passive(), [0.0, 0.0], [0.0, 0.0], 0.1, 1e-3)


# --- bad input ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (
            {"method": "rk45"},
            "unknown method 'rk45' (did you mean 'rk4'?); known methods: rk4, euler, dop853",
        ),
        (
            {"face": "mujoco"},
            "face must be None, 'analytic', 'pinocchio', a PelicanParams, or a face, got 'mujoco'",
        ),
        ({"face": "Pinocchio"}, "got 'Pinocchio' (did you mean 'pinocchio'?)"),
        ({"face": 3}, "face must be None, 'analytic', 'pinocchio', a PelicanParams, or a face"),
        ({"dt": 0.0}, "dt must be a number > 0"),
        ({"dt": -1e-3}, "dt must be a number > 0"),
        ({"t_final": 0.0}, "t_final must be a number > 0"),
        ({"t_final": math.inf}, "t_final must be a finite number, got inf"),
        ({"q0": [0.0, 0.0, 0.0]}, "q0 must have shape (..., 2)"),
        ({"q0": np.zeros((3, 2)), "dq0": np.zeros((4, 2))}, "batch shapes do not match"),
        ({"record_every": 0}, "record_every must be an integer >= 1"),
        ({"params": "pelican"}, "params must be a PelicanParams"),
        ({"controller": 3}, "a controller must be a Controller or a callable"),
        ({"model": object()}, "model= is used by face='pinocchio' only"),
        ({"face": "pinocchio", "model": object()}, "model must be a pinocchio.Model"),
        ({"face": PELICAN, "params": PELICAN.replace(m2=3.0)}, "two arms (face vs params: m2 = "),
        ({"face": PELICAN, "model": object()}, "model= is used by the Pinocchio face only"),
        ({"limits": (150.0, 15.0)}, "limits must be a JointLimits"),
        ({"rtol": 0.0}, "rtol must be a finite number > 0"),
        ({"dq0": [0.0, math.nan]}, "dq0 contains NaN or inf"),
        ({"controller": lambda t, q, dq: np.zeros(3)}, "controller must return real torques"),
        ({"controller": lambda t, q, dq: q * np.nan}, "returned NaN or inf"),
        ({"saturate": "False"}, "saturate must be True or False, got 'False'"),
        ({"saturate": 0}, "saturate must be True or False, got 0"),
        ({"saturate": None}, "saturate must be True or False, got None"),
        ({"progress": "yes"}, "progress must be True or False, got 'yes'"),
        ({"t_final": 1e9}, "t_final / dt = 1e+12 time steps is too many (max 1e8)"),
    ],
)
def test_bad_input(kwargs, match):
    args = {"controller": PDGravity(KP, KV, QD), "q0": [0.0, 0.0], "dq0": [0.0, 0.0]}
    args.update(kwargs)
    args.setdefault("t_final", 0.1)
    with pytest.raises(PelicanError, match=match if match.startswith("^") else re.escape(match)):
        sim.simulate(**args)


def test_a_face_object_with_params_repeating_its_arm_is_that_arm():
    """As everywhere a face is taken (README: params= may only repeat it): it was refused."""
    arm = PELICAN.replace(m2=3.0)
    run = (control.Passive(), [1.0, 0.0], [0.0, 0.0], 0.1)
    alone = sim.simulate(*run, face=arm)
    for face in (arm, analytic.AnalyticFace(arm)):
        assert np.array_equal(sim.simulate(*run, face=face, params=arm).q, alone.q)
    assert not np.array_equal(sim.simulate(*run).q, alone.q)  # (another arm moves otherwise)


@pytest.mark.parametrize(
    ("period", "match"),
    [
        (0.0, "control_period must be a number > 0"),
        (-1e-3, "control_period must be a number > 0"),
        (math.nan, "control_period must be a finite number, got nan"),
        ("fast", "control_period must hold real numbers"),
        (1.5e-3, r"whole number of steps dt = 0.001 s.*use e.g. 0.001, 0.002 s"),
        (5e-4, "whole number of steps dt = 0.001 s"),
        (0.1, r"the control period \(0.1 s\) is not shorter than the run \(0.1 s\)"),
        (0.5, r"\(0.5 s\) is not shorter .* sampled once, at t = 0, .*\(an open loop\)"),
    ],
    ids=repr,
)
def test_bad_control_periods(period, match):
    with pytest.raises(PelicanError, match=match):
        sim.simulate(PDGravity(KP, KV, QD), [0.0, 0.0], [0.0, 0.0], 0.1, control_period=period)


def test_a_control_period_one_step_shorter_than_the_run_samples_twice():
    """99 steps of a 100-step run: samples at t = 0 and t = 0.099 s, the second held a step."""
    seen = []

    def law(t, q, dq):
        seen.append(t)
        return np.zeros(2)

    sim.simulate(law, [0.0, 0.0], [0.0, 0.0], 0.1, control_period=0.099)
    assert sorted({round(t, 9) for t in seen}) == [0.0, 0.099]


def test_switches_take_numpy_bools_and_store_python_bools():
    """``saturate=np.False_`` monitors only, like False; the result holds a real bool."""
    ctrl = PDGravity(KP, KV, np.array([1.5, 1.0]))  # 30 N m > 15 N m at the elbow at t = 0
    free = sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], 0.05, saturate=np.False_)
    assert free.saturation.applied is False and free.saturation.bit
    assert np.array_equal(free.tau, free.tau_cmd) and np.abs(free.tau[:, 1]).max() > 15.0
    clipped = sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], 0.05, saturate=np.True_)
    assert clipped.saturation.applied is True and np.abs(clipped.tau[:, 1]).max() == 15.0


@pytest.mark.parametrize("method", ["rk4", "dop853"])
def test_a_run_too_large_for_memory_says_what_it_needs(monkeypatch, method):
    from pelican_pin.sim import closed_loop

    def no_memory(*args, **kwargs):
        raise MemoryError  # as numpy allocating the records of a huge run

    monkeypatch.setattr(closed_loop, "run_fixed", no_memory)
    monkeypatch.setattr(closed_loop, "run_dop853", no_memory)
    what = {  # (DOP853 keeps its whole grid, whatever record_every: no "record fewer")
        "rk4": r"11 records of 3 states need about 2\.[0-9]+e-06 GB; record fewer",
        "dop853": r"the 11 instants of its grid of 3 states need about 2\.[0-9]+e-06 GB; shorten",
    }[method]
    with pytest.raises(PelicanError, match=rf"does not fit in memory: {what}"):
        sim.simulate(PDGravity(KP, KV, QD), np.zeros((3, 2)), [0.0, 0.0], 0.01, method=method)


@LONG_STEPS
def test_the_grid_is_the_trajectory_s_time_grid():
    for t_final, dt in ((0.3, 0.1), (0.7, 0.1), (0.05, 1e-3), (0.0105, 1e-3), (1e-4, 1e-3)):
        res = sim.simulate(PDGravity(KP, KV, QD), [0.0, 0.0], [0.0, 0.0], t_final, dt=dt)
        np.testing.assert_array_equal(res.t, trajectory.time_grid(t_final=t_final, dt=dt))
        assert res.t[-1] == t_final and res.steps == len(res.t) - 1


@pytest.mark.parametrize("method", ["rk4", "euler", "dop853"])
def test_a_desired_motion_whose_batch_does_not_fit_q0_is_named(method):
    """A qd batch that does not broadcast with q0's gave "the controller failed at t = 0:
    ValueError: operands could not be broadcast ..."; now the batches, as the direct call."""
    goal = np.zeros((3, 2)) + QD
    ctrls = [
        PDGravity(KP, KV, goal),
        PD(KP, KV, goal),
        PID(KP, KV, KI, goal),
        PDPlus(KP, KV, lambda t: (goal, 0 * goal, 0 * goal)),
        PDGravity(KP, KV, goal) + control.Passive(),
    ]
    for ctrl in ctrls:
        with pytest.raises(PelicanError, match=r"batch shapes do not match: the desired motion"):
            ctrl(0.0, np.zeros((4, 2)), np.zeros((4, 2)))  # the direct call's message
        with pytest.raises(
            PelicanError,
            match=r"^batch shapes do not match: the controller's desired motion qd has batch "
            r"\(3,\), q0 and dq0 \(4,\); they must broadcast together",
        ):
            sim.simulate(ctrl, np.zeros((4, 2)), np.zeros((4, 2)), 0.01, method=method)
    # a qd batch larger than q0's: simulate runs q0's batch, and says which to give
    with pytest.raises(
        PelicanError,
        match=r"^batch shapes do not match: the controller's desired motion qd has batch "
        r"\(3,\), larger than that of q0 and dq0 \(2, 1\); .* give them the batch \(2, 3\)",
    ):
        sim.simulate(PDGravity(KP, KV, goal), np.zeros((2, 1, 2)), [0.0, 0.0], 0.01)
    # batches that broadcast to q0's still run: one qd per run, or one for all
    res = sim.simulate(PDGravity(KP, KV, goal), np.zeros((3, 2)), np.zeros((3, 2)), 0.01)
    assert res.q.shape == (11, 3, 2) and res.qd.shape == (11, 3, 2)
    res = sim.simulate(PDGravity(KP, KV, goal[:1]), np.zeros((2, 3, 2)), [0.0, 0.0], 0.01)
    assert res.q.shape == (11, 2, 3, 2)


@pytest.mark.parametrize("method", ["rk4", "euler", "dop853"])
@pytest.mark.parametrize("when", [0.5, 0.995])  # in a stage, and at the end (t_final)
def test_a_controller_that_raises_later_is_named_with_its_time(method, when):
    """Before: a ZeroDivisionError from the controller after t = 0 escaped as it was, while
    at t = 0 the same failure was a PelicanError."""

    def u(t, q, dq):
        return np.zeros(2) if t < when else 1 / 0

    with pytest.raises(PelicanError, match=r"^the controller failed at t = [\d.]+ s: "
                       r"ZeroDivisionError: division by zero$") as info:  # fmt: skip
        sim.simulate(u, [0.0, 0.0], [0.0, 0.0], 1.0, dt=0.01, method=method)
    t = float(re.search(r"t = ([\d.]+) s", str(info.value)).group(1))
    assert when <= t <= 1.0
    assert isinstance(info.value.__cause__, ZeroDivisionError)


@pytest.mark.parametrize("torques", [1.0, np.ones((1, 1)), np.ones(3)])
def test_simulate_refuses_torques_that_are_not_pairs(torques):
    # A number was spread over both joints (+1 N m each), as a controller's call refuses.
    ctrl = FunctionController(lambda t, q, dq: torques)
    with pytest.raises(PelicanError, match=r"the controller must return real torques of shape"):
        sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], 0.01)
    one = sim.simulate(
        FunctionController(lambda t, q, dq: np.ones(2)), [[0.0, 0.0]] * 3, [0.0, 0.0], 0.01
    )
    assert one.tau.shape == (11, 3, 2) and (one.tau == 1.0).all()  # one pair: the rule's


@pytest.mark.parametrize(
    "ctrl",
    [
        pytest.param(PDGravity(800.0, 60.0, [1.2, -0.4]), id="saturated-pd-gravity"),
        pytest.param(ComputedTorque(100.0, 20.0), id="computed-torque"),
    ],
)
@pytest.mark.parametrize("method", ["rk4", "dop853"])
def test_a_run_has_the_same_bits_before_and_after_the_face_compiles(ctrl, method, monkeypatch):
    """The numpy step calls the analytic face with backend="auto", which takes its compiled
    loops once a quantity's calls have cost their compile work. Those loops round as the numpy
    path does, so a run does not change when they take over (with fused multiply-adds it moved
    by up to 2e-13 rad in 2 s)."""
    pytest.importorskip("numba")
    from pelican_pin import _engine

    monkeypatch.setattr(sim, "FUSE_AT", 10**12)  # the numpy step, not the compiled passes
    q0, dq0 = [[0.3, -1.1], [-2.0, 0.5]], [[0.0, 2.0], [-1.0, 0.0]]
    with monkeypatch.context() as numpy_only:
        numpy_only.setattr(_engine, "_KERNELS", {})
        numpy_only.setattr(_engine, "COMPILE_WORK", math.inf)
        want = sim.simulate(ctrl, q0, dq0, 0.5, dt=1e-3, method=method)
    monkeypatch.setattr(_engine, "COMPILE_WORK", 0)  # every call compiles, or takes the loop
    got = sim.simulate(ctrl, q0, dq0, 0.5, dt=1e-3, method=method)
    assert {"forward_dynamics", "gravity"} <= set(_engine._KERNELS)
    for field in ("q", "dq", "tau_cmd", "tau", "work"):
        np.testing.assert_array_equal(getattr(got, field), getattr(want, field), err_msg=field)
    if isinstance(ctrl, PDGravity):
        assert sum(want.saturation.count) > 0
