"""The URDF against Table 5.1, read with a plain XML parser (independent of the package)."""

import math
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import book
import pelican_pin
from pelican_pin import (
    PELICAN,
    PELICAN_LIMITS,
    JointLimits,
    PelicanError,
    PelicanParams,
    urdf_path,
    urdf_string,
)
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
    assert urdf_string(PELICAN, limits=PELICAN_LIMITS) == urdf_string(None) == urdf_string()


def test_the_same_params_give_the_same_bytes():
    variant = PelicanParams(m2=3.0, l1=0.3)
    assert urdf_string(variant) == urdf_string(PelicanParams(m2=3.0, l1=0.3))
    # A fresh interpreter, another hash seed: the same bytes.
    code = (
        "import sys; from pelican_pin import PelicanParams, urdf_string; "
        "sys.stdout.buffer.write(urdf_string().encode() + urdf_string(PelicanParams(m2=3.0, l1=0.3)).encode())"
    )
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, check=True, env=env)
    assert run.stdout == (urdf_string() + urdf_string(variant)).encode()
    assert run.stdout.startswith(REPO_URDF.read_bytes())


def test_header_comment_cites_the_book_and_the_units():
    text = REPO_URDF.read_text(encoding="utf-8")
    assert text.startswith('<?xml version="1.0"?>\n<!-- The CICESE Pelican arm: Kelly, Santibanez')
    header = text[: text.index("-->")]
    for words in ("chapter 5, Table 5.1", "Units: m, kg, kg m^2, rad", "do not", "Only izz"):
        assert words in header
    assert text.isascii()


def test_a_variant_s_header_names_its_numbers_not_the_book_s():
    # a variant's header said "Table 5.1" and "150 N m (shoulder), 15 N m (elbow)" whatever
    # the arm and the limits written below it
    text = urdf_string(PELICAN.replace(m2=3.0, l1=0.1 + 0.2, g=1.62),
                       limits=JointLimits(effort=(40, 4.5)))  # fmt: skip
    header = " ".join(text[: text.index("-->")].split())
    assert "Table 5.1 with l1 = 0.30000000000000004, m2 = 3.0." in header  # (no URDF has g)
    assert "Effort limits: 40.0 N m (shoulder), 4.5 N m (elbow)." in header
    assert "150 N m" not in header and "do not edit" not in header  # (only the shipped file)
    limits_only = urdf_string(limits=JointLimits(effort=(40, 4.5)))
    assert "Table 5.1. Generated" in " ".join(limits_only.split()) and "40.0 N m" in limits_only
    assert urdf_string(PELICAN.replace(g=1.62)) == urdf_string()
    assert all(len(line) <= 90 for line in text[: text.index("-->")].splitlines())
    ET.fromstring(text)  # still well-formed


def test_numbers_read_back_bit_exact():
    # Awkward doubles: each must come back as the same double, not a rounded neighbour.
    p = PelicanParams(
        l1=0.1 + 0.2, l2=2 / 3, lc1=1 / 7, lc2=math.pi / 100, m1=math.e, m2=1 / 3,
        I1=math.sqrt(2) / 10, I2=1e-3 / 3,
    )  # fmt: skip
    lim = JointLimits(effort=(100 / 3, 10 / 3), velocity=(math.tau, 1 / 0.3))
    root = ET.fromstring(urdf_string(p, limits=lim))
    for name, mass, lc, izz in (("link1", p.m1, p.lc1, p.I1), ("link2", p.m2, p.lc2, p.I2)):
        inertial = link(root, name).find("inertial")
        assert float(inertial.find("mass").get("value")) == mass
        assert floats(inertial.find("origin").get("xyz")) == [0.0, -lc, 0.0]
        assert float(inertial.find("inertia").get("izz")) == izz
        assert float(inertial.find("inertia").get("iyy")) == izz / 10
    assert floats(joint(root, "elbow").find("origin").get("xyz")) == [0.0, -p.l1, 0.0]
    assert floats(joint(root, "tip_joint").find("origin").get("xyz")) == [0.0, -p.l2, 0.0]
    for i, name in enumerate(("shoulder", "elbow")):
        limit = joint(root, name).find("limit")
        assert float(limit.get("effort")) == lim.effort[i]
        assert float(limit.get("velocity")) == lim.velocity[i]
    bar = link(root, "link2").findall("visual")[1]
    assert floats(bar.find("geometry/box").get("size"))[1] == p.l2
    assert floats(bar.find("origin").get("xyz")) == [0.0, -p.l2 / 2, 0.0]


def test_pinocchio_reads_table_5_1_bit_exact():
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf_path()))
    for i, (mass, lc, izz) in enumerate(((book.M1, book.LC1, book.I1), (book.M2, book.LC2, book.I2))):  # fmt: skip
        inertia = model.inertias[i + 1]
        assert inertia.mass == mass
        assert list(inertia.lever) == [0.0, -lc, 0.0]
        assert inertia.inertia[2, 2] == izz
    assert list(model.jointPlacements[2].translation) == [0.0, -book.L1, 0.0]


def test_yourdfpy_reads_back_the_links_it_wrote():
    import yourdfpy

    from pelican_pin import urdf

    built = urdf._robot(PELICAN, PELICAN_LIMITS)
    read = yourdfpy.URDF.load(str(urdf_path()), build_scene_graph=False, load_meshes=False).robot
    assert [lk.name for lk in read.links] == [lk.name for lk in built.links]
    assert all(a == b for a, b in zip(read.links, built.links))
    assert all(a == b for a, b in zip(read.materials, built.materials))
    assert [(j.name, j.type, j.parent, j.child) for j in read.joints] == [
        (j.name, j.type, j.parent, j.child) for j in built.joints
    ]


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
    def body(text):
        return text[text.index("-->") :].splitlines()

    base = body(urdf_string())
    variant = body(urdf_string(PelicanParams(m2=3.0)))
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
    lim = JointLimits(effort=(100.0, 10.0))
    out = pelican_pin.write_urdf(tmp_path / "l.urdf", limits=lim)
    assert out.read_text(encoding="utf-8") == urdf_string(limits=lim)
    root = ET.fromstring(out.read_text(encoding="utf-8"))
    assert [float(joint(root, n).find("limit").get("effort")) for n in ("shoulder", "elbow")] == [
        100.0,
        10.0,
    ]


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
    # the suffix the command line asks for, from Python too (w.txt was written)
    with pytest.raises(PelicanError, match=r"URDF file '.*w\.txt' must end in \.urdf or \.xml"):
        pelican_pin.write_urdf(tmp_path / "w.txt")
    assert list(tmp_path.iterdir()) == []
    assert pelican_pin.write_urdf(tmp_path / "w.XML").read_text() == pelican_pin.urdf_string()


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
    assert depths == [-0.21, -0.105, -0.03, 0.0, 0.0]


def test_layers_follow_the_geometry(monkeypatch):
    # The z = 0 layer reaches back by the larger of half the bar thickness and the tip radius:
    # with a tip ball thinner than the bars, the bars set it.
    monkeypatch.setitem(GEOMETRY, "tip_radius", 0.004)
    root = ET.fromstring(urdf_string())
    depths = sorted(floats(c.find("origin").get("xyz"))[2] for c in root.iter("collision"))
    # link 1 at -(0.01 + 0.005 + 0.01); the housings' front faces 0.015 behind it
    assert depths == [-0.205, -0.1, -0.025, 0.0, 0.0]
