"""Results of a run (pelican_pin.sim.result): frozen arrays, the .npz file, energy and power."""

import json
import math

import numpy as np
import pytest

import pelican_pin._io
from pelican_pin import PELICAN, PelicanError, sim
from pelican_pin.control import PID, PDGravity

KP = np.diag([30.0, 30.0])
KV = np.diag([7.0, 3.0])
KI = np.diag([70.0, 100.0])
QD = np.array([math.pi / 10, math.pi / 30])


def near_set_point(rng, n, spread=0.4):
    """Starts within ±spread rad of QD: small enough that no torque exceeds 15 N m."""
    return QD + rng.uniform(-spread, spread, (n, 2)), rng.uniform(-1.0, 1.0, (n, 2))


def test_result_is_frozen_and_round_trips(tmp_path, rng):
    q0, dq0 = near_set_point(rng, 2)
    res = sim.simulate(PID(KP, KV, KI, QD), q0, dq0, 0.1)
    with pytest.raises(ValueError):
        res.q[0, 0, 0] = 1.0
    with pytest.raises(AttributeError):
        res.dt = 2.0
    path = res.save_npz(tmp_path / "run.npz")
    back = sim.SimResult.load_npz(path)
    for name in ("t", "q", "dq", "tau_cmd", "tau", "z", "qd"):
        assert np.array_equal(getattr(back, name), getattr(res, name))
    assert back.params == PELICAN and back.saturation.count == res.saturation.count
    assert back.controller == res.controller and back.method == "rk4"
    with np.load(path) as data:
        assert np.allclose(data["energy"], sim.energy(res))


def test_energy_needs_a_result():
    with pytest.raises(PelicanError, match="expected a SimResult"):
        sim.energy({"q": 1})


def interrupt_writes(monkeypatch):
    """Make every atomic write stop half-way (after the data, before the rename)."""

    def interrupted(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(pelican_pin._io.os, "fsync", interrupted)


def test_save_npz_is_atomic_and_checks_its_folder(tmp_path, rng):
    q0, dq0 = near_set_point(rng, 1)
    res = sim.simulate(PDGravity(KP, KV, QD), q0, dq0, 0.05)
    with pytest.raises(PelicanError, match="does not exist"):
        res.save_npz(tmp_path / "missing" / "run.npz")
    path = tmp_path / "run.npz"
    path.write_bytes(b"previous run")
    with pytest.MonkeyPatch.context() as mp:
        interrupt_writes(mp)
        with pytest.raises(KeyboardInterrupt):
            res.save_npz(path)
    assert path.read_bytes() == b"previous run"  # the old file, not half of the new one
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"]  # no temporary left
    res.save_npz(path)
    assert np.array_equal(sim.SimResult.load_npz(path).q, res.q)
    with pytest.raises(PelicanError, match=r"simulation file '.*run\.txt' must end in \.npz"):
        res.save_npz(tmp_path / "run.txt")  # (it was written, an npz by another name)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"]


def test_files_that_say_backend_still_load(tmp_path, rng):
    """Files written before ``face`` was the result's name for the model say ``backend``."""
    q0, dq0 = near_set_point(rng, 1)
    res = sim.simulate(PDGravity(KP, KV, QD), q0, dq0, 0.05, face="pinocchio")
    path = res.save_npz(tmp_path / "run.npz")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays["meta"]))
    assert meta["face"] == "pinocchio" and "backend" not in meta
    meta["backend"] = meta.pop("face")
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez(tmp_path / "old.npz", **arrays)
    back = sim.SimResult.load_npz(tmp_path / "old.npz")
    assert back.face == "pinocchio" and "backend" not in back.meta
    assert np.array_equal(back.q, res.q)


def test_load_npz_errors(tmp_path):
    np.savez(tmp_path / "bare.npz", t=np.zeros(3))
    with pytest.raises(PelicanError, match="is not a pelican-pin simulation file"):
        sim.SimResult.load_npz(tmp_path / "bare.npz")
    with pytest.raises(PelicanError, match="cannot read simulation file"):
        sim.SimResult.load_npz(tmp_path / "missing.npz")


def test_load_npz_names_what_a_file_that_is_not_a_run_lacks(tmp_path):
    """An identification record (meta, t, q, tau) or a file of meta and t only is refused with
    the entries it lacks, not a KeyError."""
    from pelican_pin.identification import Record

    meta = {"controller": "PD", "params": PELICAN.as_dict()}  # keys a run has too
    t = np.linspace(0.0, 1.0, 5)
    record = Record(t, np.zeros((5, 2)), np.zeros((5, 2)), meta=meta).save_npz(tmp_path / "id.npz")
    with pytest.raises(PelicanError, match="is not a pelican-pin simulation file: it lacks") as exc:
        sim.SimResult.load_npz(record)
    message = str(exc.value)
    assert "the arrays ['dq', 'tau_cmd', 'work', 'saturation_runs']" in message
    assert "the meta keys ['method', 'dt', 'steps', 'limits', 'saturation'" in message
    assert "'controller'" not in message.split("; a simulation file")[0]  # it has that one
    np.savez(tmp_path / "meta_t.npz", meta=np.array(json.dumps({"dt": 0.1})), t=t)
    with pytest.raises(PelicanError, match=r"lacks the arrays \['q', 'dq', 'tau_cmd'"):
        sim.SimResult.load_npz(tmp_path / "meta_t.npz")
    np.savez(tmp_path / "list.npz", meta=np.array("[1, 2]"), t=t)
    with pytest.raises(PelicanError, match="its meta entry is a JSON list"):
        sim.SimResult.load_npz(tmp_path / "list.npz")
    np.savez(tmp_path / "text.npz", meta=np.array("not json"), t=t)
    with pytest.raises(PelicanError, match="its meta entry is not JSON"):
        sim.SimResult.load_npz(tmp_path / "text.npz")


def test_load_npz_names_a_missing_saturation_entry(tmp_path, rng):
    q0, dq0 = near_set_point(rng, 1)
    path = sim.simulate(PDGravity(KP, KV, QD), q0, dq0, 0.02).save_npz(tmp_path / "run.npz")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays["meta"]))
    del meta["saturation"]["applied"]
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez(tmp_path / "cut.npz", **arrays)
    with pytest.raises(PelicanError, match=r"lacks the meta keys \['saturation.applied'\]"):
        sim.SimResult.load_npz(tmp_path / "cut.npz")


def test_power_is_the_dot_product_of_velocity_and_applied_torque(rng):
    q0, dq0 = near_set_point(rng, 3)
    res = sim.simulate(PID(KP, KV, KI, QD), q0, dq0, 0.1, record_every=10)
    want = res.dq[..., 0] * res.tau[..., 0] + res.dq[..., 1] * res.tau[..., 1]
    np.testing.assert_allclose(sim.power(res), want, rtol=1e-15, atol=1e-15)
    assert sim.power(res).shape == sim.energy(res).shape == (11, 3)


def test_load_npz_refuses_what_is_not_an_npz_archive(tmp_path):
    single = tmp_path / "q.npy"
    np.save(single, np.zeros((3, 2)))  # np.load gives an array, not an archive
    text = tmp_path / "run.npz"
    text.write_text("t,q1,q2\n0,0,0\n")  # np.load would call it pickled data
    for path in (single, text):
        with pytest.raises(PelicanError, match=r"is not an \.npz archive \(numpy\.savez's zip"):
            sim.SimResult.load_npz(path)
    with pytest.raises(PelicanError, match="cannot read simulation"):
        sim.SimResult.load_npz(tmp_path / "missing.npz")


def test_load_npz_takes_a_path_only():
    for bad in (None, True, 3, ""):
        with pytest.raises(PelicanError, match=r"^simulation file must be a file path"):
            sim.SimResult.load_npz(bad)


@pytest.fixture(scope="module")
def saved_run(tmp_path_factory):
    """A batch of 3 runs of PID (with a state z and a desired motion qd), as its arrays."""
    q0, dq0 = near_set_point(np.random.default_rng(5), 3)
    res = sim.simulate(PID(KP, KV, KI, QD), q0, dq0, 0.02)
    path = res.save_npz(tmp_path_factory.mktemp("run") / "run.npz")
    with np.load(path) as data:
        return res, {k: data[k] for k in data.files}


def tampered(tmp_path, arrays, meta=None, **changes):
    """The run's file with some meta keys (``meta``: {dotted key: value}) or arrays changed."""
    meta_dict = json.loads(str(arrays["meta"]))
    for key, value in (meta or {}).items():
        *outer, last = key.split(".")
        target = meta_dict
        for k in outer:
            target = target[k]
        target[last] = value
    path = tmp_path / "tampered.npz"
    np.savez(path, **{**arrays, **changes, "meta": np.array(json.dumps(meta_dict))})
    return path


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("dt", "0.001", r"'dt' must be a number > 0 \(s\), got '0\.001'"),
        ("dt", -1.0, r"'dt' must be a number > 0"),
        ("dt", None, r"'dt' must be a number > 0"),
        ("steps", 2.5, r"'steps' must be an integer >= 0, got 2\.5"),
        ("steps", [20], r"'steps' must be an integer >= 0"),
        ("method", 4, r"'method' must be a string, got 4"),
        ("face", None, r"'face' must be a string"),
        ("controller", {"a": 1}, r"'controller' must be a string"),
        ("params", [1, 2], r"'params' must be an object of the arm's parameters l1, l2"),
        ("params", {"l1": 0.26}, r"'params' must be an object of the arm's parameters"),
        ("params.mass", 1.0, r"'params' must be an object of the arm's parameters"),
        ("params.l1", "x", r"'params' is not an arm: PelicanParams\.l1 must be a real number"),
        ("params.m1", -1.0, r"'params' is not an arm: PelicanParams\.m1 must be > 0"),
        ("limits", "150", r"'limits' must be an object of the pairs effort, velocity"),
        ("limits.effort", 150, r"'limits' is not valid: JointLimits\.effort takes a pair"),
        ("limits.effort", [150], r"'limits' is not valid: JointLimits\.effort must be two"),
        ("limits.lower", [4, 4], r"'limits' is not valid: JointLimits\.lower must be < upper"),
        ("saturation.limits", [150], r"'saturation\.limits' must be a pair of numbers > 0"),
        ("saturation.limits", "ab", r"'saturation\.limits' must be a pair of numbers > 0"),
        ("saturation.applied", 1, r"'saturation\.applied' must be true or false, got 1"),
        ("saturation.count", [0, 0, 0], r"'saturation\.count' must be a pair of integers >= 0"),
        ("saturation.count", [0, -1], r"'saturation\.count' must be a pair of integers >= 0"),
        ("saturation.first_time", ["x", 1], r"'saturation\.first_time' must be a pair of times"),
        ("saturation.first_time", 0.0, r"'saturation\.first_time' must be a pair of times"),
        # loaded unchecked, then a raw "Unknown format code 'g'" from plot_run
        ("record_every", -3, r"'record_every' must be an integer >= 1, got -3"),
        ("record_every", 2.0, r"'record_every' must be an integer >= 1"),
        ("control_period", "soon", r"'control_period' must be null or a number > 0 \(s\)"),
        ("rtol", 0.0, r"'rtol' must be a number > 0"),
        ("atol", "1e-9", r"'atol' must be a number > 0"),
    ],
)
def test_load_npz_names_a_tampered_meta_entry(tmp_path, saved_run, key, value, match):
    """Each field gave its own TypeError, IndexError or ValueError; now a PelicanError naming
    the file and the entry."""
    path = tampered(tmp_path, saved_run[1], {key: value})
    with pytest.raises(PelicanError, match=r"tampered\.npz is not a valid simulation file: its "):
        sim.SimResult.load_npz(path)
    with pytest.raises(PelicanError, match=rf"its meta key {match}"):
        sim.SimResult.load_npz(path)


def test_load_npz_cross_checks_the_arrays(tmp_path, saved_run):
    """A short ``work`` array was loaded and failed only later, in power_residual."""
    res, arrays = saved_run
    t = arrays["t"].size
    cases = [
        ({"work": arrays["work"][:-1]}, rf"'work' must have shape \({t}, 3\).*got \({t - 1}, 3\)"),
        ({"t": arrays["t"][:-1]}, rf"'q' must have shape \(T, \*batch, 2\) with T = {t - 1}"),
        ({"t": arrays["t"][:, None]}, r"'t' must have shape \(T,\)"),
        ({"q": arrays["q"][..., :1]}, r"'q' must have shape \(T, \*batch, 2\)"),
        ({"dq": arrays["dq"][:, :2]}, rf"'dq' must have shape \({t}, 3, 2\)"),
        ({"tau_cmd": arrays["tau_cmd"][1:]}, r"'tau_cmd' must have shape"),
        ({"tau": arrays["tau"][0]}, r"'tau' must have shape"),
        ({"saturation_runs": np.zeros(4, bool)}, r"'saturation_runs' must have shape \(3,\)"),
        ({"saturation_runs": np.zeros(3)}, r"'saturation_runs' must hold booleans"),
        ({"z": arrays["z"][:-1]}, rf"'z' must have shape \({t}, 3, state_dim\)"),
        ({"qd": arrays["qd"][:2]}, rf"'qd' must have shape \(T, \.\.\., 2\), T = {t}"),
        ({"qd": np.zeros((t, 2, 2))}, r"'qd' must have shape .* broadcastable to q"),
        ({"q": arrays["q"].astype(str)}, r"'q' must hold real numbers, got <U"),
        ({"work": arrays["work"] + 0j}, r"'work' must hold real numbers, got complex128"),
        # a run backwards in time loaded, and animate failed with an IndexError
        ({"t": arrays["t"][::-1].copy()}, r"'t' must increase, got t\[0\] = 0\.02 s, t\[1\] ="),
        ({"t": np.r_[arrays["t"][:-1], np.nan]}, rf"'t' must hold finite times, got t\[{t - 1}\]"),
        # a NaN pose reached animate and picture, which said only "q contains NaN or inf"
        (
            {"q": np.where(arrays["t"][:, None, None] >= arrays["t"][5], np.nan, arrays["q"])},
            rf"'q' must hold finite angles, got NaN or inf at t = {arrays['t'][5]:g} s",
        ),
    ]
    for changes, match in cases:
        path = tampered(tmp_path, arrays, **changes)
        with pytest.raises(PelicanError, match=r"tampered\.npz is not a valid simulation file"):
            sim.SimResult.load_npz(path)
        with pytest.raises(PelicanError, match=match):
            sim.SimResult.load_npz(path)
    # the untouched arrays load, and give the run's energy balance
    back = sim.SimResult.load_npz(tampered(tmp_path, arrays))
    np.testing.assert_array_equal(sim.power_residual(back), sim.power_residual(res))
    assert back.meta == res.meta and back.saturation.runs.shape == (3,)


def test_load_npz_reads_a_single_run_without_state_or_goal(tmp_path):
    """Batch shape (), no z, no qd: the smallest file, with NaN first times."""
    res = sim.simulate(lambda t, q, dq: np.zeros(2), [0.1, 0.2], [0.0, 0.0], 0.01)
    back = sim.SimResult.load_npz(res.save_npz(tmp_path / "one.npz"))
    assert back.z is None and back.qd is None and back.work.shape == (11,)
    assert math.isnan(back.saturation.first_time[0])
    assert back.saturation.runs.shape == res.saturation.runs.shape  # (1,): frozen() of a ()
    np.testing.assert_array_equal(back.q, res.q)


def test_load_npz_names_a_truncated_file(tmp_path, saved_run):
    """A file cut in half still starts as a zip archive: numpy raised zipfile.BadZipFile."""
    from pelican_pin.identification import Record

    whole = tampered(tmp_path, saved_run[1]).read_bytes()
    cut = tmp_path / "cut.npz"
    cut.write_bytes(whole[: len(whole) // 2])
    with pytest.raises(PelicanError, match=r"^cannot read simulation file .*cut\.npz.*truncated"):
        sim.SimResult.load_npz(cut)
    with pytest.raises(PelicanError, match=r"^cannot read identification record .*truncated"):
        Record.load_npz(cut)


def test_a_pickled_run_stays_read_only(saved_run):
    """Sent to or from a worker process, a run came back with writeable arrays."""
    import pickle

    res, _ = saved_run
    back = pickle.loads(pickle.dumps(res))
    for name in ("t", "q", "dq", "tau_cmd", "tau", "work", "z", "qd"):
        a, b = getattr(back, name), getattr(res, name)
        np.testing.assert_array_equal(a, b)
        assert not a.flags.writeable, name
    assert not back.saturation.runs.flags.writeable
    np.testing.assert_array_equal(sim.power_residual(back), sim.power_residual(res))


def test_load_npz_refuses_meta_nested_past_python_s_recursion(tmp_path, saved_run):
    # json.loads raised RecursionError, past the ValueError caught
    path = tmp_path / "deep.npz"
    np.savez(path, **{**saved_run[1], "meta": np.array("[" * 100_000 + "]" * 100_000)})
    with pytest.raises(PelicanError, match=r"deep\.npz: its meta entry is not JSON: maximum"):
        sim.SimResult.load_npz(path)
