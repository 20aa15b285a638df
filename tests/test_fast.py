"""The fast evaluation of the analytic face: blocks, layouts, ``out=``, ``workers=``, backends.

The expected values come from the book's formulas written out below in the plainest vectorised
numpy (``np.sin``/``np.cos``, ``np.linalg.solve`` for the forward dynamics), from the constants of
``tests/book.py`` and an asymmetric variant arm; the package is never used to compute them.
These are correctness tests only: no timing is asserted here (see ``benchmarks/``).

Tolerance: the fast path evaluates the same formulas in another order and takes sines and cosines
from ``tan(q/2)``; each term is then off by a few ulps, and the forward dynamics divides by
``det M ≈ 0.004``, which scales the absolute error with the largest entry. So results must
agree to 1e-12 relative to the largest entry of the array (measured: below 1e-15).
"""

import math
import re
import subprocess
import sys
import tracemalloc
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import book
import states
from pelican_pin import PELICAN, AnalyticFace, PelicanError, PelicanParams
from pelican_pin import analytic as A
from pelican_pin._engine import BLOCK
from states import ARG_KINDS

VARIANT = PelicanParams(**states.VARIANT)
BOOK = book.TABLE_5_1
ARMS = [pytest.param(None, BOOK, id="book"), pytest.param(VARIANT, VARIANT.as_dict(), id="variant")]
PROPERTY = settings(max_examples=60, derandomize=True, database=None, deadline=None)


# --- the book's formulas, written out ------------------------------------------------------------


class Ref:
    """Chapter 5 for one parameter dict, straightforward batched numpy."""

    def __init__(self, p):
        self.p = p

    def _t(self, q):
        q1, q2 = q[..., 0], q[..., 1]
        return np.sin(q1), np.cos(q1), np.sin(q2), np.cos(q2), np.sin(q1 + q2), np.cos(q1 + q2)

    @staticmethod
    def _m(a, b, c, d):
        a, b, c, d = np.broadcast_arrays(a, b, c, d)
        return np.stack([np.stack([a, b], -1), np.stack([c, d], -1)], -2)

    def fk(self, q):
        s1, c1, _, _, s12, c12 = self._t(q)
        p = self.p
        return np.stack([p["l1"] * s1 + p["l2"] * s12, -p["l1"] * c1 - p["l2"] * c12], -1)

    def jacobian(self, q):
        s1, c1, _, _, s12, c12 = self._t(q)
        l1, l2 = self.p["l1"], self.p["l2"]
        return self._m(l1 * c1 + l2 * c12, l2 * c12, l1 * s1 + l2 * s12, l2 * s12)

    def jacobian_dot(self, q, dq):
        s1, c1, _, _, s12, c12 = self._t(q)
        l1, l2 = self.p["l1"], self.p["l2"]
        w1, w12 = dq[..., 0], dq[..., 0] + dq[..., 1]
        return self._m(
            -l1 * s1 * w1 - l2 * s12 * w12,
            -l2 * s12 * w12,
            l1 * c1 * w1 + l2 * c12 * w12,
            l2 * c12 * w12,
        )

    def det_jacobian(self, q):
        return self.p["l1"] * self.p["l2"] * np.sin(q[..., 1])

    def inertia(self, q):
        p = self.p
        c2 = np.cos(q[..., 1])
        m11 = (
            p["m1"] * p["lc1"] ** 2
            + p["m2"] * (p["l1"] ** 2 + p["lc2"] ** 2 + 2 * p["l1"] * p["lc2"] * c2)
            + p["I1"]
            + p["I2"]
        )
        m12 = p["m2"] * (p["lc2"] ** 2 + p["l1"] * p["lc2"] * c2) + p["I2"]
        m22 = p["m2"] * p["lc2"] ** 2 + p["I2"] + 0 * c2
        return self._m(m11, m12, m12, m22)

    def _h(self, q):
        return self.p["m2"] * self.p["l1"] * self.p["lc2"] * np.sin(q[..., 1])

    def inertia_dot(self, q, dq):
        h, w2 = self._h(q), dq[..., 1]
        return self._m(-2 * h * w2, -h * w2, -h * w2, 0 * h)

    def coriolis(self, q, dq):
        h, w1, w2 = self._h(q), dq[..., 0], dq[..., 1]
        return self._m(-h * w2, -h * (w1 + w2), h * w1, 0 * h)

    def coriolis_exercise(self, q, dq):
        h, w1, w2 = self._h(q), dq[..., 0], dq[..., 1]
        return self._m(-2 * h * w2, -h * w2, h * w1, 0 * h)

    def gravity(self, q):
        p = self.p
        s1, _, _, _, s12, _ = self._t(q)
        g2 = p["m2"] * p["lc2"] * p["g"] * s12
        return np.stack([(p["m1"] * p["lc1"] + p["m2"] * p["l1"]) * p["g"] * s1 + g2, g2], -1)

    def nonlinear_effects(self, q, dq):
        return np.einsum("...ij,...j->...i", self.coriolis(q, dq), dq) + self.gravity(q)

    def torque(self, q, dq, ddq):
        return np.einsum("...ij,...j->...i", self.inertia(q), ddq) + self.nonlinear_effects(q, dq)

    def forward_dynamics(self, q, dq, tau):
        rhs = tau - self.nonlinear_effects(q, dq)
        return np.linalg.solve(self.inertia(q), rhs[..., None])[..., 0]

    def state_derivative(self, x, tau):
        q, dq = x[..., :2], x[..., 2:]
        return np.concatenate([dq, self.forward_dynamics(q, dq, tau)], -1)

    def kinetic_energy(self, q, dq):
        return 0.5 * np.einsum("...i,...ij,...j->...", dq, self.inertia(q), dq)

    def potential_energy(self, q):
        p = self.p
        _, c1, _, _, _, c12 = self._t(q)
        return (
            -(p["m1"] * p["lc1"] + p["m2"] * p["l1"]) * p["g"] * c1
            - p["m2"] * p["lc2"] * p["g"] * c12
        )

    def total_energy(self, q, dq):
        return self.kinetic_energy(q, dq) + self.potential_energy(q)

    def lagrangian(self, q, dq):
        return self.kinetic_energy(q, dq) - self.potential_energy(q)

    # Derivatives: complex-step differentiation of the formulas above, f'(x) = Im f(x + ih)/h,
    # exact to rounding (no difference is taken), so they meet the same 1e-12 as the rest.

    @staticmethod
    def _d(f, args, pos):
        """Jacobian (..., m, n) of ``f(*args)`` in ``args[pos]`` (last axis n)."""
        n, h, cols = args[pos].shape[-1], 1e-30, []
        for j in range(n):
            moved = [np.asarray(a, complex) for a in args]
            moved[pos] = moved[pos] + 1j * h * np.eye(n)[j]
            cols.append(f(*moved).imag / h)
        return np.stack(cols, -1)

    def torque_dq(self, q, dq, ddq):
        return self._d(self.torque, (q, dq, ddq), 0)

    def torque_dv(self, q, dq):
        return self._d(self.torque, (q, dq, 0 * dq), 1)

    def gravity_dq(self, q):
        return self._d(self.gravity, (q,), 0)

    def _cqd(self, q, dq):
        return np.einsum("...ij,...j->...i", self.coriolis(q, dq), dq)

    def coriolis_torque_dq(self, q, dq):
        return self._d(self._cqd, (q, dq), 0)

    def coriolis_torque_dv(self, q, dq):
        return self._d(self._cqd, (q, dq), 1)

    def inertia_inverse(self, q):
        return np.linalg.inv(self.inertia(q))

    def forward_dynamics_dq(self, q, dq, tau):
        return self._d(self.forward_dynamics, (q, dq, tau), 0)

    def forward_dynamics_dv(self, q, dq):
        return self._d(self.forward_dynamics, (q, dq, 0 * dq), 1)

    def state_derivative_dx(self, x, tau):
        return self._d(self.state_derivative, (x, tau), 0)

    def state_derivative_dtau(self, x, tau):
        return self._d(self.state_derivative, (x, tau), 1)

    def regressor(self, q, dq, ddq):
        """τ = Y θ, θ = [a, b, d, m1 lc1 + m2 l1, m2 lc2], from the expanded (5.3)-(5.4)."""
        _, _, s2, c2, _, _ = self._t(q)
        s1, s12, g = np.sin(q[..., 0]), np.sin(q[..., 0] + q[..., 1]), self.p["g"]
        w1, w2, a1, a2 = dq[..., 0], dq[..., 1], ddq[..., 0], ddq[..., 1]
        zero = 0 * s1
        row1 = [a1, 2 * c2 * a1 + c2 * a2 - 2 * s2 * w1 * w2 - s2 * w2**2, a2, g * s1, g * s12]
        row2 = [zero, c2 * a1 + s2 * w1**2, a1 + a2, zero, g * s12]
        return np.stack([np.stack(np.broadcast_arrays(*r), -1) for r in (row1, row2)], -2)

    def energy_regressor(self, q, dq):
        """E = φ θ: K = ½ (a - d) q̇1² + ½ d (q̇1 + q̇2)² + b cos q2 q̇1 (q̇1 + q̇2)."""
        _, c1, _, c2, _, c12 = self._t(q)
        w1, w12, g = dq[..., 0], dq[..., 0] + dq[..., 1], self.p["g"]
        phi = [w1**2 / 2, c2 * w1 * w12, (w12**2 - w1**2) / 2, -g * c1, -g * c12]
        return np.stack(np.broadcast_arrays(*phi), -1)


KINDS = {n: k for n, k in ARG_KINDS.items() if n not in ("ik", "is_singular")}
MATRICES = ("jacobian", "jacobian_dot", "inertia", "inertia_dot", "coriolis", "coriolis_exercise")
SCALARS = ("det_jacobian", "kinetic_energy", "potential_energy", "total_energy", "lagrangian")
TAILS = {n: (2, 2) if n in MATRICES else () if n in SCALARS else (2,) for n in KINDS}
TAILS["state_derivative"] = (4,)
# The derivatives and the regressor run through the same engine: every generic test covers them.
KINDS |= states.DERIVATIVE_ARG_KINDS
TAILS |= states.DERIVATIVE_TAILS
NAMES = list(KINDS)
SPECIAL_Q = [0.0, math.pi / 2, -math.pi / 2, math.pi, -math.pi, 2 * math.pi, 1e-300, -3.0]


def make(kind, batch, rng):
    """Random arguments: angles over two turns (and exact special angles), realistic motion."""
    if kind == "x":
        return np.concatenate([make("q", batch, rng), make("dq", batch, rng)], -1)
    if kind == "q":
        q = rng.uniform(-2 * math.pi, 2 * math.pi, (*batch, 2))
        flat = q.reshape(-1)
        special = rng.random(flat.shape) < 0.1
        flat[special] = rng.choice(SPECIAL_Q, int(special.sum()))
        return q
    scale = {"dq": 3.0, "ddq": 30.0, "tau": 150.0}[kind]
    return rng.uniform(-scale, scale, (*batch, 2))


def close(got, want):
    """Equal to 1e-12 relative to the largest entry (see the module docstring)."""
    got = np.asarray(got)
    assert got.shape == np.shape(want) and got.dtype == np.float64
    scale = 1.0 + np.abs(want).max(initial=0.0)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * scale)


def call(name, args, params=None, **kw):
    fn = getattr(A, name)
    return fn(*args, **kw) if params is None else fn(*args, params=params, **kw)


# --- the numbers -------------------------------------------------------------------------------

BATCHES = [(), (1,), (7,), (3, 4), (2, 3, 5), (3 * BLOCK + 17,)]


def test_every_fast_function_is_covered():
    # base_parameters takes no state: tests/test_derivatives.py checks it.
    batched = set(A.__all__)
    assert set(KINDS) == batched - {
        "AnalyticFace",
        "Options",
        "precompile",
        "ik",
        "is_singular",
        "base_parameters",
    }


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize(("params", "pdict"), ARMS)
def test_fast_path_equals_the_book_formulas(name, params, pdict, rng):
    ref = getattr(Ref(pdict), name)
    for batch in BATCHES:
        args = [make(k, batch, rng) for k in KINDS[name]]
        got = call(name, args, params)
        assert np.shape(got) == batch + TAILS[name]
        close(got, ref(*args))


@pytest.mark.parametrize("backend", ["numpy", "numba", "compiled-auto"])
@pytest.mark.parametrize("name", NAMES)
def test_a_single_state_is_bit_for_bit_an_element_of_the_batch(name, backend, rng):
    """Across block boundaries and in the ragged last block too: the compiled loop's vectorised
    body and its scalar remainder round alike (no fused multiply-adds, which LLVM may pair
    differently in each); "compiled-auto" is the default backend once compiled: rows of one
    batch, and one state, straight to the loop. Slices of 1 to 9 states start anywhere."""
    if backend != "numpy":
        pytest.importorskip("numba")
        A.precompile(name)
    kw = {} if backend == "compiled-auto" else {"backend": backend}
    n = 2 * BLOCK + 5
    args = [make(k, (n,), rng) for k in KINDS[name]]
    batch = call(name, args, **kw)
    for i in (0, 1, 2, 3, 4, 5, BLOCK - 1, BLOCK, 2 * BLOCK - 1, 2 * BLOCK, n - 2, n - 1):
        one = call(name, [a[i] for a in args], **kw)
        np.testing.assert_array_equal(one, batch[i])
        np.testing.assert_array_equal(
            call(name, [a[i : i + 3] for a in args], **kw), batch[i : i + 3]
        )
    for m in range(1, 10):  # fewer states than the vectorised body takes, and a few more
        for i in range(0, 24, 1 if m < 3 else 5):
            got = call(name, [a[i : i + m] for a in args], **kw)
            np.testing.assert_array_equal(got, batch[i : i + m], err_msg=f"{m} from {i}")
    if not TAILS[name]:
        assert isinstance(call(name, [a[0] for a in args], **kw), np.float64)


def layouts(a):
    """The values of ``a`` (n, k) in other memory layouts."""
    wide = np.zeros((a.shape[0], 2 * a.shape[1]))
    wide[:, ::2] = a
    tall = np.zeros((2 * a.shape[0], a.shape[1]))
    tall[::2] = a
    frozen = a.copy()
    frozen.flags.writeable = False
    return {
        "strided-last-axis": wide[:, ::2],
        "strided-rows": tall[::2],
        "fortran": np.asfortranarray(a),
        "negative-strides": np.ascontiguousarray(a[::-1])[::-1],
        "read-only": frozen,
    }


@pytest.mark.parametrize("backend", ["numpy", "numba"])
@pytest.mark.parametrize("name", NAMES)
def test_memory_layouts_give_the_same_numbers(name, backend, rng):
    if backend == "numba":
        pytest.importorskip("numba")
    n = BLOCK + 16  # a full block and a ragged one
    args = [make(k, (n,), rng) for k in KINDS[name]]
    want = call(name, args, backend=backend)
    for pos in range(len(args)):
        for label, other in layouts(args[pos]).items():
            moved = list(args)
            moved[pos] = other
            assert np.array_equal(call(name, moved, backend=backend), want), (pos, label)
        # Two batch axes, Fortran order: the batch cannot be flattened without a copy.
        moved = [a.reshape(-1, 16, a.shape[-1]) for a in args]
        moved[pos] = np.asfortranarray(moved[pos])
        got = call(name, moved, backend=backend)
        assert np.array_equal(got.reshape(want.shape), want), (pos, "fortran-3d")


def restride(a, step, flip):
    """The values of ``a`` in a view with a step on the last axis and, if ``flip``, a negative
    stride on the first batch axis."""
    big = np.zeros((*a.shape[:-1], a.shape[-1] * step))
    lead = (slice(None, None, -1),) if flip and a.ndim > 1 else ()
    view = big[(*lead, Ellipsis, slice(None, None, step))]
    view[...] = a
    return view


@PROPERTY
@given(
    name=st.sampled_from(NAMES),
    batch=st.lists(st.integers(1, 4), min_size=0, max_size=3).map(tuple),
    step=st.integers(1, 3),
    flip=st.booleans(),
    broadcast=st.booleans(),
)
def test_any_batch_shape_stride_and_broadcast(name, batch, step, flip, broadcast):
    rng = np.random.default_rng(len(batch) * 7 + step)
    args = [make(k, batch, rng) for k in KINDS[name]]
    if broadcast and len(args) > 1:
        args[-1] = args[-1][(0,) * len(batch)]  # one state for the whole batch
    moved = [restride(a, step, flip) for a in args]
    got = call(name, moved)
    full = [np.broadcast_to(a, (*batch, a.shape[-1])) for a in args]
    close(got, getattr(Ref(BOOK), name)(*full))
    np.testing.assert_array_equal(got, call(name, args))


def test_broadcast_single_state_against_a_large_batch(rng):
    n = 2 * BLOCK + 3
    q, dq, ddq = make("q", (n,), rng), make("dq", (), rng), make("ddq", (3, n), rng)
    got = A.torque(q, dq, ddq)
    assert got.shape == (3, n, 2)
    close(got, Ref(BOOK).torque(q, dq, ddq))


# --- the float32 rule --------------------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES)
def test_float32_and_integers_are_upcast_to_float64(name, rng):
    """The documented rule: every computation is in float64 on the upcast values."""
    args = [make(k, (300,), rng).astype(np.float32) for k in KINDS[name]]
    as64 = [a.astype(np.float64) for a in args]
    got = call(name, args)
    assert got.dtype == np.float64
    np.testing.assert_array_equal(got, call(name, as64))
    ints = [np.round(a).astype(np.int16) for a in as64]
    np.testing.assert_array_equal(call(name, ints), call(name, [a.astype(float) for a in ints]))
    half = [a.astype(np.float16) for a in args]
    np.testing.assert_array_equal(call(name, half), call(name, [a.astype(float) for a in half]))


# --- out= --------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES)
def test_out_is_filled_and_returned(name, rng):
    for batch in [(), (5,), (BLOCK + 3,)]:
        args = [make(k, batch, rng) for k in KINDS[name]]
        want = call(name, args)
        out = np.full(batch + TAILS[name], np.nan)
        got = call(name, args, out=out)
        assert got is out
        np.testing.assert_array_equal(out, want)


@pytest.mark.parametrize(
    ("bad", "why"),
    [
        (lambda s: np.empty(s, np.float32), "float32"),
        (lambda s: np.empty((*s, 1)), "shape"),
        (lambda s: np.empty((*s[:-1], s[-1] + 1)), "shape"),
        (lambda s: np.empty(s[::-1]).T, "fortran"),
        (lambda s: np.empty((s[0] * 2, *s[1:]))[::2], "strided"),
        (lambda s: np.zeros(s).tolist(), "list"),
        (lambda s: np.empty(s, int), "int"),
    ],
)
@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_a_wrong_out_raises_pelican_error(bad, why, backend, rng):
    if backend == "numba":
        pytest.importorskip("numba")
    q, dq, ddq = (make(k, (6,), rng) for k in ("q", "dq", "ddq"))
    shape = (6, 2, 2)
    with pytest.raises(PelicanError, match=r"^out must be a writeable, C-contiguous float64 array"):
        A.coriolis(q, dq, out=bad(shape), backend=backend)
    with pytest.raises(PelicanError, match=r"of shape \(6, 2\)"):
        A.torque(q, dq, ddq, out=bad((6, 2)), backend=backend)
    if why != "fortran":  # a 1-D array is both C- and Fortran-ordered
        with pytest.raises(PelicanError, match=r"of shape \(6,\)"):
            A.kinetic_energy(q, dq, out=bad((6,)), backend=backend)


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_a_read_only_or_misshapen_out(backend, rng):
    if backend == "numba":
        pytest.importorskip("numba")
    q = make("q", (6,), rng)
    ro = np.empty((6, 2))
    ro.flags.writeable = False
    with pytest.raises(PelicanError, match="read-only"):
        A.gravity(q, out=ro, backend=backend)
    with pytest.raises(PelicanError, match=r"shape \(6, 2, 2\)"):
        A.inertia(q, out=np.empty((6, 4, 1)), backend=backend)  # as many entries, other shape
    with pytest.raises(PelicanError, match=r"shape \(6, 2\)"):
        A.fk(q, out=np.empty((7, 2)), backend=backend)
    with pytest.raises(PelicanError, match=r"shape \(\)"):
        A.potential_energy(q[0], out=np.empty(1))
    out = np.empty(())
    assert A.potential_energy(q[0], out=out) is out
    assert out == A.potential_energy(q[0])


@pytest.mark.parametrize("n", [40, 2 * BLOCK + 1])
@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_out_may_be_an_input(backend, n, rng):
    if backend == "numba":
        pytest.importorskip("numba")
    kw = {"backend": backend}
    q, dq, ddq = (make(k, (n,), rng) for k in ("q", "dq", "ddq"))
    want = A.torque(q, dq, ddq, **kw)
    got = A.torque(q, dq, ddq, out=ddq, **kw)
    assert got is ddq
    np.testing.assert_array_equal(ddq, want)
    # The state derivative's first half is q̇: written in place it would clobber q.
    x = np.concatenate([q, dq], -1)
    want = A.state_derivative(x, ddq, **kw)
    assert A.state_derivative(x, ddq, out=x, **kw) is x
    np.testing.assert_array_equal(x, want)
    # Shifted by one state: each block would overwrite the first state of the next one.
    buf = np.concatenate([q, q[:1]])
    want = A.fk(buf[:-1], **kw)
    A.fk(buf[:-1], out=buf[1:], **kw)
    np.testing.assert_array_equal(buf[1:], want)


def test_the_face_passes_the_keywords_through(rng):
    q = make("q", (10,), rng)
    out = np.empty((10, 2, 2))
    assert AnalyticFace(VARIANT).inertia(q, out=out, workers=2) is out
    np.testing.assert_array_equal(out, A.inertia(q, params=VARIANT))


# --- workers= ----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["torque", "forward_dynamics", "jacobian", "total_energy"])
def test_workers_give_identical_numbers(name, rng):
    args = [make(k, (5 * BLOCK + 77,), rng) for k in KINDS[name]]
    want = call(name, args)
    for workers in (2, 3, 64):
        np.testing.assert_array_equal(call(name, args, workers=workers), want)


def test_threads_with_different_arms_do_not_mix_their_constants(rng):
    import threading

    q, dq = make("q", (40,), rng), make("dq", (40,), rng)
    want = {id(p): A.coriolis(q, dq, params=p) for p in (PELICAN, VARIANT)}
    bad = []

    def hammer(p):
        for i in range(400):
            j = i % 40
            got = A.coriolis(q[j], dq[j], params=p)
            if not np.array_equal(got, want[id(p)][j]):
                bad.append((p, j))

    threads = [threading.Thread(target=hammer, args=(p,)) for p in (PELICAN, VARIANT)]
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # switch threads as often as possible
    try:
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(interval)
    assert not bad


@pytest.mark.parametrize("workers", [0, -1, 1.5, 2.0, True, "2", None])
def test_bad_workers(workers, rng):
    with pytest.raises(PelicanError, match=r"workers must be an integer >= 1 .*, got (.*)$") as err:
        A.fk(make("q", (4,), rng), workers=workers)
    assert str(err.value).endswith(f"got {workers!r}")  # the value given, not a stand-in


def test_bad_backend(rng):
    with pytest.raises(PelicanError, match=r"backend must be one of \('auto', 'numba', 'numpy'\)"):
        A.fk(make("q", (4,), rng), backend="cuda")


# --- NaN and inf, found block by block -----------------------------------------------------------


@pytest.mark.parametrize("workers", [1, 2])
@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_nan_in_a_late_block_raises_the_usual_error(backend, workers, rng):
    if backend == "numba":
        pytest.importorskip("numba")
    n = 3 * BLOCK + 11
    q, dq, tau = (make(k, (n,), rng) for k in ("q", "dq", "tau"))
    tau[n - 2, 1] = np.inf
    kw = {"backend": backend, "workers": workers}
    with pytest.raises(PelicanError, match=r"^tau contains NaN or inf; every entry must be finite"):
        A.forward_dynamics(q, dq, tau, **kw)
    # The first argument is named first, as the element-wise checks always did.
    q[n - 1, 0] = np.nan
    dq[0, 0] = np.nan
    with pytest.raises(PelicanError, match=r"^q contains NaN or inf"):
        A.forward_dynamics(q, dq, tau, **kw)
    x = np.concatenate([make("q", (n,), rng), make("dq", (n,), rng)], -1)
    x[BLOCK + 1, 3] = -np.inf
    with pytest.raises(PelicanError, match=r"^x contains NaN or inf"):
        A.state_derivative(x, tau[:, :], **kw)


SIZES = {"x": 4, "tau": 2, "q": 2, "dq": 2, "ddq": 2}


@pytest.mark.parametrize("n", [57, 2 * BLOCK + 5])
@pytest.mark.parametrize("backend", ["numpy", "numba"])
@pytest.mark.parametrize("name", NAMES)
def test_any_nan_or_inf_entry_raises_and_warns_nothing(name, backend, n, rng):
    """Every entry of every argument, at a random state: the usual error, and no RuntimeWarning.

    The numpy path of most quantities computes first and looks at the result (a NaN or inf input
    always reaches it); this is the test that it misses none, and that computing on the bad
    entry warns of nothing before the error is raised.
    """
    if backend == "numba":
        pytest.importorskip("numba")
    kinds = KINDS[name]
    for j, kind in enumerate(kinds):
        for col in range(SIZES[kind]):
            for bad in (np.nan, np.inf, -np.inf):
                args = [make(k, (n,), rng) for k in kinds]
                args[j][rng.integers(n), col] = bad
                with warnings.catch_warnings():
                    warnings.simplefilter("error")
                    with pytest.raises(PelicanError, match=rf"^{kind} contains NaN or inf"):
                        call(name, args, backend=backend)


@pytest.mark.parametrize("n", [57, 2 * BLOCK + 5])
def test_an_overflow_of_finite_inputs_is_returned_not_raised(n, rng):
    """A non-finite result from finite inputs (q̇1² overflows) is IEEE's answer, not bad input."""
    q, ddq = make("q", (n,), rng), make("ddq", (n,), rng)
    dq = np.full((n, 2), 1e200)
    with np.errstate(over="ignore", invalid="ignore"):
        tau = A.torque(q, dq, ddq)
    assert not np.isfinite(tau).all()
    # Where h = b sin q2 is not tiny, h (q̇1 + q̇2) q̇2 overflows (at q2 = 0 it is exactly 0).
    bent = np.abs(np.sin(q[:, 1])) > 1e-3
    np.testing.assert_array_equal(np.isfinite(tau[bent, 0]), False)


def test_nan_in_a_broadcast_argument(rng):
    q = make("q", (3 * BLOCK,), rng)
    with pytest.raises(PelicanError, match=r"^dq contains NaN or inf"):
        A.coriolis(q, [0.0, np.nan])


def test_large_but_finite_values_are_not_mistaken_for_inf(rng):
    """Finite values whose sum would overflow are fine (the original checks looked at entries)."""
    q = make("q", (BLOCK + 2,), rng)
    dq = np.full_like(q, 1.0e300)
    got = A.inertia_dot(q, dq)  # -h q̇2: about 1e298, finite
    assert np.isfinite(got).all()
    close(got, Ref(BOOK).inertia_dot(q, dq))


# --- the compiled and the numpy paths ------------------------------------------------------------


def agree(got, want):
    """The same bits: the compiled loops evaluate the same formulas in the same order with no
    fast-math licence (no fused multiply-adds), and the same plain-arithmetic sine and cosine,
    so every operation rounds as numpy's does, on any CPU."""
    assert got.shape == want.shape and got.dtype == np.float64
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("name", NAMES)
def test_compiled_and_numpy_paths_agree(name, rng):
    """Bit for bit (see ``agree``) whatever the batch shape or memory layout, on every compiled
    route: the general one, workers=2, and the default backend once compiled (rows straight to
    the loop)."""
    A.precompile(name)
    for batch in [(), (3,), (2, 5), (4, 3, 2), (2 * BLOCK + 9,)]:
        args = [make(k, batch, rng) for k in KINDS[name]]
        want = call(name, args, backend="numpy")
        close(want, getattr(Ref(BOOK), name)(*[np.asarray(a) for a in args]))
        fast = call(name, args, backend="numba")
        agree(np.asarray(fast), np.asarray(want))
        for kw in ({"backend": "numba", "workers": 2}, {}):
            np.testing.assert_array_equal(call(name, args, **kw), fast)
        if batch and len(batch) < 3:
            for pos in range(len(args)):
                for label, other in layouts(args[pos].reshape(-1, args[pos].shape[-1])).items():
                    moved = [a.reshape(-1, a.shape[-1]) for a in args]
                    moved[pos] = other
                    for kw in ({"backend": "numba"}, {}):
                        got = call(name, moved, **kw)
                        assert np.array_equal(got, fast.reshape(got.shape)), (pos, label, kw)
    # Angles up to the sine's range limit, and beyond it (numpy's sine and cosine there, so
    # the same bits: the loop hands such a batch back to the numpy path).
    for scale in (1e3, 1e6, 1e9):
        args = [make(k, (1000,), rng) for k in KINDS[name]]
        args[0][..., :2] = rng.uniform(-scale, scale, (1000, 2))
        want = call(name, args, backend="numpy")
        for kw in ({"backend": "numba"}, {}):
            agree(call(name, args, **kw), want)
        if scale < 1e6:  # beyond, the reference's rounded q1 + q2 is off by ~ulp(q) ~ 1e-10
            close(want, getattr(Ref(BOOK), name)(*args))


def test_compiled_sincos_is_within_2_ulps_of_the_c_library():
    """The sine and cosine as the loops compile them keep the bound that formulas.sincos
    states, on the angles of tests/test_formulas.py and on the float multiples of π/2 and π/4
    up to 1e6 rad, where sin or cos is nearly zero and the reduction by π/2 is what sets the
    error; and they are the numpy path's bits there too."""
    numba = pytest.importorskip("numba")
    from test_formulas import angles_to_test, ulps

    from pelican_pin import _numba, formulas

    _numba._register()

    @numba.njit  # as the loops are compiled: no fast-math licence
    def loop(x, s, c):
        for i in range(x.size):
            s[i], c[i] = formulas.sincos(x[i])

    k = np.arange(-636619, 636620, 3)  # |k π/2| <= 1e6
    x = np.concatenate([angles_to_test(), k * (math.pi / 2), k * (math.pi / 4) + 1e-7])
    s, c = np.empty_like(x), np.empty_like(x)
    loop(x, s, c)
    want_s, want_c = np.array([math.sin(v) for v in x]), np.array([math.cos(v) for v in x])
    assert ulps(s, want_s).max() <= 2
    assert ulps(c, want_c).max() <= 2
    mine_s, mine_c = formulas.sincos(x)
    np.testing.assert_array_equal(s, mine_s)
    np.testing.assert_array_equal(c, mine_c)


def test_the_compiled_fast_path_hands_anything_else_to_the_general_path(rng):
    """Once compiled, C-contiguous float64 rows of one batch go straight to the loop; anything
    else gives the numbers and the errors of the general path."""
    A.precompile("torque", "inertia", "state_derivative", "kinetic_energy")
    n = 50
    q, dq, ddq = (make(k, (n,), rng) for k in ("q", "dq", "ddq"))
    want = A.torque(q, dq, ddq, backend="numba")
    same = [
        (q, dq[:1], ddq),  # broadcast rows
        (q, dq[0], ddq),  # one state against rows
        (q.astype(np.float32), dq, ddq),
        (np.asfortranarray(q), dq, ddq),
        (q, np.repeat(dq, 2, axis=0)[::2], ddq),
        tuple(a.reshape(5, 10, 2) for a in (q, dq, ddq)),
    ]
    for args in same:
        bcast = [np.broadcast_to(a.reshape(-1, 2), (n, 2)).astype(np.float64) for a in args]
        np.testing.assert_array_equal(A.torque(*args).reshape(n, 2), A.torque(*bcast))
    np.testing.assert_array_equal(A.torque(q, dq, ddq), want)
    assert A.torque(q[:0], dq[:0], ddq[:0]).shape == (0, 2)
    np.testing.assert_array_equal(A.torque(q, dq, ddq, out=dq), want)  # out is an input
    x = np.concatenate([q, dq], -1)
    np.testing.assert_array_equal(
        A.state_derivative(x, ddq), A.state_derivative(x, ddq, backend="numba")
    )
    assert A.kinetic_energy(q, dq).shape == (n,)
    bad = [
        ((q, dq[:7], ddq), {}),
        ((q[:, :1], dq, ddq), {}),
        ((np.concatenate([q, q], -1), dq, ddq), {}),
        ((q, dq, ddq), {"out": np.empty((n, 2, 1))}),
        ((q, dq, ddq), {"out": np.empty((n + 1, 2))}),
        ((q, dq, ddq), {"out": np.empty((n, 2), np.float32)}),
        ((q, dq, ddq), {"out": np.empty((n, 4))[:, ::2]}),
        ((q, dq, ddq), {"out": np.zeros((n, 2)).tolist()}),
        ((np.where(np.arange(n)[:, None] == 7, np.nan, q), dq, ddq), {}),
    ]
    frozen = np.empty((n, 2))
    frozen.flags.writeable = False
    bad.append(((q, dq, ddq), {"out": frozen}))
    for args, kw in bad:
        with pytest.raises(PelicanError) as numpy_error:
            A.torque(*args, backend="numpy", **kw)
        with pytest.raises(PelicanError, match=f"^{re.escape(str(numpy_error.value))}$"):
            A.torque(*args, **kw)
    for out in (np.empty((n, 4, 1)), np.empty((n, 1, 4)), np.empty((2 * n, 1, 2))):
        with pytest.raises(PelicanError, match=rf"of shape \({n}, 2, 2\)"):
            A.inertia(q, out=out)
    with pytest.raises(PelicanError, match=r"^x must have shape"):
        A.state_derivative(q, ddq)


def test_auto_compiles_large_batches_and_then_serves_single_states(rng):
    from pelican_pin import _engine
    from pelican_pin.quantities import QUANTITIES

    q = make("q", (_engine.COMPILE_WORK,), rng)
    A.gravity(q)
    assert "gravity" in _engine._KERNELS
    kern = _engine._KERNELS["gravity"]
    calls = []

    def spy(which):
        def call(*args):
            calls.append((which, len(args)))
            return kern[which](*args)

        return call

    _engine._KERNELS["gravity"] = (spy(0), spy(1))
    try:
        got = A.gravity(q[0])
        rows = A.gravity(q[:7])
    finally:
        _engine._KERNELS["gravity"] = kern
    assert calls == [(0, 3), (1, 3)]  # one compiled call for one state, one for the rows
    np.testing.assert_array_equal(got, A.gravity(q[:1], backend="numba")[0])
    np.testing.assert_array_equal(rows, A.gravity(q[:7], backend="numba"))
    agree(got, A.gravity(q[0], backend="numpy"))
    assert QUANTITIES["gravity"].formula is not None


def test_numba_out_and_workers(rng):
    q, dq, ddq = (make(k, (3 * BLOCK + 1,), rng) for k in ("q", "dq", "ddq"))
    out = np.empty_like(q)
    assert A.torque(q, dq, ddq, out=out, backend="numba") is out
    np.testing.assert_array_equal(A.torque(q, dq, ddq, backend="numba", workers=2), out)
    np.testing.assert_array_equal(A.torque(q, dq, ddq, out=q, backend="numba"), out)


def test_numba_missing_is_a_pelican_error(monkeypatch, rng):
    from pelican_pin import _engine, _numba

    monkeypatch.setattr(_numba, "nb", None)
    monkeypatch.setattr(_numba, "_IMPORT_ERROR", ImportError("No module named 'numba'"))
    monkeypatch.setattr(_engine, "_KERNELS", {})
    with pytest.raises(PelicanError, match=r"the compiled path needs numba"):
        A.fk(make("q", (4,), rng), backend="numba")
    assert A.fk(make("q", (4,), rng), backend="numpy").shape == (4, 2)


def test_precompile(rng):
    from pelican_pin import _engine

    A.precompile("fk", "inertia")
    assert {"fk", "inertia"} <= set(_engine._KERNELS)
    with pytest.raises(PelicanError, match=r"unknown quantities \['mass'\]"):
        A.precompile("mass")
    # a list raised TypeError (unhashable); ik was "unknown ... did you mean 'fk'"
    with pytest.raises(PelicanError, match=r"^precompile takes quantity names as separate .*list"):
        A.precompile(["torque", "fk"])
    with pytest.raises(PelicanError, match=r"^ik has no compiled loop to precompile \(not one"):
        A.precompile("torque", "ik")
    with pytest.raises(PelicanError, match=r"^is_singular, base_parameters have no compiled loop"):
        A.precompile("is_singular", "base_parameters")


# --- memory and imports --------------------------------------------------------------------------


def test_peak_memory_is_the_output_plus_bounded_scratch(rng):
    n = 400_000  # inputs 6.4 MB each; the output 6.4 MB
    q, dq, ddq = (make(k, (n,), rng) for k in ("q", "dq", "ddq"))
    A.torque(q[:10], dq[:10], ddq[:10])  # scratch space of this thread already allocated
    out = np.empty((n, 2))
    for kw in ({}, {"out": out}):
        tracemalloc.start()
        res = A.torque(q, dq, ddq, **kw)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        extra = peak - (0 if kw else res.nbytes)
        # Block scratch (a few 64 KiB rows, the finiteness masks): far below one input.
        assert extra < 1_000_000, f"peak {peak} B beyond the output"


def test_import_is_light():
    code = (
        "import sys, numpy as np, pelican_pin\n"
        "pelican_pin.analytic.torque(np.zeros((5, 2)), np.zeros(2), np.zeros(2))\n"
        "heavy = [m for m in ('numba', 'meshcat', 'matplotlib', 'scipy', 'pinocchio') "
        "if m in sys.modules]\n"
        "print(','.join(heavy))\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.strip() == ""


def test_compiled_code_comes_from_the_disk_cache_in_a_new_process():
    """A second process loads the compiled loop and its 2-D twin instead of compiling them (the
    cache key must not hold anything that differs from process to process), and two quantities
    of the same arguments and shape (inertia and jacobian) each find their own."""
    code = (
        "import numpy as np\n"
        "from pelican_pin import analytic, _engine\n"
        "q = np.zeros((5, 2))\n"
        "analytic.torque(q, q, q, backend='numba')\n"
        "analytic.precompile('inertia', 'jacobian')\n"
        "fns = [f for n in ('torque', 'inertia', 'jacobian') for f in _engine._KERNELS[n]]\n"
        "print(sum(sum(f.stats.cache_hits.values()) for f in fns), "
        "sum(sum(f.stats.cache_misses.values()) for f in fns))\n"
        "one = np.ones((3, 2))\n"
        "print(analytic.inertia(one)[1, 0, 1], analytic.jacobian(one)[1, 0, 1])\n"
    )
    run = [sys.executable, "-c", code]
    subprocess.run(run, capture_output=True, text=True, check=True)  # compiles if need be
    res = subprocess.run(run, capture_output=True, text=True, check=True)
    hits, misses, m12, j12 = res.stdout.split()
    assert (hits, misses) == ("6", "0")
    want = [
        A.inertia(np.ones((3, 2)), backend="numba"),
        A.jacobian(np.ones((3, 2)), backend="numba"),
    ]
    assert (float(m12), float(j12)) == (want[0][1, 0, 1], want[1][1, 0, 1])


def test_auto_compiles_a_loop_of_single_states_after_the_calls_cost_its_work(rng, monkeypatch):
    from pelican_pin import _engine

    # CALL_COST is what one numpy-path call costs, in states (benchmarks/bench_control.py
    # measures it): 1000 one-state calls are about the numpy time of a million states.
    assert _engine.CALL_COST == 1000 and _engine.COMPILE_WORK == 1_000_000
    monkeypatch.setattr(_engine, "NO_COMPILE", False)
    monkeypatch.setattr(_engine, "_WORK", {})
    kernels = dict(_engine._KERNELS)
    kernels.pop("potential_energy", None)
    monkeypatch.setattr(_engine, "_KERNELS", kernels)
    q = make("q", (), rng)
    calls = _engine.COMPILE_WORK // (_engine.CALL_COST + 1)  # each call: its state + the cost
    for _ in range(calls):
        A.potential_energy(q)
    assert "potential_energy" not in _engine._KERNELS  # still on numpy
    A.potential_energy(q)
    assert "potential_energy" in _engine._KERNELS  # this call's work reached COMPILE_WORK


@pytest.mark.filterwarnings("ignore:the matrix subclass:PendingDeprecationWarning")
def test_the_compiled_fast_path_hands_what_it_cannot_read_to_the_checks():
    """Once compiled, one state with a masked array raised numba's NumbaTypeError (not a
    TypeError); an np.matrix as out= was written by the compiled path and refused by numpy's."""
    A.precompile("coriolis", "torque")
    q = np.array([0.1, 0.2])
    got = A.coriolis(q, np.ma.masked_array([0.3, 0.4], mask=[False, False]))
    np.testing.assert_array_equal(got, A.coriolis(q, np.array([0.3, 0.4])))
    zeros = np.zeros((5, 2))
    for backend in ("auto", "numpy", "numba"):
        with pytest.raises(PelicanError, match=r"^out must be a writeable, .* got matrix$"):
            A.torque(zeros, zeros, zeros, out=np.matrix(np.empty((5, 2))), backend=backend)


def test_a_masked_or_list_argument_never_reaches_the_compiled_single_state_loop():
    """After one call with a strided argument, numba's dispatch read a masked array as a plain
    one: torque(q, dq masked at 1e3, q) gave [-7.67, -7847] N m, not the refusal; an empty
    list as dq raised numba's ValueError (cannot compute fingerprint of empty list)."""
    A.precompile("torque", "coriolis")
    q = np.array([0.3, -0.7])
    strided = np.array([0.3, 9.0, -0.7, 9.0])[::2]
    np.testing.assert_array_equal(A.torque(q, strided, q), A.torque(q, np.array([0.3, -0.7]), q))
    A.coriolis(strided, strided)
    masked = np.ma.array([1e3, -0.7], mask=[True, False])  # its masked entry holds garbage
    for _ in range(2):
        with pytest.raises(PelicanError, match=r"^dq is a masked array with masked entries"):
            A.torque(q, masked, q)
        with pytest.raises(PelicanError, match=r"^dq is a masked array with masked entries"):
            A.coriolis(q, masked)
    for empty, why in (([], r"got shape \(0,\)"), ([[]], r"got shape \(1, 0\)"),
                       (set(), r"got an object array")):  # fmt: skip
        with pytest.raises(PelicanError, match=rf"^dq must .*{why}"):
            A.torque(q, empty, q)


def test_huge_angles_and_targets_raise_no_numpy_warning(recwarn):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        g = A.gravity([1e300, 0.5], backend="numpy")  # sincos's polynomial overflowed
        np.testing.assert_allclose(g, A.gravity([1e300, 0.5], backend="numba"), rtol=1e-12)
        sol = A.ik([[1e200, 0.0], [0.2, 0.1]], on_unreachable="nan")
        assert np.isnan(sol.q_pos[0]).all() and np.isfinite(sol.q_pos[1]).all()
        with pytest.raises(PelicanError, match="unreachable"):
            A.ik([1e200, 0.0])


def test_without_a_writable_cache_folder_the_loops_compile_for_the_process(tmp_path):
    """A read-only install with no writable home: numba raised "cannot cache function ...: no
    locator available" from every compiled call (and from identify --excite's simulation)."""
    script = tmp_path / "nocache.py"
    script.write_text(
        "import logging, sys\n"
        "logging.basicConfig(stream=sys.stdout, format='%(levelname)s %(message)s')\n"
        "import numba.core.caching as caching\n"
        "caching.CacheImpl._locator_classes = []  # no folder numba may write\n"
        "import numpy as np\n"
        "from pelican_pin import analytic\n"
        "q = np.random.default_rng(0).uniform(-3, 3, (1000, 2))\n"
        "a, b = analytic.fk(q, backend='numba'), analytic.fk(q, backend='numpy')\n"
        "print('diff', float(np.abs(a - b).max()))\n"
    )
    out = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=300, check=False
    )
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith("WARNING numba cannot write its disk cache") and len(lines) == 2
    assert float(lines[1].split()[1]) < 1e-15
