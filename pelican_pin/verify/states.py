"""The states ``verify`` samples: seeded random ones plus hand-picked poses, for any arm."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..params import PELICAN, PELICAN_LIMITS, PelicanParams

__all__ = ["HAND_PICKED_Q", "sampled_states"]

_PI = math.pi
#: Hand-picked configurations: hanging, horizontal, upright, folded, and both kinds of
#: singularities (stretched out ``q2 = 0``; bent over ``q2 = ±π``, Fig. 5.4).
HAND_PICKED_Q = (
    (0.0, 0.0),
    (_PI / 2, 0.0),
    (-_PI / 2, 0.0),
    (_PI, 0.0),
    (0.0, _PI),
    (0.7, 0.0),
    (-1.2, -_PI),
    (_PI / 2, _PI / 2),
    (_PI / 4, -_PI / 2),
)
# Velocities, accelerations and torques paired with each hand-picked q (rest, unit, mixed).
_HAND_DQ = ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (-2.5, 2.0))
_HAND_DDQ = ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (20.0, -30.0))
_HAND_TAU = ((0.0, 0.0), (150.0, 0.0), (0.0, 15.0), (-150.0, -15.0))

# Sampling ranges of the random states.
_DQ_MAX = 3.0  # rad/s: about 1.5 times what eq. (5.7) demands (2.06 rad/s at the elbow)
_DDQ_MAX = 30.0  # rad/s²: "tens of rad/s²"
_TARGET_R = (0.02, 0.50)  # m: IK targets, inside the reach 0.52 m, away from acos's ends


def _reach(params: PelicanParams) -> Callable[[np.ndarray], np.ndarray]:
    """Maps a radius of the book's workspace ``[0, 0.52]`` m onto ``params``' annulus.

    The identity for the book's arm (``l1 = l2``); for another arm the targets keep their
    relative place between the inner radius ``|l1 - l2|`` and the reach ``l1 + l2``.
    """
    inner = abs(params.l1 - params.l2)
    scale = 2.0 * min(params.l1, params.l2) / (PELICAN.l1 + PELICAN.l2)
    return lambda r: inner + r * scale


def sampled_states(
    samples: int, seed: int, params: PelicanParams = PELICAN
) -> dict[str, np.ndarray]:
    """Random states followed by the hand-picked ones, as named ``(n, 2)`` / ``(n, 4)`` arrays.

    IK targets lie inside the workspace of ``params`` (see :func:`_reach`).
    """
    rng = np.random.default_rng(seed)
    effort = np.asarray(PELICAN_LIMITS.effort)
    rand = {
        "q": rng.uniform(-_PI, _PI, (samples, 2)),  # the full circle
        "dq": rng.uniform(-_DQ_MAX, _DQ_MAX, (samples, 2)),
        "ddq": rng.uniform(-_DDQ_MAX, _DDQ_MAX, (samples, 2)),
        "tau": rng.uniform(-1.0, 1.0, (samples, 2)) * effort,  # within the effort limits
    }
    n_hand = len(HAND_PICKED_Q) * len(_HAND_DQ)
    hand = {
        "q": np.repeat(np.asarray(HAND_PICKED_Q), len(_HAND_DQ), axis=0),
        "dq": np.tile(np.asarray(_HAND_DQ), (len(HAND_PICKED_Q), 1)),
        "ddq": np.tile(np.asarray(_HAND_DDQ), (len(HAND_PICKED_Q), 1)),
        "tau": np.tile(np.asarray(_HAND_TAU), (len(HAND_PICKED_Q), 1)),
    }
    out = {k: np.concatenate([rand[k], hand[k]]) for k in rand}
    out["x"] = np.concatenate([out["q"], out["dq"]], axis=-1)
    # IK targets: uniform over the area of the annulus _TARGET_R, plus the hand-picked tips.
    lo, hi = _TARGET_R
    r = np.sqrt(rng.uniform(lo**2, hi**2, samples))
    phi = rng.uniform(-_PI, _PI, samples)
    hand_p = np.array([(0.0, -0.3), (0.3, 0.0), (0.0, 0.45), (-0.2, -0.2), (0.1, 0.4)])
    if params != PELICAN:  # same directions, radii moved into this arm's annulus
        hand_r = np.hypot(hand_p[:, 0], hand_p[:, 1])
        hand_p = hand_p * (_reach(params)(hand_r) / hand_r)[:, None]
        r = _reach(params)(r)
    out["p"] = np.concatenate([np.stack([r * np.sin(phi), -r * np.cos(phi)], -1), hand_p])
    out["n_hand"] = np.asarray(n_hand)
    return out
