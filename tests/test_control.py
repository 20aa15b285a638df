"""The controllers (pelican_pin.control.base and .controllers): control laws, closed-loop identities,
composition, faces and input checks."""

import math

import numpy as np
import pytest

import book
from pelican_pin import PELICAN, PelicanError, analytic, sim
from pelican_pin.control import (
    PD,
    PID,
    ComputedTorque,
    GravityCompensation,
    Passive,
    PDDesiredGravity,
    PDGravity,
    PDPlus,
    base,
)

KP = np.array([[40.0, 5.0], [5.0, 30.0]])  # symmetric positive definite, not diagonal
KV = np.array([[7.0, 1.0], [1.0, 3.0]])
KI = np.array([[70.0, 0.0], [0.0, 100.0]])
QD = np.array([math.pi / 10, math.pi / 30])


def ref_5_7(t):
    """Eq. (5.7) and its derivatives, written out here from the book's constants."""
    b, c, w = np.array(book.B), np.array(book.C), np.array(book.OMEGA)
    e = math.exp(-2 * t**3)
    s, ds, dds = 1 - e, 6 * t**2 * e, (12 * t - 36 * t**4) * e
    sn, cs = np.sin(w * t), np.cos(w * t)
    qd = s * (b + c * sn)
    dqd = ds * (b + c * sn) + s * c * w * cs
    ddqd = dds * (b + c * sn) + 2 * ds * c * w * cs - s * c * w**2 * sn
    return qd, dqd, ddqd


def states(rng, n=200):
    return rng.uniform(-math.pi, math.pi, (n, 2)), rng.uniform(-3.0, 3.0, (n, 2))


# --- control laws, written out -----------------------------------------------------------------


def test_regulator_laws(rng):
    q, dq = states(rng)
    e = QD - q
    g_q, g_qd = analytic.gravity(q), analytic.gravity(QD)
    pd = e @ KP.T - dq @ KV.T
    assert np.allclose(PD(KP, KV, QD)(0.0, q, dq), pd, rtol=0, atol=1e-12)
    assert np.allclose(PDGravity(KP, KV, QD)(0.0, q, dq), pd + g_q, rtol=0, atol=1e-12)
    assert np.allclose(PDDesiredGravity(KP, KV, QD)(0.0, q, dq), pd + g_qd, rtol=0, atol=1e-12)
    z = rng.normal(size=q.shape)
    pid = PID(KP, KV, KI, QD)
    assert np.allclose(pid(0.0, q, dq, z), pd + z @ KI.T, rtol=0, atol=1e-12)
    assert np.allclose(pid(0.0, q, dq), pd, rtol=0, atol=1e-12)  # z = 0 when not given
    assert np.allclose(pid.state_derivative(0.0, q, dq, z), e, rtol=0, atol=0)
    assert Passive()(0.0, q, dq).shape == q.shape
    assert not Passive()(0.0, q, dq).any()


def test_composition_is_the_sum(rng):
    q, dq = states(rng)
    composed = PD(KP, KV, QD) + GravityCompensation()
    assert np.allclose(composed(0.0, q, dq), PDGravity(KP, KV, QD)(0.0, q, dq), atol=1e-12)
    # a stateful part keeps its state slot: [PD | PID] state is the PID's
    mix = PD(KP, KV, QD) + PID(KP, KV, KI, QD)
    assert mix.state_dim == 2
    z = rng.normal(size=q.shape)
    want = PD(KP, KV, QD)(0.0, q, dq) + PID(KP, KV, KI, QD)(0.0, q, dq, z)
    assert np.allclose(mix(0.0, q, dq, z), want, atol=1e-12)
    assert np.allclose(mix.state_derivative(0.0, q, dq, z), QD - q)
    # a plain function composes too
    plus_one = PD(KP, KV, QD) + (lambda t, q, dq: np.ones_like(q))
    assert np.allclose(plus_one(0.0, q, dq), PD(KP, KV, QD)(0.0, q, dq) + 1.0)


def test_computed_torque_linearises_the_loop(rng):
    """With τ from (ch. 10) the model's q̈ obeys q̃̈ + Kv q̃̇ + Kp q̃ = 0 exactly."""
    q, dq = states(rng)
    ct = ComputedTorque(KP, KV, ref_5_7)
    for t in (0.0, 0.37, 1.9):
        qd, dqd, ddqd = ref_5_7(t)
        ddq = analytic.forward_dynamics(q, dq, ct(t, q, dq))
        residual = (ddqd - ddq) + (dqd - dq) @ KV.T + (qd - q) @ KP.T
        # M⁻¹ of a well-conditioned 2x2 (cond < 40) on torques of ~1e2 N m: 1e-9 rad/s² is roundoff
        assert np.abs(residual).max() < 1e-9


def test_pd_plus_closed_loop(rng):
    """PD+ (ch. 11): M q̃̈ + C(q, q̇) q̃̇ + Kv q̃̇ + Kp q̃ = 0 for the model's q̈."""
    q, dq = states(rng)
    ctrl = PDPlus(KP, KV, ref_5_7)
    t = 0.8
    qd, dqd, ddqd = ref_5_7(t)
    ddq = analytic.forward_dynamics(q, dq, ctrl(t, q, dq))
    m, c = analytic.inertia(q), analytic.coriolis(q, dq)
    e, de, dde = qd - q, dqd - dq, ddqd - ddq
    residual = (
        np.einsum("nij,nj->ni", m, dde) + np.einsum("nij,nj->ni", c, de) + de @ KV.T + e @ KP.T
    )
    assert np.abs(residual).max() < 1e-10


def test_tracking_defaults_to_5_7():
    for ctrl in (ComputedTorque(KP, KV), PDPlus(KP, KV)):
        for t in (0.0, 0.5, 1.0, 3.7):
            for got, want in zip(ctrl.desired(t), ref_5_7(t)):
                assert np.allclose(got, want, rtol=0, atol=1e-12)


def test_constant_set_point_has_zero_derivatives(rng):
    q, dq = states(rng, 5)
    ct = ComputedTorque(KP, KV, QD)
    qd, dqd, ddqd = ct.desired(12.3)
    assert np.array_equal(qd, QD) and not dqd.any() and not ddqd.any()
    want = np.einsum("nij,nj->ni", analytic.inertia(q), -dq @ KV.T + (QD - q) @ KP.T)
    assert np.allclose(ct(12.3, q, dq), want + analytic.nonlinear_effects(q, dq), atol=1e-12)


def test_batched_set_points(rng):
    q, dq = states(rng, 6)
    qd = rng.uniform(-1, 1, (6, 2))
    batched = PDGravity(KP, KV, qd)(0.0, q, dq)
    one_by_one = np.array([PDGravity(KP, KV, qd[i])(0.0, q[i], dq[i]) for i in range(6)])
    assert np.allclose(batched, one_by_one, atol=1e-13)


def test_pinocchio_face_gives_the_same_torques(rng, model):
    from pelican_pin.pin_face import PinocchioFace

    q, dq = states(rng, 20)
    face = PinocchioFace(model)
    for cls in (PDGravity, PDPlus, ComputedTorque):
        a = cls(KP, KV, ref_5_7)(0.6, q, dq)
        b = cls(KP, KV, ref_5_7, face=face)(0.6, q, dq)
        assert np.abs(a - b).max() < 1e-11  # the faces agree to ~1e-14 in M, C, g
        by_name = cls(KP, KV, ref_5_7, face="pinocchio")
        assert by_name.face.name == "pinocchio"
        np.testing.assert_array_equal(by_name(0.6, q, dq), b)
    variant = PELICAN.replace(m2=3.0)
    assert not np.allclose(
        PDGravity(KP, KV, QD, face=variant)(0.0, q, dq), PDGravity(KP, KV, QD)(0.0, q, dq)
    )


def test_lyapunov_derivative_is_minus_dissipation(rng):
    """Chapter 7: along the PD + gravity loop, V̇ = q̇ᵀMq̈ + ½q̇ᵀṀq̇ - q̃ᵀKp q̇ = -q̇ᵀKv q̇."""
    q, dq = states(rng)
    ctrl = PDGravity(KP, KV, QD)
    ddq = analytic.forward_dynamics(q, dq, ctrl(0.0, q, dq))
    m, mdot = analytic.inertia(q), analytic.inertia_dot(q, dq)
    vdot = (
        np.einsum("ni,nij,nj->n", dq, m, ddq)
        + 0.5 * np.einsum("ni,nij,nj->n", dq, mdot, dq)
        - np.einsum("ni,ij,nj->n", QD - q, KP, dq)
    )
    dissipation = np.einsum("ni,ij,nj->n", dq, KV, dq)
    assert np.abs(vdot + dissipation).max() < 1e-10 * (1.0 + dissipation.max())
    # without gravity compensation V̇ picks up -q̇ᵀg(q): the proof really needs g(q)
    ddq_pd = analytic.forward_dynamics(q, dq, PD(KP, KV, QD)(0.0, q, dq))
    vdot_pd = vdot + np.einsum("ni,nij,nj->n", dq, m, ddq_pd - ddq)
    assert np.allclose(vdot_pd + dissipation, -np.einsum("ni,ni->n", dq, analytic.gravity(q)))


def test_lyapunov_function_value(rng):
    q, dq = states(rng, 7)
    ctrl = PDGravity(KP, KV, QD)
    e = QD - q
    want = 0.5 * np.einsum("ni,nij,nj->n", dq, analytic.inertia(q), dq) + 0.5 * np.einsum(
        "ni,ij,nj->n", e, KP, e
    )
    assert np.allclose(ctrl.lyapunov(0.0, q, dq), want, rtol=1e-14)


# --- bad input ---------------------------------------------------------------------------------


def test_bad_inputs():
    ctrl = PDGravity(KP, KV, QD)
    with pytest.raises(PelicanError, match=r"q must have shape \(\.\.\., 2\)"):
        ctrl(0.0, [1.0, 2.0, 3.0], [0.0, 0.0, 0.0])
    with pytest.raises(PelicanError, match="t must be a scalar"):
        ctrl([0.0, 1.0], QD, QD)
    with pytest.raises(PelicanError, match="qd must have shape"):
        PD(KP, KV, [1.0, 2.0, 3.0])
    with pytest.raises(PelicanError, match="must return a tuple"):
        ComputedTorque(KP, KV, lambda t: QD)
    with pytest.raises(PelicanError, match="failed when called at t = 0"):
        ComputedTorque(KP, KV, lambda t: 1 / 0)
    with pytest.raises(PelicanError, match="lacks"):
        PDGravity(KP, KV, QD, face=object())
    with pytest.raises(PelicanError, match="a controller must be a Controller or a callable"):
        base.as_controller(42)


@pytest.mark.parametrize(
    ("given", "match"),
    [
        # a class is callable: PDGravity(t, q, dq) built a law of kp = t = 0 ("kp must be
        # positive definite"), PID a TypeError at t = 0
        (PDGravity, r"got the class PDGravity: .*make_controller\('pd-gravity'\)$"),
        (PID, r"got the class PID: build one with its gains, PID\(\.\.\.\)"),
        (base.Controller, r"got the class Controller: .*make_controller\(name\)$"),
        ("pd-gravity", r"got str 'pd-gravity'; build one by name with .*make_controller"),
        ("lqr", r"got str 'lqr'; known controllers \(.*make_controller\): \['computed-torque'"),
    ],
)
def test_a_class_or_a_name_is_not_a_controller(given, match):
    with pytest.raises(PelicanError, match=match):
        base.as_controller(given)
    with pytest.raises(PelicanError, match=r"z must have shape \(\.\.\., 2\)"):
        PID(KP, KV, KI, QD)(0.0, QD, QD, z=[1.0])


def test_a_desired_motion_batched_in_its_derivatives_only_broadcasts():
    # qd one state, q̇d and q̈d one per run: the torque has the runs' batch shape
    n = 5
    dqd, ddqd = np.full((n, 2), 0.1), np.full((n, 2), 0.2)

    def desired(t):
        return QD, dqd, ddqd

    q, dq = np.array([0.1, 0.2]), np.zeros(2)
    e, de = QD - q, dqd - dq
    pd = PD(KP, KV, desired)(0.0, q, dq)
    assert pd.shape == (n, 2)
    np.testing.assert_allclose(pd, e @ KP.T + de @ KV.T, rtol=1e-15, atol=0)
    plus = PDPlus(KP, KV, desired)(0.0, q, dq)
    m, c, g = analytic.inertia(q), analytic.coriolis(q, dq), analytic.gravity(q)
    want = e @ KP.T + de @ KV.T + ddqd @ m.T + dqd @ c.T + g
    np.testing.assert_allclose(plus, want, rtol=1e-14, atol=1e-12)


def test_pid_without_its_state_uses_zero():
    pid, rng = PID(KP, KV, KI, QD), np.random.default_rng(9)
    q, dq = rng.uniform(-1, 1, (4, 2)), rng.uniform(-1, 1, (4, 2))
    want = (QD - q) @ KP.T + (-dq) @ KV.T
    np.testing.assert_array_equal(pid.evaluate(0.0, q, dq), pid.evaluate(0.0, q, dq, 0 * q))
    np.testing.assert_allclose(pid.evaluate(0.0, q, dq), want, rtol=1e-15, atol=0)
    np.testing.assert_array_equal(pid(0.0, q, dq), pid.evaluate(0.0, q, dq, 0 * q))


@pytest.mark.parametrize("batch", [(), (3,), (3, 4)])
def test_states_keep_the_batch_shape(batch):
    rng = np.random.default_rng(len(batch))
    q, dq = rng.uniform(-1, 1, (*batch, 2)), rng.uniform(-1, 1, (*batch, 2))
    z = np.array([0.1, -0.2])  # one integral state for the whole batch, broadcast
    pid, pd = PID(KP, KV, KI, QD), PD(KP, KV, QD)
    u = pid(0.0, q, dq, z)
    assert u.shape == (*batch, 2)
    np.testing.assert_allclose(u, (QD - q) @ KP.T - dq @ KV.T + z @ KI.T, rtol=1e-14, atol=1e-15)
    assert pd.state_derivative(0.0, q, dq, None).shape == (*batch, 0)
    assert pid.initial_state(batch).shape == (*batch, 2)
    both, mixed = pid + pid, pd + pid
    zz = np.broadcast_to(np.array([0.1, -0.2, 0.3, 0.4]), (*batch, 4))
    assert both.initial_state(batch).shape == (*batch, 4)
    assert mixed.initial_state(batch).shape == (*batch, 2)
    dz = both.state_derivative(0.0, q, dq, zz)
    assert dz.shape == (*batch, 4)
    np.testing.assert_array_equal(dz[..., :2], QD - q)
    np.testing.assert_array_equal(dz[..., 2:], QD - q)
    np.testing.assert_array_equal(mixed.state_derivative(0.0, q, dq, zz[..., :2]), QD - q)
    np.testing.assert_allclose(
        both(0.0, q, dq, zz), 2 * ((QD - q) @ KP.T - dq @ KV.T) + zz[..., :2] @ KI.T
        + zz[..., 2:] @ KI.T, rtol=1e-14, atol=1e-14,
    )  # fmt: skip


def test_the_pid_repr_names_its_three_gains():
    text = repr(PID(KP, KV, KI, QD))
    assert text == (
        "PID(kp=[[40.0, 5.0], [5.0, 30.0]], kv=[[7.0, 1.0], [1.0, 3.0]], "
        "ki=[[70.0, 0.0], [0.0, 100.0]], regulation)"
    )


# --- the controller's arm, time and batches ----------------------------------------------------


def test_tuning_checks_the_arm_of_the_controller_s_face():
    heavy = PELICAN.replace(m2=20.0, lc2=0.2)  # kg = 193 N m/rad, far above λmin(Kp) = 30
    for ctrl in (PD(30.0, 7.0, QD, face=heavy), PDDesiredGravity(30.0, 7.0, QD, face=heavy)):
        assert PD(30.0, 7.0, QD).tuning().holds  # the book's arm: kg = 23.94 < 30
        assert not ctrl.tuning().holds
        assert ctrl.tuning().rhs > 190.0
        assert ctrl.tuning(params=PELICAN).rhs == pytest.approx(book.K_G, rel=1e-3)
    pid = PID(30.0, 7.0, 70.0, QD, face=heavy)
    assert pid.tuning() == PID(30.0, 7.0, 70.0, QD).tuning(params=heavy)
    assert pid.tuning() != PID(30.0, 7.0, 70.0, QD).tuning()


def test_the_face_is_keyword_only():
    with pytest.raises(TypeError):
        PD(30.0, 7.0, QD, "analytic")
    with pytest.raises(TypeError):
        ComputedTorque(100.0, 20.0, None, "analytic")


def test_the_reference_trajectory_starts_at_t_0():
    ctrl = ComputedTorque(100.0, 20.0)
    with pytest.raises(PelicanError, match=r"t must be >= 0 s \(eq\. \(5\.7\) starts at t = 0\)"):
        ctrl(-1.0, [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(PelicanError, match="t must be >= 0 s"):
        ctrl.desired(-1e-9)
    assert np.all(ctrl(0.0, [0.0, 0.0], [0.0, 0.0]) == ctrl(0.0, [0.0, 0.0], [0.0, 0.0]))
    np.testing.assert_array_equal(PD(30.0, 7.0, QD)(-1.0, QD, [0.0, 0.0]), [0.0, 0.0])


def test_batches_that_do_not_broadcast_are_named():
    with pytest.raises(
        PelicanError, match=r"the desired motion qd has batch \(3,\), q and dq \(4,\)"
    ):
        PD(30.0, 7.0, np.zeros((3, 2)))(0.0, np.zeros((4, 2)), [0.0, 0.0])
    with pytest.raises(
        PelicanError, match=r"the controller state z has batch \(4,\), q and dq \(3,\)"
    ):
        PID(30.0, 7.0, 50.0, QD)(0.0, np.zeros((3, 2)), [0.0, 0.0], z=np.zeros((4, 2)))
    assert PD(30.0, 7.0, np.zeros((3, 1, 2)))(0.0, np.zeros((4, 2)), [0.0, 0.0]).shape == (3, 4, 2)
    assert PD(30.0, 7.0, np.zeros((3, 2)))(0.0, np.zeros((2, 3, 2)), [0.0, 0.0]).shape == (2, 3, 2)

    with pytest.raises(PelicanError, match=r"qd has batch \(3, 5\), q and dq \(2, 4\); they must"):
        PD(30.0, 7.0, np.zeros((3, 5, 2)))(0.0, np.zeros((2, 4, 2)), [0.0, 0.0])

    def batched(t):  # the positions batched, their derivatives one pair for all
        return np.zeros((3, 2)), np.zeros(2), np.zeros(2)

    with pytest.raises(PelicanError, match=r"the desired motion qd has batch \(3,\)"):
        PD(30.0, 7.0, batched)(0.0, np.zeros((4, 2)), [0.0, 0.0])


# --- the torques a direct call returns, and a desired motion checked at every call -------------

FN = base.FunctionController


@pytest.mark.parametrize(
    ("fn", "batch", "match"),
    [
        (lambda t, q, dq: None, (), r"FunctionController '<lambda>' returned None at t = 0\.5 s"),
        (lambda t, q, dq: "abc", (), r"returned 'abc' at t = 0\.5 s; it must return real torques"),
        (lambda t, q, dq: [1.0, "a"], (), r"returned \[1\.0, 'a'\] at t = 0\.5 s"),
        (lambda t, q, dq: [[1.0, 2.0], [3.0]], (), r"returned \[\[1\.0, 2\.0\], \[3\.0\]\]"),
        (lambda t, q, dq: np.ones(2, bool), (), r"returned array\(\[ True,  True\]\)"),
        (lambda t, q, dq: 1.0, (2, 3), r"returned torques of shape \(\) .* shape \(2, 3, 2\)"),
        (
            lambda t, q, dq: np.zeros(3),
            (),
            r"shape \(3,\) at t = 0\.5 s; it must return shape \(2,",
        ),
        (lambda t, q, dq: np.zeros((4, 2)), (3,), r"shape \(4, 2\) .* must return shape \(3, 2\)"),
        (lambda t, q, dq: np.zeros((3, 2)), (), r"shape \(3, 2\) .* must return shape \(2,\)"),
        (lambda t, q, dq: q * np.nan, (3,), r"'<lambda>' returned NaN or inf torques at t = 0\.5"),
        (lambda t, q, dq: np.array([np.inf, 0.0]), (), r"returned NaN or inf torques"),
    ],
)
def test_a_direct_call_checks_the_torques(fn, batch, match):
    """A function returning None gave a 0-d NaN, a scalar a 0-d array, (3,) passed through and
    a string raised numpy's ValueError: now a PelicanError naming the controller."""
    q = np.zeros((*batch, 2))
    with pytest.raises(PelicanError, match=match):
        FN(fn)(0.5, q, q)
    # in a sum too: a number added to right-shaped torques was spread over both joints
    with pytest.raises(PelicanError, match=r"the controller (FunctionController|Sum) '"):
        (fn + FN(lambda t, q, dq: np.zeros_like(q)))(0.5, q, q)  # a Sum names the bad part


def test_a_sum_s_torques_are_checked():
    q = np.zeros((2, 3, 2))
    scalar = FN(lambda t, q, dq: 1.0) + (lambda t, q, dq: 2.0)  # 0-d + 0-d: one number
    with pytest.raises(
        PelicanError, match=r"FunctionController '<lambda>' returned torques of shape \(\)"
    ):
        scalar(0.0, q, q)
    # A part's number, (N, 1) column or (N,) row was broadcast over the joints of the other's
    # right-shaped torques, and the sum passed: +1 N m on both joints, unasked.
    for part, shape in [
        (1.0, r"\(\)"),
        (np.arange(2.0)[:, None, None], r"\(2, 1, 1\)"),
        (np.ones(3), r"\(3,\)"),
    ]:
        added = PD(KP, KV, QD) + (lambda t, q, dq, part=part: part)
        with pytest.raises(
            PelicanError, match=rf"FunctionController '<lambda>' returned torques of shape {shape}"
        ):
            added(0.0, q, q)
        with pytest.raises(
            PelicanError, match=rf"FunctionController '<lambda>' returned torques of shape {shape}"
        ):
            ((lambda t, q, dq, part=part: part) + PD(KP, KV, QD))(0.0, q, q)
    pair = PD(KP, KV, QD) + (lambda t, q, dq: np.array([1.0, -1.0]))  # one pair: the rule's
    np.testing.assert_array_equal(
        pair(0.0, q, q) - PD(KP, KV, QD)(0.0, q, q), np.broadcast_to([1.0, -1.0], q.shape)
    )
    three = PD(KP, KV, QD) + (lambda t, q, dq: np.zeros(3))  # numpy's broadcast error before
    with pytest.raises(
        PelicanError, match=r"FunctionController '<lambda>' returned torques of shape \(3,\)"
    ):
        three(0.0, QD, QD)
    nan = PD(KP, KV, QD) + (lambda t, q, dq: np.full(2, np.nan))
    with pytest.raises(PelicanError, match=r"Sum 'pd\+<lambda>' returned NaN or inf torques"):
        nan(0.0, QD, QD)


def test_valid_torques_come_back_unchanged(rng):
    q, dq = states(rng, 6)
    out = np.ones((6, 2))
    assert FN(lambda t, q, dq: out)(0.0, q, dq) is out  # the same array: no copy, no cost
    ints = FN(lambda t, q, dq: np.ones(q.shape, int))(0.0, q, dq)
    assert ints.dtype == np.float64 and ints.tolist() == [[1.0, 1.0]] * 6
    # one pair for the whole batch (as simulate takes) is broadcast to the batch
    pair = FN(lambda t, q, dq: [0.5, -0.2])(0.0, q, dq)
    assert pair.shape == (6, 2) and pair.flags.writeable and (pair == [0.5, -0.2]).all()
    pd = PD(KP, KV, QD)
    np.testing.assert_array_equal(pd(0.3, q, dq), pd.evaluate(0.3, q, dq))
    # a desired motion batched beyond q extends the batch: no error
    assert PD(KP, KV, np.zeros((3, 2)))(0.0, QD, QD).shape == (3, 2)
    pid = PID(KP, KV, KI, QD)
    assert pid(0.0, QD, QD, np.zeros((4, 2))).shape == (4, 2)  # z's batch too


def _late(bad):
    def desired(t):  # fine at t = 0 (checked when the controller is built), bad from t = 1
        return (QD if t < 1.0 else bad), np.zeros(2), np.zeros(2)

    return desired


@pytest.mark.parametrize(
    ("bad", "match"),
    [
        (np.array([np.nan, 0.0]), r"the desired motion qd at t = 1\.5 s: qd contains NaN or inf"),
        (np.array([np.inf, 0.0]), r"at t = 1\.5 s: qd contains NaN or inf"),
        (np.zeros(3), r"at t = 1\.5 s: qd must have shape \(\.\.\., 2\) .* got shape \(3,\)"),
        (np.full((3, 2), 0.1), None),  # fine: a batch of set points
        ("0.1", r"at t = 1\.5 s: qd must hold real numbers"),
        (None, r"at t = 1\.5 s: qd must hold real numbers"),
    ],
)
def test_a_desired_motion_is_checked_at_every_call(bad, match):
    """qd was checked at t = 0 only: NaN later gave NaN torques, a wrong shape numpy's error."""
    for cls in (PD, PDGravity, PDDesiredGravity, PDPlus, ComputedTorque):
        ctrl = cls(KP, KV, _late(bad))
        assert np.isfinite(ctrl(0.5, QD, QD)).all()
        if match is None:
            assert ctrl(1.5, QD, QD).shape == (3, 2)
            continue
        with pytest.raises(PelicanError, match=match):
            ctrl(1.5, QD, QD)
        with pytest.raises(PelicanError, match=match):
            ctrl.desired(1.5)
    pid = PID(KP, KV, KI, _late(bad))
    if match is None:
        assert pid.state_derivative(1.5, QD, QD, None).shape == (3, 2)
    else:
        with pytest.raises(PelicanError, match=match):
            pid.state_derivative(1.5, QD, QD, None)


def test_a_desired_motion_s_tuple_and_batches_are_checked_later_too():
    def shapes(t):
        return (QD, np.zeros((3, 2)), np.zeros((4, 2))) if t > 1 else (QD, QD, QD)

    with pytest.raises(PelicanError, match=r"at t = 2 s: batch shapes do not match"):
        PD(KP, KV, shapes)(2.0, QD, QD)

    def two(t):
        return (QD, QD) if t > 1 else (QD, QD, QD)

    with pytest.raises(PelicanError, match=r"qd must return a tuple .* got tuple at t = 2 s"):
        PD(KP, KV, two)(2.0, QD, QD)


def test_a_valid_desired_motion_is_returned_as_it_was():
    from pelican_pin import trajectory

    motion = trajectory.reference(0.7)
    ctrl = ComputedTorque(KP, KV, lambda t: motion)
    assert ctrl.desired(0.7) is motion  # (a named tuple of float64 arrays)
    arrays = (QD, np.zeros(2), np.zeros(2))
    assert PD(KP, KV, lambda t: arrays).desired(3.0) is arrays
    as_lists = PD(KP, KV, lambda t: ([0.1, 0.2], [0, 0], [0, 0])).desired(1.0)  # converted
    assert [a.dtype for a in as_lists] == [np.float64] * 3 and as_lists[0].tolist() == [0.1, 0.2]
    q, dq = np.array([0.3, -0.1]), np.array([0.2, 0.0])
    np.testing.assert_array_equal(
        ComputedTorque(KP, KV, ref_5_7)(0.7, q, dq),
        ComputedTorque(KP, KV, lambda t: tuple(np.array(a) for a in ref_5_7(t)))(0.7, q, dq),
    )


def test_a_long_wrong_result_is_quoted_in_60_characters():
    from pelican_pin.control import FunctionController

    long = FunctionController(lambda t, q, dq: "x" * 100, "long")
    with pytest.raises(PelicanError) as err:
        long(0.5, [0.1, 0.2], [0.0, 0.0])
    quoted = repr("x" * 100)[:57] + "..."
    assert f"returned {quoted} at t = 0.5 s" in str(err.value) and len(quoted) == 60
    short = FunctionController(lambda t, q, dq: "x" * 58, "short")  # its repr is 60 long
    with pytest.raises(PelicanError, match="returned '" + "x" * 58 + "' at t = 0.5 s"):
        short(0.5, [0.1, 0.2], [0.0, 0.0])
    just_over = FunctionController(lambda t, q, dq: "x" * 59, "61")  # 61 long: cut to 60
    with pytest.raises(PelicanError, match="returned '" + "x" * 56 + r"\.\.\. at t = 0.5 s"):
        just_over(0.5, [0.1, 0.2], [0.0, 0.0])


def _every_controller():
    from pelican_pin.control import GravityCompensation, Passive

    return [
        PD(30.0, [7.0, 3.0], [0.3, 0.1]),
        PDGravity(30.0, [7.0, 3.0], [0.3, 0.1]),
        PDDesiredGravity(30.0, [7.0, 3.0], [0.3, 0.1]),
        PID(30.0, [7.0, 3.0], [70.0, 100.0], [0.3, 0.1]),
        ComputedTorque(100.0, 20.0),
        PDPlus(30.0, [7.0, 3.0]),
        Passive(),
        GravityCompensation(),
        PD(30.0, [7.0, 3.0], [0.3, 0.1]) + GravityCompensation(),
    ]


@pytest.mark.parametrize("ctrl", _every_controller(), ids=lambda c: type(c).__name__)
def test_a_controller_pickles_to_the_same_law_read_only(ctrl):
    """Its desired motion was a closure (desired_motion.<locals>.const): no controller with a
    set point or the reference could be sent to a worker process."""
    import pickle

    twin = pickle.loads(pickle.dumps(ctrl))
    rng = np.random.default_rng(2)
    q, dq = rng.uniform(-2, 2, (2, 5, 2))
    z = None if ctrl.state_dim == 0 else rng.uniform(-1, 1, (5, ctrl.state_dim))
    for t in (0.0, 1.3):
        np.testing.assert_array_equal(twin.evaluate(t, q, dq, z), ctrl.evaluate(t, q, dq, z))
    frozen = [v for v in vars(twin).values() if isinstance(v, np.ndarray)]
    assert all(not a.flags.writeable for a in frozen)
    goal = twin.desired(0.0)
    if getattr(ctrl, "regulation", False):
        assert not goal[0].flags.writeable  # a set point stays read-only


def test_a_stateless_controller_refuses_a_state():
    # z given to PD was ignored: the caller believed it mattered.
    with pytest.raises(
        PelicanError, match=r"the controller PD 'pd' has no state \(state_dim = 0\), got z"
    ):
        PD(KP, KV, QD)(0.0, QD, QD, [1.0, 1.0])
    assert PD(KP, KV, QD)(0.0, QD, QD, None).shape == (2,)


def _built():
    """One of each controller whose law reads copies of its gains and model."""
    from pelican_pin.control import GravityCompensation

    return [
        PD(KP, KV, QD),
        PDGravity(KP, KV, QD),
        PDDesiredGravity(KP, KV, QD),
        PID(KP, KV, KI, QD),
        PDPlus(KP, KV),
        ComputedTorque(KP, KV),
        GravityCompensation(),
    ]


def test_a_built_controller_s_gains_and_model_are_fixed():
    """`c.kp = ...` was accepted: the torque kept the old gains while repr(), tuning() and the
    run's record showed the new ones; a new face changed the compiled runs only."""
    import copy
    import pickle

    from pelican_pin import PelicanParams
    from pelican_pin.face import as_face

    other = as_face(PelicanParams(m2=3.0))
    q, dq = np.array([0.3, -0.2]), np.array([0.1, 0.4])
    for c in _built():
        before = c(0.5, q, dq)
        names = [n for n in ("kp", "kv", "ki", "face") if hasattr(c, n)]
        for name in names:
            value = other if name == "face" else 100.0 * np.eye(2)
            with pytest.raises(
                PelicanError,
                match=rf"^{type(c).__name__}\.{name} is fixed once the controller is built",
            ):
                setattr(c, name, value)
        assert np.array_equal(c(0.5, q, dq), before)
        for twin in (pickle.loads(pickle.dumps(c)), copy.deepcopy(c)):
            assert np.array_equal(twin(0.5, q, dq), before)
            with pytest.raises(PelicanError, match="is fixed once the controller is built"):
                twin.face = other


def test_a_fixed_attribute_cannot_be_deleted_and_set_again():
    """`del c.kp; c.kp = 100 I` passed the guard: tuning() then said "100 > 23.93 holds" of a
    law still running Kp = 1."""
    c = PD(1.0, 5.0, QD)
    for name in ("kp", "face", "_gains"):
        with pytest.raises(PelicanError, match=rf"^PD\.{name} is fixed once the controller"):
            delattr(c, name)
    assert c.kp[0, 0] == 1.0 and c._gains[0] == 1.0


def test_a_subclass_may_set_fixed_names_while_it_is_built():
    """The guard froze a name at its first assignment, part way through __init__: a subclass
    setting face (or its own gravity) around super().__init__ was refused."""
    from pelican_pin import PelicanParams
    from pelican_pin.face import as_face

    heavy = as_face(PelicanParams(m2=3.0))

    class Other(PDGravity):
        def __init__(self, kp, kv, qd):
            self.face = None
            super().__init__(kp, kv, qd)
            self._gravity = heavy.gravity  # another gravity model, plugged in

    c = Other(KP, KV, QD)
    q = np.array([0.3, -0.2])
    want = PDGravity(KP, KV, QD, face=heavy.params)(0.0, q, np.zeros(2))
    np.testing.assert_allclose(c(0.0, q, np.zeros(2)), want, rtol=1e-14)
    with pytest.raises(PelicanError, match=r"^Other\._gravity is fixed once the controller"):
        c._gravity = heavy.gravity


def test_a_subclass_keeps_attributes_of_its_own():
    class Counting(PID):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.calls = 0

        def evaluate(self, t, q, dq, z=None):
            self.calls += 1
            return super().evaluate(t, q, dq, z)

    c = Counting(KP, KV, KI, QD)
    c(0.0, QD, QD)
    c(0.1, QD, QD)
    assert c.calls == 2


@pytest.mark.parametrize(
    "t, message",
    [
        (math.nan, r"^t must be a finite number"),
        (math.inf, r"^t must be a finite number"),
        (np.array([0.1, 0.2]), r"^t must be a scalar time \(the whole batch shares it\)"),
        ("1", r"^t must hold real numbers"),
    ],
)
def test_desired_checks_its_time(t, message):
    """PDPlus(...).desired(nan) gave a NaN motion (and numpy's warnings), an array numpy's
    "truth value ... is ambiguous", a string a TypeError."""
    for c in (PDPlus(KP, KV), PD(KP, KV, QD), PD(KP, KV, lambda s: (QD, QD, QD))):
        with pytest.raises(PelicanError, match=message):
            c.desired(t)
    from pelican_pin import trajectory

    got = PDPlus(KP, KV).desired(np.float64(0.83))
    assert all(np.array_equal(a, b) for a, b in zip(got, trajectory.reference(0.83)))


def test_lyapunov_refuses_batches_that_do_not_broadcast():
    c = PDGravity(KP, KV, np.zeros((4, 2)))
    with pytest.raises(PelicanError, match=r"^batch shapes do not match: the desired motion qd "):
        c.lyapunov(0.0, np.zeros((3, 2)), np.ones((3, 2)))
    assert c.lyapunov(0.0, np.zeros((4, 2)), np.ones((4, 2))).shape == (4,)
    assert c.lyapunov(0.0, np.zeros((3, 1, 2)), np.ones((3, 1, 2))).shape == (3, 4)  # broadcast


@pytest.mark.parametrize("make", [
    lambda qd: PD(KP, KV, qd), lambda qd: PDGravity(KP, KV, qd),
    lambda qd: PDDesiredGravity(KP, KV, qd), lambda qd: PID(KP, KV, KI, qd),
])  # fmt: skip
def test_a_regulator_needs_its_set_point(make):
    """PD(kp, kv, None) followed (5.7) while make_controller("pd") and the command line went
    to the set point: a regulator now asks for its qd, and (5.7) is asked for by name."""
    from pelican_pin import trajectory

    with pytest.raises(PelicanError, match=r"needs its desired position qd: a set point"):
        make(None)
    tracking = make(trajectory.reference)
    assert not tracking.regulation
    assert np.array_equal(tracking.desired(1.0)[0], trajectory.reference(1.0)[0])
    assert make(QD).regulation


def test_a_law_s_repr_names_a_model_other_than_table_5_1():
    """A saved run's ``controller`` says which arm the law compensated (a model error shows)."""
    heavy = PELICAN.replace(m2=3.0, l1=0.3)
    text = repr(ComputedTorque(100.0, 20.0, face=heavy))
    assert text.endswith(
        ", tracking, model l1 = 0.3 (Table 5.1: 0.26), m2 = 3 (Table 5.1: 2.0458))"
    )
    assert repr(PDGravity(KP, KV, QD)).endswith(", regulation)")  # the book's arm: no note
    assert "model" not in repr(PD(KP, KV, QD))  # no model at all
    run = sim.simulate(PDPlus(KP, KV, face=heavy), [0.0, 0.0], [0.0, 0.0], 0.01, params=heavy)
    assert "model l1 = 0.3" in run.controller
    near = repr(PDPlus(KP, KV, face=PELICAN.replace(m2=2.0458001)))  # every digit that differs
    assert near.endswith(", model m2 = 2.0458001 (Table 5.1: 2.0458))")
