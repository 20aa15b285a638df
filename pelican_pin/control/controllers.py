"""The controllers: the protocol ``τ = u(t, q, q̇[, z])``, its composition, and the book's laws.

Each class of chapters 6-11 evaluates its law of :mod:`pelican_pin._laws` on numpy batches (the
law's pairs are the columns of ``(..., 2)`` arrays), the model terms from its face
(:func:`pelican_pin.face.as_face`: the analytic face of Table 5.1 by default);
:func:`pelican_pin.sim.simulate` runs the same law on floats inside its compiled RK4 passes.
Each law is written once, there.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .. import _laws as laws
from .._frozen import unpickle_frozen
from .._validate import as_vectors, broadcast_vectors
from ..errors import PelicanError
from ..face import FaceLike, as_face
from ..params import PelicanParams
from . import gains as checks
from .gains import Desired, bmv, check_time, desired_motion, full, gain_matrix
from .tuning import PIDTuning, TuningCheck, pd_desired_gravity_tuning, pd_tuning, pid_tuning

__all__ = [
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
    "as_controller",
]

#: What a desired motion ``qd`` may be (see :func:`pelican_pin.control.gains.desired_motion`).
Goal = ArrayLike | Desired | None

_NONE = (0.0, 0.0)  # a pair the law does not read: no integral state, no torque given


def _pair(a: np.ndarray) -> tuple[Any, Any]:
    """The columns of ``a`` (..., 2): the pair a law of :mod:`pelican_pin._laws` reads. One
    state gives two floats: arithmetic on numpy's 0-d arrays costs ~1 µs an operation."""
    if a.ndim == 1:
        x0, x1 = a.tolist()
        return x0, x1
    return a[..., 0], a[..., 1]


def _terms(
    M: np.ndarray | None = None,
    n: np.ndarray | None = None,
    Cdqd: np.ndarray | None = None,
    g: np.ndarray | None = None,
    gd: np.ndarray | None = None,
) -> laws.Terms:
    """The model terms a law reads, as columns; the others None (a law reading one fails)."""
    entries = None
    if M is not None:
        entries = (*_pair(M[..., 0, :]), *_pair(M[..., 1, :]))
    cols = [None if a is None else _pair(a) for a in (n, Cdqd, g, gd)]
    return laws.Terms(entries, *cols)


_NO_TERMS = _terms()


def _broadcast(what: str, batch: tuple[int, ...], q_batch: tuple[int, ...]) -> tuple[int, ...]:
    """The common batch shape of ``what`` and of the state, or a :class:`PelicanError`."""
    try:
        return np.broadcast_shapes(batch, q_batch)
    except ValueError:
        raise PelicanError(
            f"batch shapes do not match: {what} has batch {batch}, q and dq {q_batch}; "
            "they must broadcast together"
        ) from None


def gain_vector(kp: np.ndarray, kv: np.ndarray, ki: np.ndarray | None = None) -> np.ndarray:
    """The 12 gains a law reads, ``(Kp11, Kp12, Kp21, Kp22, Kv11, ..., Ki22)`` (read-only)."""
    gains = np.zeros(12)
    for j, k in enumerate((kp, kv, ki)):
        if k is not None:
            gains[4 * j : 4 * j + 4] = k.reshape(4)
    gains.flags.writeable = False
    return gains


class Controller:
    """Base of the controllers: ``u(t, q, dq[, z]) -> τ`` of shape (..., 2).

    Subclasses implement :meth:`evaluate` (no input checks; ``simulate`` calls it in its loop)
    and, when ``state_dim > 0``, :meth:`state_derivative`. Calling the controller checks the
    inputs, then the torques: finite, of shape ``batch + (2,)`` (``q``, ``dq``, ``z`` and ``qd``
    broadcast; one pair is broadcast to the batch), else a :class:`PelicanError` naming the
    controller. ``a + b`` adds two controllers' torques (their states concatenated).
    """

    state_dim: int = 0
    name: str = "controller"

    def __setstate__(self, state: dict[str, Any]) -> None:
        unpickle_frozen(self, state)  # the gains and set points read-only again

    def __call__(
        self, t: float, q: ArrayLike, dq: ArrayLike, z: ArrayLike | None = None
    ) -> np.ndarray:
        time = check_time(t)
        qa, dqa = broadcast_vectors({"q": q, "dq": dq})
        zs = self._check_state(z, qa.shape[:-1])
        return self._checked(time, qa, dqa, zs)

    def _checked(self, t: float, q: np.ndarray, dq: np.ndarray, z: np.ndarray | None) -> np.ndarray:
        """:meth:`evaluate` on checked inputs, its torques checked: when all is well one shape
        comparison and one finiteness check."""
        try:
            u = self.evaluate(t, q, dq, z)
        except PelicanError:
            raise
        except ValueError as exc:  # numpy's: say which batches do not broadcast (no cost else)
            goal = self.desired(t)
            if goal is not None:
                _broadcast("the desired motion qd", goal[0].shape[:-1], q.shape[:-1])
            self._blame(t, q, dq, z)
            raise PelicanError(
                f"the controller {self._who} failed at t = {t:.6g} s: {exc}"
            ) from exc
        want = (*(q if z is None else z).shape[:-1], 2)
        fast = type(u) is np.ndarray and u.shape == want and u.dtype.kind == "f"
        if fast and np.isfinite(u).all():
            return u
        return checks.torques(self._who, t, u, want, self.desired(t))  # the slow path, or the error

    @property
    def _who(self) -> str:
        return f"{type(self).__name__} {self.name!r}"

    def _blame(self, t: float, q: np.ndarray, dq: np.ndarray, z: np.ndarray | None) -> None:
        """After :meth:`evaluate` raised numpy's ValueError: raise the :class:`PelicanError`
        of a part that returned bad torques, if any (a :class:`Sum`'s parts; none here)."""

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

    def _check_state(self, z: ArrayLike | None, batch: tuple[int, ...]) -> np.ndarray | None:
        if self.state_dim == 0:
            if z is not None:
                raise PelicanError(
                    f"the controller {self._who} has no state (state_dim = 0), got z; "
                    "call it as u(t, q, dq)"
                )
            return None
        if z is None:
            return self.initial_state(batch)
        za = as_vectors("z", z, size=self.state_dim)
        shape = _broadcast("the controller state z", za.shape[:-1], batch)
        return np.broadcast_to(za, (*shape, self.state_dim))

    def __add__(self, other: Controller | Callable[..., Any]) -> Sum:
        return Sum(self, as_controller(other))

    def __radd__(self, other: Controller | Callable[..., Any]) -> Sum:
        return Sum(as_controller(other), self)


class FunctionController(Controller):
    """A plain function ``fn(t, q, dq) -> τ`` as a (stateless) :class:`Controller`."""

    def __init__(self, fn: Callable[[float, np.ndarray, np.ndarray], Any], name: str = "") -> None:
        if not callable(fn):
            raise PelicanError(f"a controller must be callable as u(t, q, dq), got {fn!r}")
        self.fn = fn
        self.name = name or getattr(fn, "__name__", "function")

    def evaluate(
        self, t: float, q: np.ndarray, dq: np.ndarray, z: np.ndarray | None = None
    ) -> np.ndarray:
        return checks.real_torques(self.name, t, self.fn(t, q, dq))

    def __repr__(self) -> str:
        return f"FunctionController({self.name})"


def as_controller(u: Controller | Callable[..., Any]) -> Controller:
    """``u`` itself if it is a :class:`Controller`, a plain callable wrapped, else an error."""
    if isinstance(u, Controller):
        return u
    if callable(u):
        return FunctionController(u)
    from .registry import CONTROLLERS

    raise PelicanError(
        f"a controller must be a Controller or a callable u(t, q, dq) -> tau, got "
        f"{type(u).__name__}; known controllers: {sorted(CONTROLLERS)}"
    )


class Sum(Controller):
    """The sum of two controllers' torques; the state is ``[z_a, z_b]``. Its desired motion
    (what :attr:`SimResult.error` is measured against) is the first part's that has one."""

    def __init__(self, a: Controller, b: Controller) -> None:
        self.a, self.b = a, b
        self.state_dim = a.state_dim + b.state_dim
        self.name = f"{a.name}+{b.name}"

    def _blame(self, t: float, q: np.ndarray, dq: np.ndarray, z: np.ndarray | None) -> None:
        za, zb = self._split(z)
        self.a._checked(t, q, dq, za)  # each part's torques checked: the bad one is named
        self.b._checked(t, q, dq, zb)

    def _split(self, z: np.ndarray | None) -> tuple[np.ndarray | None, np.ndarray | None]:
        if z is None:
            return None, None
        na = self.a.state_dim
        return (z[..., :na] if na else None), (z[..., na:] if self.b.state_dim else None)

    def evaluate(
        self, t: float, q: np.ndarray, dq: np.ndarray, z: np.ndarray | None = None
    ) -> np.ndarray:
        za, zb = self._split(z)
        ua, ub = self.a.evaluate(t, q, dq, za), self.b.evaluate(t, q, dq, zb)
        if np.ndim(ua) == 0 or np.ndim(ub) == 0 or np.shape(ua)[-1] != 2 or np.shape(ub)[-1] != 2:
            self._blame(t, q, dq, z)  # a part's torques broadcast over the joints: refused
        return ua + ub

    def state_derivative(
        self, t: float, q: np.ndarray, dq: np.ndarray, z: np.ndarray | None
    ) -> np.ndarray:
        za, zb = self._split(z)
        parts = [
            np.broadcast_to(c.state_derivative(t, q, dq, zc), (*q.shape[:-1], c.state_dim))
            for c, zc in ((self.a, za), (self.b, zb))
        ]
        return np.concatenate(parts, axis=-1)

    def initial_state(self, batch_shape: tuple[int, ...]) -> np.ndarray:
        parts = [self.a.initial_state(batch_shape), self.b.initial_state(batch_shape)]
        return np.concatenate(parts, axis=-1)

    def desired(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        return self.a.desired(t) or self.b.desired(t)

    def __repr__(self) -> str:
        return f"({self.a!r} + {self.b!r})"


class Passive(Controller):
    """Zero torque: the arm swings freely (energy is conserved, Sect. 5.3)."""

    name = "passive"

    def evaluate(
        self, t: float, q: np.ndarray, dq: np.ndarray, z: np.ndarray | None = None
    ) -> np.ndarray:
        return np.zeros(np.broadcast_shapes(q.shape, dq.shape))

    def __repr__(self) -> str:
        return "Passive()"


class GravityCompensation(Controller):
    """``τ = g(q)``, the gravity term of the model (Sect. 5.3), from a face."""

    name = "gravity"

    def __init__(self, face: FaceLike = None) -> None:
        self.face = as_face(face)
        self._gravity = self.face.gravity

    def evaluate(
        self, t: float, q: np.ndarray, dq: np.ndarray, z: np.ndarray | None = None
    ) -> np.ndarray:
        return self._gravity(q)

    def __repr__(self) -> str:
        return f"GravityCompensation(face={self.face!r})"


# --- regulators ---------------------------------------------------------------------------------


class _PDBase(Controller):
    def __init__(self, kp: ArrayLike, kv: ArrayLike, qd: Goal, *, face: FaceLike = None) -> None:
        self.kp = gain_matrix("kp", kp)
        self.kv = gain_matrix("kv", kv)
        self._desired, self.regulation = desired_motion(qd)
        self.face = as_face(face)
        self.gains = gain_vector(self.kp, self.kv)
        self._gains = tuple(self.gains.tolist())  # floats: quicker to index than the array

    def desired(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._desired(t)

    def _regulating(self, chapter: int) -> None:
        """A :class:`PelicanError` unless the desired motion is a set point: the tuning
        conditions of ``chapter`` are theorems on regulation (a constant ``qd``)."""
        if not self.regulation:
            raise PelicanError(
                f"{type(self).__name__}.tuning() checks the conditions of chapter {chapter}, "
                "which are for regulation (a constant qd); this controller follows a "
                "time-varying desired motion, of which they prove nothing"
            )

    #: The controller's law, written once in :mod:`pelican_pin._laws`.
    law: Callable[..., tuple[Any, Any]]

    def evaluate(
        self, t: float, q: np.ndarray, dq: np.ndarray, z: np.ndarray | None = None
    ) -> np.ndarray:
        qd, dqd, ddqd = self._desired(t)
        e, de = full(qd, q.shape) - q, full(dqd, dq.shape) - dq
        m = self._model_terms(q, dq, qd, dqd)
        zs = _NONE if z is None else _pair(z)
        u1, u2 = self.law(self._gains, _pair(e), _pair(de), _pair(ddqd), zs, m, _NONE)
        out = np.empty((*np.shape(u1), 2))  # the batch of every input the law broadcast
        out[..., 0], out[..., 1] = u1, u2
        return out

    def _model_terms(
        self, q: np.ndarray, dq: np.ndarray, qd: np.ndarray, dqd: np.ndarray
    ) -> laws.Terms:
        """The model terms the law reads, from the face (none for PD and PID)."""
        return _NO_TERMS

    def __repr__(self) -> str:
        ki = getattr(self, "ki", None)
        gains = f"kp={self.kp.tolist()}, kv={self.kv.tolist()}"
        gains += "" if ki is None else f", ki={ki.tolist()}"
        goal = "regulation" if self.regulation else "tracking"
        return f"{type(self).__name__}({gains}, {goal})"


class PD(_PDBase):
    """PD control (chapter 6): ``τ = Kp q̃ + Kv q̃̇``, no model terms.

    Under gravity the arm does not reach ``qd``: it settles where ``Kp q̃ = g(q)``, a unique
    equilibrium when ``λmin(Kp) > kg`` (:func:`pelican_pin.control.tuning.pd_tuning`).
    """

    name = "pd"
    law = staticmethod(laws.pd)  # the same law, compiled in simulations

    def __init__(self, kp: ArrayLike, kv: ArrayLike, qd: Goal, *, face: FaceLike = None) -> None:
        super().__init__(kp, kv, qd, face=face)

    def tuning(self, *, params: PelicanParams | None = None, tight: bool = False) -> TuningCheck:
        """The chapter 6 condition ``λmin(Kp) > kg`` (unique equilibrium) for ``params``' arm
        (None: the controller's face's). Regulation only (a constant ``qd``)."""
        self._regulating(6)
        return pd_tuning(
            self.kp, params=self.face.params if params is None else params, tight=tight
        )


class PDGravity(_PDBase):
    """PD with gravity compensation (chapter 7): ``τ = Kp q̃ + Kv q̃̇ + g(q)``.

    For a constant ``qd`` and symmetric positive definite ``Kp``, ``Kv`` the origin is
    globally asymptotically stable: ``V = ½ q̇ᵀ M q̇ + ½ q̃ᵀ Kp q̃`` has ``V̇ = -q̇ᵀ Kv q̇``.
    """

    name = "pd-gravity"
    law = staticmethod(laws.pd_gravity)  # the same law, compiled in simulations

    def __init__(self, kp: ArrayLike, kv: ArrayLike, qd: Goal, *, face: FaceLike = None) -> None:
        super().__init__(kp, kv, qd, face=face)
        self._gravity = self.face.gravity

    def _model_terms(
        self, q: np.ndarray, dq: np.ndarray, qd: np.ndarray, dqd: np.ndarray
    ) -> laws.Terms:
        return _terms(g=self._gravity(q))

    def lyapunov(self, t: float, q: ArrayLike, dq: ArrayLike) -> np.ndarray:
        """``V = ½ q̇ᵀ M(q) q̇ + ½ q̃ᵀ Kp q̃`` (chapter 7), shape (...)."""
        qa, dqa = broadcast_vectors({"q": q, "dq": dq})
        e = self._desired(check_time(t))[0] - qa
        m = self.face.inertia(qa)
        kinetic = 0.5 * np.einsum("...i,...ij,...j->...", dqa, m, dqa)
        return kinetic + 0.5 * np.einsum("...i,ij,...j->...", e, self.kp, e)


class PDDesiredGravity(_PDBase):
    """PD with desired gravity compensation (chapter 8): ``τ = Kp q̃ + Kv q̃̇ + g(qd)``.

    ``q = qd`` is an equilibrium; it is unique and globally asymptotically stable when
    ``λmin(Kp) > kg`` (:func:`pelican_pin.control.tuning.pd_desired_gravity_tuning`). The feedforward
    needs no measurement, so it can be computed off line.
    """

    name = "pd-desired-gravity"
    law = staticmethod(laws.pd_desired_gravity)  # the same law, compiled in simulations

    def __init__(self, kp: ArrayLike, kv: ArrayLike, qd: Goal, *, face: FaceLike = None) -> None:
        super().__init__(kp, kv, qd, face=face)
        self._gravity = self.face.gravity

    def _model_terms(
        self, q: np.ndarray, dq: np.ndarray, qd: np.ndarray, dqd: np.ndarray
    ) -> laws.Terms:
        return _terms(gd=self._gravity(qd))

    def tuning(self, *, params: PelicanParams | None = None, tight: bool = False) -> TuningCheck:
        """The chapter 8 condition ``λmin(Kp) > kg`` for ``params``' arm (None: the face's).
        Regulation only (a constant ``qd``)."""
        self._regulating(8)
        return pd_desired_gravity_tuning(
            self.kp, params=self.face.params if params is None else params, tight=tight
        )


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

    def __init__(
        self, kp: ArrayLike, kv: ArrayLike, ki: ArrayLike, qd: Goal, *, face: FaceLike = None
    ) -> None:
        super().__init__(kp, kv, qd, face=face)
        self.ki = gain_matrix("ki", ki)
        self.gains = gain_vector(self.kp, self.kv, self.ki)
        self._gains = tuple(self.gains.tolist())

    def state_derivative(
        self, t: float, q: np.ndarray, dq: np.ndarray, z: np.ndarray | None
    ) -> np.ndarray:
        return self._desired(t)[0] - q

    def tuning(self, *, params: PelicanParams | None = None, tight: bool = False) -> PIDTuning:
        """The chapter 9 conditions (:func:`pelican_pin.control.tuning.pid_tuning`) for
        ``params``' arm (None: the controller's face's). Regulation only (a constant ``qd``)."""
        self._regulating(9)
        p = self.face.params if params is None else params
        return pid_tuning(self.kp, self.kv, self.ki, params=p, tight=tight)


# --- tracking -----------------------------------------------------------------------------------


class PDPlus(_PDBase):
    """PD+ control (chapter 11): ``τ = Kp q̃ + Kv q̃̇ + M(q) q̈d + C(q, q̇) q̇d + g(q)``.

    With symmetric positive definite gains the tracking error goes to zero for any smooth
    ``qd(t)`` (the Christoffel ``C`` makes ``Ṁ - 2C`` skew-symmetric, which the proof uses).
    ``qd`` defaults to the reference trajectory (5.7).
    """

    name = "pd-plus"
    law = staticmethod(laws.pd_plus)  # the same law, compiled in simulations

    def __init__(
        self, kp: ArrayLike, kv: ArrayLike, qd: Goal = None, *, face: FaceLike = None
    ) -> None:
        super().__init__(kp, kv, qd, face=face)
        self._inertia, self._coriolis, self._gravity = (
            self.face.inertia,
            self.face.coriolis,
            self.face.gravity,
        )

    def _model_terms(
        self, q: np.ndarray, dq: np.ndarray, qd: np.ndarray, dqd: np.ndarray
    ) -> laws.Terms:
        c = self._coriolis(q, dq)
        return _terms(M=self._inertia(q), Cdqd=bmv(c, dqd), g=self._gravity(q))


class ComputedTorque(_PDBase):
    """Computed torque (chapter 10): ``τ = M(q)(q̈d + Kv q̃̇ + Kp q̃) + C(q, q̇) q̇ + g(q)``.

    With an exact model the closed loop is linear and decoupled, ``q̃̈ + Kv q̃̇ + Kp q̃ = 0``,
    exponentially stable for positive definite gains. ``qd`` defaults to (5.7).
    """

    name = "computed-torque"
    law = staticmethod(laws.computed_torque)  # the same law, compiled in simulations

    def __init__(
        self, kp: ArrayLike, kv: ArrayLike, qd: Goal = None, *, face: FaceLike = None
    ) -> None:
        super().__init__(kp, kv, qd, face=face)
        self._inertia, self._nle = self.face.inertia, self.face.nonlinear_effects

    def _model_terms(
        self, q: np.ndarray, dq: np.ndarray, qd: np.ndarray, dqd: np.ndarray
    ) -> laws.Terms:
        return _terms(M=self._inertia(q), n=self._nle(q, dq))
