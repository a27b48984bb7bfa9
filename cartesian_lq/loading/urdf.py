"""Reading a URDF and reducing it to the serial chain from a base link to a tip link.

yourdfpy reads and checks the file and gives the kinematic tree; the chain is found
on that tree (the tip rule of :mod:`cartesian_lq.loading.tip` where no tip is given);
the URDF is written back (continuous joints turned into revolute ones so that every
joint has one coordinate, ``nq == nv``), built by Pinocchio and reduced with
:func:`pinocchio.buildReducedModel` to the joints of the chain.
"""

from __future__ import annotations

import contextlib
import io
import logging
import math
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

import pinocchio as pin
import yourdfpy
from lxml import etree

from ..errors import (
    ChainError,
    DescriptionFormatError,
    FrameNotFoundError,
    NonFiniteError,
    URDFError,
    URDFNotFoundError,
)
from . import dispatch
from .chain import ChainModel, reduce_to_chain, warn_missing_meshes
from .packages import default_package_dirs, resolve_package_uri
from .tip import ArmBranch, Tree, TreeJoint, choose_tip, require_one_arm

MOVABLE_JOINT_TYPES = ("revolute", "continuous", "prismatic")
UNSUPPORTED_JOINT_TYPES = ("floating", "planar")
CONTINUOUS_RANGE_RAD = 2.0 * math.pi
"""Position range [rad] given to a continuous joint that has no limits of its own."""


class _UnresolvedFiles(logging.Handler):
    """Collects the file names yourdfpy logs as unresolvable (one line each otherwise)."""

    PREFIX = "Unable to resolve filename: "

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.names: list[str] = []
        self.others: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        message = record.getMessage()
        if message.startswith(self.PREFIX):
            self.names.append(message[len(self.PREFIX) :])
        else:
            self.others.append(record)


@contextlib.contextmanager
def _collect_unresolved(names: list[str]) -> Iterator[None]:
    """Within the block, yourdfpy's "Unable to resolve filename" lines go to ``names``."""
    logger = logging.getLogger("yourdfpy.urdf")
    handler = _UnresolvedFiles()
    propagate = logger.propagate
    logger.addHandler(handler)
    logger.propagate = False
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.propagate = propagate
        names.extend(handler.names)
        for record in handler.others:  # anything else yourdfpy says is passed on
            logger.handle(record)


def unresolved_files(uris: Sequence[str], path: Path, package_dirs: Sequence[str]) -> list[str]:
    """The URIs (mesh file names of a URDF at ``path``) that name no existing file.

    A URI resolves as :func:`resolve_package_uri` resolves it against
    ``package_dirs``, or as a path relative to the URDF's folder.

    Args:
        uris: the mesh file names.
        path: the URDF file.
        package_dirs: folders for ``package://`` URIs.
    """
    missing = []
    for uri in dict.fromkeys(uris):
        if resolve_package_uri(uri, package_dirs) is not None:
            continue
        if "://" not in uri and (path.parent / uri).exists():
            continue
        missing.append(uri)
    return missing


def _warn_missing_meshes(path: Path, missing: Sequence[str]) -> None:
    hint = "package_dirs= adds folders for package:// URIs"
    warn_missing_meshes(f"URDF {path}", missing, hint)


def read_urdf(
    path: str | Path, unresolved: list[str] | None = None, text: str | None = None
) -> yourdfpy.URDF:
    """Parse a URDF file with yourdfpy, without loading meshes.

    Args:
        path: the URDF file.
        unresolved: if given, the mesh file names yourdfpy could not resolve are
            appended to it (instead of one log line each).
        text: the URDF text, when it is not the file's (a xacro file's expansion);
            relative mesh names then resolve against the folder of ``path``.

    Raises:
        URDFNotFoundError: no file at ``path``.
        URDFError: the file is not a valid URDF.
    """
    path = Path(path)
    if not path.is_file():
        raise URDFNotFoundError(f"no URDF file at {path}")
    source = str(path) if text is None else io.BytesIO(text.encode("utf-8"))
    # yourdfpy falls back to a recovering parser on any XML error, which turns a
    # truncated file into a smaller robot; only undeclared namespace prefixes (xacro
    # leftovers, which yourdfpy strips) are let through.
    parser = etree.XMLParser()
    try:
        etree.parse(source, parser)
    except etree.XMLSyntaxError as error:
        if any(entry.domain_name != "NAMESPACE" for entry in parser.error_log):
            raise URDFError(f"URDF {path} is not well-formed XML: {error}") from error
    if not isinstance(source, str):
        source.seek(0)
    names: list[str] = [] if unresolved is None else unresolved
    try:
        with _collect_unresolved(names):
            urdf = yourdfpy.URDF.load(
                source,
                mesh_dir=str(path.parent),
                build_scene_graph=False,
                build_collision_scene_graph=False,
                load_meshes=False,
                load_collision_meshes=False,
            )
    except KeyError as error:  # an element without a required attribute
        raise URDFError(
            f"cannot parse URDF {path}: an element lacks its required attribute {error}"
        ) from error
    except Exception as error:  # yourdfpy raises lxml, ValueError, ...
        raise URDFError(f"cannot parse URDF {path}: {error}") from error
    if not urdf.robot.links:
        raise URDFError(f"URDF {path} has no links")
    return urdf


def urdf_tree(urdf: yourdfpy.URDF, path: Path) -> Tree:
    """The tree of a parsed URDF (mimic joints marked coupled).

    Args:
        urdf: the parsed URDF.
        path: its file, for messages.

    Raises:
        URDFError: a joint names an unknown link, a link has two parents, or there is
            not exactly one root link.
    """
    joints = [
        TreeJoint(j.name, j.type, j.parent, j.child, coupled=j.mimic is not None)
        for j in urdf.robot.joints
    ]
    try:
        return Tree.from_joints((link.name for link in urdf.robot.links), joints, f"URDF {path}")
    except ChainError as error:
        raise URDFError(str(error)) from error


def default_tip(urdf: yourdfpy.URDF, path: Path, base: str | None = None) -> str:
    """The tip link chosen when none is given: the rule of :mod:`cartesian_lq.loading.tip`.

    Args:
        urdf: the parsed URDF.
        path: its file, for messages.
        base: the base link; default the root.

    Raises:
        AmbiguousTipError: the tree holds several arms below ``base``; the message
            lists each arm's tip with its number of arm joints.
        ChainError: no leaf below ``base`` is reached through a movable joint.
        FrameNotFoundError: ``base`` is not a link.
    """
    return resolve_tip(urdf_tree(urdf, path), base, None, f"URDF {path}")[1].tip


def resolve_tip(tree: Tree, base: str | None, tip: str | None, what: str) -> tuple[str, ArmBranch]:
    """The base and the arm of a chain: the given tip, or the tip rule's one arm.

    Args:
        tree: the description's tree.
        base: the base link; default the root.
        tip: the tip link; default the tip rule's.
        what: the description, for messages.

    Raises:
        FrameNotFoundError: ``base`` or ``tip`` is not a link.
        AmbiguousTipError, ChainError: see :func:`default_tip`.
    """
    if base is not None and base not in tree.children:
        raise FrameNotFoundError(base, tree.links, what="link")
    base = tree.root if base is None else base
    if tip is not None:
        if tip not in tree.children:
            raise FrameNotFoundError(tip, tree.links, what="link")
        return base, ArmBranch(tip, "given", ())
    try:
        choice = choose_tip(tree, base)
    except ChainError as error:
        raise ChainError(f"{what}: {error}") from error
    return base, require_one_arm(choice, what)


def find_chain(
    urdf: yourdfpy.URDF, path: Path, base: str | None, tip: str | None
) -> tuple[str, str, list[yourdfpy.Joint]]:
    """Find the joints from ``base`` down to ``tip`` (all joint types), base first.

    Without ``tip``, the tip is :func:`default_tip`.

    Args:
        urdf: the parsed URDF.
        path: its file, for messages.
        base: the base link; default the root.
        tip: the tip link; default the tip rule's.

    Raises:
        FrameNotFoundError: ``base`` or ``tip`` is not a link of the URDF.
        AmbiguousTipError: no tip given and the choice is open (see :func:`default_tip`).
        ChainError: ``base`` is not above ``tip``.
    """
    base, arm = resolve_tip(urdf_tree(urdf, path), base, tip, f"URDF {path}")
    return base, arm.tip, _chain_joints(urdf, path, base, arm.tip)


def _chain_joints(urdf: yourdfpy.URDF, path: Path, base: str, tip: str) -> list[yourdfpy.Joint]:
    parent_joint = {joint.child: joint for joint in urdf.robot.joints}
    chain: list[yourdfpy.Joint] = []
    link = tip
    while link != base:
        if link not in parent_joint:
            above = [tip, *[j.parent for j in chain]]
            raise ChainError(
                f"base {base!r} is not above tip {tip!r}; the links from the tip up to "
                f"the root are: {', '.join(above)}"
            )
        joint = parent_joint[link]
        chain.append(joint)
        link = joint.parent
    chain.reverse()
    return chain


def _xml_text(urdf: yourdfpy.URDF) -> str:
    text = urdf.write_xml_string()
    return text.decode("utf-8") if isinstance(text, bytes) else text


def _drop_empty_textures(urdf: yourdfpy.URDF) -> None:
    """Remove ``<texture/>`` elements without a file name (yourdfpy cannot write them)."""
    materials = list(urdf.robot.materials)
    for link in urdf.robot.links:
        materials += [visual.material for visual in link.visuals if visual.material]
    for material in materials:
        if material.texture is not None and not material.texture.filename:
            material.texture = None


def _rename_clashing_joints(urdf: yourdfpy.URDF, chain_names: Sequence[str]) -> dict[str, str]:
    """Rename joints off the chain that are named like a link; returns {new: old name}.

    Mimic references follow the renamed joints. The names are unique in the URDF.
    """
    links = {link.name for link in urdf.robot.links}
    taken = links | {joint.name for joint in urdf.robot.joints}
    renamed: dict[str, str] = {}
    for joint in urdf.robot.joints:
        if joint.name in links and joint.name not in chain_names:
            new = f"{joint.name}_joint"
            while new in taken:
                new += "_"
            taken.add(new)
            renamed[joint.name] = new
            joint.name = new
    for joint in urdf.robot.joints:
        if joint.mimic is not None and joint.mimic.joint in renamed:
            joint.mimic.joint = renamed[joint.mimic.joint]
    return {new: old for old, new in renamed.items()}


def load_chain(
    path: str | Path,
    *,
    tip: str | None = None,
    base: str | None = None,
    package_dirs: Sequence[str | Path] | None = None,
    locked_joints: Mapping[str, float] | None = None,
    text: str | None = None,
    description_format: str = "urdf",
) -> ChainModel:
    """Read a URDF and build the Pinocchio model of its serial chain from base to tip.

    Every movable joint off the chain, and every mimic joint, is locked, at zero (clipped
    into its limits) or at the value given in ``locked_joints``. Mesh files that cannot
    be found (the dynamics need none) give one :class:`MeshWarning` that lists them.

    Args:
        path: URDF file.
        tip: tip link; default: the tip rule's (:mod:`cartesian_lq.loading.tip`: a
            frame named like a tool on the arm's last link, else the deepest link
            common to every leaf; asked for where the tree holds several arms).
        base: base link; default: the root link.
        package_dirs: extra folders for ``package://`` URIs (ROS_PACKAGE_PATH,
            AMENT_PREFIX_PATH and example-robot-data's folder are searched too).
        locked_joints: values [rad or m] of joints to lock, by name.
        text: the URDF text when it is not the file's (a xacro file's expansion).
        description_format: ``"urdf"`` or ``"xacro"``, what ``path`` is.

    Raises:
        URDFNotFoundError, URDFError, FrameNotFoundError, AmbiguousTipError, ChainError.
        DescriptionFormatError: the file is an MJCF or xacro file (told by its content).
    """
    path = Path(path)
    if text is None and path.is_file():
        kind = dispatch.description_format(path)
        if kind != "urdf":
            raise DescriptionFormatError(
                f"{path} is {'an MJCF' if kind == 'mjcf' else 'a xacro'} file, not a URDF; "
                "load it with load_arm or cartesian_lq.loading.load_description"
            )
    unresolved: list[str] = []
    urdf = read_urdf(path, unresolved, text)
    base, arm = resolve_tip(urdf_tree(urdf, path), base, tip, f"URDF {path}")
    tip = arm.tip
    chain = _chain_joints(urdf, path, base, tip)
    locked_values = dict(locked_joints or {})
    joint_map = urdf.joint_map
    for name, value in locked_values.items():
        if name not in joint_map:
            raise FrameNotFoundError(name, joint_map, what="joint")
        if not math.isfinite(float(value)):
            raise NonFiniteError(f"locked value of joint {name!r} must be finite, got {value}")
    for joint in chain:
        if joint.type in UNSUPPORTED_JOINT_TYPES:
            raise ChainError(
                f"joint {joint.name!r} on the chain {base!r} -> {tip!r} is {joint.type}; "
                "only revolute, continuous, prismatic and fixed joints make a serial arm"
            )
    chain_names = [j.name for j in chain if j.type in MOVABLE_JOINT_TYPES and j.mimic is None]
    chain_names = [name for name in chain_names if name not in locked_values]
    if not chain_names:
        raise ChainError(f"the chain {base!r} -> {tip!r} has no movable joint")

    for joint in urdf.robot.joints:
        if joint.type == "continuous":
            joint.type = "revolute"
            limit = joint.limit or yourdfpy.Limit(effort=None, velocity=None)
            lower = limit.lower if limit.lower is not None else -CONTINUOUS_RANGE_RAD
            upper = limit.upper if limit.upper is not None else CONTINUOUS_RANGE_RAD
            if lower == upper:  # a continuous joint's limit tag often carries 0, 0
                lower, upper = -CONTINUOUS_RANGE_RAD, CONTINUOUS_RANGE_RAD
            # urdfdom rejects a revolute <limit> without effort and velocity; 0 means
            # "no limit" (the Arm reads it as inf).
            effort = limit.effort if limit.effort is not None else 0.0
            velocity = limit.velocity if limit.velocity is not None else 0.0
            joint.limit = yourdfpy.Limit(effort=effort, velocity=velocity, lower=lower, upper=upper)
    _drop_empty_textures(urdf)
    try:
        with _collect_unresolved(unresolved):  # yourdfpy resolves mesh names on writing
            urdf_xml = _xml_text(urdf)
            # A joint to be locked that is named like a link: Pinocchio's reduction looks
            # frames up by name alone, so Pinocchio gets it under another name.
            original_names = _rename_clashing_joints(urdf, chain_names)
            pinocchio_xml = _xml_text(urdf) if original_names else urdf_xml
        full_model = pin.buildModelFromXML(pinocchio_xml)
    except Exception as error:
        raise URDFError(f"Pinocchio cannot build URDF {path}: {error}") from error

    folders = default_package_dirs(package_dirs)
    missing = unresolved_files(unresolved, path, folders)
    if missing:
        _warn_missing_meshes(path, missing)

    model, locked = reduce_to_chain(full_model, chain_names, locked_values, original_names)
    model.name = urdf.robot.name or path.stem
    ordered = tuple(model.names[i] for i in range(1, model.njoints))
    limits = {j.name: j.limit for j in urdf.robot.joints}
    sources = tuple(
        "limit effort" if limits.get(name) is not None and limits[name].effort else "none"
        for name in ordered
    )
    return ChainModel(
        model=model,
        urdf_xml=urdf_xml,
        urdf_path=path,
        base=base,
        tip=tip,
        joint_names=ordered,
        locked_joints=locked,
        package_dirs=tuple(folders),
        tip_reason=arm.reason,
        tool_joints=tuple(name for name in locked if name in arm.tool_joints),
        description_format=description_format,
        effort_limit_sources=sources,
    )
