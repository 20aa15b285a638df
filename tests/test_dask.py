"""Dask arrays in the analytic face: a lazy dask array out, equal to the in-memory result."""

import numpy as np
import pytest

from pelican_pin import PelicanError, PelicanParams
from pelican_pin import analytic as A
from pelican_pin.quantities import QUANTITIES, SIZES
from states import VARIANT

da = pytest.importorskip("dask.array", reason="the optional extra 'dask' is not installed")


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


@pytest.mark.slow
def test_dask_on_a_local_cluster_with_two_workers(rng):
    distributed = pytest.importorskip("distributed")
    args = args_for("torque", (200_000,), rng)
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=None,
    )  # fmt: skip
    try:
        with distributed.Client(cluster) as client:
            lazy = A.torque(*[da.from_array(a, chunks=(50_000, -1)) for a in args])
            got = client.compute(lazy).result()
            assert len(client.scheduler_info()["workers"]) == 2
    finally:
        cluster.close()
    np.testing.assert_array_equal(got, A.torque(*args))
