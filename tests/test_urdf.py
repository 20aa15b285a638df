"""The URDF against Table 5.1, read with a plain XML parser (independent of the package)."""

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import book
import pelican_pin
from pelican_pin import PELICAN, PelicanError, PelicanParams, urdf_path, urdf_string
from pelican_pin.urdf import GEOMETRY

REPO_URDF = Path(__file__).resolve().parent.parent / "urdf" / "pelican.urdf"


def floats(text):
    return [float(v) for v in text.split()]


@pytest.fixture(scope="module")
def root():
    return ET.parse(REPO_URDF).getroot()


def link(root, name):
    (el,) = [e for e in root.findall("link") if e.get("name") == name]
    return el


def joint(root, name):
    (el,) = [e for e in root.findall("joint") if e.get("name") == name]
    return el


def test_shipped_file_is_exactly_the_generator_output():
    assert REPO_URDF.read_text(encoding="utf-8") == urdf_string()
    assert urdf_path().read_text(encoding="utf-8") == urdf_string()


def test_structure(root):
    assert root.tag == "robot" and root.get("name") == "pelican"
    assert [e.get("name") for e in root.findall("link")] == [
        "world", "base_link", "link1", "link2", "tip",
    ]  # fmt: skip
    joints = {e.get("name"): e for e in root.findall("joint")}
    assert {n: (j.get("type"), j.find("parent").get("link"), j.find("child").get("link"))
            for n, j in joints.items()} == {
        "world_to_base": ("fixed", "world", "base_link"),
        "shoulder": ("revolute", "base_link", "link1"),
        "elbow": ("revolute", "link1", "link2"),
        "tip_joint": ("fixed", "link2", "tip"),
    }  # fmt: skip
    for name in ("shoulder", "elbow"):
        assert floats(joints[name].find("axis").get("xyz")) == [0.0, 0.0, 1.0]


def test_world_rotation_makes_base_link_the_book_frame(root):
    origin = joint(root, "world_to_base").find("origin")
    assert floats(origin.get("xyz")) == [0.0, 0.0, 0.0]
    assert floats(origin.get("rpy")) == pytest.approx([math.pi / 2, 0.0, 0.0], abs=1e-15)


@pytest.mark.parametrize(
    ("name", "mass", "lc", "izz"),
    [("link1", book.M1, book.LC1, book.I1), ("link2", book.M2, book.LC2, book.I2)],
)
def test_inertials_are_table_5_1(root, name, mass, lc, izz):
    inertial = link(root, name).find("inertial")
    assert float(inertial.find("mass").get("value")) == mass
    origin = inertial.find("origin")
    assert floats(origin.get("xyz")) == [0.0, -lc, 0.0]  # COM along -y: the arm hangs at q = 0
    assert floats(origin.get("rpy")) == [0.0, 0.0, 0.0]
    i = {k: float(v) for k, v in inertial.find("inertia").attrib.items()}
    assert i["izz"] == izz
    assert i["ixy"] == i["ixz"] == i["iyz"] == 0.0
    # ixx, iyy do not enter the planar dynamics, but must be physically consistent.
    a, b, c = i["ixx"], i["iyy"], i["izz"]
    assert min(a, b, c) > 0 and a + b >= c and b + c >= a and a + c >= b


def test_massless_links(root):
    for name in ("world", "base_link"):
        assert link(root, name).find("inertial") is None
    # the tip carries an explicit zero mass, so no consumer infers one from its sphere
    inertial = link(root, "tip").find("inertial")
    assert float(inertial.find("mass").get("value")) == 0.0
    assert all(float(v) == 0.0 for v in inertial.find("inertia").attrib.values())


def test_mujoco_reads_the_book_masses_and_gravity_by_default():
    mujoco = pytest.importorskip("mujoco")
    m = mujoco.MjModel.from_xml_path(str(urdf_path()))
    np.testing.assert_array_equal(m.body_mass, [0.0, book.M1, book.M2])
    np.testing.assert_array_equal(m.opt.gravity, [0.0, 0.0, -9.81])


def test_joint_and_tip_offsets_are_link_lengths(root):
    assert floats(joint(root, "shoulder").find("origin").get("xyz")) == [0.0, 0.0, 0.0]
    assert floats(joint(root, "elbow").find("origin").get("xyz")) == [0.0, -book.L1, 0.0]
    assert floats(joint(root, "tip_joint").find("origin").get("xyz")) == [0.0, -book.L2, 0.0]
    for name in ("shoulder", "elbow", "tip_joint"):
        assert floats(joint(root, name).find("origin").get("rpy")) == [0.0, 0.0, 0.0]


def test_joint_limits(root):
    for name, effort in zip(("shoulder", "elbow"), book.TAU_MAX):
        lim = joint(root, name).find("limit")
        assert float(lim.get("effort")) == effort
        assert float(lim.get("velocity")) > 2.1  # eq. (5.7) needs 2.06 rad/s at the elbow
        # the limits leave the whole workspace reachable
        assert float(lim.get("lower")) <= -math.pi + 1e-12
        assert float(lim.get("upper")) >= math.pi - 1e-12
        dyn = joint(root, name).find("dynamics")
        assert float(dyn.get("damping")) == 0.0 and float(dyn.get("friction")) == 0.0


def test_geometry_is_primitives_only(root):
    shapes = [g[0].tag for g in root.iter("geometry")]
    assert shapes and set(shapes) <= {"box", "cylinder", "sphere"}
    assert "mesh" not in urdf_string() and "package://" not in urdf_string()
    for name in ("link1", "link2"):
        assert link(root, name).find("visual") is not None
        assert link(root, name).find("collision") is not None


def test_link_bars_span_their_links(root):
    for name, length in (("link1", book.L1), ("link2", book.L2)):
        bars = [v for v in link(root, name).findall("visual") if v.find("geometry/box") is not None]
        (bar,) = bars
        size = floats(bar.find("geometry/box").get("size"))
        assert size[1] == length
        assert floats(bar.find("origin").get("xyz")) == [0.0, -length / 2, 0.0]


def test_numbers_round_trip_shortest():
    text = urdf_string()
    assert "0.26000000000000001" not in text and 'value="6.5225"' in text


def test_variant_changes_exactly_the_mass_line():
    base = urdf_string().splitlines()
    variant = urdf_string(PelicanParams(m2=3.0)).splitlines()
    diff = [(a, b) for a, b in zip(base, variant) if a != b]
    assert len(base) == len(variant)
    assert diff == [('      <mass value="2.0458"/>', '      <mass value="3.0"/>')]


def test_variant_lengths_move_joint_bar_and_tip():
    text = urdf_string(PelicanParams(l2=0.3))
    root = ET.fromstring(text)
    assert floats(joint(root, "tip_joint").find("origin").get("xyz")) == [0.0, -0.3, 0.0]
    assert floats(joint(root, "elbow").find("origin").get("xyz")) == [0.0, -book.L1, 0.0]


def test_write_urdf(tmp_path):
    out = pelican_pin.write_urdf(tmp_path / "v.urdf", PelicanParams(m1=7.0))
    assert out.read_text(encoding="utf-8") == urdf_string(PelicanParams(m1=7.0))


def test_generator_rejects_wrong_types():
    with pytest.raises(PelicanError, match="params must be a PelicanParams"):
        urdf_string({"m1": 1.0})  # type: ignore[arg-type]
    with pytest.raises(PelicanError, match="limits must be a JointLimits"):
        urdf_string(PELICAN, limits=(150, 15))  # type: ignore[arg-type]


def test_yourdfpy_loads_and_matches_pinocchio_fk(model, rng):
    import pinocchio as pin
    import yourdfpy

    robot = yourdfpy.URDF.load(str(urdf_path()))
    assert robot.actuated_joint_names == ["shoulder", "elbow"]
    data = model.createData()
    tip = model.getFrameId("tip")
    for q in rng.uniform(-math.pi, math.pi, size=(50, 2)):
        robot.update_cfg(q)
        world_tip = robot.get_transform("tip", "world")
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(world_tip, data.oMf[tip].homogeneous, atol=1e-12)


def test_tip_hangs_below_the_shoulder_in_world_at_q0():
    import yourdfpy

    robot = yourdfpy.URDF.load(str(urdf_path()))
    robot.update_cfg([0.0, 0.0])
    # world z is up: at q = 0 the tip is l1 + l2 straight below the shoulder
    np.testing.assert_allclose(
        robot.get_transform("tip", "world")[:3, 3], [0, 0, -(book.L1 + book.L2)], atol=1e-15
    )


def test_write_urdf_into_a_missing_folder(tmp_path):
    with pytest.raises(PelicanError, match="does not exist"):
        pelican_pin.write_urdf(tmp_path / "missing" / "p.urdf")
    assert not (tmp_path / "missing").exists()
    with pytest.raises(PelicanError, match="is a folder"):
        pelican_pin.write_urdf(tmp_path)


def test_write_urdf_is_atomic(tmp_path, monkeypatch):
    out = pelican_pin.write_urdf(tmp_path / "p.urdf")
    old = out.read_text(encoding="utf-8")

    def interrupted(fd):
        raise KeyboardInterrupt

    # interrupted after the new text went to the temporary file, before the rename
    monkeypatch.setattr("os.fsync", interrupted)
    with pytest.raises(KeyboardInterrupt):
        pelican_pin.write_urdf(out, PelicanParams(m1=7.0))
    assert out.read_text(encoding="utf-8") == old  # the old file, whole
    assert [p.name for p in tmp_path.iterdir()] == ["p.urdf"]  # no temporary file left


def test_collision_shapes_of_different_bodies_never_touch():
    """Over the whole joint range no link touches the base or the other link (coal distances).

    MuJoCo applies no parent-child filter to the world body (into which it fuses base_link),
    and not every consumer filters adjacent links: the shapes are layered along z, link 2 and
    the tip in the plane, link 1 behind, the motor housings behind link 1, 5 mm apart.
    """
    import pinocchio as pin

    model, collision, _ = pin.buildModelsFromUrdf(str(urdf_path()))
    collision.addAllCollisionPairs()  # every pair of shapes on different joints: 7 pairs
    assert len(collision.collisionPairs) == 7
    data, gdata = model.createData(), pin.GeometryData(collision)
    grid = np.linspace(-math.pi, math.pi, 73)  # 5° steps, the ends ±π (folded arm) included
    closest = np.full(len(collision.collisionPairs), np.inf)
    for q1 in grid:
        for q2 in grid:
            pin.computeDistances(model, data, collision, gdata, np.array([q1, q2]))
            closest = np.minimum(closest, [r.min_distance for r in gdata.distanceResults])
    clearance = GEOMETRY["clearance"]
    assert closest.min() == pytest.approx(clearance, abs=1e-8)  # the 5 mm gaps, no less


def test_visuals_lie_in_the_plane_of_the_model(root):
    # the drawing stays in the book's plane (z = 0); only the collision shapes are layered
    for v in root.iter("visual"):
        assert floats(v.find("origin").get("xyz"))[2] == 0.0
    depths = sorted(floats(c.find("origin").get("xyz"))[2] for c in root.iter("collision"))
    assert depths == [-0.105, -0.085, -0.03, 0.0, 0.0]
