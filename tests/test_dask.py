"""Dask arrays in either face: a lazy dask array out, equal to the in-memory result."""

import contextlib
import re
import sys
import threading

import numpy as np
import pytest

from pelican_pin import PelicanError, PelicanParams, load_model
from pelican_pin import analytic as A
from pelican_pin import pin_face as P
from pelican_pin.pin_face import context as pin_context
from pelican_pin.quantities import FACE_QUANTITIES, QUANTITIES, SIZES
from states import VARIANT, make_arg

da = pytest.importorskip("dask.array", reason="the optional extra 'dask' is not installed")
dask = pytest.importorskip("dask")


def args_for(name, batch, rng):
    return [rng.uniform(-3, 3, (*batch, SIZES[k])) for k in QUANTITIES[name].args]


@pytest.mark.parametrize("name", list(QUANTITIES))
def test_dask_in_gives_a_lazy_dask_array_equal_to_the_in_memory_result(name, rng):
    args = args_for(name, (3000,), rng)
    lazy = getattr(A, name)(*[da.from_array(a, chunks=(700, -1)) for a in args])
    assert isinstance(lazy, da.Array)
    assert lazy.shape == (3000, *QUANTITIES[name].shape)
    np.testing.assert_array_equal(lazy.compute(), getattr(A, name)(*args))


def test_dask_broadcasting_mixed_inputs_and_params(rng):
    q = rng.uniform(-3, 3, (4, 500, 2))
    dq = rng.uniform(-3, 3, (500, 2))
    arm = PelicanParams(**VARIANT)
    lazy = A.coriolis(da.from_array(q, chunks=(2, 128, 2)), dq, params=arm)  # numpy + dask
    assert lazy.shape == (4, 500, 2, 2)
    np.testing.assert_array_equal(lazy.compute(), A.coriolis(q, dq, params=arm))


def test_dask_bad_shapes_raise_at_once_and_bad_values_when_computed(rng):
    q = da.zeros((10, 3), chunks=5)
    with pytest.raises(PelicanError, match=r"q must have shape \(\.\.\., 2\)"):
        A.inertia(q)
    bad = rng.uniform(-1, 1, (10, 2))
    bad[7, 1] = np.nan
    lazy = A.inertia(da.from_array(bad, chunks=5))
    with pytest.raises(PelicanError, match=r"^q contains NaN or inf"):
        lazy.compute()


@pytest.mark.parametrize("face", [A, P], ids=["analytic", "pinocchio"])
def test_ik_of_a_dask_target_is_lazy_and_equal_to_the_in_memory_result(face, rng):
    # ik read a dask target into memory (np.asarray of the whole array) on both faces.
    p = A.fk(rng.uniform(-3, 3, (40, 30, 2)))
    target = da.from_array(p, chunks=(7, 11, 2))
    lazy = face.ik(target)
    assert all(isinstance(x, da.Array) and x.shape == (40, 30, 2) for x in lazy)
    assert lazy.q_pos.chunks[:2] == target.chunks[:2]
    q_pos, q_neg = dask.compute(*lazy)
    mem = face.ik(p)
    np.testing.assert_array_equal(q_pos, mem.q_pos)
    np.testing.assert_array_equal(q_neg, mem.q_neg)
    assert (q_pos[..., 1] >= 0).all() and (q_neg[..., 1] <= 0).all()


def test_ik_of_a_dask_target_refuses_bad_shapes_at_once_and_far_targets_when_computed(rng):
    with pytest.raises(PelicanError, match=r"^p must have shape \(\.\.\., 2\)"):
        A.ik(da.zeros((3, 3)))
    with pytest.raises(PelicanError, match=r"^p must hold real numbers"):
        P.ik(da.zeros((3, 2), dtype=complex))
    p = A.fk(rng.uniform(-3, 3, (20, 2)))
    p[13] = [5.0, 5.0]  # 7.07 m away; the arm reaches 0.52 m
    lazy = A.ik(da.from_array(p, chunks=(5, 2)))  # no error yet: nothing is computed
    with pytest.raises(PelicanError, match=r"^target p is unreachable"):
        lazy.q_pos.compute()
    nan = A.ik(da.from_array(p, chunks=(5, 2)), on_unreachable="nan").q_neg.compute()
    assert np.isnan(nan).all(axis=-1).nonzero()[0].tolist() == [13]
    np.testing.assert_array_equal(
        np.delete(nan, 13, 0), np.delete(A.ik(p, on_unreachable="nan").q_neg, 13, 0)
    )


def test_out_with_a_dask_argument_is_refused_not_ignored(rng):
    # fk(dask_q, out=buf) left buf as it was, and accepted out="not an array"
    q = da.from_array(rng.uniform(-3, 3, (10, 2)), chunks=5)
    for out in (np.zeros((10, 2)), "not an array"):
        with pytest.raises(PelicanError, match=r"^out= takes no dask result: .*dask\.array\.store"):
            A.fk(q, out=out)
    with pytest.raises(PelicanError, match=r"^out= takes no dask result"):
        A.torque(np.zeros((10, 2)), q, q, out=np.zeros((10, 2)))


@contextlib.contextmanager
def two_worker_processes():
    """A client of a local ``dask.distributed`` cluster of two worker processes on the loopback,
    closed afterwards (the test asserts both workers took part)."""
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=None,
    )  # fmt: skip
    try:
        with distributed.Client(cluster) as client:
            yield client
            assert len(client.scheduler_info()["workers"]) == 2
    finally:
        cluster.close()


@pytest.mark.slow
def test_dask_on_a_local_cluster_with_two_workers(rng):
    # (one backend named: with "auto", the in-memory call made after the graph, which counted
    # the batch's work, may be the one that compiles)
    args = args_for("torque", (200_000,), rng)
    with two_worker_processes() as client:
        lazy = A.torque(*[da.from_array(a, chunks=(50_000, -1)) for a in args], backend="numpy")
        got = client.compute(lazy).result()
    np.testing.assert_array_equal(got, A.torque(*args, backend="numpy"))


# --- the Pinocchio face: the same lazy arrays, each block the face's per-state loop -----------

PIN_NAMES = [n for n, q in FACE_QUANTITIES.items() if q.args and n != "ik"]


def pin_args(name, batch, rng):
    return [make_arg(k, batch, rng) for k in FACE_QUANTITIES[name].args]


def lazy(args, chunk):
    return [da.from_array(a, chunks=(chunk, -1)) for a in args]


@pytest.mark.parametrize("name", PIN_NAMES)
def test_pin_face_dask_in_gives_a_lazy_dask_array_equal_to_the_in_memory_result(name, rng):
    args = pin_args(name, (60,), rng)
    got = getattr(P, name)(*lazy(args, 25))  # three blocks
    assert isinstance(got, da.Array)
    assert got.shape == (60, *FACE_QUANTITIES[name].shape)
    want = getattr(P, name)(*args)
    assert got.dtype == want.dtype
    np.testing.assert_array_equal(got.compute(), want)


def test_pin_face_dask_broadcasting_mixed_inputs_and_params(rng):
    q, dq, ddq = rng.uniform(-3, 3, (3, 40, 2)), rng.uniform(-3, 3, (40, 2)), rng.uniform(-9, 9, 2)
    arm = PelicanParams(**VARIANT)
    got = P.coriolis(da.from_array(q, chunks=(2, 16, 2)), dq, params=arm)  # numpy + dask
    assert isinstance(got, da.Array) and got.shape == (3, 40, 2, 2)
    np.testing.assert_array_equal(got.compute(), P.coriolis(q, dq, params=arm))
    got = P.torque(q, da.from_array(dq, chunks=(16, 2)), ddq, params=arm)
    assert got.shape == (3, 40, 2)
    np.testing.assert_array_equal(got.compute(), P.torque(q, dq, ddq, params=arm))
    one = P.potential_energy(da.from_array(q[0, 0]), params=arm)  # one state: a 0-d array
    assert isinstance(one, da.Array) and one.shape == ()
    assert one.compute() == P.potential_energy(q[0, 0], params=arm)


def test_pin_face_dask_with_a_model_and_the_bound_face(rng):
    model = load_model(params=PelicanParams(**VARIANT))
    face = P.PinocchioFace(model)
    x, tau = pin_args("state_derivative", (50,), rng)
    got = face.state_derivative(*lazy([x, tau], 20))
    assert isinstance(got, da.Array)
    np.testing.assert_array_equal(got.compute(), P.state_derivative(x, tau, model=model))
    got = P.regressor(*lazy(pin_args("regressor", (30,), rng), 7), model=model, params=face.params)
    assert isinstance(got, da.Array) and got.shape == (30, 2, 5)


def test_pin_face_dask_graphs_of_two_arms_do_not_share_blocks(rng):
    q = rng.uniform(-3, 3, (40, 2))
    x = da.from_array(q, chunks=(10, 2))
    arm = PelicanParams(**VARIANT)
    books, variants, models = dask.compute(
        P.inertia(x), P.inertia(x, params=arm), P.inertia(x, model=load_model(params=arm))
    )
    np.testing.assert_array_equal(books, P.inertia(q))
    np.testing.assert_array_equal(variants, P.inertia(q, params=arm))
    np.testing.assert_array_equal(models, variants)
    assert not np.array_equal(books, variants)


def test_pin_face_dask_bad_input_raises_at_once_as_on_the_analytic_face(rng):
    def message(fn, *args, **kw):
        with pytest.raises(PelicanError) as info:
            fn(*args, **kw)
        return str(info.value)

    q = da.zeros((10, 3), chunks=5)
    assert message(P.inertia, q) == message(A.inertia, q)
    assert re.match(r"q must have shape \(\.\.\., 2\)", message(P.inertia, q))
    x = da.zeros((10, 2), chunks=5)
    assert re.match(r"x must have shape \(\.\.\., 4\)", message(P.state_derivative, x, x))
    q, dq = da.zeros((10, 2), chunks=5), np.zeros((7, 2))
    assert message(P.coriolis, q, dq) == message(A.coriolis, q, dq)
    assert "batch shapes do not match" in message(P.coriolis, q, dq)
    flags = da.zeros((10, 2), dtype=bool, chunks=5)
    assert message(P.gravity, flags) == message(A.gravity, flags)
    arm = PelicanParams(**VARIANT)
    assert "model must be a pinocchio.Model" in message(P.fk, q, model=arm)
    assert "describe two arms" in message(P.fk, q, model=load_model(), params=arm)


def test_pin_face_dask_bad_values_raise_when_computed(rng):
    bad = rng.uniform(-1, 1, (10, 2))
    bad[7, 1] = np.nan
    got = P.inertia(da.from_array(bad, chunks=5))  # no error yet
    with pytest.raises(PelicanError, match=r"^q contains NaN or inf"):
        got.compute()
    got = P.is_singular(da.from_array(bad, chunks=5))
    with pytest.raises(PelicanError, match=r"^q contains NaN or inf"):
        got.compute()


def test_pin_face_contexts_are_kept_per_thread_and_no_thread_evicts_another_s(monkeypatch):
    # Dask's threaded scheduler runs as many threads as cores, each with its own context of a
    # model: a cache shared by the threads, with more threads than places, let one evict the
    # context another was about to use (KeyError) or rebuild contexts all the time.
    monkeypatch.setattr(pin_context, "_CACHE_SIZE", 1)
    model, other = load_model(), load_model(params=PelicanParams(**VARIANT))
    mine = pin_context.context(None, model)
    theirs = []
    worker = threading.Thread(target=lambda: theirs.append(pin_context.context(None, other)))
    worker.start()
    worker.join()
    assert pin_context.context(None, model) is mine
    assert theirs[0].model is other and theirs[0].data is not mine.data
    worker = threading.Thread(target=lambda: theirs.append(pin_context.context(None, model)))
    worker.start()
    worker.join()
    assert theirs[1] is not mine and theirs[1].data is not mine.data  # a Data per thread


def test_pin_face_dask_on_the_threaded_scheduler_with_several_chunks(rng, monkeypatch):
    # Four threads, two models, one context kept per thread: each rebuilds its own.
    monkeypatch.setattr(pin_context, "_CACHE_SIZE", 1)
    other = load_model(params=PelicanParams(**VARIANT))
    args = pin_args("jacobian_dot", (160,), rng)
    lazies = [P.jacobian_dot(*lazy(args, 10), model=m) for m in (None, other) * 2]
    got = dask.compute(*lazies, scheduler="threads", num_workers=4)
    want = [P.jacobian_dot(*args), P.jacobian_dot(*args, model=other)]
    for k, g in enumerate(got):
        np.testing.assert_array_equal(g, want[k % 2])


def test_both_faces_say_dask_is_missing_naming_the_extra(monkeypatch):
    q = da.zeros((10, 2), chunks=5)
    monkeypatch.setitem(sys.modules, "dask.array", None)  # import dask.array fails
    for fn in (P.inertia, A.inertia, P.PinocchioFace().inertia):
        with pytest.raises(
            PelicanError, match=r"optional extra dask \(pip install 'pelican-pin\[dask\]'\)"
        ):
            fn(q)


def test_pin_face_ik_of_a_dask_target_is_the_analytic_face_s(rng):
    p = make_arg("p", (30,), rng)
    got, want = P.ik(da.from_array(p, chunks=(10, 2))), A.ik(da.from_array(p, chunks=(10, 2)))
    assert type(got.q_pos) is type(want.q_pos)
    np.testing.assert_array_equal(np.asarray(got.q_pos), np.asarray(want.q_pos))
    np.testing.assert_array_equal(np.asarray(got.q_neg), np.asarray(want.q_neg))


@pytest.mark.slow
def test_pin_face_dask_on_a_local_cluster_with_two_worker_processes(rng):
    # pinocchio.Model pickles: a model given to the face travels to the workers with the graph.
    model = load_model(params=PelicanParams(**VARIANT))
    args = pin_args("torque", (2_000,), rng)
    with two_worker_processes() as client:
        got = client.compute(P.torque(*lazy(args, 500), model=model)).result()
        book = client.compute(P.gravity(*lazy(args[:1], 500))).result()
    np.testing.assert_array_equal(got, P.torque(*args, model=model))
    np.testing.assert_array_equal(book, P.gravity(args[0]))


@pytest.mark.parametrize("face", [A, P], ids=["analytic", "pinocchio"])
def test_chunks_of_unknown_size_are_refused_by_name(face):
    """After boolean indexing a dask array's shape holds NaN: np.broadcast_shapes raised
    "'float' object cannot be interpreted as an integer"."""
    x = da.ones((10, 2), chunks=(3, 2))
    picked = x[x[:, 0] > 0]
    with pytest.raises(PelicanError, match=r"^q has chunks of unknown size \(shape \(nan, 2\)\)"):
        face.fk(picked)
    picked.compute_chunk_sizes()
    assert np.array_equal(face.fk(picked).compute(), face.fk(np.ones((10, 2))))


@pytest.mark.parametrize("face", [A, P], ids=["analytic", "pinocchio"])
def test_an_array_like_beside_a_dask_array_is_checked_as_in_memory(face):
    """A ragged list beside a dask array gave numpy's "inhomogeneous shape" ValueError."""
    with pytest.raises(PelicanError, match=r"^dq "):
        face.kinetic_energy(da.ones((3, 2)), [[1, 2], [3]])
    with pytest.raises(PelicanError, match=r"^dq contains NaN or inf; every entry must be finite"):
        face.kinetic_energy(da.ones((3, 2)), [np.nan, 1.0])
    got = face.kinetic_energy(da.ones((3, 2), chunks=(1, 2)), [0.5, 1]).compute()
    assert np.array_equal(got, face.kinetic_energy(np.ones((3, 2)), [0.5, 1.0]))


def test_auto_is_decided_once_for_the_whole_graph(monkeypatch, rng):
    """backend="auto" compiles for a call of COMPILE_WORK states; its dask blocks each counted
    their own work, so the first blocks of a graph that compiles ran on numpy (and, while the
    loops fused multiply-adds, 8059 of 1.2e6 states differed from the in-memory call). Here
    with a threshold of 10,000 states and blocks of 2,000: every block takes the path the
    in-memory call takes."""
    from pelican_pin import _engine

    q = rng.uniform(-3, 3, (20_000, 2))
    dq = rng.uniform(-3, 3, (20_000, 2))
    qty = FACE_QUANTITIES["coriolis"]
    want = A.coriolis(q, dq, backend="numpy")
    chose = []
    use_compiled = _engine._use_compiled

    def spy(qty, n, backend):
        chose.append((n, use_compiled(qty, n, backend)))
        return chose[-1][1]

    monkeypatch.setattr(_engine, "_use_compiled", spy)
    monkeypatch.setattr(_engine, "COMPILE_WORK", 10_000)
    monkeypatch.setattr(_engine, "NO_COMPILE", False)
    for case in range(2):
        monkeypatch.setattr(_engine, "_KERNELS", {})  # nothing compiled yet, no work counted
        monkeypatch.setattr(_engine, "_WORK", {})
        chose.clear()
        if case == 0:  # the in-memory call would compile: the graph does, for every block
            lazy = A.coriolis(da.from_array(q, chunks=(2_000, 2)), dq)
        else:  # a smaller graph would not: numpy for every block
            lazy = A.coriolis(da.from_array(q[:5_000], chunks=(1_000, 2)), dq[:5_000])
        assert np.array_equal(lazy.compute(scheduler="synchronous"), want[: len(lazy)])
        blocks = [c for n, c in chose if n in (1_000, 2_000)]
        assert blocks == [case == 0] * (10 if case == 0 else 5), chose
        assert (qty.name in _engine._KERNELS) == (case == 0)
