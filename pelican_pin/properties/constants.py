"""Table 5.2: the book's bound constants, the tight ones, and a numerical search for them.

* :func:`bounds`: the constants of the book's Table 4.1 formulas, for any parameters;
* :func:`tight_bounds`: the smallest constants that satisfy the same inequalities, closed form;
* :func:`attaining_pairs`: arguments where each tight constant is reached (it cannot be lowered);
* :func:`search_bounds`: the tight constants found numerically on any face (scipy).

The inequalities they bound are listed in :mod:`pelican_pin.properties`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields
from typing import NamedTuple, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from .._numbers import finite_float
from .._validate import count, params_or_book, positive
from ..errors import PelicanError
from ..face import Array, Face, FaceName, as_face
from ..params import PelicanParams

__all__ = [
    "BOOK_TABLE_5_2",
    "MAX_GRID",
    "MAX_JOINTS",
    "NAMES",
    "Bounds",
    "Printed",
    "TightBounds",
    "attaining_pairs",
    "bounds",
    "search_bounds",
    "tight_bounds",
]


class Printed(NamedTuple):
    """One constant of Table 5.2 as the book prints it."""

    value: float
    unit: str
    decimals: int  # number of printed decimals


#: Table 5.2 exactly as the book prints it.
BOOK_TABLE_5_2: dict[str, Printed] = {
    "lambda_max": Printed(0.7193, "kg m²", 4),
    "kM": Printed(0.0974, "kg m²", 4),
    "kC1": Printed(0.0487, "kg m²", 4),
    "kC2": Printed(0.0974, "kg m²", 4),
    "kg": Printed(23.94, "kg m²/s²", 2),
}


def _check_constants(k: Bounds | TightBounds) -> None:
    """Refuse a constant that is not a finite real number >= 0 (NaN, inf, negative, a string,
    None, a bool): the inequalities' ratios would be inf or NaN, not a verdict on the arm.
    Each is kept as a Python float (``as_dict`` gave back a ``float32`` or an ``int`` given)."""
    for f in fields(k):
        value = getattr(k, f.name)
        x = finite_float(value)
        if x is None or not x >= 0.0:
            raise PelicanError(
                f"{type(k).__name__}.{f.name} must be a finite real number >= 0 (int, float or "
                f"numpy real scalar; every bound constant is), got {value!r}"
            )
        object.__setattr__(k, f.name, x)  # (frozen: set once, while it is built)


def _computed(make: Callable[..., _K], what: str, **values: float) -> _K:
    """``make(**values)``; when a computed constant is not a finite number >= 0, the error
    says where it came from (float64 overflow or rounding for arms of extreme scales)."""
    try:
        return make(**values)
    except PelicanError as exc:
        raise PelicanError(
            f"{exc}: {what} is not a valid bound (float64 overflowed or rounded below 0 for "
            "these parameters: their magnitudes are too large or too far apart)"
        ) from None


@dataclass(frozen=True)
class Bounds:
    """The bound constants of Table 5.2 (SI units: kg m², kg m², kg m², kg m², kg m²/s²).

    Each must be a finite real number >= 0, else :class:`~pelican_pin.PelicanError`.
    """

    lambda_max: float
    kM: float
    kC1: float
    kC2: float
    kg: float

    def __post_init__(self) -> None:
        _check_constants(self)

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


@dataclass(frozen=True)
class TightBounds:
    """The smallest constants for the Chapter 4 inequalities (:mod:`pelican_pin.properties`).

    Same units as :class:`Bounds`; ``lambda_max = max_q λmax(M(q))`` and
    ``lambda_min = min_q λmin(M(q))``. Each must be a finite real number >= 0, else
    :class:`~pelican_pin.PelicanError`.
    """

    lambda_max: float
    lambda_min: float
    kM: float
    kC1: float
    kC2: float
    kg: float

    def __post_init__(self) -> None:
        _check_constants(self)

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


#: Every constant's name, in the order of :class:`TightBounds` (:class:`Bounds` has no lambda_min).
NAMES: tuple[str, ...] = tuple(f.name for f in fields(TightBounds))

_K = TypeVar("_K", Bounds, TightBounds)


def bounds(*, params: PelicanParams | None = None, n: int = 2) -> Bounds:
    """Table 5.2: the constants of the book's Table 4.1 formulas, evaluated as in Sect. 5.3.

    * ``λMax{M} = n · max_ij,q |Mij(q)| = n [m1 lc1² + m2 (l1² + lc2² + 2 l1 lc2) + I1 + I2]``
    * ``kM = n² · max_ijk,q |∂Mij/∂qk| = n² · 2 m2 l1 lc2``
    * ``kC1 = n² · max_ijk,q |C_kij(q)| = n² m2 l1 lc2`` (the matrices of (5.6))
    * ``kC2 = n³ · max_ijkl,q |∂C_kij/∂ql| = n³ m2 l1 lc2``
    * ``kg = n · max_ij,q |∂gi/∂qj| = n (m1 lc1 + m2 l1 + m2 lc2) g``

    For Table 5.1 (``params`` None) and ``n = 2``: 0.71931, 0.097446, 0.048723, 0.097446, 23.935.
    ``n`` is the number of joints: the Pelican has 2; ``n > 2`` gives valid, looser constants,
    ``n < 2`` is refused (below the tight constants: not bounds for the 2-joint arm), and so is
    ``n >`` :data:`MAX_JOINTS`.
    """
    p = params_or_book(params)
    n = _joints(n)
    b = p.m2 * p.l1 * p.lc2
    return _computed(
        Bounds,
        "the constant of the Table 4.1 formulas",
        lambda_max=n  # (products, not **: a float's ** raises OverflowError, * gives inf)
        * (
            p.m1 * p.lc1 * p.lc1
            + p.m2 * (p.l1 * p.l1 + p.lc2 * p.lc2 + 2 * p.l1 * p.lc2)
            + p.I1
            + p.I2
        ),
        kM=n**2 * 2 * b,
        kC1=n**2 * b,
        kC2=n**3 * b,
        kg=n * (p.m1 * p.lc1 + p.m2 * p.l1 + p.m2 * p.lc2) * p.g,
    )


#: The largest ``n`` :func:`bounds` takes. No memory is involved: the cap keeps ``n³`` (in
#: ``kC2``) a modest factor, where ``n = 10**200`` overflowed a float; an arm of more than a
#: thousand joints is no reading of the Pelican's formulas.
MAX_JOINTS = 1000

#: The largest ``grid`` :func:`search_bounds` takes: its 2-D searches hold ``(grid + 1)²``
#: points at about 140 bytes each, so 4096 needs about 2.4 GB (and some 20 s); 257 is the default.
MAX_GRID = 4096


def _joints(n: object) -> int:
    """``n`` of the Table 4.1 formulas: an integer in [2, :data:`MAX_JOINTS`] (the Pelican
    has 2 joints)."""
    try:
        return count("n (number of joints in the Table 4.1 formulas)", n, 2, MAX_JOINTS)
    except PelicanError as exc:
        raise PelicanError(
            f"{exc}: the Pelican has 2 joints, and with n < 2 the formulas fall below the tight "
            f"constants (they are not bounds for it); n > 2 gives valid, looser bounds, up to "
            f"n = {MAX_JOINTS}"
        ) from None


def _delta(delta: object) -> float:
    """``delta`` as a float in (0, 0.1] (Python or numpy real scalar)."""
    try:
        value = positive("delta", delta)
    except PelicanError:
        value = math.nan
    if not value <= 0.1:
        raise PelicanError(
            f"delta must be a number in (0, 0.1] (rad, half the separation of the pairs; "
            f"int, float or numpy real scalar), got {delta!r}"
        )
    return value


# --- closed-form helpers ---------------------------------------------------------------------------


class _Eigenvalues(NamedTuple):
    """The two eigenvalues of symmetric 2×2 matrices, each of the batch shape."""

    low: Array
    high: Array


class _CoriolisShape(NamedTuple):
    """``σ* = max_{‖z‖=‖w‖=1} ‖A(z) w‖`` and a unit ``z`` attaining it."""

    sigma: float
    z: Array


def _sym_eig2(m: Array) -> _Eigenvalues:
    """(smaller, larger) eigenvalue of symmetric 2×2 matrices (..., 2, 2), closed form (inf
    where the sum of the diagonal overflows: the callers refuse it)."""
    with np.errstate(over="ignore"):
        mean = 0.5 * (m[..., 0, 0] + m[..., 1, 1])
    rad = np.hypot(0.5 * (m[..., 0, 0] - m[..., 1, 1]), 0.5 * (m[..., 0, 1] + m[..., 1, 0]))
    return _Eigenvalues(mean - rad, mean + rad)


_E1, _E2 = np.array([1.0, 0.0]), np.array([0.0, 1.0])


def _sigma_max2(m: Array) -> Array:
    """Largest singular value of 2×2 matrices (..., 2, 2), closed form, on the matrices scaled
    to entries of at most 1 (their squares neither underflow nor overflow)."""
    scale = np.abs(m).max(axis=(-1, -2))
    m = m / np.where(scale > 0.0, scale, 1.0)[..., None, None]
    f2 = np.sum(m * m, axis=(-1, -2))
    det = m[..., 0, 0] * m[..., 1, 1] - m[..., 0, 1] * m[..., 1, 0]
    return scale * np.sqrt(0.5 * (f2 + np.sqrt(np.maximum(f2 * f2 - 4.0 * det * det, 0.0))))


def _coriolis_shape_max() -> _CoriolisShape:
    """``σ* = max_{‖z‖=‖w‖=1} ‖A(z) w‖`` with ``C(q, z) = m2 l1 lc2 sin q2 · A(z)``, and its ``z``.

    ``A(z) = [[-z2, -z1 - z2], [z1, 0]]``. ``(z, w) ↦ A(z) w`` is symmetric bilinear
    (``A(z) w = A(w) z``), so its norm is that of the quadratic map ``z ↦ A(z) z =
    (-2 z1 z2 - z2², z1²)`` (Banach's theorem for symmetric bilinear forms). With
    ``z = (cos θ, sin θ)`` the stationary points of ``‖A(z) z‖²`` are ``t = tan θ = 0`` and the
    real roots of ``t³ + t² - 3t - 1``, plus ``θ = π/2``: the maximum over them is exact.
    """
    roots = np.roots([1.0, 1.0, -3.0, -1.0])
    theta = np.concatenate([np.arctan(roots[np.abs(roots.imag) < 1e-9].real), [0.0, math.pi / 2]])
    z = np.stack([np.cos(theta), np.sin(theta)], -1)
    az = np.stack([-2 * z[:, 0] * z[:, 1] - z[:, 1] ** 2, z[:, 0] ** 2], -1)
    norms = np.linalg.norm(az, axis=-1)
    k = int(np.argmax(norms))
    return _CoriolisShape(float(norms[k]), z[k])


def _gravity_jacobian(q: Array, p: PelicanParams) -> Array:
    """``∂g/∂q`` (Sect. 5.3, derivation of kg), shape (..., 2, 2)."""
    alpha = (p.m1 * p.lc1 + p.m2 * p.l1) * p.g
    beta = p.m2 * p.lc2 * p.g
    c1, c12 = np.cos(q[..., 0]), np.cos(q[..., 0] + q[..., 1])
    g22 = beta * c12
    return np.stack([np.stack([alpha * c1 + g22, g22], -1), np.stack([g22, g22], -1)], -2)


# --- the tight constants ---------------------------------------------------------------------------


def tight_bounds(*, params: PelicanParams | None = None) -> TightBounds:
    """The smallest valid constants, in closed form (exact up to float64 rounding, ~1e-15).

    With ``c = cos q2``, ``b = m2 l1 lc2`` and ``M(q) = M0 + c·b [[2, 1], [1, 0]]`` affine in
    ``c`` (only ``q2`` enters ``M`` and ``C``):

    * ``lambda_max``, ``lambda_min``: ``λmax`` of an affine matrix family is convex in ``c`` and
      ``λmin`` concave, so the extremes over ``c ∈ [-1, 1]`` sit at ``c = ±1`` (``q2 = 0`` or
      ``π``); both are the closed-form eigenvalues there, ``λmin`` as ``det M / λmax`` with
      ``det M = (m1 lc1² + I1)(m2 lc2² + I2) + m2 l1² I2`` at both ends, a sum of positive terms
      (``λmax - 2·rad`` cancels: κ = λmax/λmin ulps, 4e-10 relative at κ = 1e6). For Table
      5.1: 0.3614, 0.0109 at q2 = 0.
    * ``kM = (1 + √2) b``: ``M(x) - M(y) = (cos x2 - cos y2) b [[2, 1], [1, 0]]``, the 2-norm of
      that matrix is ``1 + √2`` and ``|cos x2 - cos y2| <= |x2 - y2| <= ‖x - y‖`` with the ratio
      approaching 1 for ``x → y`` at ``q2 = ±π/2``.
    * ``kC1 = σ* b`` with ``σ* = 1.64449...`` (:func:`_coriolis_shape_max`, a cubic's root):
      ``C(q, z) w = b sin q2 A(z) w``, largest at ``sin q2 = ±1``.
    * ``kC2 = σ* b``: ``C(x,z)w - C(y,v)w = b (sin x2 - sin y2) A(z) w + b sin y2 A(z - v) w``;
      the second term is covered by ``kC1``, the first needs ``kC2 >= b σ*`` (take ``v = z``,
      ``x → y`` at ``q2 = 0``) and this suffices. The book's ``kC2 = 2 kC1``; here they are equal.
    * ``kg = max_q ‖∂g/∂q‖₂ = (α + 2β + √(α² + 4β²)) / 2`` with ``α = (m1 lc1 + m2 l1) g`` and
      ``β = m2 lc2 g``: ``∂g/∂q = α cos q1 E11 + β cos(q1 + q2) [[1, 1], [1, 1]]`` is affine in the
      independent ``(cos q1, cos(q1+q2)) ∈ [-1, 1]²`` and its norm convex, so the maximum is at a
      corner: ``q = 0`` (hanging down). The Lipschitz constant of ``g`` is that maximum.

    :func:`search_bounds` recomputes all six numerically, without these derivations.
    """
    p = params_or_book(params)
    b = p.m2 * p.l1 * p.lc2
    ends = as_face(p).inertia(np.array([[0.0, 0.0], [0.0, math.pi]]))
    hi = _sym_eig2(ends).high
    with np.errstate(over="ignore", invalid="ignore"):  # (beyond float64: refused by _computed)
        # (products, not **, which raises OverflowError where a product gives inf)
        det = (p.m1 * p.lc1 * p.lc1 + p.I1) * (p.m2 * p.lc2 * p.lc2 + p.I2)
        det = det + p.m2 * p.l1 * p.l1 * p.I2
        lam_min = det / hi  # (hi > 0: the masses and inertias are)
    sigma = _coriolis_shape_max().sigma
    corners = np.array([[0.0, 0.0], [0.0, math.pi], [math.pi, 0.0], [math.pi, math.pi]])
    glo, ghi = _sym_eig2(_gravity_jacobian(corners, p))
    return _computed(
        TightBounds,
        "the closed-form tight constant",
        lambda_max=float(hi.max()),
        lambda_min=float(lam_min.min()),
        kM=(1.0 + math.sqrt(2.0)) * b,
        kC1=sigma * b,
        kC2=sigma * b,
        kg=float(np.maximum(np.abs(glo), np.abs(ghi)).max()),
    )


def attaining_pairs(
    *, params: PelicanParams | None = None, delta: float = 1e-4
) -> dict[str, dict[str, Array]]:
    """For each tight constant, arguments ``x, y, z, v, w`` where its ratio is close to 1.

    These show that :func:`tight_bounds` cannot be lowered. The ratio
    (:func:`~pelican_pin.properties.inequality_ratios`) is, up to rounding (below ``1e-15 / δ``):

    * 1 for ``lambda_max``, ``lambda_min`` and ``kC1`` (maxima, attained);
    * ``sin δ / δ`` for ``kM`` and ``kC2`` (``x, y = x0 ± δ e2``);
    * ``>= sin(m δ) / (m δ)`` for ``kg`` (``x, y = ∓δ e``, ``e`` the top eigenvector of
      ``∂g/∂q`` at ``q = 0``, ``m = |e1 + e2| <= √2``; 1.039 for Table 5.1), when ``g > 0``
      (with ``g = 0``, ``kg = 0`` and its ratio is 0).

    So every ratio (kg's when ``g > 0``) is ``>= sin(√2 δ) / (√2 δ) >= 1 - δ²/3``; the suprema
    are approached as ``y → x`` (``‖x - y‖ = 2δ``). ``delta``: a number in (0, 0.1], numpy real scalars accepted.
    """
    p = params_or_book(params)
    delta = _delta(delta)
    b1 = np.array([[0.0, 0.0], [0.0, math.pi]])
    m = as_face(p).inertia(b1)
    lo, hi = _sym_eig2(m)
    i_hi, i_lo = int(np.argmax(hi)), int(np.argmin(lo))
    _, vecs_hi = np.linalg.eigh(m[i_hi])
    _, vecs_lo = np.linalg.eigh(m[i_lo])
    zc = _coriolis_shape_max().z
    zm = np.array([1.0 + math.sqrt(2.0), 1.0]) / math.sqrt(4.0 + 2.0 * math.sqrt(2.0))
    _, vg = np.linalg.eigh(_gravity_jacobian(np.zeros(2), p))
    eg = vg[:, 1]
    e2 = np.array([0.0, 1.0])
    zero = np.zeros(2)

    def pair(x: Array, y: Array, z: Array, v: Array, w: Array) -> dict[str, Array]:
        return {k: np.asarray(a, dtype=float) for k, a in zip("xyzvw", (x, y, z, v, w))}

    qp = np.array([0.0, math.pi / 2])
    return {
        "lambda_max": pair(b1[i_hi], b1[i_hi], vecs_hi[:, 1], zero, zero),
        "lambda_min": pair(b1[i_lo], b1[i_lo], vecs_lo[:, 0], zero, zero),
        "kM": pair(qp + delta * e2, qp - delta * e2, zm, zero, zero),
        "kC1": pair(qp, qp, zc, zero, zc),
        "kC2": pair(delta * e2, -delta * e2, zc, zc, zc),
        "kg": pair(-delta * eg, delta * eg, zero, zero, zero),
    }


# --- the numerical search --------------------------------------------------------------------------

#: A norm to maximise, evaluated on a batch of points.
_Objective = Callable[[Array], Array]


def search_bounds(
    *,
    params: PelicanParams | None = None,
    face: Face | PelicanParams | FaceName | None = None,
    grid: int = 257,
) -> TightBounds:
    """The tight constants found numerically on a face, by dense search plus local refinement.

    ``face`` defaults to the analytic face of ``params`` (None: Table 5.1). Uses the face's
    quantities only (no closed form): each constant is the maximum of a norm over a dense grid,
    refined from the best grid point with ``scipy.optimize`` (bounded Brent in 1-D, Nelder–Mead
    in 2-D). The derivatives are the face's own: ``∂M/∂q2`` is ``inertia_dot`` at ``q̇ = (0, 1)``,
    ``∂g/∂q`` is ``gravity_dq``, and ``∂C(q, z)/∂q2`` comes from ``coriolis_torque_dq`` (the
    derivative of ``C(q, v) v``) by polarisation, ``C(q, z) w = (Q(z + w) - Q(z) - Q(w)) / 2``
    with ``Q(v) = C(q, v) v`` (the Christoffel ``C`` is symmetric in ``z`` and ``w``). Central
    differences lost the digits of ``∂M`` on arms where ``M`` is large against its change
    (``lc2 = 1e-12``: ``kM`` 2.3 times too large). Searched, per constant (``q1`` is left out of ``M`` and ``C``, which the symmetry about the
    shoulder axis makes independent of it):

    * ``λmax``/``λmin`` of ``M(0, q2)`` over ``q2`` (``8 · grid`` points);
    * ``kM``: ``‖∂M/∂q2‖₂`` over ``q2``;
    * ``kC1``: ``‖C((0, q2), z)‖₂`` over ``q2`` and unit ``z = (cos θ, sin θ)`` (``grid²``);
    * ``kC2``: ``‖∂C((0, q2), z)/∂q2‖₂`` over the same grid;
    * ``kg``: ``‖∂g/∂q‖₂`` over ``(q1, q2)`` (``grid²``).

    ``grid``: an integer from 16 to :data:`MAX_GRID` (4096, about 2.4 GB).
    Accuracy: about 1e-12 relative (the refinement), on any arm float64 holds; ``λmin``, found
    as ``λmax - 2·rad`` from ``M``'s entries, to about κ = λMax/λMin ulps on top (4e-10 at
    κ = 1e6), the rounding of the face's ``M``. With the analytic face this takes ~0.1 s plus the scipy import.
    """
    f = as_face(face, params=params)
    grid = count("grid (points per searched axis)", grid, 16, MAX_GRID)
    from scipy.optimize import minimize, minimize_scalar  # after the checks: a slow import

    def state(q2: ArrayLike) -> Array:  # (0, q2): M and C do not depend on q1
        q2 = np.asarray(q2, dtype=float)
        return np.stack([np.zeros_like(q2), q2], -1)

    def unit(theta: Array) -> Array:
        return np.stack([np.cos(theta), np.sin(theta)], -1)

    def lam_max(q2: Array) -> Array:
        return _sym_eig2(f.inertia(state(q2))).high

    def lam_min_neg(q2: Array) -> Array:
        return -_sym_eig2(f.inertia(state(q2))).low

    def dm(q2: Array) -> Array:
        return _sigma_max2(f.inertia_dot(state(q2), _E2))  # ∂M/∂q2: Ṁ at q̇ = (0, 1)

    def c1(x: Array) -> Array:
        q2, th = x[..., 0], x[..., 1]
        return _sigma_max2(f.coriolis(state(q2), unit(th)))

    def c2(x: Array) -> Array:
        q2, th = x[..., 0], x[..., 1]
        q, z = state(q2), unit(th)

        def dq2(v: Array) -> Array:  # ∂(C(q, v) v)/∂q2
            return f.coriolis_torque_dq(q, np.broadcast_to(v, z.shape))[..., :, 1]

        at_z = dq2(z)
        cols = [0.5 * (dq2(z + e) - at_z - dq2(e)) for e in (_E1, _E2)]  # ∂C(q, z) e_j/∂q2
        return _sigma_max2(np.stack(cols, -1))

    def dg(x: Array) -> Array:
        return _sigma_max2(f.gravity_dq(np.asarray(x, dtype=float)))

    def max_1d(fn: _Objective) -> float:
        xs = np.linspace(-math.pi, math.pi, 8 * grid + 1)
        vals = fn(xs)
        i = int(np.argmax(vals))
        step = xs[1] - xs[0]
        res = minimize_scalar(
            lambda x: -float(fn(np.array([x]))[0]),
            bounds=(xs[i] - step, xs[i] + step),
            method="bounded",
            options={"xatol": 1e-12},
        )
        return max(float(vals[i]), -float(res.fun))

    def max_2d(fn: _Objective, span0: tuple[float, float], span1: tuple[float, float]) -> float:
        a = np.linspace(*span0, grid + 1)
        c = np.linspace(*span1, grid + 1)
        pts = np.stack(np.meshgrid(a, c, indexing="ij"), -1)
        vals = fn(pts)
        i = np.unravel_index(int(np.argmax(vals)), vals.shape)
        res = minimize(
            lambda x: -float(fn(np.asarray(x)[None, :])[0]),
            pts[i],
            method="Nelder-Mead",
            options={"xatol": 1e-11, "fatol": 1e-15, "maxiter": 4000},
        )
        return max(float(vals[i]), -float(res.fun))

    pi = (-math.pi, math.pi)
    half = (0.0, math.pi)  # A(-z) = -A(z): half a turn of directions suffices
    return _computed(
        TightBounds,
        f"the constant searched on the face {f.name!r}",
        lambda_max=max_1d(lam_max),
        lambda_min=-max_1d(lam_min_neg),
        kM=max_1d(dm),
        kC1=max_2d(c1, pi, half),
        kC2=max_2d(c2, pi, half),
        kg=max_2d(dg, pi, pi),
    )
