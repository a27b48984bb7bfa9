"""Generated URDF files, one per class of arm description that a user may bring.

Each generator writes one URDF into a given folder and returns its path. All of them
start from :func:`spatial_arm_tree`, a generic 6-joint spatial arm of about 0.9 m reach
with realistic masses (about 16 kg moving, a 0.25 kg wrist link), and change one thing:

* :func:`name_clash`: joints named like their child links (the fixed ``tool0`` too);
* :func:`industrial_tree`: a ``base`` frame under ``base_link``, and ``flange``,
  ``tool0``, ``ee_link`` fixed to the last link (ROS-Industrial, UR);
* :func:`no_inertials`: no ``<inertial>`` anywhere (a kinematic-only description);
* :func:`massless_last_link`: the last joint moves no inertia about its axis;
* :func:`stiff_damping`: ``<dynamics damping>`` on the light wrist joint with a chosen
  V dt / M;
* :func:`effort_zero`: ``effort="0"`` on every joint;
* :func:`missing_meshes`: visual and collision meshes whose files do not exist;
* :func:`prismatic_joint`: a linear rail under the arm (7 joints);
* :func:`continuous_joints`: joints 1, 4 and 6 continuous, without limits;
* :func:`mimic_joint`: a two-finger gripper on the last link, one finger mimicking the
  other;
* :func:`locked_joint_named_like_a_link`: a jaw off the chain whose joint has the name
  of a link (the SO-100's ``gripper``);
* :func:`empty_texture`: ``<texture/>`` elements without a file name (iCub).

Arms with a tool, whose tip the tip rule chooses (:data:`TOOL_CLASSES`), and trees that
hold several arms, where it asks (:data:`SEVERAL_ARMS`):

* :func:`prismatic_fingers`: a hand with two prismatic fingers and a ``hand_tcp``
  (Panda);
* :func:`three_fingers`: three fingers of two revolute joints each and an
  ``end_effector`` frame (Kinova Jaco j2n7s300);
* :func:`wrist_cameras`: camera frames on a bracelet beside ``end_effector_link`` and
  its ``tool_frame`` (Kinova Gen3);
* :func:`tool_beside_flange`: ``flange`` and a ``tool`` frame beside it, fixed to the
  last link, a jaw beyond (a welding torch or a probe);
* :func:`two_arms`: two copies of the arm on one base;
* :func:`arm_and_head`: a torso joint, then the arm and a two-joint head with a camera.

No pytest here: the module is imported by the tests (and usable from a shell).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

TIP = "tool0"
"""Tip link of every fixture."""

WRIST_JOINT = "joint_6"
"""The last joint, which turns the light wrist link."""

WRIST_INERTIA = 1.1e-4
"""Inertia [kg m^2] of the wrist link about the last joint's axis: M_66 of eq. (1), the
same in every configuration (the link's centre of mass lies on that axis)."""

_LINKS = (
    # name, mass [kg], centre of mass [m], (ixx, iyy, izz) [kg m^2] about it
    ("base_link", 4.0, (0.0, 0.0, 0.05), (0.0072, 0.0072, 0.0100)),
    ("link_1", 3.7, (0.0, 0.0, 0.0), (0.0103, 0.0103, 0.0067)),
    ("link_2", 7.0, (0.0, 0.0, 0.175), (0.0790, 0.0790, 0.0120)),
    ("link_3", 2.5, (0.0, 0.0, 0.15), (0.0210, 0.0210, 0.0040)),
    ("link_4", 1.2, (0.0, 0.04, 0.0), (0.0022, 0.0019, 0.0022)),
    ("link_5", 1.2, (0.0, 0.0, 0.04), (0.0022, 0.0022, 0.0019)),
    ("link_6", 0.25, (0.0, 0.02, 0.0), (9.0e-5, WRIST_INERTIA, 9.0e-5)),
)

_JOINTS = (
    # name, parent, child, origin xyz [m], axis, lower, upper [rad], effort [N m]
    ("joint_1", "base_link", "link_1", (0.0, 0.0, 0.15), (0, 0, 1), -2.9, 2.9, 150.0),
    ("joint_2", "link_1", "link_2", (0.0, 0.12, 0.0), (0, 1, 0), -2.5, 0.5, 150.0),
    ("joint_3", "link_2", "link_3", (0.0, -0.10, 0.35), (0, 1, 0), -0.5, 2.8, 150.0),
    ("joint_4", "link_3", "link_4", (0.0, 0.0, 0.30), (0, 1, 0), -2.9, 2.9, 28.0),
    ("joint_5", "link_4", "link_5", (0.0, 0.09, 0.0), (0, 0, 1), -1.0, 2.6, 28.0),
    ("joint_6", "link_5", "link_6", (0.0, 0.0, 0.09), (0, 1, 0), -2.9, 2.9, 28.0),
)

JOINT_NAMES = tuple(joint[0] for joint in _JOINTS)
"""The movable joints of :func:`spatial_arm_tree`, base to tip."""

LINK_NAMES = tuple(link[0] for link in _LINKS)
"""The links of :func:`spatial_arm_tree` with an inertial (``tool0`` has none)."""


def _xyz(values: tuple[float, ...]) -> str:
    return " ".join(f"{v:.9g}" for v in values)


def add_link(
    robot: ET.Element,
    name: str,
    mass: float | None = None,
    com: tuple[float, float, float] = (0.0, 0.0, 0.0),
    inertia: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> ET.Element:
    """Append a ``<link>``; with ``mass`` [kg] an ``<inertial>`` (diagonal inertia [kg m^2])."""
    link = ET.SubElement(robot, "link", name=name)
    if mass is not None:
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz=_xyz(com), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=f"{mass:.9g}")
        ixx, iyy, izz = inertia
        ET.SubElement(
            inertial,
            "inertia",
            ixx=f"{ixx:.9g}",
            iyy=f"{iyy:.9g}",
            izz=f"{izz:.9g}",
            ixy="0",
            ixz="0",
            iyz="0",
        )
    return link


def add_joint(
    robot: ET.Element,
    name: str,
    parent: str,
    child: str,
    kind: str = "fixed",
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0),
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0),
    limits: tuple[float, float] | None = None,
    effort: float = 100.0,
    velocity: float = 3.0,
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> ET.Element:
    """Append a ``<joint>``; movable joints get an ``<axis>`` and, with ``limits``, a
    ``<limit>`` (lower, upper [rad or m], effort [N m or N], velocity [rad/s or m/s])."""
    joint = ET.SubElement(robot, "joint", name=name, type=kind)
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    ET.SubElement(joint, "origin", xyz=_xyz(xyz), rpy=_xyz(rpy))
    if kind != "fixed":
        ET.SubElement(joint, "axis", xyz=_xyz(axis))
    if limits is not None:
        ET.SubElement(
            joint,
            "limit",
            lower=f"{limits[0]:.9g}",
            upper=f"{limits[1]:.9g}",
            effort=f"{effort:.9g}",
            velocity=f"{velocity:.9g}",
        )
    return joint


def spatial_arm_tree(name: str = "spatial_arm") -> ET.Element:
    """The generic arm as an XML tree: ``base_link``, six revolute joints, ``tool0``.

    The kinematics are those of a UR-like arm with shoulder and elbow offsets (0.35 m
    upper arm, 0.30 m forearm, a 0.09 m wrist; 0.91 m from the base to the tip,
    stretched), with ranges chosen so that their middle is a bent posture. Effort
    limits 150 N m (joints 1-3) and 28 N m (wrist); no damping.
    """
    robot = ET.Element("robot", name=name)
    for link_name, mass, com, inertia in _LINKS:
        add_link(robot, link_name, mass, com, inertia)
    add_link(robot, TIP)
    for joint_name, parent, child, xyz, axis, lower, upper, effort in _JOINTS:
        add_joint(robot, joint_name, parent, child, "revolute", xyz, axis, (lower, upper), effort)
    add_joint(robot, "joint_tool0", "link_6", TIP, xyz=(0.0, 0.08, 0.0), rpy=(-math.pi / 2, 0, 0))
    return robot


def write_urdf(robot: ET.Element, folder: str | Path, name: str | None = None) -> Path:
    """Write the tree to ``folder/<name>.urdf`` (name default: the robot's); return the path."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name or robot.get('name')}.urdf"
    ET.indent(robot)
    path.write_text('<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n")
    return path


def _find(robot: ET.Element, tag: str, name: str) -> ET.Element:
    element = robot.find(f"{tag}[@name='{name}']")
    if element is None:
        raise KeyError(f"no {tag} named {name!r}")
    return element


# ------------------------------------------------------------------------ the classes
def spatial_arm(folder: str | Path) -> Path:
    """The generic arm itself (the reference every class is compared with)."""
    return write_urdf(spatial_arm_tree(), folder)


def name_clash(folder: str | Path) -> Path:
    """Every joint named like its child link: ``link_1`` ... ``link_6`` and the fixed ``tool0``.

    Pinocchio then holds a JOINT (or FIXED_JOINT) frame and a BODY frame of each name.
    """
    robot = spatial_arm_tree("name_clash")
    for joint in robot.findall("joint"):
        joint.set("name", joint.find("child").get("link"))
    return write_urdf(robot, folder)


def industrial_tree(folder: str | Path) -> Path:
    """ROS-Industrial layout: ``base`` under ``base_link``; ``flange``, ``tool0`` and
    ``ee_link`` fixed to the last link (four leaves, one reached through no joint)."""
    robot = spatial_arm_tree("industrial_tree")
    for extra in ("base", "flange", "ee_link"):
        add_link(robot, extra)
    add_joint(robot, "base_link-base", "base_link", "base", rpy=(0.0, 0.0, math.pi))
    add_joint(robot, "joint_6-flange", "link_6", "flange", xyz=(0.0, 0.08, 0.0))
    add_joint(robot, "ee_fixed_joint", "link_6", "ee_link", xyz=(0.0, 0.08, 0.0))
    return write_urdf(robot, folder)


def no_inertials(folder: str | Path) -> Path:
    """No ``<inertial>`` on any link: kinematics only."""
    robot = spatial_arm_tree("no_inertials")
    for link in robot.findall("link"):
        for inertial in link.findall("inertial"):
            link.remove(inertial)
    return write_urdf(robot, folder)


def massless_last_link(folder: str | Path, point_mass: float = 0.0) -> Path:
    """The last joint moves no inertia about its axis (M of eq. 1 is singular).

    Args:
        folder: where to write.
        point_mass: 0 (default): the wrist link ``link_6`` has no ``<inertial>``;
            > 0: it is a point mass [kg] on the last joint's axis (mass, no inertia).
    """
    robot = spatial_arm_tree("massless_last_link" if point_mass == 0 else "point_mass_last_link")
    link = _find(robot, "link", "link_6")
    inertial = link.find("inertial")
    if point_mass == 0:
        link.remove(inertial)
    else:
        inertial.find("mass").set("value", f"{point_mass:.9g}")
        for key in ("ixx", "iyy", "izz"):
            inertial.find("inertia").set(key, "0")
    return write_urdf(robot, folder)


def stiff_damping(folder: str | Path, ratio: float, dt: float = 1e-3) -> Path:
    """Viscous friction on the light wrist joint with V dt / M = ``ratio``.

    ``<dynamics damping="V"/>`` on :data:`WRIST_JOINT` with V = ratio · M_66 / dt,
    M_66 = :data:`WRIST_INERTIA` [kg m^2] the wrist link's inertia about the joint's
    axis (configuration independent). ratio = 1e3 at dt = 1 ms is V = 0.11 N m s/rad,
    a friction time constant M/V of 1 µs.

    Args:
        folder: where to write.
        ratio: V dt / M, > 0.
        dt: the sample time the ratio refers to [s], > 0.
    """
    if not (ratio > 0 and dt > 0):
        raise ValueError(f"ratio and dt must be positive, got {ratio}, {dt}")
    robot = spatial_arm_tree(f"stiff_damping_{ratio:g}")
    joint = _find(robot, "joint", WRIST_JOINT)
    damping = ratio * WRIST_INERTIA / dt
    ET.SubElement(joint, "dynamics", damping=f"{damping:.9g}", friction="0")
    return write_urdf(robot, folder)


def effort_zero(folder: str | Path) -> Path:
    """``effort="0"`` on every joint, as many industrial descriptions have it."""
    robot = spatial_arm_tree("effort_zero")
    for limit in robot.iter("limit"):
        limit.set("effort", "0")
    return write_urdf(robot, folder)


def missing_meshes(folder: str | Path) -> Path:
    """A visual and a collision mesh on every link, none of whose files exist.

    Visuals use ``package://missing_description/meshes/visual/<link>.dae``, collisions
    a relative ``meshes/collision/<link>.stl``.
    """
    robot = spatial_arm_tree("missing_meshes")
    for link in robot.findall("link"):
        name = link.get("name")
        for tag, uri in (
            ("visual", f"package://missing_description/meshes/visual/{name}.dae"),
            ("collision", f"meshes/collision/{name}.stl"),
        ):
            element = ET.SubElement(link, tag)
            ET.SubElement(element, "origin", xyz="0 0 0", rpy="0 0 0")
            geometry = ET.SubElement(element, "geometry")
            ET.SubElement(geometry, "mesh", filename=uri)
    return write_urdf(robot, folder)


def prismatic_joint(folder: str | Path) -> Path:
    """A linear rail under the arm: a prismatic joint along base x (0 to 0.6 m, 500 N) and a
    5 kg carriage, then the six revolute joints (7 joints in all)."""
    robot = spatial_arm_tree("prismatic_joint")
    add_link(robot, "carriage", 5.0, (0.0, 0.0, 0.03), (0.02, 0.03, 0.04))
    add_joint(
        robot, "rail", "base_link", "carriage", "prismatic", (0.0, 0.0, 0.1), (1, 0, 0), (0.0, 0.6)
    )
    robot.find("joint[@name='rail']").find("limit").set("effort", "500")
    _find(robot, "joint", "joint_1").find("parent").set("link", "carriage")
    return write_urdf(robot, folder)


def continuous_joints(folder: str | Path) -> Path:
    """Joints 1, 4 and 6 continuous, without ``<limit>`` (no range, effort or velocity)."""
    robot = spatial_arm_tree("continuous_joints")
    for name in ("joint_1", "joint_4", "joint_6"):
        joint = _find(robot, "joint", name)
        joint.set("type", "continuous")
        joint.remove(joint.find("limit"))
    return write_urdf(robot, folder)


def mimic_joint(folder: str | Path) -> Path:
    """A two-finger gripper on the last link: ``finger_right`` mimics ``finger_left``.

    Each finger is a 0.1 kg link on a prismatic joint (0 to 0.04 m) of ``link_6``;
    ``tool0`` stays a leaf beside them (the flange frame).
    """
    robot = spatial_arm_tree("mimic_joint")
    for side, sign in (("left", 1.0), ("right", -1.0)):
        add_link(robot, f"finger_{side}", 0.1, (0.0, 0.0, 0.02), (2e-5, 2e-5, 1e-5))
        joint = add_joint(
            robot,
            f"finger_{side}_joint",
            "link_6",
            f"finger_{side}",
            "prismatic",
            (0.0, 0.12, 0.0),
            (sign, 0.0, 0.0),
            (0.0, 0.04),
            effort=20.0,
            velocity=0.2,
        )
        if side == "right":
            ET.SubElement(joint, "mimic", joint="finger_left_joint", multiplier="1", offset="0")
    return write_urdf(robot, folder)


def locked_joint_named_like_a_link(folder: str | Path) -> Path:
    """A jaw on the last link whose revolute joint is named ``gripper``, like a link.

    ``gripper`` is a link fixed to ``link_6``; the jaw hangs off it on the joint
    ``gripper`` (as in the SO-100's description). With ``tool0`` as tip the jaw is off
    the chain and locked.
    """
    robot = spatial_arm_tree("locked_joint_named_like_a_link")
    add_link(robot, "gripper", 0.05, (0.0, 0.0, 0.0), (1e-5, 1e-5, 1e-5))
    add_link(robot, "jaw", 0.05, (0.0, 0.0, 0.02), (1e-5, 1e-5, 1e-5))
    add_joint(robot, "link_6-gripper", "link_6", "gripper", xyz=(0.0, 0.1, 0.0))
    add_joint(robot, "gripper", "gripper", "jaw", "revolute", axis=(1, 0, 0), limits=(-1.0, 1.0))
    return write_urdf(robot, folder)


def empty_texture(folder: str | Path) -> Path:
    """Every link drawn as a box whose material has an empty ``<texture/>``."""
    robot = spatial_arm_tree("empty_texture")
    for link in robot.findall("link"):
        visual = ET.SubElement(link, "visual")
        ET.SubElement(ET.SubElement(visual, "geometry"), "box", size="0.05 0.05 0.05")
        material = ET.SubElement(visual, "material", name=f"{link.get('name')}_material")
        ET.SubElement(material, "color", rgba="0.5 0.5 0.5 1")
        ET.SubElement(material, "texture")
    return write_urdf(robot, folder)


def _finger(
    robot: ET.Element,
    name: str,
    parent: str,
    kind: str,
    xyz: tuple[float, float, float],
    axis: tuple[float, float, float],
    limits: tuple[float, float],
    mimic: str | None = None,
) -> None:
    """A 0.05 kg finger link ``name`` on a joint ``name_joint`` of ``parent``."""
    add_link(robot, name, 0.05, (0.0, 0.0, 0.02), (1e-5, 1e-5, 5e-6))
    joint = add_joint(
        robot, f"{name}_joint", parent, name, kind, xyz, axis, limits, effort=10.0, velocity=0.5
    )
    if mimic is not None:
        ET.SubElement(joint, "mimic", joint=mimic, multiplier="1", offset="0")


def prismatic_fingers(folder: str | Path) -> Path:
    """A 0.7 kg ``hand`` fixed to the last link, two prismatic fingers (no mimic) and a
    ``hand_tcp`` frame 0.1 m out (the Panda's layout): the tip is ``hand_tcp``."""
    robot = spatial_arm_tree("prismatic_fingers")
    robot.remove(_find(robot, "joint", "joint_tool0"))
    robot.remove(_find(robot, "link", TIP))
    add_link(robot, "hand", 0.7, (0.0, 0.0, 0.03), (1e-3, 5e-4, 1e-3))
    add_joint(robot, "hand_joint", "link_6", "hand", xyz=(0.0, 0.08, 0.0), rpy=(-math.pi / 2, 0, 0))
    for side, sign in (("left", 1.0), ("right", -1.0)):
        _finger(robot, f"finger_{side}", "hand", "prismatic", (0, 0, 0.06), (0, sign, 0), (0, 0.04))
    add_link(robot, "hand_tcp")
    add_joint(robot, "hand_tcp_joint", "hand", "hand_tcp", xyz=(0.0, 0.0, 0.1))
    return write_urdf(robot, folder)


def three_fingers(folder: str | Path) -> Path:
    """Three fingers of two revolute joints each (``finger_<i>`` and ``finger_tip_<i>``)
    on the last link and an ``end_effector`` frame (the Jaco's): the tip is it."""
    robot = spatial_arm_tree("three_fingers")
    robot.remove(_find(robot, "joint", "joint_tool0"))
    robot.remove(_find(robot, "link", TIP))
    for index, angle in enumerate((0.0, 2.1, 4.2), start=1):
        xyz = (0.03 * math.cos(angle), 0.1, 0.03 * math.sin(angle))
        _finger(robot, f"finger_{index}", "link_6", "revolute", xyz, (1, 0, 0), (0.0, 1.3))
        _finger(
            robot,
            f"finger_tip_{index}",
            f"finger_{index}",
            "revolute",
            (0, 0.04, 0),
            (1, 0, 0),
            (0.0, 2.0),
        )
    add_link(robot, "end_effector")
    add_joint(robot, "end_effector_joint", "link_6", "end_effector", xyz=(0.0, 0.16, 0.0))
    return write_urdf(robot, folder)


def wrist_cameras(folder: str | Path) -> Path:
    """A ``bracelet`` fixed to the last link holding ``camera_link`` with its colour and
    depth frames, and ``end_effector_link`` with ``tool_frame`` (the Gen3's): the tip is
    ``tool_frame``."""
    robot = spatial_arm_tree("wrist_cameras")
    robot.remove(_find(robot, "joint", "joint_tool0"))
    robot.remove(_find(robot, "link", TIP))
    add_link(robot, "bracelet", 0.3, (0.0, 0.02, 0.0), (2e-4, 2e-4, 2e-4))
    add_joint(robot, "bracelet_joint", "link_6", "bracelet", xyz=(0.0, 0.04, 0.0))
    for name, parent, xyz in (
        ("camera_link", "bracelet", (0.0, 0.03, 0.05)),
        ("camera_color_frame", "camera_link", (0.01, 0.0, 0.0)),
        ("camera_depth_frame", "camera_link", (-0.01, 0.0, 0.0)),
        ("end_effector_link", "bracelet", (0.0, 0.04, 0.0)),
        ("tool_frame", "end_effector_link", (0.0, 0.12, 0.0)),
    ):
        add_link(robot, name)
        add_joint(robot, f"{name}_joint", parent, name, xyz=xyz)
    return write_urdf(robot, folder)


def tool_beside_flange(folder: str | Path) -> Path:
    """``flange`` and ``tool`` (0.15 m out) fixed side by side to the last link, and a
    revolute ``jaw`` beyond: the tip is ``flange`` (before ``tool`` in TIP_NAMES)."""
    robot = spatial_arm_tree("tool_beside_flange")
    robot.remove(_find(robot, "joint", "joint_tool0"))
    robot.remove(_find(robot, "link", TIP))
    add_link(robot, "flange")
    add_joint(robot, "flange_joint", "link_6", "flange", xyz=(0.0, 0.08, 0.0))
    add_link(robot, "tool")
    add_joint(robot, "tool_joint", "link_6", "tool", xyz=(0.0, 0.23, 0.0))
    _finger(robot, "jaw", "link_6", "revolute", (0.0, 0.1, 0.0), (1, 0, 0), (-0.5, 0.5))
    return write_urdf(robot, folder)


def _prefixed(robot: ET.Element, prefix: str) -> ET.Element:
    """A copy of the arm's tree with every link and joint name prefixed."""
    copy = ET.fromstring(ET.tostring(robot))
    for element in copy.iter():
        for key in ("name", "link", "joint"):
            if (
                element.tag in ("link", "joint", "parent", "child", "mimic")
                and key in element.attrib
            ):
                element.set(key, prefix + element.get(key))
    return copy


def two_arms(folder: str | Path) -> Path:
    """Two copies of the arm (``left_``, ``right_``) on one ``base``, 0.6 m apart."""
    robot = ET.Element("robot", name="two_arms")
    add_link(robot, "base", 10.0, (0.0, 0.0, 0.05), (0.1, 0.1, 0.1))
    for prefix, y in (("left_", 0.3), ("right_", -0.3)):
        for element in _prefixed(spatial_arm_tree(), prefix):
            robot.append(element)
        add_joint(robot, f"{prefix}mount", "base", f"{prefix}base_link", xyz=(0.0, y, 0.1))
    return write_urdf(robot, folder)


def arm_and_head(folder: str | Path) -> Path:
    """A revolute torso joint, then the arm and a pan-tilt head with a camera frame."""
    robot = spatial_arm_tree("arm_and_head")
    add_link(robot, "pedestal", 20.0, (0.0, 0.0, 0.2), (0.5, 0.5, 0.3))
    add_link(robot, "torso", 8.0, (0.0, 0.0, 0.2), (0.2, 0.2, 0.1))
    add_joint(
        robot, "torso_joint", "pedestal", "torso", "revolute", (0, 0, 0.4), (0, 0, 1), (-2.0, 2.0)
    )
    add_joint(robot, "torso-arm", "torso", "base_link", xyz=(0.2, 0.0, 0.3))
    add_link(robot, "head_pan_link", 0.5, (0.0, 0.0, 0.02), (1e-3, 1e-3, 1e-3))
    add_link(robot, "head_tilt_link", 0.8, (0.03, 0.0, 0.0), (2e-3, 2e-3, 2e-3))
    add_link(robot, "head_camera")
    add_joint(
        robot, "head_pan", "torso", "head_pan_link", "revolute", (0, 0, 0.5), (0, 0, 1), (-1, 1)
    )
    add_joint(
        robot,
        "head_tilt",
        "head_pan_link",
        "head_tilt_link",
        "revolute",
        (0, 0, 0.05),
        (0, 1, 0),
        (-1, 1),
    )
    add_joint(robot, "head_camera_joint", "head_tilt_link", "head_camera", xyz=(0.05, 0, 0))
    return write_urdf(robot, folder)


TOOL_CLASSES: dict[str, tuple[Callable[[str | Path], Path], str, tuple[str, ...]]] = {
    "mimic_gripper": (
        lambda folder: mimic_joint(folder),
        TIP,
        ("finger_left_joint", "finger_right_joint"),
    ),
    "prismatic_fingers": (
        prismatic_fingers,
        "hand_tcp",
        ("finger_left_joint", "finger_right_joint"),
    ),
    "three_fingers": (
        three_fingers,
        "end_effector",
        tuple(f"finger_{kind}{i}_joint" for i in (1, 2, 3) for kind in ("", "tip_")),
    ),
    "wrist_cameras": (wrist_cameras, "tool_frame", ()),
    "tool_beside_flange": (tool_beside_flange, "flange", ("jaw_joint",)),
}
"""Arms with a tool: (generator, the tip the rule chooses, the tool joints it locks)."""

SEVERAL_ARMS: dict[str, tuple[Callable[[str | Path], Path], tuple[tuple[str, int], ...]]] = {
    "two_arms": (two_arms, (("left_tool0", 6), ("right_tool0", 6))),
    "arm_and_head": (arm_and_head, (("tool0", 7), ("head_camera", 3))),
}
"""Trees of several arms: (generator, the arms the error lists: tip, arm joints)."""


FIXTURES: dict[str, Callable[[str | Path], Path]] = {
    "name_clash": name_clash,
    "industrial_tree": industrial_tree,
    "no_inertials": no_inertials,
    "massless_last_link": massless_last_link,
    "stiff_damping": lambda folder: stiff_damping(folder, 1e3),
    "effort_zero": effort_zero,
    "missing_meshes": missing_meshes,
    "prismatic_joint": prismatic_joint,
    "continuous_joints": continuous_joints,
    "mimic_joint": mimic_joint,
    "locked_joint_named_like_a_link": locked_joint_named_like_a_link,
    "empty_texture": empty_texture,
    "prismatic_fingers": prismatic_fingers,
    "three_fingers": three_fingers,
    "wrist_cameras": wrist_cameras,
    "tool_beside_flange": tool_beside_flange,
    "two_arms": two_arms,
    "arm_and_head": arm_and_head,
}
"""One generator per class, each taking only the folder (stiff damping at V dt / M = 1e3)."""
