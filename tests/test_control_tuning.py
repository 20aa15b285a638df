"""The book's tuning conditions (pelican_pin.control.tuning): Table 5.2 and tight constants."""

import math

import numpy as np
import pytest

import book
from pelican_pin import PELICAN, PelicanError, control, trajectory
from pelican_pin.control import PDDesiredGravity, tuning

KV = np.array([[7.0, 1.0], [1.0, 3.0]])
QD = np.array([math.pi / 10, math.pi / 30])


def test_pd_tuning_uses_table_5_2_kg():
    ok = tuning.pd_tuning([30.0, 30.0])
    assert ok.holds and bool(ok)
    assert abs(ok.rhs - book.K_G) < 0.01  # 23.935, which the book prints as 23.94
    assert ok.lhs == 30.0 and ok.margin == pytest.approx(30.0 - 23.9348, abs=1e-4)
    bad = tuning.pd_tuning(np.diag([50.0, 20.0]))  # λmin = 20 < kg
    assert not bad.holds and "FAILS" in str(bad) and "chapter 6" in bad.source
    # the tight kg (about half) admits it
    tight = tuning.pd_tuning(np.diag([50.0, 20.0]), tight=True)
    assert tight.holds and tight.rhs < book.K_G / 1.5
    # eigenvalues, not diagonal entries: [[30, 10], [10, 30]] has λmin = 20
    assert not tuning.pd_desired_gravity_tuning([[30.0, 10.0], [10.0, 30.0]]).holds
    assert PDDesiredGravity([31.0, 25.0], KV, QD).tuning().holds
    assert "chapter 8" in PDDesiredGravity(31.0, KV, QD).tuning().source


def test_pid_tuning():
    first, second = tuning.pid_tuning(30.0, [7.0, 3.0], [70.0, 100.0])
    assert first.holds  # λmin(Kp) = 30 > 23.94
    # λmin(Kv) must exceed λmax(Ki)/(λmin(Kp) - kg) · λMax(M)²/λmin(M): far beyond Kv = 3 here
    lam_max, lam_min = 0.7193, 0.0109  # Table 5.2 and the tight minimum (PELICAN.md)
    assert second.rhs == pytest.approx(100.0 / (30.0 - book.K_G) * lam_max**2 / lam_min, rel=2e-3)
    assert not second.holds
    strong = tuning.pid_tuning(30.0, 900.0, 1.0)
    assert all(strong)
    # no margin on Kp: the second condition cannot hold
    weak = control.PID(20.0, 900.0, 1.0, QD).tuning()
    assert not weak[0].holds and not weak[1].holds


def test_pid_tuning_with_the_tight_constants():
    """``tight=True``: kg = max_q ‖∂g/∂q‖ (about 11.99, PELICAN.md: half Table 5.2's) and the
    tight λMax(M) (0.3614 against 0.7193) in both conditions."""
    kg_tight, lam_max_tight, lam_min = 11.9857, 0.3614, 0.0109
    book_check = tuning.pid_tuning(20.0, 900.0, 1.0)
    assert not book_check.kp.holds  # 20 < 23.94
    check = tuning.pid_tuning(20.0, [7.0, 3.0], [10.0, 4.0], tight=True)
    assert check.kp.holds and check.kp.rhs == pytest.approx(kg_tight, abs=1e-4)
    want = 10.0 / (20.0 - kg_tight) * lam_max_tight**2 / lam_min
    assert check.kv.rhs == pytest.approx(want, rel=2e-3) and not check.kv.holds
    assert "tight bounds" in check.kp.source and "tight bounds" in check.kv.source
    assert control.PID(20.0, 900.0, 1.0, QD).tuning(tight=True).holds


def test_pid_tuning_with_a_margin_on_kp_below_one():
    """λmin(Kp) - kg in (0, 1): the Kv bound is finite (it is inf only without a margin)."""
    check = tuning.pid_tuning(24.5, 900.0, 1.0)
    assert check.kp.rhs == pytest.approx(book.K_G, abs=0.01)  # 23.935, printed 23.94
    gap = 24.5 - check.kp.rhs
    assert 0.0 < gap < 1.0 and check.kp.holds
    want = 1.0 / gap * 0.7193**2 / 0.0109  # Table 5.2's λMax(M), the tight λmin(M)
    assert check.kv.rhs == pytest.approx(want, rel=2e-3) and check.kv.holds


def test_pid_tuning_is_a_named_result():
    check = control.PID(30.0, 900.0, 1.0, QD).tuning()
    assert isinstance(check, control.PIDTuning)
    assert check.kp is check[0] and check.kv is check[1]
    assert check.kp.condition == "λmin(Kp) > kg" and check.kv.condition.startswith("λmin(Kv) >")
    assert check.holds and str(check) == f"{check.kp}\n{check.kv}"
    assert not tuning.pid_tuning(30.0, [7.0, 3.0], [70.0, 100.0]).holds


def test_tuning_takes_another_arm_by_keyword():
    heavy = tuning.pd_tuning(30.0, params=PELICAN.replace(m2=3.0))
    assert heavy.rhs > tuning.pd_tuning(30.0).rhs  # a heavier link 2: a larger kg
    assert control.PD(30.0, 7.0, QD).tuning(params=PELICAN) == tuning.pd_tuning(30.0)
    with pytest.raises(TypeError):
        tuning.pd_tuning(30.0, PELICAN)  # params is keyword-only


@pytest.mark.parametrize("bad", ["False", "True", 1, 0, None, [True]])
def test_tight_must_be_a_boolean(bad):
    """A truthy string used to select the tight constants: "False" gave the tight kg."""
    calls = [
        lambda: control.PD(20.0, 7.0, QD).tuning(tight=bad),
        lambda: PDDesiredGravity(20.0, 7.0, QD).tuning(tight=bad),
        lambda: control.PID(20.0, 7.0, 1.0, QD).tuning(tight=bad),
        lambda: tuning.pd_tuning(20.0, tight=bad),
        lambda: tuning.pd_desired_gravity_tuning(20.0, tight=bad),
        lambda: tuning.pid_tuning(20.0, 7.0, 1.0, tight=bad),
    ]
    for call in calls:
        with pytest.raises(PelicanError, match=r"tight must be True or False, got "):
            call()


def test_tight_takes_numpy_booleans():
    assert tuning.pd_tuning(20.0, tight=np.bool_(True)) == tuning.pd_tuning(20.0, tight=True)
    assert tuning.pd_tuning(20.0, tight=np.bool_(False)) == tuning.pd_tuning(20.0)
    assert not control.PD(20.0, 7.0, QD).tuning(tight=False).holds  # 20 < kg = 23.94
    assert control.PD(20.0, 7.0, QD).tuning(tight=True).holds  # 20 > tight kg = 11.99


@pytest.mark.parametrize(
    ("make", "chapter"),
    [
        (lambda qd: control.PD(30.0, KV, qd), 6),
        (lambda qd: PDDesiredGravity(30.0, KV, qd), 8),
        (lambda qd: control.PID(30.0, 900.0, 1.0, qd), 9),
    ],
    ids=["pd", "pd-desired-gravity", "pid"],
)
def test_tuning_is_for_regulation_only(make, chapter):
    # The conditions of chapters 6, 8 and 9 are theorems on a constant qd; a regulator following
    # (5.7) or another motion printed "holds" as if they applied.
    assert make(QD).tuning().holds
    moving = lambda t: (QD * (1 + t), QD, np.zeros(2))  # noqa: E731
    for qd in (trajectory.reference, moving):
        with pytest.raises(
            PelicanError,
            match=rf"tuning\(\) checks the conditions of chapter {chapter}, which are for "
            r"regulation \(a constant qd\); this controller follows a time-varying",
        ):
            make(qd).tuning()


def test_the_source_names_table_5_2_on_the_book_s_arm_only():
    # Table 5.2 is the Pelican's table (kg = 23.94): another arm's kg is from its formulas.
    other = PELICAN.replace(m2=3.0)
    for check in (
        tuning.pd_tuning(30.0, params=other),
        tuning.pd_desired_gravity_tuning(30.0, params=other),
        *tuning.pid_tuning(30.0, KV, 1.0, params=other),
    ):
        assert "Table 5.2's formulas on this arm" in check.source, check.source
        assert abs(check.rhs - book.K_G) > 1.0 or "λMax(M)" in check.source
    for check in (tuning.pd_tuning(30.0), *tuning.pid_tuning(30.0, KV, 1.0)):
        assert check.source.endswith("from Table 5.2") or "from Table 5.2, λmin" in check.source
        assert "formulas" not in check.source
    assert "tight bounds" in tuning.pd_tuning(30.0, params=other, tight=True).source


def test_a_pid_tuning_is_true_only_when_both_conditions_hold():
    """bool(PID(...).tuning()) was True (a tuple of two) with the Kv condition failing."""
    failing = control.PID(30.0, 7.0, 70.0, QD).tuning()
    assert not failing.kv.holds and failing.kp.holds
    assert not failing.holds and not bool(failing)
    passing = control.PID(30.0, 900.0, 1.0, QD).tuning()
    assert passing.holds and bool(passing)
    assert not control.PID(10.0, 900.0, 1.0, QD).tuning()  # λmin(Kp) = 10 < kg
