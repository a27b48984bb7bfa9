"""MJCF (MuJoCo XML) descriptions reduced to the serial chain.

Pinocchio's MJCF parser (:func:`pinocchio.buildModelFromMJCF`, Pinocchio >= 3.4 reads
``armature``, ``damping``, ``frictionloss``, ``range`` and ``actuatorfrcrange``, with
default classes and includes) builds the full model; its bodies, joints and sites make
the tree of the tip rule (:mod:`cartesian_lq.loading.tip`; a site is a leaf fixed to
its body), and the chain is reduced as a URDF's is. What MJCF says of the drive:

* ``armature`` is the rotor inertia J_a of eq. (2) (:attr:`ChainModel.rotor_inertia`,
  the Arm's default actuators), taken out of Pinocchio's mass matrix so that it is
  counted once;
* ``damping`` is the viscous friction V of eq. (1) (the Arm's ``damping``);
* the effort limit is the joint's ``actuatorfrcrange``, else its actuator's
  ``forcerange``, else a ``motor``'s ``ctrlrange`` times its gear;
* ``frictionloss``, joint springs, actuator gains and biases (position servos) and
  contacts are not modelled, and said so (:attr:`ChainModel.not_read`).

MJCF joints coupled by a joint ``equality`` or a fixed ``tendon`` are tool joints where
they lie beyond the arm (a gripper's fingers), and refused on the chain.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin
from lxml import etree

from ..errors import (
    ChainError,
    CoupledJointsError,
    FrameNotFoundError,
    MJCFError,
    NonFiniteError,
    URDFNotFoundError,
)
from .chain import ChainModel, reduce_to_chain, warn_missing_meshes
from .tip import ArmBranch, Tree, TreeJoint, choose_tip, require_one_arm

WORLD = "universe"
"""Pinocchio's name of MuJoCo's world body, the root of every MJCF tree."""

_ACTUATOR_TAGS = ("motor", "general", "position", "velocity", "intvelocity", "damper")


def _kind(joint: pin.JointModel) -> str:
    name = joint.shortname()
    if joint.nq == 1 and (name.startswith("JointModelR") or "Revolute" in name):
        return "revolute"
    if joint.nq == 1 and (name.startswith("JointModelP") or "Prismatic" in name):
        return "prismatic"
    if "Spherical" in name:
        return "ball"
    if "FreeFlyer" in name:
        return "free"
    if "Composite" in name:
        return "composite"
    return name


def _expanded(path: Path) -> etree._Element:
    """The MJCF's root with ``<include>`` elements replaced by the files' contents."""
    try:
        root = etree.parse(str(path)).getroot()
    except (etree.XMLSyntaxError, OSError) as error:
        raise MJCFError(f"MJCF {path} is not well-formed XML: {error}") from error
    for include in list(root.iter("include")):
        target = path.parent / include.get("file", "")
        try:
            included = _expanded(target)
        except MJCFError:
            continue  # Pinocchio reports what it cannot read
        parent = include.getparent()
        index = parent.index(include)
        parent.remove(include)
        for offset, child in enumerate(included):
            parent.insert(index + offset, child)
    return root


def _defaults(root: etree._Element) -> dict[str, dict[str, dict[str, str]]]:
    """Attributes of each default class by element tag, with inheritance."""
    classes: dict[str, dict[str, dict[str, str]]] = {}

    def visit(element: etree._Element, inherited: dict[str, dict[str, str]]) -> None:
        name = element.get("class", "main")
        own = {tag: dict(attributes) for tag, attributes in inherited.items()}
        for child in element:
            if child.tag != "default" and isinstance(child.tag, str):
                own.setdefault(child.tag, {}).update(child.attrib)
        classes[name] = own
        for child in element:
            if child.tag == "default":
                visit(child, own)

    for top in root.findall("default"):
        visit(top, {})
    return classes


def _floats(text: str | None) -> list[float]:
    return [float(value) for value in text.split()] if text else []


def _actuator_limits(root: etree._Element) -> dict[str, tuple[float, str]]:
    """Effort limit [N m or N] and its source for each joint an actuator drives."""
    classes = _defaults(root)
    limits: dict[str, tuple[float, str]] = {}
    for block in root.findall("actuator"):
        for element in block:
            if element.tag not in _ACTUATOR_TAGS:
                continue
            attributes = dict(classes.get(element.get("class", "main"), {}).get(element.tag, {}))
            attributes.update(element.attrib)
            joint = attributes.get("joint")
            if joint is None:
                continue
            gear = abs((_floats(attributes.get("gear")) or [1.0])[0])
            force = _floats(attributes.get("forcerange"))
            control = _floats(attributes.get("ctrlrange"))
            if len(force) == 2 and attributes.get("forcelimited", "auto") != "false":
                limits[joint] = (max(abs(force[0]), abs(force[1])), "actuator forcerange")
            elif element.tag == "motor" and len(control) == 2 and gear > 0:
                bound = max(abs(control[0]), abs(control[1])) * gear
                limits[joint] = (bound, "motor ctrlrange x gear")
    return limits


def _coupled(root: etree._Element) -> set[str]:
    """Joints that a joint equality or a fixed tendon ties to others."""
    names: set[str] = set()
    for equality in root.iter("equality"):
        for element in equality.findall("joint"):
            names.update(n for n in (element.get("joint1"), element.get("joint2")) if n)
    for tendon in root.iter("tendon"):
        for fixed in tendon.findall("fixed"):
            names.update(j.get("joint") for j in fixed.findall("joint") if j.get("joint"))
    return names


def _pinocchio_message(error: BaseException) -> str:
    """Pinocchio's own words of an error, without its source file and function."""
    text = str(error)
    if "message:" in text:
        text = text.split("message:", 1)[1]
    return " ".join(text.split())


def _renames(tree: Tree, chain: set[str]) -> dict[str, str]:
    """New names for the joints off the chain that are named like a body or site."""
    links = set(tree.links)
    taken = links | {joint.name for joint in tree.parent_joint.values()}
    renames: dict[str, str] = {}
    for joint in tree.parent_joint.values():
        if joint.movable and joint.name in links and joint.name not in chain:
            new = f"{joint.name}_joint"
            while new in taken:
                new += "_"
            taken.add(new)
            renames[joint.name] = new
    return renames


def _build(root: etree._Element, path: Path, renames: Mapping[str, str]) -> pin.Model:
    """Pinocchio's model of the MJCF ``root`` (includes expanded) read from ``path``.

    Pinocchio reads a file: a copy of ``root`` is written to a temporary folder, its
    asset folders made absolute, the joints of ``renames`` renamed (with every reference
    to them), and every body that has neither an ``<inertial>`` nor a geom to compute
    one from given a massless one (MuJoCo's reading of such a body; Pinocchio refuses
    it otherwise).

    Raises:
        MJCFError: Pinocchio cannot build the model (its message, one line).
    """
    copy = etree.fromstring(etree.tostring(root))
    compiler = copy.find("compiler")
    if compiler is None:
        compiler = etree.SubElement(copy, "compiler")
    for key in ("meshdir", "assetdir", "texturedir"):
        folder = path.parent / compiler.get(key, "")
        compiler.set(key, str(folder.resolve()))
    from_geoms = compiler.get("inertiafromgeom", "auto") != "false"
    for body in copy.iter("body"):
        if body.find("inertial") is None and not (from_geoms and body.find("geom") is not None):
            etree.SubElement(body, "inertial", pos="0 0 0", mass="0", diaginertia="0 0 0")
    for element in copy.iter():
        for key in ("name", "joint", "joint1", "joint2"):
            if element.get(key) in renames and (key != "name" or element.tag == "joint"):
                element.set(key, renames[element.get(key)])
    with tempfile.TemporaryDirectory() as folder:
        target = Path(folder) / path.name
        target.write_bytes(etree.tostring(copy))
        try:
            return pin.buildModelFromMJCF(str(target))
        except Exception as error:  # Pinocchio raises ValueError/RuntimeError
            message = _pinocchio_message(error)
            raise MJCFError(f"Pinocchio cannot build MJCF {path}: {message}") from error


def mjcf_tree(model: pin.Model, coupled: set[str], path: Path) -> Tree:
    """The tree of Pinocchio's model of an MJCF: bodies and sites as links.

    Args:
        model: the full model from :func:`pinocchio.buildModelFromMJCF`.
        coupled: the joints an equality or a tendon couples.
        path: the file, for messages.
    """
    frames = model.frames
    links = [WORLD]
    joints: list[TreeJoint] = []

    def link_above(index: int) -> str:
        """The body (or the world) a frame hangs from."""
        while index > 0 and frames[index].type not in (pin.FrameType.BODY,):
            index = frames[index].parentFrame
        return WORLD if index == 0 else frames[index].name

    for index, frame in enumerate(frames):
        if index == 0 or frame.type not in (pin.FrameType.BODY, pin.FrameType.OP_FRAME):
            continue
        links.append(frame.name)
        above = frames[frame.parentFrame]
        if frame.type == pin.FrameType.BODY and above.type == pin.FrameType.JOINT:
            joint = model.joints[above.parentJoint]
            name = model.names[above.parentJoint]
            parent = link_above(above.parentFrame)
            joints.append(TreeJoint(name, _kind(joint), parent, frame.name, name in coupled))
        else:
            name = above.name if above.type == pin.FrameType.FIXED_JOINT else frame.name
            joints.append(
                TreeJoint(f"{name}@fixed", "fixed", link_above(frame.parentFrame), frame.name)
            )
    return Tree.from_joints(links, joints, f"MJCF {path}")


def _default_base(tree: Tree) -> str:
    """The last body fixed to the world above the first joint (the arm's mounting body)."""
    link = tree.root
    while len(tree.children[link]) == 1 and not tree.children[link][0].movable:
        below = tree.children[link][0].child
        if not tree.children[below]:
            break  # a site, not a body
        link = below
    return link


def missing_mesh_files(root: etree._Element, path: Path) -> list[str]:
    """The mesh files an MJCF names that do not exist (``meshdir`` or ``assetdir``).

    Args:
        root: the MJCF's root (includes expanded).
        path: the MJCF file, against whose folder relative names resolve.
    """
    compiler = root.find("compiler")
    folder = "" if compiler is None else compiler.get("meshdir", compiler.get("assetdir", ""))
    missing = []
    for mesh in root.iter("mesh"):
        name = mesh.get("file")
        if name and not (path.parent / folder / name).is_file() and not Path(name).is_file():
            missing.append(name)
    return list(dict.fromkeys(missing))


def load_mjcf_chain(
    path: str | Path,
    *,
    tip: str | None = None,
    base: str | None = None,
    package_dirs: Sequence[str | Path] | None = None,
    locked_joints: Mapping[str, float] | None = None,
) -> ChainModel:
    """Read an MJCF file and build the Pinocchio model of its chain from base to tip.

    Args:
        path: the MJCF file.
        tip: tip body or site; default the tip rule's.
        base: base body; default the last body fixed to the world above the first
            joint (``universe``, Pinocchio's world, where a joint hangs from it).
        package_dirs: folders kept for the viewer (MJCF names files relative to its
            ``meshdir``, not by ``package://``).
        locked_joints: values [rad or m] of joints to lock, by name.

    Warns:
        MeshWarning: mesh files the MJCF names that do not exist, all in one warning.

    Raises:
        URDFNotFoundError: no file at ``path``.
        MJCFError: the file cannot be read or built.
        FrameNotFoundError, AmbiguousTipError, ChainError: as for a URDF.
        CoupledJointsError: an equality or tendon couples joints of the chain.
    """
    path = Path(path)
    if not path.is_file():
        raise URDFNotFoundError(f"no MJCF file at {path}")
    root = _expanded(path)
    missing = missing_mesh_files(root, path)
    if missing:
        warn_missing_meshes(f"MJCF {path}", missing, "they resolve against the compiler's meshdir")
    full_model = _build(root, path, {})
    what = f"MJCF {path}"
    tree = mjcf_tree(full_model, _coupled(root), path)
    if base is not None and base not in tree.children:
        raise FrameNotFoundError(base, tree.links, what="body")
    base = _default_base(tree) if base is None else base
    if tip is None:
        try:
            arm = require_one_arm(choose_tip(tree, base), what)
        except ChainError as error:
            if isinstance(error, CoupledJointsError) or "forks" in str(error):
                raise
            raise ChainError(f"{what}: {error}") from error
    elif tip not in tree.children:
        raise FrameNotFoundError(tip, tree.links, what="body or site")
    else:
        arm = ArmBranch(tip, "given", ())
    chain = tree.path(base, arm.tip)
    if chain is None:
        raise ChainError(f"{what}: base {base!r} is not above tip {arm.tip!r}")
    for joint in chain:
        if joint.kind not in ("revolute", "prismatic", "fixed"):
            detail = (
                "a body with several joints, which Pinocchio joins into one"
                if joint.kind == "composite"
                else f"a {joint.kind} joint"
            )
            raise ChainError(
                f"{what}: joint {joint.name!r} on the chain {base!r} -> {arm.tip!r} is {detail}; "
                "only hinge, slide and fixed bodies make a serial arm"
            )
    locked_values = dict(locked_joints or {})
    names = {full_model.names[i] for i in range(1, full_model.njoints)}
    for name, value in locked_values.items():
        if name not in names:
            raise FrameNotFoundError(name, names, what="joint")
        if not math.isfinite(float(value)):
            raise NonFiniteError(f"locked value of joint {name!r} must be finite, got {value}")
    chain_names = [j.name for j in chain if j.movable and j.name not in locked_values]
    # A joint to be locked that is named like a body or site: Pinocchio's reduction
    # looks frames up by name alone, so Pinocchio gets it under another name.
    renames = _renames(tree, set(chain_names))
    if renames:
        full_model = _build(root, path, renames)
    coupled = [j.name for j in chain if j.movable and j.coupled and j.name in chain_names]
    if coupled:
        raise CoupledJointsError(
            f"{what}: joint(s) {', '.join(coupled)} of the chain {base!r} -> {arm.tip!r} are "
            "coupled to others by an equality constraint or a tendon; the chain's joints "
            "must move independently (lock them with locked_joints=, or choose another tip)"
        )
    if not chain_names:
        raise ChainError(f"{what}: the chain {base!r} -> {arm.tip!r} has no movable joint")
    original = {new: old for old, new in renames.items()}
    locked_by_new = {renames.get(name, name): value for name, value in locked_values.items()}
    model, locked = reduce_to_chain(full_model, chain_names, locked_by_new, original)
    model.name = root.get("model") or path.stem
    ordered = tuple(model.names[i] for i in range(1, model.njoints))
    rotor = tuple(float(x) for x in model.armature)
    model.armature[:] = 0.0  # J_a is the actuators' (eq. 2), counted once
    actuated = _actuator_limits(root)
    sources = []
    effort = np.array(model.effortLimit, dtype=float)
    for index, name in enumerate(ordered):
        if np.isfinite(effort[index]) and effort[index] > 0:
            sources.append("actuatorfrcrange")
        elif name in actuated:
            effort[index], source = actuated[name]
            sources.append(source)
        else:
            effort[index] = 0.0  # no limit, as a URDF's effort="0"
            sources.append("none")
    model.effortLimit = effort
    model.velocityLimit = np.where(np.isfinite(model.velocityLimit), model.velocityLimit, 0.0)
    return ChainModel(
        model=model,
        urdf_xml="",
        urdf_path=path,
        base=base,
        tip=arm.tip,
        joint_names=ordered,
        locked_joints=locked,
        package_dirs=tuple(str(p) for p in package_dirs or ()),
        tip_reason=arm.reason,
        tool_joints=tuple(name for name in locked if name in arm.tool_joints),
        description_format="mjcf",
        mjcf_xml=etree.tostring(root, encoding="unicode"),
        rotor_inertia=rotor,
        effort_limit_sources=tuple(sources),
        not_read=_not_read(model, root, full_model, ordered),
    )


def _not_read(
    model: pin.Model, root: etree._Element, full_model: pin.Model, ordered: Sequence[str]
) -> tuple[str, ...]:
    """What the MJCF says that the chain's model does not carry, one phrase each."""
    notes = []
    friction = [name for name, value in zip(ordered, model.friction, strict=True) if value > 0]
    if friction:
        notes.append(f"frictionloss (Coulomb friction) of {', '.join(friction)}: not modelled")
    if any(float(v) != 0.0 for j in root.iter("joint") for v in _floats(j.get("stiffness"))):
        notes.append("joint stiffness (springs): not modelled")
    if any(
        e.tag in ("general", "position", "velocity") for b in root.findall("actuator") for e in b
    ):
        notes.append("actuator gains and biases (servos): the drives are torque sources")
    notes.append("contacts and collision geometry: not used by the dynamics")
    return tuple(notes)
