"""The controllers by name (pelican_pin.control.registry), as the command line builds them."""

import math

import numpy as np
import pytest

from pelican_pin import PelicanError, control
from pelican_pin.control import PID, Passive, registry

QD = np.array([math.pi / 10, math.pi / 30])


def test_make_controller():
    assert set(registry.CONTROLLERS) == {
        "passive", "pd", "pd-gravity", "pd-desired-gravity", "pid", "pd-plus", "computed-torque",
    }  # fmt: skip
    for name in registry.CONTROLLERS:
        ctrl = control.make_controller(name, qd=QD)
        assert ctrl.name == name
    assert np.array_equal(control.make_controller("pd", kp=50.0, qd=QD).kp, 50.0 * np.eye(2))
    assert isinstance(control.make_controller("pid", qd=QD), PID)
    with pytest.raises(PelicanError, match="unknown controller 'lqr'; known controllers: passive"):
        control.make_controller("lqr")
    with pytest.raises(PelicanError, match="takes no ki gain"):
        control.make_controller("pd", ki=1.0, qd=QD)


def test_passive_takes_no_gains():
    for gain in ("kp", "kv", "ki"):
        with pytest.raises(PelicanError, match=f"controller 'passive' takes no {gain} gain"):
            control.make_controller("passive", **{gain: 3.0})
    assert isinstance(control.make_controller("passive", qd=QD), Passive)


@pytest.mark.parametrize("bad", [["pd"], {}, ("pd",), 3, None, b"pd"])
def test_a_name_that_is_not_a_string_is_refused_with_the_names(bad):
    # a list or a dict used to raise TypeError: unhashable type
    with pytest.raises(PelicanError, match="the controller name must be a string, got") as err:
        control.make_controller(bad)
    assert "known controllers: passive, pd, pd-gravity" in str(err.value)
