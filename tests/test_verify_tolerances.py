"""verify's tolerances on arms other than Table 5.1's (pelican_pin.verify.tolerances).

The registry's tolerances are about 100 times the book arm's rounding. On seeded random arms,
each parameter up to 100 times Table 5.1's or a hundredth of it, the faces' differences must
stay within the grown tolerances (no false failure), while a 1 % change of any parameter of the
closed form must still fail a check (the tolerances stay far below a wrong model).
"""

from __future__ import annotations

import math
from typing import get_args

import numpy as np
import pytest

from pelican_pin import verify
from pelican_pin.errors import PelicanError
from pelican_pin.model import default_model
from pelican_pin.params import PELICAN, PelicanParams
from pelican_pin.quantities import FACE_QUANTITIES, Rounding
from pelican_pin.verify import SECTIONS
from pelican_pin.verify.derivatives import derivatives_section
from pelican_pin.verify.faces import faces_section
from pelican_pin.verify.tolerances import arm_factors, ratio_factors, tolerance

# Table 5.1, written out independently of the package.
BOOK = dict(l1=0.26, l2=0.26, lc1=0.0983, lc2=0.0229, m1=6.5225, m2=2.0458, I1=0.1213, I2=0.0116)
LENGTHS = ("l1", "l2", "lc1", "lc2")
#: (5.7)'s torque and speed demands against the book's motors: a statement about a heavier
#: arm, not a rounding check, so they are left out of "no false failure".
DEMANDS = ("effort limit", "velocity limit")


def _random_arms(n: int, decades: float, seed: int) -> list[PelicanParams]:
    rng = np.random.default_rng(seed)
    arms = []
    for _ in range(n):
        d = {k: v * 10 ** rng.uniform(-decades, decades) for k, v in BOOK.items()}
        d["lc1"], d["lc2"] = min(d["lc1"], d["l1"]), min(d["lc2"], d["l2"])
        arms.append(PelicanParams(**d))
    return arms


ARMS = _random_arms(24, 2.0, seed=20261216)


def _changed(p: PelicanParams, name: str) -> PelicanParams:
    """``p`` with ``name`` 1 % larger, or 1 % smaller where larger puts a centre of mass off
    its link."""
    d = p.as_dict()
    d[name] *= 1.01
    if d["lc1"] > d["l1"] or d["lc2"] > d["l2"]:
        d[name] *= 0.99 / 1.01
    return PelicanParams(**d)


def _numeric_checks(model, params, samples=200, seed=0):
    """Every check of ``verify`` but the exact proofs (which hold for any arm)."""
    checks = []
    for section in SECTIONS:
        if section.__name__ != "_derived_section":
            checks += section(model, samples, seed, params=params)[0]
    return checks


def test_the_book_s_tolerances_are_the_registry_s():
    assert set(arm_factors(PELICAN).values()) == {1.0}
    assert set(ratio_factors(PELICAN).values()) == {1.0}
    assert set(arm_factors(PELICAN)) == set(get_args(Rounding))
    for name, q in FACE_QUANTITIES.items():
        assert tolerance(name, PELICAN) == q.tol


def test_the_factors_follow_the_arm_s_size():
    # Every length tripled, masses kept, inertias x9: M and C grow by 9, ∂g/∂q by 3, so the
    # dynamics factor is 9; the reach x3, det J x9; λMin x9 makes M⁻¹ smaller (factor 1).
    d = dict(BOOK, **{k: 3 * BOOK[k] for k in LENGTHS}, I1=9 * BOOK["I1"], I2=9 * BOOK["I2"])
    f = arm_factors(PelicanParams(**d))
    assert f["length"] == pytest.approx(3.0) and f["area"] == pytest.approx(9.0)
    assert f["dynamics"] == pytest.approx(9.0)
    assert f["inverse"] == f["acceleration"] == f["regressor"] == f["count"] == 1.0
    assert f["angle"] == 1.0  # l1 = l2 still
    # A second link three times the first: IK's amplification (3 + 1/3) / 2
    assert arm_factors(PelicanParams(**dict(BOOK, l2=0.78)))["angle"] == pytest.approx(5 / 3)
    # Masses and inertias / 10: M⁻¹ is 10 times larger at the same conditioning
    light = PelicanParams(**dict(BOOK, **{k: BOOK[k] / 10 for k in ("m1", "m2", "I1", "I2")}))
    f = arm_factors(light)
    assert f["dynamics"] == 1.0 and f["inverse"] == pytest.approx(10.0)
    assert f["acceleration"] == pytest.approx(10.0)
    # ∂q̈ holds M⁻¹ (x10) twice, once against the dynamics (x0.1): 10 · max(1, 10 · 0.1)
    assert f["acceleration_slope"] == pytest.approx(10.0)
    # Lengths halved, inertias / 4: M, C x1/4, ∂g/∂q x1/2 (dynamics 1/2), M⁻¹ x4:
    # acceleration 4 · max(1, 1/2) = 4, its slope 4 · max(1, 4 · 1/2) = 8
    d = dict(BOOK, **{k: BOOK[k] / 2 for k in LENGTHS}, I1=BOOK["I1"] / 4, I2=BOOK["I2"] / 4)
    f = arm_factors(PelicanParams(**d))
    assert f["inverse"] == pytest.approx(4.0) and f["acceleration"] == pytest.approx(4.0)
    assert f["acceleration_slope"] == pytest.approx(8.0)
    # a shorter first link: the regressor's b column is divided by l1
    assert arm_factors(PelicanParams(**dict(BOOK, l1=0.026, lc1=0.02)))["regressor"] == (
        pytest.approx(10.0)
    )
    # kM's ratio: b a thousand times smaller, λMax{M} 7 % smaller (it loses 2 b and m2 lc2²);
    # the other ratios have no difference of large terms: 1 on any arm
    thin = ratio_factors(PelicanParams(**dict(BOOK, lc2=0.0229e-3)))
    assert 900.0 < thin["kM"] < 1000.0
    assert {n: thin[n] for n in ("lambda_max", "kC1", "kC2", "kg")} == dict.fromkeys(
        ("lambda_max", "kC1", "kC2", "kg"), 1.0
    )
    assert ratio_factors(light)["lambda_min"] == pytest.approx(1.0)  # the same conditioning


def test_a_quantity_s_tolerance_is_the_registry_s_times_its_factor():
    arm = PelicanParams(**dict(BOOK, m2=0.01, I2=1e-5))
    f = arm_factors(arm)
    assert f["inverse"] > 1e4  # cond(M) ~ 1e4 and M⁻¹ ~ 1e5 (the book's: 35, 92)
    for name, q in FACE_QUANTITIES.items():
        assert tolerance(name, arm) == q.tol * f[q.rounding]


def test_an_ill_conditioned_arm_passes_where_the_book_s_tolerances_failed_it():
    # m2 = 0.01 kg, I2 = 1e-5 kg m²: cond(M) ~ 1.2e4; inertia_inverse differed by 9e-10 > 1e-10
    p = PelicanParams(**dict(BOOK, m2=0.01, I2=1e-5))
    checks = faces_section(default_model(p), 300, 0, params=p)[0]
    checks += derivatives_section(default_model(p), 300, 0, params=p)[0]
    by_name = {c.name: c for c in checks}
    assert all(c.ok for c in checks), [c.name for c in checks if not c.ok]
    assert by_name["inertia_inverse"].max_error > FACE_QUANTITIES["inertia_inverse"].tol
    assert "for this arm's size" in by_name["inertia_inverse"].detail


@pytest.mark.parametrize("k", range(len(ARMS)))
def test_random_arms_pass_and_a_one_percent_change_fails(k):
    p = ARMS[k]
    model = default_model(p)
    failed = [
        c.name
        for c in _numeric_checks(model, p)
        if not c.ok and not any(s in c.name for s in DEMANDS)
    ]
    assert failed == [], (p, failed)
    # the same URDF against the closed form of a 1 % different arm: some check must fail
    for name in BOOK:
        wrong = _changed(p, name)
        checks = faces_section(model, 50, 1, params=wrong)[0]
        checks += derivatives_section(model, 50, 1, params=wrong)[0]
        bad = [c for c in checks if not c.ok]
        assert bad, (p, name)
        assert max(c.max_error / c.tolerance for c in bad) > 1e3 or math.isinf(
            max(c.max_error for c in bad)
        ), (p, name)  # by orders of magnitude, not at the edge of a tolerance


@pytest.mark.parametrize(
    "changes", [{"m2": 1e20}, {"I1": 8e307, "I2": 8e307}, {"l1": 1e60, "l2": 1e60}]
)
def test_an_arm_beyond_float64_is_refused_before_any_work(changes):
    # M rounds to singular (λMin = 0) or overflows: no tolerance could be trusted
    with pytest.raises(
        PelicanError, match=r"is beyond float64: .*cond\(M\) = λMax/λMin beyond 1e\+14"
    ):
        arm_factors(PelicanParams(**dict(BOOK, **changes)))
    with pytest.raises(PelicanError, match=r"is beyond float64"):
        verify.run(samples=10, params=changes)


def test_an_arm_without_gravity_has_factors():
    f = arm_factors(PelicanParams(**dict(BOOK, g=0.0)))
    assert f["regressor"] == 1.0 and f["dynamics"] == 1.0


#: Arms three decades from the book's whose kM checks failed on rounding alone (ratios up to
#: 9.7 times the grown tolerance, from pairs 3e-8 rad apart): 4 of 90 arms of this seed. On two
#: of them (14, 80) the rounding stays within 2.5 % and 4.5 %: they pass; on the other two (4,
#: 58) it would reach 22 % and 215 %, past MAX_RATIO_TOLERANCE (10 %): they are refused.
_ARMS_3 = _random_arms(90, 3.0, seed=11)
ARMS_3 = [_ARMS_3[k] for k in (14, 80)]


@pytest.mark.parametrize("k", range(len(ARMS_3)))
def test_arms_three_decades_out_pass_with_pairs_no_closer_than_m_s_rounding(k, monkeypatch):
    import pelican_pin.properties.sampling as sampling

    p = ARMS_3[k]
    assert sampling._closest(p) == 1e-5 and sampling._closest(PELICAN) == 0.0
    model = default_model(p)
    failed = [c.name for c in _numeric_checks(model, p) if not c.ok]
    assert [n for n in failed if not any(s in n for s in DEMANDS)] == [], (p, failed)
    monkeypatch.setattr(sampling, "_closest", lambda params: 0.0)  # the pairs as before
    failed = [c.name for c in _numeric_checks(model, p) if not c.ok]
    assert "kM inequality, tight constant: worst LHS/RHS" in failed


@pytest.mark.parametrize("k", [4, 58])
def test_arms_whose_km_float64_cannot_sample_are_refused_before_any_work(k):
    with pytest.raises(PelicanError, match=r"float64 rounds the kM inequality's ratios by up to "):
        verify.run(samples=10, params=_ARMS_3[k])
