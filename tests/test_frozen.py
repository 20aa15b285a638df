"""Read-only arrays (pelican_pin._frozen): frozen, and frozen again after pickle."""

import pickle

import numpy as np
import pytest

from pelican_pin._frozen import frozen, unpickle_frozen


def test_frozen_is_a_contiguous_read_only_copy_when_needed():
    a = np.arange(6.0).reshape(2, 3)
    f = frozen(a.T)
    assert f.flags.c_contiguous and not f.flags.writeable
    np.testing.assert_array_equal(f, a.T)
    with pytest.raises(ValueError):
        f[0, 0] = 1.0


class _Holder:
    def __init__(self):
        self.a, self.pair, self.name = frozen(np.ones(2)), (frozen(np.zeros(2)), 3), "x"

    def __setstate__(self, state):
        unpickle_frozen(self, state)


def test_an_unpickled_object_s_arrays_are_read_only_again():
    plain = pickle.loads(pickle.dumps(frozen(np.ones(2))))
    assert plain.flags.writeable  # what pickle does on its own
    back = pickle.loads(pickle.dumps(_Holder()))
    assert not back.a.flags.writeable and not back.pair[0].flags.writeable
    assert (back.pair[1], back.name) == (3, "x")
    np.testing.assert_array_equal(back.a, np.ones(2))
