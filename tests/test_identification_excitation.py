"""Excitation trajectories: the shipped one and the design (identification.excitation)."""

import math

import numpy as np
import pytest

import book
from pelican_pin import PelicanError
from pelican_pin import identification as I
from pelican_pin.trajectory import Motion

EXC = I.EXCITATION


def test_the_excitation_stays_within_the_limits_and_is_well_conditioned():
    peaks = EXC.peaks(per_period=8000)
    assert (peaks.q <= 2.6 + 1e-6).all() and (peaks.q < math.pi).all()
    assert (peaks.dq <= 0.8 * 2 * math.pi).all()
    assert (peaks.tau <= 0.8 * np.asarray(book.TAU_MAX)).all()
    assert EXC.condition() < 1.2
    assert EXC.condition(per_period=4000) < 1.2
    # periodic, and its derivatives are those of q
    t = np.linspace(0.0, 4.0, 41)
    q, dq, ddq = EXC(t)
    np.testing.assert_allclose(EXC(t + EXC.period)[0], q, atol=1e-12)
    fd = (EXC(t + 1e-6)[0] - EXC(t - 1e-6)[0]) / 2e-6
    np.testing.assert_allclose(fd, dq, atol=1e-8)
    fd = (EXC(t + 1e-6)[1] - EXC(t - 1e-6)[1]) / 2e-6
    np.testing.assert_allclose(fd, ddq, atol=1e-7)


def test_calling_an_excitation_gives_a_motion_and_peaks_are_named():
    motion = EXC(np.linspace(0.0, 1.0, 5))
    assert isinstance(motion, Motion) and motion.q.shape == (5, 2)
    peaks = EXC.peaks(per_period=100)
    assert isinstance(peaks, I.ExcitationPeaks)
    assert [a.shape for a in peaks] == [(2,)] * 3
    assert EXC.samples(per_period=4).tolist() == [0.0, 1.0, 2.0, 3.0]


def test_an_excitation_checks_its_coefficients():
    with pytest.raises(PelicanError, match="Excitation needs an offset of 2 angles"):
        I.Excitation(4.0, (0.0, 0.0), ((0.1,), (0.2,)), ((0.1, 0.2), (0.3, 0.4)))
    with pytest.raises(PelicanError, match="period must be a number > 0"):
        I.Excitation(-4.0, (0.0, 0.0), ((0.1,), (0.2,)), ((0.1,), (0.2,)))


def test_design_excitation_returns_a_feasible_trajectory():
    exc = I.design_excitation(seeds=(2,))
    peaks = exc.peaks(per_period=400)
    assert (peaks.q <= 2.6 + 1e-6).all() and (peaks.tau <= [120.0 + 1e-6, 12.0 + 1e-6]).all()
    assert exc.condition() < 2.0


def test_design_excitation_rejects_bad_options():
    with pytest.raises(PelicanError, match="harmonics must be an integer >= 1"):
        I.design_excitation(harmonics=0, seeds=())
    with pytest.raises(PelicanError, match="period must be a number > 0"):
        I.design_excitation(period=0.0, seeds=())
    with pytest.raises(PelicanError, match="no feasible excitation found"):
        I.design_excitation(seeds=())


@pytest.mark.slow
def test_design_excitation_reproduces_the_shipped_one():
    assert I.design_excitation().condition() == pytest.approx(EXC.condition(), rel=1e-3)


def test_per_period_must_be_a_whole_number_of_samples():
    calls = [
        (EXC.samples, 1),
        (EXC.peaks, 1),
        (EXC.condition, 3),  # 2 rows a sample: 5 rows for the 5 columns of Y
        (lambda **kw: I.design_excitation(seeds=(), **kw), 3),
    ]
    for call, least in calls:
        for bad in (0, -4, 2.5, 200.0, True, "200", None, least - 1):
            with pytest.raises(PelicanError, match=rf"^per_period must be an integer >= {least}"):
                call(per_period=bad)
    with pytest.raises(PelicanError, match=r"per_period must be an integer >= 1.*got 2\.5$"):
        EXC.samples(per_period=2.5)
    # the smallest accepted counts work, and numpy integers are integers
    assert EXC.samples(per_period=np.int64(4)).tolist() == [0.0, 1.0, 2.0, 3.0]
    assert EXC.samples(per_period=1).tolist() == [0.0]
    assert [a.shape for a in EXC.peaks(per_period=1)] == [(2,)] * 3
    assert 1.0 <= EXC.condition(per_period=3) < math.inf
    assert EXC.condition(per_period=np.int64(200)) == EXC.condition()


def test_the_condition_number_checks_g():
    for g in ("9.81", -1.0, 0, True, math.nan, None):
        with pytest.raises(PelicanError, match=r"^g must be a finite number > 0 \(gravity, m/s²\)"):
            EXC.condition(g=g)
    assert EXC.condition(g=np.float64(9.81)) == EXC.condition(g=9.81) == EXC.condition()
    assert EXC.condition(g=1.0) != EXC.condition()  # g scales the gravity columns of Y
