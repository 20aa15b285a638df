"""The reference trajectory (5.7), its torques and limits (pelican_pin.trajectory), with its
verify section (pelican_pin.verify.trajectory) and `pelican-pin plot reference`
(pelican_pin.cli.trajectory)."""

import ast
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import book
import pelican_pin._io
from pelican_pin import PELICAN, AnalyticFace, JointLimits, PelicanError
from pelican_pin import trajectory as T
from pelican_pin.cli import main
from pelican_pin.cli.trajectory import plot_reference
from pelican_pin.verify.trajectory import verify_section


def by_hand(t, b=book.B, c=book.C, omega=book.OMEGA):
    """Eq. (5.7) written out with the math module, one time at a time."""
    s = 1 - math.exp(-2.0 * t**3)
    return [b[i] * s + c[i] * s * math.sin(omega[i] * t) for i in range(2)]


def test_book_parameters():
    assert pytest.approx(book.B, rel=1e-15) == T.OFFSET
    assert pytest.approx(book.C, rel=1e-15) == T.AMPLITUDE
    assert T.OMEGA == book.OMEGA


def test_reference_matches_the_formula_written_out(rng):
    t = np.concatenate([[0.1, 0.5, 1.0, 2.0, 7.3], rng.uniform(0, 20, 200)])
    qd, _, _ = T.reference(t)
    np.testing.assert_allclose(qd, [by_hand(ti) for ti in t], rtol=1e-14, atol=1e-16)


def test_reference_shapes():
    for shape in [(), (5,), (3, 4)]:
        out = T.reference(np.full(shape, 1.5))
        for a in out:
            assert a.shape == (*shape, 2)
            assert a.dtype == np.float64
    assert T.reference(2).__len__() == 3
    motion = T.reference([0.5, 1.0])
    assert isinstance(motion, T.Motion)
    for name, a in zip(("q", "dq", "ddq"), motion):
        assert getattr(motion, name) is a


def test_reference_starts_at_rest():
    qd, dqd, ddqd = T.reference(0.0)
    assert np.all(qd == 0) and np.all(dqd == 0) and np.all(ddqd == 0)
    # and departs slowly: qd ~ 2 t³ (b + c sin ωt) near 0
    qd, _, _ = T.reference(1e-3)
    assert np.all(np.abs(qd) < 1e-8)


def test_reference_settles_about_b(rng):
    t = rng.uniform(3.0, 100.0, 1000)
    qd, dqd, _ = T.reference(t)
    b, c, w = (np.array(v) for v in (book.B, book.C, book.OMEGA))
    # e^{-2t³} < 1e-23 for t >= 3: qd = b + c sin ωt and q̇d = c ω cos ωt to rounding.
    np.testing.assert_allclose(qd, b + c * np.sin(w * t[:, None]), rtol=0, atol=1e-15)
    np.testing.assert_allclose(dqd, c * w * np.cos(w * t[:, None]), rtol=0, atol=1e-14)
    # The mean over 2π s (4 periods of joint 1, 3 of joint 2) is b: the "limit values b_i".
    ts = np.linspace(20.0, 20.0 + 2 * math.pi, 200_001)
    qs = T.reference(ts)[0]
    mean = np.trapezoid(qs, ts, axis=0) / (2 * math.pi)
    np.testing.assert_allclose(mean, book.B, atol=1e-9)


def test_derivatives_against_central_differences(rng):
    t = rng.uniform(0.0, 10.0, 1000)
    h = 1e-5
    qp, dqp, _ = T.reference(t + 2 * h)
    qm, dqm, _ = T.reference(t)
    _, dq0, ddq0 = T.reference(t + h)
    # O(h²) truncation with third derivatives of at most a few hundred: below 1e-8.
    np.testing.assert_allclose((qp - qm) / (2 * h), dq0, rtol=0, atol=1e-7)
    np.testing.assert_allclose((dqp - dqm) / (2 * h), ddq0, rtol=0, atol=1e-7)


@settings(max_examples=30, deadline=None)
@given(
    b=st.tuples(st.floats(-3, 3), st.floats(-3, 3)),
    c=st.tuples(st.floats(-2, 2), st.floats(-2, 2)),
    omega=st.tuples(st.floats(0, 10), st.floats(0, 10)),
    t=st.floats(0.0, 5.0),
)
def test_derivatives_for_any_parameters(b, c, omega, t):
    h = 1e-5
    kw = {"b": b, "c": c, "omega": omega}
    qp, dqp, _ = T.reference(t + 2 * h, **kw)
    qm, dqm, _ = T.reference(t, **kw)
    q0, dq0, ddq0 = T.reference(t + h, **kw)
    np.testing.assert_allclose(q0, by_hand(t + h, b, c, omega), rtol=1e-13, atol=1e-14)
    # Third derivatives reach ~(|b| + |c|)·(ω + 6)³ ≈ 1.3e4 here: truncation h²/6 · that ≈ 2e-7.
    np.testing.assert_allclose((qp - qm) / (2 * h), dq0, rtol=0, atol=1e-6)
    np.testing.assert_allclose((dqp - dqm) / (2 * h), ddq0, rtol=0, atol=1e-5)


def test_required_torque_equals_inverse_dynamics_and_rnea(rng, model):
    import pinocchio as pin

    from pelican_pin.pin_face import PinocchioFace

    t = rng.uniform(0.0, 10.0, 300)
    tau = T.required_torque(t)
    qd, dqd, ddqd = T.reference(t)
    np.testing.assert_allclose(tau, AnalyticFace().torque(qd, dqd, ddqd), rtol=0, atol=0)
    data = model.createData()
    rnea = np.array([pin.rnea(model, data, a, b, c) for a, b, c in zip(qd, dqd, ddqd)])
    # Torques ~10 N m: both evaluations agree to float64 rounding.
    np.testing.assert_allclose(tau, rnea, rtol=0, atol=1e-11)
    np.testing.assert_allclose(
        T.required_torque(t, face=PinocchioFace(model)), rnea, rtol=0, atol=0
    )
    np.testing.assert_allclose(T.required_torque(t[:20], face="pinocchio"), rnea[:20], atol=0)
    np.testing.assert_allclose(T.required_torque(t, face="analytic"), tau, rtol=0, atol=0)
    # Gravity dominates: at rest at the end point the torque is g(b + c sin ωt).
    assert np.abs(tau[:, 0]).max() > 5.0


def test_required_torques_inside_the_limits():
    peaks = T.peak_demands()
    assert peaks.effort_limit == book.TAU_MAX
    assert peaks.peak_torque[0] < book.TAU_MAX[0]
    assert peaks.peak_torque[1] < book.TAU_MAX[1]
    assert max(peaks.peak_speed) < 2 * math.pi
    assert peaks.within_limits
    # The values themselves (dense grid, step 1e-3 s; cross-checked on a 10x finer grid).
    t = np.linspace(0.0, 10.0, 100_001)
    fine = np.abs(T.required_torque(t)).max(axis=0)
    np.testing.assert_allclose(peaks.peak_torque, fine, rtol=1e-5)
    speed = np.abs(T.reference(t)[1]).max(axis=0)
    np.testing.assert_allclose(peaks.peak_speed, speed, rtol=1e-5)
    assert peaks.peak_torque == pytest.approx((9.04, 0.580), rel=2e-3)
    assert peaks.peak_speed == pytest.approx((1.40, 2.06), rel=3e-3)


def test_peak_demands_can_exceed_limits():
    tight = JointLimits(effort=(5.0, 0.5), velocity=(1.0, 1.0))
    peaks = T.peak_demands(limits=tight)
    assert not peaks.within_limits
    assert peaks.torque_ratio[0] > 1 and peaks.speed_ratio[1] > 1


def test_another_arm_by_params_as_by_face():
    """``params=`` as everywhere after the state arguments; a face it contradicts is refused."""
    heavy = PELICAN.replace(m2=3.0)
    t = np.linspace(0.0, 2.0, 21)
    by_face = T.required_torque(t, face=heavy)
    np.testing.assert_array_equal(T.required_torque(t, params=heavy), by_face)
    np.testing.assert_array_equal(T.required_torque(t, face=heavy, params=heavy), by_face)
    assert np.abs(by_face - T.required_torque(t)).max() > 1.0  # another arm, other torques
    assert T.peak_demands(params=heavy) == T.peak_demands(face=heavy)
    assert T.peak_demands(params=heavy).peak_torque != T.peak_demands().peak_torque
    with pytest.raises(PelicanError, match=r"describe two arms \(face vs params: m2 = "):
        T.required_torque(t, face=PELICAN, params=heavy)


def test_peak_demands_grid():
    p = T.peak_demands(t_final=2.5, dt=0.01)
    assert p.t_final == 2.5
    assert min(p.t_peak_torque) >= 0 and max(p.t_peak_torque) <= 2.5


def test_time_grid_ends_at_t_final():
    np.testing.assert_allclose(T.time_grid(t_final=1.0, dt=0.25), [0.0, 0.25, 0.5, 0.75, 1.0])
    grid = T.time_grid(t_final=1.0, dt=0.3)
    np.testing.assert_allclose(grid, [0.0, 0.3, 0.6, 0.9, 1.0])
    assert T.time_grid().size == 10_001


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: T.reference(-0.1), r"t must be >= 0 s"),
        (lambda: T.reference([0.0, np.nan]), r"t contains NaN or inf"),
        (lambda: T.reference("now"), r"t must hold real numbers"),
        (lambda: T.reference(1.0, b=(1.0, 2.0, 3.0)), r"b must have shape \(\.\.\., 2\)"),
        (lambda: T.reference(1.0, omega=[[1, 2], [3, 4]]), r"b, c and omega must each be a pair"),
        (lambda: T.required_torque(1.0, face="mujoco"), r"a face, got 'mujoco'"),
        (lambda: T.required_torque(1.0, face=object()), r"object lacks params, fk"),
        (lambda: T.peak_demands(t_final=0), r"t_final must be a number > 0 \(seconds\), got 0"),
        (lambda: T.peak_demands(dt=-1e-3), r"dt must be a number > 0 \(seconds\), got \-0\.001"),
        (lambda: T.peak_demands(t_final=math.inf), r"t_final must be a finite number, got inf"),
        (lambda: T.peak_demands(t_final=1e6, dt=1e-6), r"time steps is too many \(max 1e8\)"),
        (lambda: T.peak_demands(limits=(150, 15)), r"limits must be a JointLimits, got tuple"),
        (lambda: T.time_grid(t_final="10"), r"t_final must hold real numbers"),
        (lambda: verify_section(None, samples=0), r"samples must be an integer >= 1, got 0"),
        (lambda: verify_section(None, seed=-1), r"seed must be an integer >= 0, got \-1"),
        (lambda: plot_reference("figure.jpeg"), r"must end in one of \.png, \.pdf, \.svg"),
        (lambda: plot_reference("figure.png", dpi=5), r"dpi must be an int in \[20, 1200\], got 5"),
    ],
)
def test_bad_input_raises_pelican_error(call, match):
    with pytest.raises(PelicanError, match=match):
        call()


# --- pelican-pin verify -----------------------------------------------------------------------------


def test_verify_section(model):
    checks, extra = verify_section(model, 500, 0)
    assert checks and all(c.ok for c in checks), [c for c in checks if not c.ok]
    traj = extra["trajectory"]
    assert traj["effort_limit"] == list(book.TAU_MAX)  # read from the URDF
    assert traj["within_limits"] is True
    assert traj["max_abs_torque_vs_rnea"] <= 1e-11
    assert {"peak_torque", "peak_speed", "velocity_limit", "torque_ratio", "speed_ratio"} <= set(
        traj
    )


def test_verify_section_fails_against_lower_urdf_limits(model):
    import pinocchio as pin

    low = pin.Model(model)
    low.effortLimit = np.array([5.0, 15.0])
    checks, extra = verify_section(low, 50, 0)
    bad = [c.name for c in checks if not c.ok]
    assert bad == ["peak |τ1| along (5.7) <= effort limit (shoulder)"]
    assert extra["trajectory"]["within_limits"] is False


def test_verify_section_takes_params_by_position_or_name(model):
    from pelican_pin import PELICAN

    by_position, _ = verify_section(model, 20, 1, PELICAN)
    by_name, _ = verify_section(model, 20, 1, params=None)
    assert by_position == by_name


# --- pelican-pin plot reference ---------------------------------------------------------------------


def test_plot_reference_writes_a_png(tmp_path, capsys):
    from matplotlib.image import imread

    out = tmp_path / "fig55.png"
    assert main(["plot", "reference", "--out", str(out), "--t-final", "8"]) == 0
    assert str(out) in capsys.readouterr().out
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = imread(out)
    assert img.shape[0] >= 400 and img.shape[1] >= 600
    rgb = img[..., :3].reshape(-1, 3)
    assert rgb.std() > 0.05  # not a blank canvas
    assert len(np.unique((rgb * 255).astype(np.uint8), axis=0)) > 50  # curves, text, anti-aliasing


def test_plot_reference_draws_another_arm_s_torques(tmp_path, monkeypatch):
    seen = {}
    real = T.required_torque

    def spy(t, **kw):
        seen.update(kw)
        return real(t, **kw)

    monkeypatch.setattr(T, "required_torque", spy)
    assert main(["plot", "reference", "--out", str(tmp_path / "a.png"), "--params", "m2=3.0"]) == 0
    assert seen["face"] == PELICAN.replace(m2=3.0)
    with pytest.raises(PelicanError, match="unknown parameter 'M2'"):
        plot_reference(tmp_path / "b.png", params="M2=3")
    assert not (tmp_path / "b.png").exists()


def test_plot_reference_bad_arguments(tmp_path, capsys):
    assert main(["plot", "reference", "--out", str(tmp_path / "x.bmp")]) == 2
    assert "must end in" in capsys.readouterr().err
    assert main(["plot", "reference", "--out", str(tmp_path / "no" / "x.png")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["plot", "reference", "--out", str(tmp_path / "x.png"), "--t-final", "0"]) == 2
    assert "--t-final must be a number > 0" in capsys.readouterr().err  # (by its name)
    with pytest.raises(SystemExit):
        main(["plot", "reference"])  # --out is required


def test_plot_reference_without_matplotlib_names_the_extra(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # as if not installed
    out = tmp_path / "fig55.png"
    assert main(["plot", "reference", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pelican-pin plot: error:") and "needs matplotlib" in err
    assert "pip install 'pelican-pin[plot]'" in err
    assert not out.exists()
    with pytest.raises(PelicanError, match=r"pelican-pin\[plot\]"):
        plot_reference(out)


def test_plot_reference_checks_the_path_first_and_writes_atomically(monkeypatch, tmp_path):
    def no_work(*args, **kwargs):
        raise AssertionError("computed before the path was checked")

    with monkeypatch.context() as mp:
        mp.setattr(T, "reference", no_work)
        with pytest.raises(PelicanError, match="does not exist"):
            plot_reference(tmp_path / "missing" / "fig.png")
        with pytest.raises(PelicanError, match="is a folder"):
            plot_reference(tmp_path)
    out = tmp_path / "fig.svg"
    out.write_text("old figure", encoding="utf-8")

    def interrupted(fd):
        raise KeyboardInterrupt

    with monkeypatch.context() as mp:
        mp.setattr(pelican_pin._io.os, "fsync", interrupted)
        with pytest.raises(KeyboardInterrupt):
            plot_reference(out, t_final=1.0)
    assert out.read_text(encoding="utf-8") == "old figure"
    assert [p.name for p in tmp_path.iterdir()] == ["fig.svg"]  # no temporary file left
    assert plot_reference(out, t_final=1.0) == out
    assert out.read_text(encoding="utf-8").lstrip().startswith("<?xml")


# --- layers -----------------------------------------------------------------------------------------


def test_the_library_module_imports_neither_argparse_nor_matplotlib_nor_report():
    tree = ast.parse(Path(T.__file__).read_text(encoding="utf-8"))
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            imported |= {node.module or ""} | {alias.name for alias in node.names}
    assert not {"argparse", "matplotlib", "report", ".report", "Check"} & imported, imported
    assert not any(name.startswith("matplotlib") for name in imported)
    assert set(T.__all__) == {
        "AMPLITUDE", "OFFSET", "OMEGA", "Motion", "PeakDemands", "peak_demands", "reference",
        "required_torque", "time_grid",
    }  # fmt: skip


def test_plot_help(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["plot", "reference", "--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    assert "--out" in out and "--t-final" in out


def test_the_controllers_reference_gives_the_same_bits_as_reference():
    # book_reference is (5.7) for one float time without the checks: the default desired
    # motion of the tracking controllers, evaluated at every stage of a simulation.
    rng = np.random.default_rng(57)
    times = np.concatenate([rng.uniform(0.0, 20.0, 2000), np.linspace(0.0, 3.0, 301), [1e-9]])
    for t in times:
        for fast, checked in zip(T.book_reference(float(t)), T.reference(t), strict=True):
            assert fast.shape == (2,)
            np.testing.assert_array_equal(fast, checked)
    from pelican_pin.control import ComputedTorque

    ctrl = ComputedTorque(40.0, 7.0)
    for got, want in zip(ctrl.desired(1.3), T.reference(1.3), strict=True):
        np.testing.assert_array_equal(got, want)


def test_time_grid_s_last_sample_is_t_final_exactly():
    # 0.3 / 0.1 = 2.9999999999999996 and 3 * 0.1 = 0.30000000000000004: still 4 samples, the
    # last one t_final itself
    grid = T.time_grid(t_final=0.3, dt=0.1)
    assert grid.tolist() == [0.0, 0.1, 0.2, 0.3]
    grid = T.time_grid(t_final=0.7, dt=0.1)  # 0.7 / 0.1 = 6.999999999999999
    assert grid.size == 8 and grid[-1] == 0.7 and np.allclose(np.diff(grid), 0.1, atol=1e-15)
    grid = T.time_grid(t_final=0.25, dt=0.1)  # a shorter last step
    np.testing.assert_allclose(grid, [0.0, 0.1, 0.2, 0.25], rtol=0, atol=1e-16)
    assert grid[-1] == 0.25
    grid = T.time_grid()
    assert grid.size == 10_001 and grid[-1] == 10.0 and grid[1] == 1e-3


def test_peak_demands_defaults_and_where_the_peaks_are():
    p = T.peak_demands()
    assert (p.t_final, p.dt) == (10.0, 1e-3)
    t = T.time_grid(t_final=2.5, dt=0.01)
    p = T.peak_demands(t_final=2.5, dt=0.01)
    tau = np.abs(T.required_torque(t))
    _, dqd, ddqd = T.reference(t)
    for j in range(2):  # joint by joint, written out
        k = int(np.argmax(tau[:, j]))
        assert p.t_peak_torque[j] == t[k] and p.peak_torque[j] == tau[k, j]
        k = int(np.argmax(np.abs(dqd[:, j])))
        assert p.t_peak_speed[j] == t[k] and p.peak_speed[j] == abs(dqd[k, j])
        assert p.peak_acceleration[j] == np.abs(ddqd[:, j]).max()
    assert p.t_peak_torque != p.t_peak_torque[::-1]  # the two joints peak at different times


def test_time_grid_keeps_a_last_step_longer_than_rounding():
    # within 1e-9 dt of t_final the last step lands on it; beyond, a short last step is kept
    assert T.time_grid(t_final=3.0 + 0.5e-9, dt=1.0).tolist() == [0.0, 1.0, 2.0, 3.0 + 0.5e-9]
    grid = T.time_grid(t_final=3.0 + 1.5e-9, dt=1.0)
    assert grid.tolist() == [0.0, 1.0, 2.0, 3.0, 3.0 + 1.5e-9]
    grid = T.time_grid(t_final=1.0 + 5e-10, dt=1e-3)  # 5e-7 dt
    assert grid.size == 1002 and grid[-1] == 1.0 + 5e-10 and grid[-2] == 1.0


def test_time_grid_shorter_than_one_step_starts_at_0():
    # t_final within rounding of t = 0 (1e-12 <= 1e-9 dt) used to overwrite the only sample
    assert T.time_grid(t_final=1e-12, dt=1e-3).tolist() == [0.0, 1e-12]
    assert T.time_grid(t_final=0.5, dt=1.0).tolist() == [0.0, 0.5]
    assert T.time_grid(t_final=1e-300, dt=1.0).tolist() == [0.0, 1e-300]
    from pelican_pin import sim
    from pelican_pin.control import Passive

    run = sim.simulate(Passive(), [0.3, 0.0], [0.0, 0.0], 1e-9, dt=1.0)
    assert run.t.tolist() == [0.0, 1e-9] and run.steps == 1
    assert run.q[0].tolist() == [0.3, 0.0]


@settings(max_examples=200, deadline=None)
@given(st.floats(1e-12, 1e3), st.floats(1e-6, 1.0))
def test_time_grid_always_runs_from_0_to_t_final(t_final, dt):
    if t_final / dt > 1e6:
        return
    grid = T.time_grid(t_final=t_final, dt=dt)
    assert grid[0] == 0.0 and grid[-1] == t_final and grid.size >= 2
    assert np.all(np.diff(grid) > 0)


def test_the_reference_is_finite_at_any_time():
    # t⁴ e^{-2t³} overflowed into inf · 0 = NaN from t ~ 1e77 (t² e^{-2t³} from 1e154)
    b, c, w = np.array(book.B), np.array(book.C), np.array(book.OMEGA)
    for t in (1e80, 1e160, 1e300):
        qd, dqd, ddqd = T.reference(t)
        np.testing.assert_array_equal(qd, b + c * np.sin(w * t))  # the envelope is 1
        np.testing.assert_array_equal(dqd, c * w * np.cos(w * t))
        np.testing.assert_array_equal(ddqd, -c * w**2 * np.sin(w * t))
    # and the same bits as the formula written with t itself wherever that was finite
    t = np.linspace(0.0, 50.0, 5001)[:, None]
    e = np.exp(-2.0 * t**3)
    f, df, ddf = b + c * np.sin(w * t), c * w * np.cos(w * t), -c * w**2 * np.sin(w * t)
    ds, dds = 6.0 * t**2 * e, (12.0 * t - 36.0 * t**4) * e
    got = T.reference(t[:, 0])
    np.testing.assert_array_equal(got.q, (1.0 - e) * f)
    np.testing.assert_array_equal(got.dq, ds * f + (1.0 - e) * df)
    np.testing.assert_array_equal(got.ddq, dds * f + 2.0 * ds * df + (1.0 - e) * ddf)


def test_peak_demands_of_a_modified_reference():
    # reference and required_torque took b, c, omega; peak_demands did not (TypeError).
    b, c, omega = (0.0, 0.0), (math.pi / 4, math.pi / 9), (1.0, 3.0)
    p = T.peak_demands(t_final=4.0, dt=0.01, b=b, c=c, omega=omega)
    t = np.arange(401) * 0.01
    m = T.reference(t, b=b, c=c, omega=omega)
    tau = np.abs(T.required_torque(t, b=b, c=c, omega=omega))
    assert p.peak_torque == tuple(tau.max(axis=0)) and p.peak_speed == tuple(
        np.abs(m.dq).max(axis=0)
    )
    assert p.peak_acceleration == tuple(np.abs(m.ddq).max(axis=0))
    book_peaks = T.peak_demands(t_final=4.0, dt=0.01)
    assert book_peaks.peak_speed != p.peak_speed
    assert (
        T.peak_demands(t_final=4.0, dt=0.01, b=T.OFFSET, c=T.AMPLITUDE, omega=T.OMEGA) == book_peaks
    )
