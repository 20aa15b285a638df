"""PelicanParams (Table 5.1) and JointLimits: the values, validation and variants."""

import dataclasses
import math

import pytest

import book
from pelican_pin import PELICAN, PELICAN_LIMITS, JointLimits, PelicanError, PelicanParams


def test_pelican_is_table_5_1():
    assert PELICAN.as_dict() == book.TABLE_5_1


def test_params_are_frozen_and_hashable():
    with pytest.raises(dataclasses.FrozenInstanceError):
        PELICAN.m1 = 1.0  # type: ignore[misc]
    assert hash(PELICAN) == hash(PelicanParams())
    assert PelicanParams() == PELICAN


def test_replace_builds_a_validated_variant():
    v = PELICAN.replace(m2=3.0)
    assert v.m2 == 3.0
    assert {k: x for k, x in v.as_dict().items() if k != "m2"} == {
        k: x for k, x in PELICAN.as_dict().items() if k != "m2"
    }
    with pytest.raises(PelicanError, match="unknown PelicanParams field"):
        PELICAN.replace(mass=3.0)
    with pytest.raises(PelicanError, match="m2 must be > 0"):
        PELICAN.replace(m2=-1.0)


def test_integers_are_accepted_as_floats():
    p = PelicanParams(m1=7)
    assert isinstance(p.m1, float) and p.m1 == 7.0


@pytest.mark.parametrize("name", ["l1", "l2", "lc1", "lc2", "m1", "m2", "I1", "I2"])
@pytest.mark.parametrize("value", [0.0, -0.1])
def test_non_positive_values_are_rejected(name, value):
    with pytest.raises(PelicanError, match=rf"PelicanParams\.{name} must be > 0"):
        PelicanParams(**{name: value})


@pytest.mark.parametrize("name", ["l1", "m2", "I1", "g"])
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_values_are_rejected(name, value):
    with pytest.raises(PelicanError, match=rf"PelicanParams\.{name} must be finite"):
        PelicanParams(**{name: value})


@pytest.mark.parametrize("value", ["0.26", None, True, [0.26], complex(1, 0)])
def test_non_numbers_are_rejected(value):
    with pytest.raises(PelicanError, match="must be a real number"):
        PelicanParams(l1=value)


def test_negative_gravity_is_rejected_zero_allowed():
    assert PelicanParams(g=0.0).g == 0.0
    with pytest.raises(PelicanError, match="g must be >= 0"):
        PelicanParams(g=-9.81)


@pytest.mark.parametrize(("lc", "link"), [("lc1", "l1"), ("lc2", "l2")])
def test_centre_of_mass_beyond_link_is_rejected(lc, link):
    with pytest.raises(PelicanError, match=rf"{lc} = .* beyond the end of its link \({link}"):
        PelicanParams(**{lc: 0.3})
    PelicanParams(**{lc: 0.26})  # at the very end is physical


def test_pelican_error_is_a_value_error():
    assert issubclass(PelicanError, ValueError)


def test_joint_limits_defaults():
    assert PELICAN_LIMITS.effort == book.TAU_MAX
    assert PELICAN_LIMITS.velocity == (2 * math.pi, 2 * math.pi)
    assert PELICAN_LIMITS.lower == (-math.pi, -math.pi)
    assert PELICAN_LIMITS.upper == (math.pi, math.pi)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"effort": (150.0,)}, "effort must be two finite numbers"),
        ({"effort": (0.0, 15.0)}, "must be > 0"),
        ({"velocity": (1.0, math.nan)}, "velocity must be two finite numbers"),
        ({"lower": (1.0, -1.0), "upper": (0.0, 1.0)}, "lower must be < upper"),
    ],
)
def test_joint_limits_validation(kwargs, message):
    with pytest.raises(PelicanError, match=message):
        JointLimits(**kwargs)
