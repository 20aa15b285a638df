"""simulate itself (pelican_pin.sim.closed_loop): its defaults, the records it keeps, the checks
of its arguments and of the controller at t = 0, the choice of the compiled passes, and how it
assembles a SimResult (the desired motion, the DOP853 records, the metadata).

The runs integrate at most 100 steps (the choice of the compiled passes is seen before any
step is taken): the dynamics are tested in test_sim.py, here only what simulate does with them. Numbers compared with == are exact by construction (a grid instant,
a set point copied, a count of bytes); tolerances say why where there are any.
"""

import math

import numpy as np
import pytest

from pelican_pin import PELICAN_LIMITS, PelicanError, _engine, sim
from pelican_pin.control import PD, PID, Controller, Passive, PDGravity, make_controller
from pelican_pin.sim import closed_loop

QD = np.array([math.pi / 10, math.pi / 30])


def pd_gravity():
    return PDGravity(30.0, [7.0, 3.0], QD)


# --- defaults and records ----------------------------------------------------------------------


def test_the_defaults_are_a_millisecond_step_every_step_kept_and_dop853_at_1e_12():
    """The documented defaults: dt = 1e-3 s, record_every = 1, rtol = atol = 1e-12 (DOP853),
    continuous control; the metadata of the result says them."""
    rk4 = sim.simulate(pd_gravity(), [0.0, 0.0], [0.0, 0.0], 0.01)
    assert (rk4.dt, rk4.steps, len(rk4.t), rk4.t[0], rk4.t[-1]) == (1e-3, 10, 11, 0.0, 0.01)
    assert rk4.meta == {"record_every": 1, "control_period": None}
    dop = sim.simulate(pd_gravity(), [0.0, 0.0], [0.0, 0.0], 0.01, method="dop853")
    assert dop.meta == {"record_every": 1, "control_period": None, "rtol": 1e-12, "atol": 1e-12}


@pytest.mark.parametrize(
    ("every", "kept"),
    [(3, [0, 3, 6, 9, 10]), (10, [0, 10]), (11, [0, 10])],
    ids=["every-third", "the-run-s-length", "past-the-run"],
)
def test_record_every_keeps_every_nth_step_and_the_last(every, kept):
    """Steps 0, n, 2n, ... and the last (t_final) are kept, on the time grid of the full run;
    a stride longer than the run keeps the first and the last state only."""
    full = sim.simulate(pd_gravity(), [0.0, 0.0], [0.0, 0.0], 0.01)
    some = sim.simulate(pd_gravity(), [0.0, 0.0], [0.0, 0.0], 0.01, record_every=every)
    np.testing.assert_array_equal(some.t, full.t[kept])
    np.testing.assert_array_equal(some.q, full.q[kept])  # the same run, subsampled
    assert some.steps == 10 and some.meta["record_every"] == every


def test_a_step_too_long_is_warned_of_at_the_caller_s_line():
    """The warning of sim.stability points at the call of simulate (stacklevel 2), where the
    step was chosen, not at a line inside the package."""
    with pytest.warns(RuntimeWarning, match=r"dt = 0\.012 s is too long") as seen:
        sim.simulate(make_controller("pd-gravity"), [0.0, 0.0], [0.0, 0.0], 0.1, dt=0.012)
    assert [w.filename for w in seen] == [__file__]


# --- sample and hold ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("dt", "period"),
    [(1e-3, 1e-3), (1e-3, 5e-3), (0.1, 0.3)],  # 0.3 / 0.1 = 2.9999999999999996 in floats
    ids=["one-step", "five-steps", "three-steps-up-to-rounding"],
)
def test_a_control_period_of_whole_steps_is_taken_and_recorded(dt, period):
    """Any whole number of steps is a control period, one step too; the result's metadata
    gives it as steps × dt (equal to the period up to rounding: rel 1e-15). (The arm hangs at
    rest: no step is too long for it.)"""
    res = sim.simulate(Passive(), [0.0, 0.0], [0.0, 0.0], 10 * dt, dt=dt, control_period=period)
    assert res.meta["control_period"] == pytest.approx(period, rel=1e-15, abs=0)


@pytest.mark.parametrize(
    ("period", "near"),
    [
        (5e-4, "0.001"),  # under one step: one step
        (1.5e-3, "0.001, 0.002"),
        (2.5e-3, "0.002, 0.003"),  # the steps on either side (round(2.5) is 2)
        (1.0001e-3, "0.001, 0.002"),  # 1e-4 relative off one step: not rounding
    ],
)
def test_a_control_period_between_steps_is_refused_with_the_nearest_ones(period, near):
    with pytest.raises(
        PelicanError,
        match=r"^control_period must be a whole number of steps dt = 0\.001 s \(the torque is "
        rf"held over whole steps\), got {period:g} s = {period / 1e-3:.6g} dt; use e\.g\. "
        rf"{near} s, or no control period \(continuous control\)$",
    ):
        sim.simulate(pd_gravity(), [0.0, 0.0], [0.0, 0.0], 0.1, control_period=period)


# --- the controller at t = 0 -------------------------------------------------------------------


class _Logged(PID):
    """A PID on a logged run of ``end`` seconds: asked about a later instant, it fails."""

    def __init__(self, end, qd=QD):
        self.end = end
        super().__init__(30.0, [7.0, 3.0], 70.0, lambda t: self._at(t, qd))

    def _at(self, t, qd):
        self._within(t)
        return qd, np.zeros(2), np.zeros(2)

    def _within(self, t):
        if t > self.end + 1e-12:
            raise LookupError(f"no record at t = {t:g} s")

    def evaluate(self, t, q, dq, z=None):
        self._within(t)
        return super().evaluate(t, q, dq, z)

    def state_derivative(self, t, q, dq, z):
        self._within(t)
        return super().state_derivative(t, q, dq, z)


def test_the_controller_is_asked_about_the_instants_of_the_run_only():
    """The checks before the run evaluate the controller, its state's derivative and its
    desired motion at t = 0 (where the run starts), never past t_final."""
    res = sim.simulate(_Logged(0.01), [0.0, 0.0], [0.0, 0.0], 0.01)
    assert res.z.shape == (11, 2) and res.qd.shape == (11, 2)
    with pytest.raises(PelicanError, match=r"^batch shapes do not match: .* batch \(3,\), q0 "):
        sim.simulate(_Logged(0.01, np.zeros((3, 2))), np.zeros((4, 2)), [0.0, 0.0], 0.01)


@pytest.mark.parametrize(
    ("qd", "q0", "match"),
    [
        # numpy's broadcast error in the controller, said as the batches
        (np.zeros((3, 2)), np.zeros((2, 4, 2)), r"batch \(3,\), q0 and dq0 \(2, 4\); they must"),
        (np.zeros((2, 3, 2)), np.zeros((4, 2)), r"batch \(2, 3\), q0 and dq0 \(4,\); they must"),
        # torques of a batch larger than q0's: the batch to give
        (np.zeros((3, 2)), np.zeros((4, 1, 2)), r"batch \(3,\), larger than that of q0 and dq0 "
         r"\(4, 1\); .* give them the batch \(4, 3\) \(e\.g\. np\.broadcast_to\(q0, \(4, 3, 2\)\)"),
    ],
    ids=["no-broadcast", "qd-2d-batch", "larger"],
)  # fmt: skip
def test_a_desired_motion_that_does_not_fit_the_batch_is_named_by_its_batch(qd, q0, match):
    """The batch of qd, the position (not of its velocity, one pair here), against q0's."""
    ctrl = PD(30.0, [7.0, 3.0], lambda t: (qd, np.zeros(2), np.zeros(2)))
    with pytest.raises(PelicanError, match=rf"^batch shapes do not match: .* qd has {match}"):
        sim.simulate(ctrl, q0, np.zeros_like(q0), 0.01)


class _Drifting(PID):
    """A PID whose integral's derivative has three columns at t = 0 (two afterwards)."""

    def state_derivative(self, t, q, dq, z):
        dz = super().state_derivative(t, q, dq, z)
        return np.zeros((*dz.shape[:-1], 3)) if t == 0.0 else dz


def test_a_state_derivative_of_the_wrong_shape_at_t_0_is_named_before_the_run():
    with pytest.raises(
        PelicanError,
        match=r"^the controller's state_derivative must have shape \(2,\), got \(3,\)$",
    ):
        sim.simulate(_Drifting(30.0, 7.0, 70.0, QD), [0.0, 0.0], [0.0, 0.0], 0.01)


# --- the desired motion recorded ---------------------------------------------------------------


def test_the_desired_position_is_recorded_with_time_first_against_every_batch():
    """qd[k] is the set point (the position, not the zero velocity) at t[k], shaped to
    broadcast against q: time first, the batch padded on the left (one qd a column here)."""
    alone = sim.simulate(pd_gravity(), [0.0, 0.0], [0.0, 0.0], 0.01)
    assert alone.qd.shape == (11, 2) and (alone.qd == QD).all()
    goal = np.array([[0.3, 0.1], [0.2, -0.1], [0.0, 0.5]])  # one per column of a 2 x 3 batch
    res = sim.simulate(PDGravity(30.0, [7.0, 3.0], goal), np.zeros((2, 3, 2)), [0.0, 0.0], 0.01)
    assert res.qd.shape == (11, 1, 3, 2)
    np.testing.assert_array_equal(np.broadcast_to(res.qd, res.q.shape)[4, 1], goal)


class _SetPointOnce(Controller):
    """A controller saying a desired motion at t = 0 only."""

    def evaluate(self, t, q, dq, z=None):
        return np.zeros(np.shape(q))

    def desired(self, t):
        return (QD, np.zeros(2), np.zeros(2)) if t == 0.0 else None


def test_a_desired_motion_that_stops_after_t_0_is_refused():
    with pytest.raises(
        PelicanError,
        match=r"^the controller has a desired motion at t = 0 but none at t = 0\.001$",
    ):
        sim.simulate(_SetPointOnce(), [0.0, 0.0], [0.0, 0.0], 0.01)


# --- DOP853: the records read on the dense solution --------------------------------------------


def test_dop853_records_the_torque_commanded_at_each_recorded_state():
    """τ_cmd[k] = u(t[k], q[k], q̇[k]) on a 2 x 3 batch (the controller is evaluated again on
    the recorded state: equal bits)."""
    rng = np.random.default_rng(7)
    q0, dq0 = rng.uniform(-1.0, 1.0, (2, 3, 2)), rng.uniform(-1.0, 1.0, (2, 3, 2))
    ctrl = pd_gravity()
    res = sim.simulate(ctrl, q0, dq0, 0.02, method="dop853", record_every=3)
    assert res.tau_cmd.shape == (8, 2, 3, 2)
    for k in range(len(res.t)):
        np.testing.assert_array_equal(res.tau_cmd[k], ctrl(res.t[k], res.q[k], res.dq[k]))


def _wrong_at(when, torque):
    """A law that returns ``torque`` at the instant ``when`` only: DOP853's stages miss it, only
    the records see it."""
    return lambda t, q, dq: torque if abs(t - when) < 1e-12 else np.zeros(np.shape(q))


def test_dop853_names_torques_of_the_wrong_shape_at_a_recorded_instant():
    with pytest.raises(
        PelicanError,
        match=r"^the controller returned float64 torques of shape \(4, 3, 2\) at t = 0\.05 s; "
        r"it must return real torques of shape \(3, 2\)",
    ):
        sim.simulate(
            _wrong_at(0.05, np.zeros((4, 3, 2))), np.zeros((3, 2)), [0.0, 0.0], 0.1, method="dop853"
        )


def test_dop853_names_nan_torques_at_a_recorded_instant():
    with pytest.raises(
        PelicanError, match=r"^the controller returned NaN or inf torques at t = 0\.05 s, from a"
    ):
        sim.simulate(
            _wrong_at(0.05, np.full(2, np.nan)), np.zeros((3, 2)), [0.0, 0.0], 0.1, method="dop853"
        )


_NAN, _LARGER = np.full(2, np.nan), np.zeros((4, 3, 2))


@pytest.mark.parametrize(
    ("method", "wrong", "said"),
    [
        ("dop853", _NAN, r"NaN or inf torques at t = 0\.051 s, from a finite state"),
        ("dop853", _LARGER, r"float64 torques of shape \(4, 3, 2\) at t = 0\.051 s"),
        ("rk4", _NAN, r"NaN or inf torques at t = 0\.051 s, from a finite state"),
        ("rk4", _LARGER, r"torques larger than the batch in the step from t = 0\.05 s"),
    ],
    ids=["dop853-nan", "dop853-shape", "rk4-nan", "rk4-shape"],
)
def test_wrong_torques_between_records_are_named_too(method, wrong, said):
    """DOP853 checked the records only: with record_every=2 a NaN (or a torque of the wrong
    shape) at t = 0.051 s, an instant not recorded, passed, as it never did on rk4."""
    with pytest.raises(PelicanError, match=rf"^the controller returned {said}"):
        sim.simulate(
            _wrong_at(0.051, wrong), np.zeros((3, 2)), [0.0, 0.0], 0.1, method=method,
            record_every=2,
        )  # fmt: skip


# --- memory ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("method", "need"),
    # (q, q̇, τ_cmd, τ: 8 numbers, the work: 1, PID's integral: 2) x 8 bytes x 3 states: 264
    # bytes a record, at the 3 records of rk4 and the 11 grid instants that DOP853 keeps
    # (DOP853's said "3 records", and to record fewer, which does not shrink its grid)
    [
        ("rk4", "3 records of 3 states need about 7.92e-07 GB; record fewer"),
        ("dop853", "the 11 instants of its grid of 3 states need about 2.9e-06 GB; shorten"),
    ],
)
def test_a_run_too_large_for_memory_counts_its_bytes(monkeypatch, method, need):
    def no_memory(*args, **kwargs):
        raise MemoryError  # as numpy allocating the records of a huge run

    monkeypatch.setattr(closed_loop, "run_fixed", no_memory)
    monkeypatch.setattr(closed_loop, "run_dop853", no_memory)
    with pytest.raises(PelicanError, match=rf"^the run does not fit in memory: {need}"):
        sim.simulate(
            PID(30.0, 7.0, 70.0, QD),
            np.zeros((3, 2)),
            [0.0, 0.0],
            0.01,
            method=method,
            record_every=5,
        )


# --- the choice of the compiled passes ---------------------------------------------------------


class _PathChosenError(Exception):
    """Raised in place of the integration: the path is chosen."""


@pytest.fixture
def chosen(monkeypatch):
    """The fused passes each run would take (a marker, or None for the numpy step); nothing is
    compiled nor integrated. Mutation testing runs with PELICAN_PIN_NO_COMPILE=1: unset here."""
    from pelican_pin.sim import fused

    paths, limits = [], []

    def passes(arm, lim, shape, rhs, law):
        limits.append(lim.tolist())
        return "fused"

    def run_fixed(rhs, monitor, q0, dq0, z0, grid, rec, method, hold, dt, fused, progress):
        paths.append(fused)
        raise _PathChosenError

    monkeypatch.setattr(_engine, "NO_COMPILE", False)
    monkeypatch.setattr(_engine, "COMPILE_WORK", math.inf)  # (the face's loops stay on numpy)
    monkeypatch.setattr(fused, "FusedRK4", passes)
    monkeypatch.setattr(closed_loop, "run_fixed", run_fixed)

    def run(batch, steps, **options):
        q0 = np.zeros((*batch, 2))
        with pytest.raises(_PathChosenError):
            sim.simulate(pd_gravity(), q0, q0, steps * 1e-3, **options)
        return paths.pop()

    run.limits = limits
    return run


def test_rk4_runs_from_ten_million_state_steps_take_the_compiled_passes(chosen):
    """sim's docstring: a step costs its batch plus STEP_COST = 1000 states; from FUSE_AT =
    1e7 such state-steps the run is fused: one state from 9,991 steps, 1000 from 5,000."""
    assert [chosen((), 9_990), chosen((), 9_991)] == [None, "fused"]
    assert [chosen((1000,), 4_999), chosen((1000,), 5_000)] == [None, "fused"]


def test_only_rk4_on_the_analytic_face_is_fused_with_the_limits_that_apply(chosen, monkeypatch):
    """Euler and the Pinocchio face keep the numpy step; unsaturated, the passes get infinite
    limits on both joints (saturated, the URDF's 150 / 15 N m)."""
    assert chosen((), 10_000, method="euler") is None
    assert chosen((), 10_000, face="pinocchio") is None
    assert chosen((), 10_000, saturate=False) == chosen((), 10_000) == "fused"
    assert chosen.limits == [[math.inf, math.inf], list(PELICAN_LIMITS.effort)]
    monkeypatch.setattr(_engine, "NO_COMPILE", True)  # PELICAN_PIN_NO_COMPILE=1: never
    assert chosen((), 10_000) is None
