"""Records of sampled motion and the simulated excitation experiment (identification.records)."""

import json
import math
import re

import numpy as np
import pytest

from pelican_pin import PELICAN, PelicanError
from pelican_pin import identification as I

SIGMA = (0.5, 0.05)
QUANTUM = 2 * math.pi / 2**14


@pytest.fixture(scope="module")
def clean():
    """2 periods of the simulated experiment, before the sensors (σ = 0, exact q)."""
    return I.simulate_excitation(periods=2, sigma=(0.0, 0.0), quantum=0.0)


def test_the_simulated_record(clean):
    per = round(I.EXCITATION.period / 1e-3)
    assert clean.t.shape == (2 * per,) and clean.q.shape == clean.tau.shape == (2 * per, 2)
    assert clean.dq is None
    np.testing.assert_allclose(np.diff(clean.t), 1e-3, rtol=1e-9)
    assert clean.meta["params"] == PELICAN.as_dict()
    assert clean.meta["period"] == I.EXCITATION.period
    assert clean.meta["saturated"] is False
    assert clean.meta["sigma"] == [0.0, 0.0] and clean.meta["quantum"] == 0.0


def test_noise_is_seeded_and_quantises_q(clean):
    a = clean.with_noise(sigma=SIGMA, quantum=QUANTUM, seed=1)
    b = clean.with_noise(sigma=SIGMA, quantum=QUANTUM, seed=1)
    np.testing.assert_array_equal(a.tau, b.tau)
    assert not np.array_equal(a.tau, clean.with_noise(seed=2).tau)
    np.testing.assert_allclose(a.q / QUANTUM, np.round(a.q / QUANTUM), atol=1e-9)
    assert np.abs(a.q - clean.q).max() <= QUANTUM / 2 + 1e-15
    np.testing.assert_allclose((a.tau - clean.tau).std(axis=0), SIGMA, rtol=0.1)
    exact = clean.with_noise(sigma=(0.0, 0.0), quantum=0.0)
    np.testing.assert_array_equal(exact.q, clean.q)
    np.testing.assert_array_equal(exact.tau, clean.tau)


def test_records_round_trip(tmp_path, clean):
    rec = clean.with_noise(sigma=SIGMA, quantum=QUANTUM, seed=1)
    path = rec.save_npz(tmp_path / "run.npz")
    back = I.Record.load_npz(path)
    for name in ("t", "q", "tau"):
        np.testing.assert_array_equal(getattr(back, name), getattr(rec, name))
    assert back.dq is None
    assert back.meta == json.loads(json.dumps(rec.meta))
    with_dq = I.Record(rec.t, rec.q, rec.tau, rec.q * 0.0).save_npz(tmp_path / "dq.npz")
    assert I.Record.load_npz(with_dq).dq.shape == rec.q.shape


def test_bad_records(tmp_path):
    bad = tmp_path / "bad.npz"
    np.savez(bad, t=np.arange(3.0))
    with pytest.raises(PelicanError, match=r"lacks the arrays \['q', 'tau'\]"):
        I.Record.load_npz(bad)
    with pytest.raises(PelicanError, match="cannot read"):
        I.Record.load_npz(tmp_path / "missing.npz")
    rec = I.Record(np.arange(3.0), np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(PelicanError, match="does not exist"):
        rec.save_npz(tmp_path / "missing" / "r.npz")
    with pytest.raises(PelicanError, match=r"identification record '.*r\.dat' must end in \.npz"):
        rec.save_npz(tmp_path / "r.dat")
    assert not (tmp_path / "r.dat").exists()


def test_bad_noise_and_runs(clean):
    with pytest.raises(PelicanError, match="sigma must be two standard deviations"):
        clean.with_noise(sigma=(1.0,), quantum=QUANTUM)
    with pytest.raises(PelicanError, match="quantum must be a resolution"):
        clean.with_noise(sigma=SIGMA, quantum=-1.0)
    with pytest.raises(PelicanError, match="seed must be an integer"):
        clean.with_noise(sigma=SIGMA, quantum=QUANTUM, seed=-2)
    with pytest.raises(PelicanError, match="periods must be an integer >= 1"):
        I.simulate_excitation(periods=0)
    with pytest.raises(PelicanError, match="dt must divide the period"):
        I.simulate_excitation(periods=1, dt=0.0007)
    with pytest.raises(PelicanError, match="params must be a PelicanParams"):
        I.simulate_excitation(periods=1, params="table 5.1")


def test_load_npz_refuses_a_single_npy_array(tmp_path):
    path = tmp_path / "q.npy"
    np.save(path, np.zeros((3, 2)))
    with pytest.raises(PelicanError, match=r"identification record .* is not an \.npz archive"):
        I.Record.load_npz(path)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"kp": True}, r"kp must be two numbers >= 0 \(one per joint\), got True"),
        ({"kv": (-1.0, 1.0)}, r"kv must be two numbers >= 0"),
        ({"kp": "ab"}, r"kp must hold real numbers"),
        ({"kp": (1.0, 2.0, 3.0)}, r"kp must be two numbers"),
        ({"dt": "0.001"}, r"dt must hold real numbers"),
        ({"dt": None}, r"dt must"),
        ({"excitation": None}, r"excitation must be an Excitation .*got NoneType"),
        (
            {"nominal": "book"},
            r"^nominal must be a PelicanParams \(the arm of the feed-forward model\) or None, got str$",
        ),
        ({"params": "book"}, r"^params must be a PelicanParams, got str$"),
        (
            {"periods": 2500},
            r"2501 periods \(2500 kept, 1 to settle\) of 4,000 steps is 10,004,000 steps; at most ",
        ),
    ],
)
def test_the_experiment_s_arguments_are_checked_before_the_run(kwargs, message):
    with pytest.raises(PelicanError, match=message):
        I.simulate_excitation(**kwargs)


def test_quantum_takes_numpy_scalars_as_every_other_number(clean):
    a = clean.with_noise(sigma=SIGMA, quantum=np.float32(QUANTUM), seed=3)
    b = clean.with_noise(sigma=SIGMA, quantum=float(np.float32(QUANTUM)), seed=3)
    np.testing.assert_array_equal(a.q, b.q)
    clean.with_noise(sigma=SIGMA, quantum=np.int64(0), seed=3)  # no rounding
    for bad in (True, "0.01", float("nan"), -1e-3):
        with pytest.raises(PelicanError, match="quantum must be a resolution >= 0"):
            clean.with_noise(sigma=SIGMA, quantum=bad)


def _save_with_meta(path, meta):
    """A three-sample record whose meta entry is the JSON of ``meta``."""
    zeros = np.zeros((3, 2))
    np.savez(path, t=np.arange(3.0), q=zeros, tau=zeros, meta=np.array(json.dumps(meta)))


@pytest.mark.parametrize(
    ("meta", "message"),
    [
        (
            {"params": {"l1": 0.26, "foo": 1}},
            r"its meta key 'params' must be the arm's parameters \(l1, l2, lc1, .*unexpected keyword argument 'foo'",
        ),
        ({"params": [0.26]}, r"its meta key 'params' must be the arm's parameters .*got \[0\.26\]"),
        (
            {"params": {**PELICAN.as_dict(), "m1": -1.0}},
            r"its meta key 'params' must be the arm's parameters .*m1",
        ),
        (
            {"period": "four"},
            r"its meta key 'period' must be a number of seconds > 0 or null, got 'four'",
        ),
        (
            {"period": -4.0},
            r"its meta key 'period' must be a number of seconds > 0 or null, got -4\.0",
        ),
        (
            {"period": True},
            r"its meta key 'period' must be a number of seconds > 0 or null, got True",
        ),
        (
            [1, 2],
            r"its meta entry must be a JSON object \(keys such as params, period\), got a list",
        ),
    ],
    ids=[
        "unknown-key",
        "not-an-object",
        "not-an-arm",
        "period-text",
        "period-negative",
        "period-bool",
        "list",
    ],
)
def test_a_malformed_meta_is_refused_naming_the_file_and_key(tmp_path, meta, message):
    # These were TypeError, ValueError and AttributeError tracebacks in `pelican-pin identify`.
    path = tmp_path / "bad-meta.npz"
    _save_with_meta(path, meta)
    with pytest.raises(PelicanError, match=rf"^{re.escape(str(path))}: " + message):
        I.Record.load_npz(path)


def test_a_well_formed_meta_is_kept(tmp_path):
    meta = {"params": PELICAN.replace(m2=3.0).as_dict(), "period": 4.0, "note": "any other key"}
    path = tmp_path / "good-meta.npz"
    _save_with_meta(path, meta)
    assert I.Record.load_npz(path).meta == meta
    _save_with_meta(path, {"period": None})
    assert I.Record.load_npz(path).meta == {"period": None}


def test_seeds_are_checked_before_the_run_and_kept_as_integers(tmp_path, monkeypatch, clean):
    """A seed of -1 was refused after the 3.7 s run; a numpy integer seed was kept as such in
    meta, and save_npz then raised json's TypeError."""
    from pelican_pin import sim

    def must_not_run(*args, **kwargs):
        raise AssertionError("simulated before checking the seed")

    with monkeypatch.context() as m:
        m.setattr(sim, "simulate", must_not_run)
        with pytest.raises(PelicanError, match=r"^seed must be an integer >= 0, got -1$"):
            I.simulate_excitation(periods=1, seed=-1)
    noisy = clean.with_noise(seed=np.int64(3))
    assert type(noisy.meta["seed"]) is int and noisy.meta["seed"] == 3
    back = I.Record.load_npz(noisy.save_npz(tmp_path / "s.npz"))
    assert back.meta["seed"] == 3 and np.array_equal(back.tau, noisy.tau)
    assert np.array_equal(noisy.tau, clean.with_noise(seed=3).tau)


@pytest.mark.parametrize("meta", [{"k": np.float32(1.0)}, {"k": {1, 2}}, {"k": b"x"}])
def test_a_meta_that_is_not_json_is_refused_when_saving(tmp_path, meta):
    rec = I.Record(np.arange(3.0), np.zeros((3, 2)), np.zeros((3, 2)), None, meta)
    with pytest.raises(PelicanError, match=r"^the record's meta must be JSON \(numbers, "):
        rec.save_npz(tmp_path / "m.npz")
    assert not (tmp_path / "m.npz").exists()


@pytest.mark.parametrize(
    "arrays",
    [
        {"t": np.arange(4.0), "q": np.zeros((4, 2, 3)), "tau": np.zeros((4, 2, 3))},
        {"t": np.arange(4.0), "q": np.zeros((4, 2)), "tau": np.zeros((4, 3))},
        {"t": np.arange(4.0), "q": np.zeros((5, 2)), "tau": np.zeros((5, 2))},
        {"t": np.zeros((4, 1)), "q": np.zeros((4, 2)), "tau": np.zeros((4, 2))},
        {"t": np.arange(4.0), "q": np.zeros(2), "tau": np.zeros(2)},
        {"t": np.arange(4.0), "q": np.zeros((4, 2)), "tau": np.zeros((4, 2)), "dq": np.zeros(4)},
    ],
)
def test_a_record_s_arrays_must_have_the_joints_last_and_one_shape(tmp_path, arrays):
    path = tmp_path / "r.npz"
    np.savez(path, **arrays)
    with pytest.raises(PelicanError, match=r"r\.npz: an identification record holds t \(N,\)"):
        I.Record.load_npz(path)


def test_a_batch_of_runs_with_the_joints_last_is_read(tmp_path):
    path = tmp_path / "b.npz"
    np.savez(path, t=np.arange(4.0), q=np.ones((4, 3, 2)), tau=np.ones((4, 3, 2)))
    assert I.Record.load_npz(path).q.shape == (4, 3, 2)


def test_a_meta_holding_nan_is_saved_and_read_back(tmp_path):
    """Python's json writes and reads NaN: such a meta is not refused."""
    rec = I.Record(np.arange(3.0), np.zeros((3, 2)), np.zeros((3, 2)), None, {"note": math.nan})
    back = I.Record.load_npz(rec.save_npz(tmp_path / "n.npz"))
    assert math.isnan(back.meta["note"])
