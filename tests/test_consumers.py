"""Other URDF consumers: PyBullet and Drake read the shipped URDF as the book's arm.

Each test loads ``urdf/pelican.urdf`` with exactly the calls of the README's table "Loading the
Pelican elsewhere" and compares the consumer's M, g and τ with the book: with
``pelican_pin.analytic`` at seeded random states, and at a few states with the book's formulas
evaluated here from Table 5.1 (``book.py``), independently of the package. The traps the README
names are pinned down too, so that a consumer changing its behaviour fails a test. Each test is
skipped, with the reason, when its consumer is not installed (the optional extra ``consumers``).

Tolerances: the entries compared are at most 0.36 kg m² (M), 12 N m (g) and 28 N m (τ); both
sides are float64 evaluations of a few dozen operations in different orders, so they agree to a
few ulp of those sizes (measured, either consumer: 2e-16 for M, 5e-15 for g, 7e-15 for τ). A
wrong number in the URDF moves them by far more: a 1 % change of the smallest Table 5.1 entry
(I2) moves M22 by 1.2e-4. ``TOL = 1e-10`` leaves room for other platforms and builds.
"""

import math

import numpy as np
import pytest

import book
from pelican_pin import analytic, urdf_path

TOL = 1e-10
N = 300  # random states per comparison


def _states(rng, n=N):
    """Angles over the whole joint range, speeds of a few rad/s, accelerations of tens."""
    q = rng.uniform(-math.pi, math.pi, (n, 2))
    return q, rng.uniform(-6.0, 6.0, (n, 2)), rng.uniform(-50.0, 50.0, (n, 2))


# --- the book's formulas from Table 5.1, written out here (eqs. 5.3, 5.4) -----------------------


def book_M(q):
    c2 = math.cos(q[1])
    m11 = (
        book.M1 * book.LC1**2
        + book.M2 * (book.L1**2 + book.LC2**2 + 2 * book.L1 * book.LC2 * c2)
        + book.I1
        + book.I2
    )
    m12 = book.M2 * (book.LC2**2 + book.L1 * book.LC2 * c2) + book.I2
    return np.array([[m11, m12], [m12, book.M2 * book.LC2**2 + book.I2]])


def book_g(q):
    g12 = book.M2 * book.LC2 * book.G * math.sin(q[0] + q[1])
    return np.array([(book.M1 * book.LC1 + book.M2 * book.L1) * book.G * math.sin(q[0]) + g12, g12])


def book_tau(q, dq, ddq):
    h = book.M2 * book.L1 * book.LC2 * math.sin(q[1])
    c_dq = np.array([-h * (2 * dq[0] * dq[1] + dq[1] ** 2), h * dq[0] ** 2])
    return book_M(q) @ ddq + c_dq + book_g(q)


#: A few states for the hand formulas: hanging, stretched horizontally, elbow at a right angle,
#: folded over, and a generic one.
HAND_STATES = [
    ((0.0, 0.0), (0.0, 0.0), (1.5, -2.0)),
    ((math.pi / 2, 0.0), (0.0, 0.0), (0.0, 0.0)),
    ((0.0, math.pi / 2), (1.0, -1.0), (0.5, 0.5)),
    ((-2.5, math.pi), (0.3, 2.0), (-4.0, 7.0)),
    ((0.4, -1.1), (1.3, -0.7), (2.0, 3.0)),
]


# --- PyBullet -----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def pybullet():
    return pytest.importorskip(
        "pybullet", reason="PyBullet is not installed (pip install 'pelican-pin[consumers]')"
    )


@pytest.fixture(scope="module")
def bullet(pybullet):
    """The README's calls: DIRECT mode, gravity set, inertias from the file; disconnected after."""
    p = pybullet
    client = p.connect(p.DIRECT)
    try:
        p.setGravity(0, 0, -9.81, physicsClientId=client)
        body = p.loadURDF(
            str(urdf_path()), flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client
        )
        yield p, client, body
    finally:
        p.disconnect(client)


def _bullet_dynamics(bullet, q, dq, ddq):
    """M, g, τ from PyBullet. Its numpy bridge crashes under numpy 2: plain lists only."""
    p, client, body = bullet
    q, dq, ddq = (np.asarray(v, dtype=float).tolist() for v in (q, dq, ddq))
    M = np.array(p.calculateMassMatrix(body, q, physicsClientId=client))
    g = np.array(
        p.calculateInverseDynamics(body, q, [0.0, 0.0], [0.0, 0.0], physicsClientId=client)
    )
    tau = np.array(p.calculateInverseDynamics(body, q, dq, ddq, physicsClientId=client))
    return M, g, tau


def test_pybullet_reads_two_revolute_joints_on_a_fixed_base(bullet):
    p, client, body = bullet
    joints = [p.getJointInfo(body, j, physicsClientId=client) for j in range(4)]
    assert p.getNumJoints(body, physicsClientId=client) == 4
    assert [(j[1], j[2]) for j in joints] == [
        (b"world_to_base", p.JOINT_FIXED),
        (b"shoulder", p.JOINT_REVOLUTE),
        (b"elbow", p.JOINT_REVOLUTE),
        (b"tip_joint", p.JOINT_FIXED),
    ]
    assert p.getDynamicsInfo(body, -1, physicsClientId=client)[0] == 0.0  # world: fixed base
    for link, mass, izz in ((1, book.M1, book.I1), (2, book.M2, book.I2)):
        info = p.getDynamicsInfo(body, link, physicsClientId=client)
        assert info[0] == mass and info[2][2] == izz


def test_pybullet_matches_the_analytic_model(bullet, rng):
    q, dq, ddq = _states(rng)
    err = np.zeros(3)
    for i in range(N):
        M, g, tau = _bullet_dynamics(bullet, q[i], dq[i], ddq[i])
        err = np.maximum(
            err,
            [
                np.abs(M - analytic.inertia(q[i])).max(),
                np.abs(g - analytic.gravity(q[i])).max(),
                np.abs(tau - analytic.torque(q[i], dq[i], ddq[i])).max(),
            ],
        )
    assert (err < TOL).all(), err


@pytest.mark.parametrize(("q", "dq", "ddq"), HAND_STATES)
def test_pybullet_matches_the_book_by_hand(bullet, q, dq, ddq):
    M, g, tau = _bullet_dynamics(bullet, q, dq, ddq)
    np.testing.assert_allclose(M, book_M(q), rtol=0, atol=TOL)
    np.testing.assert_allclose(g, book_g(q), rtol=0, atol=TOL)
    np.testing.assert_allclose(tau, book_tau(q, dq, np.array(ddq)), rtol=0, atol=TOL)


def test_pybullet_gives_the_books_printed_bounds(bullet):
    M, _, _ = _bullet_dynamics(bullet, (0.0, 0.0), (0.0, 0.0), (0.0, 0.0))
    _, g, _ = _bullet_dynamics(bullet, (math.pi / 2, 0.0), (0.0, 0.0), (0.0, 0.0))
    assert round(2 * M[0, 0], 4) == book.LAMBDA_MAX_M  # Table 5.2: λMax{M} = n · M11(0)
    assert abs(2 * g[0] - book.K_G) < 0.006  # kg = n · g1(π/2, 0): 23.935, printed 23.94


def test_pybullet_traps(pybullet):
    """What the README warns about: zero default gravity, inertias from the collision boxes."""
    p = pybullet
    client = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(str(urdf_path()), physicsClientId=client)  # no flag, no setGravity
        q = [math.pi / 2, 0.0]
        g = p.calculateInverseDynamics(body, q, [0.0, 0.0], [0.0, 0.0], physicsClientId=client)
        assert g == (0.0, 0.0)  # PyBullet's default gravity is zero
        izz = p.getDynamicsInfo(body, 1, physicsClientId=client)[2][2]
        assert izz == pytest.approx(0.0388, abs=1e-4)  # from link 1's box, not Table 5.1's I1
        assert abs(izz - book.I1) > 0.08
    finally:
        p.disconnect(client)


# --- Drake --------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def drake():
    """The README's calls: a continuous plant, the URDF parsed, finalised; one context."""
    pytest.importorskip(
        "pydrake", reason="Drake is not installed (pip install 'pelican-pin[consumers]')"
    )
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(time_step=0.0)
    Parser(plant).AddModels(str(urdf_path()))
    plant.Finalize()
    return plant, plant.CreateDefaultContext()


def _drake_dynamics(drake, q, dq, ddq):
    """M, g, τ from Drake; gravity enters the inverse dynamics only as a force element."""
    from pydrake.multibody.tree import MultibodyForces

    plant, context = drake
    plant.SetPositions(context, np.asarray(q, dtype=float))
    plant.SetVelocities(context, np.asarray(dq, dtype=float))
    M = plant.CalcMassMatrix(context)
    g = -plant.CalcGravityGeneralizedForces(context)
    forces = MultibodyForces(plant)
    plant.CalcForceElementsContribution(context, forces)
    tau = plant.CalcInverseDynamics(context, np.asarray(ddq, dtype=float), forces)
    return M, g, tau


def test_drake_reads_world_as_its_world_body(drake):
    plant, _ = drake
    assert plant.num_positions() == plant.num_velocities() == 2
    assert plant.GetBodyByName("base_link").name() == "base_link"
    assert plant.world_body().name() == "world"  # the URDF's root link is Drake's world
    np.testing.assert_array_equal(plant.gravity_field().gravity_vector(), [0.0, 0.0, -9.81])
    assert plant.GetBodyByName("link1").default_mass() == book.M1
    assert plant.GetBodyByName("link2").default_mass() == book.M2


def test_drake_matches_the_analytic_model(drake, rng):
    q, dq, ddq = _states(rng)
    err = np.zeros(4)
    for i in range(N):
        M, g, tau = _drake_dynamics(drake, q[i], dq[i], ddq[i])
        bias = drake[0].CalcBiasTerm(drake[1])  # C(q, q̇) q̇
        err = np.maximum(
            err,
            [
                np.abs(M - analytic.inertia(q[i])).max(),
                np.abs(g - analytic.gravity(q[i])).max(),
                np.abs(tau - analytic.torque(q[i], dq[i], ddq[i])).max(),
                np.abs(bias - analytic.coriolis(q[i], dq[i]) @ dq[i]).max(),
            ],
        )
    assert (err < TOL).all(), err


@pytest.mark.parametrize(("q", "dq", "ddq"), HAND_STATES)
def test_drake_matches_the_book_by_hand(drake, q, dq, ddq):
    M, g, tau = _drake_dynamics(drake, q, dq, ddq)
    np.testing.assert_allclose(M, book_M(q), rtol=0, atol=TOL)
    np.testing.assert_allclose(g, book_g(q), rtol=0, atol=TOL)
    np.testing.assert_allclose(tau, book_tau(q, dq, np.array(ddq)), rtol=0, atol=TOL)


def test_drake_trap_inverse_dynamics_without_force_elements_has_no_gravity(drake):
    from pydrake.multibody.tree import MultibodyForces

    plant, context = drake
    q = np.array([math.pi / 2, 0.0])
    plant.SetPositions(context, q)
    plant.SetVelocities(context, np.zeros(2))
    bare = plant.CalcInverseDynamics(context, np.zeros(2), MultibodyForces(plant))
    np.testing.assert_array_equal(bare, [0.0, 0.0])  # empty MultibodyForces: no gravity at all
    assert np.abs(book_g(q)).min() > 0.4
