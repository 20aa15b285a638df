"""One Pinocchio model with its ``Data``, cached, and the per-state loop of the Pinocchio face."""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from .._validate import params_or_book
from ..errors import PelicanError
from ..model import _check_structure, default_model
from ..params import PELICAN, PelicanParams

if TYPE_CHECKING:  # pinocchio is imported when a model is first used
    import pinocchio as pin

__all__ = ["Context", "context", "per_state"]


class Context:
    """One model with its ``Data``, frame ids, the book frame's rotation and the link lengths."""

    def __init__(self, model: pin.Model) -> None:
        import pinocchio as pin

        self.pin = pin
        self.model = model
        self.data = model.createData()
        self.base = model.getFrameId("base_link")
        self.tip = model.getFrameId("tip")
        if model.frames[self.base].parentJoint != 0:
            raise PelicanError(
                "model is not a Pelican arm: its frame 'base_link' moves with joint "
                f"'{model.names[model.frames[self.base].parentJoint]}'; the book frame must be "
                "fixed to the world"
            )
        # base_link hangs from the universe: its placement in the world is a constant.
        self.world_base = model.frames[self.base].placement
        self.rot_t = np.array(self.world_base.rotation).T  # world -> book frame
        # Link lengths, from the placements themselves when the chain is the usual one (exact:
        # no rotation rounding enters, which matters for IK targets on the workspace boundary).
        tip_frame = model.frames[self.tip]
        if model.parents[2] == 1 and tip_frame.parentJoint == 2:
            self.l1 = float(np.linalg.norm(model.jointPlacements[2].translation))
            self.l2 = float(np.linalg.norm(tip_frame.placement.translation))
        else:
            pin.framesForwardKinematics(model, self.data, np.zeros(model.nq))
            shoulder, elbow = (np.array(self.data.oMi[j].translation) for j in (1, 2))
            tip = np.array(self.data.oMf[self.tip].translation)
            self.l1 = float(np.linalg.norm(elbow - shoulder))
            self.l2 = float(np.linalg.norm(tip - elbow))
        self._kin_params: PelicanParams | None = None
        self._directions: tuple[np.ndarray, np.ndarray] | None = None

    def directions(self) -> tuple[np.ndarray, np.ndarray]:
        """Per body (rows), the directions ``e = ∂π/∂p`` in the ten dynamic parameters ``π``
        of the book's first moment ``p = m c·u`` (``u`` along the link) and axial moment
        ``p = zᵀ I z`` (``z`` the joint axis): ``Y_pin[:, body] @ e`` is ``p``'s column."""
        if self._directions is None:
            pin, model = self.pin, self.model
            q0 = np.zeros(model.nq)
            pin.framesForwardKinematics(model, self.data, q0)
            ends = [self.data.oMi[2].translation, self.data.oMf[self.tip].translation]
            first, axial = np.zeros((2, 10)), np.zeros((2, 10))
            for i, joint in enumerate((1, 2)):
                placement = self.data.oMi[joint]
                u = placement.rotation.T @ (ends[i] - placement.translation)
                first[i, 1:4] = u / np.linalg.norm(u)
                column = model.joints[joint].idx_v
                z = pin.computeJointJacobian(model, self.data, q0, joint)[3:, column]
                z = z / np.linalg.norm(z)
                # [Ixx, Ixy, Iyy, Ixz, Iyz, Izz]: the entries of z zᵀ, so that π · e = zᵀ I z.
                axial[i, 4:] = [
                    z[0] ** 2,
                    z[0] * z[1],
                    z[1] ** 2,
                    z[0] * z[2],
                    z[1] * z[2],
                    z[2] ** 2,
                ]
            self._directions = (first, axial)
        return self._directions

    def kin_params(self) -> PelicanParams:
        """Parameters carrying this model's link lengths, for the closed-form IK (5.2)."""
        if self._kin_params is None:
            try:
                # Only l1 and l2 enter the IK; the centres of mass are set to valid values.
                self._kin_params = PelicanParams(l1=self.l1, l2=self.l2, lc1=self.l1, lc2=self.l2)
            except PelicanError as exc:
                raise PelicanError(f"model has unusable link lengths for the IK: {exc}") from exc
        return self._kin_params


_CACHE: OrderedDict[int, Context] = OrderedDict()
_CACHE_SIZE = 32


def context(params: Any, model: Any) -> Context:
    """The cached context of ``model``, or of the default model for ``params`` (None: Table 5.1)."""
    params = params_or_book(params)
    if model is None:
        model = default_model() if params == PELICAN else default_model(params)
    else:
        import pinocchio as pin

        if not isinstance(model, pin.Model):
            raise PelicanError(
                f"model must be a pinocchio.Model (e.g. pelican_pin.load_model()) or None, "
                f"got {type(model).__name__}"
            )
    ctx = _CACHE.get(id(model))
    if ctx is not None and ctx.model is model:
        _CACHE.move_to_end(id(model))
        return ctx
    _check_structure(model, "model")
    ctx = Context(model)
    _CACHE[id(model)] = ctx
    if len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return ctx


def per_state(
    one: Callable[..., Any], arrays: list[np.ndarray], tail: tuple[int, ...]
) -> np.ndarray:
    """``one`` applied to every state of the broadcast ``arrays`` (a Python loop: Pinocchio's
    algorithms take one state), stacked into shape ``batch + tail``. The face's one loop."""
    batch = arrays[0].shape[:-1]
    flat = [np.ascontiguousarray(a.reshape(-1, a.shape[-1])) for a in arrays]
    n = flat[0].shape[0]
    out = np.empty((n, *tail))
    for i in range(n):
        out[i] = one(*(f[i] for f in flat))
    out = out.reshape(batch + tail)
    return out[()] if out.ndim == 0 else out
