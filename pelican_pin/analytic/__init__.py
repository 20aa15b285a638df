"""Face 1: the book's closed-form model of the Pelican (Kelly et al., chapter 5), batched.

Every function takes numpy arrays (or anything array-like, or dask arrays) with a leading batch
shape ``(..., 2)``; batch shapes of several arguments broadcast. Results are float64 with the
same batch shape: ``(..., 2)`` vectors, ``(..., 2, 2)`` matrices, ``(...)`` energies (a numpy
scalar for a single state). Integers and float32 are upcast to float64. Bad input (wrong last
axis, unbroadcastable batches, NaN/inf, non-numeric) raises :class:`PelicanError` naming the
argument. Positions, velocities and Jacobians are in the book frame (``x`` horizontal, ``y`` up).

Each function evaluates one formula of :mod:`pelican_pin.formulas` (the book's equations,
written once), listed in :mod:`pelican_pin.quantities`. After the state arguments everything is
keyword-only: ``params=`` (a :class:`~pelican_pin.PelicanParams`; None, the default, is Table
5.1) and, for all but :func:`ik`, :func:`is_singular` and :func:`base_parameters`:

- ``out=``: a writeable, C-contiguous float64 array of the result's shape to write into (it is
  returned); anything else raises :class:`PelicanError`. It may overlap an input. A call that
  raises (a NaN in an input, say) may have written part of it.
- ``workers=``: threads sharing a large batch (default 1); the numbers do not depend on it.
- ``backend=``: ``"auto"`` (default): a quantity is compiled by numba (cached on disk) once its
  calls have covered about a million states (one large call, or 1,000 single-state calls; see
  :mod:`pelican_pin._engine`), and from then on every call of it, single states included, runs
  the compiled loop; before that, and with ``"numpy"``, the same formula runs on numpy arrays
  without compiling. :func:`precompile` compiles ahead. ``"numba"`` compiles at once. The
  compiled loops round every operation as the numpy path does (no fused multiply-adds), so the
  two give the same bits, on any CPU, and a single state gives the bits it has inside any batch
  (a compiled batch holding an angle beyond 1e6 rad runs on the numpy path as a whole). The
  sines and cosines are :func:`pelican_pin.formulas.sincos` (within 2 ulps of the C library's
  for ``|q| <= 1e6`` rad; beyond that numpy's own are used).

Inputs must be finite (NaN and inf raise :class:`PelicanError`); finite inputs so large that a
result overflows float64 (joint speeds past about 1e150 rad/s) give ``inf`` or NaN entries, as
float64 arithmetic does, here and on the Pinocchio face.

The derivatives of the model (``torque_dq``, ``forward_dynamics_dq``, ``state_derivative_dx``,
...), the regressor ``τ = Y θ`` and :func:`base_parameters` (the ``derivatives`` group of the
registry) work the same way and have twins on the Pinocchio face. :class:`AnalyticFace` binds
``params`` and has every function as a method (a :class:`pelican_pin.face.Face`).

A dask array argument gives a lazy dask array (the optional ``dask`` extra), whose blocks are
evaluated as above. Strided, Fortran-ordered, reversed and broadcast inputs give the same
numbers as contiguous ones (they are copied to contiguous memory first).
"""

from __future__ import annotations

from .._engine import compile_now as _compile_now
from .._names import did_you_mean
from ..errors import PelicanError
from ..quantities import QUANTITIES as _Q
from .analytic_face import AnalyticFace
from .derivatives import (
    base_parameters,
    coriolis_torque_dq,
    coriolis_torque_dv,
    energy_regressor,
    forward_dynamics_dq,
    forward_dynamics_dv,
    gravity_dq,
    inertia_inverse,
    regressor,
    state_derivative_dtau,
    state_derivative_dx,
    torque_dq,
    torque_dv,
)
from .dynamics import (
    coriolis,
    coriolis_exercise,
    forward_dynamics,
    gravity,
    inertia,
    inertia_dot,
    kinetic_energy,
    lagrangian,
    nonlinear_effects,
    potential_energy,
    state_derivative,
    torque,
    total_energy,
)
from .kinematics import det_jacobian, fk, ik, is_singular, jacobian, jacobian_dot
from .options import Backend as Backend
from .options import Options

__all__ = [
    "AnalyticFace",
    "Options",
    "base_parameters",
    "coriolis",
    "coriolis_exercise",
    "coriolis_torque_dq",
    "coriolis_torque_dv",
    "det_jacobian",
    "energy_regressor",
    "fk",
    "forward_dynamics",
    "forward_dynamics_dq",
    "forward_dynamics_dv",
    "gravity",
    "gravity_dq",
    "ik",
    "inertia",
    "inertia_dot",
    "inertia_inverse",
    "is_singular",
    "jacobian",
    "jacobian_dot",
    "kinetic_energy",
    "lagrangian",
    "nonlinear_effects",
    "potential_energy",
    "precompile",
    "regressor",
    "state_derivative",
    "state_derivative_dtau",
    "state_derivative_dx",
    "torque",
    "torque_dq",
    "torque_dv",
    "total_energy",
]


def precompile(*names: str) -> None:
    """Compile (or load from numba's disk cache) the loops of ``names``, default all, now.

    ``names`` are quantities with a compiled loop (one formula per state): all but ``ik``,
    ``is_singular`` and ``base_parameters``, which run on numpy."""
    from ..quantities import FACE_QUANTITIES

    if any(not isinstance(n, str) for n in names):
        bad = next(n for n in names if not isinstance(n, str))
        raise PelicanError(
            f"precompile takes quantity names as separate arguments (precompile('torque', "
            f"'fk')), got {type(bad).__name__} {bad!r}"
        )
    loopless = [n for n in names if n in FACE_QUANTITIES and n not in _Q]
    if loopless:
        raise PelicanError(
            f"{', '.join(loopless)} {'has' if len(loopless) == 1 else 'have'} no compiled loop "
            f"to precompile (not one formula per state: numpy evaluates "
            f"{'it' if len(loopless) == 1 else 'them'}); quantities with one: {', '.join(_Q)}"
        )
    unknown = [n for n in names if n not in _Q]
    if unknown:
        hint = did_you_mean(unknown[0], _Q) if len(unknown) == 1 else ""
        raise PelicanError(f"unknown quantities {unknown}{hint}; known: {', '.join(_Q)}")
    for name in names or tuple(_Q):
        _compile_now(_Q[name])
