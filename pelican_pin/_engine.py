"""Evaluation of the analytic face: cheap input checks, cache-sized blocks, ``out=``, threads.

:func:`evaluate` runs one quantity of :mod:`pelican_pin._kernels` over a batch:

1. the common case (C-contiguous float64 arrays of one batch shape, ``workers=1``) skips the
   general machinery: on the numpy backend a batch of at most :data:`BLOCK` states is one block
   computed directly; on the numba backend one compiled call checks the shapes and runs the
   loop over the whole batch (:func:`_numba_whole`, about 2 µs per call);
2. otherwise, structural checks (type, dtype kind, last axis, broadcastable batches) cost O(1);
   when one fails, the reference validators of :mod:`pelican_pin._validate` run and raise their
   usual :class:`PelicanError`, so messages (and which argument is named first) are unchanged;
3. a single state (every argument one-dimensional) takes the scalar path: plain floats, the same
   operations as the numpy blocks, a few microseconds per call;
4. larger batches are processed in blocks of :data:`BLOCK` (scratch space bounded and in
   cache). NaN and inf are looked for block by block in the same pass: for a quantity that reads
   every input entry, in its result (one check instead of one per input: a NaN or inf input
   always reaches the result), and only when that is not finite in the inputs, which tells bad
   input (raised) from an overflow of finite input (returned, as IEEE arithmetic gives it);
   for the others, in the inputs first;
5. ``workers > 1`` splits the blocks over threads (numpy's ufuncs and the numba kernels release
   the GIL); the numbers do not depend on the number of workers.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence
from typing import Any

import numpy as np

from ._kernels import Bound, Consts, Op, Workspace, bound, scalar_trig
from ._validate import broadcast_vectors, check_params
from .errors import PelicanError
from .params import PelicanParams

__all__ = ["BACKENDS", "BLOCK", "evaluate"]

#: States per block: the 10-20 scratch rows (128 KiB each) an operation touches stay in the
#: L2/L3 caches, and the per-call overhead of ~40 ufunc calls is under 2 ns per state.
BLOCK = 16384
BACKENDS = ("numpy", "numba")


def _reference_check(op: Op, values: Sequence[Any]) -> list[np.ndarray]:
    """The original validation: raises the usual :class:`PelicanError` for bad input."""
    return broadcast_vectors(
        {name: v for (name, _), v in zip(op.args, values)},
        sizes={name: size for name, size in op.args},
    )


def _structure(op: Op, values: Sequence[Any]) -> tuple[list[np.ndarray], tuple[int, ...]]:
    """float64 arrays of the arguments and their broadcast batch shape (finiteness unchecked)."""
    arrays = []
    for (_, size), value in zip(op.args, values):
        if isinstance(value, np.ndarray):
            arr = value if type(value) is np.ndarray else np.asarray(value)
        else:
            try:
                arr = np.asarray(value)
            except (ValueError, TypeError):
                arr = None
        if arr is None or arr.dtype.kind not in "iuf" or arr.ndim == 0 or arr.shape[-1] != size:
            checked = _reference_check(op, values)  # raises the usual error
            return checked, checked[0].shape[:-1]
        if arr.dtype != np.float64:
            arr = arr.astype(np.float64)
        arrays.append(arr)
    batch = arrays[0].shape[:-1]
    if all(a.shape[:-1] == batch for a in arrays):
        return arrays, batch
    try:
        batch = np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
    except ValueError:
        checked = _reference_check(op, values)  # raises the usual error
        return checked, checked[0].shape[:-1]
    return arrays, batch


def _check_workers(workers: Any) -> int:
    if (
        isinstance(workers, (bool, np.bool_))
        or not isinstance(workers, (int, np.integer))
        or workers < 1
    ):
        raise PelicanError(
            f"workers must be an integer >= 1 (threads sharing the blocks), got {workers!r}"
        )
    return int(workers)


def _check_out(out: Any, shape: tuple[int, ...]) -> np.ndarray:
    if (
        not isinstance(out, np.ndarray)
        or out.dtype != np.float64
        or out.shape != shape
        or not out.flags.c_contiguous
        or not out.flags.writeable
    ):
        if isinstance(out, np.ndarray):
            flags = "C-contiguous" if out.flags.c_contiguous else "not C-contiguous"
            ro = "" if out.flags.writeable else ", read-only"
            got = f"a {out.dtype} array of shape {out.shape} ({flags}{ro})"
        else:
            got = type(out).__name__
        raise PelicanError(
            f"out must be a writeable, C-contiguous float64 array of shape {shape}, got {got}"
        )
    return out


_LOCAL = threading.local()


def _workspace(size: int) -> Workspace:
    """This thread's scratch space (kept between calls: at most a few MiB per thread)."""
    ws = getattr(_LOCAL, "ws", None)
    if ws is None or ws.size < size:
        ws = _LOCAL.ws = Workspace(max(size, BLOCK))
    return ws


def _finite(block: np.ndarray, ws: Workspace | None = None) -> bool:
    """No NaN or inf in ``block`` (the mask goes to scratch space when ``ws`` is given)."""
    mask = np.isfinite(block) if ws is None else np.isfinite(block, ws.mask(block.shape[-1]))
    return np.count_nonzero(mask) == mask.size


def _scalar(op: Op, K: Consts, arrays: list[np.ndarray], values, out):
    """One state in plain floats (bit-for-bit the numbers of the numpy blocks)."""
    lists = [a.tolist() for a in arrays]
    if not math.isfinite(sum(map(sum, lists))):  # NaN or inf, or finite values overflowing
        _reference_check(op, values)  # raises for NaN and inf
    res = op.body(K, scalar_trig(lists[0][0], lists[0][1], op.trig), *lists)
    if out is not None:
        out.reshape(-1)[:] = res
        return out
    if not op.tail:
        return np.float64(res[0])
    return np.array(res).reshape(op.tail)


class _Run:
    """The blocks of one call: flat ``(N, size)`` inputs, the flat ``(N, ncomp)`` result."""

    def __init__(self, op, K: Bound, flats, checked, res2, kernel):
        self.op, self.K, self.flats, self.checked, self.res2 = op, K, flats, checked, res2
        self.kernel = kernel  # the compiled loop, or None for the numpy blocks
        self.block = BLOCK
        self.stop = False
        # Every input entry the quantity reads reaches its result through arithmetic that keeps
        # NaN and inf (no comparisons, no division by an input), so a finite result proves finite
        # inputs; a non-finite one (or an overflow) sends the block to the check of the inputs.
        # Quantities that ignore an entry (q1 for those of q2 only) check their inputs first.
        self.after = op.reads_all

    def blocks(self, b0: int, b1: int) -> bool:
        """Blocks ``b0 <= b < b1``; False as soon as one holds a NaN or inf."""
        if self.after:  # a NaN or inf input is computed on before it is found: no warning then
            with np.errstate(invalid="ignore"):
                return self._blocks(b0, b1)
        return self._blocks(b0, b1)

    def _blocks(self, b0: int, b1: int) -> bool:
        n_total = self.res2.shape[0]
        ws = _workspace(min(self.block, n_total))
        for b in range(b0, b1):
            if self.stop:
                return True
            i0 = b * self.block
            i1 = min(i0 + self.block, n_total)
            ins = [f[i0:i1] for f in self.flats]
            out = self.res2[i0:i1]
            ws.n = i1 - i0
            if self.kernel is not None and self._numba_block(ins, out, ws):
                continue
            if self.after:  # compute, then look at the result: one check instead of one per input
                self.op.numpy(self.K.arrays, ins, out, ws)
                if _finite(out, ws) or self._inputs_finite(ins, ws):
                    continue
            elif self._inputs_finite(ins, ws):
                self.op.numpy(self.K.arrays, ins, out, ws)
                continue
            self.stop = True
            return False
        return True

    def _inputs_finite(self, ins, ws) -> bool:
        return all(done or _finite(blk, ws) for blk, done in zip(ins, self.checked))

    def _numba_block(self, ins, out, ws) -> bool:
        """Run the compiled kernel; False when the block needs the numpy path (NaN, big angles)."""
        flat = []
        for j, blk in enumerate(ins):
            if not blk.flags.c_contiguous:  # strided or broadcast: stage a contiguous copy
                buf = ws.block(f"stage{j}", blk.shape[1])
                np.copyto(buf, blk)
                blk = buf
            flat.append(blk.reshape(-1))
        return not self.kernel(self.K.vector, *flat, out.reshape(-1))


# The last parameter set and its constants, one tuple (read and replaced atomically, so
# threads using other parameter sets never mix them up): saves hashing the dataclass per call.
_LAST: list[tuple[Any, Any]] = [(None, None)]
_NUMBA: list = []  # the numba module, once imported


def _bound(params: PelicanParams) -> Bound:
    last, K = _LAST[0]
    if last is not params:
        K = bound(params)
        _LAST[0] = (params, K)
    return K


def _numba():
    if not _NUMBA:
        from . import _numba

        _NUMBA.append(_numba)
    return _NUMBA[0]


def evaluate(
    op: Op,
    values: Sequence[Any],
    params: PelicanParams,
    out: np.ndarray | None = None,
    workers: int = 1,
    backend: str = "numpy",
):
    """Evaluate ``op`` on the arguments ``values`` (see the module docstring)."""
    if type(workers) is int and workers == 1:  # the common case, with the least overhead
        if backend == "numpy":
            res = _numpy_single(op, values, params, out)
        elif backend == "numba":
            res = _numba_whole(op, values, params, out)
        else:
            res = None
        if res is not None:
            return res
    if not isinstance(params, PelicanParams):
        check_params(params)  # raises the usual error
    arrays, batch = _structure(op, values)
    kernel = None
    if backend != "numpy":
        if backend not in BACKENDS:
            raise PelicanError(f"backend must be one of {BACKENDS}, got {backend!r}")
        kernel = _numba().kernel(op)  # raises PelicanError without numba
    if type(workers) is not int or workers != 1:
        workers = _check_workers(workers)
    shape = (*batch, *op.tail)
    if out is not None:
        out = _check_out(out, shape)
    K = _bound(params)
    if not batch and kernel is None:
        return _scalar(op, K.floats, arrays, values, out)
    n = math.prod(batch)
    target = out
    if out is not None and any(np.may_share_memory(out, a) for a in arrays):
        target = None  # compute aside, then copy: the output overlaps an input
    res = np.empty(shape) if target is None else target
    if n:
        _run_blocks(op, K, arrays, batch, values, res.reshape(n, op.ncomp), workers, kernel)
    if out is not None:
        if res is not out:
            np.copyto(out, res)
        return out
    return res if batch else res[()]


_F64 = np.dtype(np.float64)


def _plain(op: Op, values: Sequence[Any], params: Any, out: Any):
    """``(inputs, result)`` in the common case, else None.

    The common case: C-contiguous float64 arrays of one batch shape (no broadcasting), the arm
    a :class:`PelicanParams`, ``out`` absent or a fitting array that overlaps no input. Its
    checks cost a few attribute reads per argument; anything else takes the general path.
    """
    if type(params) is not PelicanParams:
        return None
    batch = None
    flats = []
    for (_, size), v in zip(op.args, values):
        if (
            type(v) is not np.ndarray
            or v.dtype != _F64
            or not v.flags.c_contiguous
            or not v.ndim
            or v.shape[-1] != size
        ):
            return None
        if batch is None:
            batch = v.shape[:-1]
        elif v.shape[:-1] != batch:
            return None
        flats.append(v)
    if not batch:
        return None  # a single state: the scalar path
    shape = (*batch, *op.tail)
    if out is None:
        res = np.empty(shape)
    elif (
        type(out) is np.ndarray
        and out.dtype == _F64
        and out.shape == shape
        and out.flags.c_contiguous
        and out.flags.writeable
        and not any(np.may_share_memory(out, f) for f in flats)
    ):
        res = out
    else:
        return None
    return flats, res


def _numba_whole(op: Op, values: Sequence[Any], params: Any, out: Any):
    """The common case on the compiled backend in one compiled call, or None.

    2-D C-contiguous float64 inputs ``(N, size)`` and ``out`` absent or a fitting writeable
    array overlapping no input: the compiled wrapper (:func:`pelican_pin._numba.whole`) checks
    the shapes and the overlap and runs the loop, which reads each input once and writes the
    result once, with no block loop in Python (a couple of microseconds per call). Anything
    else (other types are a TypeError of the wrapper), and a batch holding a NaN, an inf or a
    huge angle, returns None: the general path then does the work or raises.
    """
    if type(params) is not PelicanParams:
        return None
    for v in values:
        if type(v) is not np.ndarray:
            return None
    if values[0].ndim != 2:
        return None
    shape = (values[0].shape[0], *op.tail)
    if out is None:
        res = np.empty(shape)
    elif type(out) is np.ndarray and out.shape == shape:
        res = out
    else:
        return None
    try:
        code = _numba().whole(op)(_bound(params).vector, *values, res)
    except TypeError:  # not the types it was compiled for
        return None
    return res if code == 0 else None


def _numpy_single(op: Op, values: Sequence[Any], params: Any, out: Any):
    """The common case (:func:`_plain`) of at most one block on the numpy backend, without the
    block machinery. None when the result is not finite (the general path then finds the NaN
    or inf input and raises, or returns the overflow) or when the batch is larger."""
    plain = _plain(op, values, params, out)
    if plain is None:
        return None
    flats, res = plain
    n = res.size // op.ncomp
    if n > BLOCK or not n:
        return None if n else res
    ins = [f if f.ndim == 2 else f.reshape(n, size) for f, (_, size) in zip(flats, op.args)]
    res2 = res.reshape(n, op.ncomp)
    ws = _workspace(n)
    ws.n = n
    if op.reads_all:
        with np.errstate(invalid="ignore"):
            op.numpy(_bound(params).arrays, ins, res2, ws)
        if not _finite(res2, ws):
            return None
    else:
        if not all(_finite(x, ws) for x in ins):
            return None
        op.numpy(_bound(params).arrays, ins, res2, ws)
    return res


def _run_blocks(op, K, arrays, batch, values, res2, workers, kernel) -> None:
    n = res2.shape[0]
    flats, checked = [], []
    for arr, (_, size) in zip(arrays, op.args):
        full = arr if arr.shape[:-1] == batch else np.broadcast_to(arr, (*batch, size))
        flats.append(full.reshape(n, size))
        # Small arguments (one state broadcast over the batch ...) are checked once, here.
        small = arr.size <= 2 * size * BLOCK and arr.size < full.size
        if small and not _finite(arr):
            _reference_check(op, values)
        checked.append(small)
    run = _Run(op, K, flats, checked, res2, kernel)
    nblocks = -(-n // run.block)
    workers = min(workers, nblocks)
    ok = run.blocks(0, nblocks) if workers == 1 else _threads(run, nblocks, workers)
    if not ok:
        _reference_check(op, values)  # raises: some entry is NaN or inf


def _threads(run: _Run, nblocks: int, workers: int) -> bool:
    bounds = [nblocks * k // workers for k in range(workers + 1)]
    results: list[bool] = [True] * workers
    errors: list[BaseException] = []

    def work(k: int) -> None:
        try:
            results[k] = run.blocks(bounds[k], bounds[k + 1])
        except BaseException as exc:  # re-raised in the calling thread
            run.stop = True
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(1, workers)]
    for t in threads:
        t.start()
    work(0)
    for t in threads:
        t.join()
    if errors:
        raise errors[0]
    return all(results)
