"""Where the camera looks and from how far: face-on (Fig. 5.2), framing the arm tightly.

Two framings (:data:`FRAMINGS`): ``"workspace"`` fits the whole disc the arm can reach, centred
on the shoulder, through meshcat's own lens (:data:`FIELD_OF_VIEW`); ``"fit"`` fits what is
drawn (the shapes at some poses, the frame triads, the tip's path), centred on it, through the
narrower :data:`FIT_FIELD_OF_VIEW`. Points are in the book frame (``x`` right, ``y`` up, ``z``
towards the camera); a point nearer the camera looks larger, so depth enters the distance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import frames as _frames
from .._validate import positive
from ..errors import PelicanError

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = [
    "DEFAULT_DISTANCE",
    "FIELD_OF_VIEW",
    "FIT_FIELD_OF_VIEW",
    "FRAME_AXIS",
    "FRAMINGS",
    "MARGIN",
    "MAX_ASPECT",
    "Camera",
    "attached_points",
    "check_aspect",
    "check_framing",
    "drawn_points",
    "fit_camera",
    "workspace_camera",
]

#: meshcat's camera: a perspective camera with this vertical field of view, degrees (the
#: ``"workspace"`` framing keeps it).
FIELD_OF_VIEW = 75.0
#: The narrower lens of the ``"fit"`` framing, degrees: from farther away the arm looks nearly
#: flat, as in the book's Fig. 5.2, instead of showing the sides of its motor housings.
FIT_FIELD_OF_VIEW = 30.0
#: Air left around what the camera frames, as a fraction of the picture's half-size.
MARGIN = 0.05
#: How the camera frames the arm: the whole reachable disc about the shoulder, or what is drawn.
FRAMINGS = ("workspace", "fit")
#: Camera distance from the book plane of the ``"workspace"`` framing of Table 5.1's arm (in a
#: picture at least as wide as tall), m: the disc the tip ball sweeps (r = 0.535 m) spans the
#: picture's height, with :data:`MARGIN` and the perspective of the parts nearer the camera.
DEFAULT_DISTANCE = 0.737
#: Length of the frame triads drawn by the viewer, m.
FRAME_AXIS = 0.1


@dataclass(frozen=True)
class Camera:
    """A face-on camera (Fig. 5.2): the book-plane point ``center`` (x, y) it looks at, its
    ``distance`` in front of the book plane, m, and its vertical field of view ``fov``, deg."""

    center: tuple[float, float]
    distance: float
    fov: float = FIELD_OF_VIEW

    @property
    def half_height(self) -> float:
        """Half the height of the picture, measured in the book plane, m."""
        return self.distance * math.tan(math.radians(self.fov / 2))


def check_framing(value: Any) -> str:
    """``value`` if it is one of :data:`FRAMINGS`, else :class:`PelicanError`."""
    if value not in FRAMINGS:
        raise PelicanError(
            f"framing must be one of {', '.join(map(repr, FRAMINGS))}, got {value!r}"
        )
    return str(value)


#: The widest (and, inverted, the tallest) picture framed: width / height within 1/100..100.
MAX_ASPECT = 100.0


def check_aspect(aspect: Any) -> float:
    """``aspect`` (width / height) checked: a number from 1/:data:`MAX_ASPECT` to
    :data:`MAX_ASPECT` (1e-200 put the camera 1e200 m away; 1e-320 overflowed)."""
    value = positive("aspect", aspect)
    if not 1.0 / MAX_ASPECT <= value <= MAX_ASPECT:
        raise PelicanError(
            f"aspect must be a picture's width / height, from 1/{MAX_ASPECT:g} to "
            f"{MAX_ASPECT:g}, got {aspect!r}"
        )
    return value


def _usable_tan(aspect: float, fov: float) -> tuple[float, float]:
    """tan of the half-angles (vertical, horizontal) left for the subject after the margin."""
    tan = math.tan(math.radians(fov / 2)) / (1.0 + MARGIN)
    return tan, tan * aspect


def _round_up(distance: float) -> float:
    return math.ceil(distance * 1000.0 - 1e-6) / 1000.0  # to the millimetre, never nearer


def _shape_points(shape: Any) -> np.ndarray:
    """Points on a coal shape, in its own frame, whose extent is the shape's (to 0.5 %)."""
    ring = np.linspace(0.0, 2.0 * np.pi, 32, endpoint=False)
    c, s, z = np.cos(ring), np.sin(ring), np.zeros_like(ring)
    kind = type(shape).__name__
    if kind == "Sphere":
        r = shape.radius
        return r * np.concatenate([np.stack(v, -1) for v in ((c, s, z), (c, z, s), (z, c, s))])
    if kind == "Cylinder":
        r, h = shape.radius, shape.halfLength
        return np.concatenate([np.stack([r * c, r * s, z + e], -1) for e in (-h, h)])
    if kind == "Box":
        lo, hi = -np.asarray(shape.halfSide), np.asarray(shape.halfSide)
    else:
        shape.computeLocalAABB()
        lo, hi = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
    corners = np.array(np.meshgrid([0, 1], [0, 1], [0, 1])).reshape(3, -1).T
    return lo + corners * (hi - lo)


def attached_points(
    model: pin.Model, geometry: pin.GeometryModel, frame_ids: list[int] | None
) -> dict[int, np.ndarray]:
    """Joint id -> (K, 3) points, in that joint's frame, bounding what is drawn on it: the
    shapes of ``geometry`` and, with ``frame_ids``, the triads of those frames."""
    found: dict[int, list[np.ndarray]] = {}
    for g in geometry.geometryObjects:
        m = g.placement
        found.setdefault(g.parentJoint, []).append(
            _shape_points(g.geometry) @ m.rotation.T + m.translation
        )
    for fid in frame_ids or ():
        frame = model.frames[fid]
        m = frame.placement
        triad = np.vstack([np.zeros(3), FRAME_AXIS * np.eye(3)])
        found.setdefault(frame.parentJoint, []).append(triad @ m.rotation.T + m.translation)
    return {j: np.concatenate(v) for j, v in found.items()}


def drawn_points(
    model: pin.Model,
    attached: dict[int, np.ndarray],
    poses: np.ndarray,
    aspect: float | None = None,
) -> np.ndarray:
    """Book-frame points (M, 3) of everything drawn, at each of the poses (N, 2).

    Each pose places every joint (``forwardKinematics``), not only the tip, so the loop over
    poses is here rather than in :mod:`pelican_pin.pin_face`. With ``aspect``, only the points
    :func:`fit_camera` can find extreme at that aspect, 8 per block of poses: its box is the
    extremes of ``x`` and ``y``, and its distance the largest of ``z ± x / tan_h`` and ``z ± y /
    tan_v`` less the centre's term, so the result is exact for any number of poses in bounded
    memory.
    """
    import pinocchio as pin

    data = model.createData()
    joints = list(attached)
    tan_v, tan_h = _usable_tan(aspect, FIT_FIELD_OF_VIEW) if aspect is not None else (1.0, 1.0)
    out = []
    for start in range(0, len(poses), _BLOCK):
        block = poses[start : start + _BLOCK]
        rot = np.empty((len(block), len(joints), 3, 3))
        shift = np.empty((len(block), len(joints), 3))
        for i, q in enumerate(block):
            pin.forwardKinematics(model, data, q)
            for k, j in enumerate(joints):
                rot[i, k], shift[i, k] = data.oMi[j].rotation, data.oMi[j].translation
        world = np.concatenate(
            [(rot[:, k] @ attached[j].T).transpose(0, 2, 1) + shift[:, k, None]
             for k, j in enumerate(joints)], axis=1,
        ).reshape(-1, 3)  # fmt: skip
        book = _frames.points_world_to_book(world)
        if aspect is not None:
            x, y, z = book.T
            keys = (x, -x, y, -y, z + x / tan_h, z - x / tan_h, z + y / tan_v, z - y / tan_v)
            book = book[[int(np.argmax(v)) for v in keys]]
        out.append(book)
    return np.concatenate(out)


#: Poses placed at once by :func:`drawn_points` (their points: about 6 MB).
_BLOCK = 1024


def fit_camera(points: np.ndarray, aspect: float) -> Camera:
    """The nearest face-on camera that shows every book point (M, 3), centred on their box."""
    tan_v, tan_h = _usable_tan(aspect, FIT_FIELD_OF_VIEW)
    lo, hi = points[:, :2].min(0), points[:, :2].max(0)
    center = (lo + hi) / 2.0
    off = np.abs(points[:, :2] - center)
    depth = points[:, 2]  # towards the camera: nearer parts look larger
    distance = float(np.max(np.maximum(depth + off[:, 1] / tan_v, depth + off[:, 0] / tan_h)))
    return Camera((float(center[0]), float(center[1])), _round_up(distance), FIT_FIELD_OF_VIEW)


def workspace_camera(model: pin.Model, attached: dict[int, np.ndarray], aspect: float) -> Camera:
    """The nearest camera centred on the shoulder that shows the arm in every pose.

    A point carried by joint ``j`` reaches at most ``reach[j]`` (the summed lengths of the
    links before ``j``: the arm stretched out) plus its distance from the joint's axis.
    """
    import pinocchio as pin

    data = model.createData()
    pin.forwardKinematics(model, data, np.zeros(model.nq))
    origins = _frames.points_world_to_book(np.array([m.translation for m in data.oMi]))
    reach = np.zeros(model.njoints)
    for j in range(1, model.njoints):
        parent = model.parents[j]
        reach[j] = reach[parent] + np.hypot(*(origins[j, :2] - origins[parent, :2]))
    tan = min(_usable_tan(aspect, FIELD_OF_VIEW))
    distance = 0.0
    for j, pts in attached.items():
        m = data.oMi[j]
        book = _frames.points_world_to_book(pts @ m.rotation.T + m.translation)
        radial = reach[j] + np.hypot(*(book[:, :2] - origins[j, :2]).T)
        distance = max(distance, float(np.max(book[:, 2] + radial / tan)))
    return Camera((0.0, 0.0), _round_up(distance))
