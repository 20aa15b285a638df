"""RK4 steps whose stages are one compiled call each over the batch (:mod:`pelican_pin._rk4`).

Large runs on the analytic face (at least :data:`pelican_pin.sim.FUSE_AT` state-steps, a step
counting :data:`pelican_pin.sim.STEP_COST` states more) take this path. With a controller of
:mod:`pelican_pin.control` whose law is in :mod:`pelican_pin._laws` (and whose desired motion
is one state or one per run), the law runs inside the passes too; any other controller runs
in Python at each stage and the pass takes its torque. The arithmetic is that of the numpy
step of :mod:`pelican_pin.sim.integrators`, in the same order, so the numbers are the same.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..control import Controller
from ..face import Face
from .rhs import Held, NonFiniteError, RightHandSide, finite, torque_error

__all__ = ["CompiledLaw", "FusedRK4", "arm_vector", "compiled_law"]

#: ``(law of pelican_pin._laws, the controller's parameter vector, its 12 gains)``.
CompiledLaw = tuple[Callable[..., Any], np.ndarray, np.ndarray]


def compiled_law(ctrl: Controller, batch: tuple[int, ...]) -> CompiledLaw | None:
    """``(law, controller's parameter vector, gains)`` when ``ctrl`` can run inside the
    compiled RK4 passes: a controller of :mod:`pelican_pin.control` with a law of
    :mod:`pelican_pin._laws`, on the analytic face, whose desired motion is one state or one per
    run of the batch; else None (it then runs in Python at each stage)."""
    from .._engine import constants
    from ..analytic import AnalyticFace

    cls = type(ctrl)
    law = getattr(cls, "law", None)
    face = getattr(ctrl, "face", None)
    if law is None or not isinstance(face, AnalyticFace) or not _as_written(cls):
        return None
    ref = ctrl.desired(0.0)
    # one desired state for the batch, or one per run, the same for qd, q̇d and q̈d (the
    # passes read the three with one stride)
    if ref is None or len({np.shape(x) for x in ref}) != 1:
        return None
    if np.shape(ref[0]) not in ((2,), (*batch, 2)):
        return None
    gains = getattr(ctrl, "gains", None)  # the 12 gains its law reads, read-only
    if gains is None:
        return None
    return law, constants(face.params)[1], gains


#: What a controller of :mod:`pelican_pin.control` computes with, besides its ``law``: a
#: subclass that redefines one of them (an anti-windup ``state_derivative``, a torque added in
#: ``evaluate``) computes something the compiled law does not.
_METHODS = ("law", "evaluate", "state_derivative", "desired", "_model_terms", "initial_state")


def _as_written(cls: type) -> bool:
    """Whether ``cls`` computes what the package's controller it derives from does."""
    from ..control import controllers

    owner = next((c for c in cls.__mro__ if vars(controllers).get(c.__name__) is c), None)
    return owner is not None and all(
        getattr(cls, m, None) is getattr(owner, m, None) for m in _METHODS
    )


def arm_vector(face: Face) -> np.ndarray:
    """The parameter combinations of the arm of ``face`` that the compiled passes read."""
    from .._engine import constants

    return constants(face.params)[1]


class FusedRK4:
    """RK4 steps of the closed loop ``rhs``, each stage one compiled call.

    ``vec``: the arm's parameter combinations; ``effort``: the limits to clip to (inf: none);
    ``law``: from :func:`compiled_law`, or None to run the controller in Python.
    """

    def __init__(
        self,
        vec: np.ndarray,
        effort: np.ndarray,
        shape: tuple[int, ...],
        rhs: RightHandSide,
        law: CompiledLaw | None,
    ) -> None:
        from .. import _laws as laws
        from .._rk4 import stage

        self.vec, self.lim = vec, effort
        self.shape, self.sample, self.nz, self.ctrl = shape, rhs.sample, rhs.nz, rhs.controller
        self.law = law
        self.rs = 0
        if law:
            ref = self.ctrl.desired(0.0)
            self.rs = 0 if ref is None or np.size(ref[0]) == 2 else 2
        self.kernel = stage(law[0] if law else laws.given, self.rs)
        n = math.prod(shape)
        self.acc = [np.empty(n // 2) for _ in range(7)]  # the RK4 sums
        self.a = [np.empty(n) for _ in range(3)]  # stage states (two sets, alternating)
        self.b = [np.empty(n) for _ in range(3)]
        self.next = [np.empty(n), np.empty(n), np.empty(n // 2), np.empty(n)]  # the next step
        self.zero = np.zeros(n)
        self.nogains = np.zeros(12)
        self.u1 = np.empty(n)  # the torque commanded at the step's start (the first stage)
        self.u_later = np.empty(n)  # the later stages' torques (not kept)
        self.ddq, self.pw = np.empty(n), np.empty(n // 2)  # a stage's q̈ and power

    def _u(self, u: Any, t: float) -> np.ndarray:
        """The torque ``u`` given at ``t`` as a flat float64 array (NaN is the passes' to find:
        :meth:`_blame`)."""
        if type(u) is np.ndarray and u.shape == self.shape and u.dtype == np.float64:
            return u.reshape(-1)  # a view when contiguous (the usual controller output)
        try:
            return np.ascontiguousarray(np.broadcast_to(u, self.shape), dtype=float).reshape(-1)
        except (ValueError, TypeError):  # only now: no cost while all is well
            bad = torque_error(t, u, self.shape)
            if bad is None:
                raise
            raise bad from None

    def _blame(self, stages: tuple[tuple[float, np.ndarray, int], ...]) -> None:
        """After a pass found NaN or inf: the controller's error if a torque it gave is not
        finite while every earlier pass was (so its state was finite); else divergence."""
        for ts, u, bad in stages:
            if not np.isfinite(u).all():
                err = torque_error(ts, u.reshape(self.shape), self.shape)
                assert err is not None
                raise err
            if bad:
                break
        raise NonFiniteError

    def _ref(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        desired = self.ctrl.desired(t)
        assert desired is not None  # a compiled law has a desired motion (compiled_law)
        flat = [np.ascontiguousarray(x, dtype=float).reshape(-1) for x in desired]
        return flat[0], flat[1], flat[2]

    def step(
        self,
        t: float,
        h: float,
        q: np.ndarray,
        dq: np.ndarray,
        z: np.ndarray | None,
        w: np.ndarray,
        u1: np.ndarray | None = None,
        dz1: np.ndarray | None = None,
        held: Held | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
        """One step from ``(q, q̇, z, W)``; returns the next state and the torque commanded at
        ``t`` (from the law, or ``u1`` given)."""
        kern, lim, nz, shape = self.kernel, self.lim, self.nz, self.shape
        law, acc, sample = self.law, self.acc, self.sample
        kp = self.vec
        kc, gains = (law[1], law[2]) if law else (kp, self.nogains)
        (qa, dqa, za), (qb, dqb, zb) = self.a, self.b
        q0, dq0, w0 = q.reshape(-1), dq.reshape(-1), w.reshape(-1)
        # the passes integrate z only for a compiled law (PID's 2 a state); any other
        # controller's state, of any size, is integrated here, in Python
        z0 = z.reshape(-1) if law and nz and z is not None else self.zero
        qn, dqn, wn, zn = self.next
        hh, h6 = 0.5 * h, h / 6.0
        ref = self._ref(t) if law else (self.zero, self.zero, self.zero)
        mid = self._ref(t + hh) if law else ref
        end = self._ref(t + h) if law else ref

        def run(
            mode: int,
            qs: np.ndarray,
            dqs: np.ndarray,
            zs: np.ndarray,
            u: np.ndarray,
            r: tuple[np.ndarray, np.ndarray, np.ndarray],
            c: float,
            wgt: float,
            outs: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
        ) -> int:
            u_out = self.u1 if mode == 0 else self.u_later  # the commanded torque: the first's
            return kern(mode, kp, kc, gains, qs, dqs, zs, u, *r, lim, c, wgt, q0, dq0, w0, z0,
                        *acc, self.ddq, self.pw, *outs, u_out)  # fmt: skip

        def torque(
            ts: float,
            qs: np.ndarray,
            dqs: np.ndarray,
            zs: np.ndarray,
            dz_prev: np.ndarray | None,
            c: float,
        ) -> tuple[np.ndarray, np.ndarray | None]:
            if law:
                return self.zero, None
            if held is not None:
                return self._u(held[0], ts), held[1]
            zz = (z + c * dz_prev) if nz and z is not None and dz_prev is not None else None
            try:
                u, dz = sample(ts, qs.reshape(shape), dqs.reshape(shape), zz)
            except Exception:  # on a state that is not finite: divergence, as in rhs
                if finite(qs, dqs, zz):
                    raise
                raise NonFiniteError from None
            return self._u(u, ts), dz

        ua, dz = (self.zero, None) if law else (self._u(u1, t), dz1)
        b1 = run(0, q0, dq0, z0, ua, ref, hh, 1.0, (qa, dqa, wn, za))
        ub, dz2 = torque(t + hh, qa, dqa, za, dz, hh)
        b2 = run(1, qa, dqa, za, ub, mid, hh, 2.0, (qb, dqb, wn, zb))
        uc, dz3 = torque(t + hh, qb, dqb, zb, dz2, hh)
        b3 = run(1, qb, dqb, zb, uc, mid, h, 2.0, (qa, dqa, wn, za))
        ud, dz4 = torque(t + h, qa, dqa, za, dz3, h)
        b4 = run(2, qa, dqa, za, ud, end, h6, 1.0, (qn, dqn, wn, zn))
        if nz and not law and z is not None:
            assert dz1 is not None and dz2 is not None and dz3 is not None and dz4 is not None
            z = z + h6 * (dz1 + 2.0 * dz2 + 2.0 * dz3 + dz4)
        elif nz and z is not None:
            z = zn.reshape(z.shape).copy()
        if b1 | b2 | b3 | b4:
            if law:  # the package's laws: a NaN torque comes from a NaN state
                raise NonFiniteError
            self._blame(((t, ua, b1), (t + hh, ub, b2), (t + hh, uc, b3), (t + h, ud, b4)))
        self.next = [q0, dq0, w0, zn if z0 is self.zero else z0]
        u_cmd = self.u1.reshape(shape).copy() if law else u1
        assert u_cmd is not None
        return qn.reshape(shape), dqn.reshape(shape), z, wn.reshape(w.shape), u_cmd
