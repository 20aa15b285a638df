"""The controllers by name (the command line's ``--controller``), with default gains."""

from __future__ import annotations

import math
from collections.abc import Callable

from numpy.typing import ArrayLike

from .._names import did_you_mean
from ..errors import PelicanError
from ..face import FaceLike, as_face
from .base import Controller, GravityCompensation, Passive
from .controllers import PD, PID, ComputedTorque, Goal, PDDesiredGravity, PDGravity, PDPlus

__all__ = [
    "CONTROLLERS", "DEFAULT_GAINS", "DEFAULT_SET_POINT", "make_controller", "takes_motion",
]  # fmt: skip

#: Gains used when a name is built without them: Kp = diag(30, 30) N m/rad satisfies
#: λmin(Kp) > kg = 23.94 (Table 5.2); the computed-torque gains place the closed-loop poles
#: of ``ë + Kv ė + Kp e = 0`` at -10 rad/s (critically damped). The PID's are the book's
#: example gains: they do not meet chapter 9's Kv condition (sufficient only; it asks for
#: λmin(Kv) > 782 with Table 5.2, 67 with the tight constants), and the run converges.
DEFAULT_GAINS: dict[str, dict[str, tuple[float, float]]] = {
    "pd": {"kp": (30.0, 30.0), "kv": (7.0, 3.0)},
    "pd-gravity": {"kp": (30.0, 30.0), "kv": (7.0, 3.0)},
    "pd-desired-gravity": {"kp": (30.0, 30.0), "kv": (7.0, 3.0)},
    "pid": {"kp": (30.0, 30.0), "kv": (7.0, 3.0), "ki": (70.0, 100.0)},
    "pd-plus": {"kp": (30.0, 30.0), "kv": (7.0, 3.0)},
    "computed-torque": {"kp": (100.0, 100.0), "kv": (20.0, 20.0)},
    "passive": {},
    "gravity": {},
}

#: The set point of a regulator built without ``qd`` (rad), as on the command line: the
#: book's regulation examples' (π/10, π/30).
DEFAULT_SET_POINT: tuple[float, float] = (math.pi / 10, math.pi / 30)

#: Controllers by name: ``name -> (class, needs a set point)``; a regulator (True) built
#: without ``qd`` goes to :data:`DEFAULT_SET_POINT`, the others follow (5.7).
CONTROLLERS: dict[str, tuple[type[Controller], bool]] = {
    "passive": (Passive, False),
    "pd": (PD, True),
    "pd-gravity": (PDGravity, True),
    "pd-desired-gravity": (PDDesiredGravity, True),
    "pid": (PID, True),
    "pd-plus": (PDPlus, False),
    "computed-torque": (ComputedTorque, False),
    "gravity": (GravityCompensation, False),
}

#: The laws of the state alone, with what they apply: no gains, no desired motion.
_FIXED: dict[type[Controller], str] = {
    Passive: "it applies no torque",
    GravityCompensation: "it applies the model's gravity g(q) only",
}


def takes_motion(name: str) -> bool:
    """Whether the controller ``name`` follows a desired motion (every name but the fixed laws
    ``passive`` and ``gravity``)."""
    return controller_entry(name)[0] not in _FIXED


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
    left out. ``qd`` None: the regulators go to :data:`DEFAULT_SET_POINT`, ``pd-plus`` and
    ``computed-torque`` follow the reference (5.7), as on the command line; ``passive`` and
    ``gravity`` take neither gains nor ``qd``.
    """
    cls, needs_set_point = controller_entry(name)
    if cls in _FIXED:
        given = [k for k, v in (("kp", kp), ("kv", kv), ("ki", ki), ("qd", qd)) if v is not None]
        if given:
            what = "desired motion qd" if given[0] == "qd" else f"{given[0]} gain"
            raise PelicanError(f"controller {name!r} takes no {what} ({_FIXED[cls]})")
        if cls is Passive:
            as_face(face)  # (unused, but a misspelt face is refused as for every name)
            return Passive()
        return GravityCompensation(face=face)
    if qd is None and needs_set_point:
        qd = DEFAULT_SET_POINT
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
