"""Random arguments for the face functions, shared by the tests of both faces."""

import math

import numpy as np

from pelican_pin.quantities import FACE_QUANTITIES

#: An asymmetric arm unlike the Pelican (keyword arguments of PelicanParams): a formula that is
#: right only for the book's numbers fails on it.
VARIANT = {
    "l1": 0.31, "l2": 0.23, "lc1": 0.11, "lc2": 0.07, "m1": 5.0, "m2": 2.5, "I1": 0.09, "I2": 0.02,
    "g": 7.5,
}  # fmt: skip

# Every function of a face -> the kinds of its positional arguments, from the registry (the
# argument kinds are the package's interface, not a number of the book).
ARG_KINDS = {n: q.args for n, q in FACE_QUANTITIES.items() if q.group != "derivatives"}
# The derivatives and the regressor (but base_parameters, which takes no state).
DERIVATIVE_ARG_KINDS = {
    n: q.args for n, q in FACE_QUANTITIES.items() if q.group == "derivatives" and q.args
}
#: Result shape per state of each of them.
DERIVATIVE_TAILS = {n: FACE_QUANTITIES[n].shape for n in DERIVATIVE_ARG_KINDS}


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
