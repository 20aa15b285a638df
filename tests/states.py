"""Random arguments for the face functions, shared by the tests of both faces."""

import math

import numpy as np

#: An asymmetric arm unlike the Pelican (keyword arguments of PelicanParams): a formula that is
#: right only for the book's numbers fails on it.
VARIANT = {
    "l1": 0.31, "l2": 0.23, "lc1": 0.11, "lc2": 0.07, "m1": 5.0, "m2": 2.5, "I1": 0.09, "I2": 0.02,
    "g": 7.5,
}  # fmt: skip

# Every function of a face -> the kinds of its positional arguments.
ARG_KINDS = {
    "fk": ("q",),
    "jacobian": ("q",),
    "jacobian_dot": ("q", "dq"),
    "det_jacobian": ("q",),
    "is_singular": ("q",),
    "ik": ("p",),
    "inertia": ("q",),
    "inertia_dot": ("q", "dq"),
    "coriolis": ("q", "dq"),
    "coriolis_exercise": ("q", "dq"),
    "gravity": ("q",),
    "nonlinear_effects": ("q", "dq"),
    "torque": ("q", "dq", "ddq"),
    "forward_dynamics": ("q", "dq", "tau"),
    "state_derivative": ("x", "tau"),
    "kinetic_energy": ("q", "dq"),
    "potential_energy": ("q",),
    "total_energy": ("q", "dq"),
    "lagrangian": ("q", "dq"),
}

# The derivatives and the regressor (analytic.DERIVATIVES but base_parameters, which takes no
# state) -> the kinds of their positional arguments. Kept apart from ARG_KINDS, which must equal
# analytic.__all__ (the derivatives are not in it while FACE_FUNCTIONS is another's to extend).
DERIVATIVE_ARG_KINDS = {
    "torque_dq": ("q", "dq", "ddq"),
    "torque_dv": ("q", "dq"),
    "gravity_dq": ("q",),
    "coriolis_torque_dq": ("q", "dq"),
    "coriolis_torque_dv": ("q", "dq"),
    "inertia_inverse": ("q",),
    "forward_dynamics_dq": ("q", "dq", "tau"),
    "forward_dynamics_dv": ("q", "dq"),
    "state_derivative_dx": ("x", "tau"),
    "state_derivative_dtau": ("x", "tau"),
    "regressor": ("q", "dq", "ddq"),
    "energy_regressor": ("q", "dq"),
}
#: Result shape per state of each of them.
DERIVATIVE_TAILS = {
    "state_derivative_dx": (4, 4),
    "state_derivative_dtau": (4, 2),
    "regressor": (2, 5),
    "energy_regressor": (5,),
}
DERIVATIVE_TAILS = {n: DERIVATIVE_TAILS.get(n, (2, 2)) for n in DERIVATIVE_ARG_KINDS}


def make_arg(kind, batch, rng):
    """A random argument of one kind with batch shape ``batch``: angles over the full circle,
    speeds of a few rad/s, accelerations of tens of rad/s², torques within the elbow's limit,
    tip targets inside the Pelican's workspace."""
    pi = math.pi
    if kind == "x":
        return np.concatenate(
            [rng.uniform(-pi, pi, (*batch, 2)), rng.uniform(-3, 3, (*batch, 2))], -1
        )
    if kind == "p":
        r = np.sqrt(rng.uniform(0.01, 0.25, batch))
        phi = rng.uniform(-pi, pi, batch)
        return np.stack([r * np.sin(phi), -r * np.cos(phi)], -1)
    scale = {"q": pi, "dq": 3.0, "ddq": 30.0, "tau": 15.0}[kind]
    return rng.uniform(-scale, scale, (*batch, 2))
