"""Reading a URDF and reducing it to the serial chain from a base link to a tip link.

yourdfpy reads and checks the file and gives the kinematic tree; the chain is found
on that tree; the URDF is written back (continuous joints turned into revolute ones so
that every joint has one coordinate, ``nq == nv``), built by Pinocchio and reduced
with :func:`pinocchio.buildReducedModel` to the joints of the chain.

The arm's SRDF, where one lies next to the URDF, is read here too
(:func:`read_srdf_state`: a named rest configuration of the chain's joints).
"""

from __future__ import annotations

import contextlib
import importlib.metadata
import logging
import math
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import yourdfpy
from lxml import etree

from .errors import (
    AmbiguousTipError,
    ChainError,
    FrameNotFoundError,
    MeshWarning,
    NonFiniteError,
    URDFError,
    URDFNotFoundError,
)

MOVABLE_JOINT_TYPES = ("revolute", "continuous", "prismatic")
UNSUPPORTED_JOINT_TYPES = ("floating", "planar")
CONTINUOUS_RANGE_RAD = 2.0 * math.pi
"""Position range [rad] given to a continuous joint that has no limits of its own."""
SRDF_PREFERRED_STATES = ("default", "home", "ready", "neutral", "initial", "zero")
"""Names of an SRDF ``group_state`` that :func:`read_srdf_state` prefers, in this order."""
TIP_NAMES = (
    "tool0",
    "flange",
    "tool",
    "tool_link",
    "tcp",
    "tool_tip",
    "ee_link",
    "end_effector",
    "end_effector_link",
    "ee",
    "hand",
    "gripper",
)
"""Conventional names of an arm's tool frame, most preferred first: the tie-break of
:func:`default_tip` between frames fixed to the same last link. ``tool0`` comes first,
ROS-Industrial's flange frame (REP-199: the mounting flange, no tool); then other
flange and tool-centre-point names; end-effector links (UR's ``ee_link``) after them."""


def example_robot_data_dir() -> Path:
    """Return the folder that holds example-robot-data's ``robots/`` tree.

    The ``example-robot-data`` wheel ships its files under
    ``cmeel.prefix/share/example-robot-data`` and has no Python loader; its
    ``package://example-robot-data/...`` URIs resolve against the ``share`` folder
    above the returned one.

    Raises:
        URDFNotFoundError: the distribution is not installed.
    """
    try:
        distribution = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as error:
        raise URDFNotFoundError(
            "example-robot-data is not installed; `pip install example-robot-data`"
        ) from error
    folder = Path(str(distribution.locate_file("cmeel.prefix/share/example-robot-data")))
    if not (folder / "robots").is_dir():
        raise URDFNotFoundError(f"example-robot-data has no robots folder at {folder}")
    return folder


def default_package_dirs(extra: Sequence[str | Path] | None = None) -> list[str]:
    """Folders against which ``package://`` URIs resolve, user folders first."""
    folders = [str(Path(p)) for p in (extra or ())]
    try:
        folders.append(str(example_robot_data_dir().parent))
    except URDFNotFoundError:
        pass
    return folders


def resolve_package_uri(uri: str, package_dirs: Sequence[str]) -> Path | None:
    """Return the file a ``package://`` (or ``file://``, or plain) URI names, or None."""
    if uri.startswith("package://"):
        relative = uri[len("package://") :]
        for folder in package_dirs:
            candidate = Path(folder) / relative
            if candidate.exists():
                return candidate
            # A package folder may also be given directly: package://name/rest -> dir/rest.
            name, _, rest = relative.partition("/")
            if Path(folder).name == name and (Path(folder) / rest).exists():
                return Path(folder) / rest
        return None
    path = Path(uri[len("file://") :] if uri.startswith("file://") else uri)
    return path if path.exists() else None


@dataclass(frozen=True)
class ChainModel:
    """The result of reducing a URDF to one serial chain.

    Attributes:
        model: Pinocchio model of the chain (locked joints removed).
        urdf_xml: the URDF text that Pinocchio built (continuous joints made revolute).
        urdf_path: the file that was read.
        base: name of the base link.
        tip: name of the tip link.
        joint_names: movable joints of the chain, base to tip.
        locked_joints: every other movable joint with the value it is locked at
            [rad or m].
        package_dirs: folders used to resolve ``package://`` URIs.
    """

    model: pin.Model
    urdf_xml: str
    urdf_path: Path
    base: str
    tip: str
    joint_names: tuple[str, ...]
    locked_joints: Mapping[str, float]
    package_dirs: tuple[str, ...]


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
    shown = ", ".join(missing[:8]) + (f", ... ({len(missing)} in all)" if len(missing) > 8 else "")
    warnings.warn(
        f"URDF {path}: {len(missing)} mesh file(s) not found ({shown}); the dynamics need "
        "none, a viewer draws those links without them (package_dirs= adds folders for "
        "package:// URIs)",
        MeshWarning,
        stacklevel=4,
    )


def read_urdf(path: str | Path, unresolved: list[str] | None = None) -> yourdfpy.URDF:
    """Parse a URDF file with yourdfpy, without loading meshes.

    Args:
        path: the URDF file.
        unresolved: if given, the mesh file names yourdfpy could not resolve are
            appended to it (instead of one log line each).

    Raises:
        URDFNotFoundError: no file at ``path``.
        URDFError: the file is not a valid URDF.
    """
    path = Path(path)
    if not path.is_file():
        raise URDFNotFoundError(f"no URDF file at {path}")
    # yourdfpy falls back to a recovering parser on any XML error, which turns a
    # truncated file into a smaller robot; only undeclared namespace prefixes (xacro
    # leftovers, which yourdfpy strips) are let through.
    parser = etree.XMLParser()
    try:
        etree.parse(str(path), parser)
    except etree.XMLSyntaxError as error:
        if any(entry.domain_name != "NAMESPACE" for entry in parser.error_log):
            raise URDFError(f"URDF {path} is not well-formed XML: {error}") from error
    names: list[str] = [] if unresolved is None else unresolved
    try:
        with _collect_unresolved(names):
            urdf = yourdfpy.URDF.load(
                str(path),
                build_scene_graph=False,
                build_collision_scene_graph=False,
                load_meshes=False,
                load_collision_meshes=False,
            )
    except Exception as error:  # yourdfpy raises lxml, KeyError, ValueError, ...
        raise URDFError(f"cannot parse URDF {path}: {error}") from error
    if not urdf.robot.links:
        raise URDFError(f"URDF {path} has no links")
    return urdf


def _tree(urdf: yourdfpy.URDF, path: Path) -> tuple[dict, dict, str]:
    """Return (parent joint of each link, child joints of each link, root link)."""
    links = {link.name for link in urdf.robot.links}
    parent_joint: dict[str, yourdfpy.Joint] = {}
    children: dict[str, list[yourdfpy.Joint]] = {name: [] for name in links}
    for joint in urdf.robot.joints:
        if joint.parent not in links or joint.child not in links:
            raise URDFError(
                f"URDF {path}: joint {joint.name!r} connects unknown links "
                f"{joint.parent!r} -> {joint.child!r}"
            )
        if joint.child in parent_joint:
            raise URDFError(f"URDF {path}: link {joint.child!r} has two parent joints")
        parent_joint[joint.child] = joint
        children[joint.parent].append(joint)
    roots = sorted(links - set(parent_joint))
    if len(roots) != 1:
        raise URDFError(f"URDF {path} must have exactly one root link, found {roots}")
    return parent_joint, children, roots[0]


def _leaf_candidates(
    parent_joint: Mapping[str, yourdfpy.Joint], children: Mapping[str, list], base: str
) -> list[tuple[str, int, str]]:
    """Leaves below ``base``: (leaf, movable joints from base to it, last link they move).

    The last link moved is the child of the last movable joint on the way; leaves
    reached through no movable joint are left out.
    """
    found: list[tuple[str, int, str]] = []
    stack: list[tuple[str, int, str | None]] = [(base, 0, None)]
    while stack:
        link, count, carrier = stack.pop()
        if not children[link]:
            if count > 0 and carrier is not None:
                found.append((link, count, carrier))
            continue
        for joint in children[link]:
            if joint.type in MOVABLE_JOINT_TYPES:
                stack.append((joint.child, count + 1, joint.child))
            else:
                stack.append((joint.child, count, carrier))
    return sorted(found)


def _conventional_rank(name: str) -> int:
    """Index in :data:`TIP_NAMES` of the first name ``name`` is (or ends with ``_`` +)."""
    lowered = name.lower()
    for rank, conventional in enumerate(TIP_NAMES):
        if lowered == conventional or lowered.endswith("_" + conventional):
            return rank
    return len(TIP_NAMES)


def default_tip(urdf: yourdfpy.URDF, path: Path, base: str | None = None) -> str:
    """The tip link chosen when none is given (the rule of :data:`TIP_NAMES`).

    1. Candidates are the leaf links below ``base`` (default: the root) reached through
       at least one movable joint (revolute, continuous, prismatic; mimic joints
       count): a ``base`` or ``world`` frame hung off the root by fixed joints is none.
    2. Of those, the leaves beyond the most movable joints. If they all hang, through
       fixed joints only, off the same last moving link, they are frames of one chain
       (a UR description has ``base``, ``ee_link`` and ``tool0``): the only one, or
       the one whose name comes first in :data:`TIP_NAMES` (the name itself or a
       ``_``-suffix, case-insensitive: ``tool0`` first, the ROS-Industrial flange).
    3. Otherwise the choice is open (two arms of one robot, the fingers of a gripper,
       several unconventionally named frames on the last link) and the caller is asked.

    Raises:
        AmbiguousTipError: the choice is open; the message lists the candidates with
            their number of movable joints.
        ChainError: no leaf below ``base`` is reached through a movable joint.
        FrameNotFoundError: ``base`` is not a link.
    """
    parent_joint, children, root = _tree(urdf, path)
    base = root if base is None else base
    if base not in children:
        raise FrameNotFoundError(base, children, what="link")
    candidates = _leaf_candidates(parent_joint, children, base)
    if not candidates:
        raise ChainError(
            f"URDF {path}: there is no movable joint below {base!r}, so no leaf is a tip"
        )
    most = max(count for _, count, _ in candidates)
    top = [entry for entry in candidates if entry[1] == most]
    carriers = {carrier for _, _, carrier in top}
    choice: list[str] = []
    if len(carriers) == 1:
        ranks = {leaf: _conventional_rank(leaf) for leaf, _, _ in top}
        best = min(ranks.values())
        choice = [leaf for leaf, rank in ranks.items() if rank == best]
        if len(top) > 1 and best == len(TIP_NAMES):
            choice = []  # several frames on the last link, none conventionally named
    if len(choice) == 1:
        return choice[0]
    ordered = sorted(candidates, key=lambda entry: (-entry[1], entry[0]))
    listed = ", ".join(f"{leaf} ({count} movable joints)" for leaf, count, _ in ordered)
    raise AmbiguousTipError(
        f"URDF {path}: the tip is open between {len(ordered)} leaf links below {base!r}; "
        f"choose it with tip= (--tip on the command line) among: {listed}"
    )


def find_chain(
    urdf: yourdfpy.URDF, path: Path, base: str | None, tip: str | None
) -> tuple[str, str, list[yourdfpy.Joint]]:
    """Find the joints from ``base`` down to ``tip`` (all joint types), base first.

    Without ``tip``, the tip is :func:`default_tip`.

    Raises:
        FrameNotFoundError: ``base`` or ``tip`` is not a link of the URDF.
        AmbiguousTipError: no tip given and the choice is open (see :func:`default_tip`).
        ChainError: ``base`` is not above ``tip``.
    """
    parent_joint, children, root = _tree(urdf, path)
    links = list(children)
    if base is not None and base not in children:
        raise FrameNotFoundError(base, links, what="link")
    if tip is None:
        tip = default_tip(urdf, path, base)
    if tip not in children:
        raise FrameNotFoundError(tip, links, what="link")
    base = root if base is None else base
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
    return base, tip, chain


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
) -> ChainModel:
    """Read a URDF and build the Pinocchio model of its serial chain from base to tip.

    Every movable joint off the chain, and every mimic joint, is locked, at zero (clipped
    into its limits) or at the value given in ``locked_joints``. Mesh files that cannot
    be found (the dynamics need none) give one :class:`MeshWarning` that lists them.

    Args:
        path: URDF file.
        tip: tip link; default: :func:`default_tip` (the leaf beyond the most movable
            joints; among frames fixed to one last link, the first in :data:`TIP_NAMES`).
        base: base link; default: the root link.
        package_dirs: extra folders for ``package://`` URIs (example-robot-data's
            folder is always searched too).
        locked_joints: values [rad or m] of joints to lock, by name.

    Raises:
        URDFNotFoundError, URDFError, FrameNotFoundError, AmbiguousTipError, ChainError.
    """
    path = Path(path)
    unresolved: list[str] = []
    urdf = read_urdf(path, unresolved)
    base, tip, chain = find_chain(urdf, path, base, tip)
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

    q_lock = pin.neutral(full_model)
    locked_ids: list[int] = []
    locked: dict[str, float] = {}
    for joint_id in range(1, full_model.njoints):
        name = full_model.names[joint_id]
        if name in chain_names:
            continue
        name = original_names.get(name, name)
        if full_model.joints[joint_id].nq != 1:
            # A floating or planar joint off the chain (above the base, or elsewhere in
            # the tree) is locked at its neutral configuration.
            if name in locked_values:
                raise ChainError(
                    f"joint {name!r} has {full_model.joints[joint_id].nq} coordinates and "
                    "cannot be locked at one value; it is locked at its neutral configuration"
                )
            locked_ids.append(joint_id)
            continue
        index = full_model.joints[joint_id].idx_q
        lower = full_model.lowerPositionLimit[index]
        upper = full_model.upperPositionLimit[index]
        value = float(locked_values.get(name, np.clip(0.0, lower, upper)))
        q_lock[index] = value
        locked[name] = value
        locked_ids.append(joint_id)
    model = pin.buildReducedModel(full_model, locked_ids, q_lock) if locked_ids else full_model
    model.name = urdf.robot.name or path.stem
    ordered = tuple(model.names[i] for i in range(1, model.njoints))
    if set(ordered) != set(chain_names):
        raise ChainError(f"reduced model joints {ordered} differ from the chain {chain_names}")
    return ChainModel(
        model=model,
        urdf_xml=urdf_xml,
        urdf_path=path,
        base=base,
        tip=tip,
        joint_names=ordered,
        locked_joints=locked,
        package_dirs=tuple(folders),
    )


# --------------------------------------------------------------------------------------
# SRDF
# --------------------------------------------------------------------------------------


def srdf_files(urdf_path: str | Path) -> list[Path]:
    """The SRDF files that may belong to a URDF, most likely first.

    ``*.srdf`` in ``../srdf`` relative to the URDF (example-robot-data's layout), then
    next to it; in each folder the one named like the URDF first, the others by name.
    """
    urdf_path = Path(urdf_path)
    found: list[Path] = []
    for folder in (urdf_path.parent.parent / "srdf", urdf_path.parent):
        if folder.is_dir():
            files = sorted(folder.glob("*.srdf"), key=lambda p: (p.stem != urdf_path.stem, p.name))
            found += [f for f in files if f not in found]
    return found


def _state_rank(state: ET.Element) -> int:
    name = (state.get("name") or "").lower()
    if name in SRDF_PREFERRED_STATES:
        return SRDF_PREFERRED_STATES.index(name)
    return len(SRDF_PREFERRED_STATES)


def _state_positions(
    state: ET.Element, joints: Mapping[str, tuple[float, float]]
) -> dict[str, float] | None:
    """The state's values for ``joints`` (shifted by ±2π into the limits), None if unusable."""
    positions: dict[str, float] = {}
    for joint in state.findall("joint"):
        name = joint.get("name")
        if name is None or name not in joints:
            continue
        try:
            value = float(joint.get("value", "nan").split()[0])
        except (ValueError, IndexError):
            return None
        lower, upper = joints[name]
        for shift in (0.0, 2 * math.pi, -2 * math.pi):
            if lower <= value + shift <= upper:
                positions[name] = value + shift
                break
        else:
            return None
    return positions or None


def read_srdf_state(
    urdf_path: str | Path,
    joint_names: Sequence[str],
    lower_limits: Sequence[float] | np.ndarray,
    upper_limits: Sequence[float] | np.ndarray,
) -> tuple[dict[str, float], str] | None:
    """A named rest configuration of a chain from the SRDF next to its URDF, if usable.

    Reads the files of :func:`srdf_files` in turn and in each the ``group_state``
    elements, the one named ``default``, ``home``, ``ready``, ``neutral``, ``initial``
    or ``zero`` first (:data:`SRDF_PREFERRED_STATES`, in that order), else in file
    order. A value outside a joint's limits is shifted by ±2π if that brings it inside
    (the same angle of a revolute joint). A state is usable if it names at least one
    of ``joint_names`` and every value it gives them is then inside the limits; the
    first usable state is returned. Unreadable files are skipped.

    Args:
        urdf_path: the URDF file.
        joint_names: the chain's joints, shape (nv,).
        lower_limits: their lower position limits, shape (nv,) [rad or m].
        upper_limits: their upper position limits, shape (nv,) [rad or m].

    Returns:
        (positions by joint name [rad or m] for the joints the state names,
        ``"file.srdf:state"``), or None.
    """
    joints = {
        name: (float(lower), float(upper))
        for name, lower, upper in zip(joint_names, lower_limits, upper_limits, strict=True)
    }
    for path in srdf_files(urdf_path):
        try:
            root = ET.parse(path).getroot()
        except (ET.ParseError, OSError):
            continue
        for state in sorted(root.findall("group_state"), key=_state_rank):
            positions = _state_positions(state, joints)
            if positions is not None:
                return positions, f"{path.name}:{state.get('name')}"
    return None
