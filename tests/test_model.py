"""Pinocchio loaders: structure, hand-computed dynamics under default gravity, variants, errors."""

import math
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import book
import pelican_pin
from pelican_pin import (
    PELICAN,
    PelicanError,
    PelicanParams,
    load,
    load_model,
    urdf_path,
    urdf_string,
)
from pelican_pin.model import default_model

# Hand-evaluated Table 5.1 formulas (book constants only, nothing from the package).
M11_Q0 = (
    book.M1 * book.LC1**2
    + book.M2 * (book.L1**2 + book.LC2**2 + 2 * book.L1 * book.LC2)
    + book.I1
    + book.I2
)
M12_Q0 = book.M2 * (book.LC2**2 + book.L1 * book.LC2) + book.I2
M22 = book.M2 * book.LC2**2 + book.I2
G1_STRETCHED = (book.M1 * book.LC1 + book.M2 * book.L1 + book.M2 * book.LC2) * book.G
G2_STRETCHED = book.M2 * book.LC2 * book.G

# float64 evaluation of a handful of products of O(1) numbers: 1e-12 is ample.
ATOL = 1e-12


def test_hand_numbers_are_the_book_ones():
    # guards against a typo in the formulas above: the printed numbers, to 4 significant figures
    assert round(2 * M11_Q0, 4) == 0.7193  # λMax{M} = n · M11(0), Table 5.2
    # kg = n (m1 lc1 + m2 l1 + m2 lc2) g = 23.9348...: the book prints 23.94 (rounded up from
    # 23.935 of its rounded intermediate), so compare within the printed precision plus that slip.
    assert pytest.approx(23.9348, abs=5e-5) == 2 * G1_STRETCHED
    assert abs(2 * G1_STRETCHED - 23.94) < 0.006


def test_structure(model):
    assert model.nq == model.nv == 2
    assert list(model.names) == ["universe", "shoulder", "elbow"]
    for name in ("world", "base_link", "link1", "link2", "tip"):
        assert model.existFrame(name)
    for j in (1, 2):
        assert model.joints[j].shortname() == "JointModelRZ"
    np.testing.assert_array_equal(model.gravity.linear, [0.0, 0.0, -9.81])
    np.testing.assert_array_equal(model.effortLimit, book.TAU_MAX)


def test_base_link_is_rotated_so_its_y_is_world_up(model):
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.zeros(2))
    r = data.oMf[model.getFrameId("base_link")].rotation
    np.testing.assert_allclose(r @ [0, 1, 0], [0, 0, 1], atol=1e-15)  # book y = world up
    np.testing.assert_allclose(r @ [1, 0, 0], [1, 0, 0], atol=1e-15)  # book x = world x


def test_crba_at_q0(model):
    data = model.createData()
    m = pin.crba(model, data, np.zeros(2))
    np.testing.assert_allclose(m, [[M11_Q0, M12_Q0], [M12_Q0, M22]], atol=ATOL)


def test_crba_elbow_at_right_angle(model):
    # cos q2 = 0 removes the coupling terms
    data = model.createData()
    m = pin.crba(model, data, np.array([0.3, math.pi / 2]))
    m11 = book.M1 * book.LC1**2 + book.M2 * (book.L1**2 + book.LC2**2) + book.I1 + book.I2
    m12 = book.M2 * book.LC2**2 + book.I2
    np.testing.assert_allclose(m, [[m11, m12], [m12, M22]], atol=ATOL)


def test_gravity_under_default_gravity(model):
    data = model.createData()
    np.testing.assert_allclose(
        pin.computeGeneralizedGravity(model, data, np.zeros(2)), 0, atol=ATOL
    )
    g = pin.computeGeneralizedGravity(model, data, np.array([math.pi / 2, 0.0]))
    np.testing.assert_allclose(g, [G1_STRETCHED, G2_STRETCHED], atol=ATOL)
    g = pin.computeGeneralizedGravity(model, data, np.array([0.0, math.pi / 2]))
    np.testing.assert_allclose(g, [G2_STRETCHED, G2_STRETCHED], atol=ATOL)


def test_rnea_at_rest_is_gravity_and_at_q0_is_m_ddq(model):
    data = model.createData()
    z = np.zeros(2)
    tau = pin.rnea(model, data, np.array([math.pi / 2, 0.0]), z, z)
    np.testing.assert_allclose(tau, [G1_STRETCHED, G2_STRETCHED], atol=ATOL)
    ddq = np.array([1.5, -2.0])
    tau = pin.rnea(model, data, z, z, ddq)
    np.testing.assert_allclose(tau, np.array([[M11_Q0, M12_Q0], [M12_Q0, M22]]) @ ddq, atol=ATOL)


def test_rnea_generic_state_by_hand(model):
    q1, q2, dq1, dq2, a1, a2 = 0.4, -1.1, 1.3, -0.7, 2.0, 3.0
    c2, s2 = math.cos(q2), math.sin(q2)
    m11 = book.M1 * book.LC1**2 + book.M2 * (book.L1**2 + book.LC2**2 + 2 * book.L1 * book.LC2 * c2)
    m11 += book.I1 + book.I2
    m12 = book.M2 * (book.LC2**2 + book.L1 * book.LC2 * c2) + book.I2
    h = book.M2 * book.L1 * book.LC2 * s2
    g1 = (book.M1 * book.LC1 + book.M2 * book.L1) * book.G * math.sin(q1)
    g2 = book.M2 * book.LC2 * book.G * math.sin(q1 + q2)
    tau1 = m11 * a1 + m12 * a2 - h * (2 * dq1 * dq2 + dq2**2) + g1 + g2
    tau2 = m12 * a1 + M22 * a2 + h * dq1**2 + g2
    data = model.createData()
    tau = pin.rnea(model, data, np.array([q1, q2]), np.array([dq1, dq2]), np.array([a1, a2]))
    np.testing.assert_allclose(tau, [tau1, tau2], atol=ATOL)


def test_file_and_in_memory_models_are_equal(model):
    mem = load_model(params=PELICAN)
    assert mem == model
    for j in (1, 2):
        np.testing.assert_array_equal(
            mem.inertias[j].toDynamicParameters(), model.inertias[j].toDynamicParameters()
        )


def test_variant_changes_exactly_the_numbers_it_should(model):
    variant = load_model(params=PelicanParams(m2=3.0))
    assert variant.inertias[1] == model.inertias[1]
    assert variant.inertias[2].mass == 3.0
    np.testing.assert_array_equal(variant.inertias[2].lever, model.inertias[2].lever)
    np.testing.assert_array_equal(variant.inertias[2].inertia, model.inertias[2].inertia)
    for j in (1, 2):
        assert variant.jointPlacements[j] == model.jointPlacements[j]
    # M22 = m2 lc2² + I2 moves by exactly Δm2 lc2²; M at other entries moves as m2 does
    d0, d1 = model.createData(), variant.createData()
    q = np.array([0.2, 0.9])
    dm = pin.crba(variant, d1, q) - pin.crba(model, d0, q)
    np.testing.assert_allclose(dm[1, 1], (3.0 - book.M2) * book.LC2**2, atol=ATOL)
    # the shoulder-only link is untouched: at q2-independent terms only m2 enters
    np.testing.assert_allclose(
        dm[0, 0],
        (3.0 - book.M2) * (book.L1**2 + book.LC2**2 + 2 * book.L1 * book.LC2 * math.cos(0.9)),
        atol=ATOL,
    )


def test_variant_gravity_is_applied():
    moon = load_model(params=PelicanParams(g=1.62))
    np.testing.assert_array_equal(moon.gravity.linear, [0.0, 0.0, -1.62])
    g = pin.computeGeneralizedGravity(moon, moon.createData(), np.array([math.pi / 2, 0.0]))
    np.testing.assert_allclose(g, np.array([G1_STRETCHED, G2_STRETCHED]) * 1.62 / 9.81, atol=ATOL)


def test_load_gives_robot_wrapper_with_geometry():
    robot = load()
    assert isinstance(robot, pin.RobotWrapper)
    assert robot.model.nq == 2
    names = {g.name.rsplit("_", 1)[0] for g in robot.visual_model.geometryObjects}
    assert {"base_link", "link1", "link2", "tip"} <= names
    assert robot.collision_model.ngeoms == robot.visual_model.ngeoms == 5
    variant = load(params=PelicanParams(l1=0.3))
    assert variant.model.jointPlacements[2].translation[1] == pytest.approx(-0.3)


def test_load_model_from_a_given_file(tmp_path):
    path = pelican_pin.write_urdf(tmp_path / "variant.urdf", PelicanParams(m1=7.0))
    assert load_model(urdf=path).inertias[1].mass == 7.0
    assert load_model(urdf=str(path)).inertias[1].mass == 7.0


def test_default_model_is_cached():
    assert pelican_pin.default_model() is pelican_pin.default_model()


def test_missing_file(tmp_path):
    missing = tmp_path / "nope.urdf"
    with pytest.raises(PelicanError, match=r"URDF file not found: .*nope\.urdf"):
        load_model(urdf=missing)
    with pytest.raises(PelicanError, match="not found"):
        load(urdf=missing)
    with pytest.raises(PelicanError, match=r"URDF path '.*' is a folder; give the path of a"):
        load_model(urdf=tmp_path)


def test_urdf_text_given_as_a_path_is_said_to_be_text():
    """load_model(urdf=urdf_string()) raised OSError "File name too long" from Path.is_dir; a
    short text was "URDF file not found: <robot ...>"."""
    for loader in (load_model, load):
        for text in (urdf_string(), '  <robot name="x"/>'):
            with pytest.raises(
                PelicanError, match=r"^urdf must be the path of a URDF file, got XML text; write"
            ):
                loader(urdf=text)
    with pytest.raises(PelicanError, match=r"^cannot read the URDF path 'aaaa.*File name too long"):
        load_model(urdf="a" * 5000)


def test_load_reads_a_relative_mesh_from_the_urdf_s_folder(tmp_path, monkeypatch):
    """A mesh beside the URDF (filename="bar.stl") was not found unless the process ran in
    that folder; a package:// mesh is refused with the way to load it."""
    trimesh = pytest.importorskip("trimesh")
    folder = tmp_path / "arm"
    folder.mkdir()
    trimesh.creation.box((0.02, 0.26, 0.02)).export(folder / "bar.stl")
    box = re.compile(r'<box size="[^"]*"\s*/>')
    (folder / "rel.urdf").write_text(box.sub('<mesh filename="bar.stl"/>', urdf_string(), 1))
    pkg = box.sub('<mesh filename="package://arm/bar.stl"/>', urdf_string(), 1)
    (folder / "pkg.urdf").write_text(pkg)
    monkeypatch.chdir(tmp_path)  # not the URDF's folder
    robot = load(urdf="arm/rel.urdf")
    models = (robot.visual_model, robot.collision_model)
    meshes = [g.meshPath for m in models for g in m.geometryObjects]
    assert str(folder.resolve() / "bar.stl") in meshes
    with pytest.raises(
        PelicanError,
        match=r"^cannot read the geometry of arm/pkg\.urdf: .*package://arm/bar\.stl.* need their "
        r"package folders: pinocchio\.RobotWrapper\.BuildFromURDF\(path, package_dirs\)",
    ):
        load(urdf="arm/pkg.urdf")


def test_malformed_file(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot", encoding="utf-8")
    with pytest.raises(PelicanError, match=r"malformed URDF \(.*bad\.urdf\)"):
        load_model(urdf=bad)
    truncated = tmp_path / "truncated.urdf"
    truncated.write_text(urdf_string()[:2000], encoding="utf-8")
    with pytest.raises(PelicanError, match="malformed URDF"):
        load_model(urdf=truncated)


def test_binary_file(tmp_path):
    blob = tmp_path / "blob.urdf"
    blob.write_bytes(b"\xff\xfe\x00\x01")
    with pytest.raises(PelicanError, match="cannot read URDF file"):
        load_model(urdf=blob)


def test_a_urdf_that_is_not_a_pelican(tmp_path):
    one = tmp_path / "one.urdf"
    one.write_text(
        "<robot name='r'><link name='a'/><link name='b'><inertial><mass value='1'/>"
        "<inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' izz='1'/></inertial></link>"
        "<joint name='j' type='revolute'><parent link='a'/><child link='b'/>"
        "<axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' velocity='1'/></joint></robot>",
        encoding="utf-8",
    )
    with pytest.raises(PelicanError, match=r"is not a Pelican arm: it has nq=1"):
        load_model(urdf=one)
    renamed = tmp_path / "renamed.urdf"
    renamed.write_text(urdf_string().replace('"elbow"', '"knee"'), encoding="utf-8")
    with pytest.raises(PelicanError, match=r"joints \('shoulder', 'knee'\)"):
        load_model(urdf=renamed)
    no_tip = tmp_path / "no_tip.urdf"
    no_tip.write_text(urdf_string().replace('"tip"', '"hand"'), encoding="utf-8")
    with pytest.raises(PelicanError, match="no frame 'tip'"):
        load_model(urdf=no_tip)


def test_bad_arguments():
    with pytest.raises(PelicanError, match="not both"):
        load_model(params=PELICAN, urdf="x.urdf")
    with pytest.raises(PelicanError, match="params must be a PelicanParams"):
        load_model(params={"m1": 1.0})


@pytest.mark.parametrize("loader", [load_model, load])
@pytest.mark.parametrize("path", ["my.urdf", Path("arms") / "my.urdf"], ids=str)
def test_a_path_given_as_params_says_to_pass_urdf(loader, path):
    with pytest.raises(PelicanError) as exc:
        loader(path)
    assert str(exc.value) == (
        f"params must be a PelicanParams, got {type(path).__name__}; "
        f"to load a URDF file pass urdf={str(path)!r}"
    )


@pytest.mark.parametrize(
    ("given", "hint"),
    [
        ("m2=3.0", "read NAME=VALUE pairs or a .json/.toml file with "),
        ("arm.json", "pelican_pin.params.parse_params('arm.json')"),
        ({"m2": 3.0}, "got dict; build one from it with pelican_pin.params.parse_params(d) or"),
    ],
    ids=str,
)
def test_parameters_in_another_form_say_how_to_read_them(given, hint):
    """Not "pass urdf='m2=3.0'": that hint is for URDF paths only."""
    with pytest.raises(PelicanError, match=r"^params must be a PelicanParams") as exc:
        load_model(params=given)
    assert hint in str(exc.value) and "urdf=" not in str(exc.value)


@pytest.mark.parametrize(
    ("text", "line", "reason"),
    [
        ("<robot name='x'>\n  <link name='a'/>\n", 3, "no element found"),  # never closed
        ("<?xml version='1.0'?>\n<robot name='x'>\n<link name='a'></robot>", 3, "mismatched tag"),
        ("not XML at all", 1, "syntax error"),
        ("", 1, "no element found"),
    ],
    ids=["unclosed", "mismatched", "not-xml", "empty"],
)
@pytest.mark.parametrize("loader", [load_model, load])
def test_malformed_xml_is_reported_without_parser_noise(
    tmp_path, capfd, loader, text, line, reason
):
    bad = tmp_path / "bad.urdf"
    bad.write_text(text, encoding="utf-8")
    capfd.readouterr()
    with pytest.raises(PelicanError) as exc:
        loader(urdf=bad)
    message = str(exc.value)
    assert message.startswith(f"malformed URDF ({bad}): not well-formed XML at line {line}, ")
    assert f"({reason});" in message and message.endswith("<robot name=...>...</robot>")
    assert capfd.readouterr().err == ""  # Pinocchio's C++ parser never saw the text


@pytest.mark.parametrize(
    ("text", "found"),
    [("<urdf name='x'/>", "<urdf>"), ("<robot/>", "<robot> without a name")],
)
def test_the_root_must_be_a_named_robot(tmp_path, capfd, text, found):
    bad = tmp_path / "root.urdf"
    bad.write_text(text, encoding="utf-8")
    capfd.readouterr()
    with pytest.raises(
        PelicanError, match=rf"malformed URDF \(.*root\.urdf\): the root element is {found};"
    ):
        load_model(urdf=bad)
    assert capfd.readouterr().err == ""


def test_valid_urdfs_pass_the_xml_check(tmp_path, capfd, model):
    capfd.readouterr()
    assert load_model(urdf=pelican_pin.urdf_path()) == model
    assert load(urdf=pelican_pin.urdf_path()).model == model
    # a prefix without xmlns is well-formed XML that Pinocchio accepts (ElementTree would not)
    tagged = tmp_path / "tagged.urdf"
    tagged.write_text(
        urdf_string().replace("</robot>", "<gazebo><sensor:camera name='c'/></gazebo></robot>"),
        encoding="utf-8",
    )
    assert load_model(urdf=tagged) == model
    assert capfd.readouterr().err == ""


def test_masses_pinocchio_cannot_hold_are_refused():
    """Below about 1e-15 kg Pinocchio's inertia algebra moved link 1's centre of mass from
    0.0983 m to 0.0199 m, silently: the face's gravity torques were 40 % off."""
    tiny = PELICAN.replace(m1=1e-16, m2=1e-16, I1=1e-19, I2=1e-19)
    with pytest.raises(PelicanError, match=r"^generated URDF: the link of joint 'shoulder' has "
                       r"mass 1e-16 kg, below 1e-14 kg"):  # fmt: skip
        load_model(params=tiny)
    small = PELICAN.replace(m1=1e-13, m2=1e-13, I1=1e-16, I2=1e-16)
    model = load_model(params=small)  # held exactly from here up
    assert [float(model.inertias[j].lever[1]) for j in (1, 2)] == [-PELICAN.lc1, -PELICAN.lc2]


@pytest.mark.parametrize(
    "old, new, message",
    [
        ('mass value="2.0458"', 'mass value="-2.0458"',
         r"the link of joint 'elbow' has mass -2\.0458 kg; a body's mass is a number >= 0"),
        ('izz="0.0116"', 'izz="-0.0116"',
         r"the link of joint 'elbow' has the rotational inertia \[\[0\.0116, .*-0\.0116\]\] "
         r"kg m², which is not positive semi-definite"),
        ('ixx="0.1213" ixy="0"', 'ixx="0.1213" ixy="0.5"',  # a positive diagonal, det < 0
         r"the link of joint 'shoulder' has the rotational inertia \[\[0\.1213, 0\.5, 0\.0\], "),
    ],
)  # fmt: skip
def test_links_no_body_has_are_refused_by_the_loaders(old, new, message, tmp_path):
    """A URDF with a negative mass loaded silently: pin.rnea gave [-4.69e64, 0.0375] N m."""
    path = tmp_path / "arm.urdf"
    assert urdf_string().count(old) == 1
    path.write_text(urdf_string().replace(old, new), encoding="utf-8")
    for loader in (load_model, pelican_pin.load):
        with pytest.raises(PelicanError, match=rf"^{re.escape(str(path))}: {message}"):
            loader(urdf=path)
    zero = tmp_path / "zero.urdf"  # a massless link is a body (verify reports it as a failure)
    zero.write_text(urdf_string().replace('mass value="2.0458"', 'mass value="0"'))
    assert load_model(urdf=zero).inertias[2].mass == 0.0


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: load_model(urdf=b"x.urdf"), r"^urdf must be the path of a URDF file .* got bytes"),
        (lambda: load_model(urdf=3), r"^urdf must be the path of a URDF file .* got int 3"),
        (lambda: default_model({"m2": 3}), r"^params must be a PelicanParams, got dict$"),
    ],
)
def test_loaders_name_an_argument_of_the_wrong_type(call, message):
    with pytest.raises(PelicanError, match=message):  # were TypeErrors from deep inside
        call()


def test_a_path_with_a_tilde_is_the_home_folder_s(tmp_path, monkeypatch):
    monkeypatch.setenv("HOME", str(tmp_path))
    (tmp_path / "arm.urdf").write_text(urdf_path().read_text())
    assert load_model(urdf="~/arm.urdf").nq == 2  # "URDF file not found: ~/arm.urdf" before
    assert load(urdf="~/arm.urdf").model.nq == 2


def test_a_prismatic_joint_is_refused_at_load(tmp_path):
    text = (
        urdf_path()
        .read_text()
        .replace(
            '<joint name="shoulder" type="revolute">', '<joint name="shoulder" type="prismatic">'
        )
    )
    (tmp_path / "p.urdf").write_text(text)
    with pytest.raises(PelicanError, match=r"joint 'shoulder' is a JointModelP.; the book's two"):
        load_model(urdf=tmp_path / "p.urdf")
