"""The Chapter 4 inequalities evaluated on seeded random and adversarial pairs of states.

* :func:`inequality_ratios`: ``LHS / RHS`` of each inequality at given arguments;
* :func:`check_bounds`: the worst ratio of each over many seeded pairs (:class:`BoundsCheck`);
  :func:`check_bounds_many` for several constant sets on the same pairs.

A ratio ``<= 1`` (within :data:`RATIO_TOLERANCE`) means the inequality holds there. The
inequalities are listed in :mod:`pelican_pin.properties`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .._validate import broadcast_vectors, count
from ..errors import PelicanError
from ..face import Array, Face, FaceName, as_face
from ..params import PELICAN, PelicanParams
from .constants import NAMES, Bounds, TightBounds, attaining_pairs, bounds, tight_bounds

__all__ = [
    "MAX_SAMPLES",
    "RATIO_TOLERANCE",
    "BoundsCheck",
    "check_bounds",
    "check_bounds_many",
    "inequality_ratios",
    "ratio_tolerances",
]

# Tolerance for "LHS/RHS <= 1": the ratios are formed from float64 model evaluations whose
# relative rounding error is ~1e-15; differences taken at separations >= 1e-4 amplify it to
# below 1e-10, which is also far below the gap of any sample that is not an exact maximiser.
RATIO_TOLERANCE = 1e-9

#: The largest rounding :func:`ratio_tolerances` accepts for an arm: beyond it a sampled check
#: would pass a constant 10 % too small.
MAX_RATIO_TOLERANCE = 0.1

#: The largest ``samples`` :func:`check_bounds` and :func:`check_bounds_many` take: a check
#: holds about 340 bytes a sample (the pairs, the model's terms, one set's ratios), so 1e7
#: samples need about 3.4 GB and tens of seconds; more is a typo, refused before any work.
MAX_SAMPLES = 10_000_000

_ARGS = "xyzvw"


def _constants(constants: object, params: PelicanParams) -> Bounds | TightBounds:
    if constants is None:
        return bounds(params=params)
    if isinstance(constants, str):
        if constants == "book":
            return bounds(params=params)
        if constants == "tight":
            return tight_bounds(params=params)
    if isinstance(constants, (Bounds, TightBounds)):
        return constants
    raise PelicanError(
        f"constants must be None or 'book' (Table 4.1 formulas), 'tight', a Bounds or a "
        f"TightBounds; got {constants!r}"
    )


def _safe_ratio(num: Array, den: Array) -> Array:
    out = np.where(num > 0, np.inf, 0.0)
    np.divide(num, den, out=out, where=den > 0)
    return out


def _norm(a: Array) -> Array:
    """Euclidean norm of 2-vectors without squaring (no underflow for tiny differences)."""
    return np.hypot(a[..., 0], a[..., 1])


def _lhs_terms(face: Face, x: Array, y: Array, z: Array, v: Array, w: Array) -> dict[str, Array]:
    """The norms the inequalities compare, evaluated on the face (vectorised)."""
    mx, my = face.inertia(x), face.inertia(y)
    mz = np.einsum("...ij,...j->...i", mx, z)
    cxz = np.einsum("...ij,...j->...i", face.coriolis(x, z), w)
    cyv = np.einsum("...ij,...j->...i", face.coriolis(y, v), w)
    return {
        "quad": np.einsum("...i,...i->...", z, mz),
        "zz": np.einsum("...i,...i->...", z, z),
        "dmz": _norm(mz - np.einsum("...ij,...j->...i", my, z)),
        "dxy": _norm(x - y),
        "nz": _norm(z),
        "nw": _norm(w),
        "czw": _norm(cxz),
        "dc": _norm(cxz - cyv),
        "dzv": _norm(z - v),
        "dg": _norm(face.gravity(x) - face.gravity(y)),
    }


def _ratios(terms: dict[str, Array], k: Bounds | TightBounds) -> dict[str, Array]:
    t = terms
    out = {"lambda_max": _safe_ratio(t["quad"], k.lambda_max * t["zz"])}
    if isinstance(k, TightBounds):
        out["lambda_min"] = _safe_ratio(k.lambda_min * t["zz"], t["quad"])
    out["kM"] = _safe_ratio(t["dmz"], k.kM * t["dxy"] * t["nz"])
    out["kC1"] = _safe_ratio(t["czw"], k.kC1 * t["nz"] * t["nw"])
    out["kC2"] = _safe_ratio(
        t["dc"], k.kC1 * t["dzv"] * t["nw"] + k.kC2 * t["dxy"] * t["nw"] * t["nz"]
    )
    out["kg"] = _safe_ratio(t["dg"], k.kg * t["dxy"])
    return out


def _unit_scale(z: Array, v: Array, w: Array) -> tuple[Array, Array, Array]:
    """``z, v`` divided by their largest entry's size and ``w`` by its own: each ratio is the
    same for ``(s z, s v, r w)`` as for ``(z, v, w)`` (``C`` is linear in its vector, every side
    is of degree 1 or 2 in each), and ``zᵀMz`` or ``C(x, z) w`` of vectors of 1e160 overflowed
    (NaN ratios), of 1e-170 underflowed (ratios of 0: "holds")."""
    zv = np.maximum(np.abs(z).max(axis=-1), np.abs(v).max(axis=-1))[..., None]
    ww = np.abs(w).max(axis=-1)[..., None]
    zv, ww = np.where(zv > 0, zv, 1.0), np.where(ww > 0, ww, 1.0)
    return z / zv, v / zv, w / ww


def inequality_ratios(
    constants: Bounds | TightBounds | str | None,
    x: ArrayLike,
    y: ArrayLike,
    z: ArrayLike,
    v: ArrayLike,
    w: ArrayLike,
    *,
    face: Face | PelicanParams | FaceName | None = None,
    params: PelicanParams | None = None,
) -> dict[str, Array]:
    """``LHS / RHS`` of each inequality at states ``x, y``, vectors ``z, v, w``.

    Keys ``lambda_max``, ``kM``, ``kC1``, ``kC2``, ``kg`` and, for :class:`TightBounds`,
    ``lambda_min`` (its ratio is ``λMin ‖z‖² / zᵀM(x)z``). A ratio ``<= 1`` means the inequality
    holds there. Arrays of the broadcast batch shape; numpy scalars for one set of vectors (as
    the faces return). ``constants`` as :func:`check_bounds` takes them (None or ``"book"``:
    Table 4.1's formulas for the face's arm, ``"tight"``, a :class:`Bounds` or a
    :class:`TightBounds`). ``face``: None for the analytic face of ``params`` (None: Table 5.1).
    The ratios do not depend on the sizes of ``z, v`` (together) and ``w``: any finite sizes
    give the ratios of unit vectors.
    """
    f = as_face(face, params=params)
    constants = _constants(constants, f.params)
    xa, ya, za, va, wa = broadcast_vectors({"x": x, "y": y, "z": z, "v": v, "w": w})
    ratios = _ratios(_lhs_terms(f, xa, ya, *_unit_scale(za, va, wa)), constants)
    return {k: r[()] if r.ndim == 0 else r for k, r in ratios.items()}


@dataclass(frozen=True)
class BoundsCheck:
    """Worst ``LHS / RHS`` of each inequality over the sampled pairs (``<= 1``: it holds).

    ``lambda_min`` is None for constants without one (the book's). ``worst_pairs`` holds, per
    inequality, the arguments ``x, y, z, v, w`` of the worst sample. ``tolerances``: how far
    above 1 each ratio may round (:func:`ratio_tolerances` of the arm; :data:`RATIO_TOLERANCE`
    for Table 5.1's).
    """

    lambda_max: float
    lambda_min: float | None
    kM: float
    kC1: float
    kC2: float
    kg: float
    samples: int
    seed: int
    constants: Bounds | TightBounds
    worst_pairs: dict[str, dict[str, Array]]
    tolerances: dict[str, float] = field(
        default_factory=lambda: dict.fromkeys(NAMES, RATIO_TOLERANCE)
    )

    def ratios(self) -> dict[str, float | None]:
        return {k: getattr(self, k) for k in NAMES}

    @property
    def worst(self) -> float:
        return max(v for v in self.ratios().values() if v is not None)

    @property
    def ok(self) -> bool:
        """Every ratio is at most 1, within its rounding (:attr:`tolerances`)."""
        return all(v <= 1.0 + self.tolerances[k] for k, v in self.ratios().items() if v is not None)


def ratio_tolerances(params: PelicanParams) -> dict[str, float]:
    """How far above 1 each inequality's sampled ratio may round on the arm ``params``:
    :data:`RATIO_TOLERANCE` (Table 5.1's arm) times a factor ``>= 1``.

    The ratios round like their left sides: ``λMin ‖z‖² / zᵀMz`` loses ``κ = λMax / λMin``
    ulps, ``‖M(x)z - M(y)z‖`` a difference of terms the size of ``M`` against ``kM ∝ b = m2 l1
    lc2``; the others are differences of terms the size of their own bound. So ``lambda_min``'s
    factor is ``κ`` over the book's, ``kM``'s ``λMax / b`` over the book's, the others 1.
    """
    if params == PELICAN:
        return dict.fromkeys(NAMES, RATIO_TOLERANCE)
    arm, book = tight_bounds(params=params), tight_bounds(params=PELICAN)

    def spread(t: TightBounds, p: PelicanParams) -> tuple[float, float]:
        b = p.m2 * p.l1 * p.lc2
        kappa = t.lambda_max / t.lambda_min if t.lambda_min > 0.0 else math.inf
        return kappa, (t.lambda_max / b if b > 0.0 else math.inf)

    (kappa, size), (kappa0, size0) = spread(arm, params), spread(book, PELICAN)
    factor = {"lambda_min": kappa / kappa0, "kM": size / size0}
    tol = {n: RATIO_TOLERANCE * max(1.0, factor.get(n, 1.0)) for n in NAMES}
    name = max(tol, key=tol.__getitem__)
    if not tol[name] <= MAX_RATIO_TOLERANCE:
        why = {"kM": f"λMax{{M}} is {size:.3g} times b = m2 l1 lc2 (Table 5.1's: {size0:.3g})",
               "lambda_min": f"cond(M) reaches {kappa:.3g} (Table 5.1's: {kappa0:.3g})"}  # fmt: skip
        raise PelicanError(
            f"on the arm {params!r}, {why[name]}: float64 rounds the {name} inequality's "
            f"ratios by up to {tol[name]:.3g}, more than {MAX_RATIO_TOLERANCE:g}, so a "
            "sampled check cannot tell whether it holds; give parameters within a few orders "
            "of magnitude of Table 5.1's"
        )
    return tol


#: ``λMax{M} / kM`` of Table 5.1's arm with the tight constants (12.29; Table 5.2's give 7.38): how many times ``M`` exceeds its change per
#: radian. ``M(x) z - M(y) z`` loses ulps of ``M``'s size: ``kM``'s ratio rounds by about
#: ``ε λMax / (kM ‖x - y‖)``, which the tolerance of verify grows with (``ratio_factors``).
_BOOK_SPREAD = 12.290617200364295


def _closest(params: PelicanParams) -> float:
    """The closest separation of two states ``x, y``, rad: none (0) on an arm whose ``λMax /
    kM`` is the book's or less, else 1e-5 rad, so that ``kM``'s ratio rounds within its grown
    tolerance. On an arm three decades from the book's (``λMax / kM`` 2.5e7 times the book's)
    pairs 3e-8 rad apart, near the maximiser, gave ratios of 1.24 from rounding alone; at
    1e-5 rad the rounding is a few 1e-3 against a tolerance of 0.025, and a ratio at the
    maximiser is within 1e-10 of 1 (``1 - O(‖x - y‖²)``), so the bound is still attained."""
    t = tight_bounds(params=params)
    return 1e-5 if t.kM > 0.0 and t.lambda_max / t.kM > _BOOK_SPREAD * (1 + 1e-9) else 0.0


def _sample_pairs(samples: int, seed: int, params: PelicanParams) -> list[Array]:
    """``x, y, z, v, w`` (each (samples, 2)): half uniform, a quarter close pairs, a quarter
    perturbed maximisers (:func:`attaining_pairs`), so that tight ratios come close to 1."""
    rng = np.random.default_rng(seed)
    n_uni = samples // 2
    n_loc = samples // 4
    n_adv = samples - n_uni - n_loc
    x = rng.uniform(-math.pi, math.pi, (samples, 2))
    y = rng.uniform(-math.pi, math.pi, (samples, 2))
    z, v, w = (rng.standard_normal((samples, 2)) for _ in range(3))
    # close pairs: separations log-uniform in [1e-4, 1e-1] (rounding stays below 1e-10)
    sl = slice(n_uni, n_uni + n_loc)
    eps = 10.0 ** rng.uniform(-4, -1, (n_loc, 1))
    y[sl] = x[sl] + eps * rng.standard_normal((n_loc, 2))
    v[sl] = z[sl] + 10.0 ** rng.uniform(-4, -1, (n_loc, 1)) * rng.standard_normal((n_loc, 2))
    if n_adv:
        wit = list(attaining_pairs(params=params).values())
        idx = rng.integers(0, len(wit), n_adv)
        scale = 10.0 ** rng.uniform(-7, -3, (n_adv, 1))
        sa = slice(n_uni + n_loc, samples)
        noise = {key: scale * rng.standard_normal((n_adv, 2)) for key in "xyzw"}
        noise["v"] = noise["z"]  # keep z - v as at the maximiser (v = z for kC2)
        for key, arr in zip(_ARGS, (x, y, z, v, w)):
            arr[sa] = np.stack([p[key] for p in wit])[idx] + noise[key]
    floor = _closest(params)
    if floor > 0.0:  # no pair closer than M's rounding allows (none moves on the book's arm)
        step = y - x
        norm = np.hypot(step[:, :1], step[:, 1:])
        away = np.where(norm > 0.0, step / np.where(norm > 0.0, norm, 1.0), [[0.0, 1.0]])
        y = np.where(norm < floor, x + floor * away, y)  # along y - x (q2 when y = x)
    return [x, y, z, v, w]


def check_bounds(
    *,
    samples: int = 100_000,
    seed: int = 0,
    constants: Bounds | TightBounds | str | None = None,
    params: PelicanParams | None = None,
    face: Face | PelicanParams | FaceName | None = None,
) -> BoundsCheck:
    """Each Chapter 4 inequality on ``samples`` seeded pairs: the worst ``LHS / RHS``.

    ``constants``: None or ``"book"`` (:func:`bounds`), ``"tight"`` (:func:`tight_bounds`), or a
    :class:`Bounds` / :class:`TightBounds`. The model is ``face`` (default: the analytic face of
    ``params``; None: Table 5.1). Pairs: half uniform in ``[-π, π]²`` with Gaussian vectors, a
    quarter with ``y`` and ``v`` close to ``x`` and ``z``, a quarter near the maximisers of
    :func:`attaining_pairs`. Every ratio is ``<= 1`` (within ``RATIO_TOLERANCE``) for valid
    constants; for the tight ones the worst ratio is within ~1e-6 of 1. (For ``kC2`` a ratio
    near 1 is also reached at ``x = y``, where the inequality reduces to the ``kC1`` one; that
    ``kC2`` itself cannot be lowered is shown by its pair in :func:`attaining_pairs`, ``v = z``.)
    ``samples``: an integer from 1 to :data:`MAX_SAMPLES` (1e7); ``seed`` an integer >= 0.
    """
    (res,) = check_bounds_many([constants], samples=samples, seed=seed, params=params, face=face)
    return res


def check_bounds_many(
    constants: Sequence[Bounds | TightBounds | str | None],
    *,
    samples: int = 100_000,
    seed: int = 0,
    params: PelicanParams | None = None,
    face: Face | PelicanParams | FaceName | None = None,
) -> list[BoundsCheck]:
    """:func:`check_bounds` for several constant sets on the same pairs (the model evaluated
    once): ``check_bounds_many(["book", "tight"])`` compares the book with the tight constants.
    """
    f = as_face(face, params=params)
    p = f.params  # the constants and the sampled pairs are those of the face's arm
    samples = count("samples", samples, 1, MAX_SAMPLES)
    seed = count("seed", seed, 0)
    if not isinstance(constants, Iterable) or isinstance(constants, (str, Bounds, TightBounds)):
        raise PelicanError(
            f"constants must be a sequence of constant sets (e.g. ['book', 'tight']), "
            f"got {constants!r}"
        )
    sets = [_constants(k, p) for k in constants]
    if not sets:  # nothing to check: no pairs drawn, no model evaluated
        return []
    tol = ratio_tolerances(p)  # an arm float64 cannot sample is refused before the sampling
    arrays = _sample_pairs(samples, seed, p)
    terms = _lhs_terms(f, *arrays)
    return [_worst(_ratios(terms, k), arrays, k, samples, seed, tol) for k in sets]


def _worst(
    ratios: dict[str, Array],
    arrays: list[Array],
    k: Bounds | TightBounds,
    samples: int,
    seed: int,
    tolerances: dict[str, float],
) -> BoundsCheck:
    worst: dict[str, float] = {}
    where: dict[str, dict[str, Array]] = {}
    for name, r in ratios.items():
        i = int(np.argmax(r))
        worst[name] = float(r[i])
        where[name] = {key: arr[i].copy() for key, arr in zip(_ARGS, arrays)}
    return BoundsCheck(
        lambda_max=worst["lambda_max"],
        lambda_min=worst.get("lambda_min"),
        kM=worst["kM"],
        kC1=worst["kC1"],
        kC2=worst["kC2"],
        kg=worst["kg"],
        samples=samples,
        seed=seed,
        constants=k,
        worst_pairs=where,
        tolerances=tolerances,
    )
