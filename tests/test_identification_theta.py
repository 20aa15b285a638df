"""The base parameters θ: physical consistency and a witness arm (identification.theta)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import book
import states
from pelican_pin import PELICAN, PelicanError, PelicanParams
from pelican_pin import analytic as A
from pelican_pin import identification as I

THETA = A.base_parameters()
VARIANT = PelicanParams(**states.VARIANT)
PROPERTY = settings(max_examples=200, derandomize=True, database=None, deadline=None)


@pytest.mark.parametrize("params", [PELICAN, VARIANT], ids=["table-5.1", "variant"])
def test_table_5_1_and_the_variant_are_consistent(params):
    check = I.consistency(A.base_parameters(params=params))
    assert check.ok and all(v > 0 for v in check.margins.values())
    assert check.implied_l1 == pytest.approx(params.l1, rel=1e-14)
    assert "physically consistent" in str(check)


def test_which_parameters_are_identifiable():
    """Another arm with Table 5.1's θ: same torques at every state, other m1, m2, lc1, lc2, I1,
    I2. Only the combinations in θ (and l1 = b/θ5) are identifiable; l2 does not enter."""
    other = I.witness(THETA, g=book.G, l2=book.L2)
    assert other.l1 == pytest.approx(book.L1, rel=1e-14)
    np.testing.assert_allclose(A.base_parameters(params=other), THETA, rtol=1e-13)
    for name in ("m1", "m2", "lc1", "lc2", "I1", "I2"):
        assert abs(getattr(other, name) / book.TABLE_5_1[name] - 1) > 0.05, name
    rng = np.random.default_rng(3)
    q, dq, ddq = (states.make_arg(k, (500,), rng) for k in ("q", "dq", "ddq"))
    np.testing.assert_allclose(A.torque(q, dq, ddq, params=other), A.torque(q, dq, ddq), atol=1e-12)


def test_each_condition_fails_on_its_own():
    a, b, d, t4, t5 = THETA
    cases = {
        "m2 lc2 > 0": [a, -b, d, t4, -t5],  # l1 = b/θ5 still positive
        "m2 l1 lc2 > 0": [a, -b, d, t4, t5],
        "m2 lc2² + I2 > 0": [a, b, -d, t4, t5],
        "b² < d (a - d)": [a, math.sqrt(1.01 * d * (a - d)), d, t4 * 10, t5 * 10],
        "b θ5 < d θ4": [a, b, d, 0.99 * b * t5 / d, t5],
    }
    for cond, theta in cases.items():
        check = I.consistency(theta)
        assert not check.ok, cond
        assert check.margins[cond] <= 0, (cond, check.margins)
        assert cond in str(check)
        with pytest.raises(PelicanError, match="no arm has these base parameters"):
            I.witness(theta)
    # a known l2 adds lc2 <= l2: with l2 below θ5²... the centre of mass cannot fit
    assert I.consistency(THETA, l2=book.L2).ok
    assert not I.consistency(THETA, l2=0.002).ok


@PROPERTY
@given(
    m=st.tuples(*[st.floats(0.01, 20.0)] * 2),
    lc=st.tuples(*[st.floats(0.001, 1.0)] * 2),
    inertia=st.tuples(*[st.floats(1e-5, 1.0)] * 2),
    l1=st.floats(0.01, 1.0),
)
def test_every_arm_is_consistent_and_has_a_witness(m, lc, inertia, l1):
    """Necessity: any positive arm's θ passes; sufficiency: the witness reproduces θ."""
    arm = PelicanParams(
        l1=l1, l2=1.0, lc1=min(lc[0], l1), lc2=lc[1], m1=m[0], m2=m[1], I1=inertia[0], I2=inertia[1]
    )
    theta = A.base_parameters(params=arm)
    assert I.consistency(theta).ok
    other = I.witness(theta)
    np.testing.assert_allclose(A.base_parameters(params=other), theta, rtol=1e-9)
    assert other.l1 == pytest.approx(l1, rel=1e-12)


def test_consistency_rejects_bad_input():
    with pytest.raises(PelicanError, match="theta must be the 5 base parameters"):
        I.consistency([1.0, 2.0])
    with pytest.raises(PelicanError, match="theta contains NaN"):
        I.consistency([1.0, np.nan, 1.0, 1.0, 1.0])
    for bad in (-1.0, 0.0, True, "0.26", math.nan, math.inf, 10**400):
        with pytest.raises(PelicanError, match="l2 must be a length > 0"):
            I.consistency(THETA, l2=bad)
    assert I.consistency(THETA, l2=np.float32(0.26)) == I.consistency(
        THETA, l2=float(np.float32(0.26))
    )
    with pytest.raises(TypeError):
        I.consistency(THETA, 0.26)  # l2 is keyword-only


def test_witness_checks_g():
    for g in ("9.81", -1.0, True, math.nan, math.inf, None):
        with pytest.raises(
            PelicanError, match=r"^g must be a finite number >= 0 \(0: no gravity\)"
        ):
            I.witness(THETA, g=g)
    # θ holds no g: it only sets the witness arm's gravity, and 0 (no gravity) is an arm too
    assert I.witness(THETA, g=0).g == 0.0
    arm = I.witness(THETA, g=np.float64(3.7))
    assert type(arm.g) is float and arm.g == 3.7
    np.testing.assert_allclose(A.base_parameters(params=arm), THETA, rtol=1e-13)
