"""Evaluation of one quantity of :mod:`pelican_pin.quantities` over a batch.

Two paths evaluate the same formula function (the sines and cosines are plain arithmetic,
:func:`pelican_pin.formulas.sincos`, in both) and give the same bits:

- **compiled** (:mod:`pelican_pin._numba`): one numba loop per quantity over the flat batch (and
  a twin for rows), compiled on first use, with no fast-math licence, and cached on disk;
- **numpy** (no compilation): the formula on numpy columns, in blocks of :data:`NUMPY_BLOCK` states
  (bounded scratch memory). It is also the reference the compiled path is tested against, and
  the path for angles beyond :data:`~pelican_pin.formulas.LIMIT`, where numpy's own sine and
  cosine are used.

``backend="auto"`` (the default) runs plain numpy until a quantity's numpy work (its states,
plus :data:`CALL_COST` per call for the overhead) would reach :data:`COMPILE_WORK`: then it
compiles that quantity (1.5-3.5 s on a cold cache, 10-30 times that numpy work; well under
a second from the disk cache) and uses the compiled loop for every later call of it, single states included.
So a call of a million states compiles at once, a loop of single states after 1,000 calls, and
a short script, or ``pelican-pin verify`` (at most 2e5 states per quantity), never waits. The
environment variable ``PELICAN_PIN_NO_COMPILE=1`` keeps ``"auto"`` on numpy. ``"numba"`` compiles at
once, ``"numpy"`` never does. The common case (C-contiguous float64 arrays, one state or rows
``(n, size)`` of one batch, ``workers=1``) goes straight to a compiled loop, whose own size and
shape checks send anything else to the general path: the reference validators of
:mod:`pelican_pin._validate`, broadcasting, copies of strided inputs, ``out=`` checks, then the
loop or the numpy blocks, on ``workers`` threads.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from . import formulas as F
from ._validate import allocation_error, broadcast_vectors
from .errors import PelicanError
from .params import PELICAN, PelicanParams
from .quantities import Quantity

__all__ = ["BACKENDS", "COMPILE_WORK", "compile_now", "constants", "evaluate", "resolve_backend"]

BACKENDS = ("auto", "numba", "numpy")
#: States per thread task (whole blocks of this size).
BLOCK = 16384
#: States per block of the numpy path: its temporaries (~30 arrays) stay in the L2 cache.
NUMPY_BLOCK = 4096
#: Numpy work (in states) after which a quantity is compiled: ~0.1-0.2 s of numpy time.
COMPILE_WORK = 1_000_000
#: The overhead of one numpy-path call, counted as this many states (~0.1 ms: a one-state call
#: costs about as much as 1,100 states of a large one, ``benchmarks/bench_control.py``).
CALL_COST = 1000
#: Set ``PELICAN_PIN_NO_COMPILE=1`` to keep ``backend="auto"`` on the numpy path.
NO_COMPILE = os.environ.get("PELICAN_PIN_NO_COMPILE", "") not in ("", "0")

_F64 = np.dtype(np.float64)
_KERNELS: dict[str, Any] = {}  # compiled loops (flat, rows), by quantity name
_WORK: dict[str, int] = {}  # numpy work so far, by quantity name
# The last parameter set, its combinations as floats and as a vector: one tuple, read and
# replaced at once, so that threads using other arms never mix their constants.
_LAST: list[tuple[Any, Any, Any]] = [(PELICAN, None, None)]


def constants(params: Any) -> tuple[F.Combinations, np.ndarray]:
    """The combinations of ``params`` as floats and as a float64 vector."""
    last, k, vec = _LAST[0]
    if params is not last or k is None:
        if not isinstance(params, PelicanParams):
            raise PelicanError(f"params must be a PelicanParams, got {type(params).__name__}")
        k = F.Combinations(*(float(v) for v in F.combinations(params)))
        vec = np.array(k)
        vec.flags.writeable = False
        _LAST[0] = (params, k, vec)  # one tuple: threads never mix two arms' constants
    return k, vec


#: What a compiled loop raises on arguments it has no version for: ``TypeError``, and numba's
#: own errors for types it cannot read (a masked array); the general path then says why.
_DISPATCH_ERRORS: tuple[type[Exception], ...] = (TypeError,)


def compile_now(qty: Quantity) -> Any:
    """The compiled loops of ``qty``, compiled (or loaded from the disk cache) if need be."""
    global _DISPATCH_ERRORS
    fn = _KERNELS.get(qty.name)
    if fn is None:
        from numba.core.errors import NumbaError

        from . import _numba

        _DISPATCH_ERRORS = (TypeError, NumbaError)
        fn = _KERNELS[qty.name] = _numba.kernel(qty)
    return fn


def evaluate(
    qty: Quantity,
    values: Sequence[Any],
    params: Any,
    out: Any = None,
    workers: Any = 1,
    backend: str = "auto",
) -> Any:
    """``qty`` on the batched arguments ``values`` (see the module docstring)."""
    kern = _KERNELS.get(qty.name)
    if kern is not None and backend == "auto" and type(workers) is int and workers == 1:
        last, _, vec = _LAST[0]
        v0 = values[0]
        if params is last and vec is not None and type(v0) is _ND:
            try:
                if v0.ndim == 1 and out is None:  # one state: the loop checks the sizes;
                    for v in values:  # every argument an ndarray (not a masked array, whose
                        if type(v) is not _ND:  # data numba's dispatch may read as an
                            break  # ndarray's, nor a list): inline, as a call costs 50 ns
                    else:
                        res = np.empty(qty.ncomp)
                        if kern[0](vec, *values, res) == 0:
                            shape = qty.shape
                            if len(shape) == 1:
                                return res
                            return res.reshape(shape) if shape else res[0]
                elif v0.ndim == 2 and _rows(values) and (out is None or type(out) is np.ndarray):
                    res = np.empty((len(v0), *qty.shape)) if out is None else out
                    if kern[1](vec, *values, res) == 0:  # rows (n, size): it checks the shapes
                        return res
            except _DISPATCH_ERRORS:  # not float64 arrays, or out of another rank or dtype
                pass
    return _general(qty, values, params, out, workers, backend)


_ND = np.ndarray


def _rows(values: Sequence[Any]) -> bool:
    """All are C-contiguous float64 2-D arrays (the general path copies others, once)."""
    for v in values:
        if type(v) is not np.ndarray or v.ndim != 2 or v.dtype is not _F64:
            return False
        if not v.flags.c_contiguous:
            return False
    return True


def _general(qty, values, params, out, workers, backend):
    if backend not in BACKENDS:
        raise PelicanError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if (
        isinstance(workers, (bool, np.bool_))
        or not isinstance(workers, (int, np.integer))
        or workers < 1
    ):
        raise PelicanError(
            f"workers must be an integer >= 1 (threads sharing the batch), got {workers!r}"
        )
    k, vec = constants(params)
    if any(type(v).__module__.startswith("dask") for v in values):
        if out is not None:  # (it was ignored: the buffer left as it was)
            raise PelicanError(
                "out= takes no dask result: a dask argument gives a lazy dask array; compute "
                "it into memory (np.asarray) or store it (dask.array.store) instead"
            )
        from ._dask import evaluate_lazily

        return evaluate_lazily(evaluate, qty, values, params, backend)
    arrays = broadcast_vectors(dict(zip(qty.args, values)), sizes=dict(zip(qty.args, qty.sizes)))
    batch = arrays[0].shape[:-1]
    shape = (*batch, *qty.shape)
    if out is not None:
        _check_out(out, shape)
    n = math.prod(batch)
    try:
        flats = [np.ascontiguousarray(a).reshape(-1) for a in arrays]
        overlap = out is not None and any(np.may_share_memory(out, f) for f in flats)
        res = np.empty(shape) if out is None or overlap else out
    except MemoryError:
        raise allocation_error(batch, qty.ncomp + sum(qty.sizes)) from None
    if n:
        _run(qty, k, vec, flats, res.reshape(-1), n, int(workers), backend)
    if res is not out and out is not None:
        np.copyto(out, res)
        res = out
    return res if batch or out is not None else res[()]


def _check_out(out: Any, shape: tuple[int, ...]) -> None:
    got = type(out).__name__
    if type(out) is np.ndarray:
        c, w = out.flags.c_contiguous, out.flags.writeable
        if out.dtype == np.float64 and out.shape == shape and c and w:
            return
        flags = ("C-contiguous" if c else "not C-contiguous") + ("" if w else ", read-only")
        got = f"a {out.dtype} array of shape {out.shape} ({flags})"
    raise PelicanError(
        f"out must be a writeable, C-contiguous float64 array of shape {shape}, got {got}"
    )


def resolve_backend(qty: Quantity, n: int) -> str:
    """The backend ``"auto"`` takes for one call of ``n`` states of ``qty`` now (its work
    counted, as by that call): ``"numba"`` or ``"numpy"``. A dask graph decides once, for the
    whole batch, so that its blocks give the numbers of the in-memory call."""
    return "numba" if _use_compiled(qty, n, "auto") else "numpy"


def _use_compiled(qty: Quantity, n: int, backend: str) -> bool:
    if backend != "auto":
        return backend == "numba"
    if qty.name in _KERNELS:
        return True
    if NO_COMPILE:
        return False
    work = _WORK[qty.name] = _WORK.get(qty.name, 0) + n + CALL_COST
    return work >= COMPILE_WORK


def _run(qty, k, vec, flats, flat_out, n, workers, backend) -> None:
    """Fill ``flat_out`` from validated, flat, C-contiguous inputs."""
    sizes, nc = qty.sizes, qty.ncomp
    if _use_compiled(qty, n, backend):
        kern = compile_now(qty)[0]

        def task(i0: int, i1: int) -> int:
            ins = [f[i0 * s : i1 * s] for f, s in zip(flats, sizes)]
            return kern(vec, *ins, flat_out[i0 * nc : i1 * nc])

        if not any(_split(task, n, workers)):
            return
        # Inputs are finite (validated): the loop saw an angle beyond LIMIT.
    out2 = flat_out.reshape(n, nc)
    cols = [f.reshape(n, s) for f, s in zip(flats, sizes)]

    def blocks(i0: int, i1: int) -> int:
        for b0 in range(i0, i1, NUMPY_BLOCK):
            b1 = min(i1, b0 + NUMPY_BLOCK)
            _numpy_block(qty, k, [c[b0:b1] for c in cols], out2[b0:b1])
        return 0

    _split(blocks, n, workers)


def _numpy_block(qty: Quantity, k: F.Combinations, cols, out2: np.ndarray) -> None:
    """The formula on numpy columns: one block of states."""
    q = cols[0]
    if not (np.abs(q[:, :2]) <= F.LIMIT).all():
        (s1, c1), (s2, c2) = _sincos_wide(q[:, 0]), _sincos_wide(q[:, 1])
        t = F.angles_of(s1, c1, s2, c2)
    else:
        t = F.angles(q[:, 0], q[:, 1])
    vectors = [(q[:, 2], q[:, 3])] if q.shape[1] == 4 else []
    vectors += [(c[:, 0], c[:, 1]) for c in cols[1:]]
    assert qty.formula is not None  # the registry's entries without one never come here
    res = qty.formula(k, t, *vectors)
    if qty.ncomp == 1:
        out2[:, 0] = res
    else:
        for j, comp in enumerate(res):
            out2[:, j] = comp


def _sincos_wide(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`~pelican_pin.formulas.sincos` within its range, numpy's beyond it."""
    with np.errstate(over="ignore", invalid="ignore"):  # the polynomial at angles it discards
        s, c = F.sincos(x)
    far = ~(np.abs(x) <= F.LIMIT)
    return np.where(far, np.sin(x), s), np.where(far, np.cos(x), c)


def _split(task: Callable[[int, int], int], n: int, workers: int) -> list[int]:
    """``task(i0, i1)`` over ``[0, n)`` in up to ``workers`` threads of whole blocks."""
    nblocks = -(-n // BLOCK)
    workers = min(workers, nblocks)
    if workers <= 1:
        return [task(0, n)]
    from concurrent.futures import ThreadPoolExecutor  # imported on first use: 9 ms

    edges = [min(n, BLOCK * (nblocks * j // workers)) for j in range(workers + 1)]
    with ThreadPoolExecutor(workers - 1) as pool:  # the calling thread takes the first part
        rest = [pool.submit(task, edges[j], edges[j + 1]) for j in range(1, workers)]
        return [task(edges[0], edges[1])] + [f.result() for f in rest]
