"""The ``pelican-pin`` command line: entry points, the urdf command, errors."""

import dataclasses
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import pelican_pin
import pelican_pin._io
from pelican_pin import PELICAN, PelicanError, urdf_string
from pelican_pin.cli import main


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"pelican-pin {pelican_pin.__version__}"


def test_urdf_to_stdout_and_file(capsys, tmp_path):
    assert main(["urdf"]) == 0
    assert capsys.readouterr().out == urdf_string()
    out = tmp_path / "p.urdf"
    assert main(["urdf", "--out", str(out)]) == 0
    assert out.read_text(encoding="utf-8") == urdf_string()


def test_a_command_is_required(capsys):
    with pytest.raises(SystemExit) as exc:
        main([])
    assert exc.value.code == 2
    assert "COMMAND" in capsys.readouterr().err


def test_python_dash_m_runs_the_same_cli():
    run = subprocess.run(
        [sys.executable, "-m", "pelican_pin", "urdf"], capture_output=True, text=True, check=True
    )
    assert run.stdout == urdf_string()


def test_import_stays_light():
    code = (
        "import sys, pelican_pin; "
        "heavy = [m for m in ('meshcat', 'matplotlib', 'scipy', 'mujoco', 'numba', 'pinocchio') "
        "if m in sys.modules]; print(','.join(heavy))"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert run.stdout.strip() == ""


# --- pelican-pin urdf: --params, and the output path checked first -----------------------------


def test_urdf_params_writes_the_urdf_of_that_arm(capsys, tmp_path):
    assert main(["urdf", "--params", "m2=3.0", "l1=0.3"]) == 0
    assert capsys.readouterr().out == urdf_string(PELICAN.replace(m2=3.0, l1=0.3))
    arm = tmp_path / "arm.toml"
    arm.write_text("m2 = 3.0\n", encoding="utf-8")
    out = tmp_path / "arm.urdf"
    assert main(["urdf", "--params", str(arm), "--out", str(out)]) == 0
    assert out.read_text(encoding="utf-8") == urdf_string(PELICAN.replace(m2=3.0))


def test_urdf_set_rejects_bad_parameters(capsys, tmp_path):
    out = tmp_path / "arm.urdf"
    for bad, message in [
        ("mass=3", "unknown parameter 'mass'"),
        ("m2=heavy", "'heavy' is not a number"),
        ("m2=0", "m2 must be > 0"),
    ]:
        assert main(["urdf", "--params", bad, "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("pelican-pin urdf: error:") and message in err
        assert "accepted names: l1, l2, lc1, lc2, m1, m2, I1, I2, g" in err
    assert not out.exists()


def test_urdf_set_g_says_a_urdf_has_no_gravity(capsys):
    assert main(["urdf", "--params", "g=3.7"]) == 0
    captured = capsys.readouterr()
    assert captured.out == urdf_string()  # gravity is not part of the file
    assert "a URDF carries no gravity" in captured.err


def test_urdf_into_a_missing_folder_is_a_clean_error(capsys, tmp_path):
    target = tmp_path / "missing" / "p.urdf"
    assert main(["urdf", "--out", str(target)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pelican-pin urdf: error: cannot write")
    assert "does not exist" in err and not target.parent.exists()
    assert main(["urdf", "--out", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err


def test_urdf_where_no_file_can_be_made_is_a_clean_error_before_the_work(capsys, tmp_path):
    # os.access says yes to both; creating the file would fail (after the work, before)
    long_name = tmp_path / ("a" * 300 + ".urdf")
    assert main(["urdf", "--out", str(long_name)]) == 2
    assert "cannot write URDF file (--out)" in capsys.readouterr().err
    if Path("/proc").is_dir() and os.access("/proc", os.W_OK):  # Linux: /proc takes no files
        assert main(["urdf", "--out", "/proc/arm.urdf"]) == 2
        assert "cannot write URDF file (--out) '/proc/arm.urdf'" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []  # the probe file is gone


def test_urdf_is_written_atomically(monkeypatch, tmp_path):
    target = tmp_path / "p.urdf"
    target.write_text("the previous file", encoding="utf-8")

    def interrupted(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(pelican_pin._io.os, "fsync", interrupted)
    assert main(["urdf", "--params", "m2=3.0", "--out", str(target)]) == 130  # interrupted
    assert target.read_text(encoding="utf-8") == "the previous file"  # not half a new one
    assert [p.name for p in tmp_path.iterdir()] == ["p.urdf"]  # no temporary left behind


# --- missing extras: a clean error naming the extra, before any work ----------------------------


def run_without_matplotlib(*argv):
    """``pelican-pin argv`` in a fresh interpreter where matplotlib cannot be imported."""
    shim = (
        "import sys; sys.modules['matplotlib'] = None; "
        "from pelican_pin.cli import main; sys.exit(main(sys.argv[1:]))"
    )
    return subprocess.run(
        [sys.executable, "-c", shim, *argv], capture_output=True, text=True, timeout=120
    )


def test_plot_commands_without_matplotlib_name_the_extra(tmp_path):
    for argv in (
        ["plot", "reference", "--out", str(tmp_path / "ref.png")],
        ["simulate", "--t-final", "60", "--plot", str(tmp_path / "run.png")],  # 60 s: not simulated
    ):
        run = run_without_matplotlib(*argv)
        assert run.returncode == 2, run.stderr
        assert "needs matplotlib" in run.stderr and "pip install 'pelican-pin[plot]'" in run.stderr
        assert "Traceback" not in run.stderr and run.stdout == ""
    assert list(tmp_path.iterdir()) == []


def test_latex_prints_and_writes_the_derived_model(capsys, tmp_path):
    pytest.importorskip("sympy", reason="the optional extra 'symbolic' is not installed")
    assert main(["latex", "M", "g"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("M(q) = ") and "g(q) = " in text and r"\cos{\left(q_{2} \right)}" in text
    out = tmp_path / "model.tex"
    assert main(["latex", "--out", str(out)]) == 0
    assert out.read_text(encoding="utf-8").startswith("M(q) = ")
    assert main(["latex", "mass"]) == 2
    assert "unknown ['mass']" in capsys.readouterr().err
    assert main(["latex", "--out", str(tmp_path / "missing" / "m.tex")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_identify_excites_writes_and_identifies(capsys, tmp_path, monkeypatch):
    from pelican_pin import identification

    run = tmp_path / "run.npz"
    assert main(["identify", "--excite", str(run), "--periods", "1"]) == 0
    out = capsys.readouterr().out
    assert run.is_file() and "condition number of the regressor" in out
    assert "physically consistent" in out
    assert main(["identify", str(run), "--form", "energy"]) == 0
    assert "energy form" in capsys.readouterr().out

    def must_not_run(*args, **kwargs):
        raise AssertionError("simulated before checking the output folder")

    monkeypatch.setattr(identification, "simulate_excitation", must_not_run)
    assert main(["identify", "--excite", str(tmp_path / "missing" / "r.npz")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["identify", str(tmp_path / "none.npz")]) == 2


def test_the_library_log_is_shown_for_the_command_only(capsys):
    import logging

    log = logging.getLogger("pelican_pin")
    before = (log.level, list(log.handlers))
    assert main(["urdf"]) == 0
    assert (log.level, log.handlers) == before  # nothing left behind in the caller's process
    capsys.readouterr()


@pytest.mark.parametrize("word", ["-1e-3", "-2.5E+1", "-.5", "-3.", "-inf", "-NaN", "-1"])
def test_a_negative_number_with_an_exponent_is_a_value_not_an_option(word):
    import numpy as np

    from pelican_pin.cli import build_parser

    args = build_parser().parse_args(["simulate", "--dt", word])
    np.testing.assert_equal(args.dt, float(word))  # argparse alone: "-1e-3" an unknown option
    args = build_parser().parse_args(["picture", "--q", word, "0.5", "--out", "a.png"])
    np.testing.assert_equal(args.q, [float(word), 0.5])


def test_a_negative_dt_is_refused_by_the_check_not_by_the_parser(capsys):
    assert main(["simulate", "--dt", "-1e-3"]) == 2
    assert "dt must be a number > 0 (seconds), got -0.001" in capsys.readouterr().err
    with pytest.raises(SystemExit):  # a word that is neither stays an unknown option
        main(["simulate", "--dt", "-e3"])


@pytest.mark.parametrize(
    ("argv", "said"),
    [
        (["simulate", "--kp", "30,30"], "argument --kp: invalid float value: '30,30' "),
        (["simulate", "--kv", "7,", "3"], "argument --kv: invalid float value: '7,' "),
        (["simulate", "--qd", "1.5,-2e-1"], "argument --qd: expected 2 arguments "),
        (["picture", "--size", "300,200"], "argument --size: expected 2 arguments "),
    ],
)
def test_numbers_written_with_commas_are_told_how_to_write_them(argv, said, capsys):
    """argparse said only "invalid float value: '30,30'" (or "expected 2 arguments")."""
    with pytest.raises(SystemExit):
        main(argv)
    numbers = " ".join(w for w in argv[2].split(",") if w)
    hint = f"(write numbers without commas, separated by spaces: {numbers})"
    assert capsys.readouterr().err.rstrip().endswith(said + hint)


def test_a_number_that_is_wrong_otherwise_gets_no_comma_hint(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--kp", "3O", "--qd", "1,2"])
    assert capsys.readouterr().err.rstrip().endswith("argument --kp: invalid float value: '3O'")
    assert main(["urdf", "--params", "m1=1,m2=2"]) == 0  # (NAME=VALUE lists take commas)
    capsys.readouterr()
    from pelican_pin.cli import build_parser

    with pytest.raises(SystemExit):  # a parser used after main() reads no words of main's
        build_parser().parse_args(["simulate", "--kp", "x", "--qd", "1,2"])
    assert capsys.readouterr().err.rstrip().endswith("invalid float value: 'x'")


@pytest.mark.parametrize(
    "argv, message",
    [
        # animate wrote its page over the run it read, and exited 0
        (["animate", "--from", "{run}", "--out", "{run}"], r"HTML file .* must end in \.html"),
        (["animate", "--from", "{page}", "--out", "{page}"],
         r"--from and --out name the same file"),
        (["picture", "--from", "{run}", "--out", "{run}"], r"--from and --out name the same file"),
        # simulate wrote the run, then the figure over it ("wrote same.png" twice)
        (["simulate", "--out", "{dir}/same.png", "--plot", "{dir}/same.png"],
         r"simulation file \(--out\) .*same\.png' must end in \.npz"),
        (["simulate", "--out", "{dir}/run.txt"], r"must end in \.npz"),
        (["identify", "--excite", "--out", "{dir}/r.txt"], r"identification record .* \.npz"),
        (["verify", "--urdf", "{urdf}", "--json", "{dir}/./arm.urdf"],
         r"the JSON report .*arm\.urdf' must end in \.json"),
        (["verify", "--urdf", "{urdf}", "--json", "{dir}/urdf-link.json"],
         r"--urdf and --json name the same file"),
        # urdf wrote the URDF over its --params file; verify its report over a second one
        (["urdf", "--params", "{a}", "--out", "{a}"], r"URDF file \(--out\) .* must end in \.urdf"),
        (["urdf", "--params", "{a}", "--out", "{dir}/a-link.urdf"],
         r"--params .*a\.json and --out name the same"),
        # simulate and plot reference wrote over a --params file through a link
        (["simulate", "--params", "{a}", "--t-final", "0.01", "--out", "{dir}/a-link.npz"],
         r"--params .*a\.json and --out name the same"),
        (["plot", "reference", "--params", "{a}", "--out", "{dir}/a-link.png"],
         r"--params .*a\.json and --out name the same"),
        # a stream: the file it is open on would be replaced (`urdf --out /dev/stdout >> log`)
        (["urdf", "--out", "{dir}/stdout-link.urdf"], r"is a stream \(standard output or a file"),
        (["verify", "--params", "{a}", "{c}", "--json", "{c}"],
         r"--params .*c\.json and --json name the same file"),
    ],
)  # fmt: skip
def test_an_output_is_never_written_over_an_input_or_another_output(
    argv, message, tmp_path, capsys
):
    import numpy as np

    from pelican_pin import sim
    from pelican_pin.control import make_controller

    run = sim.simulate(make_controller("pd"), [0, 0], [0, 0], 0.01).save_npz(tmp_path / "run.npz")
    page = tmp_path / "page.html"
    page.write_text("a page")
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(urdf_string(PELICAN))
    a, c = tmp_path / "a.json", tmp_path / "c.json"
    a.write_text('{"m2": 3.0}')
    c.write_text('{"l1": 0.3}')
    for name, to in (("urdf-link.json", urdf), ("a-link.urdf", a), ("a-link.npz", a),
                     ("a-link.png", a), ("stdout-link.urdf", Path("/dev/stdout"))):  # fmt: skip
        (tmp_path / name).symlink_to(to)
    before = {p: p.read_bytes() for p in (run, page, urdf, a, c)}
    names = {"run": run, "page": page, "urdf": urdf, "dir": tmp_path, "a": a, "c": c}
    assert main([a.format(**names) for a in argv]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err), err
    assert {p: p.read_bytes() for p in before} == before
    listing = ["a-link.npz", "a-link.png", "a-link.urdf", "a.json", "arm.urdf", "c.json",
               "page.html", "run.npz", "stdout-link.urdf", "urdf-link.json"]  # fmt: skip
    assert sorted(p.name for p in tmp_path.iterdir()) == listing
    assert np.load(run)["t"].size == 11


@pytest.mark.parametrize("command, option", [("urdf", "--out"), ("verify", "--json")])
def test_a_params_file_whose_path_holds_an_equals_sign_is_not_written_over(
    command, option, tmp_path, capsys
):
    # a path with "=" was taken for NAME=VALUE pairs by the clash check, yet read as a file:
    # `urdf --params run=1/p.json --out run=1/p.json` wrote the URDF over it with exit 0
    folder = tmp_path / "run=1"
    folder.mkdir()
    arm = folder / "p.json"
    arm.write_text('{"m2": 3.0}')
    link = folder / ("p-link.urdf" if command == "urdf" else "p-link.json")  # (the suffix asked)
    link.symlink_to(arm)
    assert main([command, "--params", str(arm), option, str(link)]) == 2
    assert re.search(
        rf"--params .*p\.json and {option} name the same file", capsys.readouterr().err
    )
    assert arm.read_text() == '{"m2": 3.0}'
    assert sorted(p.name for p in folder.iterdir()) == sorted(["p.json", link.name])


def test_a_write_keeps_a_link_and_never_replaces_a_device_or_a_pipe(tmp_path):
    """The atomic write renamed its file over whatever was there: write_urdf('/dev/null'), as
    root, replaced the device with a plain file, and a symbolic link with a copy."""
    import stat

    from pelican_pin import write_urdf

    real = tmp_path / "real.urdf"
    real.write_text("old")
    link = tmp_path / "link.urdf"
    link.symlink_to(real.name)
    assert write_urdf(link) == link
    assert link.is_symlink() and real.read_text() == urdf_string(PELICAN)
    dangling = tmp_path / "dangling.urdf"
    dangling.symlink_to("new.urdf")
    write_urdf(dangling)
    assert dangling.is_symlink() and (tmp_path / "new.urdf").read_text() == urdf_string(PELICAN)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for target in (fifo, Path("/dev/null")):
        with pytest.raises(pelican_pin.PelicanError, match=r"it is not a regular file \(a device"):
            write_urdf(target)
    assert stat.S_ISFIFO(fifo.stat().st_mode) and stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "dangling.urdf", "fifo", "link.urdf", "new.urdf", "real.urdf",
    ]  # fmt: skip


@pytest.mark.parametrize("encoding", ["ascii", "latin-1"])
def test_a_terminal_that_cannot_encode_the_symbols_gets_question_marks(encoding):
    """PYTHONIOENCODING=ascii: verify died printing λ (exit 1, its "a check failed"), and
    identify --help on θ."""
    env = {**os.environ, "PYTHONIOENCODING": encoding}
    out = subprocess.run(
        [sys.executable, "-m", "pelican_pin", "identify", "--help"],
        capture_output=True, env=env, timeout=120, check=False,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr.decode(errors="replace")
    assert b"identification of ? = [a, b, d, m1 lc1" in out.stdout  # θ, written as ?


def test_the_streams_are_left_alone_where_they_encode_the_symbols():
    import io

    from pelican_pin.cli import _plain_streams

    ascii_out = io.TextIOWrapper(io.BytesIO(), encoding="ascii")
    utf8_out = io.TextIOWrapper(io.BytesIO(), encoding="utf-8")
    saved = sys.stdout, sys.stderr
    try:
        sys.stdout, sys.stderr = ascii_out, utf8_out
        _plain_streams()
    finally:
        sys.stdout, sys.stderr = saved
    assert (ascii_out.errors, utf8_out.errors) == ("replace", "strict")


def test_an_unknown_option_is_said_by_its_command_with_the_closest_name(capsys):
    # argparse said "pelican-pin: error: unrecognized arguments" with the top level's usage.
    with pytest.raises(SystemExit) as exit_:
        main(["simulate", "--kpp", "3"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "usage: pelican-pin simulate" in err
    assert (
        "pelican-pin simulate: error: unrecognized arguments: --kpp 3 (did you mean '--kp'?)" in err
    )
    with pytest.raises(SystemExit):
        main(["verify", "--sampels=3"])
    assert (
        "pelican-pin verify: error: unrecognized arguments: --sampels=3 (did you mean '--samples'?)"
        in capsys.readouterr().err
    )
    with pytest.raises(SystemExit) as exit_:
        main(["verfy"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert (
        "pelican-pin: error: unknown command 'verfy' (did you mean 'verify'?); the commands: verify, view"
        in err
    )
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0 and capsys.readouterr().out.startswith("pelican-pin ")


def test_a_reader_that_leaves_ends_the_command_quietly():
    # `pelican-pin verify | head -1` gave a BrokenPipeError traceback and exit 1 ("a check failed").
    read, write = os.pipe()
    os.close(read)  # the reader has gone before the first line
    try:
        done = subprocess.run(
            [sys.executable, "-m", "pelican_pin", "urdf"], stdout=write, stderr=subprocess.PIPE,
            text=True, timeout=120,
        )  # fmt: skip
    finally:
        os.close(write)
    assert done.returncode == 141, done.stderr
    assert "Traceback" not in done.stderr and "BrokenPipe" not in done.stderr


def test_verify_writes_its_json_report_though_the_table_s_reader_left(tmp_path):
    # `pelican-pin verify --json r.json | head -1` exited 141 before writing r.json
    read, write = os.pipe()
    os.close(read)
    report = tmp_path / "r.json"
    try:
        done = subprocess.run(
            [sys.executable, "-m", "pelican_pin", "verify", "--samples", "20", "--json",
             str(report)], stdout=write, stderr=subprocess.PIPE, text=True, timeout=300,
        )  # fmt: skip
    finally:
        os.close(write)
    assert done.returncode == 141, done.stderr
    assert json.loads(report.read_text())["ok"] is True


def test_a_library_message_naming_its_command_is_said_once(capsys):
    pytest.importorskip("sympy")
    assert main(["latex", "MM"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pelican-pin latex: error: unknown ['MM'] (did you mean 'M'?)")
    assert "latex: latex:" not in err and "error: latex:" not in err


def test_urdf_takes_params_as_every_command_does(capsys):
    with pytest.raises(SystemExit):  # --set was urdf's own second name for --params
        main(["urdf", "--set", "m2=3.0"])
    assert "unrecognized arguments: --set m2=3.0" in capsys.readouterr().err


def test_params_given_twice_are_merged(capsys):
    """`urdf --params m2=3 --params l1=0.3` kept only l1 (argparse's last value)."""
    assert main(["urdf", "--params", "m2=3", "--params", "l1=0.3"]) == 0
    assert capsys.readouterr().out == urdf_string(dataclasses.replace(PELICAN, m2=3.0, l1=0.3))
    assert main(["urdf", "--params", "m2=3", "--params", "m2=4"]) == 2
    assert "parameter m2 is given twice" in capsys.readouterr().err


@pytest.mark.parametrize("path", ["/dev/stdout", "/dev/stderr", "/dev/fd/1", "/proc/self/fd/1"])
def test_a_stream_is_not_an_output_file(path):
    """`urdf --out /dev/stdout >> log.txt` replaced log.txt by a new file (the atomic write
    renamed it over the file the descriptor was open on)."""
    from pelican_pin._io import output_path

    with pytest.raises(PelicanError, match=r"is a stream \(standard output or a file descriptor"):
        output_path(path, "URDF file")


@pytest.mark.parametrize(
    "argv, message",
    [
        (["latex", "--out", "{dir}/model.pdf"], r"LaTeX file \(--out\) .* must end in \.tex"),
        (["urdf", "--out", "{dir}/arm.txt"], r"URDF file \(--out\) .* must end in \.urdf or \.xml"),
        (["verify", "--json", "{dir}/report.txt"], r"the JSON report .* must end in \.json"),
    ],
)  # fmt: skip
def test_every_output_has_its_suffix(argv, message, tmp_path, capsys):
    assert main([a.format(dir=tmp_path) for a in argv]) == 2
    assert re.search(message, capsys.readouterr().err)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "argv, message",
    [
        (["verify", "--urdf", ""], r"error: the URDF path is empty; give the path of a \.urdf"),
        (["identify", ""], r"error: the path of the identification record is empty"),
    ],
)
def test_an_empty_input_path_is_said_to_be_empty(argv, message, capsys):
    """`verify --urdf ''` said "'.' is a folder", `identify ''` "[Errno 21] Is a directory"."""
    assert main(argv) == 2
    assert re.search(message, capsys.readouterr().err)
