"""The poses and trajectories the viewer draws: checked, and sampled as an animation plays them.

A pose is one configuration ``q = [q1, q2]`` (rad, book convention); a trajectory is sample times
``t`` (N,), strictly increasing, s, with one configuration per time, ``q`` (N, 2). Between
samples the arm moves linearly, as meshcat interpolates keyframes.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from .._validate import as_float_array, as_vectors
from ..errors import PelicanError

__all__ = [
    "MAX_FRAMES",
    "MAX_TRAIL",
    "Trajectory",
    "decimate",
    "pose",
    "pose_at",
    "resample",
    "trajectory",
]

#: The most samples an animation takes (its page grows ~2 kB per frame).
MAX_FRAMES = 20_000
#: The most points of a tip path drawn from a long recording.
MAX_TRAIL = 5000


class Trajectory(NamedTuple):
    """Sample times ``t`` (N,), s, strictly increasing, and configurations ``q`` (N, 2), rad."""

    t: np.ndarray
    q: np.ndarray


def pose(q: Any) -> np.ndarray:
    """``q`` checked as one configuration, shape (2,)."""
    q = as_vectors("q", q)
    if q.ndim != 1:
        raise PelicanError(
            f"q must be one configuration of shape (2,) [q1, q2] in rad, got shape {q.shape} "
            "(for a trajectory give t and q of shape (N, 2))"
        )
    return np.ascontiguousarray(q)


def trajectory(t: Any, q: Any, *, limit: bool = True) -> Trajectory:
    """``t`` and ``q`` checked as a trajectory (``limit``: at most :data:`MAX_FRAMES` samples)."""
    t = as_float_array("t", t)
    if t.ndim != 1 or t.size < 2:
        raise PelicanError(f"t must be a 1-D array of at least 2 times (s), got shape {t.shape}")
    q = as_vectors("q", q)
    if q.ndim != 2:
        raise PelicanError(f"q must have shape (N, 2) for a trajectory, got shape {q.shape}")
    if q.shape[0] != t.size:
        raise PelicanError(
            f"t and q must have the same length: t has {t.size} times, q has {q.shape[0]} rows"
        )
    steps = np.diff(t)
    if np.any(steps <= 0.0):
        k = int(np.argmax(steps <= 0.0))
        raise PelicanError(
            f"t must be strictly increasing; t[{k + 1}] = {float(t[k + 1])!r} <= t[{k}] = {float(t[k])!r}"
        )
    if limit and t.size > MAX_FRAMES:
        raise PelicanError(
            f"a trajectory of {t.size} samples is too long to animate (at most {MAX_FRAMES}); "
            "subsample it"
        )
    return Trajectory(t, np.ascontiguousarray(q))


def pose_at(t: Any, q: Any, time: Any) -> np.ndarray:
    """The configuration of the trajectory ``q(t)`` (N, 2) at ``time`` (s), shape (2,).

    Linear between samples, as an animation plays; ``time`` must lie in ``[t[0], t[-1]]``.
    """
    t, q = trajectory(t, q, limit=False)
    at = as_float_array("time", time)
    if at.ndim != 0:
        raise PelicanError(f"time must be one number (s), got shape {at.shape}")
    if not t[0] <= float(at) <= t[-1]:
        raise PelicanError(
            f"time {float(at):g} s is outside the trajectory, which runs from {t[0]:g} to "
            f"{t[-1]:g} s"
        )
    return np.array([np.interp(float(at), t, q[:, k]) for k in range(2)])


def decimate(q: np.ndarray, n: int = MAX_TRAIL) -> np.ndarray:
    """At most ``n`` rows of ``q``, evenly spread, the first and the last kept."""
    if len(q) <= n:
        return q
    return q[np.unique(np.linspace(0, len(q) - 1, n).round().astype(int))]


def resample(t: np.ndarray, q: np.ndarray, fps: float) -> Trajectory:
    """``q(t)`` at ``fps`` samples per second (linear), or as it is if sampled more coarsely."""
    step = 1.0 / fps
    if len(t) < 2 or np.min(np.diff(t)) >= step * (1.0 - 1e-9):
        return Trajectory(t, q)
    times = np.arange(t[0], t[-1], step)
    if t[-1] - times[-1] > 1e-9 * step:
        times = np.append(times, t[-1])
    if len(times) < 2:
        times = np.array([t[0], t[-1]])
    return Trajectory(times, np.stack([np.interp(times, t, q[:, k]) for k in range(2)], -1))
