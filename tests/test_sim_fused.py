"""The compiled passes of large analytic RK4 runs (pelican_pin.sim.fused, pelican_pin._rk4).

``sim.FUSE_AT`` is the threshold in state-steps: 0 sends every RK4 run on the analytic face
through the compiled passes, 10**12 none. Both paths must give the same numbers as the numpy
step. The reference runs on the analytic face's numpy path (its compiled loops, used once a
quantity has been compiled in this process, give the same bits: tests/test_sim.py).
"""

import math

import numpy as np
import pytest
from sim_support import LONG_STEPS

from pelican_pin import PelicanError, _engine, analytic, sim
from pelican_pin.control import PD, PID, ComputedTorque, PDDesiredGravity, PDGravity, PDPlus

LIMITS = np.array([150.0, 15.0])  # the effort limits of Table 5.1 (N m)


@pytest.fixture(autouse=True)
def numpy_step(monkeypatch):
    """The numpy step as the reference: no compiled loop of the analytic face is used (its
    calls never reach the work that compiles; PELICAN_PIN_NO_COMPILE would also keep the
    simulator off the compiled passes these tests are about)."""
    monkeypatch.setattr(_engine, "_KERNELS", {})
    monkeypatch.setattr(_engine, "COMPILE_WORK", math.inf)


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
    pytest.param(lambda t, q, dq: np.array([0.5, -0.2]), True, id="one-torque-for-the-batch"),
    pytest.param(
        PDGravity(30.0, [7.0, 3.0], np.array([[0.3, 0.1], [0.2, -0.1], [0.0, 0.5]])),
        True,
        id="one-set-point-per-run",
    ),
]


@pytest.mark.parametrize(("ctrl", "bitwise"), FUSED_CONTROLLERS)
def test_compiled_passes_give_the_numbers_of_the_numpy_step(ctrl, bitwise, monkeypatch):
    """Large runs evaluate the controller's law (_laws.py) and the dynamics in compiled passes;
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


@LONG_STEPS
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


@pytest.mark.parametrize("period", [None, 5e-3], ids=["continuous", "sample-and-hold"])
@pytest.mark.parametrize(
    ("wrong", "when", "match"),
    [
        (np.zeros(3), 0.01, r"returned float64 torques of shape \(3,\) at t = 0\.01 s"),
        (
            np.zeros((4, 3, 2)),
            0.01,
            r"returned float64 torques of shape \(4, 3, 2\) at t = 0\.01 s",
        ),
        (np.full(2, np.nan), 0.01, r"returned NaN or inf torques at t = 0\.01 s, from a finite"),
        # only at the middle stages of the step from 0.01 s (none under sample and hold)
        (np.full(2, np.inf), 0.0105, r"returned NaN or inf torques at t = 0\.0105 s, from a"),
    ],
    ids=["three", "larger", "nan", "inf-mid-step"],
)
def test_compiled_passes_name_a_controller_going_wrong(wrong, when, match, period, monkeypatch):
    """A Python controller between the passes: its wrong torques are its error, with the time
    of the stage, as on the numpy step; the passes' numbers are unchanged (above)."""

    def late(t, q, dq):
        return wrong if abs(t - when) < 1e-9 or (when == 0.01 and t >= when) else np.zeros(2)

    monkeypatch.setattr(sim, "FUSE_AT", 0)
    run = (late, np.zeros((3, 2)), np.zeros((3, 2)), 0.05)
    if period and when == 0.0105:  # never sampled there
        assert np.array_equal(sim.simulate(*run, control_period=period).q, np.zeros((51, 3, 2)))
        return
    with pytest.raises(PelicanError, match=match):
        sim.simulate(*run, control_period=period)


@pytest.mark.parametrize("checks_its_input", [False, True], ids=["plain", "validating"])
@LONG_STEPS
def test_compiled_passes_still_report_a_diverging_python_controller(checks_its_input, monkeypatch):
    """NaN torques from a state that blew up, or a controller refusing that state, are
    divergence at the time the numpy step gives, not the controller's fault nor bad input."""

    def stiff(t, q, dq):
        u = 1e6 * (0.3 - q) - 1e3 * dq
        return u + analytic.gravity(q) if checks_its_input else u  # gravity() refuses NaN

    times = []
    for fuse in (0, 10**12):
        monkeypatch.setattr(sim, "FUSE_AT", fuse)
        with pytest.raises(PelicanError, match="the simulation diverged at t = ") as exc:
            sim.simulate(stiff, [0.0, 0.0], [0.0, 0.0], 5.0, dt=0.2, saturate=False)
        assert "controller returned" not in str(exc.value)
        assert "contains NaN or inf" not in str(exc.value)
        times.append(str(exc.value).split(" s ")[0])
    # the first step already throws |q̇| past MAX_SPEED (1e6 rad/s); the NaN came a step later
    assert times[0] == times[1] == "the simulation diverged at t = 0.2"


def test_compiled_passes_with_sample_and_hold(monkeypatch):
    ctrl = PDGravity(30.0, [7.0, 3.0], [0.3, 0.1])
    monkeypatch.setattr(sim, "FUSE_AT", 0)
    got = sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], 0.3, control_period=5e-3)
    monkeypatch.setattr(sim, "FUSE_AT", 10**12)
    want = sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], 0.3, control_period=5e-3)
    np.testing.assert_array_equal(got.q, want.q)


def test_the_pinocchio_face_and_euler_never_take_the_compiled_passes(monkeypatch):
    """Only RK4 on the analytic face is fused: the others give their own numbers unchanged."""
    ctrl = PDGravity(30.0, [7.0, 3.0], [0.3, 0.1])
    runs = {}
    for fuse in (0, 10**12):
        monkeypatch.setattr(sim, "FUSE_AT", fuse)
        runs[fuse] = [
            sim.simulate(ctrl, [0.1, 0.0], [0.0, 0.0], 0.05, face="pinocchio").q,
            sim.simulate(ctrl, [0.1, 0.0], [0.0, 0.0], 0.05, method="euler").q,
        ]
    for a, b in zip(runs[0], runs[10**12]):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("fuse", [0, 10**12], ids=["compiled", "numpy"])
@LONG_STEPS
def test_a_run_blowing_up_while_finite_is_reported_as_diverged(monkeypatch, fuse):
    # dt = 0.05 s against a closed loop of 100 rad/s: |q̇| reaches ~1e11 rad/s, still finite
    monkeypatch.setattr(sim, "FUSE_AT", fuse)
    ctrl = ComputedTorque(kp=1e4, kv=200.0)
    with pytest.raises(
        PelicanError, match=r"diverged at t = 0\.3 s .*joint speed passed 1e\+06 rad/s"
    ):
        sim.simulate(ctrl, np.zeros((2, 2)), [0.0, 0.0], 0.5, dt=0.05, saturate=False)
    fine = sim.simulate(ctrl, np.zeros((2, 2)), [0.0, 0.0], 0.5, dt=1e-3, saturate=False)
    assert np.abs(fine.dq).max() < 10.0  # the same loop at a step it can take


def test_no_compile_keeps_every_run_on_numpy(monkeypatch):
    """PELICAN_PIN_NO_COMPILE=1 kept the analytic face on numpy, but a large RK4 run still
    compiled its passes (and, where numba could not cache, failed)."""
    from pelican_pin import _engine
    from pelican_pin.sim import fused

    def must_not_fuse(*args, **kwargs):
        raise AssertionError("compiled passes built under PELICAN_PIN_NO_COMPILE=1")

    monkeypatch.setattr(sim, "FUSE_AT", 0)
    monkeypatch.setattr(_engine, "NO_COMPILE", True)
    monkeypatch.setattr(fused, "FusedRK4", must_not_fuse)
    ctrl = PDGravity(30.0, [7.0, 3.0], [0.3, 0.1])
    run = sim.simulate(ctrl, [0.1, 0.0], [0.0, 0.0], 0.05)
    monkeypatch.setattr(_engine, "NO_COMPILE", False)
    monkeypatch.setattr(sim, "FUSE_AT", 10**12)
    np.testing.assert_array_equal(run.q, sim.simulate(ctrl, [0.1, 0.0], [0.0, 0.0], 0.05).q)


def test_the_threshold_counts_each_step_s_fixed_cost(monkeypatch):
    """A run is fused once ``(batch + STEP_COST) × steps`` reaches ``FUSE_AT``: one state over
    999 s (999,000 state-steps, under the threshold of batch × steps) stayed on numpy at 4.5
    times the passes' time (benchmarks/bench_fuse.py measures both)."""
    from pelican_pin.sim import fused

    # the numpy step's fixed cost is worth about 1000 states (bench_fuse.py: 1071 measured);
    # 1e7 is about 4 s of numpy steps at the first fused run of any batch size
    assert (sim.STEP_COST, sim.FUSE_AT) == (1000, 10_000_000)
    built = []

    def spy(arm, limits, shape, rhs, law):  # records the choice; None runs the numpy step
        built.append(shape)

    monkeypatch.setattr(_engine, "NO_COMPILE", False)  # (as mutation testing runs the suite)
    monkeypatch.setattr(fused, "FusedRK4", spy)
    ctrl = PDGravity(30.0, [7.0, 3.0], [0.3, 0.1])
    monkeypatch.setattr(sim, "STEP_COST", 7)
    monkeypatch.setattr(sim, "FUSE_AT", (1 + 7) * 40)  # one state: fused from 40 steps
    for steps, shape in [(39, (2,)), (40, (2,)), (19, (9, 2)), (20, (9, 2))]:  # 9 + 7 = 16
        sim.simulate(ctrl, np.zeros(shape), np.zeros(shape), steps * 1e-3)
    assert built == [(2,), (9, 2)]  # 40 steps of one state, 20 of nine: (9 + 7) × 20 = 320


class _AntiWindupPID(PID):
    """A PID whose integral stops at |z| = 0.01 rad s (its own state_derivative)."""

    def state_derivative(self, t, q, dq, z):
        return np.where(np.abs(z) >= 0.01, 0.0, super().state_derivative(t, q, dq, z))


class _BiasedPDGravity(PDGravity):
    """PD + g(q) plus 2 N m at the shoulder (its own evaluate)."""

    def evaluate(self, t, q, dq, z=None):
        return super().evaluate(t, q, dq, z) + np.array([2.0, 0.0])


_PER_RUN = np.linspace(-1, 1, 8).reshape(4, 2)  # one desired (velocity) a run of 4


class _Renamed(PDGravity):
    name = "renamed"  # computes what PDGravity does: still compiled


@pytest.mark.parametrize(
    "ctrl",
    [
        pytest.param(_AntiWindupPID(30.0, 7.0, 70.0, (0.3, 0.1)), id="own-state-derivative"),
        pytest.param(_BiasedPDGravity(30.0, 7.0, (0.3, 0.1)), id="own-evaluate"),
        pytest.param(
            PD(30.0, 7.0, lambda t: (np.zeros(2), _PER_RUN, np.zeros(2))), id="q̇d-per-run"
        ),
        pytest.param(
            PD(30.0, 7.0, lambda t: (_PER_RUN, np.zeros(2), np.zeros(2))), id="qd-per-run"
        ),
        pytest.param(
            PID(15.0, 3.0, 30.0, (0.3, 0.1)) + PID(15.0, 4.0, 40.0, (0.3, 0.1)), id="state-4"
        ),
    ],
)
def test_what_the_compiled_law_does_not_compute_runs_in_python(ctrl, monkeypatch):
    """Found wrong: a subclass's own evaluate or state_derivative was replaced by the base
    law on large runs (the anti-windup integral ended at 0.054, not 0.01; q 0.08 rad off); qd
    of one shape and q̇d of another were read with qd's stride (every run got run 0's q̇d, or
    the pass read past the end of q̇d); a state of 4 numbers a run was taken for divergence."""
    from pelican_pin.sim.fused import compiled_law

    q0, dq0 = np.zeros((4, 2)), np.zeros((4, 2))
    monkeypatch.setattr(sim, "FUSE_AT", 10**12)
    want = sim.simulate(ctrl, q0, dq0, 0.3)
    monkeypatch.setattr(sim, "FUSE_AT", 0)
    got = sim.simulate(ctrl, q0, dq0, 0.3)
    for name in ("q", "dq", "z", "tau_cmd"):
        if getattr(want, name) is not None:
            np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=name)
    assert compiled_law(ctrl, (4,)) is None
    assert compiled_law(_Renamed(30.0, 7.0, (0.3, 0.1)), (4,)) is not None
    from pelican_pin import _laws
    from pelican_pin.control.controllers import _PDBase

    class OwnLaw(_PDBase):  # a law of its own on the package's base: not the package's
        law = staticmethod(_laws.pd)

    assert compiled_law(OwnLaw(30.0, 7.0, (0.3, 0.1)), (4,)) is None


def test_a_law_is_one_compiled_loop_for_the_three_stages(monkeypatch):
    """The stage of RK4 (first, middle, last) is an argument of one loop per law, where there
    were three loops, each compiled (under half the compile time: benchmarks/bench_fuse.py).
    The loop refuses a stage it does not know, and arrays not of the batch's size."""
    from pelican_pin import AnalyticFace, _laws, _rk4
    from pelican_pin.sim.fused import arm_vector

    monkeypatch.setattr(sim, "FUSE_AT", 0)
    sim.simulate(PDGravity(30.0, [7.0, 3.0], [0.3, 0.1]), np.zeros((3, 2)), np.zeros((3, 2)), 0.01)
    # one loop per law and stride of the desired motion (2: one set point per run, above)
    assert {key for key in _rk4._KERNELS if key[0] == "pd_gravity"} <= {
        ("pd_gravity", 0),
        ("pd_gravity", 2),
    }
    assert ("pd_gravity", 0) in _rk4._KERNELS
    loop = _rk4.stage(_laws.pd_gravity)
    assert len(loop.signatures) == 1

    # held at rest where PD + g(q) with zero gains commands g(q): τ = g(q), q̈ = 0
    k, q = arm_vector(AnalyticFace()), np.array([0.3, -0.2])
    zero = [np.zeros(2) for _ in range(5)]
    ins = [k, k, np.zeros(12), q, zero[0], zero[1], zero[2], q, zero[3], zero[4], LIMITS]
    sums = [np.zeros(1) for _ in range(7)]
    state = [q, np.zeros(2), np.zeros(1), np.zeros(2), *sums, np.empty(2), np.empty(1)]
    outs = [np.empty(2), np.empty(2), np.empty(1), np.empty(2), np.empty(2)]
    for mode in (0, 1, 2):
        outs[-1][:] = np.nan
        assert loop(mode, *ins, 0.5, 1.0, *state, *outs) == 0
        np.testing.assert_array_equal(outs[-1], analytic.gravity(q))
        np.testing.assert_array_equal(outs[0], q)  # q + c q̇, q̇ = 0
        assert np.abs(state[-2]).max() < 1e-12  # q̈: the rounding of g(q) against g(q)
    for mode in (3, -1):
        assert loop(mode, *ins, 0.5, 1.0, *state, *outs) == 2
    short = [*state[:-2], np.zeros(4), state[-1]]  # q̈ of two states for a batch of one
    assert loop(0, *ins, 0.5, 1.0, *short, *outs) == 2
