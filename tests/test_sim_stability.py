"""The check of the fixed step before a run (pelican_pin.sim.stability): decaying modes that the
step would make grow are said, with the longest step that keeps them."""

import math
import re
import warnings

import numpy as np
import pytest

from pelican_pin import analytic, sim
from pelican_pin.cli import main
from pelican_pin.control import FunctionController, Passive, PDGravity, make_controller
from pelican_pin.sim.rhs import RightHandSide
from pelican_pin.sim.stability import amplification, step_warning

#: Where RK4's stability region crosses the negative real axis: |R(-x)| = 1.
RK4_REAL_LIMIT = 2.785293563405282


def test_amplification_is_rk4_s_stability_function():
    z = np.array([0.0, -1.0, -RK4_REAL_LIMIT, -3.0, 0.5j])
    rk4 = 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    np.testing.assert_allclose(amplification(z), np.abs(rk4), rtol=1e-15)
    assert amplification(np.array(-RK4_REAL_LIMIT)) == pytest.approx(1.0, abs=1e-12)


def _semi_implicit_euler_step(a, b, h):
    """One step of ``q̇ += h q̈; q += h q̇`` on ``q̈ = -A q - B q̇``, as a matrix on ``[q, q̇]``."""
    i = np.eye(2)
    return np.block([[i - h * h * a, h * (i - h * b)], [-h * a, i - h * b]])


def test_euler_growth_is_the_semi_implicit_step_s_spectral_radius():
    # Its 'euler' is semi-implicit (q̇ first, then q with the new q̇): judged by explicit
    # Euler's |1 + λ dt| the check missed a PD + g(q) run at 7.2 ms that ended 5e-3 rad off
    # (no warning) and warned of lightly damped gains that converge to 1e-13
    from pelican_pin.sim.stability import euler_growth

    rng = np.random.default_rng(3)
    for _ in range(20):
        a, b = rng.uniform(0, 400, (2, 2)), rng.uniform(0, 40, (2, 2))
        h = rng.uniform(1e-4, 2e-2)
        jac = np.block([[np.zeros((2, 2)), np.eye(2)], [-a, -b]])
        want = np.abs(np.linalg.eigvals(_semi_implicit_euler_step(a, b, h))).max()
        assert euler_growth(jac[None], h)[0] == pytest.approx(want, rel=1e-12)
    # with a controller state z (PID's integral, k = 6): q += h q̇_new, q̇ and z explicit
    for _ in range(20):
        jac = np.zeros((6, 6))
        jac[:2, 2:4] = np.eye(2)
        jac[2:] = rng.uniform(-50, 50, (4, 6))
        h = rng.uniform(1e-4, 2e-2)
        step = np.eye(6) + h * jac
        step[:2] = np.eye(6)[:2] + h * (jac[2:4] * h + np.eye(6)[2:4])  # q + h (q̇ + h q̈)
        want = np.abs(np.linalg.eigvals(step)).max()
        assert euler_growth(jac[None], h)[0] == pytest.approx(want, rel=1e-12)


def _fastest_pd_gravity_mode(kp, kv):
    """PD + g(q) at rest at q = 0: gravity cancels and C q̇ is quadratic in q̇, so the loop
    linearises to ẍ = -M(0)⁻¹ (Kp x + Kv ẋ); its fastest decaying mode, by hand."""
    m = analytic.inertia(np.zeros(2))
    a = np.block(
        [[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(m, kp), -np.linalg.solve(m, kv)]]
    )
    lam = np.linalg.eigvals(a)
    return lam[np.argmax(np.abs(lam))]


def _rhs(ctrl):
    return RightHandSide(ctrl, analytic.AnalyticFace(), None)


def test_the_longest_stable_step_is_the_fastest_mode_s():
    kp, kv = np.diag([30.0, 30.0]), np.diag([7.0, 3.0])
    ctrl = PDGravity(kp, kv, [math.pi / 10, math.pi / 30])
    lam = _fastest_pd_gravity_mode(kp, kv)
    assert abs(lam.imag) < 1e-9 * abs(lam)  # an overdamped elbow: a real mode, -266.8 1/s
    bound = RK4_REAL_LIMIT / abs(lam.real)
    zero = np.zeros(2)
    assert step_warning(_rhs(ctrl), zero, zero, None, 0.99 * bound, "rk4") is None
    text = step_warning(_rhs(ctrl), zero, zero, None, 1.05 * bound, "rk4")
    assert text is not None and "method 'rk4'" in text
    said = float(re.search(r"Steps below (\S+) s keep", text).group(1))
    assert said == pytest.approx(bound, rel=1e-3)  # (4 digits printed)
    assert f"λ = {lam.real:.4g} 1/s that decays" in text


def test_the_longest_stable_euler_step_is_the_semi_implicit_step_s():
    kp, kv = np.diag([30.0, 30.0]), np.diag([7.0, 3.0])
    m = analytic.inertia(np.zeros(2))
    a, b = np.linalg.solve(m, kp), np.linalg.solve(m, kv)  # the loop at rest at q = 0, by hand
    steps = np.linspace(1e-3, 1e-2, 9001)
    radius = [np.abs(np.linalg.eigvals(_semi_implicit_euler_step(a, b, h))).max() for h in steps]
    bound = steps[np.argmax(np.array(radius) > 1.0 + 1e-6)]  # 7.0 ms (explicit Euler: 7.5)
    assert 6.9e-3 < bound < 7.1e-3
    ctrl = PDGravity(kp, kv, [math.pi / 10, math.pi / 30])
    zero = np.zeros(2)
    assert step_warning(_rhs(ctrl), zero, zero, None, 0.99 * bound, "euler") is None
    text = step_warning(_rhs(ctrl), zero, zero, None, 1.03 * bound, "euler")
    assert text is not None and "too long for method 'euler'" in text
    said = float(re.search(r"Steps below (\S+) s keep", text).group(1))
    assert said == pytest.approx(bound, rel=2e-3)
    # lightly damped gains: semi-implicit Euler keeps them (explicit Euler's |1 + λ dt| > 1)
    light = PDGravity(np.diag([300.0, 30.0]), np.diag([1.0, 0.1]), [0.3, 0.1])
    for dt in (4e-3, 8e-3):
        assert step_warning(_rhs(light), zero, zero, None, dt, "euler") is None


@pytest.mark.parametrize("method", ["rk4", "euler"])
def test_undamped_and_unstable_modes_are_left_alone(method):
    # A free swing has undamped modes (Euler's known drift, not a step too long); an
    # upright start has a growing mode, which no step makes decay, also where a step grows it
    # by less than 0.1 % (5e-5 s: λ dt = 3e-4).
    for q0 in ([0.0, 0.0], [math.pi, 0.0]):
        for dt in (0.05, 5e-5):
            start = np.array(q0)
            assert step_warning(_rhs(Passive()), start, np.zeros(2), None, dt, method) is None


def test_a_controller_state_is_part_of_the_loop():
    # PID: the integral adds two modes; the check runs on the augmented state (k = 6).
    pid = make_controller("pid")
    z0 = pid.initial_state(())
    zero = np.zeros(2)
    assert step_warning(_rhs(pid), zero, zero, z0, 1e-3, "rk4") is None
    assert "too long for method 'rk4'" in step_warning(_rhs(pid), zero, zero, z0, 0.02, "rk4")


def test_a_batch_is_checked_state_by_state():
    # One state of the batch starts where the loop is fast (a stiff arm there): the batch warns.
    ctrl = PDGravity(np.diag([30.0, 30.0]), np.diag([7.0, 3.0]), [0.3, 0.1])
    q0 = np.zeros((5, 2))
    dq0 = np.zeros((5, 2))
    assert step_warning(_rhs(ctrl), q0, dq0, None, 1e-3, "rk4") is None
    assert step_warning(_rhs(ctrl), q0, dq0, None, 0.012, "rk4") is not None


def test_simulate_warns_before_a_run_its_step_would_spoil():
    # dt = 12 ms ended 0.04 rad off the set point, "converged", with nothing said.
    ctrl = make_controller("pd-gravity")
    with pytest.warns(RuntimeWarning, match=r"dt = 0\.012 s is too long for method 'rk4'"):
        sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], 0.1, dt=0.012)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # none at the default step, nor where it does not apply
        sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], 0.1)
        sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], 0.1, dt=0.012, method="dop853")
        sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], 0.12, dt=0.012, control_period=0.012)


def test_the_command_line_says_it_as_a_warning_line(capsys):
    assert main(["simulate", "--dt", "0.012", "--t-final", "0.12"]) == 0
    err = capsys.readouterr().err
    assert err.startswith(
        "pelican-pin simulate: warning: dt = 0.012 s is too long for method 'rk4'"
    )
    assert "Traceback" not in err and "RuntimeWarning" not in err


def _gain_law(kp, kv):
    """``τ = g(q) - Kp(t, q) q - Kv(q) q̇``, gains as functions of (t, q): a loop whose speed is
    set state by state (and time by time) for the tests below."""

    def law(t, q, dq):
        return analytic.gravity(q) - kp(t, q)[..., None] * q - kv(q)[..., None] * dq

    return FunctionController(law)


def test_the_loop_is_linearised_at_t_0():
    # Gains that grow with time: stiff at t = 1 s, gentle at t = 0, where the run starts.
    ctrl = _gain_law(lambda t, q: 30.0 + 1e7 * t + 0 * q[..., 0], lambda q: 5.0 + 0 * q[..., 0])
    zero = np.zeros(2)
    assert step_warning(_rhs(ctrl), zero, zero, None, 1e-3, "rk4") is None


def test_every_state_of_a_small_batch_is_linearised_and_a_batch_of_any_rank():
    # One state of five, index 3, sits where the loop is stiff (Kv = 500 N m s/rad: a mode
    # near -1400 1/s, past RK4 at 5 ms); the other four are the default PD's (fine at 5 ms).
    stiff = lambda q: q[..., 0] > 1.0  # noqa: E731
    ctrl = _gain_law(lambda t, q: 30.0 + 0 * q[..., 0], lambda q: np.where(stiff(q), 500.0, 3.0))
    q0 = np.zeros((5, 2))
    q0[3, 0] = 2.0
    zero = np.zeros((5, 2))
    assert step_warning(_rhs(ctrl), np.zeros((5, 2)), zero, None, 5e-3, "rk4") is None
    assert step_warning(_rhs(ctrl), q0, zero, None, 5e-3, "rk4") is not None
    # a (2, 3) batch: the same verdicts, state by state
    pd = PDGravity(np.diag([30.0, 30.0]), np.diag([7.0, 3.0]), [0.3, 0.1])
    assert (
        step_warning(_rhs(pd), np.zeros((2, 3, 2)), np.zeros((2, 3, 2)), None, 1e-3, "rk4") is None
    )
    assert step_warning(_rhs(pd), np.zeros((2, 3, 2)), np.zeros((2, 3, 2)), None, 0.012, "rk4")


def test_a_free_swing_away_from_rest_is_left_alone():
    # Linearised away from rest, a free swing has modes of real part about ±1e-4 1/s, which
    # semi-implicit Euler scales by 1 to about 1e-7 past the loop's own growth: the method's
    # drift, not a step too long (the check allows 1e-6 a step).
    swing = (np.array([0.7, -0.7]), np.array([3.0, 2.9]))
    assert step_warning(_rhs(Passive()), *swing, None, 1e-2, "euler") is None
    for dt in (1e-3, 1e-2):
        assert (
            step_warning(
                _rhs(Passive()), np.array([1.0, 0.5]), np.array([0.5, -0.3]), None, dt, "euler"
            )
            is None
        )


def test_the_mode_named_is_the_one_the_step_spoils_most():
    # At 50 ms several modes grow; the message names the fastest, whose |R| is the largest.
    kp, kv = np.diag([30.0, 30.0]), np.diag([7.0, 3.0])
    lam = _fastest_pd_gravity_mode(kp, kv)
    text = step_warning(
        _rhs(PDGravity(kp, kv, [0.3, 0.1])), np.zeros(2), np.zeros(2), None, 0.05, "rk4"
    )
    assert f"λ = {lam.real:.4g} 1/s that decays" in text
    factor = float(re.search(r"multiplies by (\S+);", text).group(1))
    assert factor == pytest.approx(float(amplification(np.array(lam * 0.05))), rel=1e-2)


def test_an_oscillating_mode_is_named_as_a_complex_number():
    # Light damping: the fast mode is a decaying oscillation, -Kv/2M ± i √(Kp/M - ...).
    ctrl = PDGravity(np.diag([30.0, 4e4]), np.diag([7.0, 30.0]), [0.3, 0.1])
    text = step_warning(_rhs(ctrl), np.zeros(2), np.zeros(2), None, 0.01, "rk4")
    assert re.search(r"λ = -[\d.e+]+[+-][\d.e+]+j 1/s that decays", text), text
