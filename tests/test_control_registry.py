"""The controllers by name (pelican_pin.control.registry), as the command line builds them."""

import math
import re

import numpy as np
import pytest

from pelican_pin import PelicanError, PelicanParams, control, trajectory
from pelican_pin.control import PID, GravityCompensation, Passive, registry
from pelican_pin.params import PELICAN

QD = np.array([math.pi / 10, math.pi / 30])


def test_make_controller():
    assert set(registry.CONTROLLERS) == {
        "passive", "pd", "pd-gravity", "pd-desired-gravity", "pid", "pd-plus", "computed-torque",
        "gravity",
    }  # fmt: skip
    for name in registry.CONTROLLERS:
        ctrl = control.make_controller(name, qd=QD if registry.takes_motion(name) else None)
        assert ctrl.name == name
    assert np.array_equal(control.make_controller("pd", kp=50.0, qd=QD).kp, 50.0 * np.eye(2))
    assert isinstance(control.make_controller("pid", qd=QD), PID)
    with pytest.raises(PelicanError, match="unknown controller 'lqr'; known controllers: passive"):
        control.make_controller("lqr")
    with pytest.raises(PelicanError, match="takes no ki gain"):
        control.make_controller("pd", ki=1.0, qd=QD)


@pytest.mark.parametrize(
    ("name", "reason"),
    [("passive", "it applies no torque"), ("gravity", "it applies the model's gravity g(q) only")],
)
def test_the_fixed_laws_take_no_gains_and_no_desired_motion(name, reason):
    # A set point given to the zero torque or to gravity compensation was accepted and unused:
    # the user believed the arm would go there.
    for gain in ("kp", "kv", "ki"):
        with pytest.raises(
            PelicanError, match=rf"controller '{name}' takes no {gain} gain \({re.escape(reason)}\)"
        ):
            control.make_controller(name, **{gain: 3.0})
    with pytest.raises(
        PelicanError,
        match=rf"controller '{name}' takes no desired motion qd \({re.escape(reason)}\)",
    ):
        control.make_controller(name, qd=QD)
    assert not registry.takes_motion(name)
    assert all(
        registry.takes_motion(n) for n in registry.CONTROLLERS if n not in ("passive", "gravity")
    )


def test_gravity_by_name_is_gravity_compensation_on_its_face():
    assert isinstance(control.make_controller("passive"), Passive)
    arm = PelicanParams(l1=0.5)
    ctrl = control.make_controller("gravity", face=arm)
    assert isinstance(ctrl, GravityCompensation)
    q = np.array([0.3, -1.2])
    np.testing.assert_array_equal(
        ctrl(0.0, q, np.zeros(2)), control.GravityCompensation(face=arm)(0.0, q, np.zeros(2))
    )
    assert not np.allclose(
        ctrl(0.0, q, np.zeros(2)), control.GravityCompensation(face=PELICAN)(0.0, q, np.zeros(2))
    )


@pytest.mark.parametrize("bad", [["pd"], {}, ("pd",), 3, None, b"pd"])
def test_a_name_that_is_not_a_string_is_refused_with_the_names(bad):
    # a list or a dict used to raise TypeError: unhashable type
    with pytest.raises(PelicanError, match="the controller name must be a string, got") as err:
        control.make_controller(bad)
    assert "known controllers: passive, pd, pd-gravity" in str(err.value)


def test_a_regulator_by_name_goes_to_the_command_line_s_set_point():
    # make_controller("pd") followed (5.7) while `simulate --controller pd` went to the set point.
    assert (math.pi / 10, math.pi / 30) == registry.DEFAULT_SET_POINT
    for name in ("pd", "pd-gravity", "pd-desired-gravity", "pid"):
        ctrl = control.make_controller(name)
        assert ctrl.regulation
        for t in (0.0, 3.0):
            qd, dqd, ddqd = ctrl.desired(t)
            np.testing.assert_array_equal(qd, [math.pi / 10, math.pi / 30])
            assert not dqd.any() and not ddqd.any()
    for name in ("pd-plus", "computed-torque"):
        ctrl = control.make_controller(name)
        assert not ctrl.regulation
        np.testing.assert_array_equal(ctrl.desired(2.0)[0], trajectory.reference(2.0).q)


def test_the_reference_function_is_the_reference_desired_motion():
    # qd=trajectory.reference is (5.7) itself: the same motion as None, not a checked callable.
    for name in ("pd", "pd-plus"):
        given = control.make_controller(name, qd=trajectory.reference)
        assert not given.regulation
        assert type(given._desired).__name__ == "_Reference"
        for t in (0.0, 0.7, 4.0):
            for a, b in zip(given.desired(t), trajectory.reference(t)):
                np.testing.assert_array_equal(a, b)


def test_a_misspelt_face_is_refused_for_passive_too():
    with pytest.raises(PelicanError, match=r"got 'pinochio' \(did you mean 'pinocchio'\?\)"):
        control.make_controller("passive", face="pinochio")


@pytest.mark.parametrize("name", ["pd", "pd-desired-gravity", "pid"])
def test_the_default_gains_meet_the_kp_condition_they_are_chosen_for(name):
    """Kp = diag(30, 30) > kg = 23.94 (Table 5.2), for each regulator with a tuning check."""
    check = control.make_controller(name).tuning()
    first = check.kp if name == "pid" else check
    assert first.holds and first.lhs == 30.0 and first.rhs == pytest.approx(23.93, abs=0.01)
    if name == "pid":  # the book's example gains: chapter 9's Kv condition, sufficient only,
        assert not check.kv.holds and check.kv.rhs > 700.0  # asks for Kv > 782 (noted)
