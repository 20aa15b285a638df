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
