"""pelican_pin.viz.inputs: poses and trajectories checked, and sampled as an animation plays."""

from __future__ import annotations

import numpy as np
import pytest

from pelican_pin import PelicanError, viz
from pelican_pin.viz.inputs import MAX_FRAMES, decimate, pose, resample, trajectory


def test_pose_at_a_time_is_linear_between_samples():
    t = np.linspace(0.0, 2.0, 11)
    q = np.stack([np.sin(t), 0.5 * t], -1)
    at = np.array([np.interp(1.3, t, q[:, 0]), np.interp(1.3, t, q[:, 1])])
    assert np.allclose(viz.pose_at(t, q, 1.3), at, atol=1e-15)
    assert np.array_equal(viz.pose_at(t, q, 2.0), q[-1])
    assert np.array_equal(viz.pose_at(t, q, 0.0), q[0])
    with pytest.raises(PelicanError, match="outside the trajectory"):
        viz.pose_at(t, q, 2.5)
    with pytest.raises(PelicanError, match="one number"):
        viz.pose_at(t, q, [1.0, 2.0])


def test_a_pose_and_a_trajectory_are_checked():
    assert pose([1, 2]).dtype == np.float64
    with pytest.raises(PelicanError, match=r"shape \(2,\)"):
        pose([[0.0, 0.0], [1.0, 1.0]])
    t, q = trajectory([0.0, 1.0], [[0.0, 0.0], [1.0, 1.0]])
    assert t.shape == (2,) and q.shape == (2, 2)
    with pytest.raises(PelicanError, match="too long to animate"):
        trajectory(np.arange(MAX_FRAMES + 1.0), np.zeros((MAX_FRAMES + 1, 2)))
    long = trajectory(np.arange(MAX_FRAMES + 1.0), np.zeros((MAX_FRAMES + 1, 2)), limit=False)
    assert len(long.t) == MAX_FRAMES + 1


def test_decimate_keeps_the_ends_and_at_most_n_rows():
    q = np.stack([np.arange(101.0), np.zeros(101)], -1)
    kept = decimate(q, 10)
    assert len(kept) <= 10 and kept[0, 0] == 0.0 and kept[-1, 0] == 100.0
    assert np.array_equal(decimate(q[:5], 10), q[:5])


def test_resample_at_a_rate_or_keep_a_coarser_recording():
    t = np.linspace(0.0, 1.0, 101)  # 100 samples per second
    q = np.stack([t, -t], -1)
    t10, q10 = resample(t, q, 10.0)
    assert np.allclose(t10, np.linspace(0.0, 1.0, 11)) and np.allclose(q10[:, 1], -t10)
    same = resample(t10, q10, 30.0)  # already coarser than 30 per second
    assert same.t is t10 and same.q is q10


def test_densify_puts_keyframes_at_most_a_step_apart_linearly_in_joint_space():
    from pelican_pin.viz.inputs import KEYFRAME_STEP, densify

    t = np.array([0.0, 1.0, 2.0, 2.5])
    q = np.array([[0.0, 0.0], [0.0, 3.0], [0.01, 3.0], [-4.5, 3.0]])
    d = densify(t, q)
    assert KEYFRAME_STEP == 0.05
    assert np.isin(t, d.t).all() and np.all(np.diff(d.t) > 0)
    np.testing.assert_array_equal(d.q[np.searchsorted(d.t, t)], q)  # the samples, kept
    assert np.abs(np.diff(d.q, axis=0)).max() <= 0.05 + 1e-12
    # 3, 0.01 and 4.51 rad: 60, 1 and 91 equal parts, on the straight segments
    assert len(d.t) == 60 + 1 + 91 + 1
    for k in range(2):
        np.testing.assert_allclose(d.q[:, k], np.interp(d.t, t, q[:, k]), rtol=0, atol=1e-13)
    same = densify(t[:2], np.array([[0.0, 0.0], [0.04, -0.05]]))
    assert same.t is not None and len(same.t) == 2  # already close enough: as it is


def test_densify_never_passes_the_frame_limit():
    from pelican_pin.viz.inputs import densify

    t = np.linspace(0.0, 100.0, 1000)
    q = np.stack([np.where(np.arange(1000) % 2, 3.0, -3.0), np.zeros(1000)], -1)  # 6 rad a step
    d = densify(t, q)
    assert len(d.t) <= MAX_FRAMES and len(d.t) > 0.95 * MAX_FRAMES
    assert np.isin(t, d.t).all()
