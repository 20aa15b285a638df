"""The registry of quantities: one entry per quantity, consistent with the formulas and faces.

The argument kinds and result shapes are checked against the book's definitions written out
here (eqs. 5.1-5.4: a tip position is a 2-vector, M and C are 2 x 2, energies are scalars, the
regressor is 2 x 5 for the 5 base parameters), not read back from the package.
"""

import math

from pelican_pin import formulas as F
from pelican_pin.quantities import FACE_QUANTITIES, QUANTITIES, SIZES

BOOK_SHAPES = {
    "fk": (2,), "jacobian": (2, 2), "jacobian_dot": (2, 2), "det_jacobian": (),
    "is_singular": (), "ik": (2,), "inertia": (2, 2), "inertia_dot": (2, 2), "coriolis": (2, 2),
    "coriolis_exercise": (2, 2), "gravity": (2,), "nonlinear_effects": (2,), "torque": (2,),
    "forward_dynamics": (2,), "state_derivative": (4,), "kinetic_energy": (),
    "potential_energy": (), "total_energy": (), "lagrangian": (), "torque_dq": (2, 2),
    "torque_dv": (2, 2), "gravity_dq": (2, 2), "coriolis_torque_dq": (2, 2),
    "coriolis_torque_dv": (2, 2), "inertia_inverse": (2, 2), "forward_dynamics_dq": (2, 2),
    "forward_dynamics_dv": (2, 2), "state_derivative_dx": (4, 4), "state_derivative_dtau": (4, 2),
    "regressor": (2, 5), "energy_regressor": (5,), "base_parameters": (5,),
}  # fmt: skip


def test_every_quantity_once_with_the_books_shape():
    assert list(FACE_QUANTITIES) == list(BOOK_SHAPES)  # the book's order, (5.1) to (5.4)
    for name, q in FACE_QUANTITIES.items():
        assert q.name == name and q.shape == BOOK_SHAPES[name]
        assert q.ncomp == math.prod(q.shape) and q.sizes == tuple(SIZES[a] for a in q.args)


def test_the_compiled_quantities_are_those_with_a_formula():
    assert set(FACE_QUANTITIES) - set(QUANTITIES) == {"is_singular", "ik", "base_parameters"}
    for name, q in QUANTITIES.items():
        assert q.formula is getattr(F, name)  # test_formulas.py checks its entries per state


def test_groups_follow_the_book():
    groups = {q.group for q in FACE_QUANTITIES.values()}
    assert groups == {"kinematics", "dynamics", "energy", "derivatives"}
    assert [n for n, q in FACE_QUANTITIES.items() if q.group == "energy"] == [
        "kinetic_energy", "potential_energy", "total_energy", "lagrangian",
    ]  # fmt: skip
