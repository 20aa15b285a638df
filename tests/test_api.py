"""The public API as a whole: which modules are public, what each exports, what each is for.

Modules whose tests already write out their ``__all__`` (analytic and pin_face through the
registry, identification, properties, symbolic, trajectory, viz) are pinned there; the others
are written out here, so that a name added to or dropped from the API fails a test. Plumbing
(command-line hooks, verify sections, builder tables, engine tables, type aliases) stays out.
"""

from __future__ import annotations

import importlib
import pkgutil

import pytest

import pelican_pin

#: The public top-level modules, and the modules pinned here with their ``__all__``.
PUBLIC_MODULES = {
    "analytic", "cli", "control", "errors", "face", "formulas", "frames", "identification",
    "model", "mujoco_sim", "params", "pin_face", "properties", "quantities", "report", "sim",
    "symbolic", "trajectory", "urdf", "verify", "viz",
}  # fmt: skip

QUANTITY_FORMULAS = {
    "fk", "jacobian", "det_jacobian", "jacobian_dot", "inertia", "inertia_dot",
    "inertia_inverse", "coriolis", "coriolis_exercise", "gravity", "nonlinear_effects",
    "torque", "forward_dynamics", "kinetic_energy", "potential_energy", "total_energy",
    "lagrangian", "regressor", "energy_regressor", "base_parameters", "torque_dq",
    "torque_dv", "coriolis_torque_dq", "coriolis_torque_dv", "gravity_dq",
    "forward_dynamics_dq", "forward_dynamics_dv", "state_derivative", "state_derivative_dx",
    "state_derivative_dtau",
}  # fmt: skip

PINNED = {
    "pelican_pin": {
        "PELICAN", "PELICAN_LIMITS", "AnalyticFace", "Face", "JointLimits", "PelicanError",
        "PelicanParams", "PinocchioFace", "__version__", "as_face", "default_model", "load",
        "load_model", "urdf_path", "urdf_string", "write_urdf",
    },
    "pelican_pin.cli": {"main"},
    "pelican_pin.control": {
        "PD", "PDGravity", "PDDesiredGravity", "PID", "ComputedTorque", "PDPlus", "Passive",
        "GravityCompensation", "Controller", "FunctionController", "Sum", "make_controller",
        "TuningCheck", "PIDTuning",
    },
    "pelican_pin.errors": {"PelicanError"},
    "pelican_pin.face": {"Face", "IKSolutions", "as_face"},
    "pelican_pin.formulas": QUANTITY_FORMULAS | {
        "Angles", "Combinations", "angles", "combinations", "sincos",
    },
    "pelican_pin.frames": {
        "T_WORLD_BASE", "R_WORLD_BASE", "P_WORLD_BASE", "points_book_to_world",
        "points_world_to_book", "velocity_book_to_world", "velocity_world_to_book",
        "jacobian_book_to_world", "jacobian_world_to_book",
    },
    "pelican_pin.model": {"FRAMES", "JOINTS", "default_model", "load", "load_model"},
    "pelican_pin.mujoco_sim": {"mujoco_model", "mujoco_simulate"},
    "pelican_pin.params": {
        "PELICAN", "PELICAN_LIMITS", "STANDARD_GRAVITY", "JointLimits", "PelicanParams",
        "parse_params",
    },
    "pelican_pin.quantities": {"FACE_QUANTITIES", "Quantity"},
    "pelican_pin.report": {"Check", "Report"},
    "pelican_pin.sim": {
        "Saturation", "SimResult", "energy", "power", "power_residual", "simulate",
    },
    "pelican_pin.urdf": {"urdf_path", "urdf_string", "write_urdf"},
    "pelican_pin.verify": {"SECTIONS", "run"},
}  # fmt: skip

#: Names that are plumbing wherever they appear: hooks of the command line and of verify, the
#: URDF builder's tables, the engine's tables, the controllers' internals, type aliases.
PLUMBING = {
    "register_cli", "verify_section", "command", "in_order", "find_chromium",
    "CHROMIUM_NAMES", "LOOPBACK", "FUNCTIONS", "DERIVATIVES", "BACKENDS", "COLORS",
    "GEOMETRY", "QUANTITIES", "SIZES", "PARAM_NAMES", "CONTROLLERS", "DEFAULT_GAINS",
    "as_controller", "desired_motion", "gain_matrix", "Array", "bounds_table", "FaceLike",
    "METHODS", "LIMIT", "angles_of", "pd_tuning", "pd_desired_gravity_tuning", "pid_tuning",
    "document_methods",
}  # fmt: skip


def _public_modules():
    names = [m.name for m in pkgutil.iter_modules(pelican_pin.__path__)]
    return sorted(n for n in names if not n.startswith("_"))


def test_these_modules_are_public_and_the_engine_is_not():
    assert set(_public_modules()) == PUBLIC_MODULES
    private = {m.name for m in pkgutil.iter_modules(pelican_pin.__path__)} - PUBLIC_MODULES
    # the compiled engine, the controllers' laws, the fused RK4 and the helpers are internal
    assert {"_engine", "_numba", "_laws", "_rk4", "_validate", "_io"} <= private
    assert "laws" not in PUBLIC_MODULES and not hasattr(pelican_pin, "laws")


@pytest.mark.parametrize("module", sorted(PINNED))
def test_the_pinned_modules_export_exactly_their_api(module):
    mod = importlib.import_module(module)
    assert len(mod.__all__) == len(set(mod.__all__)), "a name listed twice"
    assert set(mod.__all__) == PINNED[module]
    for name in mod.__all__:
        assert getattr(mod, name) is not None, name


def test_the_formulas_are_the_registry_s_and_the_faces_export_them():
    from pelican_pin import analytic, pin_face
    from pelican_pin.quantities import FACE_QUANTITIES

    with_formula = {n for n, q in FACE_QUANTITIES.items() if q.formula is not None}
    assert with_formula == QUANTITY_FORMULAS - {"base_parameters"}
    assert set(FACE_QUANTITIES) == QUANTITY_FORMULAS | {"ik", "is_singular"}
    assert set(analytic.__all__) == set(FACE_QUANTITIES) | {"AnalyticFace", "Options", "precompile"}
    assert set(pin_face.__all__) == set(FACE_QUANTITIES) | {"PinocchioFace"}


@pytest.mark.parametrize(
    "module", ["pelican_pin", *(f"pelican_pin.{m}" for m in sorted(PUBLIC_MODULES))]
)
def test_every_public_module_says_what_it_is_for_and_exports_no_plumbing(module):
    mod = importlib.import_module(module)
    doc = (mod.__doc__ or "").strip()
    first = doc.splitlines()[0] if doc else ""
    assert len(first.split()) >= 4, f"{module}: its docstring's first line says what it is for"
    exported = set(mod.__all__)
    assert not exported & PLUMBING, exported & PLUMBING
    assert all(not n.startswith("_") or n == "__version__" for n in exported)


def test_how_big_the_public_api_is():
    """230 entries, 153 distinct names in 22 modules (the package and its 21 public modules).

    The 32 quantities are one function each in ``analytic`` and ``pin_face`` and (30 of them)
    one formula in ``formulas``, by design: that is 94 of the entries."""
    modules = ["pelican_pin", *(f"pelican_pin.{m}" for m in sorted(PUBLIC_MODULES))]
    entries = [n for m in modules for n in importlib.import_module(m).__all__]
    assert (len(modules), len(entries), len(set(entries))) == (22, 230, 153)
