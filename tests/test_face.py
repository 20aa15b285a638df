"""The Face protocol and as_face: what every function taking ``face=`` accepts.

Numbers here come from the book (tests/book.py), not from the package: the analytic face of
Table 5.1 must give ``M22 = m2 lc2² + I2`` and the face of another arm its own value.
"""

import math

import numpy as np
import pytest

import book
from pelican_pin import PELICAN, AnalyticFace, PelicanError, PelicanParams, PinocchioFace
from pelican_pin.face import Face, IKSolutions, as_face
from pelican_pin.quantities import FACE_QUANTITIES

M22 = book.M2 * book.LC2**2 + book.I2  # kg m², eq. (5.3)
HEAVY = PelicanParams(m2=3.0)


def test_none_and_analytic_give_the_books_arm():
    for face in (as_face(), as_face(None), as_face("analytic")):
        assert isinstance(face, AnalyticFace) and face.params == PELICAN
        assert face.inertia([0.3, 0.4])[1, 1] == pytest.approx(M22, rel=1e-15)


def test_params_give_the_analytic_face_of_that_arm():
    face = as_face(HEAVY)
    assert isinstance(face, AnalyticFace) and face.params is HEAVY
    assert face.inertia([0.3, 0.4])[1, 1] == pytest.approx(3.0 * book.LC2**2 + book.I2, rel=1e-15)
    assert as_face("analytic", params=HEAVY).params is HEAVY


def test_pinocchio_by_name_with_a_model_or_params():
    face = as_face("pinocchio")
    assert isinstance(face, PinocchioFace) and face.name == "pinocchio"
    assert face.inertia([0.3, 0.4])[1, 1] == pytest.approx(M22, abs=1e-14)
    heavy = as_face("pinocchio", params=HEAVY)
    assert heavy.inertia([0.3, 0.4])[1, 1] == pytest.approx(3.0 * book.LC2**2 + book.I2, abs=1e-14)
    model = heavy.model
    assert as_face("pinocchio", model=model).model is model


def test_a_face_object_is_returned_as_it_is():
    face = AnalyticFace(HEAVY)
    assert as_face(face) is face
    pin = PinocchioFace()
    assert as_face(pin) is pin


@pytest.mark.parametrize("bad", ["mujoco", "", 3.0, {"m2": 3.0}, object()])
def test_anything_else_is_a_pelican_error_saying_what_is_accepted(bad):
    with pytest.raises(PelicanError, match="face must be"):
        as_face(bad)


def test_a_partial_face_is_rejected_naming_what_it_lacks():
    class Partial:
        name, params = "partial", PELICAN

        def inertia(self, q):
            return np.eye(2)

    with pytest.raises(PelicanError, match=r"Partial lacks .*coriolis"):
        as_face(Partial())


@pytest.mark.parametrize("cls", [PinocchioFace, AnalyticFace, Face])
def test_a_face_class_is_refused_not_taken_for_a_face(cls):
    # as_face(PinocchioFace) returned the class (its params property and methods satisfy the
    # protocol check); required_torque(t, face=PinocchioFace) then raised a TypeError
    with pytest.raises(
        PelicanError, match=rf"a face object \(an instance, .*got the class {cls.__name__}$"
    ):
        as_face(cls)
    from pelican_pin import trajectory

    with pytest.raises(PelicanError, match=r"got the class"):
        trajectory.required_torque(0.5, face=cls)


def test_both_faces_have_one_method_per_registry_entry():
    members = {n for n, v in vars(Face).items() if callable(v) and not n.startswith("_")}
    assert members == set(FACE_QUANTITIES)
    for cls in (AnalyticFace, PinocchioFace):
        assert set(FACE_QUANTITIES) <= set(vars(cls)), cls  # real methods, not __getattr__


def test_each_method_shows_the_docstring_of_its_function():
    from pelican_pin import analytic
    from pelican_pin.pin_face import derivatives, dynamics, kinematics

    for name in FACE_QUANTITIES:
        pin_fn = next(
            getattr(m, name) for m in (kinematics, dynamics, derivatives) if hasattr(m, name)
        )
        assert getattr(AnalyticFace, name).__doc__ == getattr(analytic, name).__doc__, name
        assert getattr(PinocchioFace, name).__doc__ == pin_fn.__doc__, name
        assert pin_fn.__doc__.strip() and pin_fn.__doc__ != getattr(analytic, name).__doc__, name
    assert "``crba``" in PinocchioFace.inertia.__doc__  # the Pinocchio face's own docstring
    assert "``crba``" not in AnalyticFace.inertia.__doc__


def test_a_face_class_without_a_function_for_a_method_is_refused():
    from pelican_pin.analytic import kinematics
    from pelican_pin.face import document_methods

    with pytest.raises(TypeError, match=r"AnalyticFace\.inertia has no module function"):
        document_methods(AnalyticFace, kinematics)

    class Short:
        fk = AnalyticFace.fk

    with pytest.raises(TypeError, match=r"Short\.jacobian has no module function"):
        document_methods(Short, kinematics)


def test_ik_returns_both_solutions_by_name():
    sol = AnalyticFace().ik([0.2, -0.3])
    assert isinstance(sol, IKSolutions)
    assert sol.q_pos[1] >= 0 >= sol.q_neg[1]
    np.testing.assert_allclose(AnalyticFace().fk(sol.q_neg), [0.2, -0.3], atol=1e-15)


@pytest.mark.parametrize("face", [AnalyticFace(), PinocchioFace()], ids=["analytic", "pinocchio"])
def test_the_methods_default_tolerances_are_the_functions(face):
    # |det J| <= 1e-9 l1 l2, i.e. q2 within about 1e-9 rad of 0 or ±π (Fig. 5.4)
    np.testing.assert_array_equal(face.is_singular([[0.3, 0.9e-9], [0.3, 1.5e-9]]), [True, False])
    # a target 1.5e-9 (relative, in c) beyond the reach is unreachable; 0.5e-9 is projected
    l1, l2 = book.L1, book.L2
    for excess, reachable in ((0.5e-9, True), (1.5e-9, False)):
        r = math.sqrt(l1**2 + l2**2 + 2 * l1 * l2 * (1 + excess))
        if reachable:
            np.testing.assert_allclose(face.ik([r, 0.0]).q_pos, [math.pi / 2, 0.0], atol=1e-4)
        else:
            with pytest.raises(PelicanError, match="unreachable"):
                face.ik([r, 0.0])


# --- one arm per call: a face object or PelicanParams already names it ------------------------


def test_params_may_only_repeat_the_arm_of_a_face_object():
    face = AnalyticFace(HEAVY)
    assert as_face(face, params=HEAVY) is face
    assert as_face(face, params=PelicanParams(m2=3.0 * (1 + 1e-14))) is face  # rounding only
    with pytest.raises(
        PelicanError, match=r"describe two arms \(face vs params: m2 = 2\.0458 vs 3\.0\)"
    ):
        as_face(AnalyticFace(), params=HEAVY)
    with pytest.raises(
        PelicanError, match=r"describe two arms \(face vs params: m2 = 3\.0 vs 2\.0458\)"
    ):
        as_face(HEAVY, params=PELICAN)
    assert as_face(HEAVY, params=HEAVY).params == HEAVY
    with pytest.raises(PelicanError, match="params must be a PelicanParams"):
        as_face(face, params={"m2": 3.0})


def test_a_model_goes_with_the_pinocchio_face_only():
    model = PinocchioFace().model
    for face in (None, "analytic", PELICAN):
        with pytest.raises(PelicanError, match="model= is used by the Pinocchio face only"):
            as_face(face, model=model)
    with pytest.raises(PelicanError, match=r"model= and face=AnalyticFace\(\.\.\.\) describe two"):
        as_face(AnalyticFace(), model=model)
    pino = PinocchioFace(model)
    assert as_face(pino, model=model) is pino
    with pytest.raises(PelicanError, match="describe two arms"):
        as_face(pino, model=PinocchioFace(params=HEAVY).model)


def test_same_arm_allows_rounding_and_nothing_more():
    from pelican_pin.face import SAME_ARM_RTOL, same_arm

    assert SAME_ARM_RTOL == 1e-12
    assert same_arm(PELICAN, PelicanParams(lc2=book.LC2 * (1 + 0.5e-12)))
    assert not same_arm(PELICAN, PelicanParams(lc2=book.LC2 * (1 + 2e-12)))
    assert same_arm(PelicanParams(g=0.0), PelicanParams(g=0.0))
    assert not same_arm(PelicanParams(g=0.0), PelicanParams(g=1e-300))
