"""The controllers by name (the command line's ``--controller``), with default gains."""

from __future__ import annotations

from collections.abc import Callable

from numpy.typing import ArrayLike

from .._names import did_you_mean
from ..errors import PelicanError
from ..face import FaceLike
from .controllers import (
    PD,
    PID,
    ComputedTorque,
    Controller,
    Goal,
    Passive,
    PDDesiredGravity,
    PDGravity,
    PDPlus,
)

__all__ = ["CONTROLLERS", "DEFAULT_GAINS", "make_controller"]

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


def controller_entry(name: object) -> tuple[type[Controller], bool]:
    """``CONTROLLERS[name]``, or the :class:`PelicanError` naming the known controllers."""
    if not isinstance(name, str):  # (a list or a dict is not hashable: no lookup)
        raise PelicanError(
            f"the controller name must be a string, got {type(name).__name__} {name!r}; "
            f"known controllers: {', '.join(CONTROLLERS)}"
        )
    if name not in CONTROLLERS:
        raise PelicanError(
            f"unknown controller {name!r}{did_you_mean(name, CONTROLLERS)}; "
            f"known controllers: {', '.join(CONTROLLERS)}"
        )
    return CONTROLLERS[name]


def make_controller(
    name: str,
    *,
    kp: ArrayLike | None = None,
    kv: ArrayLike | None = None,
    ki: ArrayLike | None = None,
    qd: Goal = None,
    face: FaceLike = None,
) -> Controller:
    """A controller by name (see :data:`CONTROLLERS`), with :data:`DEFAULT_GAINS` for gains
    left out. ``qd`` None means the reference (5.7) for every controller but ``passive``.
    """
    cls, _ = controller_entry(name)
    if cls is Passive:
        given = [k for k, v in (("kp", kp), ("kv", kv), ("ki", ki)) if v is not None]
        if given:  # (a desired motion is accepted and unused, as for every name)
            raise PelicanError(
                f"controller 'passive' takes no {given[0]} gain (it applies no torque)"
            )
        return Passive()
    gains: dict[str, ArrayLike] = dict(DEFAULT_GAINS[name])
    for key, value in (("kp", kp), ("kv", kv), ("ki", ki)):
        if value is not None:
            if key not in gains:
                raise PelicanError(f"controller {name!r} takes no {key} gain")
            gains[key] = value
    if cls is PID:
        return PID(gains["kp"], gains["kv"], gains["ki"], qd, face=face)
    make: Callable[..., Controller] = cls  # the others take (kp, kv, qd, face)
    return make(gains["kp"], gains["kv"], qd, face=face)
