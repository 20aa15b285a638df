"""Closed-loop simulation (pelican_pin.sim): energy, the book's stability results, saturation.

Each closed-loop test checks a statement of the theory (chapters 6-10 of the book, on the
Pelican of chapter 5), not merely that a run finishes. Seeds are fixed; tolerances are stated.
"""

import itertools
import math
import re
import sys

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import fsolve

import book
import pelican_pin._io
from pelican_pin import PELICAN, PelicanError, analytic, control, sim
from pelican_pin.cli import main
from pelican_pin.control import PD, PID, ComputedTorque, PDDesiredGravity, PDGravity, PDPlus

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


# --- backends and methods agree ----------------------------------------------------------------


def test_backends_agree(rng):
    q0 = rng.uniform(-math.pi, math.pi, (5, 2))
    dq0 = rng.uniform(-2.0, 2.0, (5, 2))
    ctrl = PDGravity(KP, KV, QD)
    a = sim.simulate(ctrl, q0, dq0, 1.0, backend="analytic")
    p = sim.simulate(ctrl, q0, dq0, 1.0, backend="pinocchio")
    # the two forward dynamics agree to ~1e-14 per call; 1000 steps of a (mildly chaotic)
    # arm amplify that by at most e^(λ·1 s) with λ ≈ 2 /s: 1e-10 is ample
    assert np.abs(a.q - p.q).max() < 1e-10
    assert np.abs(a.dq - p.dq).max() < 1e-9
    assert p.backend == "pinocchio" and a.backend == "analytic"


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
    assert control.pd_desired_gravity_tuning(KP).holds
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


@pytest.mark.parametrize("backend", ["analytic", "pinocchio"])
def test_computed_torque_error_follows_the_linear_loop(backend):
    """Chapter 10: on (5.7) the error obeys ë + Kv ė + Kp e = 0: e(t) = expm(A t) e(0)."""
    kp, kv = np.array([[100.0, 10.0], [10.0, 60.0]]), np.array([[20.0, 0.0], [0.0, 12.0]])
    q0, dq0 = np.array([0.15, -0.2]), np.array([0.3, 0.5])
    res = sim.simulate(ComputedTorque(kp, kv, ref_5_7), q0, dq0, 2.0, backend=backend)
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


def test_no_saturation_reported_when_within_limits(rng):
    q0, dq0 = near_set_point(rng, 3)
    res = sim.simulate(PDGravity(KP, KV, QD), q0, dq0, 0.5)
    assert not res.saturation.bit and res.saturation.count == (0, 0)
    assert "never reached" in str(res.saturation)


# --- results -----------------------------------------------------------------------------------


def test_result_is_frozen_and_round_trips(tmp_path, rng):
    q0, dq0 = near_set_point(rng, 2)
    res = sim.simulate(PID(KP, KV, KI, QD), q0, dq0, 0.1)
    with pytest.raises(ValueError):
        res.q[0, 0, 0] = 1.0
    with pytest.raises(AttributeError):
        res.dt = 2.0
    path = res.save_npz(tmp_path / "run.npz")
    back = sim.SimResult.load_npz(path)
    for name in ("t", "q", "dq", "tau_cmd", "tau", "z", "qd"):
        assert np.array_equal(getattr(back, name), getattr(res, name))
    assert back.params == PELICAN and back.saturation.count == res.saturation.count
    assert back.controller == res.controller and back.method == "rk4"
    with np.load(path) as data:
        assert np.allclose(data["energy"], sim.energy(res))


# --- bad input ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"method": "rk45"}, "unknown method 'rk45'; known methods: rk4, euler, dop853"),
        ({"backend": "mujoco"}, "unknown backend 'mujoco'; known backends: analytic, pinocchio"),
        ({"dt": 0.0}, "dt must be a number > 0"),
        ({"dt": -1e-3}, "dt must be a number > 0"),
        ({"t_final": 0.0}, "t_final must be a number > 0"),
        ({"t_final": math.inf}, "t_final contains NaN or inf"),
        ({"q0": [0.0, 0.0, 0.0]}, r"q0 must have shape \(\.\.\., 2\)"),
        ({"q0": np.zeros((3, 2)), "dq0": np.zeros((4, 2))}, "batch shapes do not match"),
        ({"record_every": 0}, "record_every must be an integer >= 1"),
        ({"params": "pelican"}, "params must be a PelicanParams"),
        ({"controller": 3}, "a controller must be a Controller or a callable"),
        ({"model": object()}, "model= is used by backend='pinocchio' only"),
        ({"backend": "pinocchio", "model": object()}, "model must be a pinocchio.Model"),
        ({"controller": lambda t, q, dq: np.zeros(3)}, r"controller must return real torques"),
        ({"controller": lambda t, q, dq: q * np.nan}, "returned NaN or inf"),
    ],
)
def test_bad_input(kwargs, match):
    args = {"controller": PDGravity(KP, KV, QD), "q0": [0.0, 0.0], "dq0": [0.0, 0.0]}
    args.update(kwargs)
    args.setdefault("t_final", 0.1)
    with pytest.raises(PelicanError, match=match):
        sim.simulate(**args)


def test_divergence_is_an_error_not_nan():
    stiff = PD(1e6, 1.0, QD)  # explicit Euler at 10 ms cannot follow a 1e6 N m/rad spring
    with pytest.raises(PelicanError, match="the simulation diverged"):
        sim.simulate(stiff, [0.0, 0.0], [0.0, 0.0], 5.0, dt=1e-2, method="euler", saturate=False)


def test_energy_needs_a_result():
    with pytest.raises(PelicanError, match="expected a SimResult"):
        sim.energy({"q": 1})


# --- command line ------------------------------------------------------------------------------


def test_cli_unknown_controller(capsys):
    assert main(["simulate", "--controller", "lqr"]) == 2
    err = capsys.readouterr().err
    assert "unknown controller 'lqr'" in err and "computed-torque" in err and "pd-gravity" in err


def test_cli_bad_gain(capsys):
    assert main(["simulate", "--controller", "pd", "--kp", "1", "2", "3"]) == 2
    assert "--kp takes 1 or 2 numbers" in capsys.readouterr().err
    assert main(["simulate", "--controller", "pd", "--kp", "-1"]) == 2
    assert "kp must be positive definite" in capsys.readouterr().err
    assert main(["simulate", "--dt", "0"]) == 2


def test_cli_run_writes_npz_and_plot(tmp_path, capsys):
    out, fig = tmp_path / "run.npz", tmp_path / "run.png"
    code = main(
        ["simulate", "--controller", "computed-torque", "--reference", "--t", "0.5",
         "--q0", "0.1", "0", "--out", str(out), "--plot", str(fig)]
    )  # fmt: skip
    assert code == 0
    text = capsys.readouterr().out
    assert "ComputedTorque" in text and "never reached" in text
    res = sim.SimResult.load_npz(out)
    assert res.q.shape == (501, 2) and np.abs(res.error[-1]).max() < 1e-2
    assert fig.stat().st_size > 10_000 and fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_regulator_default_set_point_and_saturation(capsys):
    code = main(["simulate", "--controller", "pd-gravity", "--qd", "1.5", "1.0", "--t", "0.2"])
    assert code == 0
    assert "clipped" in capsys.readouterr().out


# --- divergence: a too-large step says so, when, and what to do ---------------------------------


def diverged_at(message):
    """The time in "the simulation diverged at t = ... s", as a float."""
    found = re.search(r"the simulation diverged at t = ([0-9.e+-]+) s", message)
    assert found, message
    return float(found.group(1))


@pytest.mark.parametrize("backend", ["analytic", "pinocchio"])
@pytest.mark.parametrize("method", ["rk4", "euler"])
def test_a_too_large_step_is_reported_as_divergence(method, backend):
    ctrl, dt = PD(KP, KV, QD), 0.2  # the elbow's closed-loop pole (~ -330 /s) needs dt < ~8 ms
    with pytest.raises(PelicanError) as exc:
        sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], 5.0, dt=dt, method=method, backend=backend)
    message = str(exc.value)
    assert "dt = 0.2 s is too large" in message and "smaller dt (e.g. 0.02 s" in message
    assert "contains NaN or inf" not in message  # not blamed on the input
    t = diverged_at(message)
    # the reported time is the first grid instant whose state is not finite
    assert t > dt
    before = sim.simulate(
        ctrl, [0.0, 0.0], [0.0, 0.0], t - dt, dt=dt, method=method, backend=backend
    )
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


def test_cli_too_large_step_says_diverged(capsys):
    assert main(["simulate", "--controller", "pd", "--dt", "0.2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pelican-pin simulate: error: the simulation diverged at t = ")
    assert "use a smaller dt" in err and "--dt" in err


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


@pytest.mark.parametrize(
    ("period", "match"),
    [
        (0.0, "control_period must be a number > 0"),
        (-1e-3, "control_period must be a number > 0"),
        (math.nan, "control_period contains NaN or inf"),
        ("fast", "control_period must hold real numbers"),
        (1.5e-3, r"whole number of steps dt = 0.001 s.*use e.g. 0.001, 0.002 s"),
        (5e-4, "whole number of steps dt = 0.001 s"),
    ],
    ids=repr,
)
def test_bad_control_periods(period, match):
    with pytest.raises(PelicanError, match=match):
        sim.simulate(PDGravity(KP, KV, QD), [0.0, 0.0], [0.0, 0.0], 0.1, control_period=period)


def test_cli_control_period(capsys, tmp_path):
    out = tmp_path / "run.npz"
    code = main(["simulate", "--t", "0.1", "--control-period", "0.005", "--out", str(out)])
    assert code == 0
    assert "control: sample and hold every 0.005 s (5 steps)" in capsys.readouterr().out
    assert sim.SimResult.load_npz(out).meta["control_period"] == pytest.approx(5e-3)
    assert main(["simulate", "--t", "0.1"]) == 0
    assert "control: continuous" in capsys.readouterr().out
    assert main(["simulate", "--t", "0.1", "--control-period", "0.0015"]) == 2
    assert "whole number of steps" in capsys.readouterr().err


# --- outputs and extras are checked before the simulation -------------------------------------------


def no_simulation(*args, **kwargs):
    raise AssertionError("the simulation ran before the outputs were checked")


def test_cli_plot_without_matplotlib_fails_before_simulating(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # as if not installed
    monkeypatch.setattr(sim, "simulate", no_simulation)
    fig = tmp_path / "run.png"
    assert main(["simulate", "--t", "20", "--plot", str(fig)]) == 2
    err = capsys.readouterr().err
    assert "needs matplotlib" in err and "pip install 'pelican-pin[plot]'" in err
    assert not fig.exists()


@pytest.mark.parametrize("option", ["--out", "--plot"])
def test_cli_outputs_into_a_missing_folder_fail_before_simulating(
    monkeypatch, tmp_path, capsys, option
):
    monkeypatch.setattr(sim, "simulate", no_simulation)
    name = "run.npz" if option == "--out" else "run.png"
    assert main(["simulate", option, str(tmp_path / "missing" / name)]) == 2
    err = capsys.readouterr().err
    assert "does not exist" in err and "missing" in err


def test_cli_plot_suffix_is_checked_before_simulating(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(sim, "simulate", no_simulation)
    assert main(["simulate", "--plot", str(tmp_path / "run.bmp")]) == 2
    assert "must end in one of .png, .pdf, .svg" in capsys.readouterr().err


def interrupt_writes(monkeypatch):
    """Make every atomic write stop half-way (after the data, before the rename)."""

    def interrupted(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(pelican_pin._io.os, "fsync", interrupted)


def test_save_npz_is_atomic_and_checks_its_folder(tmp_path, rng):
    q0, dq0 = near_set_point(rng, 1)
    res = sim.simulate(PDGravity(KP, KV, QD), q0, dq0, 0.05)
    with pytest.raises(PelicanError, match="does not exist"):
        res.save_npz(tmp_path / "missing" / "run.npz")
    path = tmp_path / "run.npz"
    path.write_bytes(b"previous run")
    with pytest.MonkeyPatch.context() as mp:
        interrupt_writes(mp)
        with pytest.raises(KeyboardInterrupt):
            res.save_npz(path)
    assert path.read_bytes() == b"previous run"  # the old file, not half of the new one
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"]  # no temporary left
    res.save_npz(path)
    assert np.array_equal(sim.SimResult.load_npz(path).q, res.q)


def test_cli_simulate_params(capsys):
    assert main(["simulate", "--t", "0.05", "--params", "m2=3.0"]) == 0
    assert "arm: Table 5.1 with m2 = 3" in capsys.readouterr().out
    assert main(["simulate", "--t", "0.05", "--params", "mass=3.0"]) == 2
    assert "unknown parameter 'mass'" in capsys.readouterr().err


# --- the compiled passes of large analytic RK4 runs ----------------------------------------------

FUSED_CONTROLLERS = [
    pytest.param(PD(30.0, [7.0, 3.0], [0.3, 0.1]), True, id="pd"),
    pytest.param(PDGravity(30.0, [7.0, 3.0], [0.3, 0.1]), True, id="pd-gravity"),
    pytest.param(PDDesiredGravity(30.0, [7.0, 3.0], [0.3, 0.1]), True, id="pd-desired-gravity"),
    pytest.param(PID(30.0, [7.0, 3.0], 5.0, [0.3, 0.1]), True, id="pid"),
    pytest.param(PDPlus(100.0, 20.0), False, id="pd-plus"),
    pytest.param(ComputedTorque(100.0, 20.0), False, id="computed-torque"),
    pytest.param(
        PDGravity([[30.0, 2.0], [2.0, 30.0]], [7.0, 3.0], [0.3, 0.1]), False, id="coupled"
    ),
    pytest.param(lambda t, q, dq: -5.0 * dq, True, id="a-plain-callable"),
    pytest.param(
        PDGravity(30.0, [7.0, 3.0], np.array([[0.3, 0.1], [0.2, -0.1], [0.0, 0.5]])),
        True,
        id="one-set-point-per-run",
    ),
]


@pytest.mark.parametrize(("ctrl", "bitwise"), FUSED_CONTROLLERS)
def test_compiled_passes_give_the_numbers_of_the_numpy_step(ctrl, bitwise, monkeypatch):
    """Large runs evaluate the controller's law (laws.py) and the dynamics in compiled passes;
    a plain callable runs in Python between them. The same arithmetic in the same order: equal
    bits for the PD family, a few ulps where the law sums M q̈d + C q̇ + g in another order than
    the numpy controller (matrix products)."""
    rng = np.random.default_rng(4)
    q0, dq0 = rng.uniform(-1, 1, (3, 2)), rng.uniform(-1, 1, (3, 2))
    monkeypatch.setattr(sim, "FUSE_AT", 10**12)
    want = sim.simulate(ctrl, q0, dq0, 0.5, dt=1e-3)
    monkeypatch.setattr(sim, "FUSE_AT", 0)
    got = sim.simulate(ctrl, q0, dq0, 0.5, dt=1e-3)
    for name in ("q", "dq", "work", "tau_cmd", "tau"):
        a, b = getattr(got, name), getattr(want, name)
        if bitwise:
            np.testing.assert_array_equal(a, b, err_msg=name)
        else:  # rounding of a few ulps, grown by the closed loop over 500 steps
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12, err_msg=name)
    if want.z is not None:
        np.testing.assert_array_equal(got.z, want.z)
    same_saturation(got.saturation, want.saturation)


def same_saturation(a, b):
    assert (a.limits, a.applied, a.count) == (b.limits, b.applied, b.count)
    np.testing.assert_array_equal(a.first_time, b.first_time)
    np.testing.assert_array_equal(a.runs, b.runs)


def test_compiled_passes_report_divergence_and_saturation(monkeypatch):
    monkeypatch.setattr(sim, "FUSE_AT", 0)
    with pytest.raises(PelicanError, match="the simulation diverged at t = "):
        sim.simulate(PD(30.0, [7.0, 3.0], [0.3, 0.1]), [0.0, 0.0], [0.0, 0.0], 5.0, dt=0.2)
    strong = PDGravity(3000.0, 50.0, [2.0, 1.0])  # asks for more than 150 / 15 N m at first
    got = sim.simulate(strong, [0.0, 0.0], [0.0, 0.0], 0.2)
    monkeypatch.setattr(sim, "FUSE_AT", 10**12)
    want = sim.simulate(strong, [0.0, 0.0], [0.0, 0.0], 0.2)
    assert got.saturation.count[0] > 0
    same_saturation(got.saturation, want.saturation)
    np.testing.assert_array_equal(got.tau, want.tau)
    assert np.abs(got.tau[..., 0]).max() == 150.0


def test_compiled_passes_with_sample_and_hold(monkeypatch):
    ctrl = PDGravity(30.0, [7.0, 3.0], [0.3, 0.1])
    monkeypatch.setattr(sim, "FUSE_AT", 0)
    got = sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], 0.3, control_period=5e-3)
    monkeypatch.setattr(sim, "FUSE_AT", 10**12)
    want = sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], 0.3, control_period=5e-3)
    np.testing.assert_array_equal(got.q, want.q)
