"""The tip rule: which link of a description's tree is the arm's tip when none is given.

One rule for every format (URDF, xacro, MJCF), stated on a :class:`Tree` of links and
joints that each reader builds from its file (an MJCF ``site`` is a leaf fixed to its
body):

1. The candidates are the leaves below the base reached through at least one movable
   joint (a ``base`` or ``world`` frame hung off the root by fixed joints is none).
2. The *fork* is the deepest link common to every candidate. The joints from the base
   to the fork are the arm's; beyond the fork there may be a tool: fixed frames
   (cameras, a flange beside a tool frame) and gripper joints (:func:`is_tool_joint`:
   a mimic or otherwise coupled joint, a prismatic finger, a joint named like a
   finger, hand, jaw, knuckle, thumb, gripper or claw: TIAGo's ``hand_index_joint``,
   Romeo's ``LHand``). If nothing else lies beyond the fork, the arm is determined
   and its tip is, on the rigid body that holds the fork (the links fixed to it, up to
   the last arm joint and down through fixed joints), the frame named most like a tool
   or flange (:data:`TIP_NAMES`, first match first), else the fork itself (the hand,
   the gripper's base, the last link). A single chain whose last joints are tool
   joints by name (a jaw at its end: the SO-100's ``gripper``, the Z1's
   ``jointGripper``) ends before them. The tool's joints are locked (zero, clipped
   into their limits) and their masses stay on the arm.
3. Otherwise the tree forks before its last arm joint. Each branch of the fork that
   holds arm joints of its own is an arm (a branch of fixed frames or of a tool only is
   a frame of the link it hangs from, not an arm); branches are resolved by 2. and 3.
   in turn. One arm: it is the chain. Several (two arms, an arm and a head, a torso
   with arms): the caller is asked, with each arm's tip and its number of arm joints.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from ..errors import AmbiguousTipError, ChainError, FrameNotFoundError

MOVABLE_KINDS = ("revolute", "continuous", "prismatic")
"""Joint kinds with one coordinate that a chain can hold."""

TIP_NAMES = (
    "tool0",
    "flange",
    "tool",
    "tool_link",
    "tool_frame",
    "tcp",
    "tool_tip",
    "ee_link",
    "end_effector",
    "end_effector_link",
    "ee",
    "attachment_site",
    "hand",
    "gripper",
)
"""Conventional names of an arm's tool frame, most preferred first. A frame matches a
name when it is the name or ends with ``_`` and the name (case-insensitive);
``end_effector`` matches anywhere in a frame's name. ``tool0`` comes first,
ROS-Industrial's flange frame (REP-199: the mounting flange, no tool); then other
flange and tool-centre-point names (``*_tcp``, Kinova's ``tool_frame``); end-effector
links (UR's ``ee_link``, Kinova's ``*_end_effector``) and MuJoCo Menagerie's
``attachment_site`` after them; the hand and the gripper's base last."""

TOOL_JOINT_WORDS = ("finger", "gripper", "hand", "jaw", "knuckle", "thumb", "claw", "grasp")
"""Words that make a joint beyond the fork a tool joint (case-insensitive, anywhere in
its name)."""

_TOOL_WORD = re.compile("|".join(TOOL_JOINT_WORDS), re.IGNORECASE)


@dataclass(frozen=True)
class TreeJoint:
    """One joint of a description's tree.

    Attributes:
        name: the joint's name.
        kind: ``revolute``, ``continuous``, ``prismatic``, ``fixed``, or a kind no serial
            chain holds (``floating``, ``planar``, ``ball``, ``free``).
        parent, child: the links it connects.
        coupled: its motion is tied to another joint's (a URDF ``mimic``, an MJCF
            joint equality or fixed tendon).
    """

    name: str
    kind: str
    parent: str
    child: str
    coupled: bool = False

    @property
    def movable(self) -> bool:
        """Whether the joint has one coordinate (revolute, continuous, prismatic)."""
        return self.kind in MOVABLE_KINDS


@dataclass(frozen=True)
class Tree:
    """A description's links and joints, each link below at most one joint.

    Attributes:
        root: the link above every other.
        parent_joint: the joint above each link but the root, by link name.
        children: the joints below each link, by link name.
    """

    root: str
    parent_joint: Mapping[str, TreeJoint]
    children: Mapping[str, tuple[TreeJoint, ...]]

    @classmethod
    def from_joints(cls, links: Iterable[str], joints: Iterable[TreeJoint], what: str) -> Tree:
        """Build the tree of ``links`` and ``joints``.

        Args:
            links: every link name.
            joints: every joint.
            what: the description, for messages (e.g. ``"URDF arm.urdf"``).

        Raises:
            ChainError: a joint names an unknown link, a link has two parents, or
                there is not exactly one root.
        """
        names = list(dict.fromkeys(links))
        known = set(names)
        parent_joint: dict[str, TreeJoint] = {}
        children: dict[str, list[TreeJoint]] = {name: [] for name in names}
        for joint in joints:
            if joint.parent not in known or joint.child not in known:
                raise ChainError(
                    f"{what}: joint {joint.name!r} connects unknown links "
                    f"{joint.parent!r} -> {joint.child!r}"
                )
            if joint.child in parent_joint:
                raise ChainError(f"{what}: link {joint.child!r} has two parent joints")
            parent_joint[joint.child] = joint
            children[joint.parent].append(joint)
        roots = [name for name in names if name not in parent_joint]
        if len(roots) != 1:
            raise ChainError(f"{what} must have exactly one root link, found {sorted(roots)}")
        return cls(roots[0], parent_joint, {k: tuple(v) for k, v in children.items()})

    @property
    def links(self) -> tuple[str, ...]:
        """Every link name."""
        return tuple(self.children)

    def path(self, base: str, link: str) -> list[TreeJoint] | None:
        """The joints from ``base`` down to ``link``, base first; None if not below.

        Args:
            base: the upper link.
            link: the lower link.
        """
        joints: list[TreeJoint] = []
        while link != base:
            joint = self.parent_joint.get(link)
            if joint is None:
                return None
            joints.append(joint)
            link = joint.parent
        joints.reverse()
        return joints


@dataclass(frozen=True)
class ArmBranch:
    """One arm the tree holds below a base: its tip and how it was chosen.

    Attributes:
        tip: the tip link (or MJCF site).
        reason: why this tip, in a few words (for the summary and ``inspect``).
        arm_joints: the arm's movable joints from the base to its tip, base first.
        tool_joints: the tool's joints beyond the arm's last link (locked).
    """

    tip: str
    reason: str
    arm_joints: tuple[str, ...]
    tool_joints: tuple[str, ...] = ()


@dataclass(frozen=True)
class TipChoice:
    """What the tip rule found below a base.

    Attributes:
        base: the base link.
        arms: the arms below the base; exactly one when the chain is determined.
    """

    base: str
    arms: tuple[ArmBranch, ...] = field(default_factory=tuple)

    @property
    def determined(self) -> bool:
        """Whether there is exactly one arm."""
        return len(self.arms) == 1


def is_tool_joint(joint: TreeJoint) -> bool:
    """Whether a movable joint beyond the fork belongs to a tool (see the module docstring).

    Args:
        joint: the joint.
    """
    return joint.coupled or joint.kind == "prismatic" or bool(_TOOL_WORD.search(joint.name))


def _named_tool(joint: TreeJoint) -> bool:
    """Whether a joint at the end of a single chain is a tool's, by its name alone.

    A prismatic axis may be the arm's, and arm joints coupled to each other are an
    error for the loader to report.
    """
    return bool(_TOOL_WORD.search(joint.name))


def tip_name_rank(name: str) -> int:
    """Index in :data:`TIP_NAMES` of the first name ``name`` matches, else its length.

    Args:
        name: a link's or site's name.
    """
    lowered = name.lower()
    for rank, conventional in enumerate(TIP_NAMES):
        if lowered == conventional or lowered.endswith("_" + conventional):
            return rank
        if conventional == "end_effector" and conventional in lowered:
            return rank
    return len(TIP_NAMES)


def _candidates(tree: Tree, top: str, moved: bool) -> list[str]:
    """Leaves at or below ``top`` reached through at least one movable joint, by name.

    ``moved``: the joint above ``top`` is movable and counts.
    """
    found: list[str] = []
    stack: list[tuple[str, bool]] = [(top, moved)]
    while stack:
        link, moved = stack.pop()
        below = tree.children[link]
        if not below:
            if moved:
                found.append(link)
            continue
        stack += [(joint.child, moved or joint.movable) for joint in below]
    return sorted(found)


def _fork(tree: Tree, top: str, leaves: Sequence[str]) -> str:
    """The deepest link below ``top`` common to the paths to every leaf."""
    paths = []
    for leaf in leaves:
        links = [top] + [joint.child for joint in tree.path(top, leaf) or ()]
        paths.append(links)
    fork = top
    for level in zip(*paths, strict=False):
        if len(set(level)) != 1:
            break
        fork = level[0]
    return fork


def _rigid_body(tree: Tree, link: str) -> list[str]:
    """The links fixed to ``link``: up to the last movable joint, down through fixed ones."""
    top = link
    while top in tree.parent_joint and not tree.parent_joint[top].movable:
        top = tree.parent_joint[top].parent
    body: list[str] = []
    stack = [top]
    while stack:
        current = stack.pop()
        body.append(current)
        stack += [j.child for j in reversed(tree.children[current]) if not j.movable]
    return body


def _below(tree: Tree, link: str) -> list[TreeJoint]:
    """Every joint below ``link``."""
    joints: list[TreeJoint] = []
    stack = [link]
    while stack:
        for joint in tree.children[stack.pop()]:
            joints.append(joint)
            stack.append(joint.child)
    return joints


def _arms(tree: Tree, base: str, top: str, moved: bool = False) -> list[ArmBranch]:
    """The arms below ``top`` (a link at or below ``base``), by 2. and 3. of the rule.

    ``moved``: the joint above ``top`` is movable.
    """
    leaves = _candidates(tree, top, moved)
    if not leaves:
        return []
    fork = _fork(tree, top, leaves)
    beyond = [joint for joint in _below(tree, fork) if joint.movable]
    if all(is_tool_joint(joint) for joint in beyond):
        movable = [j for j in tree.path(base, fork) or () if j.movable]
        trailing: list[TreeJoint] = []
        while len(movable) > 1 and _named_tool(movable[-1]):
            trailing.insert(0, movable.pop())  # a jaw at the end of a single chain
        if trailing:
            fork = movable[-1].child
            beyond = trailing + beyond
            leaves = [*leaves, fork]  # the tip is not one of the leaves
        arm_joints = tuple(j.name for j in movable)
        body = _rigid_body(tree, fork)
        ranks = {name: tip_name_rank(name) for name in body}
        best = min(ranks.values())
        named = [name for name in body if ranks[name] == best]
        tools = tuple(joint.name for joint in beyond)
        if best < len(TIP_NAMES) and len(named) == 1:
            tip = named[0]
            reason = f"named like a tool frame ({TIP_NAMES[best]}) on the arm's last link"
        elif len(leaves) == 1:
            tip, reason = leaves[0], "the only leaf"
        else:
            tip = fork
            reason = "the deepest link common to every leaf"
        if tools and len(leaves) > 1:
            reason += f"; beyond it a tool of {len(tools)} joint(s), locked"
        return [ArmBranch(tip, reason, arm_joints, tools)]
    arms: list[ArmBranch] = []
    for joint in tree.children[fork]:
        branch = [joint, *_below(tree, joint.child)]
        if any(j.movable and not is_tool_joint(j) for j in branch):
            arms += _arms(tree, base, joint.child, joint.movable)
    return arms


def choose_tip(tree: Tree, base: str | None = None) -> TipChoice:
    """Apply the tip rule (the module docstring) below ``base`` (default: the root).

    Args:
        tree: the description's tree.
        base: the base link; default the root.

    Raises:
        FrameNotFoundError: ``base`` is not a link.
        ChainError: no leaf below ``base`` is reached through a movable joint.
    """
    base = tree.root if base is None else base
    if base not in tree.children:
        raise FrameNotFoundError(base, tree.links, what="link")
    arms = tuple(_arms(tree, base, base))
    if not arms:
        raise ChainError(f"there is no movable joint below {base!r}, so no leaf is a tip")
    return TipChoice(base, arms)


def require_one_arm(choice: TipChoice, what: str) -> ArmBranch:
    """The one arm of ``choice``, or AmbiguousTipError listing the arms.

    Args:
        choice: what :func:`choose_tip` found.
        what: the description, for the message (e.g. ``"URDF arm.urdf"``).

    Raises:
        AmbiguousTipError: several arms; the message lists each arm's tip and its
            number of arm joints, and the error's ``candidates`` hold them.
    """
    if choice.determined:
        return choice.arms[0]
    ordered = sorted(choice.arms, key=lambda arm: (-len(arm.arm_joints), arm.tip))
    listed = ", ".join(f"{arm.tip} ({len(arm.arm_joints)} arm joints)" for arm in ordered)
    raise AmbiguousTipError(
        f"{what}: the tree forks below {choice.base!r} into {len(ordered)} arms; choose one "
        f"with tip= (--tip on the command line) among: {listed}",
        candidates=tuple((arm.tip, len(arm.arm_joints)) for arm in ordered),
    )
