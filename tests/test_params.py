"""PelicanParams (Table 5.1) and JointLimits: the values, validation and variants."""

import dataclasses
import math

import numpy as np
import pytest

import book
from pelican_pin import PELICAN, PELICAN_LIMITS, JointLimits, PelicanError, PelicanParams
from pelican_pin.params import parse_params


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


# --- parse_params: the one parser of --params -------------------------------------------------


def test_parse_params_pairs_mapping_and_passthrough():
    assert parse_params(None) is PELICAN
    assert parse_params("m2=3.0") == PELICAN.replace(m2=3.0)
    assert parse_params("m2=3 l1=0.3") == PELICAN.replace(m2=3.0, l1=0.3)
    assert parse_params(["m2=3,lc1=0.05", "l1=0.06"]) == PELICAN.replace(m2=3.0, lc1=0.05, l1=0.06)
    assert parse_params({"I2": 0.02}) == PELICAN.replace(I2=0.02)
    variant = PELICAN.replace(g=0.0)
    assert parse_params(variant) is variant
    assert parse_params("m1=7", base=variant) == variant.replace(m1=7.0)
    assert PelicanParams.from_mapping({"m2": 3}) == PELICAN.replace(m2=3.0)


def test_parse_params_files(tmp_path):
    (tmp_path / "arm.json").write_text('{"m2": 3.0, "l2": 0.3}', encoding="utf-8")
    (tmp_path / "arm.toml").write_text("m2 = 3.0\nl2 = 0.3\n", encoding="utf-8")
    want = PELICAN.replace(m2=3.0, l2=0.3)
    assert parse_params(tmp_path / "arm.json") == want
    assert parse_params(str(tmp_path / "arm.toml")) == want
    # a file and pairs together; values are validated together, not per source
    assert parse_params([str(tmp_path / "arm.toml"), "lc2=0.29"]) == want.replace(lc2=0.29)


ACCEPTED = "accepted names: l1, l2, lc1, lc2, m1, m2, I1, I2, g"


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("m3=1", "unknown parameter 'm3'.*did you mean 'm2'"),
        ("i1=0.2", "unknown parameter 'i1'.*did you mean 'I1'"),
        ("m2=heavy", "parameter m2: 'heavy' is not a number"),
        ("m2=-1", r"m2 must be > 0"),
        ("lc1=0.5", "beyond the end of its link"),
        ("m2=nan", "m2 must be finite"),
        ({"m2": "3.0"}, "parameter m2 must be a number, got '3.0'"),
        ({"g": True}, "parameter g must be a number"),
        ("m2", "is not NAME=VALUE"),
        ("=3", "is not NAME=VALUE"),
    ],
    ids=repr,
)
def test_parse_params_errors_list_the_accepted_names(spec, message):
    with pytest.raises(PelicanError, match=message) as exc:
        parse_params(spec)
    assert ACCEPTED in str(exc.value)


def test_parse_params_file_errors(tmp_path):
    with pytest.raises(PelicanError, match="parameter file not found"):
        parse_params(str(tmp_path / "none.json"))
    bad = tmp_path / "bad.json"
    bad.write_text("{m2: 3", encoding="utf-8")
    with pytest.raises(PelicanError, match="malformed parameter file"):
        parse_params(bad)
    listed = tmp_path / "list.json"
    listed.write_text("[3.0]", encoding="utf-8")
    with pytest.raises(PelicanError, match="must hold one table"):
        parse_params(listed)
    nested = tmp_path / "nested.toml"
    nested.write_text("[arm]\nm2 = 3.0\n", encoding="utf-8")
    with pytest.raises(PelicanError, match=f"unknown parameter 'arm' in {nested}.*{ACCEPTED}"):
        parse_params(nested)
    other = tmp_path / "arm.yaml"
    other.write_text("m2: 3.0", encoding="utf-8")
    with pytest.raises(PelicanError, match=r"must end in \.json or \.toml"):
        parse_params(other)


def test_parse_params_rejects_a_name_given_twice(tmp_path):
    with pytest.raises(PelicanError, match="m2 is given twice"):
        parse_params("m2=1 m2=2")
    (tmp_path / "arm.json").write_text('{"m2": 3.0}', encoding="utf-8")
    with pytest.raises(PelicanError, match="m2 is given twice"):
        parse_params([str(tmp_path / "arm.json"), "m2=2"])
    # json keeps the last of two equal keys: {"m2": 3, "m2": 4} was m2 = 4, silently
    (tmp_path / "dup.json").write_text('{"m2": 3.0, "l1": 0.3, "m2": 4.0}', encoding="utf-8")
    with pytest.raises(PelicanError, match=r"^parameter m2 is given twice \(in '.*dup\.json'\)$"):
        parse_params(tmp_path / "dup.json")
    (tmp_path / "dup.toml").write_text("m2 = 3.0\nm2 = 4.0\n", encoding="utf-8")
    with pytest.raises(PelicanError, match=r"malformed parameter file"):  # tomllib refuses it
        parse_params(tmp_path / "dup.toml")


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ("", r"no parameters given"),
        (3.0, r"a mapping or a PelicanParams, got float"),
        ([3.0], r"params entries must be strings"),
    ],
    ids=repr,
)
def test_parse_params_rejects_other_types(spec, match):
    with pytest.raises(PelicanError, match=match):
        parse_params(spec)


# --- numbers from numpy, pairs given as scalars ---------------------------------------------------


def test_numpy_real_scalars_are_stored_as_python_floats():
    quarter = PelicanParams(l1=np.float32(0.25))
    assert type(quarter.l1) is float
    assert quarter == PelicanParams(l1=0.25) and hash(quarter) == hash(PelicanParams(l1=0.25))
    # float32(0.3) is not 0.3: the stored float is the float32's value, so the arms differ
    near = PelicanParams(l1=np.float32(0.3))
    assert near.l1 == float(np.float32(0.3)) != 0.3
    assert near != PelicanParams(l1=0.3)
    heavy = PELICAN.replace(m2=np.int64(3))
    assert type(heavy.m2) is float and heavy == PELICAN.replace(m2=3.0)
    assert PelicanParams.from_mapping({"g": np.float64(1.62)}) == PELICAN.replace(g=1.62)
    # a 0-d real array is a scalar, as in every function of the package
    for value in (np.array(3.0), np.array(3), np.array(3.0, dtype=np.float32)):
        arm = PELICAN.replace(m2=value)
        assert type(arm.m2) is float and arm == PELICAN.replace(m2=3.0)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (np.bool_(True), "must be a real number"),
        (np.complex128(1.0), "must be a real number"),
        (np.float32("nan"), "must be finite"),
        (np.float64("inf"), "must be finite"),
        (10**400, "must be finite"),  # an int too large for a float
        (np.float32(-0.1), "must be > 0"),
        (np.array(-0.1), "must be > 0"),
        (np.array(np.nan), "must be finite"),
        (np.array(True), r"must be a real number, got array\(True\)"),
        (np.array([3.0]), r"must be a real number, got array\(\[3\.\]\)"),
        (np.array(1j), "must be a real number"),
    ],
    ids=repr,
)
def test_numpy_scalars_are_checked_like_python_numbers(value, message):
    with pytest.raises(PelicanError, match=rf"PelicanParams\.m1 {message}"):
        PelicanParams(m1=value)


@pytest.mark.parametrize("name", ["effort", "velocity", "lower", "upper"])
@pytest.mark.parametrize(
    "value", [150.0, None, 3, "ab", {1: 2, 3: 4}, {1.0, 2.0}, np.array(3.0), np.ones((2, 2))]
)
def test_joint_limits_need_a_pair(name, value):
    with pytest.raises(PelicanError) as exc:
        JointLimits(**{name: value})
    default = getattr(PELICAN_LIMITS, name)
    assert str(exc.value) == (
        f"JointLimits.{name} takes a pair of numbers (joint 1 = shoulder, joint 2 = elbow), "
        f"e.g. {name}={default!r}; got {value!r} of type {type(value).__name__}"
    )


def test_joint_limits_accept_integer_and_float32_arrays():
    lim = JointLimits(effort=np.array([150, 15]), velocity=[6, 7], lower=np.array([-3, -2]))
    assert lim == JointLimits(effort=(150.0, 15.0), velocity=(6.0, 7.0), lower=(-3.0, -2.0))
    assert all(type(v) is float for v in (*lim.effort, *lim.velocity, *lim.lower))
    assert JointLimits(upper=np.array([1.5, 2.5], dtype=np.float32)).upper == (1.5, 2.5)


@pytest.mark.parametrize(
    "value",
    [[True, 15], np.array([True, False]), (150.0, "15"), [[1.0], [2.0]], (10**400, 1.0)],
    ids=repr,
)
def test_joint_limits_reject_bools_and_non_numbers_in_a_pair(value):
    with pytest.raises(PelicanError, match="effort must be two finite numbers"):
        JointLimits(effort=value)


def test_joint_limits_accept_any_positive_effort_and_speed():
    small = JointLimits(effort=(0.5, 0.25), velocity=(0.5, 0.75))  # below 1 is still > 0
    assert small.effort == (0.5, 0.25) and small.velocity == (0.5, 0.75)


# Each case overflows through one term of the two bounds, so that every operator of them is
# needed: the + of two halves that cancel under "-", the * of a length above 1 that "/" shrinks.
_BIG = {"l1": 1e5, "lc1": 1e5, "l2": 1e5, "lc2": 1e5}


@pytest.mark.parametrize(
    "changes, which",
    [
        ({"l1": 1e200, "l2": 1e200, "lc1": 1e200, "lc2": 1e200}, "inertia"),
        ({"I1": 1e308, "I2": 1e308, "g": 0.0}, "inertia"),  # I1 + I2
        ({"I1": 1e308, "m1": 1e308, "l1": 1.0, "lc1": 1.0, "g": 0.0}, "inertia"),  # + m1 lc1²
        ({"I1": 1e308, "m2": 1e308, "l1": 1.0, "lc2": 1e-300, "g": 0.0}, "inertia"),  # + m2 (.)²
        ({"m1": 1e300, "l1": 1e5, "lc1": 1e5, "g": 0.0}, "inertia"),  # m1 lc1 lc1
        ({"m2": 1e300, "l1": 1e5, "g": 0.0}, "inertia"),  # m2 (l1 + lc2) (l1 + lc2)
        ({"m2": 1e300, **_BIG, "m1": 1e-300, "g": 0.0}, "inertia"),  # l1 + lc2, l1 = lc2
        ({"g": 1e308, "m1": 1e10}, "gravity"),  # (...) g
        ({"m1": 1e10, "l1": 1e3, "lc1": 1e3, "m2": 1e-10, "g": 1e296}, "gravity"),  # m1 lc1
        ({"m2": 1e10, "l1": 1e3, "m1": 1e-10, "g": 1e296}, "gravity"),  # m2 (l1 + lc2)
        ({"m1": 1e10, "m2": 1e10, "l1": 1e3, "lc1": 1e3, "lc2": 1e-300, "g": 1e296}, "gravity"),
        ({"m2": 1e10, "l1": 1e3, "l2": 1e3, "lc2": 1e3, "m1": 1e-10, "g": 1e296}, "gravity"),
    ],
)
def test_an_arm_whose_coefficients_overflow_is_refused(changes, which):
    """Finite parameters whose m l² overflow float64 passed, and the analytic face, bounds()
    and tight_bounds() then raised Python's OverflowError (a float's ** overflows)."""
    with pytest.raises(PelicanError, match=rf"^PelicanParams: the {which} .* overflows float64"):
        PELICAN.replace(**changes)


def test_two_unknown_names_get_no_suggestion():
    with pytest.raises(PelicanError, match=r"\['L1', 'M2'\]; known: \['l1',"):
        PELICAN.replace(M2=1.0, L1=2.0)


def test_changes_names_each_parameter_that_differs_from_table_5_1():
    """Every digit that differs is shown (six would print 2.0458001 as the book's 2.0458)."""
    assert PELICAN.changes() == "Table 5.1"
    assert PELICAN.replace(m2=3.0, l1=0.3).changes() == (
        "l1 = 0.3 (Table 5.1: 0.26), m2 = 3 (Table 5.1: 2.0458)"
    )
    assert PELICAN.replace(m2=2.0458001).changes() == "m2 = 2.0458001 (Table 5.1: 2.0458)"
    assert PELICAN.replace(g=0.0).changes() == "g = 0 (Table 5.1: 9.81)"
