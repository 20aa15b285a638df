"""The book's joint-space controllers as small, composable callables ``τ = u(t, q, q̇)``.

Kelly, Santibáñez and Loría test every controller of their later chapters on the Pelican
(chapter 5). The position error is ``q̃ = qd - q`` and ``q̃̇ = q̇d - q̇`` (the book's sign).

====================  ==========================================================  =======
class                 control law                                                 chapter
====================  ==========================================================  =======
``PD``                ``Kp q̃ + Kv q̃̇``                                             6
``PDGravity``         ``Kp q̃ + Kv q̃̇ + g(q)``                                      7
``PDDesiredGravity``  ``Kp q̃ + Kv q̃̇ + g(qd)``                                     8
``PID``               ``Kp q̃ + Kv q̃̇ + Ki ∫₀ᵗ q̃ ds`` (integral as controller state)  9
``ComputedTorque``    ``M(q)(q̈d + Kv q̃̇ + Kp q̃) + C(q, q̇) q̇ + g(q)``              10
``PDPlus``            ``Kp q̃ + Kv q̃̇ + M(q) q̈d + C(q, q̇) q̇d + g(q)``              11
====================  ==========================================================  =======

Gains are a scalar (``k I``), two numbers (a diagonal matrix) or a 2×2 matrix; every theorem
these controllers come with asks for symmetric positive definite gains, so anything else
raises :class:`PelicanError`. The desired motion ``qd`` is a constant ``(..., 2)`` array (a
regulation set point; its derivatives are zero) or a callable ``t -> (qd, q̇d, q̈d)``;
tracking controllers default to the reference trajectory (5.7).

Controllers are batched: ``t`` is a scalar time, ``q`` and ``dq`` have shape ``(..., 2)``.
Model terms come from a *face* (:class:`pelican_pin.AnalyticFace` by default; a
``PinocchioFace`` works the same) or from ``PelicanParams`` (the analytic face of those).

A controller with internal state (the PID integral) declares ``state_dim > 0``; then
``u(t, q, dq, z)`` takes the state and ``u.state_derivative(t, q, dq, z)`` gives ``ż``.
:func:`pelican_pin.sim.simulate` integrates ``z`` with the arm (an augmented state), so RK4
and DOP853 keep their order. Controllers add: ``PD(...) + GravityCompensation()`` is
``PDGravity(...)``.

The tuning helpers (:func:`pd_tuning`, :func:`pd_desired_gravity_tuning`,
:func:`pid_tuning`) check the book's sufficient conditions with the constants of Table 5.2
(``pelican_pin.properties.bounds``) or the tight ones (``tight_bounds``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import laws
from ._validate import as_float_array, as_vectors, broadcast_vectors
from .errors import PelicanError
from .params import PELICAN, PelicanParams

__all__ = [
    "CONTROLLERS",
    "DEFAULT_GAINS",
    "PD",
    "PID",
    "ComputedTorque",
    "Controller",
    "FunctionController",
    "GravityCompensation",
    "PDDesiredGravity",
    "PDGravity",
    "PDPlus",
    "Passive",
    "Sum",
    "TuningCheck",
    "as_controller",
    "desired_motion",
    "gain_matrix",
    "make_controller",
    "pd_desired_gravity_tuning",
    "pd_tuning",
    "pid_tuning",
]

Desired = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]

_FACE_METHODS = ("gravity", "inertia", "coriolis", "nonlinear_effects")


# --- gains and desired motion -------------------------------------------------------------------


def gain_matrix(name: str, value: Any, spd: bool = True) -> np.ndarray:
    """A 2×2 gain matrix from a scalar (``k I``), two numbers (diagonal) or a 2×2 matrix.

    With ``spd`` (the default) the matrix must be symmetric positive definite, as the
    stability proofs of chapters 6–11 require; otherwise :class:`PelicanError` says why.
    """
    arr = as_float_array(name, value)
    if arr.ndim == 0:
        k = float(arr) * np.eye(2)
    elif arr.shape == (2,):
        k = np.diag(arr)
    elif arr.shape == (2, 2):
        k = arr.copy()
    else:
        raise PelicanError(
            f"{name} must be a scalar, two numbers (a diagonal matrix) or a 2x2 matrix, "
            f"got shape {arr.shape}"
        )
    if spd:
        scale = max(float(np.abs(k).max()), 1e-300)
        if np.abs(k - k.T).max() > 1e-12 * scale:
            raise PelicanError(
                f"{name} must be symmetric (the book's stability proofs need a symmetric "
                f"positive definite gain), got {k.tolist()}"
            )
        k = 0.5 * (k + k.T)
        eig = np.linalg.eigvalsh(k)
        if eig[0] <= 0.0:
            raise PelicanError(
                f"{name} must be positive definite (the book's stability proofs need it), "
                f"its eigenvalues are {eig.tolist()}"
            )
    k.setflags(write=False)
    return k


def _const_vector(name: str, value: Any) -> np.ndarray:
    arr = as_vectors(name, value).copy()
    arr.setflags(write=False)
    return arr


def desired_motion(qd: Any = None) -> tuple[Desired, bool]:
    """``(fn, constant)`` with ``fn(t) -> (qd, q̇d, q̈d)`` for a set point, a callable or (5.7).

    ``qd`` may be None (the reference trajectory (5.7) from :mod:`pelican_pin.trajectory`),
    a constant ``(..., 2)`` array (zero derivatives), or a callable ``t -> (qd, q̇d, q̈d)``
    returning three ``(..., 2)`` arrays for a scalar ``t`` (checked once at ``t = 0``).
    """
    if qd is None:
        from .trajectory import reference

        def fn(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            return reference(t)

        _check_desired(fn, "the reference trajectory (5.7)")
        return fn, False
    if callable(qd):
        _check_desired(qd, "qd")
        return qd, False
    pos = _const_vector("qd", qd)
    zero = np.zeros_like(pos)
    zero.setflags(write=False)

    def const(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return pos, zero, zero

    return const, True


def _check_desired(fn: Desired, what: str) -> None:
    try:
        out = fn(0.0)
    except PelicanError:
        raise
    except Exception as exc:
        raise PelicanError(f"{what} failed when called at t = 0: {exc}") from exc
    if not (isinstance(out, tuple) and len(out) == 3):
        raise PelicanError(
            f"{what} must return a tuple (qd, dqd, ddqd) of (..., 2) arrays, got {type(out).__name__}"
        )
    broadcast_vectors({"qd": out[0], "dqd": out[1], "ddqd": out[2]})


def _face(face: Any) -> Any:
    """The face giving the model terms: None -> analytic Table 5.1, params -> analytic face."""
    from .analytic import AnalyticFace

    if face is None:
        return AnalyticFace(PELICAN)
    if isinstance(face, PelicanParams):
        return AnalyticFace(face)
    missing = [m for m in _FACE_METHODS if not callable(getattr(face, m, None))]
    if missing:
        raise PelicanError(
            f"face must be a PelicanParams or a face (AnalyticFace, PinocchioFace) with methods "
            f"{list(_FACE_METHODS)}; {type(face).__name__} lacks {missing}"
        )
    return face


_TILES: dict[tuple[bytes, tuple[int, ...]], np.ndarray] = {}


def _full(a: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """``a`` of shape (2,) repeated to ``shape`` (..., 2), cached: numpy's loops over a (2,)
    operand broadcast against an (N, 2) batch are about 4x slower than over two (N, 2) arrays,
    and a controller in a simulation meets the same batch shape at every stage."""
    if a.shape == shape or a.ndim != 1:
        return a
    key = (a.tobytes(), shape)
    tile = _TILES.get(key)
    if tile is None:
        if len(_TILES) > 64:
            _TILES.clear()
        tile = np.broadcast_to(a, shape).copy()
        tile.flags.writeable = False
        _TILES[key] = tile
    return tile


def _mv(k: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``K x`` for a 2×2 ``K`` and a batch ``x`` of shape (..., 2)."""
    if k[0, 1] == 0.0 and k[1, 0] == 0.0:  # diagonal gains: one product, the same numbers
        return x * _full(k.diagonal(), x.shape)
    return x @ k.T


def _bmv(m: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``M x`` for batches ``M`` (..., 2, 2) and ``x`` (..., 2)."""
    return (m @ x[..., None])[..., 0]


# --- the protocol -------------------------------------------------------------------------------


class Controller:
    """Base of the controllers: ``u(t, q, dq[, z]) -> τ`` of shape (..., 2).

    Subclasses implement :meth:`evaluate` (no input checks; ``simulate`` calls it in its loop)
    and, when ``state_dim > 0``, :meth:`state_derivative`. Calling the controller checks the
    inputs first. ``a + b`` adds the torques of two controllers (their states concatenated).
    """

    state_dim: int = 0
    name: str = "controller"

    def __call__(
        self, t: float, q: np.ndarray, dq: np.ndarray, z: np.ndarray | None = None
    ) -> np.ndarray:
        t = _check_time(t)
        q, dq = broadcast_vectors({"q": q, "dq": dq})
        z = self._check_state(z, q.shape[:-1])
        return self.evaluate(t, q, dq, z)

    def evaluate(
        self, t: float, q: np.ndarray, dq: np.ndarray, z: np.ndarray | None = None
    ) -> np.ndarray:
        """The torque, for already checked float arrays (the fast path of ``simulate``)."""
        raise PelicanError(f"{type(self).__name__} does not define a control law")

    def state_derivative(
        self, t: float, q: np.ndarray, dq: np.ndarray, z: np.ndarray | None
    ) -> np.ndarray:
        """``ż`` of the controller state, shape (..., state_dim) (empty when stateless)."""
        return np.zeros((*np.shape(q)[:-1], 0))

    def initial_state(self, batch_shape: tuple[int, ...]) -> np.ndarray:
        """The controller state at ``t = 0``: zeros of shape ``batch_shape + (state_dim,)``."""
        return np.zeros((*batch_shape, self.state_dim))

    def desired(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``(qd, q̇d, q̈d)`` at ``t`` when the controller has a desired motion, else None."""
        return None

    def _check_state(self, z: Any, batch: tuple[int, ...]) -> np.ndarray | None:
        if self.state_dim == 0:
            return None
        if z is None:
            return self.initial_state(batch)
        z = as_vectors("z", z, size=self.state_dim)
        return np.broadcast_to(z, (*np.broadcast_shapes(batch, z.shape[:-1]), self.state_dim))

    def __add__(self, other: Any) -> Sum:
        return Sum(self, as_controller(other))

    def __radd__(self, other: Any) -> Sum:
        return Sum(as_controller(other), self)


def _check_time(t: Any) -> float:
    arr = as_float_array("t", t)
    if arr.ndim != 0:
        raise PelicanError(
            f"t must be a scalar time (the whole batch shares it), got shape {arr.shape}"
        )
    return float(arr)


class FunctionController(Controller):
    """A plain function ``fn(t, q, dq) -> τ`` as a (stateless) :class:`Controller`."""

    def __init__(self, fn: Callable[[float, np.ndarray, np.ndarray], Any], name: str = "") -> None:
        if not callable(fn):
            raise PelicanError(f"a controller must be callable as u(t, q, dq), got {fn!r}")
        self.fn = fn
        self.name = name or getattr(fn, "__name__", "function")

    def evaluate(self, t, q, dq, z=None):
        return np.asarray(self.fn(t, q, dq), dtype=float)

    def __repr__(self) -> str:
        return f"FunctionController({self.name})"


def as_controller(u: Any) -> Controller:
    """``u`` itself if it is a :class:`Controller`, a plain callable wrapped, else an error."""
    if isinstance(u, Controller):
        return u
    if callable(u):
        return FunctionController(u)
    raise PelicanError(
        f"a controller must be a Controller or a callable u(t, q, dq) -> tau, got "
        f"{type(u).__name__}; known controllers: {sorted(CONTROLLERS)}"
    )


class Sum(Controller):
    """The sum of two controllers' torques; the state is ``[z_a, z_b]``."""

    def __init__(self, a: Controller, b: Controller) -> None:
        self.a, self.b = a, b
        self.state_dim = a.state_dim + b.state_dim
        self.name = f"{a.name}+{b.name}"

    def _split(self, z: np.ndarray | None) -> tuple[np.ndarray | None, np.ndarray | None]:
        if z is None:
            return None, None
        na = self.a.state_dim
        za = z[..., :na] if na else None
        zb = z[..., na:] if self.b.state_dim else None
        return za, zb

    def evaluate(self, t, q, dq, z=None):
        za, zb = self._split(z)
        return self.a.evaluate(t, q, dq, za) + self.b.evaluate(t, q, dq, zb)

    def state_derivative(self, t, q, dq, z):
        za, zb = self._split(z)
        parts = [
            np.broadcast_to(c.state_derivative(t, q, dq, zc), (*q.shape[:-1], c.state_dim))
            for c, zc in ((self.a, za), (self.b, zb))
        ]
        return np.concatenate(parts, axis=-1)

    def initial_state(self, batch_shape):
        return np.concatenate(
            [self.a.initial_state(batch_shape), self.b.initial_state(batch_shape)], axis=-1
        )

    def desired(self, t):
        return self.a.desired(t) or self.b.desired(t)

    def __repr__(self) -> str:
        return f"({self.a!r} + {self.b!r})"


class Passive(Controller):
    """Zero torque: the arm swings freely (energy is conserved, Sect. 5.3)."""

    name = "passive"

    def evaluate(self, t, q, dq, z=None):
        return np.zeros(np.broadcast_shapes(q.shape, dq.shape))

    def __repr__(self) -> str:
        return "Passive()"


class GravityCompensation(Controller):
    """``τ = g(q)``, the gravity term of the model (Sect. 5.3), from a face."""

    name = "gravity"

    def __init__(self, face: Any = None) -> None:
        self.face = _face(face)
        self._gravity = self.face.gravity

    def evaluate(self, t, q, dq, z=None):
        return self._gravity(q)

    def __repr__(self) -> str:
        return f"GravityCompensation(face={self.face!r})"


# --- regulators ---------------------------------------------------------------------------------


class _PDBase(Controller):
    def __init__(self, kp: Any, kv: Any, qd: Any, face: Any = None) -> None:
        self.kp = gain_matrix("kp", kp)
        self.kv = gain_matrix("kv", kv)
        self._desired, self.regulation = desired_motion(qd)
        self.face = _face(face)

    def desired(self, t):
        return self._desired(t)

    def _pd(self, t, q, dq):
        qd, dqd, ddqd = self._desired(t)
        e, de = _full(qd, q.shape) - q, _full(dqd, dq.shape) - dq
        return qd, dqd, ddqd, _mv(self.kp, e) + _mv(self.kv, de)

    def __repr__(self) -> str:
        ki = f", ki={self.ki.tolist()}" if hasattr(self, "ki") else ""
        goal = "regulation" if self.regulation else "tracking"
        return f"{type(self).__name__}(kp={self.kp.tolist()}, kv={self.kv.tolist()}{ki}, {goal})"


class PD(_PDBase):
    """PD control (chapter 6): ``τ = Kp q̃ + Kv q̃̇``, no model terms.

    Under gravity the arm does not reach ``qd``: it settles where ``Kp q̃ = g(q)``, a unique
    equilibrium when ``λmin(Kp) > kg`` (:func:`pd_tuning`).
    """

    name = "pd"
    law = staticmethod(laws.pd)  # the same law, compiled in simulations

    def __init__(self, kp: Any, kv: Any, qd: Any, face: Any = None) -> None:
        super().__init__(kp, kv, qd, face)

    def evaluate(self, t, q, dq, z=None):
        return self._pd(t, q, dq)[3]

    def tuning(self, params: PelicanParams = PELICAN, tight: bool = False) -> TuningCheck:
        """The chapter 6 condition ``λmin(Kp) > kg`` (unique equilibrium)."""
        return pd_tuning(self.kp, params, tight)


class PDGravity(_PDBase):
    """PD with gravity compensation (chapter 7): ``τ = Kp q̃ + Kv q̃̇ + g(q)``.

    For a constant ``qd`` and symmetric positive definite ``Kp``, ``Kv`` the origin is
    globally asymptotically stable: ``V = ½ q̇ᵀ M q̇ + ½ q̃ᵀ Kp q̃`` has ``V̇ = -q̇ᵀ Kv q̇``.
    """

    name = "pd-gravity"
    law = staticmethod(laws.pd_gravity)  # the same law, compiled in simulations

    def __init__(self, kp: Any, kv: Any, qd: Any, face: Any = None) -> None:
        super().__init__(kp, kv, qd, face)
        self._gravity = self.face.gravity

    def evaluate(self, t, q, dq, z=None):
        return self._pd(t, q, dq)[3] + self._gravity(q)

    def lyapunov(self, t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """``V = ½ q̇ᵀ M(q) q̇ + ½ q̃ᵀ Kp q̃`` (chapter 7), shape (...)."""
        q, dq = broadcast_vectors({"q": q, "dq": dq})
        e = self._desired(_check_time(t))[0] - q
        m = self.face.inertia(q)
        return 0.5 * np.einsum("...i,...ij,...j->...", dq, m, dq) + 0.5 * np.einsum(
            "...i,ij,...j->...", e, self.kp, e
        )


class PDDesiredGravity(_PDBase):
    """PD with desired gravity compensation (chapter 8): ``τ = Kp q̃ + Kv q̃̇ + g(qd)``.

    ``q = qd`` is an equilibrium; it is unique and globally asymptotically stable when
    ``λmin(Kp) > kg`` (:func:`pd_desired_gravity_tuning`). The feedforward needs no
    measurement, so it can be computed off line.
    """

    name = "pd-desired-gravity"
    law = staticmethod(laws.pd_desired_gravity)  # the same law, compiled in simulations

    def __init__(self, kp: Any, kv: Any, qd: Any, face: Any = None) -> None:
        super().__init__(kp, kv, qd, face)
        self._gravity = self.face.gravity

    def evaluate(self, t, q, dq, z=None):
        qd, _, _, u = self._pd(t, q, dq)
        return u + self._gravity(qd)

    def tuning(self, params: PelicanParams = PELICAN, tight: bool = False) -> TuningCheck:
        """The chapter 8 condition ``λmin(Kp) > kg``."""
        return pd_desired_gravity_tuning(self.kp, params, tight)


class PID(_PDBase):
    """PID control (chapter 9): ``τ = Kp q̃ + Kv q̃̇ + Ki ∫₀ᵗ q̃(s) ds``.

    The integral is the controller state ``z`` (``state_dim = 2``, ``ż = q̃``, ``z(0) = 0``),
    integrated with the arm by :func:`pelican_pin.sim.simulate`. At the equilibrium ``q = qd``
    the integral action supplies the gravity torque: ``Ki z = g(qd)``. Called without ``z``
    the controller uses ``z = 0``.
    """

    name = "pid"
    law = staticmethod(laws.pid)  # the same law, compiled in simulations
    state_dim = 2

    def __init__(self, kp: Any, kv: Any, ki: Any, qd: Any, face: Any = None) -> None:
        super().__init__(kp, kv, qd, face)
        self.ki = gain_matrix("ki", ki)

    def evaluate(self, t, q, dq, z=None):
        u = self._pd(t, q, dq)[3]
        return u if z is None else u + _mv(self.ki, z)

    def state_derivative(self, t, q, dq, z):
        return self._desired(t)[0] - q

    def tuning(
        self, params: PelicanParams = PELICAN, tight: bool = False
    ) -> tuple[TuningCheck, TuningCheck]:
        """The chapter 9 conditions (:func:`pid_tuning`)."""
        return pid_tuning(self.kp, self.kv, self.ki, params, tight)


# --- tracking -----------------------------------------------------------------------------------


class PDPlus(_PDBase):
    """PD+ control (chapter 11): ``τ = Kp q̃ + Kv q̃̇ + M(q) q̈d + C(q, q̇) q̇d + g(q)``.

    With symmetric positive definite gains the tracking error goes to zero for any smooth
    ``qd(t)`` (the Christoffel ``C`` makes ``Ṁ - 2C`` skew-symmetric, which the proof uses).
    ``qd`` defaults to the reference trajectory (5.7).
    """

    name = "pd-plus"
    law = staticmethod(laws.pd_plus)  # the same law, compiled in simulations

    def __init__(self, kp: Any, kv: Any, qd: Any = None, face: Any = None) -> None:
        super().__init__(kp, kv, qd, face)
        self._inertia, self._coriolis, self._gravity = (
            self.face.inertia,
            self.face.coriolis,
            self.face.gravity,
        )

    def evaluate(self, t, q, dq, z=None):
        _, dqd, ddqd, u = self._pd(t, q, dq)
        return (
            u + _bmv(self._inertia(q), ddqd) + _bmv(self._coriolis(q, dq), dqd) + self._gravity(q)
        )


class ComputedTorque(_PDBase):
    """Computed torque (chapter 10): ``τ = M(q)(q̈d + Kv q̃̇ + Kp q̃) + C(q, q̇) q̇ + g(q)``.

    With an exact model the closed loop is linear and decoupled, ``q̃̈ + Kv q̃̇ + Kp q̃ = 0``,
    exponentially stable for positive definite gains. ``qd`` defaults to (5.7).
    """

    name = "computed-torque"
    law = staticmethod(laws.computed_torque)  # the same law, compiled in simulations

    def __init__(self, kp: Any, kv: Any, qd: Any = None, face: Any = None) -> None:
        super().__init__(kp, kv, qd, face)
        self._inertia, self._nle = self.face.inertia, self.face.nonlinear_effects

    def evaluate(self, t, q, dq, z=None):
        qd, dqd, ddqd = self._desired(t)
        v = ddqd + _mv(self.kv, dqd - dq) + _mv(self.kp, qd - q)
        return _bmv(self._inertia(q), v) + self._nle(q, dq)


# --- tuning conditions --------------------------------------------------------------------------


@dataclass(frozen=True)
class TuningCheck:
    """One of the book's sufficient tuning conditions, ``lhs > rhs``, evaluated."""

    condition: str
    lhs: float
    rhs: float
    source: str

    @property
    def holds(self) -> bool:
        return bool(self.lhs > self.rhs)

    @property
    def margin(self) -> float:
        return self.lhs - self.rhs

    def __bool__(self) -> bool:
        return self.holds

    def __str__(self) -> str:
        verdict = "holds" if self.holds else "FAILS"
        return f"{self.condition}: {self.lhs:.6g} > {self.rhs:.6g} {verdict} ({self.source})"


def _bounds(params: PelicanParams, tight: bool) -> Any:
    from . import properties

    return properties.tight_bounds(params) if tight else properties.bounds(params)


def _lmin(k: np.ndarray) -> float:
    return float(np.linalg.eigvalsh(k)[0])


def _lmax(k: np.ndarray) -> float:
    return float(np.linalg.eigvalsh(k)[-1])


def pd_tuning(kp: Any, params: PelicanParams = PELICAN, tight: bool = False) -> TuningCheck:
    """PD control (chapter 6): ``λmin(Kp) > kg`` makes the equilibrium ``Kp q̃ = g(q)`` unique.

    ``kg`` is Table 5.2's gravity Lipschitz constant (23.94 N m/rad for the Pelican), or with
    ``tight=True`` the tight ``max_q ‖∂g/∂q‖``.
    """
    kg = _bounds(params, tight).kg
    src = "chapter 6, PD: unique equilibrium; kg from " + ("tight bounds" if tight else "Table 5.2")
    return TuningCheck("λmin(Kp) > kg", _lmin(gain_matrix("kp", kp)), float(kg), src)


def pd_desired_gravity_tuning(
    kp: Any, params: PelicanParams = PELICAN, tight: bool = False
) -> TuningCheck:
    """PD with desired gravity compensation (chapter 8): ``λmin(Kp) > kg``.

    Sufficient for ``q = qd`` to be the unique, globally asymptotically stable equilibrium.
    """
    kg = _bounds(params, tight).kg
    src = "chapter 8, PD + desired gravity: global asymptotic stability; kg from " + (
        "tight bounds" if tight else "Table 5.2"
    )
    return TuningCheck("λmin(Kp) > kg", _lmin(gain_matrix("kp", kp)), float(kg), src)


def pid_tuning(
    kp: Any, kv: Any, ki: Any, params: PelicanParams = PELICAN, tight: bool = False
) -> tuple[TuningCheck, TuningCheck]:
    """PID control (chapter 9): the sufficient conditions for local asymptotic stability.

    ``λmin(Kp) > kg`` and ``λmin(Kv) > λmax(Ki) / (λmin(Kp) - kg) · λMax(M)² / λmin(M)``,
    with symmetric positive definite ``Kp``, ``Kv``, ``Ki``. ``λMax(M)`` is Table 5.2's
    bound (or the tight one), ``λmin(M)`` the tight ``min_q λmin(M(q))`` (Table 5.2 has no
    lower bound). The conditions are conservative: gains that fail them may still work.
    """
    kp, kv, ki = gain_matrix("kp", kp), gain_matrix("kv", kv), gain_matrix("ki", ki)
    b = _bounds(params, tight)
    lam_min_m = float(_bounds(params, True).lambda_min)
    kg = float(b.kg)
    where = "tight bounds" if tight else "Table 5.2"
    first = TuningCheck("λmin(Kp) > kg", _lmin(kp), kg, f"chapter 9, PID tuning; kg from {where}")
    gap = _lmin(kp) - kg
    rhs = _lmax(ki) / gap * float(b.lambda_max) ** 2 / lam_min_m if gap > 0 else float("inf")
    second = TuningCheck(
        "λmin(Kv) > λmax(Ki)/(λmin(Kp) - kg) · λMax(M)²/λmin(M)",
        _lmin(kv),
        rhs,
        f"chapter 9, PID tuning; λMax(M) from {where}, λmin(M) tight",
    )
    return first, second


# --- by name (the CLI) --------------------------------------------------------------------------

#: Gains used when a name is built without them: Kp = diag(30, 30) N m/rad satisfies
#: λmin(Kp) > kg = 23.94 (Table 5.2); the computed-torque gains place the closed-loop poles
#: of ``ë + Kv ė + Kp e = 0`` at -10 rad/s (critically damped).
DEFAULT_GAINS: dict[str, dict[str, tuple[float, float]]] = {
    "pd": {"kp": (30.0, 30.0), "kv": (7.0, 3.0)},
    "pd-gravity": {"kp": (30.0, 30.0), "kv": (7.0, 3.0)},
    "pd-desired-gravity": {"kp": (30.0, 30.0), "kv": (7.0, 3.0)},
    "pid": {"kp": (30.0, 30.0), "kv": (7.0, 3.0), "ki": (70.0, 100.0)},
    "pd-plus": {"kp": (30.0, 30.0), "kv": (7.0, 3.0)},
    "computed-torque": {"kp": (100.0, 100.0), "kv": (20.0, 20.0)},
    "passive": {},
}

#: Controllers by name: ``name -> (class, needs a set point)``.
CONTROLLERS: dict[str, tuple[type[Controller], bool]] = {
    "passive": (Passive, False),
    "pd": (PD, True),
    "pd-gravity": (PDGravity, True),
    "pd-desired-gravity": (PDDesiredGravity, True),
    "pid": (PID, True),
    "pd-plus": (PDPlus, False),
    "computed-torque": (ComputedTorque, False),
}


def make_controller(
    name: str,
    kp: Any = None,
    kv: Any = None,
    ki: Any = None,
    qd: Any = None,
    face: Any = None,
) -> Controller:
    """A controller by name (see :data:`CONTROLLERS`), with :data:`DEFAULT_GAINS` for gains
    left out. ``qd`` None means the reference (5.7) for every controller but ``passive``.
    """
    if name not in CONTROLLERS:
        raise PelicanError(
            f"unknown controller {name!r}; known controllers: {', '.join(CONTROLLERS)}"
        )
    cls, _ = CONTROLLERS[name]
    if cls is Passive:
        return Passive()
    gains = dict(DEFAULT_GAINS[name])
    for key, value in (("kp", kp), ("kv", kv), ("ki", ki)):
        if value is not None:
            if key not in gains:
                raise PelicanError(f"controller {name!r} takes no {key} gain")
            gains[key] = value
    if cls is PID:
        return PID(gains["kp"], gains["kv"], gains["ki"], qd, face=face)
    return cls(gains["kp"], gains["kv"], qd, face=face)
