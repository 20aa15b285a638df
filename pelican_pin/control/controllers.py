"""The book's controllers of chapters 6-11, on the protocol of :mod:`pelican_pin.control.base`.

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
from .._validate import broadcast_vectors
from ..errors import PelicanError
from ..face import FaceLike, as_face
from ..params import PELICAN, PelicanParams
from .base import Controller, _broadcast
from .gains import Desired, bmv, check_time, desired_motion, full, gain_matrix
from .tuning import PIDTuning, TuningCheck, pd_desired_gravity_tuning, pd_tuning, pid_tuning

__all__ = ["PD", "PID", "ComputedTorque", "PDDesiredGravity", "PDGravity", "PDPlus"]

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


def gain_vector(kp: np.ndarray, kv: np.ndarray, ki: np.ndarray | None = None) -> np.ndarray:
    """The 12 gains a law reads, ``(Kp11, Kp12, Kp21, Kp22, Kv11, ..., Ki22)`` (read-only)."""
    gains = np.zeros(12)
    for j, k in enumerate((kp, kv, ki)):
        if k is not None:
            gains[4 * j : 4 * j + 4] = k.reshape(4)
    gains.flags.writeable = False
    return gains


# --- regulators ---------------------------------------------------------------------------------


class _PDBase(Controller):
    _fixed = ("kp", "kv", "ki", "face", "regulation", "gains", "_gains", "_desired",
              "_gravity", "_inertia", "_coriolis", "_nle")  # fmt: skip
    #: Whether ``qd=None`` means the reference trajectory (5.7) (the tracking controllers);
    #: a regulator needs its ``qd``.
    _tracks = False

    def __init__(
        self,
        kp: ArrayLike,
        kv: ArrayLike,
        qd: Goal,
        *,
        face: FaceLike = None,
        ki: ArrayLike | None = None,
    ) -> None:
        self.kp = gain_matrix("kp", kp)
        self.kv = gain_matrix("kv", kv)
        if qd is None and not self._tracks:
            raise PelicanError(
                f"{type(self).__name__} needs its desired position qd: a set point (two "
                "numbers, or a batch (..., 2)), a callable t -> (qd, dqd, ddqd), or "
                "pelican_pin.trajectory.reference to follow (5.7)"
            )
        self._desired, self.regulation = desired_motion(qd)
        self.face = as_face(face)
        if ki is not None:
            self.ki = gain_matrix("ki", ki)
        self.gains = gain_vector(self.kp, self.kv, None if ki is None else self.ki)
        self._gains = tuple(self.gains.tolist())  # floats: quicker to index than the array

    def desired(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._desired(check_time(t))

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
        return f"{type(self).__name__}({gains}, {goal}{_model_note(self)})"


def _model_note(law: object) -> str:
    """``", model m2 = 3 (Table 5.1: 2.0458)"`` for a law whose model is not Table 5.1's: a
    saved run's ``controller`` then says which arm the law compensated."""
    face = getattr(law, "face", None)
    if face is None or face.params == PELICAN:
        return ""
    return f", model {face.params.changes()}"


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
        qd = self._desired(check_time(t))[0]
        _broadcast("the desired motion qd", qd.shape[:-1], qa.shape[:-1])
        e = qd - qa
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
        super().__init__(kp, kv, qd, face=face, ki=ki)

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
    _tracks = True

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
    _tracks = True

    def __init__(
        self, kp: ArrayLike, kv: ArrayLike, qd: Goal = None, *, face: FaceLike = None
    ) -> None:
        super().__init__(kp, kv, qd, face=face)
        self._inertia, self._nle = self.face.inertia, self.face.nonlinear_effects

    def _model_terms(
        self, q: np.ndarray, dq: np.ndarray, qd: np.ndarray, dqd: np.ndarray
    ) -> laws.Terms:
        return _terms(M=self._inertia(q), n=self._nle(q, dq))
