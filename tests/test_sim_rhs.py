"""The closed loop's one right-hand side (pelican_pin.sim.rhs), which every integrator calls."""

import math

import numpy as np
import pytest

from pelican_pin import PELICAN_LIMITS, PelicanError, analytic
from pelican_pin.analytic import AnalyticFace
from pelican_pin.control import PID, PDGravity
from pelican_pin.control.base import as_controller
from pelican_pin.pin_face import PinocchioFace
from pelican_pin.sim.rhs import NonFiniteError, RightHandSide, diverged, torque_error

QD = np.array([math.pi / 10, math.pi / 30])
EFFORT = np.array(PELICAN_LIMITS.effort)


def states(rng, n=50):
    return rng.uniform(-math.pi, math.pi, (n, 2)), rng.uniform(-3.0, 3.0, (n, 2))


def test_it_is_the_state_space_form_with_the_saturated_controller(rng):
    """q̈ = M⁻¹(sat(u) - C q̇ - g), ż = q̃ for PID, and the power q̇ᵀ sat(u)."""
    q, dq = states(rng)
    z = rng.normal(size=q.shape)
    ctrl = PID(300.0, 20.0, 50.0, QD)  # strong enough to saturate at some of these states
    stage = RightHandSide(ctrl, AnalyticFace(), EFFORT)(0.3, q, dq, z)
    u = ctrl(0.3, q, dq, z)
    tau = np.clip(u, -EFFORT, EFFORT)
    assert (tau != u).any()  # the limits bite somewhere
    np.testing.assert_array_equal(stage.tau_cmd, u)
    np.testing.assert_array_equal(stage.ddq, analytic.forward_dynamics(q, dq, tau))
    np.testing.assert_array_equal(stage.dz, QD - q)
    np.testing.assert_allclose(stage.power, np.einsum("ni,ni->n", dq, tau), rtol=1e-15)
    free = RightHandSide(ctrl, AnalyticFace(), None)(0.3, q, dq, z)
    np.testing.assert_array_equal(free.ddq, analytic.forward_dynamics(q, dq, u))


def test_held_samples_replace_the_controller_and_faces_agree(rng, model):
    q, dq = states(rng, 10)
    ctrl = PDGravity(30.0, [7.0, 3.0], QD)
    rhs = RightHandSide(ctrl, AnalyticFace(), EFFORT)
    held = rhs.sample(0.0, q[:1], dq[:1], None)  # the torque of the first state, for all
    stage = rhs(0.5, q, dq, None, held)
    np.testing.assert_array_equal(stage.tau_cmd, held[0])
    assert stage.dz is None
    pin = RightHandSide(ctrl, PinocchioFace(model), EFFORT)(0.5, q, dq, None, held)
    assert np.abs(pin.ddq - stage.ddq).max() < 1e-9


def test_a_state_that_is_not_finite_raises_with_its_time():
    rhs = RightHandSide(PDGravity(30.0, [7.0, 3.0], QD), AnalyticFace(), EFFORT)
    with pytest.raises(NonFiniteError) as exc:
        rhs(0.25, np.array([np.nan, 0.0]), np.zeros(2), None)
    assert exc.value.args == (0.25,)
    message = str(diverged(0.25, "rk4", 1e-3))
    assert message.startswith("the simulation diverged at t = 0.25 s")
    assert "smaller dt (e.g. 0.0001 s" in message


def test_torques_of_the_wrong_shape_or_nan_at_a_finite_state_blame_the_controller():
    """Not numpy's broadcasting error nor the face's "tau contains NaN": the controller, at t."""
    q, dq = np.zeros((3, 2)), np.zeros((3, 2))
    for effort in (EFFORT, None):  # clipped, or given to the face as it is
        three = RightHandSide(as_controller(lambda t, q, dq: np.zeros(3)), AnalyticFace(), effort)
        with pytest.raises(PelicanError, match=r"returned float64 torques of shape \(3,\) at t = "
                           r"0\.25 s; it must return real torques of shape \(3, 2\)"):  # fmt: skip
            three(0.25, q, dq, None)
        nan = RightHandSide(as_controller(lambda t, q, dq: q * np.nan), AnalyticFace(), effort)
        with pytest.raises(PelicanError, match=r"returned NaN or inf torques at t = 0\.25 s, from "
                           "a finite state"):  # fmt: skip
            nan(0.25, q, dq, None)
        # at a state that is not finite the same NaN is divergence, for the integrator to report
        with pytest.raises(NonFiniteError):
            nan(0.25, np.full((3, 2), np.inf), dq, None)


def test_torque_error_accepts_what_broadcasts_to_the_batch_only():
    assert torque_error(0.1, np.zeros(2), (4, 2)) is None
    assert torque_error(0.1, [[1, 2]], (4, 2)) is None  # ints and lists are torques too
    too_big = torque_error(0.1, np.zeros((5, 4, 2)), (4, 2))
    assert too_big is not None and "shape (5, 4, 2) at t = 0.1 s" in str(too_big)
    ragged = torque_error(0.1, [[1.0], [1.0, 2.0]], (2,))
    assert ragged is not None and "a list that is not an array" in str(ragged)
    assert "complex128 torques" in str(torque_error(0.1, np.zeros(2, complex), (2,)))
    assert "NaN or inf" in str(torque_error(0.1, [0.0, np.inf], (2,)))


_PATHS = {  # every way a run evaluates the controller
    "rk4": {}, "euler": {"method": "euler"}, "dop853": {"method": "dop853"},
    "rk4-hold": {"control_period": 0.01}, "dop853-hold": {"method": "dop853", "control_period": 0.01},
    "fused": {"fuse": True}, "fused-hold": {"fuse": True, "control_period": 0.01},
}  # fmt: skip


def _run(ctrl, options, monkeypatch, batch=(3,)):
    from pelican_pin import sim

    options = dict(options)
    monkeypatch.setattr(sim, "FUSE_AT", 0 if options.pop("fuse", False) else 10**12)
    q0 = np.full((*batch, 2), 0.1)
    return sim.simulate(ctrl, q0, np.zeros_like(q0), 0.2, dt=1e-3, **options)


class _Wrong(PID):
    """A PID that goes wrong from t = 0.05 s on, in the way ``how`` says."""

    def __init__(self, how):
        super().__init__(15.0, 3.0, 30.0, (0.3, 0.1))
        self.how = how

    def evaluate(self, t, q, dq, z=None):
        u = super().evaluate(t, q, dq, z)
        if t < 0.05:
            return u
        if self.how == "raise":
            raise RuntimeError("sensor timeout")
        return {"scalar": np.float64(1.0), "complex": u.astype(complex)}.get(self.how, u)

    def state_derivative(self, t, q, dq, z):
        dz = super().state_derivative(t, q, dq, z)
        return np.zeros((4, 2)) if self.how == "dz" and t >= 0.05 else dz


@pytest.mark.parametrize("path", list(_PATHS))
@pytest.mark.parametrize(
    "how, message",
    [
        ("raise", r"^the controller failed at t = 0\.05\d* s: RuntimeError: sensor timeout$"),
        ("scalar", r"^the controller returned float64 torques of shape \(\) at t = 0\.05"),
        ("complex", r"(returned complex128 torques|must return real torques).* at t = 0\.05"),
        ("dz", r"^the controller's state_derivative returned shape \(4, 2\) at t = 0\.05"),
    ],
)
def test_a_controller_going_wrong_mid_run_is_named_at_its_time_on_every_path(
    path, how, message, monkeypatch
):
    """Found wrong: a scalar torque after t = 0 was spread over both joints (DOP853 returned
    τ = [1, 1]; RK4 named t_final); a controller raising under sample and hold or on the
    compiled passes escaped as its own RuntimeError; a ż of the wrong shape gave numpy's
    broadcast errors, or blamed the torques."""
    with pytest.raises(PelicanError, match=message):
        _run(_Wrong(how), _PATHS[path], monkeypatch)
