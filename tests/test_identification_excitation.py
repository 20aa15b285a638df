"""Excitation trajectories: the shipped one and the design (identification.excitation)."""

import inspect
import math

import numpy as np
import pytest

import book
from pelican_pin import PelicanError
from pelican_pin import identification as I
from pelican_pin.trajectory import Motion

EXC = I.EXCITATION

# The shipped series as EXCITATION records it (rad, rounded to 1e-6; period 4 s), written out
# here so that an edited digit in the package is noticed.
OFFSET = np.array([-1.575106, 0.003059])
COS = np.array(
    [
        [0.217963, -0.008118, 0.347476, 0.007531, -0.078188],
        [-0.40198, 0.000067, -0.033614, -0.000803, 0.006435],
    ]
)
SIN = np.array(
    [
        [0.591133, -0.017936, 0.027427, -0.005131, -0.12138],
        [1.755534, 0.006636, -0.017765, 0.000928, 0.015674],
    ]
)


def _series(t):
    """q, q̇, q̈ of the recorded series at times t (N,), summed term by term in numpy."""
    t = np.asarray(t, dtype=float)[:, None]
    q, dq, ddq = np.tile(OFFSET, (len(t), 1)), np.zeros((len(t), 2)), np.zeros((len(t), 2))
    for k in range(1, 6):
        w = 2 * np.pi * k / 4.0
        a, b = COS[:, k - 1], SIN[:, k - 1]
        c, s = np.cos(w * t), np.sin(w * t)
        q += a * c + b * s
        dq += w * (b * c - a * s)
        ddq -= w * w * (a * c + b * s)
    return q, dq, ddq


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


def test_the_peaks_are_the_largest_magnitudes_over_a_period():
    """Against the motion at the same samples, its torques by Pinocchio (rnea), and the
    figures the shipped excitation's comment gives (to their printed digits)."""
    from pelican_pin import pin_face

    peaks = EXC.peaks(per_period=800)
    q, dq, ddq = EXC(np.arange(800) * EXC.period / 800)
    tau = pin_face.torque(q, dq, ddq)
    for got, want in zip(peaks, (q, dq, tau)):
        np.testing.assert_allclose(got, np.abs(want).max(axis=0), rtol=1e-12)
    # the shoulder's angle and torque peak at negative values: a signed maximum is wrong
    assert q[:, 0].min() < -2.4 and q[:, 0].max() < 0.0 and tau[:, 0].min() < -15.0
    fine = EXC.peaks(per_period=8000)
    np.testing.assert_allclose(fine.q, [2.47, 1.81], atol=0.005)
    np.testing.assert_allclose(fine.dq, [3.45, 2.90], atol=0.005)
    np.testing.assert_allclose(fine.tau, [15.29, 0.625], atol=0.005)


def test_the_shipped_excitation_is_the_recorded_series():
    """EXCITATION's motion at a few times against the series written out above, its digits
    rounded to 1e-6 rad and its condition number the 1.1075 its comment gives."""
    for coefficients in (EXC.offset, EXC.cos, EXC.sin):
        micro = np.asarray(coefficients) * 1e6
        # a 6-decimal number times 1e6 lands within ~1e-9 of an integer in float64
        assert np.abs(micro - np.round(micro)).max() < 1e-6
    assert EXC.period == 4.0
    t = np.array([0.0, 0.37, 1.3, 2.71, 3.9])
    for got, want in zip(EXC(t), _series(t)):
        # float64 rounding of 11 terms below 20 is ~1e-14; one digit of the record (1e-6 rad,
        # times l ω or (l ω)² for the derivatives) moves these times by far more
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert EXC.condition() == pytest.approx(1.1075, abs=5e-5)  # printed to 4 decimals


def test_the_default_sampling_of_samples_and_peaks():
    """samples() is the 20 ms grid (200 a period); peaks() takes 2000 samples, checked against
    the written-out series at those times and its torques by Pinocchio (rnea)."""
    from pelican_pin import pin_face

    # 4.0 / 200 and the literal 0.02 are the same double; k * 0.02 is one rounding each
    np.testing.assert_allclose(EXC.samples(), np.arange(200) * 0.02, rtol=0, atol=1e-15)
    q, dq, ddq = _series(np.arange(2000) * (4.0 / 2000))
    tau = pin_face.torque(q, dq, ddq)
    # rnea and the closed form agree to ~1e-14; 2001 samples move the maxima by ~1e-6
    for got, want in zip(EXC.peaks(), (q, dq, tau)):
        np.testing.assert_allclose(got, np.abs(want).max(axis=0), rtol=1e-10)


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


def test_design_excitation_defaults_are_the_documented_design():
    """The defaults the module docstring and the README give for EXCITATION's design: period
    4 s, five harmonics, |q| <= 2.6 rad, |q̇| <= 0.8 · 2π rad/s, 80 % of the 150/15 N m
    limits, six seeds, and 200 samples a period (the grid of the quoted condition number)."""
    defaults = {k: p.default for k, p in inspect.signature(I.design_excitation).parameters.items()}
    assert defaults["period"] == 4.0 and defaults["harmonics"] == 5
    assert defaults["q_max"] == 2.6 and defaults["dq_max"] == pytest.approx(0.8 * 2 * math.pi)
    # 0.8 x (150, 15) in float64 is within an ulp of (120, 12)
    assert defaults["tau_max"] == pytest.approx(tuple(0.8 * np.asarray(book.TAU_MAX)), rel=1e-15)
    assert defaults["seeds"] == range(6)
    assert defaults["per_period"] == 200


def test_design_excitation_keeps_the_torques_within_tau_max():
    """With a shoulder limit of 11.8 N m, about the arm's largest gravity torque, the limit
    binds: the design's torques (by Pinocchio, at its 20 samples) reach it and stay below."""
    from pelican_pin import pin_face

    tau_max = np.array([11.8, 12.0])
    # two seeds: a start that ends on the limit may miss it by rounding and be dropped
    exc = I.design_excitation(seeds=(0, 1), harmonics=2, per_period=20, tau_max=tau_max)
    peak = np.abs(pin_face.torque(*exc(exc.samples(per_period=20)))).max(axis=0)
    # the design meets the limit in the closed form; rnea agrees to ~1e-14 relative
    assert (peak <= tau_max * (1 + 1e-9)).all()
    assert peak[0] > 0.95 * tau_max[0]  # the limit is active, not slack


def test_a_design_ending_on_a_limit_to_rounding_is_kept():
    """One harmonic, 10 samples: SLSQP ends each of these starts on the elbow's torque limit.
    An exact ``>= 0`` test kept seeds 0 and 3 (2 alone with OMP_NUM_THREADS=1), by which side
    of the limit rounding fell; within FEASIBLE_TOL every start is kept, and within limits."""
    from pelican_pin import pin_face

    for seed in range(6):
        exc = I.design_excitation(seeds=(seed,), harmonics=1, per_period=10)
        q, dq, ddq = exc(exc.samples(per_period=10))
        tau = np.abs(pin_face.torque(q, dq, ddq)).max(axis=0)
        assert (tau <= np.array([120.0, 12.0]) * (1 + 1e-8)).all()  # 1e-9 and rnea's ~1e-14
        assert (np.abs(q).max(axis=0) <= 2.6 + 1e-8).all()


def test_design_excitation_accepts_weak_gravity():
    """Only g = 0 is refused: on Pluto (0.62 m/s²) the design is conditioned for that g
    (about 2.74 over seeds 0-2; bound with 9 % margin), not for Earth's."""
    from pelican_pin import PelicanParams

    g = 0.62
    exc = I.design_excitation(params=PelicanParams(g=g), seeds=(2,), harmonics=2, per_period=20)
    assert exc.condition(g=g, per_period=20) < 3.0
    assert exc.condition(per_period=20) > 10.0


def test_design_excitation_runs_slsqp_with_300_iterations_a_start(monkeypatch):
    """One SLSQP run (the docstring's method) per seed, each capped at 300 iterations: a start
    that does not converge costs a bounded time (the default design's starts take 49-259)."""
    import scipy.optimize

    real, calls = scipy.optimize.minimize, []

    def spy(fun, x0, **kwargs):
        calls.append((kwargs["method"], kwargs["options"]))
        return real(fun, x0, **kwargs)

    monkeypatch.setattr(scipy.optimize, "minimize", spy)
    # limits far away (no start ends on one), so both runs are feasible whatever the BLAS
    wide = {"q_max": 100.0, "dq_max": 100.0, "tau_max": 1e4}
    I.design_excitation(seeds=(0, 2), harmonics=1, per_period=10, **wide)
    assert calls == [("SLSQP", {"maxiter": 300})] * 2


def test_design_excitation_rejects_bad_options():
    with pytest.raises(PelicanError, match="harmonics must be an integer >= 1"):
        I.design_excitation(harmonics=0, seeds=())
    with pytest.raises(PelicanError, match="period must be a number > 0"):
        I.design_excitation(period=0.0, seeds=())
    # limits no motion can meet: a valid request that the optimisation cannot satisfy
    with pytest.raises(PelicanError, match="no feasible excitation found"):
        I.design_excitation(seeds=(0,), harmonics=1, per_period=3, dq_max=1e-9, tau_max=1e-6)


def test_design_excitation_checks_every_argument_before_optimising(monkeypatch):
    """Bad seeds and limits are refused at once, saying what is accepted (they gave numpy's
    errors, or 4 s of optimisation and then "no feasible excitation found")."""

    def must_not_run(*args, **kwargs):
        raise AssertionError("optimised before checking the arguments")

    monkeypatch.setattr("pelican_pin._extras.require", must_not_run)
    seeds = r"^seeds must be a non-empty sequence of integers >= 0 \(the random starts"
    cases = [
        ({"seeds": 5}, seeds),
        ({"seeds": ()}, seeds),
        ({"seeds": "012"}, seeds),
        ({"seeds": None}, seeds),
        ({"seeds": {1, 2}}, seeds),
        ({"seeds": [-1]}, r"^seeds\[0\] must be an integer >= 0, got -1"),
        ({"seeds": [0, 1.5]}, r"^seeds\[1\] must be an integer >= 0, got 1\.5"),
        ({"seeds": [True]}, r"^seeds\[0\] must be an integer >= 0"),
        ({"seeds": np.array([0.5])}, r"^seeds\[0\] must be an integer >= 0"),
    ]
    for name, unit in (("q_max", "rad"), ("dq_max", "rad/s"), ("tau_max", "N m")):
        match = rf"^{name} must be a finite number > 0 \({unit}\) or a pair of them \(joint 1"
        for bad in (
            "x",
            "ab",
            -1,
            0,
            math.nan,
            math.inf,
            True,
            None,
            (1, 2, 3),
            (0, 0),
            (1.0, -1.0),
            (1.0, math.nan),
            [[1, 2]],
            (True, True),
            np.arange(100),
        ):
            cases.append(({name: bad}, match))
    for kw, match in cases:
        with pytest.raises(PelicanError, match=match):
            I.design_excitation(**kw)
    with pytest.raises(PelicanError, match=r"got shape \(100,\)$"):  # not 100 numbers
        I.design_excitation(tau_max=np.arange(100))
    # up to ten numbers are shown as given, more by their shape
    with pytest.raises(PelicanError, match=r"got array\(\[ 1,  2,  3,.* 10\]\)$"):
        I.design_excitation(tau_max=np.arange(1, 11))
    with pytest.raises(PelicanError, match=r"got shape \(11,\)$"):
        I.design_excitation(tau_max=np.arange(1, 12))


def test_design_excitation_takes_limits_as_numbers_or_pairs_and_seeds_as_sequences():
    """A limit is a number or one per joint; numpy scalars, arrays and ranges are accepted, and
    give the same excitation as the equal Python values."""
    kw = {"harmonics": 2, "per_period": 20}
    ref = I.design_excitation(seeds=(2,), **kw)
    same = I.design_excitation(
        seeds=np.array([2]),
        q_max=(2.6, np.float64(2.6)),
        dq_max=[0.8 * 2 * math.pi] * 2,
        tau_max=np.array([120, 12]),
        **kw,
    )
    assert same == ref
    assert I.design_excitation(seeds=range(2, 3), q_max=np.float64(2.6), **kw) == ref


def test_an_excitation_and_its_mirror_image_are_one_design():
    """q(t) and -q(t): τ is odd in (q, q̇, q̈), so the regressor changes sign and its condition
    number, the peaks and every limit stay; design_excitation returns the image whose shoulder
    offset is <= 0 (SLSQP ended the default design on the other image on another CPU)."""
    from pelican_pin.identification.excitation import _canonical

    mirror = I.Excitation(
        EXC.period,
        tuple(-v for v in EXC.offset),
        tuple(tuple(-v for v in row) for row in EXC.cos),
        tuple(tuple(-v for v in row) for row in EXC.sin),
    )
    assert mirror.condition() == pytest.approx(EXC.condition(), rel=1e-12)
    for a, b in zip(mirror.peaks(), EXC.peaks()):
        np.testing.assert_allclose(a, b, rtol=1e-12)
    x = np.array([0.5, -0.3, 1.0, -2.0])  # a positive shoulder offset: flipped, whole
    np.testing.assert_array_equal(_canonical(x), [-0.5, 0.3, -1.0, 2.0])
    for kept in (-x, np.array([0.0, 0.7, 1.0, 2.0])):  # <= 0: kept, whatever the elbow's
        np.testing.assert_array_equal(_canonical(kept), kept)


@pytest.mark.slow
def test_design_excitation_reproduces_the_shipped_one():
    """The one run with every default ends at a design as good as the shipped one, within the
    limits. Which of the neighbouring optima SLSQP reaches follows the BLAS's rounding (the
    CPU, its threads), and so do the coefficients: on one CPU they matched within 0.026 rad;
    on another the design came out mirrored (-q(t): design_excitation returns the image of
    shoulder offset <= 0) and shifted in time, amplitudes within 0.016 rad; there with one
    BLAS thread, another optimum, amplitudes within 0.10 rad and condition number 0.18 %
    higher. What held on all three: the offsets within 0.06 rad (the arm's mean pose) and the
    condition number within 0.5 % (1.1075 shipped). A different start ends elsewhere (e.g. an
    offset 1.1 rad off), and a wrong objective or limit elsewhere too."""
    exc = I.design_excitation()
    np.testing.assert_allclose(exc.offset, OFFSET, rtol=0, atol=0.06)
    assert exc.condition() == pytest.approx(EXC.condition(), rel=5e-3)
    peaks = exc.peaks(per_period=200)  # the design's own samples: within its limits
    assert (peaks.q <= 2.6 + 1e-9).all() and (peaks.dq <= 0.8 * 2 * math.pi + 1e-9).all()
    assert (peaks.tau <= np.array([120.0, 12.0]) * (1 + 1e-9)).all()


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


def test_per_period_has_a_maximum_not_a_memory_error():
    """10**10 samples asked numpy for 75 GB (MemoryError); the counts stop at MAX_SAMPLES."""
    from pelican_pin.identification.excitation import MAX_SAMPLES

    assert MAX_SAMPLES == 10_000_000
    calls = [EXC.samples, EXC.peaks, EXC.condition, lambda **kw: I.design_excitation(**kw)]
    for call in calls:
        for big in (MAX_SAMPLES + 1, 10**10, np.int64(10**12)):
            with pytest.raises(PelicanError, match=r"^per_period must be an integer <= 10,000,000"):
                call(per_period=big)


def test_the_condition_number_checks_g():
    for g in ("9.81", -1.0, 0, True, math.nan, None):
        with pytest.raises(PelicanError, match=r"^g must be a finite number > 0 \(gravity, m/s²\)"):
            EXC.condition(g=g)
    assert EXC.condition(g=np.float64(9.81)) == EXC.condition(g=9.81) == EXC.condition()
    assert EXC.condition(g=1.0) != EXC.condition()  # g scales the gravity columns of Y


def test_design_excitation_refuses_an_arm_without_gravity(monkeypatch):
    """With g = 0 the regressor's gravity columns vanish, log cond(Y) is inf at every point,
    and SLSQP returned its random start unchanged (condition number 6.47, not about 1.4)."""
    from pelican_pin import PelicanParams

    def must_not_run(*args, **kwargs):
        raise AssertionError("optimised an arm without gravity")

    monkeypatch.setattr("pelican_pin._extras.require", must_not_run)
    with pytest.raises(PelicanError, match=r"^design_excitation needs an arm with gravity"):
        I.design_excitation(params=PelicanParams(g=0.0), seeds=[0], per_period=50)
