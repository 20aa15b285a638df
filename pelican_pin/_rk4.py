"""One RK4 stage of the analytic simulation, one compiled call over the batch.

Used by :func:`pelican_pin.sim.simulate` (the analytic face, ``method="rk4"``; the steps are
:class:`pelican_pin.sim.fused.FusedRK4`). A first pass over the batch computes the
controller's torque (its law of :mod:`pelican_pin._laws`, the model terms from
:mod:`pelican_pin.formulas` with the controller's parameters; or, for any other controller,
the torque it computed in Python, :func:`pelican_pin._laws.given`), clips it to the effort
limits, evaluates :func:`pelican_pin.formulas.forward_dynamics` and the power ``q̇ᵀτ``; a
second adds the stage and ``ż = qd - q`` (PID's integral) to the RK4 sums and writes the state
of the next stage, or at the last stage that of the next step. The stage (first, middle, last)
is an argument read by the second pass only, so a law is compiled once for all three (its
heavy first pass typed once: less than half the compile time of one loop per stage). The
arithmetic is that of the numpy step of :mod:`pelican_pin.sim.integrators`, in the same order,
so the numbers are the same.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import _laws as L
from . import formulas as F
from ._numba import _unpack

if TYPE_CHECKING:
    from numpy import ndarray as A  # the flat float64 arrays a stage reads and writes

__all__ = ["MAX_SPEED", "stage"]

_KERNELS: dict[tuple[str, int], Any] = {}
_BIG = 1.7976931348623157e308
#: A joint speed (rad/s) beyond any motion of the arm: 1e6 rad/s is 160,000 turns a second,
#: where an RK4 step of 1 ms turns a joint 1,000 rad. A state past it has blown up (a step far
#: too large for the controller) as surely as a NaN or inf, which it often reaches only much
#: later or never (the magnitudes then grow as a power of themselves each step).
MAX_SPEED = 1.0e6


def _make(stamp: str, law: Callable[..., Any], rs: int) -> Any:
    """The stage loop of one law and reference stride ``rs``, for every mode. ``rs`` is 0 (one
    desired state for the batch) or 2 (one per state), a constant of the loop (read from an
    argument, its strided loads stop LLVM from vectorising: 1.6x slower); ``stamp`` (the
    formulas' digest) keys the disk cache."""

    def _stage(mode: int, kp: A, kc: A, gains: A, q: A, dq: A, z: A, u: A, qd: A,
               dqd: A, ddqd: A, lim: A, c: float, wgt: float, q0: A, dq0: A, w0: A, z0: A,
               s1: A, s2: A, s3: A, s4: A, s5: A, s6: A, s7: A, ddq: A, pw: A, q_out: A,
               dq_out: A, w_out: A, z_out: A, u_out: A) -> int:  # fmt: skip
        """A stage of weight ``wgt`` at the state ``(q, q̇, z)`` (flat arrays).

        ``u``: the torque computed in Python (law ``given``); ``qd, q̇d, q̈d``: the desired
        motion at the stage's time (one state, or one per state).
        A first pass computes, for each state, the torque (to ``u_out``), ``q̈`` (to ``ddq``)
        and the power ``q̇ᵀτ`` (to ``pw``); it is the same for every mode, so a law is typed
        and compiled once. The second pass adds the stage to the RK4 sums ``s1 ... s7`` (of
        ``q̇, q̈, q̇ᵀτ, ż``; separate arrays: LLVM vectorises stores to separate arrays):
        mode 0 (the first stage) starts them, mode 1 adds to them, and both write ``(q0, q̇0,
        z0) + c (q̇, q̈, ż)``, the next stage's state; mode 2 (the last stage) writes the
        step's result ``(q0, q̇0, W0, z0) + c (sums + this stage)``. Returns 1 if anything is
        NaN or inf, 2 if the arrays' sizes or ``mode`` are not the caller's.
        """
        n = q.size // 2
        sizes = s1.size == s7.size == pw.size == n and z.size == ddq.size == 2 * n
        if stamp == "" or not sizes or qd.size < rs * n or not 0 <= mode <= 2:
            return 2
        Kp, Kc = _unpack(kp), _unpack(kc)
        l1, l2 = lim[0], lim[1]
        bad = False
        for i in range(n):
            q1, q2, v1, v2 = q[2 * i], q[2 * i + 1], dq[2 * i], dq[2 * i + 1]
            r = rs * i
            e = (qd[r] - q1, qd[r + 1] - q2)
            de = (dqd[r] - v1, dqd[r + 1] - v2)
            t = F.angles(q1, q2)
            C11, C12, C21, C22 = F.coriolis(Kc, t, (v1, v2))
            m = L.Terms(
                F.inertia(Kc, t),
                F.nonlinear_effects(Kc, t, (v1, v2)),  # C(q, q̇) again: the compiler may share it
                (C11 * dqd[r] + C12 * dqd[r + 1], C21 * dqd[r] + C22 * dqd[r + 1]),
                F.gravity(Kc, t),
                F.gravity(Kc, F.angles(qd[r], qd[r + 1])),
            )
            u1, u2 = law(gains, e, de, (ddqd[r], ddqd[r + 1]), (z[2 * i], z[2 * i + 1]), m,
                         (u[2 * i], u[2 * i + 1]))  # fmt: skip
            t1 = -l1 if u1 < -l1 else (l1 if u1 > l1 else u1)  # clip to the effort limits
            t2 = -l2 if u2 < -l2 else (l2 if u2 > l2 else u2)
            ddq[2 * i], ddq[2 * i + 1] = F.forward_dynamics(Kp, t, (v1, v2), (t1, t2))
            pw[i] = v1 * t1 + v2 * t2
            u_out[2 * i], u_out[2 * i + 1] = u1, u2
            bad |= (not abs(u1) <= _BIG) | (not abs(u2) <= _BIG)
        for i in range(n):
            v1, v2, a1, a2, p = dq[2 * i], dq[2 * i + 1], ddq[2 * i], ddq[2 * i + 1], pw[i]
            r = rs * i
            y1, y2 = qd[r] - q[2 * i], qd[r + 1] - q[2 * i + 1]  # ż = e, as in the first pass
            if mode == 0:
                s1[i], s2[i], s3[i], s4[i], s5[i], s6[i], s7[i] = v1, v2, a1, a2, p, y1, y2
            elif mode == 1:
                s1[i] += wgt * v1
                s2[i] += wgt * v2
                s3[i] += wgt * a1
                s4[i] += wgt * a2
                s5[i] += wgt * p
                s6[i] += wgt * y1
                s7[i] += wgt * y2
            else:
                v1, v2 = s1[i] + wgt * v1, s2[i] + wgt * v2
                a1, a2, p = s3[i] + wgt * a1, s4[i] + wgt * a2, s5[i] + wgt * p
                y1, y2 = s6[i] + wgt * y1, s7[i] + wgt * y2
            n1, n2 = q0[2 * i] + c * v1, q0[2 * i + 1] + c * v2
            m1, m2 = dq0[2 * i] + c * a1, dq0[2 * i + 1] + c * a2
            q_out[2 * i], q_out[2 * i + 1], dq_out[2 * i], dq_out[2 * i + 1] = n1, n2, m1, m2
            z_out[2 * i], z_out[2 * i + 1] = z0[2 * i] + c * y1, z0[2 * i + 1] + c * y2
            if mode == 2:
                w_out[i] = w0[i] + c * p
            bad |= (not abs(n1) <= _BIG) | (not abs(n2) <= _BIG)
            bad |= (not abs(m1) <= MAX_SPEED) | (not abs(m2) <= MAX_SPEED)
        return 1 if bad else 0

    return _stage


def stage(law: Callable[..., Any] = L.given, rs: int = 0) -> Any:
    """The compiled stage loop of ``law`` and reference stride ``rs`` (compiled on first use,
    cached on disk): ``loop(mode, ...)``, one loop for the three modes, so it compiles once."""
    from . import _numba

    found = _KERNELS.get((law.__name__, rs))
    if found is None:
        _numba.require()
        _numba._register()
        nb = _numba.nb
        if not _KERNELS:
            for fn in (*(getattr(L, name) for name in L.__all__ if name != "Terms"), L._k):
                nb.extending.register_jitable(inline="always")(fn)
        laws = hashlib.sha256(Path(L.__file__).read_bytes()).hexdigest()[:16]
        ro = nb.types.Array(nb.float64, 1, "C", readonly=True)
        rw = nb.types.Array(nb.float64, 1, "C")
        f64, i64 = nb.float64, nb.int64
        sig = i64(i64, *(ro,) * 11, f64, f64, *(ro,) * 4, *(rw,) * 14)
        loop = _make(_numba._stamp() + laws, law, rs)
        loop.__qualname__ = loop.__name__ = f"stage_{law.__name__}_{rs}"
        found = _KERNELS[law.__name__, rs] = _numba.njit(loop, sig)
    return found
