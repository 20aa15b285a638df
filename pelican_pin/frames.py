"""The world ⇄ book frame: Pinocchio's ``world`` and the book's ``base_link`` (Fig. 5.2).

The URDF hangs ``base_link`` (the book frame) below ``world`` by a fixed joint rotated +π/2
about world ``x``, with no translation. So book ``x`` is world ``x``, book ``y`` (up) is world
``z``, and book ``z`` (the joint axes, out of the picture) is world ``-y``: the arm moves in the
world ``x``–``z`` plane, and a planar angular rate ``ω`` (counter-clockwise in the book) is the
world rate ``-ω_y``.

Everything here is plain numpy on batches: points ``(..., 2)`` or ``(..., 3)``, planar
velocities ``(..., 2)`` (``ẋ, ẏ``) or ``(..., 3)`` (``ẋ, ẏ, ω``), and Jacobians whose columns are
such velocities, ``(..., 2 | 3, n)``. World velocities and Jacobians are Pinocchio's
``LOCAL_WORLD_ALIGNED`` ones (the frame origin's velocity in world axes), linear part first:
``(..., 3)`` linear or ``(..., 6)`` ``[v; ω]``. From world to book, the components normal to the
plane (world ``v_y``, ``ω_x``, ``ω_z``) are dropped: for the Pelican they are zero.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._validate import as_float_array
from .errors import PelicanError

__all__ = [
    "P_WORLD_BASE",
    "R_WORLD_BASE",
    "T_WORLD_BASE",
    "jacobian_book_to_world",
    "jacobian_world_to_book",
    "points_book_to_world",
    "points_world_to_book",
    "velocity_book_to_world",
    "velocity_world_to_book",
]


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


#: Rotation of ``base_link`` in ``world`` (+π/2 about world x): ``p_world = R @ p_book``.
R_WORLD_BASE = _frozen(np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]))
#: Position of ``base_link`` (the shoulder axis) in ``world``, m.
P_WORLD_BASE = _frozen(np.zeros(3))
#: The placement of ``base_link`` in ``world`` as a 4×4 homogeneous matrix: Pinocchio's
#: ``data.oMf[model.getFrameId("base_link")].homogeneous`` for every model this package builds.
T_WORLD_BASE = _frozen(np.block([[R_WORLD_BASE, P_WORLD_BASE[:, None]], [np.zeros((1, 3)), 1.0]]))


def _last_axis(name: str, value: Any, sizes: tuple[int, ...], what: str) -> np.ndarray:
    arr = as_float_array(name, value)
    if arr.ndim == 0 or arr.shape[-1] not in sizes:
        raise PelicanError(f"{name} must have shape {what}, got shape {arr.shape}")
    return arr


def points_book_to_world(p: Any) -> np.ndarray:
    """Book points ``(..., 2)`` (in the plane) or ``(..., 3)`` -> world points ``(..., 3)``, m."""
    p = _last_axis("p", p, (2, 3), "(..., 2) [x, y] or (..., 3) [x, y, z] in the book frame")
    if p.shape[-1] == 2:
        p = np.concatenate([p, np.zeros((*p.shape[:-1], 1))], axis=-1)
    return p @ R_WORLD_BASE.T + P_WORLD_BASE


def points_world_to_book(p: Any, *, planar: bool = False) -> np.ndarray:
    """World points ``(..., 3)`` -> book points ``(..., 3)``, or ``(..., 2)`` [x, y] if ``planar``."""
    p = _last_axis("p", p, (3,), "(..., 3) [x, y, z] in the world frame")
    if not isinstance(planar, (bool, np.bool_)):
        raise PelicanError(f"planar must be True or False, got {planar!r}")
    book = (p - P_WORLD_BASE) @ R_WORLD_BASE
    return book[..., :2] if planar else book


def velocity_book_to_world(v: Any) -> np.ndarray:
    """Planar book velocity -> world velocity (Pinocchio's ``LOCAL_WORLD_ALIGNED``).

    ``(..., 2)`` ``[ẋ, ẏ]`` gives the linear velocity ``(..., 3)``; ``(..., 3)`` ``[ẋ, ẏ, ω]``
    gives ``(..., 6)`` ``[v; ω]`` with ``v = (ẋ, 0, ẏ)`` and ``ω = (0, -ω, 0)``.
    """
    v = _last_axis("v", v, (2, 3), "(..., 2) [ẋ, ẏ] or (..., 3) [ẋ, ẏ, ω] in the book frame")
    zero = np.zeros(v.shape[:-1])
    linear = [v[..., 0], zero, v[..., 1]]
    if v.shape[-1] == 2:
        return np.stack(linear, axis=-1)
    return np.stack([*linear, zero, -v[..., 2], zero], axis=-1)


def velocity_world_to_book(v: Any) -> np.ndarray:
    """World velocity ``(..., 3)`` linear or ``(..., 6)`` ``[v; ω]`` -> planar book velocity.

    Gives ``(..., 2)`` ``[ẋ, ẏ] = [v_x, v_z]``, or ``(..., 3)`` with ``ω = -ω_y`` appended.
    """
    v = _last_axis("v", v, (3, 6), "(..., 3) linear or (..., 6) [v; ω] in the world frame")
    planar = [v[..., 0], v[..., 2]]
    if v.shape[-1] == 6:
        planar.append(-v[..., 4])
    return np.stack(planar, axis=-1)


def _columns(name: str, J: Any, rows: tuple[int, ...], what: str) -> np.ndarray:
    J = as_float_array(name, J)
    if J.ndim < 2 or J.shape[-2] not in rows:
        raise PelicanError(f"{name} must have shape {what}, got shape {J.shape}")
    return np.swapaxes(J, -1, -2)


def jacobian_book_to_world(J: Any) -> np.ndarray:
    """Planar book Jacobian ``(..., 2, n)`` or ``(..., 3, n)`` (rows ``ẋ, ẏ[, ω]``) -> world.

    Gives ``(..., 3, n)`` (linear rows) or ``(..., 6, n)``: what
    ``pinocchio.computeFrameJacobian(..., pinocchio.LOCAL_WORLD_ALIGNED)`` returns.
    """
    cols = _columns("J", J, (2, 3), "(..., 2, n) or (..., 3, n): rows ẋ, ẏ[, ω] (book)")
    return np.swapaxes(velocity_book_to_world(cols), -1, -2)


def jacobian_world_to_book(J: Any) -> np.ndarray:
    """World Jacobian ``(..., 3, n)`` or ``(..., 6, n)`` (``LOCAL_WORLD_ALIGNED``) -> book.

    Gives the planar ``(..., 2, n)`` (rows ``ẋ, ẏ``) or ``(..., 3, n)`` (rows ``ẋ, ẏ, ω``).
    """
    cols = _columns("J", J, (3, 6), "(..., 3, n) linear rows or (..., 6, n) (world)")
    return np.swapaxes(velocity_world_to_book(cols), -1, -2)
