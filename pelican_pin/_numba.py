"""Optional compiled backend (``backend="numba"``, the ``fast`` extra): one fused loop per quantity.

Imported only when that backend is asked for, so ``import pelican_pin`` never imports numba.
Each loop runs the scalar body of :mod:`pelican_pin._kernels` (the same formulas as the numpy
blocks) on every state of a flat, C-contiguous block and writes the result once: the inputs are
read once and nothing else touches memory. The sines and cosines come from an inlined
``sincos``: Cody-Waite reduction by π/2 in three parts, then the Taylor series of ``sin`` to
``r¹⁵`` and of ``cos`` to ``r¹⁶`` on ``|r| <= π/4`` (truncation below 5e-17), all of it plain
arithmetic that LLVM vectorises. It agrees with ``numpy.sin``/``cos`` to a few ulps for
``|q| <= 1e6`` rad; a block holding a larger angle, a NaN or an inf is handed back to the numpy
path (which then computes it or raises the usual error). As on the numpy path, each loop
computes only the angles its quantity reads, ``q1 + q2`` from the addition formulas when both
joint angles are needed. :func:`whole` wraps a loop in a compiled call that also checks the
shapes and the overlap of ``out`` with the inputs, so that a whole batch costs one call with
no Python work per argument. Compiled code is cached on disk (the cache key holds the digest of
the formulas, :func:`_stamp`).
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

from . import _kernels
from .errors import PelicanError

__all__ = ["kernel", "require", "sincos", "whole"]

try:
    import numba as _nb
except ImportError as exc:  # the optional extra is not installed
    _nb = None
    _IMPORT_ERROR: ImportError | None = exc
else:
    _IMPORT_ERROR = None


def require() -> None:
    """Raise :class:`PelicanError` when numba cannot be imported."""
    if _nb is None:
        raise PelicanError(
            "backend='numba' needs the optional dependency numba "
            f"(pip install 'pelican-pin[fast]'); importing it failed: {_IMPORT_ERROR}"
        )


# π/2 = P1 + P2 + P3: P1 and P2 have 29 significant bits, so k·P1 and k·P2 are exact for
# |k| < 2^24; the inputs are limited to |q| <= LIMIT (|q1 + q2| <= 2 LIMIT, k < 2^21).
_P1 = float.fromhex("0x1.921fb54000000p+0")
_P2 = float.fromhex("0x1.10b4611800000p-30")
_P3 = float.fromhex("0x1.313198a2e0370p-61")
_TWO_OVER_PI = float.fromhex("0x1.45f306dc9c883p-1")
_ROUND = 6755399441055744.0  # 1.5 · 2^52: (x + _ROUND) - _ROUND rounds x to an integer
LIMIT = 1.0e6
_BIG = 1.7976931348623157e308  # largest float: abs(v) <= _BIG is False for NaN and inf

# sin r = r + r³ (S0 + r² (S1 + ...)), cos r = 1 - r²/2 + r⁴ (C0 + r² (C1 + ...))
_S = [(-1) ** k / math.factorial(2 * k + 1) for k in range(1, 8)]
_C = [(-1) ** k / math.factorial(2 * k) for k in range(2, 9)]
S0, S1, S2, S3, S4, S5, S6 = _S
C0, C1, C2, C3, C4, C5, C6 = _C


def sincos(x: float) -> tuple[float, float]:
    """``(sin x, cos x)`` for ``|x| <= 2e6`` (few-ulp accuracy), in vectorisable arithmetic."""
    k = (x * _TWO_OVER_PI + _ROUND) - _ROUND
    r = ((x - k * _P1) - k * _P2) - k * _P3
    z = r * r
    s = r + r * z * (S0 + z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6))))))
    c = 1.0 - 0.5 * z + z * z * (C0 + z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6))))))
    n = int(k)
    swap = (n & 1) != 0
    sn = c if swap else s
    cs = s if swap else c
    if (n & 2) != 0:  # quadrants 2, 3: sin < 0
        sn = -sn
    if ((n + 1) & 2) != 0:  # quadrants 1, 2: cos < 0
        cs = -cs
    return sn, cs


if _nb is not None:
    _sincos = _nb.njit(inline="always", cache=True)(sincos)

    # The angles each quantity needs, as on the numpy path (see _kernels._trig_np): the sum
    # from the addition formulas when both joint angles are needed, directly otherwise. The
    # mode is a constant of each loop (a plain int: closure contents are part of the cache
    # key, and a compiled function there would make it differ in every process).
    @_nb.njit(inline="always", cache=True)
    def _trig(q1, q2, mode):
        if mode == 2:  # Q2: q2 only
            s2, c2 = _sincos(q2)
            return (0.0, 0.0, s2, c2, 0.0, 0.0)
        s1, c1 = _sincos(q1)
        if mode == 1:  # PAIR: q1 and q1 + q2
            s12, c12 = _sincos(q1 + q2)
            return (s1, c1, 0.0, 0.0, s12, c12)
        s2, c2 = _sincos(q2)
        return (s1, c1, s2, c2, s1 * c2 + c1 * s2, c1 * c2 - s1 * s2)

    @_nb.njit(inline="always", cache=True)
    def _angles_ok(q1, q2):
        return abs(q1) <= LIMIT and abs(q2) <= LIMIT

    @_nb.njit(inline="always", cache=True)
    def _ok(v):
        return abs(v) <= _BIG

    _Consts = _kernels.Consts
    if len(_Consts._fields) != 18:
        raise ImportError("pelican_pin._numba._unpack must list every field of Consts")

    @_nb.njit(inline="always", cache=True)
    def _unpack(k):
        """The Consts the bodies read, from the float64 vector the loop receives."""
        return _Consts(
            k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[8],
            k[9], k[10], k[11], k[12], k[13], k[14], k[15], k[16], k[17],
        )  # fmt: skip

    # The helpers the bodies share become callable from compiled code (they stay plain
    # Python functions for the scalar path).
    for _helper in (
        _kernels._nle_body,
        _kernels._fd_body,
        _kernels._kinetic_body,
        _kernels._potential_body,
    ):
        _nb.extending.register_jitable(inline="always")(_helper)


# error_model="numpy": a division gives inf/NaN instead of a Python ZeroDivisionError check,
# which would stop LLVM from vectorising the loop (det M > 0 anyway).
_LOOP_OPTIONS = {"nogil": True, "cache": True, "error_model": "numpy"}


def _stamp() -> str:
    """Digest of the kernels' source: a compiled loop cached on disk for other formulas (the
    bodies are inlined from another file) is never reused, since it is part of the cache key."""
    return hashlib.sha256(Path(_kernels.__file__).read_bytes()).hexdigest()[:16]


def _loop_q(body, mode, nout, stamp):
    def loop(k, q, out):
        K = _unpack(k)
        bad = stamp == ""
        for i in range(out.shape[0] // nout):
            q1, q2 = q[2 * i], q[2 * i + 1]
            r = body(K, _trig(q1, q2, mode), (q1, q2))
            for j in range(nout):
                out[nout * i + j] = r[j]
            bad |= not _angles_ok(q1, q2)
        return bad

    return loop


def _loop_q_v(body, mode, nout, stamp):
    def loop(k, q, v, out):
        K = _unpack(k)
        bad = stamp == ""
        for i in range(out.shape[0] // nout):
            q1, q2 = q[2 * i], q[2 * i + 1]
            v1, v2 = v[2 * i], v[2 * i + 1]
            r = body(K, _trig(q1, q2, mode), (q1, q2), (v1, v2))
            for j in range(nout):
                out[nout * i + j] = r[j]
            bad |= not (_angles_ok(q1, q2) and _ok(v1) and _ok(v2))
        return bad

    return loop


def _loop_q_v_w(body, mode, nout, stamp):
    def loop(k, q, v, w, out):
        K = _unpack(k)
        bad = stamp == ""
        for i in range(out.shape[0] // nout):
            q1, q2 = q[2 * i], q[2 * i + 1]
            v1, v2 = v[2 * i], v[2 * i + 1]
            w1, w2 = w[2 * i], w[2 * i + 1]
            r = body(K, _trig(q1, q2, mode), (q1, q2), (v1, v2), (w1, w2))
            for j in range(nout):
                out[nout * i + j] = r[j]
            bad |= not (_angles_ok(q1, q2) and _ok(v1) and _ok(v2) and _ok(w1) and _ok(w2))
        return bad

    return loop


def _loop_x_w(body, mode, nout, stamp):
    def loop(k, x, w, out):
        K = _unpack(k)
        bad = stamp == ""
        for i in range(out.shape[0] // nout):
            q1, q2, v1, v2 = x[4 * i], x[4 * i + 1], x[4 * i + 2], x[4 * i + 3]
            w1, w2 = w[2 * i], w[2 * i + 1]
            r = body(K, _trig(q1, q2, mode), (q1, q2, v1, v2), (w1, w2))
            for j in range(nout):
                out[nout * i + j] = r[j]
            bad |= not (_angles_ok(q1, q2) and _ok(v1) and _ok(v2) and _ok(w1) and _ok(w2))
        return bad

    return loop


_LOOPS = {
    (2,): _loop_q,
    (2, 2): _loop_q_v,
    (2, 2, 2): _loop_q_v_w,
    (4, 2): _loop_x_w,
}


# --- one call for a whole batch ------------------------------------------------------------------

if _nb is not None:

    @_nb.njit(inline="always", cache=True)
    def _apart(x, y):
        """The memory of ``x`` and ``y`` does not overlap (both C-contiguous float64)."""
        xa, ya = x.ctypes.data, y.ctypes.data
        return xa + 8 * x.size <= ya or ya + 8 * y.size <= xa


def _whole(run, sizes, ndim_out, stamp):
    """``whole(k, *inputs, out) -> code``: ``run`` (the loop) over a whole batch, after the checks
    the Python side would otherwise make. Compiled for 2-D C-contiguous float64 inputs
    ``(N, size)`` and a C-contiguous writeable float64 ``out`` of ``N`` rows only: anything else
    is a TypeError (compilation is disabled). The caller checks ``out.shape``. Code 0: done;
    1: a NaN, inf or huge angle; 2: inputs of other sizes; 3: ``out`` overlaps an input.
    ``stamp`` (the digest of the formulas) sits in the closure so that it keys the disk cache."""
    arr2 = _nb.types.Array(_nb.float64, 2, "C")
    vec = _nb.types.Array(_nb.float64, 1, "C")
    out_t = _nb.types.Array(_nb.float64, ndim_out, "C")
    if len(sizes) == 1:
        (s0,) = sizes

        def whole1(k, a, out):
            if stamp == "" or a.shape[0] != out.shape[0] or a.shape[1] != s0:
                return 2
            if not _apart(a, out):
                return 3
            return 1 if run(k, a.reshape(a.size), out.reshape(out.size)) else 0

        fn, sig = whole1, (vec, arr2, out_t)
    elif len(sizes) == 2:
        s0, s1 = sizes

        def whole2(k, a, b, out):
            n = out.shape[0]
            if stamp == "" or a.shape[0] != n or b.shape[0] != n:
                return 2
            if a.shape[1] != s0 or b.shape[1] != s1:
                return 2
            if not (_apart(a, out) and _apart(b, out)):
                return 3
            return 1 if run(k, a.reshape(a.size), b.reshape(b.size), out.reshape(out.size)) else 0

        fn, sig = whole2, (vec, arr2, arr2, out_t)
    else:
        s0, s1, s2 = sizes

        def whole3(k, a, b, c, out):
            n = out.shape[0]
            if stamp == "" or a.shape[0] != n or b.shape[0] != n or c.shape[0] != n:
                return 2
            if a.shape[1] != s0 or b.shape[1] != s1 or c.shape[1] != s2:
                return 2
            if not (_apart(a, out) and _apart(b, out) and _apart(c, out)):
                return 3
            flat = (a.reshape(a.size), b.reshape(b.size), c.reshape(c.size))
            return 1 if run(k, flat[0], flat[1], flat[2], out.reshape(out.size)) else 0

        fn, sig = whole3, (vec, arr2, arr2, arr2, out_t)
    compiled = _nb.njit(_nb.int64(*sig), **_LOOP_OPTIONS)(fn)
    compiled.disable_compile()
    return compiled


_MODES = {_kernels.ALL: 0, _kernels.PAIR: 1, _kernels.Q2: 2}  # Op.trig -> mode of _trig
_RUNS: dict = {}
_KERNELS: dict = {}
_WHOLE: dict = {}


def _run(op):
    """The loop of ``op`` as a plain function (callable from compiled code), made once."""
    run = _RUNS.get(op.name)
    if run is None:
        body = _nb.extending.register_jitable(inline="always")(op.body)
        make = _LOOPS[tuple(size for _, size in op.args)]
        run = make(body, _MODES[op.trig], op.ncomp, _stamp())
        # A module attribute of its own name: the wrapper of _whole holds it in its closure,
        # whose contents are part of the disk cache's key, and a function reachable by name
        # is serialised by reference (by value it would drag in compiled functions that differ
        # in every process, and the cache would never be hit).
        run.__name__ = run.__qualname__ = f"_run_{op.name}"
        run.__module__ = __name__
        globals()[run.__name__] = run
        _nb.extending.register_jitable(run)
        _RUNS[op.name] = run
    return run


def kernel(op):
    """The compiled loop of ``op``: ``loop(k, *flat_inputs, flat_out) -> needs_numpy_path``,
    ``k`` the :class:`pelican_pin._kernels.Consts` as one float64 vector."""
    require()
    loop = _KERNELS.get(op.name)
    if loop is None:
        loop = _KERNELS[op.name] = _nb.njit(**_LOOP_OPTIONS)(_run(op))
    return loop


def whole(op):
    """The compiled whole-batch call of ``op`` (see :func:`_whole`)."""
    require()
    fn = _WHOLE.get(op.name)
    if fn is None:
        sizes = tuple(size for _, size in op.args)
        fn = _WHOLE[op.name] = _whole(_run(op), sizes, 1 + len(op.tail), _stamp())
    return fn
