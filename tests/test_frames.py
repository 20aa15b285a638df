"""pelican_pin.frames against Pinocchio's own frames: data.oMf, frame Jacobians and velocities.

Book quantities are written out here from the book's kinematics (5.1), (5.2), independently
of the package's analytic face; world quantities come from Pinocchio on the shipped URDF.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

import book
from pelican_pin import PelicanError, frames

TOL = 1e-14  # float64 rounding of sums of a few products of size <= 1


def book_fk(q: np.ndarray) -> np.ndarray:
    """(5.1): the tip in the book frame, (..., 2)."""
    q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
    return np.stack(
        [
            book.L1 * np.sin(q1) + book.L2 * np.sin(q12),
            -book.L1 * np.cos(q1) - book.L2 * np.cos(q12),
        ],
        -1,
    )


def book_jacobian3(q: np.ndarray) -> np.ndarray:
    """(5.2) with the planar angular-rate row of the tip: rows ẋ, ẏ, ω; shape (3, 2)."""
    q1, q12 = q[0], q[0] + q[1]
    c1, s1, c12, s12 = np.cos(q1), np.sin(q1), np.cos(q12), np.sin(q12)
    return np.array(
        [
            [book.L1 * c1 + book.L2 * c12, book.L2 * c12],
            [book.L1 * s1 + book.L2 * s12, book.L2 * s12],
            [1.0, 1.0],
        ]
    )


@pytest.fixture
def states(rng) -> np.ndarray:
    return np.concatenate(
        [rng.uniform(-np.pi, np.pi, (40, 2)), [[0.0, 0.0], [np.pi / 2, 0.0], [np.pi, -np.pi]]]
    )


def test_the_transform_is_pinocchio_s_base_link_placement(model):
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.zeros(2))
    base = data.oMf[model.getFrameId("base_link")]
    assert np.allclose(base.homogeneous, frames.T_WORLD_BASE, atol=1e-15)
    assert np.allclose(base.rotation, frames.R_WORLD_BASE, atol=1e-15)
    assert np.allclose(base.translation, frames.P_WORLD_BASE, atol=0.0)
    # +π/2 about world x: book y (up) is world z, book z (the joint axes) is world -y.
    assert np.array_equal(frames.R_WORLD_BASE @ [0, 1, 0], [0, 0, 1])
    assert np.array_equal(frames.R_WORLD_BASE @ [0, 0, 1], [0, -1, 0])
    assert np.allclose(frames.R_WORLD_BASE, pin.rpy.rpyToMatrix(np.pi / 2, 0.0, 0.0), atol=1e-15)
    for const in (frames.T_WORLD_BASE, frames.R_WORLD_BASE, frames.P_WORLD_BASE):
        with pytest.raises(ValueError, match="read-only"):
            const[0, ...] = 7.0


def test_points_match_pinocchio_frames(model, states):
    data = model.createData()
    tip, link2 = model.getFrameId("tip"), model.getFrameId("link2")
    for q in states:
        pin.framesForwardKinematics(model, data, q)
        world_tip = data.oMf[tip].translation
        assert np.allclose(frames.points_book_to_world(book_fk(q)), world_tip, atol=TOL)
        assert np.allclose(
            frames.points_world_to_book(world_tip, planar=True), book_fk(q), atol=TOL
        )
        assert np.allclose(frames.points_world_to_book(world_tip)[2], 0.0, atol=TOL)  # in the plane
        elbow = [book.L1 * np.sin(q[0]), -book.L1 * np.cos(q[0]), 0.0]  # link2's origin
        assert np.allclose(
            frames.points_world_to_book(data.oMf[link2].translation), elbow, atol=TOL
        )


def test_points_are_batched_and_round_trip(rng):
    p = rng.uniform(-1.0, 1.0, (4, 5, 3))
    world = frames.points_book_to_world(p)
    assert world.shape == (4, 5, 3)
    assert np.allclose(
        world[2, 3], frames.T_WORLD_BASE[:3, :3] @ p[2, 3] + frames.T_WORLD_BASE[:3, 3]
    )
    assert np.allclose(frames.points_world_to_book(world), p, atol=TOL)
    planar = frames.points_book_to_world(p[..., :2])
    assert np.allclose(planar[..., 1], 0.0) and np.allclose(planar[..., [0, 2]], p[..., :2])
    assert frames.points_world_to_book([1.0, 2.0, 3.0], planar=True).tolist() == [1.0, 3.0]
    assert frames.points_book_to_world([1, 2]).dtype == np.float64  # integers are upcast


def test_jacobians_match_pinocchio_local_world_aligned(model, states):
    data = model.createData()
    tip = model.getFrameId("tip")
    for q in states:
        J6 = pin.computeFrameJacobian(model, data, q, tip, pin.LOCAL_WORLD_ALIGNED)
        J3 = book_jacobian3(q)
        assert np.allclose(frames.jacobian_book_to_world(J3), J6, atol=TOL)
        assert np.allclose(frames.jacobian_world_to_book(J6), J3, atol=TOL)
        assert np.allclose(frames.jacobian_book_to_world(J3[:2]), J6[:3], atol=TOL)
        assert np.allclose(frames.jacobian_world_to_book(J6[:3]), J3[:2], atol=TOL)
        # The sign the helpers rest on: the planar rate q̇1 + q̇2 is world -ω_y.
        assert np.allclose(J6[3:], [[0.0, 0.0], [-1.0, -1.0], [0.0, 0.0]], atol=TOL)
    batch = np.stack([book_jacobian3(q) for q in states]).reshape(-1, 1, 3, 2)
    assert frames.jacobian_book_to_world(batch).shape == (len(states), 1, 6, 2)


def test_velocities_match_pinocchio_frame_velocities(model, states, rng):
    data = model.createData()
    tip, link1 = model.getFrameId("tip"), model.getFrameId("link1")
    for q in states:
        dq = rng.uniform(-3.0, 3.0, 2)
        pin.forwardKinematics(model, data, q, dq)
        pin.updateFramePlacements(model, data)
        m = pin.getFrameVelocity(model, data, tip, pin.LOCAL_WORLD_ALIGNED)
        world = np.concatenate([m.linear, m.angular])
        planar = np.append(book_jacobian3(q)[:2] @ dq, dq.sum())
        assert np.allclose(frames.velocity_book_to_world(planar), world, atol=TOL)
        assert np.allclose(frames.velocity_world_to_book(world), planar, atol=TOL)
        assert np.allclose(frames.velocity_book_to_world(planar[:2]), m.linear, atol=TOL)
        assert np.allclose(frames.velocity_world_to_book(m.linear), planar[:2], atol=TOL)
        w1 = pin.getFrameVelocity(model, data, link1, pin.LOCAL_WORLD_ALIGNED).angular
        assert np.allclose(w1, [0.0, -dq[0], 0.0], atol=TOL)  # link 1 turns at q̇1 = -ω_y


@pytest.mark.parametrize(
    ("call", "arg", "match"),
    [
        (frames.points_book_to_world, np.zeros(4), r"\(\.\.\., 2\)"),
        (frames.points_world_to_book, np.zeros(2), r"\(\.\.\., 3\)"),
        (frames.points_book_to_world, 1.0, "shape"),
        (frames.points_book_to_world, [np.nan, 0.0], "NaN"),
        (frames.velocity_book_to_world, np.zeros(6), "book"),
        (frames.velocity_world_to_book, np.zeros(2), "world"),
        (frames.jacobian_book_to_world, np.zeros(2), "shape"),
        (frames.jacobian_book_to_world, np.zeros((6, 2)), "book"),
        (frames.jacobian_world_to_book, np.zeros((2, 2)), "world"),
        (frames.velocity_world_to_book, "up", "real numbers"),
    ],
)
def test_bad_input_is_a_pelican_error(call, arg, match):
    with pytest.raises(PelicanError, match=match):
        call(arg)


def test_planar_must_be_a_flag():
    with pytest.raises(PelicanError, match="planar"):
        frames.points_world_to_book(np.zeros(3), planar="yes")


def test_importing_frames_stays_light():
    code = "import sys, pelican_pin.frames; print('pinocchio' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False"
