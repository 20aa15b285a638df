"""One RK4 stage of the analytic simulation, fused into one compiled loop over the batch.

:func:`pelican_pin.sim.simulate` (``backend="analytic"``, ``method="rk4"``) evaluates the
controller in Python at each stage and hands its torque here: one pass over the batch clips
it, evaluates :func:`pelican_pin.formulas.forward_dynamics`, the power ``q̇ᵀτ``, adds the stage
to the RK4 sums and writes the state of the next stage (or, at the last stage, of the next
step). The arithmetic is that of the plain numpy step, in the same order, so the numbers are
the same; only the ~25 array operations per step and their temporaries are gone.
"""

from __future__ import annotations

from typing import Any

from . import formulas as F
from ._numba import _unpack

__all__ = ["stage"]

_KERNEL: list[Any] = []
_BIG = 1.7976931348623157e308


def _make(stamp: str, mode: int) -> Any:
    """The stage loop of one mode; ``stamp`` (the digest of the formulas) keys the disk cache."""

    def _stage(k, q, dq, u, lim, c, wgt, q0, dq0, w0, s1, s2, s3, s4, s5, q_out, dq_out, w_out):
        """Stage of weight ``wgt`` at the state ``(q, dq)`` with commanded torque ``u`` (flat).

        ``s1 ... s5`` hold the RK4 sums of ``q̇1, q̇2, q̈1, q̈2, q̇ᵀτ`` (five arrays: LLVM
        vectorises stores to separate arrays, not to rows of one at unknown offsets). Mode 0
        (the first stage) starts them, mode 1 adds to them; both write ``(q0, dq0) + c (q̇, q̈)``,
        the next stage's state. Mode 2 (the last stage) writes the step's result
        ``(q0, dq0, w0) + c (sums + this stage)``. Returns 1 if anything is NaN or inf.
        """
        n = q.size // 2
        if stamp == "" or s1.size != n or s5.size != n:
            return 2
        K = _unpack(k)
        l1, l2 = lim[0], lim[1]
        bad = False
        for i in range(n):
            q1, q2, v1, v2 = q[2 * i], q[2 * i + 1], dq[2 * i], dq[2 * i + 1]
            u1, u2 = u[2 * i], u[2 * i + 1]
            t1 = -l1 if u1 < -l1 else (l1 if u1 > l1 else u1)  # clip to the effort limits
            t2 = -l2 if u2 < -l2 else (l2 if u2 > l2 else u2)
            a1, a2 = F.forward_dynamics(K, F.angles(q1, q2), (v1, v2), (t1, t2))
            p = v1 * t1 + v2 * t2
            if mode == 0:
                s1[i], s2[i], s3[i], s4[i], s5[i] = v1, v2, a1, a2, p
            elif mode == 1:
                s1[i] += wgt * v1
                s2[i] += wgt * v2
                s3[i] += wgt * a1
                s4[i] += wgt * a2
                s5[i] += wgt * p
            else:
                v1, v2 = s1[i] + wgt * v1, s2[i] + wgt * v2
                a1, a2, p = s3[i] + wgt * a1, s4[i] + wgt * a2, s5[i] + wgt * p
            n1, n2 = q0[2 * i] + c * v1, q0[2 * i + 1] + c * v2
            m1, m2 = dq0[2 * i] + c * a1, dq0[2 * i + 1] + c * a2
            q_out[2 * i], q_out[2 * i + 1], dq_out[2 * i], dq_out[2 * i + 1] = n1, n2, m1, m2
            if mode == 2:
                w_out[i] = w0[i] + c * p
            bad |= (not abs(n1) <= _BIG) | (not abs(n2) <= _BIG) | (not abs(u1) <= _BIG)
            bad |= (not abs(m1) <= _BIG) | (not abs(m2) <= _BIG) | (not abs(u2) <= _BIG)
        return 1 if bad else 0

    return _stage


def stage() -> tuple[Any, Any, Any]:
    """The compiled stage loops of modes 0, 1, 2 (compiled on first use, cached on disk)."""
    if not _KERNEL:
        from . import _numba

        _numba.require()
        _numba._register()
        nb = _numba.nb
        ro = nb.types.Array(nb.float64, 1, "C", readonly=True)
        rw = nb.types.Array(nb.float64, 1, "C")
        f64 = nb.float64
        sig = nb.int64(ro, ro, ro, ro, ro, f64, f64, ro, ro, ro, *(rw,) * 8)
        for mode in (0, 1, 2):
            loop = _make(_numba._stamp(), mode)
            loop.__qualname__ = loop.__name__ = f"stage{mode}"
            fn = nb.njit(sig, nogil=True, cache=True, error_model="numpy")(loop)
            _KERNEL.append(fn)
    return _KERNEL[0], _KERNEL[1], _KERNEL[2]
