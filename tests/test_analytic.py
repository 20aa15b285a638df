"""The analytic face against the book's formulas written out here, finite differences and itself.

The reference below is the book's chapter 5 transcribed once more, in scalar ``math``, from the
constants of ``tests/book.py``: direct kinematics (5.1), energies (5.1)-(5.2), the dynamics
(5.3)-(5.4) in their expanded form, the compact form's ``M``, ``C``, ``g`` and the exercise's
``C``. The package is never used to compute an expected value.

Two arms are used: the book's (Table 5.1, called through the package's default parameters, so a
wrong number in ``PELICAN`` fails) and an asymmetric variant. The book has ``l1 = l2``, so a
formula with ``l1`` and ``l2`` swapped would still give the book's numbers; the variant, with
every parameter different, tells such formulas apart.
"""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import book
from pelican_pin import PELICAN, PelicanError, PelicanParams, pin_face
from pelican_pin import analytic as A
from pelican_pin.quantities import FACE_QUANTITIES
from states import ARG_KINDS, VARIANT, make_arg

BOOK = book.TABLE_5_1
VARIANT_PARAMS = PelicanParams(**VARIANT)
PI = math.pi
HAND_Q = [
    (0.0, 0.0),
    (PI / 2, 0.0),
    (PI, 0.0),
    (0.0, PI),
    (-PI / 2, PI / 2),
    (0.7, 0.0),
    (1.0, -PI),
]
# Deterministic property tests: no example database, the same examples on every run.
PROPERTY = settings(max_examples=150, derandomize=True, database=None, deadline=None)


# --- the book's model, written out -------------------------------------------------------------


class Book:
    """Chapter 5 of the book for one set of parameters, one state at a time (plain floats)."""

    def __init__(self, p):
        self.__dict__.update(p)

    def h(self, q):
        return self.m2 * self.l1 * self.lc2 * math.sin(q[1])

    def fk(self, q):
        q1, q12 = q[0], q[0] + q[1]
        return [
            self.l1 * math.sin(q1) + self.l2 * math.sin(q12),
            -self.l1 * math.cos(q1) - self.l2 * math.cos(q12),
        ]

    def jacobian(self, q):
        q1, q12 = q[0], q[0] + q[1]
        l1, l2 = self.l1, self.l2
        return [
            [l1 * math.cos(q1) + l2 * math.cos(q12), l2 * math.cos(q12)],
            [l1 * math.sin(q1) + l2 * math.sin(q12), l2 * math.sin(q12)],
        ]

    def jacobian_dot(self, q, dq):
        q1, q12 = q[0], q[0] + q[1]
        w1, w12 = dq[0], dq[0] + dq[1]
        l1, l2 = self.l1, self.l2
        return [
            [-l1 * math.sin(q1) * w1 - l2 * math.sin(q12) * w12, -l2 * math.sin(q12) * w12],
            [l1 * math.cos(q1) * w1 + l2 * math.cos(q12) * w12, l2 * math.cos(q12) * w12],
        ]

    def inertia(self, q):
        c2 = math.cos(q[1])
        m11 = (
            self.m1 * self.lc1**2
            + self.m2 * (self.l1**2 + self.lc2**2 + 2 * self.l1 * self.lc2 * c2)
            + self.I1
            + self.I2
        )
        m12 = self.m2 * (self.lc2**2 + self.l1 * self.lc2 * c2) + self.I2
        m22 = self.m2 * self.lc2**2 + self.I2
        return [[m11, m12], [m12, m22]]

    def inertia_dot(self, q, dq):
        # The book's partial derivatives: dM11/dq2 = -2 m2 l1 lc2 sin q2, dM12/dq2 = -m2 l1 lc2
        # sin q2, nothing depends on q1, M22 is constant.
        d11 = -2 * self.m2 * self.l1 * self.lc2 * math.sin(q[1])
        d12 = -self.m2 * self.l1 * self.lc2 * math.sin(q[1])
        return [[d11 * dq[1], d12 * dq[1]], [d12 * dq[1], 0.0]]

    def coriolis(self, q, dq):
        h = self.h(q)
        return [[-h * dq[1], -h * (dq[0] + dq[1])], [h * dq[0], 0.0]]

    def coriolis_exercise(self, q, dq):
        h = self.h(q)
        return [[-2 * h * dq[1], -h * dq[1]], [h * dq[0], 0.0]]

    def gravity(self, q):
        g12 = self.m2 * self.lc2 * self.g * math.sin(q[0] + q[1])
        return [(self.m1 * self.lc1 + self.m2 * self.l1) * self.g * math.sin(q[0]) + g12, g12]

    def torque(self, q, dq, ddq):
        # Equations (5.3) and (5.4), term by term.
        m1, m2, l1, lc1, lc2, I1, I2, g = (
            self.m1,
            self.m2,
            self.l1,
            self.lc1,
            self.lc2,
            self.I1,
            self.I2,
            self.g,
        )
        c2, s2 = math.cos(q[1]), math.sin(q[1])
        tau1 = (
            (m1 * lc1**2 + m2 * l1**2 + m2 * lc2**2 + 2 * m2 * l1 * lc2 * c2 + I1 + I2) * ddq[0]
            + (m2 * lc2**2 + m2 * l1 * lc2 * c2 + I2) * ddq[1]
            - 2 * m2 * l1 * lc2 * s2 * dq[0] * dq[1]
            - m2 * l1 * lc2 * s2 * dq[1] ** 2
            + (m1 * lc1 + m2 * l1) * g * math.sin(q[0])
            + m2 * g * lc2 * math.sin(q[0] + q[1])
        )
        tau2 = (
            (m2 * lc2**2 + m2 * l1 * lc2 * c2 + I2) * ddq[0]
            + (m2 * lc2**2 + I2) * ddq[1]
            + m2 * l1 * lc2 * s2 * dq[0] ** 2
            + m2 * g * lc2 * math.sin(q[0] + q[1])
        )
        return [tau1, tau2]

    def nonlinear_effects(self, q, dq):
        return self.torque(q, dq, [0.0, 0.0])

    def forward_dynamics(self, q, dq, tau):
        (a, b), (_, d) = self.inertia(q)
        n1, n2 = self.nonlinear_effects(q, dq)
        r1, r2 = tau[0] - n1, tau[1] - n2
        det = a * d - b * b
        return [(d * r1 - b * r2) / det, (a * r2 - b * r1) / det]

    def kinetic_energy(self, q, dq):
        # K1 and K2 of Sect. 5.3.1.
        w1, w2 = dq
        k1 = 0.5 * self.m1 * self.lc1**2 * w1**2 + 0.5 * self.I1 * w1**2
        k2 = (
            0.5 * self.m2 * self.l1**2 * w1**2
            + 0.5 * self.m2 * self.lc2**2 * (w1**2 + 2 * w1 * w2 + w2**2)
            + self.m2 * self.l1 * self.lc2 * (w1**2 + w1 * w2) * math.cos(q[1])
            + 0.5 * self.I2 * (w1 + w2) ** 2
        )
        return k1 + k2

    def potential_energy(self, q):
        # (5.2): U1 + U2, zero at y = 0.
        u1 = -self.m1 * self.lc1 * self.g * math.cos(q[0])
        u2 = -self.m2 * self.l1 * self.g * math.cos(q[0]) - self.m2 * self.lc2 * self.g * math.cos(
            q[0] + q[1]
        )
        return u1 + u2


def random_states(rng, n):
    """Positions over the full circle, realistic velocities, accelerations and torques."""
    return {
        "q": rng.uniform(-PI, PI, (n, 2)),
        "dq": rng.uniform(-3.0, 3.0, (n, 2)),  # rad/s; eq. (5.7) needs about 1.5 rad/s
        "ddq": rng.uniform(-30.0, 30.0, (n, 2)),  # rad/s²
        "tau": rng.uniform(-1.0, 1.0, (n, 2)) * np.array(book.TAU_MAX),  # N m, effort limits
    }


def with_hand_states(s):
    """Append the hand-picked configurations (singular ones included) with a fixed motion."""
    k = len(HAND_Q)
    extra = {
        "q": np.array(HAND_Q),
        "dq": np.tile([1.3, -0.6], (k, 1)),
        "ddq": np.tile([-4.0, 9.0], (k, 1)),
        "tau": np.tile([40.0, -5.0], (k, 1)),
    }
    return {key: np.concatenate([s[key], extra[key]]) for key in s}


ARMS = [
    pytest.param(BOOK, {}, id="book-defaults"),
    pytest.param(VARIANT, {"params": VARIANT_PARAMS}, id="variant"),
]

# name -> (arguments, absolute tolerance). Rounding of float64 on quantities of size <= 25
# (<= 1e4 rad/s² for the forward dynamics, through cond(M) <= 35): the tolerances are 100x that.
REFERENCE_CASES = {
    "fk": (("q",), 1e-13),
    "jacobian": (("q",), 1e-13),
    "jacobian_dot": (("q", "dq"), 1e-12),
    "inertia": (("q",), 1e-13),
    "inertia_dot": (("q", "dq"), 1e-13),
    "coriolis": (("q", "dq"), 1e-13),
    "coriolis_exercise": (("q", "dq"), 1e-13),
    "gravity": (("q",), 1e-12),
    "nonlinear_effects": (("q", "dq"), 1e-12),
    "torque": (("q", "dq", "ddq"), 1e-11),
    "forward_dynamics": (("q", "dq", "tau"), 1e-9),
    "kinetic_energy": (("q", "dq"), 1e-12),
    "potential_energy": (("q",), 1e-12),
}


@pytest.mark.parametrize(("arm", "kw"), ARMS)
@pytest.mark.parametrize("name", list(REFERENCE_CASES))
def test_every_quantity_is_the_book_formula(name, arm, kw, rng):
    kinds, atol = REFERENCE_CASES[name]
    s = with_hand_states(random_states(rng, 300))
    ref = Book(arm)
    got = getattr(A, name)(*(s[k] for k in kinds), **kw)
    want = np.array([getattr(ref, name)(*(s[k][i] for k in kinds)) for i in range(len(s["q"]))])
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=atol)


@pytest.mark.parametrize(("arm", "kw"), ARMS)
def test_composite_quantities(arm, kw, rng):
    s = with_hand_states(random_states(rng, 300))
    q, dq, tau = s["q"], s["dq"], s["tau"]
    ref = Book(arm)
    k = np.array([ref.kinetic_energy(a, b) for a, b in zip(q, dq)])
    u = np.array([ref.potential_energy(a) for a in q])
    np.testing.assert_allclose(A.total_energy(q, dq, **kw), k + u, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(A.lagrangian(q, dq, **kw), k - u, rtol=1e-12, atol=1e-12)
    det = np.array([arm["l1"] * arm["l2"] * math.sin(a[1]) for a in q])
    np.testing.assert_allclose(A.det_jacobian(q, **kw), det, rtol=1e-12, atol=1e-15)
    x = np.concatenate([q, dq], axis=-1)
    ddq = np.array([ref.forward_dynamics(a, b, c) for a, b, c in zip(q, dq, tau)])
    np.testing.assert_allclose(
        A.state_derivative(x, tau, **kw), np.concatenate([dq, ddq], -1), rtol=1e-12, atol=1e-9
    )


# --- known values: Table 5.1 by hand, and Table 5.2's printed constants -------------------------


def test_inertia_at_q0_by_hand():
    m11 = (
        book.M1 * book.LC1**2
        + book.M2 * (book.L1**2 + book.LC2**2 + 2 * book.L1 * book.LC2)
        + book.I1
        + book.I2
    )
    m12 = book.M2 * (book.LC2**2 + book.L1 * book.LC2) + book.I2
    m22 = book.M2 * book.LC2**2 + book.I2
    got = A.inertia([0.0, 0.0])
    np.testing.assert_allclose(got, [[m11, m12], [m12, m22]], rtol=1e-14)
    # Table 5.2: λMax{M} = n max|Mij| = 2 M11(0), printed with 4 digits.
    assert 2 * got[0, 0] == pytest.approx(book.LAMBDA_MAX_M, abs=5e-5)
    # The arm straight up has the same inertia (M depends on q2 only).
    np.testing.assert_allclose(A.inertia([PI, 0.0]), got, rtol=1e-14)


def test_inertia_with_the_elbow_at_a_right_angle():
    m11 = book.M1 * book.LC1**2 + book.M2 * (book.L1**2 + book.LC2**2) + book.I1 + book.I2
    m12 = book.M2 * book.LC2**2 + book.I2
    np.testing.assert_allclose(
        A.inertia([0.4, PI / 2]), [[m11, m12], [m12, m12]], rtol=1e-14, atol=1e-16
    )


def test_gravity_horizontal_arm_by_hand():
    g1 = (book.M1 * book.LC1 + book.M2 * book.L1 + book.M2 * book.LC2) * book.G
    g2 = book.M2 * book.LC2 * book.G
    np.testing.assert_allclose(A.gravity([PI / 2, 0.0]), [g1, g2], rtol=1e-14)
    np.testing.assert_allclose(A.gravity([-PI / 2, 0.0]), [-g1, -g2], rtol=1e-14)
    # Table 5.2: kg = n (m1 lc1 + m2 l1 + m2 lc2) g = 2 g1(π/2, 0), printed 23.94 for 23.935.
    assert 2 * g1 == pytest.approx(book.K_G, abs=6e-3)
    # Hanging and upright: no gravity torque. Elbow up, link 1 horizontal: only link 1 pulls.
    np.testing.assert_allclose(A.gravity([[0.0, 0.0], [PI, 0.0]]), 0.0, atol=1e-14)
    g1_up = (book.M1 * book.LC1 + book.M2 * book.L1) * book.G
    np.testing.assert_allclose(A.gravity([PI / 2, PI / 2]), [g1_up, 0.0], atol=1e-14)


def test_coriolis_and_inertia_dot_by_hand_and_table_5_2():
    h = book.M2 * book.L1 * book.LC2  # sin(q2) = 1
    q, dq = [0.3, PI / 2], [1.5, -0.5]
    np.testing.assert_allclose(
        A.coriolis(q, dq), [[h * 0.5, -h * 1.0], [h * 1.5, 0.0]], rtol=1e-14, atol=1e-17
    )
    np.testing.assert_allclose(
        A.coriolis_exercise(q, dq), [[2 * h * 0.5, h * 0.5], [h * 1.5, 0.0]], rtol=1e-14
    )
    np.testing.assert_allclose(
        A.inertia_dot(q, dq), [[2 * h * 0.5, h * 0.5], [h * 0.5, 0.0]], rtol=1e-14, atol=1e-17
    )
    # Table 5.2: kC1 = n² m2 l1 lc2 = 4 h and kM = n² 2 m2 l1 lc2 = 8 h (4 printed digits).
    assert 4 * abs(A.coriolis(q, [1.0, 0.0])[1, 0]) == pytest.approx(book.K_C1, abs=5e-5)
    assert 4 * abs(A.inertia_dot(q, [0.0, 1.0])[0, 0]) == pytest.approx(book.K_M, abs=5e-5)


def test_torque_at_a_generic_state_by_hand():
    q1, q2, dq1, dq2, ddq1, ddq2 = 0.3, -0.8, 1.1, -0.4, 2.0, 0.5
    m1, m2, l1, lc1, lc2, I1, I2, g = (
        book.M1,
        book.M2,
        book.L1,
        book.LC1,
        book.LC2,
        book.I1,
        book.I2,
        book.G,
    )
    h = m2 * l1 * lc2 * math.sin(q2)
    m11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * math.cos(q2)) + I1 + I2
    m12 = m2 * (lc2**2 + l1 * lc2 * math.cos(q2)) + I2
    m22 = m2 * lc2**2 + I2
    g1 = (m1 * lc1 + m2 * l1) * g * math.sin(q1) + m2 * lc2 * g * math.sin(q1 + q2)
    g2 = m2 * lc2 * g * math.sin(q1 + q2)
    tau1 = m11 * ddq1 + m12 * ddq2 - h * dq2 * dq1 - h * (dq1 + dq2) * dq2 + g1
    tau2 = m12 * ddq1 + m22 * ddq2 + h * dq1 * dq1 + g2
    tau = A.torque([q1, q2], [dq1, dq2], [ddq1, ddq2])
    np.testing.assert_allclose(tau, [tau1, tau2], rtol=1e-13)
    np.testing.assert_allclose(
        A.forward_dynamics([q1, q2], [dq1, dq2], [tau1, tau2]), [ddq1, ddq2], rtol=1e-12
    )


def test_kinematics_and_energy_at_known_configurations():
    reach = book.L1 + book.L2
    np.testing.assert_allclose(A.fk([0.0, 0.0]), [0.0, -reach], atol=1e-16)
    np.testing.assert_allclose(A.fk([PI / 2, 0.0]), [reach, 0.0], atol=1e-16)
    np.testing.assert_allclose(A.fk([0.0, PI / 2]), [book.L2, -book.L1], atol=1e-16)
    np.testing.assert_allclose(A.fk([PI / 2, -PI / 2]), [book.L1, -book.L2], atol=1e-16)
    np.testing.assert_allclose(A.jacobian([0.0, 0.0]), [[reach, book.L2], [0.0, 0.0]], atol=1e-16)
    u0 = -(book.M1 * book.LC1 + book.M2 * book.L1 + book.M2 * book.LC2) * book.G
    assert A.potential_energy([0.0, 0.0]) == pytest.approx(u0, rel=1e-14)
    assert A.potential_energy([PI, 0.0]) == pytest.approx(-u0, rel=1e-14)
    m11 = (
        book.M1 * book.LC1**2
        + book.M2 * (book.L1**2 + book.LC2**2 + 2 * book.L1 * book.LC2)
        + book.I1
        + book.I2
    )
    assert A.kinetic_energy([0.0, 0.0], [2.0, 0.0]) == pytest.approx(0.5 * m11 * 4.0, rel=1e-14)
    assert A.total_energy([0.0, 0.0], [2.0, 0.0]) == pytest.approx(2 * m11 + u0, rel=1e-14)
    assert A.lagrangian([0.0, 0.0], [2.0, 0.0]) == pytest.approx(2 * m11 - u0, rel=1e-14)
    assert A.det_jacobian([0.2, PI / 2]) == pytest.approx(book.L1 * book.L2, rel=1e-14)


# --- finite differences ------------------------------------------------------------------------


def central(fn, x, h):
    """Central-difference derivative of ``fn`` with respect to each entry of ``x``'s last axis."""
    cols = []
    for i in range(x.shape[-1]):
        e = np.zeros(x.shape[-1])
        e[i] = h
        cols.append((fn(x + e) - fn(x - e)) / (2 * h))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("kw", [{}, {"params": VARIANT_PARAMS}], ids=["book", "variant"])
def test_jacobians_against_finite_differences(kw, rng):
    s = random_states(rng, 1000)
    q, dq = s["q"], s["dq"]
    # h = 1e-6: truncation ~h² |fk'''| ~ 1e-13, rounding ~eps 0.5 / h ~ 1e-10.
    np.testing.assert_allclose(
        A.jacobian(q, **kw), central(lambda x: A.fk(x, **kw), q, 1e-6), atol=1e-8
    )
    # J̇ = dJ/dt along q̇: |q̇| <= 3 rad/s scales both errors by 3.
    fd = (A.jacobian(q + 1e-6 * dq, **kw) - A.jacobian(q - 1e-6 * dq, **kw)) / 2e-6
    np.testing.assert_allclose(A.jacobian_dot(q, dq, **kw), fd, atol=3e-8)
    # ẍ = J̇ q̇ + J q̈: the tip's acceleration by a second difference of fk along a path.
    ddq, h = s["ddq"], 1e-4
    path = [A.fk(q + t * dq + 0.5 * t * t * ddq, **kw) for t in (-h, 0.0, h)]
    acc = (path[0] - 2 * path[1] + path[2]) / h**2
    model = np.einsum("nij,nj->ni", A.jacobian_dot(q, dq, **kw), dq) + np.einsum(
        "nij,nj->ni", A.jacobian(q, **kw), ddq
    )
    # h = 1e-4: truncation ~h² |x''''| / 12 ~ 3e-6 m/s² (q̈ up to 30 rad/s²), rounding ~2e-8.
    np.testing.assert_allclose(model, acc, atol=5e-5)


@pytest.mark.parametrize("kw", [{}, {"params": VARIANT_PARAMS}], ids=["book", "variant"])
def test_inertia_dot_gravity_and_coriolis_against_finite_differences(kw, rng):
    s = random_states(rng, 1000)
    q, dq = s["q"], s["dq"]
    h = 1e-6
    fd_mdot = (A.inertia(q + h * dq, **kw) - A.inertia(q - h * dq, **kw)) / (2 * h)
    np.testing.assert_allclose(A.inertia_dot(q, dq, **kw), fd_mdot, atol=1e-9)
    # g = ∂U/∂q; |U| <= 12 J, rounding ~12 eps / h ~ 3e-9.
    fd_g = central(lambda x: A.potential_energy(x, **kw), q, h)
    np.testing.assert_allclose(A.gravity(q, **kw), fd_g, atol=3e-8)
    # Christoffel symbols of the first kind from dM/dq by finite differences:
    # C_kj = Σ_i ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j - ∂M_ij/∂q_k) q̇_i.
    dm = central(lambda x: A.inertia(x, **kw), q, h)  # (n, 2, 2, 2): dm[..., a, b, i] = ∂M_ab/∂q_i
    gamma = 0.5 * (dm + dm.transpose(0, 1, 3, 2) - dm.transpose(0, 3, 2, 1))  # Γ[k, j, i]
    c = np.einsum("nkji,ni->nkj", gamma, dq)
    np.testing.assert_allclose(A.coriolis(q, dq, **kw), c, atol=1e-9)


@pytest.mark.parametrize("kw", [{}, {"params": VARIANT_PARAMS}], ids=["book", "variant"])
def test_torque_is_the_euler_lagrange_equation_of_the_lagrangian(kw, rng):
    """τ = d/dt ∂L/∂q̇ - ∂L/∂q, with every derivative a finite difference of ``lagrangian``."""
    s = random_states(rng, 200)
    q, dq, ddq = s["q"], s["dq"], s["ddq"]

    def dl_ddq(qq, vv):
        # L is quadratic in q̇, so a central difference with a unit step is exact (rounding only).
        return central(lambda v: A.lagrangian(qq, v, **kw), vv, 1.0)

    h = 1e-4
    ahead = dl_ddq(q + h * dq + 0.5 * h * h * ddq, dq + h * ddq)
    behind = dl_ddq(q - h * dq + 0.5 * h * h * ddq, dq - h * ddq)
    ddt = (ahead - behind) / (2 * h)
    dl_dq = central(lambda x: A.lagrangian(x, dq, **kw), q, 1e-6)
    # Truncation of the outer difference ~h² |p'''| / 6 <= 1e-6 N m here; rounding ~3e-9.
    np.testing.assert_allclose(A.torque(q, dq, ddq, **kw), ddt - dl_dq, atol=1e-5)


@pytest.mark.parametrize("kw", [{}, {"params": VARIANT_PARAMS}], ids=["book", "variant"])
def test_energy_balance_power_is_dq_dot_tau(kw, rng):
    """Along the motion under τ, dE/dt = q̇ᵀ τ (no friction in the model)."""
    s = random_states(rng, 500)
    q, dq, tau = s["q"], s["dq"], s["tau"]
    ddq = A.forward_dynamics(q, dq, tau, **kw)
    h = 1e-6

    def energy(t):
        return A.total_energy(q + t * dq + 0.5 * t * t * ddq, dq + t * ddq, **kw)

    de_dt = (energy(h) - energy(-h)) / (2 * h)
    power = np.einsum("ni,ni->n", dq, tau)
    # |q̈| reaches ~1e4 rad/s², so |E'''| ~ 1e8: truncation h² |E'''| / 6 ~ 2e-5 W at worst
    # (1e-7 W measured), rounding ~16 eps / h ~ 4e-9 W; the power itself reaches 450 W.
    np.testing.assert_allclose(de_dt, power, rtol=0, atol=2e-5)


# --- identities between the functions ----------------------------------------------------------


@pytest.mark.parametrize("kw", [{}, {"params": VARIANT_PARAMS}], ids=["book", "variant"])
def test_identities(kw, rng):
    s = with_hand_states(random_states(rng, 1000))
    q, dq, ddq, tau = s["q"], s["dq"], s["ddq"], s["tau"]
    m, c, g = A.inertia(q, **kw), A.coriolis(q, dq, **kw), A.gravity(q, **kw)
    mdot, cex = A.inertia_dot(q, dq, **kw), A.coriolis_exercise(q, dq, **kw)
    mv = lambda a, v: np.einsum("nij,nj->ni", a, v)  # noqa: E731
    np.testing.assert_allclose(A.nonlinear_effects(q, dq, **kw), mv(c, dq) + g, atol=1e-13)
    np.testing.assert_allclose(A.torque(q, dq, ddq, **kw), mv(m, ddq) + mv(c, dq) + g, atol=1e-12)
    np.testing.assert_allclose(
        A.torque(q, dq, A.forward_dynamics(q, dq, tau, **kw), **kw), tau, atol=1e-9
    )
    np.testing.assert_allclose(
        A.forward_dynamics(q, dq, A.torque(q, dq, ddq, **kw), **kw), ddq, atol=1e-9
    )
    # Ṁ = C + Cᵀ, Ṁ - 2C skew-symmetric (Christoffel C).
    np.testing.assert_allclose(mdot, c + c.transpose(0, 2, 1), atol=1e-15)
    skew = mdot - 2 * c
    np.testing.assert_allclose(skew, -skew.transpose(0, 2, 1), atol=1e-15)
    # The exercise's C: the same C q̇, q̇ᵀ(½Ṁ - C)q̇ = 0, but ½Ṁ - C is not skew-symmetric.
    np.testing.assert_allclose(mv(cex, dq), mv(c, dq), atol=1e-15)
    other = 0.5 * mdot - cex
    np.testing.assert_allclose(np.einsum("ni,nij,nj->n", dq, other, dq), 0.0, atol=1e-15)
    asym = np.abs(other + other.transpose(0, 2, 1)).max(axis=(1, 2))
    assert np.count_nonzero(asym > 1e-6) > 0.9 * len(q)
    # M symmetric positive definite; K = ½ q̇ᵀ M q̇ >= 0; det J = det of the Jacobian.
    np.testing.assert_array_equal(m, m.transpose(0, 2, 1))
    assert np.all(np.linalg.eigvalsh(m) > 0)
    np.testing.assert_allclose(
        A.kinetic_energy(q, dq, **kw), 0.5 * np.einsum("ni,nij,nj->n", dq, m, dq), atol=1e-14
    )
    np.testing.assert_allclose(
        A.det_jacobian(q, **kw), np.linalg.det(A.jacobian(q, **kw)), atol=1e-15
    )


@PROPERTY
@given(
    q=st.tuples(*[st.floats(-10.0, 10.0)] * 2),
    dq=st.tuples(*[st.floats(-5.0, 5.0)] * 2),
    turns=st.tuples(*[st.integers(-3, 3)] * 2),
)
def test_everything_is_2pi_periodic_in_q(q, dq, turns):
    shifted = np.array(q) + 2 * PI * np.array(turns)
    for name in ("fk", "jacobian", "inertia", "gravity", "potential_energy"):
        fn = getattr(A, name)
        np.testing.assert_allclose(fn(shifted), fn(q), atol=1e-12)
    for name in ("coriolis", "inertia_dot", "nonlinear_effects", "kinetic_energy"):
        fn = getattr(A, name)
        np.testing.assert_allclose(fn(shifted, dq), fn(q, dq), atol=1e-12)


# --- singularities (Fig. 5.4) ------------------------------------------------------------------


@pytest.mark.parametrize("kw", [{}, {"params": VARIANT_PARAMS}], ids=["book", "variant"])
def test_is_singular_threshold(kw):
    # Default tol 1e-9: |det J| <= 1e-9 l1 l2, i.e. q2 within about 1e-9 rad of 0 or ±π.
    q = [[0.3, 0.0], [0.3, 0.9e-9], [0.3, -0.9e-9], [0.3, 1.1e-9], [0.3, PI], [0.3, PI - 0.9e-9]]
    q += [[0.3, -PI + 1.1e-9], [0.3, 0.5], [0.3, -2.0]]
    want = [True, True, True, False, True, True, False, False, False]
    np.testing.assert_array_equal(A.is_singular(q, **kw), want)
    np.testing.assert_array_equal(
        A.is_singular([[0.0, 0.05], [0.0, 0.2], [0.0, PI - 0.05]], tol=0.1, **kw),
        [True, False, True],
    )
    assert A.is_singular([0.3, 0.0], **kw).ndim == 0
    assert bool(A.is_singular([0.3, 0.0], tol=0, **kw)) is True


# --- inverse kinematics (5.2) ------------------------------------------------------------------


def annulus_targets(rng, n, l1, l2, margin=0.0):
    """Targets uniform over the area of the workspace |l1 - l2| <= r <= l1 + l2."""
    lo, hi = abs(l1 - l2) + margin, l1 + l2 - margin
    r = np.sqrt(rng.uniform(lo**2, hi**2, n))
    phi = rng.uniform(-PI, PI, n)
    return np.stack([r * np.cos(phi), r * np.sin(phi)], axis=-1)


@pytest.mark.parametrize(("arm", "kw"), ARMS)
def test_ik_reaches_every_target_in_the_workspace_with_both_branches(arm, kw, rng):
    p = annulus_targets(rng, 2000, arm["l1"], arm["l2"])
    q_pos, q_neg = A.ik(p, **kw)
    assert q_pos.shape == q_neg.shape == (2000, 2)
    # fk is Lipschitz with constant l1 + l2; the round trip only picks up rounding.
    np.testing.assert_allclose(A.fk(q_pos, **kw), p, atol=1e-12)
    np.testing.assert_allclose(A.fk(q_neg, **kw), p, atol=1e-12)
    assert np.all(q_pos[:, 1] >= 0) and np.all(q_neg[:, 1] <= 0)
    assert np.all(A.det_jacobian(q_pos, **kw) >= 0) and np.all(A.det_jacobian(q_neg, **kw) <= 0)
    for sol in (q_pos, q_neg):  # q1 wrapped to (-π, π], q2 in [-π, π]
        assert np.all(sol[:, 0] > -PI) and np.all(sol[:, 0] <= PI)
        assert np.all(np.abs(sol[:, 1]) <= PI)


@pytest.mark.parametrize(("arm", "kw"), ARMS)
def test_ik_recovers_the_configuration_it_came_from(arm, kw, rng):
    q = np.stack([rng.uniform(-3.1, 3.1, 500), rng.uniform(0.05, 3.09, 500)], -1)
    q_pos, q_neg = A.ik(A.fk(q, **kw), **kw)
    np.testing.assert_allclose(q_pos, q, atol=1e-10)  # acos near ±1 costs a few digits
    np.testing.assert_allclose(q_neg[:, 1], -q[:, 1], atol=1e-10)
    mirrored = q * [1.0, -1.0]
    np.testing.assert_allclose(A.ik(A.fk(mirrored, **kw), **kw)[1], mirrored, atol=1e-10)


@pytest.mark.parametrize(("arm", "kw"), ARMS)
def test_ik_branches_coincide_on_the_boundary(arm, kw, rng):
    l1, l2 = arm["l1"], arm["l2"]
    phi = rng.uniform(-PI, PI, 200)
    direction = np.stack([np.sin(phi), -np.cos(phi)], -1)
    outer = (l1 + l2) * direction
    q_pos, q_neg = A.ik(outer, **kw)
    # On the outer circle c = 1 up to rounding; acos(1 - 1e-16) = 1.5e-8, hence 1e-7 rad.
    np.testing.assert_allclose(q_pos, q_neg, atol=1e-7)
    np.testing.assert_allclose(q_pos[:, 1], 0.0, atol=1e-7)
    wrapped = np.mod(q_pos[:, 0] - phi + PI, 2 * PI) - PI  # stretched out along the target
    np.testing.assert_allclose(wrapped, 0.0, atol=1e-7)
    np.testing.assert_allclose(A.fk(q_pos, **kw), outer, atol=1e-12)
    if l1 != l2:  # the inner circle r = |l1 - l2|: folded, q2 = ±π (the same configuration)
        inner = abs(l1 - l2) * direction
        q_pos, q_neg = A.ik(inner, **kw)
        np.testing.assert_allclose(np.abs(q_pos[:, 1]), PI, atol=1e-7)
        np.testing.assert_allclose(A.fk(q_pos, **kw), A.fk(q_neg, **kw), atol=1e-12)
        np.testing.assert_allclose(A.fk(q_pos, **kw), inner, atol=1e-12)


@pytest.mark.parametrize(("arm", "kw"), ARMS)
def test_ik_points_within_1e_12_of_the_boundary_still_solve(arm, kw):
    l1, l2 = arm["l1"], arm["l2"]
    radii = [(l1 + l2) * (1 + 1e-12), (l1 + l2) * (1 - 1e-12)]
    if l1 != l2:
        radii += [abs(l1 - l2) * (1 + 1e-12), abs(l1 - l2) * (1 - 1e-12)]
    for r in radii:
        p = np.array([0.6 * r, -0.8 * r])
        for sol in A.ik(p, **kw):
            assert np.all(np.isfinite(sol))
            np.testing.assert_allclose(A.fk(sol, **kw), p, atol=1e-11)


def target_outside_by(delta, arm):
    """A target where c = (r² - l1² - l2²) / (2 l1 l2) = 1 + delta."""
    l1, l2 = arm["l1"], arm["l2"]
    r = math.sqrt(l1 * l1 + l2 * l2 + 2 * l1 * l2 * (1 + delta))
    return np.array([0.0, -r])


@pytest.mark.parametrize(("arm", "kw"), ARMS)
def test_ik_targets_outside_fail_cleanly(arm, kw):
    reach = arm["l1"] + arm["l2"]
    for p in ([0.6, 0.0], [0.0, -reach * (1 + 1e-6)], [1e3, 1e3]):
        with pytest.raises(PelicanError, match=r"unreachable.*annulus"):
            A.ik(p, **kw)
    # The documented projection: outside by tol (1e-9 in c by default) still solves.
    for sol in A.ik(target_outside_by(0.5e-9, arm), **kw):
        assert np.all(np.isfinite(sol))
    with pytest.raises(PelicanError, match="unreachable"):
        A.ik(target_outside_by(1.5e-9, arm), **kw)
    assert np.all(np.isfinite(A.ik(target_outside_by(1.5e-9, arm), tol=2e-9, **kw)[0]))
    with pytest.raises(PelicanError, match="unreachable"):
        A.ik(target_outside_by(0.5e-9, arm), tol=0.0, **kw)
    if arm["l1"] != arm["l2"]:  # the hole in the middle of the annulus
        with pytest.raises(PelicanError, match="unreachable"):
            A.ik([0.0, -0.5 * abs(arm["l1"] - arm["l2"])], **kw)


def test_ik_error_message_and_nan_option():
    with pytest.raises(PelicanError, match=r"distance 0\.6 m .* 0 m <= r <= 0\.52 m") as one:
        A.ik([0.6, 0.0])
    assert "first of" not in str(one.value)  # one target: no batch count
    batch = np.array([[0.1, -0.2], [0.7, 0.0], [0.0, 0.3], [0.0, -0.9]])
    with pytest.raises(PelicanError, match=r"first of 2 bad targets.*distance 0\.7 m"):
        A.ik(batch)
    q_pos, q_neg = A.ik(batch, on_unreachable="nan")
    for sol in (q_pos, q_neg):
        assert np.isnan(sol[[1, 3]]).all()
        assert np.isfinite(sol[[0, 2]]).all()
    np.testing.assert_allclose(q_pos[0], A.ik(batch[0])[0], rtol=1e-15)
    np.testing.assert_allclose(q_neg[2], A.ik(batch[2])[1], rtol=1e-15)
    one = A.ik([0.7, 0.0], on_unreachable="nan")
    assert np.isnan(one[0]).all() and np.isnan(one[1]).all()
    with pytest.raises(PelicanError, match="on_unreachable"):
        A.ik([0.1, -0.2], on_unreachable="clip")


@PROPERTY
@given(
    r=st.floats(0.0, 1.0),
    phi=st.floats(-PI, PI),
    variant=st.booleans(),
)
def test_fk_of_ik_is_the_target(r, phi, variant):
    arm, kw = (VARIANT, {"params": VARIANT_PARAMS}) if variant else (BOOK, {})
    lo, hi = abs(arm["l1"] - arm["l2"]), arm["l1"] + arm["l2"]
    radius = lo + r * (hi - lo)
    p = np.array([radius * math.sin(phi), -radius * math.cos(phi)])
    # q2 comes from the factored form 2 atan2(√((l1+l2)² - r²), √(r² - (l1-l2)²)), which keeps
    # the digits of r near both boundaries (the book's acos(c) would be off by l1 l2 eps / r,
    # 1e-10 m at r = 6e-8 m): the round trip is exact to a few ulps of 0.52 m everywhere.
    atol = 1e-15
    for sol in A.ik(p, **kw):
        np.testing.assert_allclose(A.fk(sol, **kw), p, rtol=0, atol=atol)


# --- batch semantics ---------------------------------------------------------------------------

BATCH_CASES = ARG_KINDS  # every function of the face -> its argument kinds
TAILS = {
    "fk": (2,),
    "jacobian": (2, 2),
    "jacobian_dot": (2, 2),
    "inertia": (2, 2),
    "inertia_dot": (2, 2),
    "coriolis": (2, 2),
    "coriolis_exercise": (2, 2),
    "gravity": (2,),
    "nonlinear_effects": (2,),
    "torque": (2,),
    "forward_dynamics": (2,),
    "state_derivative": (4,),
    "det_jacobian": (),
    "is_singular": (),
    "kinetic_energy": (),
    "potential_energy": (),
    "total_energy": (),
    "lagrangian": (),
}


def as_list(result):
    return list(result) if isinstance(result, tuple) else [result]


def test_batch_cases_cover_the_face():
    # Every quantity of the registry but the derivatives (tests/test_derivatives.py) ...
    quantities = {n for n, q in FACE_QUANTITIES.items() if q.group != "derivatives"}
    assert set(BATCH_CASES) == quantities
    # ... each a public function of the module, and nothing else public besides the face.
    assert set(A.__all__) - {"AnalyticFace", "Options", "precompile"} == set(FACE_QUANTITIES)
    assert all(callable(getattr(A, n)) for n in A.__all__)
    # The shapes written out above are the registry's.
    assert {n: FACE_QUANTITIES[n].shape for n in TAILS} == TAILS


@pytest.mark.parametrize("name", list(BATCH_CASES))
def test_batches_give_the_element_wise_numbers(name, rng):
    fn = getattr(A, name)
    kinds = BATCH_CASES[name]
    for batch in [(), (7,), (3, 4)]:
        args = [make_arg(k, batch, rng) for k in kinds]
        out = as_list(fn(*args))
        for res in out:
            tail = (2,) if name == "ik" else TAILS[name]
            assert res.shape == batch + tail
            assert res.dtype == (bool if name == "is_singular" else np.float64)
        for idx in np.ndindex(*batch):
            single = as_list(fn(*(a[idx] for a in args)))
            for res, one in zip(out, single):
                # Same numbers up to a few ulps (a batched kernel may sum in another order).
                np.testing.assert_allclose(res[idx], one, rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("name", list(BATCH_CASES))
def test_large_batches_give_the_numbers_of_small_ones(name, rng):
    """Batches of any size, several blocks of the evaluation included, agree with short ones."""
    fn = getattr(A, name)
    n = 20_011  # more states than any block size, not a multiple of one
    args = [make_arg(k, (n,), rng) for k in BATCH_CASES[name]]
    whole = as_list(fn(*args))
    stops = [0, 1, 2, 1000, 1001, 8191, 8192, 8193, 16384, 16385, n]
    for start, stop in itertools.pairwise(stops):
        part = as_list(fn(*(a[start:stop] for a in args)))
        for big, small in zip(whole, part):
            np.testing.assert_allclose(big[start:stop], small, rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("name", [n for n, k in BATCH_CASES.items() if len(k) > 1])
def test_batch_shapes_broadcast(name, rng):
    fn = getattr(A, name)
    kinds = BATCH_CASES[name]
    args = [make_arg(k, (3, 4), rng) for k in kinds]
    # The last argument given as one state is used for the whole batch.
    single_last = [*args[:-1], args[-1][0, 0]]
    got = fn(*single_last)
    want = fn(*args[:-1], np.broadcast_to(args[-1][0, 0], args[-1].shape))
    np.testing.assert_array_equal(got, want)
    # (3, 1, ·) against (4, ·) broadcasts to (3, 4).
    first = args[0][:, :1]
    rest = [a[0] for a in args[1:]]
    assert fn(first, *rest).shape[:2] == (3, 4)


@pytest.mark.parametrize("name", [n for n, k in BATCH_CASES.items() if n != "ik"])
def test_single_states_give_scalars_and_lists_ints_are_accepted(name, rng):
    fn = getattr(A, name)
    kinds = BATCH_CASES[name]
    args = [make_arg(k, (), rng) for k in kinds]
    res = fn(*args)
    assert np.ndim(res) == len(TAILS[name])
    ints = [np.round(a).astype(int) for a in args]
    np.testing.assert_array_equal(fn(*ints), fn(*[a.astype(float) for a in ints]))
    np.testing.assert_allclose(fn(*[a.tolist() for a in args]), res, rtol=0, atol=0)
    as32 = fn(*[a.astype(np.float32) for a in args])
    assert np.asarray(as32).dtype in (np.float64, bool)
    empty = fn(*[np.zeros((0, a.shape[-1])) for a in args])
    assert empty.shape == (0, *TAILS[name])


# --- bad input ---------------------------------------------------------------------------------

BAD_VALUES = [
    pytest.param(lambda good: good[..., :1], "shape", id="last-axis-1"),
    pytest.param(lambda good: np.concatenate([good, good], -1), "shape", id="last-axis-doubled"),
    pytest.param(lambda good: 1.0, "shape", id="scalar"),
    pytest.param(
        lambda good: np.where(np.arange(good.shape[-1]) == 0, np.nan, good), "NaN", id="nan"
    ),
    pytest.param(
        lambda good: np.where(np.arange(good.shape[-1]) == 0, np.inf, good), "inf", id="inf"
    ),
    pytest.param(lambda good: ["a"] * good.shape[-1], "real numbers", id="strings"),
    pytest.param(lambda good: "0.1 0.2", "real numbers", id="string"),
    pytest.param(lambda good: np.array([None] * good.shape[-1]), "real numbers", id="objects"),
    pytest.param(lambda good: good + 1j, "real numbers", id="complex"),
    pytest.param(lambda good: np.ones(good.shape[-1], bool), "real numbers", id="bool"),
    pytest.param(lambda good: None, "real numbers", id="None"),
    pytest.param(lambda good: [[0.1, 0.2], [0.3]], "numeric array", id="ragged"),
]


def bad_input_cases():
    for name, kinds in BATCH_CASES.items():
        for pos, kind in enumerate(kinds):
            yield pytest.param(name, pos, id=f"{name}-{kind}")


@pytest.mark.parametrize(("name", "pos"), list(bad_input_cases()))
@pytest.mark.parametrize(("corrupt", "what"), BAD_VALUES)
def test_bad_arguments_raise_pelican_error_naming_them(name, pos, corrupt, what, rng):
    fn = getattr(A, name)
    kinds = BATCH_CASES[name]
    args = [make_arg(k, (), rng) for k in kinds]
    args[pos] = corrupt(args[pos])
    with pytest.raises(PelicanError, match=rf"^{kinds[pos]} .*{what}"):
        fn(*args)


@pytest.mark.parametrize("name", [n for n, k in BATCH_CASES.items() if len(k) > 1])
def test_mismatched_batch_shapes_raise_naming_both(name, rng):
    fn = getattr(A, name)
    kinds = BATCH_CASES[name]
    args = [make_arg(k, (3,), rng) for k in kinds]
    args[-1] = make_arg(kinds[-1], (4,), rng)
    with pytest.raises(PelicanError, match=rf"batch shapes do not match: .*{kinds[-1]} \(4, "):
        fn(*args)


@pytest.mark.parametrize("name", list(BATCH_CASES))
@pytest.mark.parametrize("params", ["PELICAN", 1.0, PELICAN.as_dict()], ids=repr)
def test_wrong_params_type(name, params, rng):
    fn = getattr(A, name)
    args = [make_arg(k, (), rng) for k in BATCH_CASES[name]]
    with pytest.raises(PelicanError, match="params must be a PelicanParams"):
        fn(*args, params=params)


@pytest.mark.parametrize("name", list(BATCH_CASES))
def test_params_none_is_the_books_arm(name, rng):
    fn = getattr(A, name)
    args = [make_arg(k, (3,), rng) for k in BATCH_CASES[name]]
    for none, book_arm in zip(as_list(fn(*args, params=None)), as_list(fn(*args, params=PELICAN))):
        np.testing.assert_array_equal(none, book_arm)
    # ... and not any arm: the variant gives other numbers (but for is_singular's verdicts,
    # which depend on q2 alone).
    if name != "is_singular":
        other = as_list(fn(*args, params=VARIANT_PARAMS))
        assert not np.allclose(as_list(fn(*args, params=None))[0], other[0])


@pytest.mark.parametrize("tol", [-1.0, float("nan"), float("inf"), "x", None, True, [1e-9], 1j])
def test_bad_tolerances(tol):
    with pytest.raises(PelicanError, match="tol must be a finite number"):
        A.is_singular([0.0, 0.0], tol=tol)
    with pytest.raises(PelicanError, match="tol must be a finite number"):
        A.ik([0.1, -0.2], tol=tol)


def test_analytic_face_binds_params(rng):
    face = A.AnalyticFace(VARIANT_PARAMS)
    assert face.name == "analytic" and face.params is VARIANT_PARAMS
    q, dq = make_arg("q", (5,), rng), make_arg("dq", (5,), rng)
    np.testing.assert_array_equal(face.coriolis(q, dq), A.coriolis(q, dq, params=VARIANT_PARAMS))
    np.testing.assert_array_equal(A.AnalyticFace().inertia(q), A.inertia(q))
    with pytest.raises(AttributeError):
        face.no_such_quantity
    assert A.AnalyticFace(None).params is PELICAN  # None: the book's arm
    for wrong in ("book", PELICAN.as_dict()):
        with pytest.raises(PelicanError, match="params must be a PelicanParams"):
            A.AnalyticFace(wrong)


@pytest.mark.parametrize("radius", [0.0, 1e-15, 1e-12, 6e-8, 1e-4])
def test_ik_is_exact_next_to_the_shoulder(radius):
    # l1 = l2: the whole disc is reachable; near r = 0 the arm folds back (q2 -> ±π)
    p = np.array([0.6 * radius, -0.8 * radius])
    q_pos, q_neg = A.ik(p)
    for sol in (q_pos, q_neg):
        np.testing.assert_allclose(A.fk(sol), p, rtol=0, atol=1e-16)
    expected_q2 = math.pi - 2 * math.asin(radius / (2 * BOOK["l1"]))
    # within two ulps of π (4.4e-16 each)
    assert q_pos[1] == pytest.approx(expected_q2, abs=9e-16)
    assert q_neg[1] == pytest.approx(-expected_q2, abs=9e-16)


@pytest.mark.parametrize("face", [A, pin_face], ids=["analytic", "pinocchio"])
def test_ik_wraps_q1_into_the_half_open_interval_even_next_to_pi(face):
    # q1 = π - mod(π - q1, 2π): mod of a tiny negative number rounds to 2π, so q1 was -π
    # exactly, outside the documented (-π, π], for a target straight up
    p = np.array([1.0745380049674381e-08, 0.5199999999999998])
    for q in face.ik(p):
        assert -math.pi < q[0] <= math.pi
        np.testing.assert_allclose(A.fk(q), p, rtol=0, atol=1e-15)
    rng = np.random.default_rng(7)
    up = np.stack([rng.uniform(-1e-7, 1e-7, 10_000), np.full(10_000, 0.52 - 1e-16)], -1)
    for q in face.ik(up):
        assert (q[:, 0] > -math.pi).all() and (q[:, 0] <= math.pi).all()


@pytest.mark.parametrize("scale", [1e150, 1e160, 1e300, 1e-150, 1e-160, 1e-170, 1e-300])
def test_inverse_and_forward_dynamics_at_extreme_scales_of_the_masses(scale):
    """Masses, inertias and torques scaled together leave q̈ as it is. det M = M11 M22 - M12
    M21 overflowed (NaN at masses of 1e160 kg) or lost digits in subnormals (1 % off at 1e-160
    kg); divided through by M22 first, the inverse is the book arm's scaled, to rounding."""
    q, dq, tau = np.array([0.3, -0.7]), np.array([0.1, 0.2]), np.array([1.0, 2.0])
    arm = PELICAN.replace(
        m1=6.5225 * scale, m2=2.0458 * scale, I1=0.1213 * scale, I2=0.0116 * scale
    )
    for backend in ("numpy", "numba"):
        want = A.forward_dynamics(q, dq, tau, backend=backend)
        got = A.forward_dynamics(q, dq, tau * scale, params=arm, backend=backend)
        np.testing.assert_allclose(got, want, rtol=1e-14)
        inv = A.inertia_inverse(q, params=arm, backend=backend)
        np.testing.assert_allclose(inv * scale, A.inertia_inverse(q, backend=backend), rtol=1e-14)
    if 1.0 <= scale <= 1e160:  # (Pinocchio holds no mass below 1e-14 kg, MIN_MASS)
        np.testing.assert_allclose(
            pin_face.forward_dynamics(q, dq, tau * scale, params=arm), want, rtol=1e-12
        )
