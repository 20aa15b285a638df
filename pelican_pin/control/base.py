"""The controller protocol ``τ = u(t, q, q̇[, z])``: its checks, its composition and the fixed laws.

:class:`Controller` checks what it is given and what it returns; ``a + b`` is a :class:`Sum`;
a plain function is a :class:`FunctionController`; :class:`Passive` (``τ = 0``) and
:class:`GravityCompensation` (``τ = g(q)``) are the laws of the state alone. The book's
controllers of chapters 6-11 are in :mod:`pelican_pin.control.controllers`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._frozen import unpickle_frozen
from .._validate import as_vectors, broadcast_vectors
from ..errors import PelicanError
from ..face import FaceLike, as_face
from . import gains as checks
from .gains import check_time

__all__ = [
    "Controller",
    "FunctionController",
    "GravityCompensation",
    "Passive",
    "Sum",
    "as_controller",
]


def _broadcast(what: str, batch: tuple[int, ...], q_batch: tuple[int, ...]) -> tuple[int, ...]:
    """The common batch shape of ``what`` and of the state, or a :class:`PelicanError`."""
    try:
        return np.broadcast_shapes(batch, q_batch)
    except ValueError:
        raise PelicanError(
            f"batch shapes do not match: {what} has batch {batch}, q and dq {q_batch}; "
            "they must broadcast together"
        ) from None


class _Built(type):
    """Marks a controller built once its outermost ``__init__`` has returned (a subclass may
    set any attribute while it is being built; :attr:`Controller._fixed` ones not after)."""

    def __call__(cls, *args: Any, **kwargs: Any) -> Any:
        obj = super().__call__(*args, **kwargs)
        object.__setattr__(obj, "_built", True)
        return obj


class Controller(metaclass=_Built):
    """Base of the controllers: ``u(t, q, dq[, z]) -> τ`` of shape (..., 2).

    Subclasses implement :meth:`evaluate` (no input checks; ``simulate`` calls it in its loop)
    and, when ``state_dim > 0``, :meth:`state_derivative`. Calling the controller checks the
    inputs, then the torques: finite, of shape ``batch + (2,)`` (``q``, ``dq``, ``z`` and ``qd``
    broadcast; one pair is broadcast to the batch), else a :class:`PelicanError` naming the
    controller. ``a + b`` adds two controllers' torques (their states concatenated).
    """

    state_dim: int = 0
    name: str = "controller"
    #: Attributes fixed once the controller is built: its law reads copies made then.
    _fixed: tuple[str, ...] = ()

    def __setattr__(self, name: str, value: Any) -> None:
        if name in self._fixed and self.__dict__.get("_built", False):
            raise self._fixed_error(name)
        object.__setattr__(self, name, value)

    def __delattr__(self, name: str) -> None:
        if name in self._fixed and self.__dict__.get("_built", False):
            raise self._fixed_error(name)
        object.__delattr__(self, name)

    def _fixed_error(self, name: str) -> PelicanError:
        kind = type(self).__name__
        return PelicanError(
            f"{kind}.{name} is fixed once the controller is built (its law reads copies made "
            f"then): build a new {kind} with the {name} you want"
        )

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
        """``(qd, q̇d, q̈d)`` at ``t`` when the controller has a desired motion, else None.
        The book's controllers return read-only arrays (a set point's, and (5.7)'s, which they
        keep): copy one to change it."""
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
    from .registry import CONTROLLERS

    if isinstance(u, type):  # (a class is callable: PD(t, q, dq) would build a PD of kp = t)
        names = [n for n, (cls, _) in CONTROLLERS.items() if cls is u]
        default = f"make_controller({names[0]!r})" if names else "make_controller(name)"
        raise PelicanError(
            f"a controller must be an instance, got the class {u.__name__}: build one with "
            f"its gains, {u.__name__}(...), or with the default gains, "
            f"pelican_pin.control.{default}"
        )
    if callable(u):
        return FunctionController(u)

    hint = (
        f"; build one by name with pelican_pin.control.make_controller({u!r})"
        if isinstance(u, str) and u in CONTROLLERS
        else f"; known controllers (pelican_pin.control.make_controller): {sorted(CONTROLLERS)}"
    )
    raise PelicanError(
        "a controller must be a Controller or a callable u(t, q, dq) -> tau, got "
        f"{type(u).__name__} {u!r}"[:200]
        + hint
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
    _fixed = ("face", "_gravity")

    def __init__(self, face: FaceLike = None) -> None:
        self.face = as_face(face)
        self._gravity = self.face.gravity

    def evaluate(
        self, t: float, q: np.ndarray, dq: np.ndarray, z: np.ndarray | None = None
    ) -> np.ndarray:
        return self._gravity(q)

    def __repr__(self) -> str:
        return f"GravityCompensation(face={self.face!r})"
