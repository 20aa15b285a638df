"""The poses and trajectories the viewer draws: checked, and sampled as an animation plays them.

A pose is one configuration ``q = [q1, q2]`` (rad, book convention); a trajectory is sample times
``t`` (N,), strictly increasing, s, with one configuration per time, ``q`` (N, 2). Between
samples the arm moves linearly in joint space: meshcat interpolates each link's placement
between keyframes (its position along a straight line, its rotation the short way round), so the
viewer first puts keyframes at most :data:`KEYFRAME_STEP` apart in each joint (:func:`densify`).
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
    "densify",
    "frame_times",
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

    Linear between samples in joint space, as an animation plays (to :data:`KEYFRAME_STEP`'s
    chord: :func:`densify`); ``time`` must lie in ``[t[0], t[-1]]``.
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


#: The largest change of a joint angle (rad) between two keyframes. meshcat moves a link's
#: origin along the chord between its keyframe positions while the link before it turns: the
#: elbow and the tip leave the arc by at most ``r Δ² / 8``, here 0.65 mm at the tip (r = 0.52 m,
#: Δ = 0.1 rad for q1 + q2), where samples 3 rad apart had detached link 2 by 0.24 m.
KEYFRAME_STEP = 0.05


def densify(t: np.ndarray, q: np.ndarray, step: float = KEYFRAME_STEP) -> Trajectory:
    """``q(t)`` with samples added, linearly in joint space, so that no joint moves more than
    ``step`` rad between two (the given samples kept); at most :data:`MAX_FRAMES` samples in
    all (then the steps are as even as that allows)."""
    moves = np.abs(np.diff(q, axis=0)).max(axis=1)
    parts = np.maximum(np.ceil(moves / step), 1.0)
    extra = parts.sum() - len(moves)
    room = MAX_FRAMES - len(t)
    if extra > room:  # as many as fit, shared in proportion to each interval's move
        parts = np.maximum(np.floor(1.0 + (parts - 1.0) * room / extra), 1.0)
    if parts.max() <= 1.0:
        return Trajectory(t, q)
    n = parts.astype(int)
    starts = np.repeat(np.arange(len(n)), n)
    within = np.arange(starts.size) - np.repeat(np.cumsum(n) - n, n)
    frac = (within / np.repeat(n, n))[:, None]
    tt = np.append(t[starts] + frac[:, 0] * (t[starts + 1] - t[starts]), t[-1])
    qq = np.vstack([q[starts] + frac * (q[starts + 1] - q[starts]), q[-1:]])
    return Trajectory(tt, qq)


def decimate(q: np.ndarray, n: int = MAX_TRAIL) -> np.ndarray:
    """At most ``n`` rows of ``q``, evenly spread, the first and the last kept."""
    if len(q) <= n:
        return q
    return q[np.unique(np.linspace(0, len(q) - 1, n).round().astype(int))]


def frame_times(start: float, end: float, fps: float) -> np.ndarray:
    """Times every ``1/fps`` s from ``start``, and ``end`` (at least the two ends)."""
    step = 1.0 / fps
    times = np.arange(start, end, step)
    if len(times) == 0 or end - times[-1] > 1e-9 * step:
        times = np.append(times, end)
    if len(times) < 2:
        times = np.array([start, end])
    return times


def resample(t: np.ndarray, q: np.ndarray, fps: float) -> Trajectory:
    """``q(t)`` at ``fps`` samples per second (linear), or as it is if sampled more coarsely."""
    step = 1.0 / fps
    if len(t) < 2 or np.min(np.diff(t)) >= step * (1.0 - 1e-9):
        return Trajectory(t, q)
    times = frame_times(t[0], t[-1], fps)
    return Trajectory(times, np.stack([np.interp(times, t, q[:, k]) for k in range(2)], -1))
