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
