"""Compiled loops over the formulas of :mod:`pelican_pin.formulas`, one per quantity, by numba.

Imported on first compilation only, so ``import pelican_pin`` never imports numba. A loop reads
each state of flat, C-contiguous float64 inputs, evaluates the quantity's formula on it with
:func:`pelican_pin.formulas.angles` (plain arithmetic, so LLVM vectorises the loop) and writes
the result once. It returns a code: 0 done; 1 some input is NaN or inf, or an angle is beyond
:data:`~pelican_pin.formulas.LIMIT` (the caller then raises, or uses the numpy path); 2 the
sizes do not fit together; 3 ``out`` overlaps an input. Its twin ``rows`` takes 2-D inputs
``(n, size)`` and ``out`` of shape ``(n, *shape)``, checks those shapes and runs the loop on
flat views. Each is compiled for one signature (compilation is then disabled, so other types
are a TypeError the caller catches) and cached on disk, keyed by the digest of the formulas.

Compiled as written, with no fast-math licence: every operation rounded as numpy rounds it, in
the same order, and the formulas take their sines and cosines from plain arithmetic
(:func:`~pelican_pin.formulas.sincos`), so a loop gives the numpy path's bits, on every CPU, for
a state alone or anywhere in a batch. Fusing multiply-adds (``fastmath={"contract"}``) runs
1.2-1.9 times as fast (``benchmarks/bench_fma.py``), but LLVM then chooses per copy of a loop
which product of ``a * b + c * d`` to fuse: on an AMD Zen, ``forward_dynamics_dv`` of half the
states came out an ulp apart alone (the scalar remainder) and in a batch (the vectorised body).
"""

from __future__ import annotations

import hashlib
import inspect
import logging
import types
from pathlib import Path
from typing import Any

from . import formulas as F
from .errors import PelicanError
from .quantities import Quantity

__all__ = ["kernel", "njit", "require"]

_LOG = logging.getLogger("pelican_pin")
_UNCACHED: list[str] = []  # the functions compiled without the disk cache (warned once)

try:
    import numba as nb
except ImportError as exc:  # pragma: no cover - numba is a dependency
    nb = None  # type: ignore[assignment]
    _IMPORT_ERROR: ImportError | None = exc
else:
    _IMPORT_ERROR = None

_BIG = 1.7976931348623157e308  # largest float: abs(v) <= _BIG is False for NaN and inf
_LIMIT = F.LIMIT


def require() -> None:
    """Raise :class:`PelicanError` when numba cannot be imported."""
    if nb is None:
        raise PelicanError(
            "the compiled path needs numba (pip install numba, a dependency of pelican-pin); "
            f"importing it failed: {_IMPORT_ERROR} (backend='numpy' works without it)"
        )


def _unpack(k: Any) -> F.Combinations:
    return F.Combinations(k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7])


def _bad(v: float) -> bool:
    return not abs(v) <= _BIG


def _wide(q: float) -> bool:
    return not abs(q) <= _LIMIT


def _apart(x: Any, y: Any) -> bool:
    """The memory of ``x`` and ``y`` does not overlap (both C-contiguous float64)."""
    xa, ya = x.ctypes.data, y.ctypes.data
    return (xa + 8 * x.size <= ya) | (ya + 8 * y.size <= xa)


def _store1(out: Any, i: int, nout: int, r: Any) -> None:
    out[i] = r


def _store(out: Any, i: int, nout: int, r: Any) -> None:
    for j in range(nout):  # a tuple of floats, unrolled
        out[nout * i + j] = r[j]


# The loops by argument sizes, each with its 2-D twin. A loop checks sizes and overlap, then
# runs over the states; `bad` is or-ed with `|` (no branch) so that the loop stays vectorisable.
# `stamp` (the quantity and the digest of the formulas) is read so that it is part of the
# closure, hence of the disk cache's key. The twin calls the loop as the global `_LOOP`, set
# per quantity by `kernel`: a compiled function in a closure would pickle with a random id.
_LOOP: Any = None


def _loop_q(formula, store, nout, tail, stamp):
    def loop(k, q, out):
        n = out.size // nout
        if stamp == "" or q.size != 2 * n:
            return 2
        if not _apart(q, out):
            return 3
        K = _unpack(k)
        bad = False
        for i in range(n):
            q1, q2 = q[2 * i], q[2 * i + 1]
            store(out, i, nout, formula(K, F.angles(q1, q2)))
            bad |= _wide(q1) | _wide(q2)
        return 1 if bad else 0

    def rows(k, q, out):
        ok = stamp != "" and q.shape[0] == out.shape[0] and out.shape[1:] == tail
        return _LOOP(k, q.reshape(-1), out.reshape(-1)) if ok else 2

    return loop, rows


def _loop_q_v(formula, store, nout, tail, stamp):
    def loop(k, q, v, out):
        n = out.size // nout
        if stamp == "" or q.size != 2 * n or v.size != 2 * n:
            return 2
        if not (_apart(q, out) and _apart(v, out)):
            return 3
        K = _unpack(k)
        bad = False
        for i in range(n):
            q1, q2, v1, v2 = q[2 * i], q[2 * i + 1], v[2 * i], v[2 * i + 1]
            store(out, i, nout, formula(K, F.angles(q1, q2), (v1, v2)))
            bad |= _wide(q1) | _wide(q2) | _bad(v1) | _bad(v2)
        return 1 if bad else 0

    def rows(k, q, v, out):
        ok = stamp != "" and q.shape[0] == v.shape[0] == out.shape[0] and out.shape[1:] == tail
        return _LOOP(k, q.reshape(-1), v.reshape(-1), out.reshape(-1)) if ok else 2

    return loop, rows


def _loop_q_v_w(formula, store, nout, tail, stamp):
    def loop(k, q, v, w, out):
        n = out.size // nout
        if stamp == "" or q.size != 2 * n or v.size != 2 * n or w.size != 2 * n:
            return 2
        if not (_apart(q, out) and _apart(v, out) and _apart(w, out)):
            return 3
        K = _unpack(k)
        bad = False
        for i in range(n):
            q1, q2, v1, v2 = q[2 * i], q[2 * i + 1], v[2 * i], v[2 * i + 1]
            w1, w2 = w[2 * i], w[2 * i + 1]
            store(out, i, nout, formula(K, F.angles(q1, q2), (v1, v2), (w1, w2)))
            bad |= _wide(q1) | _wide(q2) | _bad(v1) | _bad(v2) | _bad(w1) | _bad(w2)
        return 1 if bad else 0

    def rows(k, q, v, w, out):
        n = out.shape[0] if stamp != "" and out.shape[1:] == tail else -1
        ok = q.shape[0] == v.shape[0] == w.shape[0] == n
        return _LOOP(k, q.reshape(-1), v.reshape(-1), w.reshape(-1), out.reshape(-1)) if ok else 2

    return loop, rows


def _loop_x_w(formula, store, nout, tail, stamp):
    def loop(k, x, w, out):
        n = out.size // nout
        if stamp == "" or x.size != 4 * n or w.size != 2 * n:
            return 2
        if not (_apart(x, out) and _apart(w, out)):
            return 3
        K = _unpack(k)
        bad = False
        for i in range(n):
            q1, q2, v1, v2 = x[4 * i], x[4 * i + 1], x[4 * i + 2], x[4 * i + 3]
            w1, w2 = w[2 * i], w[2 * i + 1]
            store(out, i, nout, formula(K, F.angles(q1, q2), (v1, v2), (w1, w2)))
            bad |= _wide(q1) | _wide(q2) | _bad(v1) | _bad(v2) | _bad(w1) | _bad(w2)
        return 1 if bad else 0

    def rows(k, x, w, out):
        ok = stamp != "" and x.shape[0] == w.shape[0] == out.shape[0] and out.shape[1:] == tail
        return _LOOP(k, x.reshape(-1), w.reshape(-1), out.reshape(-1)) if ok else 2

    return loop, rows


_LOOPS = {(2,): _loop_q, (2, 2): _loop_q_v, (2, 2, 2): _loop_q_v_w, (4, 2): _loop_x_w}
_READY: list[bool] = []


#: Formulas left to LLVM's inliner rather than numba's: inlined into a caller that is itself
#: inlined, ``angles_of`` (a named tuple two calls deep) stops LLVM from vectorising every
#: loop (measured: torque 13 -> 28 ns per state), and the M⁻¹ products of the forward-dynamics
#: derivatives grow the state-space Jacobian's loop until it compiles for 17 s.
_NOT_INLINED = {"angles_of", "forward_dynamics_dq", "forward_dynamics_dv", "inertia_inverse"}


def _stamp() -> str:
    return hashlib.sha256(Path(F.__file__).read_bytes()).hexdigest()[:16]


def _register() -> None:
    """Make the formulas and helpers callable from compiled code (they stay plain functions)."""
    if _READY:
        return
    for name, obj in vars(F).items():  # the formulas and their private helpers
        if inspect.isfunction(obj) and obj.__module__ == F.__name__:
            nb.extending.register_jitable(inline="never" if name in _NOT_INLINED else "always")(obj)
    for fn in (_unpack, _bad, _wide, _apart, _store1, _store):
        nb.extending.register_jitable(inline="always")(fn)
    _READY.append(True)


def kernel(qty: Quantity) -> tuple[Any, Any]:
    """The compiled loop of ``qty`` and its 2-D twin: ``loop(k, *flat_inputs, flat_out) -> code``
    (see above), ``k`` the :class:`~pelican_pin.formulas.Combinations` as a float64 vector."""
    require()
    _register()
    store, stamp = _store1 if qty.ncomp == 1 else _store, f"{qty.name} {_stamp()}"
    loop, rows = _LOOPS[qty.sizes](qty.formula, store, qty.ncomp, qty.shape, stamp)
    ro, ro2 = (nb.types.Array(nb.float64, d, "C", readonly=True) for d in (1, 2))
    rw = nb.types.Array(nb.float64, 1 + len(qty.shape), "C")
    flat = _jit(loop, "loop", qty, nb.int64(ro, *(ro,) * len(qty.args), nb.float64[::1]))
    rows = types.FunctionType(
        rows.__code__, {**globals(), "_LOOP": flat}, "", None, rows.__closure__
    )
    return flat, _jit(rows, "rows", qty, nb.int64(ro, *(ro2,) * len(qty.args), rw))


def _jit(fn: Any, kind: str, qty: Quantity, sig: Any) -> Any:
    # A plain name: the disk cache keys functions by qualified name and closure contents.
    fn.__qualname__ = fn.__name__ = f"{kind}_{'_'.join(qty.args)}"
    fn = njit(fn, sig)
    fn.disable_compile()
    return fn


def njit(fn: Any, sig: Any, **options: Any) -> Any:
    """``fn`` compiled for ``sig`` (``nogil``, numpy's error model) and cached on disk, or, where
    numba finds no writable cache folder (a read-only install with no writable home, and no
    ``NUMBA_CACHE_DIR``), compiled for this process only, with one warning."""
    options = {"nogil": True, "error_model": "numpy", **options}
    try:
        return nb.njit(sig, cache=True, **options)(fn)
    except RuntimeError as exc:  # numba: "cannot cache function ...: no locator available"
        if "cannot cache" not in str(exc):
            raise
    if not _UNCACHED:
        _LOG.warning(
            "numba cannot write its disk cache (no writable __pycache__ beside pelican_pin, "
            "~/.cache or NUMBA_CACHE_DIR): the loops are compiled for this process only, "
            "seconds each; set NUMBA_CACHE_DIR to a writable folder to keep them"
        )
    _UNCACHED.append(fn.__name__)
    return nb.njit(sig, cache=False, **options)(fn)
