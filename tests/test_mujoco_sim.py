"""The independent cross-check: the shipped URDF in MuJoCo against pelican_pin's simulator.

MuJoCo has its own URDF reader and its own dynamics; where it agrees with the book's closed
form (pelican_pin.analytic) and with pelican_pin.sim, neither shares a bug with the other.
The first tests pin down how MuJoCo reads the URDF by default (what mujoco_sim.mujoco_model
undoes).
"""

import math

import mujoco
import numpy as np
import pytest

import book
from pelican_pin import analytic, control, mujoco_sim, sim, urdf_path

STATE = (np.array([1.0, -0.5]), np.array([0.5, 2.0]))  # swings over ±1.5 rad in 1 s


@pytest.fixture(scope="module")
def raw():
    """The shipped URDF exactly as MuJoCo reads it with its defaults."""
    return mujoco.MjModel.from_xml_path(str(urdf_path()))


def test_default_reading_gravity_and_joints(raw):
    assert np.array_equal(raw.opt.gravity, [0.0, 0.0, -9.81])  # MuJoCo's default, world -z
    assert raw.nq == raw.nv == 2 and raw.nu == 0  # two hinges, no actuators
    assert [raw.joint(i).name for i in range(2)] == ["shoulder", "elbow"]
    assert (raw.jnt_type == mujoco.mjtJoint.mjJNT_HINGE).all()
    assert not raw.dof_damping.any() and not raw.dof_armature.any()
    assert not raw.dof_frictionloss.any()
    # world is MuJoCo's world body; base_link and tip are fused (fixed joints)
    assert [raw.body(i).name for i in range(raw.nbody)] == ["world", "link1", "link2"]
    # the effort limits become actuator force ranges (no actuators use them)
    assert np.array_equal(raw.jnt_actfrcrange, [[-150.0, 150.0], [-15.0, 15.0]])
    assert raw.jnt_limited.all()  # the ±π position limits are limit constraints


def test_default_reading_differs_from_the_urdf(raw):
    """Why mujoco_model() exists: MuJoCo's defaults change the Pelican's dynamics."""
    # inertiafromgeom="auto" infers mass from geometry for links without <inertial>: the shipped
    # URDF gives the tip an explicit zero mass, so MuJoCo reads the book's masses by default
    np.testing.assert_array_equal(raw.body_mass, [0.0, book.M1, book.M2])
    # every geom collides, and the base (fused into the world body, where parent filtering
    # does not apply) overlaps link 1's bar: in contact at every configuration
    d = mujoco.MjData(raw)
    rng = np.random.default_rng(3)
    for q in rng.uniform(-math.pi, math.pi, (20, 2)):
        d.qpos[:] = q
        mujoco.mj_forward(raw, d)
        assert d.ncon > 0
    # so a passive run read this way (contacts on) is far from the book's arm
    rk4 = mujoco.MjModel.from_xml_path(str(urdf_path()))
    rk4.opt.integrator, rk4.opt.timestep = mujoco.mjtIntegrator.mjINT_RK4, 1e-3
    _, q, _ = mujoco_sim.mujoco_simulate(*STATE, 1.0, model=rk4)
    ours = sim.simulate(control.Passive(), *STATE, 1.0)
    assert np.abs(q - ours.q).max() > 0.5


@pytest.fixture(scope="module")
def mj():
    return mujoco_sim.mujoco_model()


def test_mujoco_model_is_the_book_arm(mj):
    assert np.allclose(mj.body_mass[1:], [book.M1, book.M2], rtol=1e-12, atol=0)
    # MuJoCo stores principal inertias in a rotated frame; izz of the URDF is one of them
    assert book.I1 in mj.body_inertia[1] and book.I2 in mj.body_inertia[2]
    assert np.allclose(mj.body_ipos[1:], [[0, -book.LC1, 0], [0, -book.LC2, 0]], atol=1e-15)
    assert np.allclose(mj.body_pos[2], [0, -book.L1, 0], atol=1e-15)
    assert mj.opt.timestep == 1e-3 and mj.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    d = mujoco.MjData(mj)
    mujoco.mj_forward(mj, d)
    assert d.ncon == 0 and d.nefc == 0  # no contacts, no limit constraints


def test_forward_dynamics_agree_at_many_states(mj, rng):
    d = mujoco.MjData(mj)
    q = rng.uniform(-1.5 * math.pi, 1.5 * math.pi, (500, 2))  # beyond ±π: no limits apply
    dq = rng.uniform(-6.0, 6.0, (500, 2))
    tau = rng.uniform(-1.0, 1.0, (500, 2)) * book.TAU_MAX
    ours = analytic.forward_dynamics(q, dq, tau)
    theirs = np.empty_like(ours)
    for i in range(500):
        d.qpos[:], d.qvel[:], d.qfrc_applied[:] = q[i], dq[i], tau[i]
        mujoco.mj_forward(mj, d)
        theirs[i] = d.qacc
    # q̈ reaches ~1e3 rad/s² (15 N m on the elbow's ~0.01 kg m²); two float64 solves of a
    # system with cond(M) < 40 agree to ~1e-14 relative: measured 6e-12 rad/s² absolute
    assert np.abs(ours - theirs).max() < 1e-10 * (1.0 + np.abs(ours).max())
    assert np.abs(ours).max() > 100.0


def test_passive_motion_agrees_over_one_second(mj):
    t, q, dq = mujoco_sim.mujoco_simulate(*STATE, 1.0, model=mj)
    ours = sim.simulate(control.Passive(), *STATE, 1.0, dt=1e-3, method="rk4")
    ref = sim.simulate(control.Passive(), *STATE, 1.0, dt=1e-3, method="dop853")
    assert np.allclose(t, ours.t, atol=1e-12)
    assert np.ptp(q, axis=0).min() > 1.0  # a real swing of both joints
    # same ODE, same classic RK4, same 1 ms step: they differ only by rounding, amplified by
    # the arm's sensitivity (~e^(2/s · 1 s)); measured 2e-14 rad
    assert np.abs(q - ours.q).max() < 1e-10
    assert np.abs(dq - ours.dq).max() < 1e-9
    # against the DOP853 reference, MuJoCo's RK4 carries RK4's own O(dt⁴) global error:
    # measured 6e-10 rad at 1 ms
    assert np.abs(q - ref.q).max() < 1e-8
    # with a constant torque (held over each step by both) the agreement is the same
    tau = np.array([4.0, -0.5])
    t, q, _ = mujoco_sim.mujoco_simulate(*STATE, 1.0, tau=tau, model=mj)
    ours = sim.simulate(lambda t, q, dq: tau, *STATE, 1.0)
    assert np.abs(q - ours.q).max() < 1e-10


def test_semi_implicit_euler_is_the_same_scheme():
    """MuJoCo's default integrator is semi-implicit Euler, the same as method='euler'."""
    m = mujoco_sim.mujoco_model(integrator="euler")
    _, q, _ = mujoco_sim.mujoco_simulate(*STATE, 1.0, model=m)
    ours = sim.simulate(control.Passive(), *STATE, 1.0, method="euler")
    assert np.abs(q - ours.q).max() < 1e-10  # measured 5e-14 rad
    ref = sim.simulate(control.Passive(), *STATE, 1.0, method="dop853")
    assert np.abs(q - ref.q).max() > 1e-3  # first order: far from the reference


def test_each_correction_matters():
    ref = sim.simulate(control.Passive(), *STATE, 1.0, method="dop853")
    _, q, _ = mujoco_sim.mujoco_simulate(*STATE, 1.0, model=mujoco_sim.mujoco_model(contacts=True))
    assert np.abs(q - ref.q).max() > 0.5
    # limits only matter when a joint reaches ±π: a start near the limit shows it
    start = (np.array([0.0, 3.0]), np.array([0.0, 3.0]))
    _, q_lim, _ = mujoco_sim.mujoco_simulate(
        *start, 0.5, model=mujoco_sim.mujoco_model(joint_limits=True)
    )
    _, q_free, _ = mujoco_sim.mujoco_simulate(*start, 0.5, model=mujoco_sim.mujoco_model())
    assert np.abs(q_free[:, 1]).max() > math.pi + 0.1
    assert np.abs(q_lim[:, 1]).max() < math.pi + 0.05 and np.abs(q_free - q_lim).max() > 0.1


def test_inertia_from_geometry_matters_for_a_tip_without_inertial(tmp_path):
    # a URDF whose tip link has no <inertial>: MuJoCo's default adds the 15 mm sphere at water
    # density to link 2; mujoco_model() switches that inference off
    text = urdf_path().read_text(encoding="utf-8")
    start = text.index('<link name="tip">') + len('<link name="tip">')
    end = text.index("</inertial>", start) + len("</inertial>")
    stripped = tmp_path / "no_tip_inertial.urdf"
    stripped.write_text(text[:start] + text[end:], encoding="utf-8")
    sphere = 1000.0 * 4.0 / 3.0 * math.pi * 0.015**3
    auto = mujoco_sim.mujoco_model(stripped, inertia_from_geometry=True)
    assert auto.body_mass[2] == pytest.approx(book.M2 + sphere, rel=1e-12)
    np.testing.assert_array_equal(
        mujoco_sim.mujoco_model(stripped).body_mass, [0.0, book.M1, book.M2]
    )


def test_mujoco_helpers_reject_bad_input():
    from pelican_pin import PelicanError

    with pytest.raises(PelicanError, match="unknown MuJoCo integrator"):
        mujoco_sim.mujoco_model(integrator="rk45")
    with pytest.raises(PelicanError, match="timestep must be a number > 0"):
        mujoco_sim.mujoco_model(timestep=0.0)
    with pytest.raises(PelicanError, match="cannot read URDF file"):
        mujoco_sim.mujoco_model("no/such/file.urdf")
    with pytest.raises(PelicanError, match="runs one state"):
        mujoco_sim.mujoco_simulate(np.zeros((3, 2)), np.zeros(2), 1.0)
