"""One Pinocchio model with its ``Data``, cached, and the per-state loop of the Pinocchio face.

A context is made once per model and thread (and again if the model is changed in place); it
checks the model is of the book's form (:mod:`.form`). Each thread has its own contexts, and so
its own ``Data``: a thread's cache is its own (no thread evicts another's context, however many
threads share a model, as in dask's threaded scheduler), and goes with the thread.

:func:`lazily` is the face's dask path: the lazy dask array whose blocks are the face's in-memory
function on the blocks of the arguments (:func:`pelican_pin._dask.evaluate_lazily`).
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from collections.abc import Callable
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np

from .._dask import is_dask
from .._validate import allocation_error, params_or_book
from ..errors import PelicanError
from ..face import differences, same_arm
from ..model import _check_structure, default_model
from ..params import PELICAN, PelicanParams
from ..quantities import FACE_QUANTITIES
from .form import book_form

if TYPE_CHECKING:  # pinocchio is imported when a model is first used
    import pinocchio as pin

__all__ = ["Context", "context", "is_dask", "lazily", "per_state"]


class Context:
    """One model with its ``Data``, frame ids, the book frame's rotation and the link lengths."""

    def __init__(self, model: pin.Model) -> None:
        import pinocchio as pin

        self.pin = pin
        self.model = model
        self._snapshot = pin.Model(model)  # to see a model changed in place (inertias, ...)
        self.data = model.createData()  # this thread's: each thread has its own context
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
        # Pinocchio's potential energy is zero at the world's origin, the book's (5.2) at the
        # shoulder's height: U_book = U_pin + (m1 + m2) gᵀ p_base (zero for the shipped file).
        mass = sum(float(model.inertias[j].mass) for j in range(1, model.njoints))
        self.u_base = mass * float(np.dot(model.gravity.linear, self.world_base.translation))
        if model.parents[2] != 1:
            raise PelicanError(
                "model is not a Pelican arm: joint 'elbow' hangs from "
                f"'{model.names[model.parents[2]]}'; it must hang from the shoulder"
            )
        tip_joint = model.frames[self.tip].parentJoint
        if tip_joint != 2:
            raise PelicanError(
                f"model is not a Pelican arm: its frame 'tip' is on joint "
                f"'{model.names[tip_joint]}'; it must be on the elbow's link (joint 'elbow')"
            )
        self.geometry = book_form(model, self.data, self.base, self.tip)
        self.l1, self.l2 = self.geometry.l1, self.geometry.l2
        self._kin_params: PelicanParams | None = None
        self._directions: tuple[np.ndarray, np.ndarray] | None = None
        self._params: PelicanParams | None = None

    def current(self, model: pin.Model) -> bool:
        """Whether this context is ``model``'s as it is now (not changed since it was made)."""
        return self.model is model and model == self._snapshot

    def directions(self) -> tuple[np.ndarray, np.ndarray]:
        """Per body (rows), the directions ``e = ∂π/∂p`` in the ten dynamic parameters ``π``
        of the book's first moment ``p = m c·u`` (``u`` along the link) and axial moment
        ``p = zᵀ I z`` (``z`` the joint axis): ``Y_pin[:, body] @ e`` is ``p``'s column."""
        if self._directions is None:
            first, axial = np.zeros((2, 10)), np.zeros((2, 10))
            for i, (u, z) in enumerate(zip(self.geometry.along, self.geometry.axis)):
                first[i, 1:4] = u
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

    def params(self) -> PelicanParams:
        """The book's parameters (Table 5.1's symbols) measured on this model.

        Per body: the mass, ``lc`` the centre of mass's distance along the link, ``I`` the
        moment about the joint axis through the centre of mass; ``l1``, ``l2`` the joint
        distances in the plane (:mod:`.form`); ``g`` the gravity against the book frame's
        ``y``. Exact for the book's form (the URDF's numbers come back as written).
        """
        if self._params is None:
            values: dict[str, float] = {"l1": self.l1, "l2": self.l2}
            for i, (u, z) in enumerate(zip(self.geometry.along, self.geometry.axis), start=1):
                body = self.model.inertias[i]
                values[f"m{i}"] = float(body.mass)
                values[f"lc{i}"] = float(np.dot(body.lever, u))
                values[f"I{i}"] = float(z @ body.inertia @ z)
            up = np.asarray(self.world_base.rotation)[:, 1]  # the book's y axis in the world
            values["g"] = float(-np.dot(self.model.gravity.linear, up)) + 0.0
            try:
                self._params = PelicanParams(**values)
            except PelicanError as exc:
                raise PelicanError(
                    f"model is not a Pelican arm of the book's form: {exc}"
                ) from None
        return self._params

    def kin_params(self) -> PelicanParams:
        """Parameters carrying this model's link lengths, for the closed-form IK (Sect. 5.2)."""
        if self._kin_params is None:
            try:
                # Only l1 and l2 enter the IK; the centres of mass are set to valid values.
                self._kin_params = PelicanParams(l1=self.l1, l2=self.l2, lc1=self.l1, lc2=self.l2)
            except PelicanError as exc:
                raise PelicanError(f"model has unusable link lengths for the IK: {exc}") from exc
        return self._kin_params


class _Contexts(threading.local):
    """Each thread's contexts, by model id, least recently used first: Pinocchio's algorithms
    write into the context's ``Data``, so two threads on one model each have their own."""

    def __init__(self) -> None:
        self.cache: OrderedDict[int, Context] = OrderedDict()


_CONTEXTS = _Contexts()
#: Contexts kept per thread.
_CACHE_SIZE = 32


def context(params: Any, model: Any) -> Context:
    """The cached context of ``model``, or of the default model for ``params`` (None: Table 5.1).

    With both, ``params`` must be the model's own (:meth:`Context.params`, within
    :data:`pelican_pin.face.SAME_ARM_RTOL`): they would otherwise describe two arms.
    """
    given = params
    params = params_or_book(params)
    if model is None:
        # (``is`` first: the dataclass's == alone costs 0.25 µs a call)
        model = default_model() if params is PELICAN or params == PELICAN else default_model(params)
        given = None  # the default model of params is params' own arm
    else:
        import pinocchio as pin

        if not isinstance(model, pin.Model):
            hint = "; parameters go in params=" if isinstance(model, PelicanParams) else ""
            raise PelicanError(
                f"model must be a pinocchio.Model (e.g. pelican_pin.load_model()) or None, "
                f"got {type(model).__name__}{hint}"
            )
    cache, key = _CONTEXTS.cache, id(model)  # this thread's: no other thread changes it
    ctx = cache.get(key)
    if ctx is not None and ctx.current(model):
        cache.move_to_end(key)
    else:
        _check_structure(model, "model", physical=False)  # (its masses: book_form, next)
        ctx = Context(model)
        cache[key] = ctx
        if len(cache) > _CACHE_SIZE:
            cache.popitem(last=False)
    if given is not None and not same_arm(ctx.params(), params):
        raise PelicanError(
            "params= and model= describe two arms (model vs params: "
            f"{', '.join(differences(ctx.params(), params))}); give one of them: a model's parameters are measured on it (PinocchioFace(model)"
            ".params)"
        )
    return ctx


def per_state(
    one: Callable[..., Any], arrays: list[np.ndarray], tail: tuple[int, ...]
) -> np.ndarray:
    """``one`` applied to every state of the broadcast ``arrays`` (a Python loop: Pinocchio's
    algorithms take one state), stacked into shape ``batch + tail``. The face's one loop."""
    batch = arrays[0].shape[:-1]
    n = math.prod(batch)  # (the arrays are broadcast: one batch shape)
    try:
        flat = [np.ascontiguousarray(a.reshape(n, a.shape[-1])) for a in arrays]
        out = np.empty((n, *tail))
    except MemoryError:
        size = sum(a.shape[-1] for a in arrays) + math.prod(tail)
        raise allocation_error(batch, size) from None
    for i in range(n):
        out[i] = one(*(f[i] for f in flat))
    out = out.reshape(batch + tail)
    return out[()] if out.ndim == 0 else out


def lazily(fn: Callable[..., Any], values: tuple[Any, ...], params: Any, model: Any) -> Any:
    """The lazy dask array of the face function ``fn`` (a quantity of the registry, by its
    name) on ``values``: each block is ``fn(*blocks, params=params, model=model)``, the
    in-memory call. Shapes are checked now, values when the blocks are computed."""
    from .._dask import evaluate_lazily

    qty = FACE_QUANTITIES[fn.__name__]
    return evaluate_lazily(partial(fn, params=params, model=model), qty, values)
