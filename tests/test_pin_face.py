"""The Pinocchio face: the same numbers as the analytic face, from Pinocchio on the URDF.

Tolerances: the faces evaluate the same quantities by different algorithms (closed form vs
recursive algorithms through 6-D spatial algebra), so they differ by float64 rounding, a few ulps
of each quantity's magnitude for the sampled ranges. Each tolerance is about 100 times that; a
1 % change of any parameter moves the quantities by 1e-4 or more.
"""

import math

import numpy as np
import pinocchio as pin
import pytest

import book
import pelican_pin
import states
from pelican_pin import (
    PELICAN,
    AnalyticFace,
    PelicanError,
    PelicanParams,
    PinocchioFace,
    load_model,
    pin_face,
)
from pelican_pin import analytic as A
from pelican_pin import pin_face as P
from pelican_pin.face import Face
from pelican_pin.quantities import FACE_QUANTITIES
from states import make_arg

PI = math.pi
VARIANT = PelicanParams(**states.VARIANT)
HAND_Q = [
    (0.0, 0.0),
    (PI / 2, 0.0),
    (PI, 0.0),
    (0.0, PI),
    (-PI / 2, PI / 2),
    (0.7, 0.0),
    (1.0, -PI),
]

# The quantities compared here, with the registry's tolerances (float64 rounding of each
# quantity's magnitude over these ranges, times about 100; the reasons are in the registry).
CASES = {n: q for n, q in FACE_QUANTITIES.items() if q.group != "derivatives" and q.formula}


def states(rng, n):
    """Random states (full circle, realistic speeds and torques) plus the hand-picked ones."""
    k = len(HAND_Q)
    s = {
        "q": np.concatenate([rng.uniform(-PI, PI, (n, 2)), HAND_Q]),
        "dq": np.concatenate([rng.uniform(-3.0, 3.0, (n, 2)), np.tile([1.3, -0.6], (k, 1))]),
        "ddq": np.concatenate([rng.uniform(-30.0, 30.0, (n, 2)), np.tile([-4.0, 9.0], (k, 1))]),
        "tau": np.concatenate(
            [rng.uniform(-1.0, 1.0, (n, 2)) * [150.0, 15.0], np.tile([40.0, -5.0], (k, 1))]
        ),
    }
    s["x"] = np.concatenate([s["q"], s["dq"]], -1)
    return s


FACES = [
    pytest.param({}, {}, id="shipped-urdf"),
    pytest.param({"params": VARIANT}, {"params": VARIANT}, id="variant-in-memory"),
]


def test_the_face_has_every_model_quantity_of_the_analytic_face():
    quantities = set(A.__all__) - {"AnalyticFace", "Options", "precompile"}
    assert set(FACE_QUANTITIES) == quantities == set(P.__all__) - {"PinocchioFace"}
    face = P.PinocchioFace()
    assert isinstance(face, Face) and isinstance(A.AnalyticFace(), Face)
    for name in FACE_QUANTITIES:  # real methods: visible to dir() and tab completion
        assert name in dir(P.PinocchioFace) and name in dir(A.AnalyticFace)
        assert callable(getattr(P.PinocchioFace, name))


def test_the_registry_states_a_tolerance_and_its_reason_for_every_quantity():
    assert len(FACE_QUANTITIES) == 32
    for q in FACE_QUANTITIES.values():
        assert 0.0 <= q.tol <= 1e-8 and q.why  # far below a 1 % change of any parameter
    assert FACE_QUANTITIES["is_singular"].tol == 0.0  # verdicts must agree exactly


@pytest.mark.parametrize(("akw", "pkw"), FACES)
@pytest.mark.parametrize("name", list(CASES))
def test_every_quantity_agrees_with_the_analytic_face(name, akw, pkw, rng):
    kinds, atol = CASES[name].args, CASES[name].tol
    s = states(rng, 1000)
    args = [s[k] for k in kinds]
    want = getattr(A, name)(*args, **akw)
    got = getattr(P, name)(*args, **pkw)
    assert got.shape == want.shape and got.dtype == want.dtype
    np.testing.assert_allclose(got, want, rtol=0, atol=atol)


@pytest.mark.parametrize(("akw", "pkw"), FACES)
def test_singularities_and_ik_agree(akw, pkw, rng):
    q = np.array([[0.3, 0.0], [0.3, PI], [0.3, -PI], [0.3, 0.9e-9], [0.3, 1.1e-9], [0.3, 0.5]])
    np.testing.assert_array_equal(P.is_singular(q, **pkw), [True] * 4 + [False] * 2)
    np.testing.assert_array_equal(P.is_singular(q, **pkw), A.is_singular(q, **akw))
    np.testing.assert_array_equal(
        P.is_singular(q, tol=0.6, **pkw), A.is_singular(q, tol=0.6, **akw)
    )
    p = A.fk(states(rng, 1000)["q"], **akw)
    for got, want in zip(P.ik(p, **pkw), A.ik(p, **akw)):
        np.testing.assert_allclose(got, want, atol=1e-12)
    for sol in P.ik(p, **pkw):  # the round trip through Pinocchio's own kinematics
        np.testing.assert_allclose(P.fk(sol, **pkw), p, atol=1e-9)
    with pytest.raises(PelicanError, match="unreachable"):
        P.ik([1.0, 0.0], **pkw)
    assert np.isnan(P.ik([[1.0, 0.0]], on_unreachable="nan", **pkw)[0]).all()


def test_the_default_model_is_the_shipped_file_and_a_given_model_wins(rng):
    s = states(rng, 20)
    q, dq = s["q"], s["dq"]
    shipped = pelican_pin.load_model(urdf=pelican_pin.urdf_path())
    np.testing.assert_array_equal(P.inertia(q), P.inertia(q, model=shipped))
    variant = pelican_pin.load_model(params=VARIANT)
    # The model's numbers are used, params is then only validated.
    np.testing.assert_allclose(
        P.torque(q, dq, s["ddq"], model=variant),
        A.torque(q, dq, s["ddq"], params=VARIANT),
        atol=1e-11,
    )
    np.testing.assert_allclose(P.fk(q, model=variant), A.fk(q, params=VARIANT), atol=1e-13)
    np.testing.assert_allclose(
        P.ik(A.fk(q, params=VARIANT), model=variant)[0],
        A.ik(A.fk(q, params=VARIANT), params=VARIANT)[0],
        atol=1e-12,
    )
    assert P.is_singular([0.0, 1e-8], tol=1e-9, model=variant) == False  # noqa: E712
    # Another gravity (params.g) reaches Pinocchio through the in-memory model.
    moon = PELICAN.replace(g=1.62)
    np.testing.assert_allclose(P.gravity(q, params=moon), A.gravity(q, params=moon), atol=1e-13)
    np.testing.assert_allclose(P.gravity(q, params=moon), A.gravity(q) * 1.62 / 9.81, atol=1e-13)


def test_a_wrong_model_is_rejected():
    with pytest.raises(PelicanError, match=r"model must be a pinocchio\.Model"):
        P.inertia([0.0, 0.0], model="pelican.urdf")
    with pytest.raises(PelicanError, match="not a Pelican"):
        P.inertia([0.0, 0.0], model=pin.buildSampleModelManipulator())
    with pytest.raises(PelicanError, match="params must be a PelicanParams"):
        P.inertia([0.0, 0.0], params={"m1": 1.0})


# --- Pinocchio's own consistency ---------------------------------------------------------------


@pytest.mark.parametrize("pkw", [{}, {"params": VARIANT}], ids=["shipped", "variant"])
def test_pinocchio_identities(pkw, rng):
    s = states(rng, 1000)
    q, dq, ddq, tau = s["q"], s["dq"], s["ddq"], s["tau"]
    mv = lambda a, v: np.einsum("nij,nj->ni", a, v)  # noqa: E731
    c, g = P.coriolis(q, dq, **pkw), P.gravity(q, **pkw)
    # nonLinearEffects = C q̇ + g; rnea = M q̈ + C q̇ + g.
    np.testing.assert_allclose(P.nonlinear_effects(q, dq, **pkw), mv(c, dq) + g, atol=1e-12)
    np.testing.assert_allclose(
        P.torque(q, dq, ddq, **pkw), mv(P.inertia(q, **pkw), ddq) + mv(c, dq) + g, atol=1e-11
    )
    # rnea(aba(τ)) = τ and aba(rnea(q̈)) = q̈.
    np.testing.assert_allclose(
        P.torque(q, dq, P.forward_dynamics(q, dq, tau, **pkw), **pkw), tau, atol=1e-9
    )
    np.testing.assert_allclose(
        P.forward_dynamics(q, dq, P.torque(q, dq, ddq, **pkw), **pkw), ddq, atol=1e-9
    )
    # Ṁ from the RNEA derivatives equals C + Cᵀ from computeCoriolisMatrix (two algorithms).
    np.testing.assert_allclose(P.inertia_dot(q, dq, **pkw), c + c.transpose(0, 2, 1), atol=1e-13)
    cex = P.coriolis_exercise(q, dq, **pkw)
    np.testing.assert_allclose(mv(cex, dq), mv(c, dq), atol=1e-13)
    np.testing.assert_allclose(
        P.total_energy(q, dq, **pkw),
        P.kinetic_energy(q, dq, **pkw) + P.potential_energy(q, **pkw),
        atol=1e-13,
    )
    np.testing.assert_allclose(
        P.lagrangian(q, dq, **pkw),
        P.kinetic_energy(q, dq, **pkw) - P.potential_energy(q, **pkw),
        atol=1e-13,
    )
    np.testing.assert_allclose(
        P.state_derivative(s["x"], tau, **pkw),
        np.concatenate([dq, P.forward_dynamics(q, dq, tau, **pkw)], -1),
        atol=0,
    )
    np.testing.assert_allclose(
        P.det_jacobian(q, **pkw), np.linalg.det(P.jacobian(q, **pkw)), atol=1e-15
    )


@pytest.mark.parametrize("pkw", [{}, {"params": VARIANT}], ids=["shipped", "variant"])
def test_pinocchio_jacobians_against_finite_differences(pkw, rng):
    s = states(rng, 1000)
    q, dq = s["q"], s["dq"]
    h = 1e-6
    # Rounding ~eps 0.54 / h ~ 1e-10 dominates; truncation ~h² ~ 1e-12.
    fd = np.stack(
        [(P.fk(q + h * e, **pkw) - P.fk(q - h * e, **pkw)) / (2 * h) for e in np.eye(2)], -1
    )
    np.testing.assert_allclose(P.jacobian(q, **pkw), fd, atol=1e-8)
    fd_jdot = (P.jacobian(q + h * dq, **pkw) - P.jacobian(q - h * dq, **pkw)) / (2 * h)
    np.testing.assert_allclose(P.jacobian_dot(q, dq, **pkw), fd_jdot, atol=3e-8)
    fd_mdot = (P.inertia(q + h * dq, **pkw) - P.inertia(q - h * dq, **pkw)) / (2 * h)
    np.testing.assert_allclose(P.inertia_dot(q, dq, **pkw), fd_mdot, atol=1e-9)
    fd_g = np.stack(
        [
            (P.potential_energy(q + h * e, **pkw) - P.potential_energy(q - h * e, **pkw)) / (2 * h)
            for e in np.eye(2)
        ],
        -1,
    )
    np.testing.assert_allclose(P.gravity(q, **pkw), fd_g, atol=3e-8)


def test_potential_energy_is_zero_at_the_shoulder_height():
    # U = -Σ m g y_com: zero for both centres of mass at y = 0, i.e. both links horizontal.
    assert abs(P.potential_energy([PI / 2, 0.0])) < 1e-14
    assert abs(P.potential_energy([-PI / 2, 0.0])) < 1e-14


# --- batches, scalars and bad input ------------------------------------------------------------

KINDS = {name: q.args for name, q in CASES.items()}
KINDS.update({"is_singular": ("q",), "ik": ("p",)})


@pytest.mark.parametrize("name", sorted(KINDS))
def test_batches_give_the_element_wise_numbers_and_analytic_shapes(name, rng):
    fn = getattr(P, name)
    for batch in [(), (5,), (3, 4)]:
        args = [make_arg(k, batch, rng) for k in KINDS[name]]
        out, ref = fn(*args), getattr(A, name)(*args)
        out, ref = (out, ref) if name == "ik" else ((out,), (ref,))
        for res, want in zip(out, ref):
            assert res.shape == want.shape and res.dtype == want.dtype
            assert type(res) is type(want)  # numpy scalar for one state, like the analytic face
        for idx in np.ndindex(*batch):
            single = fn(*(a[idx] for a in args))
            single = single if name == "ik" else (single,)
            for res, one in zip(out, single):
                np.testing.assert_array_equal(res[idx], one)


@pytest.mark.parametrize("name", sorted(n for n, k in KINDS.items() if len(k) > 1))
def test_batch_shapes_broadcast_and_mismatches_are_named(name, rng):
    fn = getattr(P, name)
    kinds = KINDS[name]
    args = [make_arg(k, (3, 1), rng) for k in kinds[:1]] + [
        make_arg(k, (4,), rng) for k in kinds[1:]
    ]
    assert fn(*args).shape[:2] == (3, 4)
    bad = [make_arg(k, (3,), rng) for k in kinds[:-1]] + [make_arg(kinds[-1], (4,), rng)]
    with pytest.raises(PelicanError, match=rf"batch shapes do not match: .*{kinds[-1]} \(4, "):
        fn(*bad)


BAD = [
    (lambda good: good[..., :1], "shape"),
    (lambda good: np.where(np.arange(good.shape[-1]) == 0, np.nan, good), "NaN"),
    (lambda good: np.where(np.arange(good.shape[-1]) == 0, np.inf, good), "inf"),
    (lambda good: ["a"] * good.shape[-1], "real numbers"),
    (lambda good: good + 1j, "real numbers"),
    (lambda good: np.ones(good.shape[-1], bool), "real numbers"),
    (lambda good: None, "real numbers"),
    (lambda good: [[0.1, 0.2], [0.3]], "numeric array"),
]


@pytest.mark.parametrize("name", sorted(KINDS))
def test_bad_arguments_raise_pelican_error_naming_them(name, rng):
    fn = getattr(P, name)
    kinds = KINDS[name]
    for pos, kind in enumerate(kinds):
        for corrupt, what in BAD:
            args = [make_arg(k, (), rng) for k in kinds]
            args[pos] = corrupt(args[pos])
            with pytest.raises(PelicanError, match=rf"^{kind} .*{what}"):
                fn(*args)
    args = [make_arg(k, (), rng) for k in kinds]
    with pytest.raises(PelicanError, match="params must be a PelicanParams"):
        fn(*args, params="PELICAN")
    with pytest.raises(PelicanError, match=r"model must be a pinocchio\.Model"):
        fn(*args, model=object())


@pytest.mark.parametrize("tol", [-1.0, float("nan"), "x", None, True, 1j])
def test_bad_tolerances(tol):
    with pytest.raises(PelicanError, match="tol must be a finite number"):
        P.is_singular([0.0, 0.0], tol=tol)
    with pytest.raises(PelicanError, match="tol must be a finite number"):
        P.ik([0.1, -0.2], tol=tol)


# --- the bound face ----------------------------------------------------------------------------


def test_pinocchio_face_binds_its_model(rng):
    variant_model = pelican_pin.load_model(params=VARIANT)
    face = pin_face.PinocchioFace(variant_model)
    assert face.name == "pinocchio" and face.model is variant_model
    q, dq = make_arg("q", (4,), rng), make_arg("dq", (4,), rng)
    np.testing.assert_array_equal(face.coriolis(q, dq), P.coriolis(q, dq, model=variant_model))
    np.testing.assert_allclose(face.inertia(q), A.inertia(q, params=VARIANT), atol=1e-13)
    assert set(FACE_QUANTITIES) <= set(dir(face))
    default = pin_face.PinocchioFace()
    assert default.model is pelican_pin.default_model()
    np.testing.assert_array_equal(default.gravity(q), P.gravity(q))
    by_params = pin_face.PinocchioFace(params=VARIANT)
    np.testing.assert_allclose(by_params.gravity(q), A.gravity(q, params=VARIANT), atol=1e-12)
    assert "nq=2" in repr(face)
    with pytest.raises(AttributeError):
        face.no_such_quantity
    with pytest.raises(PelicanError, match="model must be"):
        pin_face.PinocchioFace("model.urdf")


# --- the face's params: the model's own ------------------------------------------------------


def test_the_parameters_measured_on_the_shipped_model_are_table_5_1():
    measured = pin_face.PinocchioFace(pelican_pin.load_model()).params
    assert measured.as_dict() == book.TABLE_5_1  # exactly: the URDF's numbers come back


def test_the_parameters_of_a_variant_model_come_back_within_rounding(rng):
    from pelican_pin.face import SAME_ARM_RTOL

    for _ in range(20):
        l1, l2 = rng.uniform(0.1, 1.0, 2)
        v = PelicanParams(
            l1=l1, l2=l2, lc1=l1 * rng.uniform(0.05, 1.0), lc2=l2 * rng.uniform(0.05, 1.0),
            m1=rng.uniform(0.1, 10.0), m2=rng.uniform(0.1, 10.0), I1=rng.uniform(1e-3, 1.0),
            I2=rng.uniform(1e-3, 1.0), g=rng.uniform(0.0, 20.0),
        )  # fmt: skip
        measured = pin_face.PinocchioFace(pelican_pin.load_model(params=v)).params.as_dict()
        for name, want in v.as_dict().items():
            assert abs(measured[name] - want) <= SAME_ARM_RTOL * abs(want), name


def test_params_given_with_a_model_must_be_the_model_s(rng):
    q = make_arg("q", (3,), rng)
    variant = pelican_pin.load_model(params=VARIANT)
    face = pin_face.PinocchioFace(variant, params=VARIANT)  # repeating them is fine
    assert face.params == VARIANT
    assert pin_face.PinocchioFace(variant).params.m2 == pytest.approx(VARIANT.m2, rel=1e-12)
    with pytest.raises(
        PelicanError,
        match=r"params= and model= describe two arms \(model vs params: .*m2 = [\d.]+ vs 2\.0458",
    ):
        pin_face.PinocchioFace(variant, params=PELICAN)
    with pytest.raises(PelicanError, match="params= and model= describe two arms"):
        P.gravity(q, model=variant, params=PELICAN)
    np.testing.assert_array_equal(P.gravity(q, model=variant, params=VARIANT), face.gravity(q))


def test_a_model_with_gravity_up_its_plane_is_refused():
    # Gravity along +y of the book frame: no g >= 0 of the book describes it, so no face.
    text = pelican_pin.urdf_string().replace(
        'rpy="1.5707963267948966 0 0"', 'rpy="-1.5707963267948966 0 0"', 1
    )
    with pytest.raises(PelicanError, match=r"book's form: gravity is \[0.0, 9.81, -?0.0\]"):
        pin_face.PinocchioFace(pin.buildModelFromXML(text))


def test_parameters_given_for_the_model_are_pointed_to_params():
    with pytest.raises(PelicanError, match=r"got PelicanParams; parameters go in params=$"):
        pin_face.PinocchioFace(VARIANT)
    assert pin_face.PinocchioFace(params=VARIANT).params == VARIANT


def regauged(model, rng):
    """The same arm in other frames: moved in the world, and each joint's frame turned by a
    random rotation, so that its axis is no longer a coordinate axis (a CAD export's frames)."""
    out = pin.Model()
    out.gravity = model.gravity
    move = pin.SE3(np.eye(3), np.array([0.3, -0.2, 0.5]))
    turn = {0: move}
    out.addFrame(pin.Frame("base_link", 0, 0, move * model.frames[model.getFrameId("base_link")].placement, pin.FrameType.OP_FRAME))  # fmt: skip
    for j in (1, 2):
        assert model.joints[j].shortname() == "JointModelRZ"  # the shipped axes: local z
        turn[j] = pin.SE3(pin.exp3(rng.normal(size=3)), np.zeros(3))
        parent = model.parents[j]
        before = move if parent == 0 else turn[parent].inverse()
        axis = turn[j].rotation.T @ np.array([0.0, 0.0, 1.0])
        jid = out.addJoint(
            parent,
            pin.JointModelRevoluteUnaligned(axis),
            before * model.jointPlacements[j] * turn[j],
            model.names[j],
        )
        out.appendBodyToJoint(jid, turn[j].actInv(model.inertias[j]), pin.SE3.Identity())
    tip = model.frames[model.getFrameId("tip")]
    out.addFrame(pin.Frame("tip", 2, 0, turn[2].inverse() * tip.placement, pin.FrameType.OP_FRAME))
    return out


def test_the_face_does_not_depend_on_the_model_s_frames(rng):
    model = regauged(pelican_pin.load_model(), rng)
    face = pin_face.PinocchioFace(model)
    s = states(rng, 200)
    for name, q in FACE_QUANTITIES.items():  # the registry's tolerances: float64 rounding
        if name in ("ik", "is_singular"):
            continue
        args = [s[k] for k in q.args]
        want = getattr(A, name)(*args)
        np.testing.assert_allclose(
            getattr(face, name)(*args), want, rtol=0, atol=q.tol, err_msg=name
        )
    p = A.fk(s["q"])
    for got, want in zip(face.ik(p), A.ik(p)):
        np.testing.assert_allclose(got, want, atol=1e-12)  # l1, l2 of the turned frames: ulps
    singular = np.array([[0.3, 0.0], [0.3, math.pi], [0.3, 0.5]])
    np.testing.assert_array_equal(face.is_singular(singular), [True, True, False])
    measured = face.params.as_dict()
    for name, want in book.TABLE_5_1.items():  # rotations round: a few ulps of each number
        assert measured[name] == pytest.approx(want, rel=1e-13, abs=1e-15), name


def test_a_model_without_gravity_measures_g_as_plus_zero():
    measured = pin_face.PinocchioFace(pelican_pin.load_model(params=PELICAN.replace(g=0.0))).params
    assert measured.g == 0.0 and math.copysign(1.0, measured.g) == 1.0  # not -0.0


def test_the_elbow_must_hang_from_the_shoulder_and_the_tip_from_the_elbow():
    model = pin.Model(pelican_pin.load_model())
    tip = model.getFrameId("tip")
    frame = model.frames[tip]
    frame.parentJoint = 1
    model.frames[tip] = frame
    with pytest.raises(
        PelicanError, match=r"not a Pelican arm: its frame 'tip' is on joint 'shoulder'"
    ):
        pin_face.PinocchioFace(model)


def test_a_face_s_params_follow_its_model_changed_in_place():
    # the numbers followed the changed model (its contexts are rebuilt) but params kept the
    # old arm: m2 read 2.0458 while gravity used 3 kg, and so did whatever read face.params
    import pickle

    model = load_model()
    given = PinocchioFace(model, params=PELICAN)
    face = PinocchioFace(model)
    assert face.params.m2 == given.params.m2 == book.M2
    old = model.inertias[2]
    model.inertias[2] = pin.Inertia(3.0, old.lever, old.inertia)
    q = np.array([0.3, -0.7])
    for f in (face, given):
        assert f.params.m2 == pytest.approx(3.0, rel=1e-15)
        np.testing.assert_allclose(f.gravity(q), AnalyticFace(f.params).gravity(q), rtol=1e-13)
    again = pickle.loads(pickle.dumps(face))
    assert again.params == face.params
    np.testing.assert_array_equal(again.gravity(q), face.gravity(q))
