"""The Pelican in MuJoCo: the independent cross-check of :mod:`pelican_pin.sim`.

MuJoCo has its own URDF reader and its own dynamics. Plain
``mujoco.MjModel.from_xml_path("urdf/pelican.urdf")`` already reads the book's arm, contacts on
(the collision geometry never touches itself or the base); :func:`mujoco_model` also switches
off the ±π joint limits and MuJoCo's mass-from-geometry inference, sets the integrator and
marks the book frame and the tip with sites (see its docstring). :func:`mujoco_simulate` runs
one arm from one state under a constant applied torque and returns the same
:class:`pelican_pin.sim.SimResult` as :func:`pelican_pin.sim.simulate`, with the parameters
measured on the MuJoCo model. Needs the optional extra ``sim`` (``pip install 'pelican-pin[sim]'``).
"""

from __future__ import annotations

import contextlib
import copy
import functools
import logging
import os
import re
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._extras import require
from ._names import did_you_mean
from ._validate import as_vectors, flag, limits_or_book, params_or_book, positive_time
from .errors import PelicanError
from .face import differences, same_arm
from .params import PELICAN, JointLimits, PelicanParams
from .sim.result import SaturationMonitor, SimResult, frozen
from .trajectory import time_grid

__all__ = ["mujoco_model", "mujoco_simulate"]

_INTEGRATORS = ("rk4", "euler", "implicit", "implicitfast")
_LOG = logging.getLogger(__name__)

#: The URDF links marked with a site of the same name by :func:`mujoco_model` (MuJoCo fuses
#: them into ``world`` and ``link2``): the book frame, for ``g``, and the tip, for ``l2``.
_SITES = ("base_link", "tip")


def _integrator_codes(mujoco: Any) -> dict[str, Any]:
    """MuJoCo's integrator enumerators by the names :func:`mujoco_model` takes."""
    return {
        "rk4": mujoco.mjtIntegrator.mjINT_RK4,
        "euler": mujoco.mjtIntegrator.mjINT_EULER,
        "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
        "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    }


def mujoco_model(
    urdf: str | os.PathLike[str] | None = None,
    *,
    timestep: float = 1e-3,
    integrator: str = "rk4",
    contacts: bool = True,
    joint_limits: bool = False,
    inertia_from_geometry: bool = False,
) -> Any:
    """The Pelican URDF (the shipped file by default) as a ``mujoco.MjModel``.

    MuJoCo's URDF reader differs from Pinocchio's in ways that can change the dynamics, so the
    defaults here undo them (each can be restored with its argument; the three switches take
    True or False only):

    * ``inertia_from_geometry=False``: links without ``<inertial>`` get mass from their
      collision geometry (density 1000 kg/m³) under MuJoCo's ``inertiafromgeom="auto"``. The
      shipped URDF gives ``tip`` an explicit zero mass for this reason; for other files (say,
      one without it, whose 15 mm tip sphere would add 14.1 g to link 2) a
      ``<compiler inertiafromgeom="false"/>`` is injected.
    * ``contacts=True`` (kept on): all collision geometry collides (``contype = conaffinity =
      1``), and parent–child filtering does not apply to the world body, into which
      ``base_link`` is fused. The shipped URDF's collision shapes are layered along the joint
      axes (link 2 and the tip in the plane, link 1 behind, the shoulder housing behind link 1,
      the elbow housing behind it), so none touches another body's at any configuration, on
      any arm: no contact ever arises.
      ``contacts=False`` switches collision detection off, for URDFs without that property.
    * ``joint_limits=False``: the URDF's ``±π`` position limits become limit constraints;
      the book's model (and ``aba``) has none.

    Read the same way by both: ``world`` is MuJoCo's world body, fixed joints are fused
    (``base_link`` becomes a rotated frame, ``tip`` part of ``link2``), gravity is the default
    ``(0, 0, -9.81)``, damping, friction loss and armature are zero, velocity limits are
    ignored, and effort limits become ``actuatorfrcrange`` (only for actuators; there are
    none, and applied forces ``qfrc_applied`` are not clipped). ``timestep`` and
    ``integrator`` replace MuJoCo's defaults (2 ms, semi-implicit Euler). The links
    ``base_link`` and ``tip`` keep their place as sites of the same name (MuJoCo 3.2 and
    later), on which :func:`mujoco_simulate` measures the book frame and ``l2``.
    """
    mujoco = require("mujoco", "the MuJoCo cross-check")

    from .urdf import urdf_path

    switches = {
        "contacts": flag("contacts", contacts),
        "joint_limits": flag("joint_limits", joint_limits),
        "inertia_from_geometry": flag("inertia_from_geometry", inertia_from_geometry),
    }
    if not isinstance(integrator, str) or integrator not in _INTEGRATORS:
        raise PelicanError(
            f"unknown MuJoCo integrator {integrator!r}{did_you_mean(integrator, _INTEGRATORS)}; "
            f"known: {', '.join(_INTEGRATORS)}"
        )
    timestep = positive_time("timestep", timestep)
    path = urdf_path() if urdf is None else _urdf_file(urdf)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise PelicanError(f"cannot read URDF file {path}: {exc}") from exc
    _check_pelican(text, str(path))
    return _build(mujoco, text, str(path), timestep, integrator, **switches)


def _check_pelican(text: str, where: str) -> None:
    """Refuse, as the Pinocchio face does, a URDF that is not a Pelican arm of the book's form
    (renamed or continuous joints, no tip, a reversed axis, ...): both simulators then read
    the same arms, and MuJoCo's own messages are left for what only MuJoCo checks."""
    from .model import _build as build_pinocchio
    from .pin_face.context import context

    model, _, _ = build_pinocchio(text, where, geometry=False)
    context(None, model)


def _urdf_file(urdf: Any) -> Path:
    """``urdf`` as a path: a ``str`` or an ``os.PathLike`` of text."""
    name = os.fspath(urdf) if isinstance(urdf, (str, os.PathLike)) else None
    if not isinstance(name, str):
        hint = (
            "; for the arm of a PelicanParams call mujoco_simulate(params=...) or write its "
            "URDF with pelican_pin.write_urdf"
            if isinstance(urdf, PelicanParams)
            else ""
        )
        raise PelicanError(
            "urdf must be the path of a URDF file (a str or an os.PathLike) or None (the "
            f"shipped file), got {type(urdf).__name__}{hint}"
        )
    return Path(name)


def _build(
    mujoco: Any,
    text: str,
    source: str,
    timestep: float,
    integrator: str,
    *,
    contacts: bool = True,
    joint_limits: bool = False,
    inertia_from_geometry: bool = False,
) -> Any:
    """The ``MjModel`` of the URDF ``text`` (from ``source``), set up as :func:`mujoco_model`
    says."""
    if not inertia_from_geometry:
        text, n = re.subn(
            r"(<robot\b[^>]*>)",
            r'\1\n  <mujoco>\n    <compiler inertiafromgeom="false"/>\n  </mujoco>',
            text,
            count=1,
        )
        if n != 1:
            raise PelicanError(f"{source} has no <robot> element")
    try:
        if hasattr(mujoco, "MjSpec"):
            spec = mujoco.MjSpec.from_string(text)
            for name in _SITES:
                body = spec.body(name)
                if body is not None:
                    body.add_site(name=name, group=4)  # a group the viewer hides by default
            m = spec.compile()
        else:  # MuJoCo 3.1: no sites; l2 is then not measured (see mujoco_simulate)
            m = mujoco.MjModel.from_xml_string(text)
    except ValueError as exc:
        raise PelicanError(f"MuJoCo cannot load {source}: {exc}") from exc
    m.opt.timestep = timestep
    m.opt.integrator = _integrator_codes(mujoco)[integrator]
    flags = 0
    if not contacts:
        flags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    if not joint_limits:
        flags |= int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
    m.opt.disableflags = flags
    return m


@functools.lru_cache(maxsize=8)
def _urdf_text(params: PelicanParams) -> str:
    """The URDF of ``params``: the shipped file for Table 5.1, else :func:`urdf_string`'s."""
    from .urdf import urdf_path, urdf_string

    if params == PELICAN:
        return urdf_path().read_text(encoding="utf-8")
    return urdf_string(params)


def _model_of(mujoco: Any, params: PelicanParams) -> Any:
    """:func:`mujoco_model`'s model of the URDF of ``params``, gravity ``params.g``."""
    m = _build(mujoco, _urdf_text(params), "the URDF of params", 1e-3, "rk4")
    m.opt.gravity[:] = (0.0, 0.0, -params.g)  # world -z is the book's -y (see urdf.py)
    return m


def _not_pelican(why: str) -> PelicanError:
    return PelicanError(f"model is not a Pelican arm: {why}")


def _check_structure(mujoco: Any, m: Any) -> tuple[int, int]:
    """The bodies of the shoulder's and the elbow's hinges, or a :class:`PelicanError`."""
    if m.nq != 2 or m.nv != 2 or m.njnt != 2:
        raise _not_pelican(
            "nq must be 2 (two hinge joints, shoulder and elbow), got "
            f"nq = {m.nq}, nv = {m.nv} in {m.njnt} joints"
        )
    if not (m.jnt_type == mujoco.mjtJoint.mjJNT_HINGE).all():
        raise _not_pelican("both joints must be hinges")
    b1, b2 = (int(b) for b in m.jnt_bodyid)
    if m.body_parentid[b1] != 0 or m.body_parentid[b2] != b1:
        raise _not_pelican(
            "the shoulder's body must hang from the world and the elbow's from the shoulder's"
        )
    extras = {
        "damping": m.dof_damping,
        "armature": m.dof_armature,
        "friction loss": m.dof_frictionloss,
        "joint stiffness": m.jnt_stiffness,
        "gravity compensation": m.body_gravcomp,
        "actuators": m.nu,
        "equality constraints": m.neq,
        "fluid forces": (m.opt.density, m.opt.viscosity),
    }
    found = [k for k, v in extras.items() if np.any(v)]
    mass = m.body_subtreemass[b1] - m.body_mass[b1] - m.body_mass[b2]
    if abs(mass) > 1e-12 * m.body_subtreemass[b1]:
        found.append("bodies other than the two links moving with them")
    if found:
        raise _not_pelican(f"it has {', '.join(found)}, which the book's model (Sect. 5.3) has not")
    return b1, b2


def _measure(mujoco: Any, m: Any, l2: float) -> PelicanParams:
    """The book's parameters (Table 5.1's symbols) measured on the MuJoCo model ``m``.

    At ``q = 0``, per link: the mass, ``lc`` the centre of mass's distance from its joint along
    the link, ``I`` the moment about the joint axis through the centre of mass (the principal
    inertias rotated by ``body_iquat``); ``l1`` the joint distance, ``l2`` the elbow's
    distance to the site ``tip``; ``g`` the gravity against the book frame's ``y`` (the site
    ``base_link``). Without the site ``tip`` the link 2 direction is link 1's (the book's
    ``q = 0`` is the arm straight) and ``l2`` (no dynamics depends on it) is the one given.
    """
    b1, b2 = _check_structure(mujoco, m)
    d = mujoco.MjData(m)
    d.qpos[:] = 0.0
    mujoco.mj_kinematics(m, d)
    site = {n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, n) for n in _SITES}
    shoulder, elbow = d.xanchor[0], d.xanchor[1]
    l1 = float(np.linalg.norm(elbow - shoulder))
    if l1 == 0.0:
        raise _not_pelican("its elbow axis passes through the shoulder's (l1 = 0)")
    u1 = (elbow - shoulder) / l1
    u2 = u1
    if site["tip"] >= 0:
        if m.site_bodyid[site["tip"]] != b2:
            raise _not_pelican("its site 'tip' is not on the elbow's body")
        l2 = float(np.linalg.norm(d.site_xpos[site["tip"]] - elbow))
        u2 = (d.site_xpos[site["tip"]] - elbow) / l2 if l2 > 0 else u1
    values: dict[str, float] = {"l1": l1, "l2": l2}
    for i, (body, anchor, u) in enumerate(((b1, shoulder, u1), (b2, elbow, u2)), start=1):
        z = d.xaxis[i - 1]
        rot = d.ximat[body].reshape(3, 3)  # principal axes of the inertia, in the world
        values[f"m{i}"] = float(m.body_mass[body])
        values[f"lc{i}"] = float(np.dot(d.xipos[body] - anchor, u))
        values[f"I{i}"] = float((rot.T @ z) @ (m.body_inertia[body] * (rot.T @ z)))
    frame = d.site_xmat[site["base_link"]] if site["base_link"] >= 0 else d.xmat[b1]
    up = frame.reshape(3, 3)[:, 1]  # the book's y axis in the world
    off = bool(m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY)
    gravity = np.zeros(3) if off else np.array(m.opt.gravity, dtype=float)
    values["g"] = float(-np.dot(gravity, up)) + 0.0
    if np.linalg.norm(gravity + values["g"] * up) > 1e-9 * np.linalg.norm(gravity):
        raise _not_pelican(
            f"its gravity {tuple(gravity.tolist())} is not along the book frame's y axis "
            f"{tuple(up.round(12).tolist())}"
        )
    try:
        return PelicanParams(**values)
    except PelicanError as exc:
        raise PelicanError(f"model is not a Pelican arm of the book's form: {exc}") from None


def _one_state(named: dict[str, Any]) -> list[np.ndarray]:
    """Each argument checked as one vector of shape (2,), the one at fault named."""
    arrays = [as_vectors(name, value) for name, value in named.items()]
    for name, arr in zip(named, arrays):
        if arr.ndim != 1:
            raise PelicanError(
                f"mujoco_simulate runs one state under one constant torque: {name} must have "
                f"shape (2,), got {arr.shape}"
            )
    return arrays


def _check_model(mujoco: Any, model: Any) -> None:
    if not isinstance(model, mujoco.MjModel):
        hint = ""
        if isinstance(model, PelicanParams):
            hint = "; parameters go in params="
        elif isinstance(model, (str, os.PathLike)):
            hint = "; for a URDF file pass model=mujoco_model(urdf)"
        raise PelicanError(
            "model must be a mujoco.MjModel from mujoco_model() (or None: the model of "
            f"params), got {type(model).__name__}{hint}"
        )


_WARNINGS_LOCK = threading.Lock()
_BAD_STATE = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC")


@contextlib.contextmanager
def _mujoco_warnings(mujoco: Any) -> Iterator[list[str]]:
    """MuJoCo's warnings during the block, as a list, instead of its default handler's
    printing to stdout and appending to ``MUJOCO_LOG.TXT`` in the working directory.

    The handler is process-wide: the runs of :func:`mujoco_simulate` take turns, and the
    handler found (None: MuJoCo's own) is put back after each."""
    caught: list[str] = []
    with _WARNINGS_LOCK:
        previous = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(caught.append)
        try:
            yield caught
        finally:
            mujoco.set_mju_user_warning(previous)


def _check_run(
    mujoco: Any,
    d: Any,
    warned: list[str],
    ts: np.ndarray,
    qs: np.ndarray,
    vs: np.ndarray,
    dt: float,
) -> None:
    """Raise when the run up to ``ts[-1]`` blew up, as :func:`pelican_pin.sim.simulate`
    does: MuJoCo found a NaN, inf or huge value (its autoreset, which would restart from
    ``q = 0`` silently, is off), or a joint speed passed :data:`pelican_pin._rk4.MAX_SPEED`.
    Other warnings are logged."""
    from ._rk4 import MAX_SPEED

    bad = [w for w in _BAD_STATE if d.warning[int(getattr(mujoco.mjtWarning, w))].number]
    wrong = ~(np.isfinite(qs).all(1) & (np.abs(vs) <= MAX_SPEED).all(1))  # NaN fails too
    if bad or wrong.any():
        at = float(ts[np.argmax(wrong)] if wrong.any() else ts[-1])
        found = f"MuJoCo: {warned[0]}" if bad else f"a joint speed passed {MAX_SPEED:g} rad/s"
        raise PelicanError(
            f"the MuJoCo run diverged at t = {at:.6g} s ({found}): the torque or the initial "
            f"speed is too large for the timestep {dt:g} s; use a smaller one "
            "(mujoco_model(timestep=...)) or a smaller tau or dq0"
        )
    for text in warned:
        _LOG.warning("MuJoCo: %s", text)


def mujoco_simulate(
    q0: ArrayLike,
    dq0: ArrayLike,
    t_final: float,
    *,
    tau: ArrayLike = (0.0, 0.0),
    model: Any = None,
    params: PelicanParams | None = None,
    limits: JointLimits | None = None,
) -> SimResult:
    """One MuJoCo run from ``(q0, dq0)`` under a constant applied torque ``tau``.

    One arm: ``model=None`` builds :func:`mujoco_model`'s model (RK4, 1 ms) of the URDF of
    ``params`` (None: Table 5.1; :func:`pelican_pin.urdf_string`) with MuJoCo's gravity set to
    ``params.g``. With a ``model``, the book's parameters are measured on it (masses, centres
    of mass along the links, inertias about the joint axes, link lengths, gravity; a model
    without :func:`mujoco_model`'s site ``tip`` has no ``l2`` to measure, which no dynamics
    depends on: it is then ``params.l2``, None: Table 5.1's); ``params`` may then only repeat
    them (within :data:`pelican_pin.face.SAME_ARM_RTOL`), else :class:`PelicanError`.

    The torque goes to ``qfrc_applied`` (MuJoCo does not clip it). The run ends exactly on
    ``t_final``, on the grid of :func:`pelican_pin.trajectory.time_grid`: steps of the model's
    timestep, the last one shorter when ``t_final`` is not a whole number of them (taken on a
    copy of the model; the model given is not changed). The result is a
    :class:`pelican_pin.sim.SimResult` like :func:`pelican_pin.sim.simulate`'s, with
    ``face="mujoco"``, ``method`` MuJoCo's integrator and ``params`` the arm simulated (which
    :func:`pelican_pin.sim.energy` uses); ``limits`` (None: the shipped URDF's) are monitored
    only (``saturation.applied`` is False). The work of the constant torque is exact:
    ``W(t) = τᵀ (q(t) - q(0))``.
    """
    mujoco = require("mujoco", "the MuJoCo cross-check")

    q0a, dq0a, taua = _one_state({"q0": q0, "dq0": dq0, "tau": tau})
    t_final = positive_time("t_final", t_final)
    arm = params_or_book(params)
    limits = limits_or_book(limits)
    if model is None:
        m = _model_of(mujoco, arm)
    else:
        _check_model(mujoco, model)
        m = model
        arm = _measure(mujoco, m, arm.l2)
        if params is not None and not same_arm(arm, params):
            raise PelicanError(
                "params= and model= describe two arms (model vs params: "
                f"{', '.join(differences(arm, params))}); give one of them: a model's "
                "parameters are measured on it"
            )
    dt = float(m.opt.timestep)
    if not (np.isfinite(dt) and dt > 0.0):
        raise PelicanError(f"model.opt.timestep must be a number > 0 (seconds), got {dt!r}")
    ts = time_grid(t_final=t_final, dt=dt)
    n = len(ts) - 1
    run = copy.copy(m)  # the model given is not changed
    run.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)  # a blow-up stays one
    last = run
    if abs((ts[-1] - ts[-2]) - dt) > 1e-9 * dt:  # a shorter last step
        last = copy.copy(run)
        last.opt.timestep = float(ts[-1] - ts[-2])
    d = mujoco.MjData(run)
    d.qpos[:], d.qvel[:], d.qfrc_applied[:] = q0a, dq0a, taua
    qs, vs = np.empty((n + 1, 2)), np.empty((n + 1, 2))
    qs[0], vs[0] = d.qpos, d.qvel
    k = 0
    with _mujoco_warnings(mujoco) as warned:
        for k in range(1, n + 1):
            mujoco.mj_step(run if k < n else last, d)
            qs[k], vs[k] = d.qpos, d.qvel
            if warned:
                break
    _check_run(mujoco, d, warned, ts[: k + 1], qs[: k + 1], vs[: k + 1], dt)
    applied = np.broadcast_to(taua, qs.shape)
    monitor = SaturationMonitor(limits, ())
    for k in range(n + 1):
        monitor.see(float(ts[k]), taua)
    names = {int(v): k for k, v in _integrator_codes(mujoco).items()}
    return SimResult(
        t=frozen(ts),
        q=frozen(qs),
        dq=frozen(vs),
        tau_cmd=frozen(applied),
        tau=frozen(applied),
        z=None,
        qd=None,
        work=frozen((qs - qs[0]) @ taua),
        saturation=monitor.result(limits, applied=False),
        method=names.get(int(m.opt.integrator), str(m.opt.integrator)),
        face="mujoco",
        dt=dt,
        steps=n,
        params=arm,
        limits=limits,
        controller=f"constant torque ({taua[0]:g}, {taua[1]:g}) N m",
        meta={"record_every": 1, "control_period": None, "mujoco": mujoco.__version__},
    )
