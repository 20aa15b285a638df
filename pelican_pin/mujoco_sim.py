"""The Pelican in MuJoCo: the independent cross-check of :mod:`pelican_pin.sim`.

MuJoCo has its own URDF reader and its own dynamics. Plain
``mujoco.MjModel.from_xml_path("urdf/pelican.urdf")`` already reads the book's arm, contacts on
(the collision geometry never touches itself or the base); :func:`mujoco_model` also switches
off the ±π joint limits and MuJoCo's mass-from-geometry inference, and sets the integrator (see
its docstring). :func:`mujoco_simulate` runs it from one state under a constant applied torque and returns
the same :class:`pelican_pin.sim.SimResult` as :func:`pelican_pin.sim.simulate`.
Needs the optional extra ``sim`` (``pip install 'pelican-pin[sim]'``).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._extras import require
from ._validate import broadcast_vectors, limits_or_book, params_or_book, positive_time
from .errors import PelicanError
from .params import JointLimits, PelicanParams
from .sim.result import SaturationMonitor, SimResult, frozen

__all__ = ["mujoco_model", "mujoco_simulate"]

_INTEGRATORS = ("rk4", "euler", "implicit", "implicitfast")


def _integrator_codes(mujoco: Any) -> dict[str, Any]:
    """MuJoCo's integrator enumerators by the names :func:`mujoco_model` takes."""
    return {
        "rk4": mujoco.mjtIntegrator.mjINT_RK4,
        "euler": mujoco.mjtIntegrator.mjINT_EULER,
        "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
        "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    }


def mujoco_model(
    urdf: str | Path | None = None,
    *,
    timestep: float = 1e-3,
    integrator: str = "rk4",
    contacts: bool = True,
    joint_limits: bool = False,
    inertia_from_geometry: bool = False,
) -> Any:
    """The Pelican URDF (the shipped file by default) as a ``mujoco.MjModel``.

    MuJoCo's URDF reader differs from Pinocchio's in ways that can change the dynamics, so the
    defaults here undo them (each can be restored with its argument):

    * ``inertia_from_geometry=False``: links without ``<inertial>`` get mass from their
      collision geometry (density 1000 kg/m³) under MuJoCo's ``inertiafromgeom="auto"``. The
      shipped URDF gives ``tip`` an explicit zero mass for this reason; for other files (say,
      one without it, whose 15 mm tip sphere would add 14.1 g to link 2) a
      ``<compiler inertiafromgeom="false"/>`` is injected.
    * ``contacts=True`` (kept on): all collision geometry collides (``contype = conaffinity =
      1``), and parent–child filtering does not apply to the world body, into which
      ``base_link`` is fused. The shipped URDF's collision shapes are layered along the joint
      axes (link 2 and the tip in the plane, link 1 behind, the motor housings behind link 1),
      so none touches another body's at any configuration: no contact ever arises.
      ``contacts=False`` switches collision detection off, for URDFs without that property.
    * ``joint_limits=False``: the URDF's ``±π`` position limits become limit constraints;
      the book's model (and ``aba``) has none.

    Read the same way by both: ``world`` is MuJoCo's world body, fixed joints are fused
    (``base_link`` becomes a rotated frame, ``tip`` part of ``link2``), gravity is the default
    ``(0, 0, -9.81)``, damping, friction loss and armature are zero, velocity limits are
    ignored, and effort limits become ``actuatorfrcrange`` (only for actuators; there are
    none, and applied forces ``qfrc_applied`` are not clipped). ``timestep`` and
    ``integrator`` replace MuJoCo's defaults (2 ms, semi-implicit Euler).
    """
    mujoco = require("mujoco", "the MuJoCo cross-check")

    from .urdf import urdf_path

    if integrator not in _INTEGRATORS:
        raise PelicanError(
            f"unknown MuJoCo integrator {integrator!r}; known: {', '.join(_INTEGRATORS)}"
        )
    timestep = positive_time("timestep", timestep)
    path = Path(urdf) if urdf is not None else urdf_path()
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise PelicanError(f"cannot read URDF file {path}: {exc}") from exc
    if not inertia_from_geometry:
        text, n = re.subn(
            r"(<robot\b[^>]*>)",
            r'\1\n  <mujoco>\n    <compiler inertiafromgeom="false"/>\n  </mujoco>',
            text,
            count=1,
        )
        if n != 1:
            raise PelicanError(f"{path} has no <robot> element")
    try:
        m = mujoco.MjModel.from_xml_string(text)
    except ValueError as exc:
        raise PelicanError(f"MuJoCo cannot load {path}: {exc}") from exc
    m.opt.timestep = timestep
    m.opt.integrator = _integrator_codes(mujoco)[integrator]
    flags = 0
    if not contacts:
        flags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    if not joint_limits:
        flags |= int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
    m.opt.disableflags = flags
    return m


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

    ``model`` defaults to :func:`mujoco_model` (RK4, 1 ms). The torque goes to
    ``qfrc_applied`` (MuJoCo does not clip it); the step count is ``round(t_final /
    timestep)``. The result is a :class:`pelican_pin.sim.SimResult` like
    :func:`pelican_pin.sim.simulate`'s, with ``face="mujoco"`` and ``method`` MuJoCo's
    integrator; ``params`` (None: Table 5.1) is the arm the URDF describes, which
    :func:`pelican_pin.sim.energy` uses, and ``limits`` (None: the URDF's) are monitored
    only (``saturation.applied`` is False). The work of the constant torque is exact:
    ``W(t) = τᵀ (q(t) - q(0))``.
    """
    mujoco = require("mujoco", "the MuJoCo cross-check")

    q0a, dq0a, taua = broadcast_vectors({"q0": q0, "dq0": dq0, "tau": tau})
    if q0a.ndim != 1:
        raise PelicanError(
            f"mujoco_simulate runs one state: q0 must have shape (2,), got {q0a.shape}"
        )
    t_final = positive_time("t_final", t_final)
    arm = params_or_book(params)
    limits = limits_or_book(limits)
    m = mujoco_model() if model is None else model
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:], d.qfrc_applied[:] = q0a, dq0a, taua
    n = max(1, round(t_final / m.opt.timestep))
    qs, vs, ts = np.empty((n + 1, 2)), np.empty((n + 1, 2)), np.empty(n + 1)
    qs[0], vs[0], ts[0] = d.qpos, d.qvel, d.time
    for k in range(1, n + 1):
        mujoco.mj_step(m, d)
        qs[k], vs[k], ts[k] = d.qpos, d.qvel, d.time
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
        dt=float(m.opt.timestep),
        steps=n,
        params=arm,
        limits=limits,
        controller=f"constant torque ({taua[0]:g}, {taua[1]:g}) N m",
        meta={"record_every": 1, "control_period": None, "mujoco": mujoco.__version__},
    )
