"""The command ``pelican-pin simulate`` (pelican_pin.cli.sim): output, files, checks first."""

import re
import sys

import numpy as np
import pytest

from pelican_pin import sim
from pelican_pin.cli import main


def test_cli_unknown_controller(capsys):
    assert main(["simulate", "--controller", "lqr"]) == 2
    err = capsys.readouterr().err
    assert "unknown controller 'lqr'" in err and "computed-torque" in err and "pd-gravity" in err


def test_cli_bad_gain(capsys):
    assert main(["simulate", "--controller", "pd", "--kp", "1", "2", "3"]) == 2
    assert "--kp takes 1 or 2 numbers" in capsys.readouterr().err
    assert main(["simulate", "--controller", "pd", "--kp", "-1"]) == 2
    assert "kp must be positive definite" in capsys.readouterr().err
    assert main(["simulate", "--dt", "0"]) == 2


def test_cli_run_writes_npz_and_plot(tmp_path, capsys):
    out, fig = tmp_path / "run.npz", tmp_path / "run.png"
    code = main(
        ["simulate", "--controller", "computed-torque", "--reference", "--t-final", "0.5",
         "--q0", "0.1", "0", "--out", str(out), "--plot", str(fig)]
    )  # fmt: skip
    assert code == 0
    text = capsys.readouterr().out
    assert "ComputedTorque" in text and "never reached" in text
    res = sim.SimResult.load_npz(out)
    assert res.q.shape == (501, 2) and np.abs(res.error[-1]).max() < 1e-2
    assert fig.stat().st_size > 10_000 and fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the printed figures are the run's: the end state (it moved), its error, the peak torques
    assert np.abs(res.q[-1] - res.q[0]).min() > 0.1
    assert f"q(T)   = [{res.q[-1, 0]:+.6f}, {res.q[-1, 1]:+.6f}] rad\n" in text
    e = res.error
    assert (
        f"q~(T)  = [{e[-1, 0]:+.3e}, {e[-1, 1]:+.3e}] rad; max |q~| = {np.abs(e).max():.3e}" in text
    )
    peak = np.abs(res.tau).max(axis=0)
    assert peak.min() > 0.1 and f"max |tau| = [{peak[0]:.3f}, {peak[1]:.3f}] N m\n" in text


def test_cli_regulator_default_set_point_and_saturation(capsys):
    code = main(
        ["simulate", "--controller", "pd-gravity", "--qd", "1.5", "1.0", "--t-final", "0.2"]
    )
    assert code == 0
    assert "clipped" in capsys.readouterr().out


def test_cli_too_large_step_says_diverged(capsys):
    assert main(["simulate", "--controller", "pd", "--dt", "0.2"]) == 2
    warning, error = capsys.readouterr().err.splitlines()  # said before the run, then stopped
    assert warning.startswith("pelican-pin simulate: warning: dt = 0.2 s is too long for method")
    assert error.startswith("pelican-pin simulate: error: the simulation diverged at t = ")
    assert "use a smaller dt" in error and "--dt" in error


def test_cli_control_period(capsys, tmp_path):
    out = tmp_path / "run.npz"
    code = main(["simulate", "--t-final", "0.1", "--control-period", "0.005", "--out", str(out)])
    assert code == 0
    assert "control: sample and hold every 0.005 s (5 steps)" in capsys.readouterr().out
    assert sim.SimResult.load_npz(out).meta["control_period"] == pytest.approx(5e-3)
    assert main(["simulate", "--t-final", "0.1"]) == 0
    assert "control: continuous" in capsys.readouterr().out
    assert main(["simulate", "--t-final", "0.1", "--control-period", "0.0015"]) == 2
    assert "whole number of steps" in capsys.readouterr().err


# --- outputs and extras are checked before the simulation -------------------------------------------


def no_simulation(*args, **kwargs):
    raise AssertionError("the simulation ran before the outputs were checked")


def test_cli_plot_without_matplotlib_fails_before_simulating(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # as if not installed
    monkeypatch.setattr(sim, "simulate", no_simulation)
    fig = tmp_path / "run.png"
    assert main(["simulate", "--t-final", "20", "--plot", str(fig)]) == 2
    err = capsys.readouterr().err
    assert "needs matplotlib" in err and "pip install 'pelican-pin[plot]'" in err
    assert not fig.exists()


@pytest.mark.parametrize("option", ["--out", "--plot"])
def test_cli_outputs_into_a_missing_folder_fail_before_simulating(
    monkeypatch, tmp_path, capsys, option
):
    monkeypatch.setattr(sim, "simulate", no_simulation)
    name = "run.npz" if option == "--out" else "run.png"
    assert main(["simulate", option, str(tmp_path / "missing" / name)]) == 2
    err = capsys.readouterr().err
    assert "does not exist" in err and "missing" in err


def test_cli_plot_suffix_is_checked_before_simulating(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(sim, "simulate", no_simulation)
    assert main(["simulate", "--plot", str(tmp_path / "run.bmp")]) == 2
    assert "must end in one of .png, .pdf, .svg" in capsys.readouterr().err


def test_cli_simulate_params(capsys):
    assert main(["simulate", "--t-final", "0.05", "--params", "m2=3.0"]) == 0
    assert "arm: Table 5.1 with m2 = 3" in capsys.readouterr().out
    assert main(["simulate", "--t-final", "0.05", "--params", "mass=3.0"]) == 2
    assert "unknown parameter 'mass'" in capsys.readouterr().err


def test_cli_face_and_no_saturate(capsys):
    argv = ["simulate", "--t-final", "0.05", "--qd", "1.5", "1.0", "--face", "pinocchio"]
    assert main([*argv, "--no-saturate"]) == 0
    out = capsys.readouterr().out
    assert "(rk4, pinocchio face)" in out and "exceeded (not clipped)" in out
    assert main([*argv, "--saturate"]) == 0
    assert "torque clipped" in capsys.readouterr().out
    assert main(["simulate", "--t-final", "0.05", "--face", "mujoco"]) == 2
    assert "face must be None, 'analytic', 'pinocchio', a PelicanParams" in capsys.readouterr().err


def test_cli_help_names_the_options_like_simulate(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    text = capsys.readouterr().out
    for option in ("--t-final", "--dt", "--method", "--face", "--control-period", "--params"):
        assert option in text
    assert "--no-saturate" in text and "--backend" not in text


@pytest.mark.parametrize("face", ["analytic", "pinocchio"])
def test_cli_the_controller_s_model_is_the_arm_simulated(face, capsys):
    """Before: the controller kept Table 5.1's model, so computed torque on an arm with
    l1 = 0.5 ended 0.29 rad off its set point instead of converging."""
    argv = ["simulate", "--controller", "computed-torque", "--qd", "1.5708", "0", "--params",
            "l1=0.5", "m2=3.0", "--t-final", "5", "--face", face]  # fmt: skip
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "(simulated, and the controller's model)" in out
    line = next(x for x in out.splitlines() if x.startswith("q~(T)"))
    errors = [float(v) for v in re.findall(r"[-+]\d\.\d+e[-+]\d+", line.split(";")[0])]
    assert len(errors) == 2 and max(map(abs, errors)) < 1e-8, line


@pytest.mark.parametrize("controller", ["passive", "gravity"])
def test_cli_a_fixed_law_refuses_a_desired_motion(controller, capsys):
    # --qd and --reference were accepted and unused by passive.
    for goal in (["--qd", "1", "2"], ["--reference"]):
        assert main(["simulate", "--controller", controller, *goal]) == 2
        assert f"controller '{controller}' takes no desired motion" in capsys.readouterr().err


def test_cli_gravity_compensation_holds_every_pose(capsys):
    # τ = g(q) on the model simulated: the arm at rest stays where it is (5.3 with q̇ = 0).
    argv = ["simulate", "--controller", "gravity", "--q0", "0.7", "-1.1", "--t-final", "1"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "GravityCompensation(" in out and "q(T)   = [+0.700000, -1.100000] rad" in out


def test_cli_says_the_steps_it_took(capsys):
    # "1 steps of 1 s" was printed for a run of one 0.5 s step (t = [0, 0.5]).
    assert main(["simulate", "--t-final", "0.5", "--dt", "1"]) == 0
    assert (
        "1 step of 0.5 s (--t-final is shorter than --dt 1 s) (rk4, analytic face)"
        in capsys.readouterr().out
    )
    assert main(["simulate", "--t-final", "0.0105"]) == 0
    assert (
        "11 steps of 0.001 s, the last 0.0005 s (the run ends on --t-final)"
        in capsys.readouterr().out
    )
    assert main(["simulate", "--t-final", "0.01"]) == 0
    assert "\n10 steps of 0.001 s (rk4, analytic face)\n" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--t-final", "-1"], "--t-final must be a number > 0 (seconds), got -1.0"),
        (["--dt", "nan"], "--dt must be a finite number, got nan"),
        (["--control-period", "-0.01"], "--control-period must be a number > 0 (seconds)"),
        (["--control-period", "0.0015"], "use e.g. 0.001, 0.002 s, or no control period"),
        (["--control-period", "20"], "the control period (20 s) is not shorter than the run"),
    ],
)
def test_cli_says_its_options_by_their_names(argv, message, capsys):
    # "t_final must be..." and "or None for continuous control" were the library's words.
    assert main(["simulate", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "t_final" not in err and "None" not in err


def test_the_arm_is_named_with_every_digit_that_differs(capsys):
    """``arm: Table 5.1 with m2 = 2.0458`` was printed for m2 = 2.0458001 (six digits)."""
    assert main(["simulate", "--t-final", "0.01", "--params", "m2=2.0458001"]) == 0
    out = capsys.readouterr().out
    assert "arm: Table 5.1 with m2 = 2.0458001 (simulated, and the controller's model)" in out
    assert "model m2 = 2.0458001 (Table 5.1: 2.0458)" in out  # the controller's line
