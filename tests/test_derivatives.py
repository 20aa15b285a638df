"""Derivatives of (5.3)-(5.4), the regressor and the base parameters, on both faces.

Three independent references:

- **central finite differences** of the analytic model's own quantities (``torque``,
  ``forward_dynamics``, ``state_derivative``, ...), step ``H = 1e-5`` (rad, rad/s, N m).
  The error of ``(f(x + H) - f(x - H)) / 2H`` is ``H² |f'''| / 6`` (truncation) plus about
  ``ε |f| / H`` (rounding, ``ε = 2.2e-16``). The model is trigonometric in ``q`` and at most
  quadratic in ``q̇``, so ``|f'''|`` is of the order of ``|f|`` and of its Jacobian ``|J|``
  (``M⁻¹`` and ``q̈`` vary with ``cos q2`` at the scale of one radian): both terms are about
  ``2e-11`` of that scale. The tolerance ``FD_RTOL = 1e-8`` of ``1 + max(|f|, |J|)`` per state
  leaves a factor of several hundred (measured: below 4e-10) and is still far below what a
  wrong term gives (a sign or factor error of ``b`` in ``∂τ/∂q`` is 1e-2 of the scale).
- **the Pinocchio face** (``computeRNEADerivatives``, ``computeABADerivatives``,
  ``computeGeneralizedGravityDerivatives``, ``computeMinverse``,
  ``computeJointTorqueRegressor``) on the shipped URDF and on the variant arm's in-memory URDF,
  with the tolerances of the registry :data:`pelican_pin.quantities.FACE_QUANTITIES` (100
  times the rounding).
- **Table 5.1** (``tests/book.py``) for closed-form values at hand-picked states.

The statements on the regressor: ``Y θ = τ`` to 1e-12 relative for Table 5.1 and two variant
arms; the stacked ``Y`` has rank 5; Pinocchio's stacked 2 × 20 regressor has rank 6, and how its
column space relates to ours (see :mod:`pelican_pin.identification`).
"""

import math

import numpy as np
import pinocchio as pin
import pytest

import book
import states
from pelican_pin import PELICAN, PelicanError, PelicanParams, load_model
from pelican_pin import analytic as A
from pelican_pin import pin_face as P
from pelican_pin.pin_face.context import context
from pelican_pin.quantities import FACE_QUANTITIES, QUANTITIES
from pelican_pin.verify.derivatives import derivatives_section

PI = math.pi
VARIANT = PelicanParams(**states.VARIANT)
# A second variant: heavy forearm, centre of mass at its tip, weak gravity.
VARIANT2 = PelicanParams(
    l1=0.2, l2=0.35, lc1=0.05, lc2=0.35, m1=1.5, m2=4.0, I1=0.004, I2=0.09, g=1.62
)
ARMS = [
    pytest.param(PELICAN, id="table-5.1"),
    pytest.param(VARIANT, id="variant"),
    pytest.param(VARIANT2, id="variant2"),
]
H = 1e-5
FD_RTOL = 1e-8
DERIVATIVES = [n for n, q in FACE_QUANTITIES.items() if q.group == "derivatives"]
# name -> (argument kinds, absolute tolerance, its reason), the registry's.
CASES = {
    n: (FACE_QUANTITIES[n].args, FACE_QUANTITIES[n].tol, FACE_QUANTITIES[n].why)
    for n in DERIVATIVES
}
NAMES = [n for n in DERIVATIVES if n != "base_parameters"]


def sample(rng, n):
    """Random states over the full circle, realistic speeds, accelerations and torques."""
    s = {
        "q": rng.uniform(-PI, PI, (n, 2)),
        "dq": rng.uniform(-3.0, 3.0, (n, 2)),
        "ddq": rng.uniform(-30.0, 30.0, (n, 2)),
        "tau": rng.uniform(-1.0, 1.0, (n, 2)) * [150.0, 15.0],
    }
    s["x"] = np.concatenate([s["q"], s["dq"]], -1)
    return s


def central(f, args, pos):
    """Central differences of ``f(*args)`` in ``args[pos]``: Jacobian (n, m, k)."""
    cols = []
    for j in range(args[pos].shape[-1]):
        step = np.zeros(args[pos].shape[-1])
        step[j] = H
        plus, minus = list(args), list(args)
        plus[pos] = args[pos] + step
        minus[pos] = args[pos] - step
        cols.append((f(*plus) - f(*minus)) / (2 * H))
    return np.stack(cols, -1)


def cqd(q, dq, params):
    """``C(q, q̇) q̇`` of the analytic face."""
    return np.einsum("...ij,...j->...i", A.coriolis(q, dq, params=params), dq)


# name -> (function differentiated, its arguments from the state, position differentiated)
FD = {
    "torque_dq": (A.torque, ("q", "dq", "ddq"), 0),
    "torque_dv": (A.torque, ("q", "dq", "ddq"), 1),
    "gravity_dq": (A.gravity, ("q",), 0),
    "coriolis_torque_dq": (cqd, ("q", "dq"), 0),
    "coriolis_torque_dv": (cqd, ("q", "dq"), 1),
    "forward_dynamics_dq": (A.forward_dynamics, ("q", "dq", "tau"), 0),
    "forward_dynamics_dv": (A.forward_dynamics, ("q", "dq", "tau"), 1),
    "state_derivative_dx": (A.state_derivative, ("x", "tau"), 0),
    "state_derivative_dtau": (A.state_derivative, ("x", "tau"), 1),
    "inertia_inverse": (A.forward_dynamics, ("q", "dq", "tau"), 2),  # ∂q̈/∂τ = M⁻¹
}


def state_scale(*arrays):
    """``1 + max |entry|`` per state (leading axis) over the given arrays."""
    flat = [np.abs(a.reshape(len(a), -1)).max(axis=1) for a in arrays]
    return 1.0 + np.max(flat, axis=0)


@pytest.mark.parametrize("params", ARMS)
@pytest.mark.parametrize("name", list(FD))
def test_each_derivative_equals_central_differences(name, params, rng):
    s = sample(rng, 400)
    f, kinds, pos = FD[name]
    args = [s[k] for k in kinds]
    fd = central(lambda *a: f(*a, params=params), args, pos)
    got = getattr(A, name)(*[s[k] for k in QUANTITIES[name].args], params=params)
    assert got.shape == fd.shape
    scale = state_scale(got, f(*args, params=params))
    err = np.abs(got - fd).reshape(len(got), -1).max(axis=1) / scale
    assert err.max() < FD_RTOL, f"{name}: {err.max():.2e}"


@pytest.mark.parametrize("params", ARMS)
def test_the_energy_regressor_differentiates_to_the_power(params, rng):
    """``d/dt (φ(q, q̇) θ) = q̇ᵀ τ`` along motions ``q(t) = q0 + v t + a t²/2`` (central
    differences in t, step H s): the acceleration-free form is the energy theorem."""
    s = sample(rng, 300)
    q0, v, acc = s["q"], s["dq"], s["ddq"]
    theta = A.base_parameters(params=params)

    def energy(t):
        return A.energy_regressor(q0 + v * t + acc * t**2 / 2, v + acc * t, params=params) @ theta

    rate = (energy(H) - energy(-H)) / (2 * H)
    power = np.einsum("ij,ij->i", v, A.torque(q0, v, acc, params=params))
    scale = 1.0 + np.abs(power).max()
    np.testing.assert_allclose(rate, power, rtol=0, atol=FD_RTOL * scale)
    # and E = φᵀ θ is the total energy itself
    np.testing.assert_allclose(
        A.energy_regressor(q0, v, params=params) @ theta,
        A.total_energy(q0, v, params=params),
        atol=1e-13,
    )


# --- the Pinocchio face --------------------------------------------------------------------------

FACES = [
    pytest.param({}, {}, id="shipped-urdf"),
    pytest.param({"params": VARIANT}, {"params": VARIANT}, id="variant-in-memory"),
]


@pytest.mark.parametrize(("akw", "pkw"), FACES)
@pytest.mark.parametrize("name", NAMES)
def test_each_derivative_agrees_with_pinocchio(name, akw, pkw, rng):
    kinds, atol, _ = CASES[name]
    s = sample(rng, 300)
    args = [s[k] for k in kinds]
    want = getattr(A, name)(*args, **akw)
    got = getattr(P, name)(*args, **pkw)
    assert got.shape == want.shape and got.dtype == want.dtype
    np.testing.assert_allclose(got, want, rtol=0, atol=atol)


@pytest.mark.parametrize("params", [PELICAN, VARIANT, VARIANT2], ids=["book", "v1", "v2"])
def test_base_parameters_agree_with_the_urdf(params):
    np.testing.assert_allclose(
        P.base_parameters(params=params), A.base_parameters(params=params), rtol=1e-13, atol=0
    )


@pytest.mark.parametrize(("akw", "pkw"), FACES)
def test_pinocchio_rnea_derivative_in_acceleration_is_the_inertia(akw, pkw, rng):
    s = sample(rng, 50)
    model = load_model(params=pkw.get("params"))
    data = model.createData()
    for q, dq, ddq in zip(s["q"], s["dq"], s["ddq"]):
        dtau_da = np.array(pin.computeRNEADerivatives(model, data, q, dq, ddq)[2])
        np.testing.assert_allclose(dtau_da, A.inertia(q, **akw), atol=1e-13)


def test_single_states_and_batches_on_the_pinocchio_face(rng):
    s = sample(rng, 6)
    for name in NAMES:
        args = [s[k] for k in CASES[name][0]]
        batch = getattr(P, name)(*[a.reshape(2, 3, -1) for a in args])
        one = getattr(P, name)(*[a[4] for a in args])
        assert batch.shape[:2] == (2, 3)
        np.testing.assert_array_equal(batch.reshape(6, *one.shape)[4], one)


def test_faces_bind_the_new_names(rng):
    s = sample(rng, 4)
    a, p = A.AnalyticFace(VARIANT), P.PinocchioFace(params=VARIANT)
    for name in DERIVATIVES:
        args = [s[k] for k in CASES[name][0]]
        np.testing.assert_allclose(
            getattr(p, name)(*args), getattr(a, name)(*args), atol=CASES[name][1]
        )
    assert set(DERIVATIVES) <= set(dir(p))
    assert set(DERIVATIVES) <= set(P.__all__) and set(DERIVATIVES) <= set(A.__all__)


@pytest.mark.parametrize("name", NAMES)
def test_bad_input_raises_pelican_error(name, rng):
    kinds = CASES[name][0]
    good = [states.make_arg(k, (3,), rng) for k in kinds]
    for face in (A, P):
        fn = getattr(face, name)
        wrong_axis = [*good[:-1], np.zeros((3, 3))]
        with pytest.raises(PelicanError, match=rf"^{kinds[-1]} must have shape"):
            fn(*wrong_axis)
        nan = [a.copy() for a in good]
        nan[0][1, 0] = np.nan
        with pytest.raises(PelicanError, match=rf"^{kinds[0]} contains NaN or inf"):
            fn(*nan)
        if len(kinds) > 1:
            mismatched = [*good[:-1], states.make_arg(kinds[-1], (4,), rng)]
            with pytest.raises(PelicanError, match="batch shapes do not match"):
                fn(*mismatched)
    with pytest.raises(PelicanError, match="params must be a PelicanParams"):
        getattr(A, name)(*good, params="pelican")
    with pytest.raises(PelicanError, match="params must be a PelicanParams"):
        A.base_parameters(params="pelican")


# --- closed-form values from Table 5.1 --------------------------------------------------------

K1 = (book.M1 * book.LC1 + book.M2 * book.L1) * book.G
K2 = book.M2 * book.LC2 * book.G
B = book.M2 * book.L1 * book.LC2


def test_table_5_1_values_at_hand_picked_states():
    # Hanging at rest: ∂g/∂q = [[k1 + k2, k2], [k2, k2]], the stiffness of the pendulum.
    np.testing.assert_allclose(A.gravity_dq([0.0, 0.0]), [[K1 + K2, K2], [K2, K2]], rtol=1e-15)
    # Horizontal, elbow bent by π/2, moving: ∂(C q̇)/∂q has only its q2 column, b cos q2 = 0.
    np.testing.assert_allclose(
        A.coriolis_torque_dq([PI / 2, PI / 2], [1.0, 2.0]), np.zeros((2, 2)), atol=1e-17
    )
    # ... and ∂τ/∂q̇ = 2C with h = b sin(π/2) = b: [[-2b q̇2, -2b (q̇1 + q̇2)], [2b q̇1, 0]].
    np.testing.assert_allclose(
        A.torque_dv([0.3, PI / 2], [1.0, 2.0]), [[-4 * B, -6 * B], [2 * B, 0.0]], rtol=1e-15
    )
    # Stretched out (q2 = 0): ∂τ/∂q column 2 gains -b sin q2 (...) = 0 and b cos q2 q̇ terms.
    dq, ddq = np.array([1.5, -0.5]), np.array([3.0, 4.0])
    want12 = K2 * math.cos(0.4) - B * (2 * dq[0] * dq[1] + dq[1] ** 2)
    want22 = K2 * math.cos(0.4) + B * dq[0] ** 2
    want = [[K1 * math.cos(0.4) + K2 * math.cos(0.4), want12], [K2 * math.cos(0.4), want22]]
    np.testing.assert_allclose(A.torque_dq([0.4, 0.0], dq, ddq), want, rtol=1e-14)
    # M⁻¹ at q2 = π/2 (b cos q2 = 0): the inverse of [[a, d], [d, d]].
    a = book.M1 * book.LC1**2 + book.M2 * (book.L1**2 + book.LC2**2) + book.I1 + book.I2
    d = book.M2 * book.LC2**2 + book.I2
    want = np.array([[d, -d], [-d, a]]) / (a * d - d * d)
    np.testing.assert_allclose(A.inertia_inverse([1.0, PI / 2]), want, rtol=1e-13)
    np.testing.assert_allclose(
        A.base_parameters(),
        [a, B, d, book.M1 * book.LC1 + book.M2 * book.L1, book.M2 * book.LC2],
        rtol=1e-15,
    )


def test_the_linearisation_at_the_hanging_rest():
    """At ``x = 0``, ``τ = 0``: ``A = [[0, I], [-M⁻¹ ∂g/∂q, 0]]``, ``B = [[0], [M⁻¹]]``; the
    small oscillations of the double pendulum (real frequencies, no damping)."""
    x, tau = np.zeros(4), np.zeros(2)
    Am, Bm = A.state_derivative_dx(x, tau), A.state_derivative_dtau(x, tau)
    minv = A.inertia_inverse([0.0, 0.0])
    np.testing.assert_array_equal(Am[:2], [[0, 0, 1, 0], [0, 0, 0, 1]])
    np.testing.assert_allclose(Am[2:, :2], -minv @ A.gravity_dq([0.0, 0.0]), rtol=1e-14)
    np.testing.assert_array_equal(Am[2:, 2:], 0.0)
    np.testing.assert_array_equal(Bm[:2], 0.0)
    np.testing.assert_allclose(Bm[2:], minv, rtol=1e-15)
    eig = np.linalg.eigvals(Am)
    np.testing.assert_allclose(eig.real, 0.0, atol=1e-12)
    assert np.all(np.abs(eig.imag) > 1.0)


@pytest.mark.parametrize("params", ARMS)
def test_identities_between_the_derivatives(params, rng):
    s = sample(rng, 200)
    q, dq, tau = s["q"], s["dq"], s["tau"]
    kw = {"params": params}
    minv = A.inertia_inverse(q, **kw)
    np.testing.assert_allclose(minv @ A.inertia(q, **kw), np.broadcast_to(np.eye(2), minv.shape), atol=1e-12)  # fmt: skip
    np.testing.assert_allclose(A.torque_dv(q, dq, **kw), 2 * A.coriolis(q, dq, **kw), atol=1e-15)  # fmt: skip
    ddq = A.forward_dynamics(q, dq, tau, **kw)
    np.testing.assert_allclose(
        A.forward_dynamics_dq(q, dq, tau, **kw),
        -minv @ A.torque_dq(q, dq, ddq, **kw),
        rtol=1e-12,
        atol=1e-12,
    )
    np.testing.assert_allclose(
        A.torque_dq(q, dq, ddq, **kw),
        A.gravity_dq(q, **kw) + A.coriolis_torque_dq(q, dq, **kw)
        + np.einsum("...ijk,...j->...ik", _dm_dq(q, params), ddq),
        atol=1e-12,
    )  # fmt: skip


def _dm_dq(q, params):
    """``∂M/∂q_k`` as (..., i, j, k), by central differences of ``inertia``."""
    return central(lambda x: A.inertia(x, params=params), [q], 0)


# --- the regressor -----------------------------------------------------------------------------


@pytest.mark.parametrize("params", ARMS)
def test_y_theta_is_the_torque(params, rng):
    s = sample(rng, 2000)
    tau = A.torque(s["q"], s["dq"], s["ddq"], params=params)
    y = A.regressor(s["q"], s["dq"], s["ddq"], params=params)
    got = np.einsum("...ij,j->...i", y, A.base_parameters(params=params))
    scale = np.abs(tau).max()
    assert np.abs(got - tau).max() <= 1e-12 * scale
    # Y reads nothing of the arm but g
    other = PelicanParams(g=params.g)
    np.testing.assert_array_equal(A.regressor(s["q"], s["dq"], s["ddq"], params=other), y)


def stacked(rng, n=200, model=None):
    """Ours (2n, 5) and Pinocchio's (2n, 20) regressors stacked over n random states."""
    s = sample(rng, n)
    model = model or load_model()
    data = model.createData()
    ours = A.regressor(s["q"], s["dq"], s["ddq"]).reshape(-1, 5)
    theirs = np.concatenate(
        [
            np.array(pin.computeJointTorqueRegressor(model, data, *st))
            for st in zip(s["q"], s["dq"], s["ddq"])
        ]
    )
    return ours, theirs, s, model


def rank(m):
    sv = np.linalg.svd(m, compute_uv=False)
    return int((sv > 1e-10 * sv[0]).sum())


def test_ranks_and_column_spaces_against_pinocchio(rng):
    ours, theirs, _, model = stacked(rng)
    # Ours: five independent columns (θ is minimal for the coefficients of (5.3)-(5.4)).
    assert rank(ours) == 5
    # Pinocchio's 20 columns (ten per body): rank 6, the base parameters of a planar 2R arm
    # whose centres of mass may lie off the link lines.
    assert rank(theirs) == 6
    # Pinocchio's regressor times the URDF's dynamic parameters is our Y θ.
    pi = np.concatenate([model.inertias[j].toDynamicParameters() for j in (1, 2)])
    np.testing.assert_allclose(theirs @ pi, ours @ A.base_parameters(), atol=1e-12)
    # The book's arms: each centre of mass on its link line. Their columns in Pinocchio's
    # parametrisation (m, first moment along the link, axial moment, per body) have rank 4
    # and lie in the span of ours: b = l1 θ5 ties two of our five.
    first, axial = context(PELICAN, None).directions()
    book_cols = np.column_stack(
        [theirs[:, 10 * i : 10 * i + 10] @ e for i in range(2) for e in (np.eye(10)[0], first[i], axial[i])]
    )  # fmt: skip
    assert rank(book_cols) == 4
    assert rank(np.hstack([ours, book_cols])) == 5
    # The intersection of the two column spaces is exactly that 4-dimensional space ...
    assert rank(ours) + rank(theirs) - rank(np.hstack([ours, theirs])) == 4
    # ... the fifth direction of ours is b alone (l1 changed, which no fixed URDF can do) ...
    assert rank(np.hstack([theirs, ours[:, [1]]])) == 7
    assert rank(np.hstack([book_cols, ours[:, [1]]])) == 5
    # ... and Pinocchio's two others are the first moments across the links.
    across = []
    for i in range(2):  # first moment along z × u, in the plane, normal to the link
        e = np.zeros(10)
        e[1:4] = np.cross([0.0, 0.0, 1.0], first[i][1:4])
        across.append(theirs[:, 10 * i : 10 * i + 10] @ e)
    across = np.column_stack(across)
    assert rank(np.hstack([book_cols, across])) == 6
    assert rank(np.hstack([ours, across])) == 7


def test_pinocchio_face_regressor_is_mapped_from_computejointtorqueregressor(rng):
    """The face's Y (2 × 5) comes from the 2 × 20 regressor alone, also for the variant."""
    for params in (PELICAN, VARIANT):
        s = sample(rng, 100)
        got = P.regressor(s["q"], s["dq"], s["ddq"], params=params)
        theta = P.base_parameters(params=params)
        tau = P.torque(s["q"], s["dq"], s["ddq"], params=params)
        np.testing.assert_allclose(np.einsum("...ij,j->...i", got, theta), tau, atol=1e-11)
        energy = P.energy_regressor(s["q"], s["dq"], params=params) @ theta
        np.testing.assert_allclose(
            energy, P.total_energy(s["q"], s["dq"], params=params), atol=1e-12
        )


# --- the verify section ------------------------------------------------------------------------


def test_the_verify_section_passes_on_the_shipped_urdf():
    checks, extras = derivatives_section(load_model(), 200, 3)
    failed = [c for c in checks if not c.ok]
    assert not failed, failed
    names = {c.name for c in checks}
    assert set(DERIVATIVES) <= names and len(checks) == len(DERIVATIVES) + 3
    assert all(c.section == "derivatives" and c.detail for c in checks)
    assert extras["derivatives"]["random_states"] == 200
    # the thirteen quantities of the derivatives group, named here independently of the registry
    assert DERIVATIVES == [
        "torque_dq", "torque_dv", "gravity_dq", "coriolis_torque_dq", "coriolis_torque_dv",
        "inertia_inverse", "forward_dynamics_dq", "forward_dynamics_dv", "state_derivative_dx",
        "state_derivative_dtau", "regressor", "energy_regressor", "base_parameters",
    ]  # fmt: skip


def test_the_verify_section_fails_on_an_arm_one_percent_off():
    heavier = PelicanParams(**{**book.TABLE_5_1, "m2": 1.01 * book.M2})
    checks, _ = derivatives_section(load_model(params=heavier), 50, 0)
    failed = {c.name for c in checks if not c.ok}
    assert {"torque_dq", "inertia_inverse", "base_parameters"} <= failed
    # Y reads no mass, and the URDF's own θ explains its own torques: these still hold.
    assert not failed & {"regressor", "Pinocchio Y π = rnea", "Y θ(URDF) = rnea"}
