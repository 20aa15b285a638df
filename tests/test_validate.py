"""The input checks every module shares: each accepts what it documents and rejects the rest
with a PelicanError naming the argument and what is accepted."""

import math

import numpy as np
import pytest

from pelican_pin import PELICAN, PelicanError, PelicanParams
from pelican_pin._validate import (
    as_float_array,
    as_vectors,
    broadcast_vectors,
    check_params,
    count,
    flag,
    params_or_book,
    positive,
    positive_time,
    tolerance,
)


def test_as_float_array_upcasts_and_rejects_non_numbers():
    assert as_float_array("q", [1, 2]).dtype == np.float64
    assert as_float_array("q", np.float32(0.5)).dtype == np.float64
    for bad, what in (([True], "boolean"), ([1j], "complex"), (["a"], "string")):
        with pytest.raises(PelicanError, match=f"q must hold real numbers.*{what}"):
            as_float_array("q", bad)
    with pytest.raises(PelicanError, match="q contains NaN or inf"):
        as_float_array("q", [0.0, math.nan])
    with pytest.raises(PelicanError, match="q must be a numeric array"):
        as_float_array("q", [[1.0], [1.0, 2.0]])


@pytest.mark.filterwarnings("error")  # their sum overflows: numpy's warning leaked to the user
def test_huge_finite_entries_are_accepted():
    from pelican_pin import _validate

    np.testing.assert_array_equal(as_float_array("q", [1e308, 1e308]), [1e308, 1e308])
    with pytest.raises(PelicanError, match="q contains NaN or inf"):
        as_float_array("q", [1e308, math.inf])
    # beyond _SMALL entries the sum is tried first: an overflowing sum of finite entries is
    # no error, a NaN or an inf among them is
    large = np.full((_validate._SMALL // 2 + 1, 2), 1e308)
    assert as_float_array("q", large) is large
    for bad in (math.nan, -math.inf):
        large[-1, 1] = bad
        with pytest.raises(PelicanError, match="q contains NaN or inf"):
            as_float_array("q", large)


def test_as_vectors_checks_the_last_axis():
    assert as_vectors("q", [[0.0, 1.0]] * 3).shape == (3, 2)
    assert as_vectors("x", [0.0] * 4, size=4).shape == (4,)
    with pytest.raises(PelicanError, match=r"q must have shape \(\.\.\., 2\).*got shape \(3,\)"):
        as_vectors("q", [0.0, 1.0, 2.0])
    with pytest.raises(PelicanError, match=r"got shape \(\)"):
        as_vectors("q", 1.0)


def test_broadcast_vectors_broadcasts_batches_or_names_them():
    q, x = broadcast_vectors({"q": np.zeros((3, 1, 2)), "x": np.zeros((4, 4))}, sizes={"x": 4})
    assert q.shape == (3, 4, 2) and x.shape == (3, 4, 4)
    with pytest.raises(PelicanError, match=r"batch shapes do not match: q \(3, 2\), dq \(4, 2\)"):
        broadcast_vectors({"q": np.zeros((3, 2)), "dq": np.zeros((4, 2))})


def test_count_accepts_integers_from_the_minimum():
    assert count("samples", 1, 1) == 1 and count("seed", np.int64(0), 0) == 0
    for bad in (0, -1, 1.0, True, "3", None):
        with pytest.raises(PelicanError, match="samples must be an integer >= 1"):
            count("samples", bad, 1)


def test_positive_accepts_finite_numbers_above_zero():
    assert positive("dt", 0.5) == 0.5 and positive("dt", 2) == 2.0
    assert positive("dt", np.float32(0.25)) == 0.25
    for bad in (0, 0.0, -1e-3, math.inf, math.nan, True, "1", None):
        with pytest.raises(PelicanError, match=r"dt must be a finite number > 0 \(s\)"):
            positive("dt", bad, " (s)")


def test_positive_time_is_in_seconds():
    assert positive_time("t_final", 1e-3) == 1e-3
    with pytest.raises(PelicanError, match=r"t_final must be a number > 0 \(seconds\)"):
        positive_time("t_final", 0.0)
    with pytest.raises(PelicanError, match=r"t_final must be a number > 0"):
        positive_time("t_final", [1.0, 2.0])


def test_tolerance_accepts_zero_and_up():
    assert tolerance(0) == 0.0 and tolerance(1e-9) == 1e-9 and tolerance(0.5) == 0.5
    for bad in (-1e-12, math.inf, math.nan, False, "0"):
        with pytest.raises(PelicanError, match="tol must be a finite number >= 0"):
            tolerance(bad)
    with pytest.raises(PelicanError, match="atol must be"):
        tolerance(-1.0, "atol")


def test_params_or_book_none_is_table_5_1():
    assert params_or_book(None) is PELICAN
    heavy = PelicanParams(m2=3.0)
    assert params_or_book(heavy) is heavy
    for bad in ({"m2": 3.0}, "PELICAN", 1.0):
        with pytest.raises(PelicanError, match="params must be a PelicanParams"):
            params_or_book(bad)
    with pytest.raises(PelicanError, match="params must be a PelicanParams, got NoneType"):
        check_params(None)


def test_limits_or_book_none_is_the_shipped_urdfs():
    from pelican_pin import PELICAN_LIMITS, JointLimits
    from pelican_pin._validate import limits_or_book

    assert limits_or_book(None) is PELICAN_LIMITS
    assert PELICAN_LIMITS.effort == (150.0, 15.0)  # N m, the book's actuator limits (Sect. 5.1)
    mine = JointLimits(effort=(10.0, 1.0))
    assert limits_or_book(mine) is mine
    with pytest.raises(PelicanError, match="limits must be a JointLimits, got dict"):
        limits_or_book({"effort": (10.0, 1.0)})


def test_shape_errors_say_what_the_last_axis_holds():
    from pelican_pin._validate import shape_error

    assert str(shape_error("x", 4, (2,))) == (
        "x must have shape (..., 4) (last axis: the state [q1, q2, q̇1, q̇2]), got shape (2,)"
    )
    assert "(last axis: the tip's x, y)" in str(shape_error("p", 2, (3,)))
    assert "(last axis: joint 1, joint 2)" in str(shape_error("q", 2, ()))
    assert "(last axis: 3 values)" in str(shape_error("z", 3, (1,)))
    # inequality_ratios' x is a joint vector: not called the state
    assert "(last axis: joint 1, joint 2)" in str(shape_error("x", 2, (3,)))
    with pytest.raises(
        PelicanError, match=r"^dq must have shape \(\.\.\., 2\) \(last axis: joint 1"
    ):
        as_vectors("dq", [1.0, 2.0, 3.0])


def test_count_with_a_maximum():
    assert count("n", 5, 1, 5) == 5
    with pytest.raises(PelicanError, match=r"^n must be an integer <= 5, got 6$"):
        count("n", 6, 1, 5)
    with pytest.raises(PelicanError, match=r"^n must be an integer <= 10,000,000, got 10000001$"):
        count("n", 10_000_001, 1, 10_000_000)
    assert count("n", 10**12, 1) == 10**12  # no maximum unless one is given


def test_switches_are_true_or_false_only():
    assert flag("x", np.bool_(True)) is True and flag("x", False) is False
    for bad in (1, 0, "False", None, np.int64(1)):
        with pytest.raises(PelicanError, match=r"^x must be True or False, got "):
            flag("x", bad)


def test_python_ints_beyond_64_bits_are_numbers_and_beyond_float64_are_refused():
    """numpy keeps ints beyond 64 bits as objects: [10**30, 0.5] was refused as "an object
    array", and [10**400, 0] said so too, not that the number is too large."""
    got = as_float_array("q", [[10**30, 0.5], [-(2**64), 3]])
    assert got.dtype == np.float64 and got.shape == (2, 2)
    np.testing.assert_array_equal(got, [[1e30, 0.5], [-(2.0**64), 3.0]])
    np.testing.assert_array_equal(as_float_array("q", np.zeros(2, object)), [0.0, 0.0])
    for big in ([10**400, 0], [[0.5, 1], [2, -(10**400)]]):
        with pytest.raises(PelicanError, match=r"^q holds an integer too large for float64 \("):
            as_float_array("q", big)
    with pytest.raises(PelicanError, match=r"got an object array$"):  # a bool is no number
        as_float_array("q", [True, 10**30])


def test_ints_too_large_for_a_float_are_not_finite_numbers():
    with pytest.raises(PelicanError, match=r"^x must be a finite number > 0, got 1000"):
        positive("x", 10**400)
    with pytest.raises(PelicanError, match=r"^tol must be a finite number >= 0, got 1000"):
        tolerance(10**400)
    assert positive("x", 10**300) == 1e300 and tolerance(np.float32(0.5)) == 0.5


# Array subclasses: numpy.ma keeps its data under the mask (the check's sum skipped it, and the
# engine read it); np.matrix keeps two dimensions through every slice (frames'
# velocity_world_to_book gave [[1, 1, 1]] for [[1, 2, 3, 4, 5, 6]], then freed a bad pointer).
def _public_calls():
    import pelican_pin as pp
    from pelican_pin import analytic, frames, trajectory

    pino = pp.PinocchioFace()
    return {
        "analytic.fk": lambda a: analytic.fk(a),
        "analytic.coriolis": lambda a: analytic.coriolis([0.1, 0.2], a),
        "pin_face.kinetic_energy": lambda a: pino.kinetic_energy([0.1, 0.2], a),
        "frames.velocity_book_to_world": lambda a: frames.velocity_book_to_world(a),
        "frames.points_book_to_world": lambda a: frames.points_book_to_world(a),
        "trajectory.reference": lambda a: trajectory.reference(a.ravel()),
    }


@pytest.mark.parametrize("call", sorted(_public_calls()))
def test_a_masked_array_with_masked_entries_is_refused(call):
    fn = _public_calls()[call]
    masked = np.ma.masked_array([[0.3, np.nan]], mask=[[0, 1]])
    with pytest.raises(PelicanError, match=r"is a masked array with masked entries; give the"):
        fn(masked)
    plain = np.array([[0.3, 0.7]])
    unmasked = np.ma.masked_array(plain, mask=[[0, 0]])
    got, want = fn(unmasked), fn(plain)
    assert type(got) is type(want) and not isinstance(got, np.ma.MaskedArray)
    np.testing.assert_array_equal(np.asarray(got), np.asarray(want))


@pytest.mark.filterwarnings("ignore:the matrix subclass:PendingDeprecationWarning")
def test_a_matrix_is_read_as_the_plain_array_it_holds():
    from pelican_pin import analytic, frames

    v = np.matrix([[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]])
    got = frames.velocity_world_to_book(v)
    assert type(got) is np.ndarray
    np.testing.assert_array_equal(got, frames.velocity_world_to_book(np.asarray(v)))
    np.testing.assert_array_equal(got, [[1.0, 3.0, -5.0]])  # (x, z, -y): world to book
    j = np.matrix(np.arange(12.0).reshape(6, 2))
    np.testing.assert_array_equal(frames.jacobian_world_to_book(j), [[0, 1], [4, 5], [-8, -9]])
    p = np.matrix([[0.2, -0.3]])
    assert analytic.ik(p).q_pos.shape == analytic.fk(p).shape == (1, 2)


def test_the_error_says_an_object_array():
    from fractions import Fraction

    for objects in (np.array([None, 1.0], object), [Fraction(1, 2), 0.5], np.zeros(0, object)):
        with pytest.raises(PelicanError, match=r"^q must hold real numbers .*got an object array$"):
            as_float_array("q", objects)
    with pytest.raises(PelicanError, match=r"got a complex array$"):
        as_float_array("q", [1j, 0])


def test_a_batch_too_large_to_allocate_says_how_large():
    import pelican_pin as pp
    from pelican_pin import analytic

    q, dq = np.zeros((100_000, 1, 2)), np.zeros((1, 100_000, 2))  # broadcast: 1e10 states
    for fn in (analytic.coriolis, pp.PinocchioFace().coriolis):
        with pytest.raises(PelicanError, match=r"^the batch of shape \(100000, 100000\) "
                           r"\(10,000,000,000 states\) needs about 640 GB"):  # fmt: skip
            fn(q, dq)
