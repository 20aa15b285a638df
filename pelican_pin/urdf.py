"""The URDF generator: ``PelicanParams`` -> URDF text, and the path of the shipped file.

The shipped ``urdf/pelican.urdf`` is ``urdf_string(PELICAN)`` written to disk (a test keeps the
two equal). Frames follow the book (Fig. 5.2): ``base_link`` *is* the book frame, hung below a
root link ``world`` by a fixed joint rotated +π/2 about world ``x``, so ``base_link``'s ``y`` is
world up and the default ``-z`` gravity of every URDF consumer is the book's ``-g ŷ``.
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

from ._io import output_path, write_text
from .errors import PelicanError
from .params import PELICAN, PELICAN_LIMITS, JointLimits, PelicanParams

__all__ = ["COLORS", "GEOMETRY", "urdf_path", "urdf_string", "write_urdf"]

#: Sizes of the primitive geometry, m: a direct-drive arm with large motor housings.
GEOMETRY = {
    "link_width": 0.05,  # in-plane width of the link bars
    "link_thickness": 0.02,  # thickness along z
    "shoulder_motor_radius": 0.065,
    "shoulder_motor_length": 0.12,
    "elbow_motor_radius": 0.045,
    "elbow_motor_length": 0.08,
    "tip_radius": 0.015,
    "clearance": 0.005,  # gap along z between the depth layers of the collision geometry
}

#: RGBA colours of the visual materials (the browser test looks for these).
COLORS = {
    "link1": (0.10, 0.35, 0.85, 1.0),
    "link2": (0.95, 0.50, 0.10, 1.0),
    "motor": (0.25, 0.25, 0.28, 1.0),
    "tip": (0.85, 0.10, 0.10, 1.0),
}

_HALF_PI = math.pi / 2


def _f(x: float) -> str:
    """Shortest round-trip text of a float (``0.26``, not ``0.26000000000000001``)."""
    x = float(x)
    return "0" if x == 0.0 else repr(x)


def _xyz(*v: float) -> str:
    return " ".join(_f(c) for c in v)


def _material(name: str) -> str:
    return f'  <material name="{name}">\n    <color rgba="{_xyz(*COLORS[name])}"/>\n  </material>\n'


def _shape(
    kind: str, xyz: tuple[float, ...], rpy: tuple[float, ...], geometry: str, material: str | None
) -> str:
    mat = f'\n      <material name="{material}"/>' if material else ""
    return (
        f"    <{kind}>\n"
        f'      <origin xyz="{_xyz(*xyz)}" rpy="{_xyz(*rpy)}"/>\n'
        f"      <geometry>\n        {geometry}\n      </geometry>{mat}\n"
        f"    </{kind}>\n"
    )


def _inertial(mass: float, com_y: float, izz: float) -> str:
    # The link is a bar along its frame's y axis: iyy (about the bar's own axis) is small,
    # ixx equals izz. This satisfies the triangle inequalities ixx + iyy >= izz, etc.
    # Only izz enters the planar dynamics; ixx and iyy never do.
    ixx, iyy = izz, izz / 10.0
    return (
        "    <inertial>\n"
        f'      <origin xyz="{_xyz(0.0, com_y, 0.0)}" rpy="0 0 0"/>\n'
        f'      <mass value="{_f(mass)}"/>\n'
        f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" izz="{_f(izz)}"/>\n'
        "    </inertial>\n"
    )


def _depths() -> dict[str, float]:
    """Centre, along z, of each collision shape: the depth layers of the real arm.

    The visual geometry draws everything in the plane of the book's model (z = 0). The
    collision geometry is layered front to back (+z towards the viewer of Fig. 5.2), each layer
    ``clearance`` behind the one in front of it:

    * z = 0: link 2's bar and the tip ball, the plane in which the book's tip point moves;
    * link 1's bar, behind it, so link 2 folds over link 1 (q2 = ±π, Fig. 5.4) and the tip
      passes over the shoulder;
    * the shoulder housing (on the base) and the elbow housing (on link 2, whose rotor it is),
      behind link 1, as the motors of a direct-drive arm sit behind the links they turn; the
      elbow housing circles the shoulder axis at radius l1, clear of the shoulder housing
      while l1 > 0.11 m (the sum of their radii).

    So no two bodies' collision shapes touch at any configuration (shapes on one body overlap,
    as a motor and its bar do): no consumer sees a contact, whether or not it filters adjacent
    links or the world body.
    """
    g = GEOMETRY
    front = max(g["link_thickness"] / 2, g["tip_radius"])  # the z = 0 layer reaches z = -front
    link1 = -(front + g["clearance"] + g["link_thickness"] / 2)
    back = link1 - g["link_thickness"] / 2 - g["clearance"]  # front face of both housings
    depths = {
        "link2": 0.0,
        "tip": 0.0,
        "link1": link1,
        "shoulder_motor": back - g["shoulder_motor_length"] / 2,
        "elbow_motor": back - g["elbow_motor_length"] / 2,
    }
    return {k: round(v, 9) for k, v in depths.items()}  # 0.03, not 0.030000000000000002


def _placed(visual_xyz: tuple[float, float, float], z: float, geometry: str, material: str) -> str:
    """A visual shape at ``visual_xyz`` and the same shape, moved to depth ``z``, as collision."""
    x, y, _ = visual_xyz
    zero = (0.0, 0.0, 0.0)
    return _shape("visual", visual_xyz, zero, geometry, material) + _shape(
        "collision", (x, y, z), zero, geometry, None
    )


def _bar(length: float, material: str, z: float) -> str:
    g = GEOMETRY
    box = f'<box size="{_xyz(g["link_width"], length, g["link_thickness"])}"/>'
    return _placed((0.0, -length / 2, 0.0), z, box, material)


def _motor(radius: float, length: float, z: float) -> str:
    cyl = f'<cylinder radius="{_f(radius)}" length="{_f(length)}"/>'
    return _placed((0.0, 0.0, 0.0), z, cyl, "motor")


def _joint(name: str, parent: str, child: str, y: float, i: int, limits: JointLimits) -> str:
    return (
        f'  <joint name="{name}" type="revolute">\n'
        f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
        f'    <origin xyz="{_xyz(0.0, y, 0.0)}" rpy="0 0 0"/>\n'
        '    <axis xyz="0 0 1"/>\n'
        f'    <limit lower="{_f(limits.lower[i])}" upper="{_f(limits.upper[i])}" '
        f'effort="{_f(limits.effort[i])}" velocity="{_f(limits.velocity[i])}"/>\n'
        '    <dynamics damping="0" friction="0"/>\n'
        "  </joint>\n"
    )


def urdf_string(params: PelicanParams = PELICAN, limits: JointLimits = PELICAN_LIMITS) -> str:
    """The Pelican URDF for ``params`` (Table 5.1 by default) as text.

    Gravity is not part of a URDF: consumers apply their default ``-9.81 ẑ`` in ``world``.
    :func:`pelican_pin.load_model` sets Pinocchio's gravity when ``params.g`` differs from it.
    """
    if not isinstance(params, PelicanParams):
        raise PelicanError(f"params must be a PelicanParams, got {type(params).__name__}")
    if not isinstance(limits, JointLimits):
        raise PelicanError(f"limits must be a JointLimits, got {type(limits).__name__}")
    p, g, z = params, GEOMETRY, _depths()
    tip_sphere = f'<sphere radius="{_f(g["tip_radius"])}"/>'
    return (
        '<?xml version="1.0"?>\n'
        "<!-- The CICESE Pelican arm: Kelly, Santibanez and Loria, Control of Robot Manipulators\n"
        "     in Joint Space, chapter 5, Table 5.1. Generated by pelican_pin.urdf_string(); do not\n"
        "     edit by hand (a test keeps this file equal to the generator's output).\n"
        "     base_link is the book frame: x horizontal, y up, joint axes +z; it is rotated +pi/2\n"
        "     about world x so the default world gravity -z is the book's -g y.\n"
        "     q = 0 hangs the arm straight down (link frames along -y).\n"
        "     Inertias are about each link's centre of mass. Only izz enters the planar dynamics;\n"
        "     ixx and iyy are chosen physically consistent (triangle inequality) and never enter\n"
        "     it. Effort limits: 150 N m (shoulder), 15 N m (elbow). Geometry: primitives only.\n"
        "     Visuals lie in the plane z = 0; collisions are layered along z so that no two\n"
        "     links (nor a link and the base) touch at any pose: link 2 and the tip at z = 0,\n"
        "     link 1 behind them, both motor housings behind link 1. -->\n"
        '<robot name="pelican">\n'
        + "".join(_material(n) for n in COLORS)
        + '  <link name="world"/>\n'
        '  <joint name="world_to_base" type="fixed">\n'
        '    <parent link="world"/>\n    <child link="base_link"/>\n'
        f'    <origin xyz="0 0 0" rpy="{_xyz(_HALF_PI, 0.0, 0.0)}"/>\n'
        "  </joint>\n"
        '  <link name="base_link">\n'
        + _motor(g["shoulder_motor_radius"], g["shoulder_motor_length"], z["shoulder_motor"])
        + "  </link>\n"
        + _joint("shoulder", "base_link", "link1", 0.0, 0, limits)
        + '  <link name="link1">\n'
        + _inertial(p.m1, -p.lc1, p.I1)
        + _bar(p.l1, "link1", z["link1"])
        + "  </link>\n"
        + _joint("elbow", "link1", "link2", -p.l1, 1, limits)
        + '  <link name="link2">\n'
        + _inertial(p.m2, -p.lc2, p.I2)
        + _motor(g["elbow_motor_radius"], g["elbow_motor_length"], z["elbow_motor"])
        + _bar(p.l2, "link2", z["link2"])
        + "  </link>\n"
        '  <joint name="tip_joint" type="fixed">\n'
        '    <parent link="link2"/>\n    <child link="tip"/>\n'
        f'    <origin xyz="{_xyz(0.0, -p.l2, 0.0)}" rpy="0 0 0"/>\n'
        "  </joint>\n"
        '  <link name="tip">\n'
        # An explicit zero mass: consumers that infer mass from geometry when a link has no
        # <inertial> (MuJoCo's inertiafromgeom="auto") would otherwise add the sphere's mass.
        "    <inertial>\n"
        '      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        '      <mass value="0"/>\n'
        '      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>\n'
        "    </inertial>\n" + _placed((0.0, 0.0, 0.0), z["tip"], tip_sphere, "tip") + "  </link>\n"
        "</robot>\n"
    )


def urdf_path() -> Path:
    """Path of the shipped ``pelican.urdf``, from any working directory.

    From a wheel it is package data (``pelican_pin/data/pelican.urdf``); from a source checkout
    or an editable install it is the repository's ``urdf/pelican.urdf`` (the same file).
    """
    packaged = Path(str(resources.files("pelican_pin"))) / "data" / "pelican.urdf"
    if packaged.is_file():
        return packaged
    checkout = Path(__file__).resolve().parent.parent / "urdf" / "pelican.urdf"
    if checkout.is_file():
        return checkout
    raise PelicanError(
        f"the shipped URDF is missing (looked for {packaged} and {checkout}); reinstall "
        "pelican-pin, or in a source checkout regenerate it with `make urdf`"
    )


def write_urdf(
    path: str | Path, params: PelicanParams = PELICAN, limits: JointLimits = PELICAN_LIMITS
) -> Path:
    """Write ``urdf_string(params, limits)`` to ``path`` atomically and return the path.

    The folder must exist and be writable (else :class:`PelicanError`, before any work); the
    text goes to a temporary file renamed over ``path``, so an interrupted write leaves the old
    file (or none), never half of the new one.
    """
    target = output_path(path, "URDF file")
    return write_text(target, urdf_string(params, limits), "URDF file")
