"""The closed-form model (5.1)-(5.4) as block kernels: numpy on blocks, and plain scalar bodies.

Each quantity has two implementations of the *same* sequence of floating-point operations:

- ``<name>_np(K, ins, out, ws)``: one block of states. ``ins`` are ``(n, size)`` views of the
  inputs (any strides), ``out`` is the C-contiguous ``(n, ncomp)`` block of the result, ``ws`` a
  :class:`Workspace` of scratch rows reused from block to block. Every operation is a numpy ufunc
  writing into preallocated memory, so a block needs no allocation and stays in cache.
- ``<name>_body(K, T, *ins)``: one state, plain float arithmetic (each input a pair or a
  4-tuple, the result a tuple in row-major order). The scalar path of the analytic face runs it
  in Python; the optional numba backend compiles it into a fused loop.

``T = (s1, c1, s2, c2, s12, c12)`` are the sines and cosines of ``q1``, ``q2`` and ``q1 + q2``
(each quantity computes only the angles it reads: :attr:`Op.trig`). On the numpy path they
come from one half-angle tangent per angle, ``t = tan(q/2)``, ``sin q = 2t/(1 + t²)``,
``cos q = (1 - t²)/(1 + t²)``: numpy's SIMD ``tan`` costs about 1.5 ns per value where its
``sin`` and ``cos`` cost about 11 ns each (x86-64 with AVX-512), and the formulas are accurate
to a few ulps at any angle. When both joint angles are needed, ``q1 + q2`` comes from the
addition formulas (three products cost less than a third ``tan``). The scalar path computes
``t`` with the same ``numpy.tan`` and the same operations, so a single state gives
bit-for-bit the numbers of a batch.

``K`` holds the combinations of Table 5.1 that the formulas use: with ``h = b sin q2``,
``M11 = a + 2b cos q2``, ``M12 = d + b cos q2``, ``M22 = d``, ``g1 = k1 sin q1 + k2 sin(q1+q2)``,
``g2 = k2 sin(q1+q2)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from .params import PelicanParams

__all__ = [
    "ALL",
    "OPS",
    "PAIR",
    "Q2",
    "Bound",
    "Consts",
    "Op",
    "Workspace",
    "bound",
    "consts",
    "scalar_trig",
]

# Ufuncs with the output passed positionally, constants as 0-d arrays: both skip per-call
# argument conversions that would cost more than the arithmetic on a small block.
_mul, _add, _sub, _div = np.multiply, np.add, np.subtract, np.divide
_HALF, _ONE = np.array(0.5), np.array(1.0)


class Consts(NamedTuple):
    """Parameter combinations used by the kernels (see the module docstring)."""

    l1: float
    l2: float
    nl1: float  # -l1
    nl2: float  # -l2
    l1l2: float  # l1 l2, det J = l1 l2 sin q2
    a: float  # m1 lc1² + m2 (l1² + lc2²) + I1 + I2
    b: float  # m2 l1 lc2
    nb: float  # -b
    b2: float  # 2b
    d: float  # m2 lc2² + I2
    amd: float  # a - d
    hamd: float  # (a - d) / 2
    hd: float  # d / 2
    det0: float  # d (a - d): det M = det0 - (b cos q2)²
    k1: float  # (m1 lc1 + m2 l1) g
    k2: float  # m2 lc2 g
    nk1: float  # -k1
    nk2: float  # -k2


class Bound(NamedTuple):
    """The constants of one parameter set in the three forms the kernels take."""

    floats: Consts  # plain floats: the scalar bodies
    arrays: Consts  # 0-d float64 arrays: the numpy blocks
    vector: np.ndarray  # one float64 array: the compiled loops (cheapest to pass)


@lru_cache(maxsize=64)
def bound(p: PelicanParams) -> Bound:
    """:class:`Bound` constants of ``p`` (cached: parameter sets are frozen)."""
    k = consts(p)
    return Bound(k, Consts(*(np.array(v) for v in k)), np.array(k))


def consts(p: PelicanParams) -> Consts:
    """The :class:`Consts` of one parameter set."""
    a = p.m1 * p.lc1**2 + p.m2 * (p.l1**2 + p.lc2**2) + p.I1 + p.I2
    b = p.m2 * p.l1 * p.lc2
    d = p.m2 * p.lc2**2 + p.I2
    k1 = (p.m1 * p.lc1 + p.m2 * p.l1) * p.g
    k2 = p.m2 * p.lc2 * p.g
    return Consts(
        l1=p.l1,
        l2=p.l2,
        nl1=-p.l1,
        nl2=-p.l2,
        l1l2=p.l1 * p.l2,
        a=a,
        b=b,
        nb=-b,
        b2=2.0 * b,
        d=d,
        amd=a - d,
        hamd=0.5 * (a - d),
        hd=0.5 * d,
        det0=d * (a - d),
        k1=k1,
        k2=k2,
        nk1=-k1,
        nk2=-k2,
    )


class Workspace:
    """Scratch space for blocks of up to ``size`` states, allocated once and reused.

    Set :attr:`n` to the length of the current block; every view handed out is C-contiguous
    (numpy's SIMD loops are fastest on contiguous rows, and small blocks pay most for strides).
    """

    def __init__(self, size: int) -> None:
        self.size = size
        self._n = size
        self._bufs: dict[tuple, np.ndarray] = {}
        self._views: dict[tuple, np.ndarray] = {}

    @property
    def n(self) -> int:
        return self._n

    @n.setter
    def n(self, n: int) -> None:
        if n != self._n:
            self._n = n
            self._views.clear()

    def _view(self, key: tuple, per_state: int, shape: tuple[int, ...], dtype=np.float64):
        view = self._views.get(key)
        if view is None:
            buf = self._bufs.get(key)
            if buf is None:
                buf = self._bufs[key] = np.empty(self.size * per_state, dtype)
            view = self._views[key] = buf[: self._n * per_state].reshape(shape)
        return view

    def row(self, name: str) -> np.ndarray:
        """A scratch vector of the current block length."""
        return self._view((name, 0), 1, (self._n,))

    def rows(self, name: str, m: int) -> np.ndarray:
        """``m`` scratch rows ``(m, n)``."""
        return self._view((name, m), m, (m, self._n))

    def mask(self, cols: int) -> np.ndarray:
        """A boolean ``(n, cols)`` block (for the finiteness check)."""
        return self._view(("mask", cols), cols, (self._n, cols), bool)

    def block(self, name: str, cols: int) -> np.ndarray:
        """A ``(n, cols)`` staging block."""
        return self._view(("block", name, cols), cols, (self._n, cols))


# --- sines and cosines ---------------------------------------------------------------------------

# Angle rows: 0 -> q1, 1 -> q2, 2 -> q1 + q2.


# The angles a quantity reads, and the rows of the arrays _trig_np returns for them.
Q2 = "q2"  # [q2]
PAIR = "q1, q1 + q2"  # [q1, q1 + q2]
ALL = "q1, q2, q1 + q2"  # [q1, q2, q1 + q2]


def _trig_np(
    q: np.ndarray, which: str, ws: Workspace, sin: bool = True, cos: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Sines and cosines ``(m, n)`` of the angles ``which`` of a block ``q`` (n, 2).

    ``which`` is :data:`Q2`, :data:`PAIR` or :data:`ALL`. An angle computed directly costs one
    ``tan`` of its half, then ``sin = 2t/(1 + t²)``, ``cos = (1 - t²)/(1 + t²)``; for
    :data:`ALL` the sum comes from the addition formulas instead (``sin q12 = s1 c2 + c1 s2``,
    ``cos q12 = c1 c2 - s1 s2``: three products cost less than a third ``tan``, and the sum is
    then that of the exact angles). ``sin=False`` / ``cos=False`` skip what is not needed
    (those rows hold garbage); for :data:`ALL` they concern the sum only (the addition
    formulas need both functions of ``q1`` and ``q2``).
    """
    both = which == ALL
    m = 1 if which == Q2 else 2  # the angles computed directly
    t = ws.rows("t", m + both)
    c = ws.rows("c", m + both)
    tt = ws.rows("tt", m)
    tm, cm = t[:m], c[:m]
    if m == 1:
        _mul(q[:, 1], _HALF, t[0])
    else:
        _mul(q[:, :2].T, _HALF, tm)
        if not both:  # q1 and q1 + q2: (q1 + q2)/2 = q1/2 + q2/2 exactly
            _add(t[0], t[1], t[1])
    np.tan(tm, tm)
    _mul(tm, tm, tt)
    if cos or both:
        _sub(_ONE, tt, cm)
    _add(tt, _ONE, tt)
    if cos or both:
        _div(cm, tt, cm)
    if sin or both:
        _add(tm, tm, tm)
        _div(tm, tt, tm)
    if both:
        u = ws.row("tu")
        if sin:
            _mul(t[0], c[1], t[2])
            _mul(c[0], t[1], u)
            _add(t[2], u, t[2])
        if cos:
            _mul(c[0], c[1], c[2])
            _mul(t[0], t[1], u)
            _sub(c[2], u, c[2])
    return t, c


def _scalar_sc(h: float) -> tuple[float, float]:
    t = float(np.tan(h))
    tt = t * t
    den = tt + 1.0
    return (t + t) / den, (1.0 - tt) / den


def scalar_trig(
    q1: float, q2: float, which: str
) -> tuple[float, float, float, float, float, float]:
    """``T`` for one state, with the same operations as the numpy blocks (bit-for-bit).

    ``which`` as in :func:`_trig_np`; the entries of angles not asked for are 0.
    """
    if which == Q2:
        s2, c2 = _scalar_sc(q2 * 0.5)
        return 0.0, 0.0, s2, c2, 0.0, 0.0
    h1 = q1 * 0.5
    s1, c1 = _scalar_sc(h1)
    if which == PAIR:
        s12, c12 = _scalar_sc(h1 + q2 * 0.5)
        return s1, c1, 0.0, 0.0, s12, c12
    s2, c2 = _scalar_sc(q2 * 0.5)
    return s1, c1, s2, c2, s1 * c2 + c1 * s2, c1 * c2 - s1 * s2


# --- kinematics (5.1) ----------------------------------------------------------------------------


def fk_np(K, ins, out, ws):
    s, c = _trig_np(ins[0], PAIR, ws)
    u, v = ws.row("u"), ws.row("v")
    _mul(s[0], K.l1, u)
    _mul(s[1], K.l2, v)
    _add(u, v, out[:, 0])
    _mul(c[0], K.nl1, u)
    _mul(c[1], K.nl2, v)
    _add(u, v, out[:, 1])


def fk_body(K, T, q):
    s1, c1, _, _, s12, c12 = T
    return (s1 * K.l1 + s12 * K.l2, c1 * K.nl1 + c12 * K.nl2)


def jacobian_np(K, ins, out, ws):
    s, c = _trig_np(ins[0], PAIR, ws)
    u = ws.row("u")
    _mul(c[1], K.l2, out[:, 1])
    _mul(c[0], K.l1, u)
    _add(u, out[:, 1], out[:, 0])
    _mul(s[1], K.l2, out[:, 3])
    _mul(s[0], K.l1, u)
    _add(u, out[:, 3], out[:, 2])


def jacobian_body(K, T, q):
    s1, c1, _, _, s12, c12 = T
    j12 = c12 * K.l2
    j22 = s12 * K.l2
    return (c1 * K.l1 + j12, j12, s1 * K.l1 + j22, j22)


def jacobian_dot_np(K, ins, out, ws):
    s, c = _trig_np(ins[0], PAIR, ws)
    w1, w2 = ins[1][:, 0], ins[1][:, 1]
    w12, u = ws.row("w12"), ws.row("u")
    _add(w1, w2, w12)
    _mul(s[1], K.nl2, u)
    _mul(u, w12, out[:, 1])
    _mul(s[0], K.nl1, u)
    _mul(u, w1, u)
    _add(u, out[:, 1], out[:, 0])
    _mul(c[1], K.l2, u)
    _mul(u, w12, out[:, 3])
    _mul(c[0], K.l1, u)
    _mul(u, w1, u)
    _add(u, out[:, 3], out[:, 2])


def jacobian_dot_body(K, T, q, dq):
    s1, c1, _, _, s12, c12 = T
    w1, w2 = dq[0], dq[1]
    w12 = w1 + w2
    j12 = (s12 * K.nl2) * w12
    j22 = (c12 * K.l2) * w12
    return ((s1 * K.nl1) * w1 + j12, j12, (c1 * K.l1) * w1 + j22, j22)


def det_jacobian_np(K, ins, out, ws):
    s, _ = _trig_np(ins[0], Q2, ws, cos=False)
    _mul(s[0], K.l1l2, out[:, 0])


def det_jacobian_body(K, T, q):
    return (T[2] * K.l1l2,)


# --- dynamics (5.3), (5.4), compact form ---------------------------------------------------------


def inertia_np(K, ins, out, ws):
    _, c = _trig_np(ins[0], Q2, ws, sin=False)
    u = ws.row("u")
    _mul(c[0], K.b2, u)
    _add(u, K.a, out[:, 0])
    _mul(c[0], K.b, u)
    _add(u, K.d, out[:, 1])
    out[:, 2] = out[:, 1]
    out[:, 3] = K.d


def inertia_body(K, T, q):
    c2 = T[3]
    m12 = c2 * K.b + K.d
    return (c2 * K.b2 + K.a, m12, m12, K.d)


def inertia_dot_np(K, ins, out, ws):
    s, _ = _trig_np(ins[0], Q2, ws, cos=False)
    _mul(s[0], K.nb, out[:, 1])
    _mul(out[:, 1], ins[1][:, 1], out[:, 1])  # -h q̇2
    out[:, 2] = out[:, 1]
    _add(out[:, 1], out[:, 1], out[:, 0])
    out[:, 3] = 0.0


def inertia_dot_body(K, T, q, dq):
    e = (T[2] * K.nb) * dq[1]
    return (e + e, e, e, 0.0)


def coriolis_np(K, ins, out, ws):
    s, _ = _trig_np(ins[0], Q2, ws, cos=False)
    w1, w2 = ins[1][:, 0], ins[1][:, 1]
    hn, u = ws.row("hn"), ws.row("u")
    _mul(s[0], K.nb, hn)  # -h
    _mul(hn, w2, out[:, 0])
    _add(w1, w2, u)
    _mul(hn, u, out[:, 1])
    _mul(s[0], K.b, u)  # h
    _mul(u, w1, out[:, 2])
    out[:, 3] = 0.0


def coriolis_body(K, T, q, dq):
    s2 = T[2]
    w1, w2 = dq[0], dq[1]
    hn = s2 * K.nb
    return (hn * w2, hn * (w1 + w2), (s2 * K.b) * w1, 0.0)


def coriolis_exercise_np(K, ins, out, ws):
    s, _ = _trig_np(ins[0], Q2, ws, cos=False)
    u = ws.row("u")
    _mul(s[0], K.nb, u)
    _mul(u, ins[1][:, 1], out[:, 1])  # -h q̇2
    _add(out[:, 1], out[:, 1], out[:, 0])
    _mul(s[0], K.b, u)
    _mul(u, ins[1][:, 0], out[:, 2])
    out[:, 3] = 0.0


def coriolis_exercise_body(K, T, q, dq):
    s2 = T[2]
    e = (s2 * K.nb) * dq[1]
    return (e + e, e, (s2 * K.b) * dq[0], 0.0)


def gravity_np(K, ins, out, ws):
    s, _ = _trig_np(ins[0], PAIR, ws, cos=False)
    u = ws.row("u")
    _mul(s[1], K.k2, out[:, 1])
    _mul(s[0], K.k1, u)
    _add(u, out[:, 1], out[:, 0])


def gravity_body(K, T, q):
    g2 = T[4] * K.k2
    return (T[0] * K.k1 + g2, g2)


def _nle_np(K, s, w1, w2, n1, n2, ws):
    """``C q̇ + g`` into ``n1``, ``n2`` from the sines ``s`` of :data:`ALL`."""
    hs, u, v = ws.row("hs"), ws.row("u"), ws.row("v")
    _mul(s[1], K.b, hs)  # h
    _mul(w1, w1, u)
    _mul(hs, u, u)
    _mul(s[2], K.k2, v)  # g2
    _add(u, v, n2)  # h q̇1² + g2
    _mul(s[0], K.k1, u)
    _add(u, v, v)  # g1
    _add(w1, w2, u)
    _add(w1, u, u)  # 2 q̇1 + q̇2
    _mul(u, w2, u)
    _mul(hs, u, u)
    _sub(v, u, n1)  # g1 - h q̇2 (2 q̇1 + q̇2)


def _nle_body(K, T, w1, w2):
    s1, _, s2, _, s12, _ = T
    hs = s2 * K.b
    g2 = s12 * K.k2
    n2 = hs * (w1 * w1) + g2
    g1 = s1 * K.k1 + g2
    n1 = g1 - hs * ((w1 + (w1 + w2)) * w2)
    return n1, n2


def nonlinear_effects_np(K, ins, out, ws):
    s, _ = _trig_np(ins[0], ALL, ws, cos=False)
    _nle_np(K, s, ins[1][:, 0], ins[1][:, 1], out[:, 0], out[:, 1], ws)


def nonlinear_effects_body(K, T, q, dq):
    return _nle_body(K, T, dq[0], dq[1])


def torque_np(K, ins, out, ws):
    s, c = _trig_np(ins[0], ALL, ws, cos=False)
    w1, w2 = ins[1][:, 0], ins[1][:, 1]
    a1, a2 = ins[2][:, 0], ins[2][:, 1]
    sa, sw, bc, bs, t2, u = (ws.row(k) for k in ("sa", "sw", "bc", "bs", "t2", "u"))
    _add(a1, a2, sa)
    _add(w1, w2, sw)
    _mul(c[1], K.b, bc)
    _mul(s[1], K.b, bs)
    # τ2 = M12 q̈1 + M22 q̈2 + h q̇1² + g2 = d (q̈1 + q̈2) + b c2 q̈1 + h q̇1² + g2
    _mul(sa, K.d, t2)
    _mul(bc, a1, u)
    _add(t2, u, t2)
    _mul(w1, w1, u)
    _mul(bs, u, u)
    _add(t2, u, t2)
    _mul(s[2], K.k2, u)
    _add(t2, u, t2)
    # τ1 = τ2 + (a - d) q̈1 + b c2 (q̈1 + q̈2) - h (q̇1 + q̇2)² + k1 s1
    _mul(a1, K.amd, u)
    _add(t2, u, u)
    _mul(bc, sa, sa)
    _add(u, sa, u)
    _mul(sw, sw, sw)
    _mul(bs, sw, sw)
    _sub(u, sw, u)
    _mul(s[0], K.k1, sw)
    _add(u, sw, out[:, 0])
    out[:, 1] = t2


def torque_body(K, T, q, dq, ddq):
    s1, _, s2, c2, s12, _ = T
    w1, w2 = dq[0], dq[1]
    a1, a2 = ddq[0], ddq[1]
    sa = a1 + a2
    sw = w1 + w2
    bc = c2 * K.b
    bs = s2 * K.b
    t2 = ((sa * K.d + bc * a1) + bs * (w1 * w1)) + s12 * K.k2
    t1 = (((t2 + a1 * K.amd) + bc * sa) - bs * (sw * sw)) + s1 * K.k1
    return (t1, t2)


def _fd_np(K, q, w1, w2, tau, o1, o2, ws):
    """``q̈ = M⁻¹ (τ - C q̇ - g)`` into ``o1``, ``o2`` (closed-form 2×2 inverse)."""
    s, c = _trig_np(q, ALL, ws, cos=False)
    r1, r2, bc, m11, det, u = (ws.row(k) for k in ("r1", "r2", "bc", "m11", "det", "u"))
    _nle_np(K, s, w1, w2, r1, r2, ws)
    _sub(tau[:, 0], r1, r1)
    _sub(tau[:, 1], r2, r2)
    _mul(c[1], K.b, bc)
    _add(bc, bc, m11)
    _add(m11, K.a, m11)  # M11
    _mul(bc, bc, det)
    _sub(K.det0, det, det)  # det M = d (a - d) - (b c2)²
    _add(bc, K.d, bc)  # M12
    _mul(r1, K.d, u)
    _mul(bc, r2, o1)
    _sub(u, o1, o1)
    _mul(m11, r2, u)
    _mul(bc, r1, o2)
    _sub(u, o2, o2)
    _div(o1, det, o1)
    _div(o2, det, o2)


def _fd_body(K, T, w1, w2, tau1, tau2):
    n1, n2 = _nle_body(K, T, w1, w2)
    r1 = tau1 - n1
    r2 = tau2 - n2
    bc = T[3] * K.b
    m11 = (bc + bc) + K.a
    det = K.det0 - bc * bc
    m12 = bc + K.d
    return ((r1 * K.d - m12 * r2) / det, (m11 * r2 - m12 * r1) / det)


def forward_dynamics_np(K, ins, out, ws):
    _fd_np(K, ins[0], ins[1][:, 0], ins[1][:, 1], ins[2], out[:, 0], out[:, 1], ws)


def forward_dynamics_body(K, T, q, dq, tau):
    return _fd_body(K, T, dq[0], dq[1], tau[0], tau[1])


def state_derivative_np(K, ins, out, ws):
    x = ins[0]
    out[:, 0:2] = x[:, 2:4]
    _fd_np(K, x, x[:, 2], x[:, 3], ins[1], out[:, 2], out[:, 3], ws)


def state_derivative_body(K, T, x, tau):
    dd1, dd2 = _fd_body(K, T, x[2], x[3], tau[0], tau[1])
    return (x[2], x[3], dd1, dd2)


# --- energies (Sect. 5.3) ------------------------------------------------------------------------


def _kinetic_np(K, c2, w1, w2, out, ws):
    """``K = ½ (a - d) q̇1² + ½ d (q̇1 + q̇2)² + b c2 q̇1 (q̇1 + q̇2)`` = ``½ q̇ᵀ M q̇``."""
    sw, u = ws.row("sw"), ws.row("u")
    _add(w1, w2, sw)
    _mul(w1, w1, u)
    _mul(u, K.hamd, out)
    _mul(sw, sw, u)
    _mul(u, K.hd, u)
    _add(out, u, out)
    _mul(c2, K.b, u)
    _mul(w1, sw, sw)
    _mul(u, sw, u)
    _add(out, u, out)


def _kinetic_body(K, c2, w1, w2):
    sw = w1 + w2
    return ((w1 * w1) * K.hamd + (sw * sw) * K.hd) + (c2 * K.b) * (w1 * sw)


def _potential_np(K, c1, c12, out, ws):
    u = ws.row("pu")
    _mul(c1, K.nk1, out)
    _mul(c12, K.nk2, u)
    _add(out, u, out)


def _potential_body(K, c1, c12):
    return c1 * K.nk1 + c12 * K.nk2


def kinetic_energy_np(K, ins, out, ws):
    _, c = _trig_np(ins[0], Q2, ws, sin=False)
    _kinetic_np(K, c[0], ins[1][:, 0], ins[1][:, 1], out[:, 0], ws)


def kinetic_energy_body(K, T, q, dq):
    return (_kinetic_body(K, T[3], dq[0], dq[1]),)


def potential_energy_np(K, ins, out, ws):
    _, c = _trig_np(ins[0], PAIR, ws, sin=False)
    _potential_np(K, c[0], c[1], out[:, 0], ws)


def potential_energy_body(K, T, q):
    return (_potential_body(K, T[1], T[5]),)


def _energy_np(K, ins, out, ws, combine):
    _, c = _trig_np(ins[0], ALL, ws, sin=False)
    k, u = ws.row("ek"), ws.row("eu")
    _kinetic_np(K, c[1], ins[1][:, 0], ins[1][:, 1], k, ws)
    _potential_np(K, c[0], c[2], u, ws)
    combine(k, u, out[:, 0])


def total_energy_np(K, ins, out, ws):
    _energy_np(K, ins, out, ws, _add)


def total_energy_body(K, T, q, dq):
    return (_kinetic_body(K, T[3], dq[0], dq[1]) + _potential_body(K, T[1], T[5]),)


def lagrangian_np(K, ins, out, ws):
    _energy_np(K, ins, out, ws, _sub)


def lagrangian_body(K, T, q, dq):
    return (_kinetic_body(K, T[3], dq[0], dq[1]) - _potential_body(K, T[1], T[5]),)


# --- the table ----------------------------------------------------------------------------------


class Op(NamedTuple):
    """One quantity: argument names and sizes, the result's trailing shape and size, kernels."""

    name: str
    args: tuple[tuple[str, int], ...]
    tail: tuple[int, ...]
    ncomp: int
    trig: str  # the angles it reads: Q2, PAIR or ALL (see _trig_np)
    reads_all: bool  # the result depends on every input entry (not so when trig is Q2)
    numpy: Callable
    body: Callable


_ARGS = {
    "q": (("q", 2),),
    "q,dq": (("q", 2), ("dq", 2)),
    "q,dq,ddq": (("q", 2), ("dq", 2), ("ddq", 2)),
    "q,dq,tau": (("q", 2), ("dq", 2), ("tau", 2)),
    "x,tau": (("x", 4), ("tau", 2)),
}
_TABLE = {
    "fk": ("q", (2,), PAIR),
    "jacobian": ("q", (2, 2), PAIR),
    "jacobian_dot": ("q,dq", (2, 2), PAIR),
    "det_jacobian": ("q", (), Q2),
    "inertia": ("q", (2, 2), Q2),
    "inertia_dot": ("q,dq", (2, 2), Q2),
    "coriolis": ("q,dq", (2, 2), Q2),
    "coriolis_exercise": ("q,dq", (2, 2), Q2),
    "gravity": ("q", (2,), PAIR),
    "nonlinear_effects": ("q,dq", (2,), ALL),
    "torque": ("q,dq,ddq", (2,), ALL),
    "forward_dynamics": ("q,dq,tau", (2,), ALL),
    "state_derivative": ("x,tau", (4,), ALL),
    "kinetic_energy": ("q,dq", (), Q2),
    "potential_energy": ("q", (), PAIR),
    "total_energy": ("q,dq", (), ALL),
    "lagrangian": ("q,dq", (), ALL),
}
OPS: dict[str, Op] = {
    name: Op(
        name,
        _ARGS[args],
        tail,
        math.prod(tail),
        trig,
        trig != Q2,
        globals()[f"{name}_np"],
        globals()[f"{name}_body"],
    )
    for name, (args, tail, trig) in _TABLE.items()
}
