"""`pelican-pin identify` (pelican_pin.cli.identify): the report it prints and its parser."""

import argparse
import math

import numpy as np
import pytest

from pelican_pin import PelicanError, sim
from pelican_pin import identification as I
from pelican_pin.cli.identify import identify_report, register_cli
from pelican_pin.control import make_controller

SIGMA = (0.5, 0.05)
QUANTUM = 2 * math.pi / 2**14


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """4 periods of the simulated experiment with the sensors' noise, as a file."""
    rec = I.simulate_excitation(periods=4, sigma=SIGMA, quantum=QUANTUM, seed=1)
    return rec.save_npz(tmp_path_factory.mktemp("identify") / "run.npz")


def parser():
    p = argparse.ArgumentParser(prog="pelican-pin")
    register_cli(p.add_subparsers(dest="command"))
    return p


def test_the_report_of_a_record(record):
    text = identify_report(record)
    assert "condition number of the regressor" in text and "physically consistent" in text
    assert "4 periods averaged" in text and "rel. error" in text
    assert "energy form" in identify_report(record, form="energy")
    assert "local quartic fits" in identify_report(record, period=None)
    assert "local quartic fits" in identify_report(record, period=" None ")
    assert "4 periods averaged" in identify_report(record, period="4")
    assert "4 periods averaged" in identify_report(record, period=4.0)
    with pytest.raises(PelicanError, match="has no dq array"):
        identify_report(record, use_dq=True)
    with pytest.raises(
        PelicanError, match="period must be a number of seconds > 0, 'auto' or 'none'"
    ):
        identify_report(record, period="Four")


def test_the_report_simulates_the_excitation(tmp_path):
    text = identify_report(tmp_path / "excite.npz", excite=True, periods=2, seed=4)
    assert (tmp_path / "excite.npz").is_file()
    assert text.startswith("simulated 2 periods of the excitation")
    assert "2 periods averaged" in text


def test_the_output_folder_is_checked_before_the_simulation(tmp_path, monkeypatch):
    def must_not_run(*args, **kwargs):
        raise AssertionError("simulated before checking the output folder")

    monkeypatch.setattr(I, "simulate_excitation", must_not_run)
    with pytest.raises(PelicanError, match="does not exist"):
        identify_report(tmp_path / "missing" / "r.npz", excite=True)


def test_the_report_reads_a_simulation_run(tmp_path):
    """``pelican-pin simulate --out`` files hold t, q, tau and dq: computed torque along the
    reference trajectory (5.7), identified from q (local differentiation) or from q and q̇."""
    ctrl = make_controller("computed-torque")
    run = sim.simulate(ctrl, [0.0, 0.0], [0.0, 0.0], 3.0)
    path = run.save_npz(tmp_path / "track.npz")
    for kw in ({}, {"use_dq": True, "form": "energy"}):
        text = identify_report(path, **kw)
        assert "condition number of the regressor" in text and "rel. error" in text
    bad = tmp_path / "bad.npz"
    np.savez(bad, t=np.arange(3.0))
    with pytest.raises(PelicanError, match=r"lacks the arrays \['q', 'tau'\]"):
        identify_report(bad)
    with pytest.raises(PelicanError, match="cannot read"):
        identify_report(tmp_path / "missing.npz")


def test_the_parser_and_its_defaults():
    args = parser().parse_args(["identify", "run.npz"])
    assert args.run == "run.npz" and args.func.__module__ == "pelican_pin.cli.identify"
    assert (args.excite, args.periods, tuple(args.sigma), args.quantum, args.seed) == (
        False, 8, SIGMA, QUANTUM, 0,
    )  # fmt: skip
    assert (args.form, args.period, args.harmonics, args.smoothing, args.use_dq) == (
        "direct", "auto", 20, 0.1, False,
    )  # fmt: skip
    args = parser().parse_args(
        ["identify", "r.npz", "--excite", "--periods", "3", "--sigma", "1", "0.1", "--form",
         "energy", "--period", "none", "--use-dq", "--smoothing", "0.2", "--harmonics", "7"]
    )  # fmt: skip
    assert (args.excite, args.periods, args.sigma, args.form, args.period) == (
        True, 3, [1.0, 0.1], "energy", "none",
    )  # fmt: skip
    assert (args.use_dq, args.smoothing, args.harmonics) == (True, 0.2, 7)
    with pytest.raises(SystemExit):
        parser().parse_args(["identify", "r.npz", "--form", "power"])


def test_the_command_prints_the_report_and_returns_0(record, capsys):
    args = parser().parse_args(["identify", str(record), "--form", "energy"])
    assert args.func(args) == 0
    out = capsys.readouterr().out
    assert "energy form" in out and out.rstrip("\n") == identify_report(record, form="energy")


def test_a_failed_excite_run_keeps_the_old_file(tmp_path):
    target = tmp_path / "keep.npz"
    target.write_bytes(b"the previous record")
    with pytest.raises(PelicanError, match=r"harmonics must be an integer >= 1, got 0"):
        identify_report(target, excite=True, periods=1, harmonics=0)
    assert target.read_bytes() == b"the previous record"
    with pytest.raises(PelicanError, match=r"period must be a number of seconds"):
        identify_report(target, excite=True, periods=1, period="abc")  # before the simulation
    assert target.read_bytes() == b"the previous record"
    text = identify_report(target, excite=True, periods=1)
    assert text.splitlines()[0].endswith(f"; wrote {target}")
    assert "simulated 1 period of" in text and "1 period averaged" in text
    assert text.count("implied l1") == 1  # with its standard error; the verdict says no more


def test_the_experiment_s_options_need_excite(record):
    with pytest.raises(PelicanError, match=r"^periods, seed describe the simulated experiment"):
        identify_report(record, periods=3, seed=2)
    assert "physically consistent" in identify_report(record, periods=8, seed=0)  # defaults


def test_from_and_out_name_the_record_as_the_other_commands_do(record, tmp_path, capsys):
    from pelican_pin.cli import main

    assert main(["identify", "--from", str(record), "--form", "energy"]) == 0
    assert capsys.readouterr().out.rstrip("\n") == identify_report(record, form="energy")
    run = tmp_path / "run.npz"
    assert main(["identify", "--excite", "--out", str(run), "--periods", "1"]) == 0
    assert run.is_file() and f"; wrote {run}" in capsys.readouterr().out
    assert main(["identify", "--excite", "--periods", "1", "--seed", "3"]) == 0  # in memory
    out = capsys.readouterr().out
    assert "simulated 1 period of" in out and "wrote" not in out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"]


def test_excite_never_replaces_a_record_named_as_the_one_to_read(record, tmp_path, capsys):
    """``identify RUN.npz --excite``, RUN.npz existing: refused, the file untouched (it reads
    as "identify this record"); ``--out`` replaces it on purpose, and a new name is written."""
    from pelican_pin.cli import main

    kept = tmp_path / "measured.npz"
    kept.write_bytes(record.read_bytes())
    assert main(["identify", str(kept), "--excite", "--periods", "1"]) == 2
    err = capsys.readouterr().err
    assert f"{kept} exists, and with --excite RUN.npz names the record to write" in err
    assert "leave out --excite" in err and "name it with --out" in err
    assert kept.read_bytes() == record.read_bytes()
    new = tmp_path / "new.npz"
    assert main(["identify", str(new), "--excite", "--periods", "1"]) == 0 and new.is_file()
    assert main(["identify", "--out", str(kept), "--excite", "--periods", "1"]) == 0
    assert kept.read_bytes() != record.read_bytes()


@pytest.mark.parametrize(
    "argv, message",
    [
        (["r.npz", "--from", "s.npz"], r"RUN\.npz and --from both name the record: give one"),
        (["--from", "s.npz", "--out", "o.npz", "--excite"], r"--from and --out both name"),
        (["--excite", "--from", "s.npz"], r"--excite simulates the record and --from reads one"),
        (["--out", "o.npz"], r"--out writes the simulated record: give it with --excite"),
        ([], r"identify needs a record: --from RUN\.npz, or --excite to simulate one"),
    ],
)
def test_a_record_named_twice_or_not_at_all_is_refused(argv, message, tmp_path, capsys):
    from pelican_pin.cli import main

    args = parser().parse_args(["identify", *argv])
    with pytest.raises(PelicanError, match=message):
        args.func(args)
    assert main(["identify", *argv]) == 2
    assert "pelican-pin identify: error:" in capsys.readouterr().err


@pytest.mark.parametrize(
    "options, message",
    [
        (
            {"harmonics": 5000},
            r"^harmonics must be <= 1999 for 4000 samples per period \(2 harmonics \+ 1 <= the samples\), got 5000$",
        ),
        ({"harmonics": 0}, r"^harmonics must be an integer >= 1, got 0$"),
        ({"smoothing": 0.0}, r"^smoothing must be a number > 0 \(seconds\), got 0\.0$"),
        ({"form": "power"}, r"^form must be one of"),
        ({"interval": 0.0}, r"^interval must be a number > 0 \(seconds\), got 0\.0$"),
        ({"max_condition": 0.5}, r"^max_condition must be a number >= 1 "),
        ({"l2": -1.0}, r"^l2 must be a length > 0 \(m\) or None, got -1\.0$"),
        # the record it will make (40 periods of 4,000 samples) against the options: each ran
        # the whole simulation before its refusal (4-12 s at 8 periods)
        ({"period": "3"}, r"^with period = 3 s the record must hold whole periods of 3000 "),
        (
            {"period": 4.0, "periods": 40, "form": "energy", "interval": 50.0},
            r"^too few samples for the energy form: 1 windows of 50000 samples",
        ),
        (
            {"period": "none", "smoothing": 100.0, "periods": 8},
            r"^too few samples: 32000; local differ",
        ),
        ({"seed": -1}, r"^seed must be an integer >= 0, got -1$"),
        ({"periods": 0}, r"^periods must be an integer >= 1, got 0$"),
        ({"use_dq": True}, r"^--use-dq reads a recorded dq: the simulated record has none"),
        ({"g": -1.0}, r"^g must be a finite number > 0 \(gravity, m/s²\), got -1\.0$"),
        ({"g": math.nan}, r"^g must be a finite number > 0"),
        # a period that is not a number of seconds > 0: numpy's ValueError or OverflowError,
        # or messages such as "harmonics must be < -2000 for -4000 samples per period"
        ({"period": "nan"}, r"^period must be a number of seconds > 0, 'auto' or 'none', got 'n"),
        ({"period": "inf"}, r"^period must be a number of seconds > 0, 'auto' or 'none', got 'i"),
        ({"period": "0"}, r"^period must be a number of seconds > 0, 'auto' or 'none', got '0'$"),
        ({"period": "-4"}, r"^period must be a number of seconds > 0, 'auto' or 'none', got '-4"),
        ({"period": -4.0}, r"^period must be a number > 0 \(seconds\), got -4\.0$"),
        ({"period": math.inf}, r"^period must be a finite number, got inf$"),
        # the simulated record is made at 9.81: θ4 and θ5 came out 5 times off, "consistent"
        ({"g": 1.62}, r"^--g is the gravity to assume for a recorded run \(--from\)"),
        # options the chosen path does not read
        ({"period": "none", "harmonics": 3}, r"^--harmonics applies to a periodic record"),
        ({"smoothing": 1.5}, r"^--smoothing applies to local differentiation"),
        ({"interval": 0.5}, r"^--interval applies to the energy form \(--form energy\)$"),
    ],
)
def test_excite_checks_the_identification_s_options_before_simulating(
    options, message, monkeypatch
):
    """Before: 11 s of simulation (40 periods), then the error."""

    def must_not_run(*args, **kwargs):
        raise AssertionError("simulated before checking the options")

    monkeypatch.setattr(I, "simulate_excitation", must_not_run)
    options = {"periods": 40, **options}
    with pytest.raises(PelicanError, match=message):
        identify_report(None, excite=True, **options)


def test_a_file_whose_joints_are_not_its_last_axis_is_refused(tmp_path):
    """q and tau of shape (N, 2, 3) were read as a batch of 2 runs of 3 numbers, regrouped in
    pairs: a = 0.169 (true 0.335), d = 0.162 (0.0127), "physically consistent"."""
    t = np.arange(800) * 0.01
    q, dq, ddq = I.EXCITATION(t)
    from pelican_pin import analytic

    tau = analytic.torque(q, dq, ddq)
    path = tmp_path / "bad.npz"
    I.Record(t, np.stack([q] * 3, -1), np.stack([tau] * 3, -1)).save_npz(path)
    message = r"bad\.npz: an identification record holds .* it has t \(800,\), q \(800, 2, 3\)"
    for run in (None, 0):
        with pytest.raises(PelicanError, match=message):
            identify_report(path, run=run)


def test_one_experiment_option_is_named_in_the_singular(record):
    with pytest.raises(PelicanError, match=r"^seed describes the simulated experiment: give it "):
        identify_report(record, seed=2)


def test_g_is_the_record_s_or_given(tmp_path):
    # A record made under g = 1.62 m/s² (no meta) was identified with 9.81 and no warning:
    # θ4 and θ5 came out 83 % off. --g gives the g to assume.
    from pelican_pin import PELICAN, analytic
    from pelican_pin.params import PelicanParams

    moon = PELICAN.replace(g=1.62)
    t = np.arange(4000) * 1e-3
    m = I.EXCITATION(t)
    path = tmp_path / "moon.npz"
    np.savez(path, t=t, q=m.q, tau=analytic.torque(*m, params=moon))
    right = identify_report(path, period=4.0, g=1.62)
    assert "implied l1 = b/θ5 = 0.26 " in right
    assert "implied l1 = b/θ5 = 0.26 " not in identify_report(path, period=4.0)  # 9.81 assumed
    assert parser().parse_args(["identify", str(path), "--g", "1.62"]).g == 1.62
    assert parser().parse_args(["identify", str(path)]).g is None
    # a record whose arm has g = 0 cannot identify θ4, θ5 unless a g is given
    zero = I.Record(
        t, m.q, analytic.torque(*m, params=moon), meta={"params": PELICAN.replace(g=0.0).as_dict()}
    )
    zero_path = zero.save_npz(tmp_path / "zero.npz")
    with pytest.raises(
        PelicanError,
        match=r"recorded with g = 0 m/s\^2 \(its meta params\): without gravity θ4 and θ5 .*\(--g\)",
    ):
        identify_report(zero_path, period=4.0)
    assert "implied l1 = b/θ5 = 0.26 " in identify_report(zero_path, period=4.0, g=1.62)
    assert isinstance(PelicanParams(**zero.meta["params"]), PelicanParams)


def test_run_picks_one_run_of_a_batch_file(tmp_path):
    # "identify takes one run" with no way to choose, where animate and picture take --run K.
    ctrl = make_controller("computed-torque")
    two = sim.simulate(ctrl, [[0.0, 0.0], [0.2, -0.2]], [0.0, 0.0], 8.0)
    path = two.save_npz(tmp_path / "batch.npz")
    with pytest.raises(
        PelicanError,
        match=r"holds a batch of 2 runs \(shape \(2,\)\); choose one with --run K, 0 <= K < 2$",
    ):
        identify_report(path, use_dq=True)
    with pytest.raises(PelicanError, match=r"0 <= K < 2 \(got 2\)"):
        identify_report(path, use_dq=True, run=2)
    one = sim.simulate(ctrl, [0.2, -0.2], [0.0, 0.0], 8.0)
    single = one.save_npz(tmp_path / "one.npz")
    # run 1 of the batch is the run from (0.2, -0.2): the same report as that run alone
    assert identify_report(path, use_dq=True, run=1) == identify_report(single, use_dq=True)
    assert identify_report(path, use_dq=True, run=0) != identify_report(single, use_dq=True)
    with pytest.raises(PelicanError, match=r"one\.npz holds a single run; --run 1 does not exist"):
        identify_report(single, run=1)
    with pytest.raises(PelicanError, match=r"--run picks a run of a recorded file"):
        identify_report(None, excite=True, run=0)
    assert parser().parse_args(["identify", str(path), "--run", "1"]).which == 1


def test_a_batch_file_whose_arrays_differ_in_shape_is_refused(tmp_path):
    path = tmp_path / "odd.npz"
    t = np.arange(10) * 1e-3
    np.savez(path, t=t, q=np.zeros((10, 2, 2)), tau=np.zeros((10, 2)))
    with pytest.raises(
        PelicanError,
        match=r"odd\.npz: an identification record holds t \(N,\) and q, tau \(and dq\) of ",
    ):
        identify_report(path, run=1)


def test_interval_max_condition_and_l2_reach_the_estimate(record):
    # The command line had none of identify()'s interval, max_condition and l2.
    args = parser().parse_args(["identify", str(record)])
    assert (args.interval, args.max_condition, args.l2) == (0.1, 1e4, None)
    args = parser().parse_args(
        ["identify", str(record), "--interval", "0.2", "--max-condition", "inf", "--l2", "0.01"]
    )
    assert (args.interval, args.max_condition, args.l2) == (0.2, math.inf, 0.01)
    rec = I.Record.load_npz(record)
    kw = {"period": I.EXCITATION.period}
    for interval in (0.1, 0.2):
        est = I.identify(rec.t, rec.q, rec.tau, form="energy", interval=interval, **kw)
        text = identify_report(record, form="energy", interval=interval)
        assert f"{est.condition:.4g}" in text and f"{est.theta[0]:13.6e}" in text
    assert identify_report(record, form="energy", interval=0.2) != identify_report(
        record, form="energy"
    )
    # the book's lc2 = 0.0151 m: inside l2 = 0.26 m, outside 0.01 m
    assert identify_report(record, l2=0.26).endswith("\nphysically consistent")
    assert identify_report(record, l2=0.01).endswith("(fails: lc2 <= l2)")
    cond = I.identify(rec.t, rec.q, rec.tau, **kw).condition
    with pytest.raises(PelicanError, match=r"--max-condition inf\) to accept it$"):
        identify_report(record, max_condition=cond * 0.99)
    assert "condition number" in identify_report(record, max_condition=cond * 1.01)


@pytest.mark.parametrize(
    "options, message",
    [
        ({"harmonics": 3, "period": "none"}, r"^--harmonics applies to a periodic record"),
        ({"smoothing": 1.5}, r"^--smoothing applies to local differentiation"),
        ({"interval": 0.5}, r"^--interval applies to the energy form"),
    ],
)
def test_an_option_the_chosen_path_does_not_read_is_refused(record, options, message):
    """`identify run.npz --smoothing 1.5` gave the numbers of --smoothing 0.05 (a periodic
    record is differentiated by Fourier), and so on: each such option was ignored."""
    with pytest.raises(PelicanError, match=message):
        identify_report(record, **options)
    assert "local quartic fits" in identify_report(record, period="none", smoothing=0.2)
    assert "energy form" in identify_report(record, form="energy", interval=0.2)
    assert "Fourier to 5 harmonics" in identify_report(record, harmonics=5)


def test_the_command_s_errors_name_its_options(record, capsys):
    from pelican_pin.cli import main

    assert main(["identify", str(record), "--max-condition", "0.5"]) == 2
    err = capsys.readouterr().err
    assert "error: --max-condition must be a number >= 1" in err and "inf accepts any" in err
    assert "math.inf" not in err
    assert main(["identify", str(record), "--l2", "-1"]) == 2
    assert "error: --l2 must be a length > 0 (m)" in capsys.readouterr().err


def test_a_record_without_torques_is_refused(tmp_path):
    """A passive swing (τ = 0) gave θ = 0 ± 0, "implied l1 = nan" and numpy's warnings."""
    run = sim.simulate(make_controller("passive"), [2.0, 0.0], [0.0, 0.0], 3.0)
    path = run.save_npz(tmp_path / "passive.npz")
    message = r"^tau is zero throughout: τ = Y θ then holds for θ = 0"
    for form in ("direct", "energy"):
        with pytest.raises(PelicanError, match=message):
            identify_report(path, form=form)
