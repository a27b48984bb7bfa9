"""URDF reading and reduction to one serial chain (cartesian_lq.loading, load_arm on files).

Every URDF here is a small string written into ``tmp_path``: a tree with two arms on one
base, a mimic joint, continuous joints, a floating joint, malformed files.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import write_urdf_text

import cartesian_lq
from cartesian_lq import errors, load_arm
from cartesian_lq.loading import (
    CONTINUOUS_RANGE_RAD,
    TIP_NAMES,
    default_tip,
    example_robot_data_dir,
    load_chain,
    read_srdf_state,
    read_urdf,
    resolve_package_uri,
    srdf_files,
)

SEED = 20240611
ATOL_PLACEMENT = 1e-12


# ------------------------------------------------------------------------- URDF strings
def link(name: str, mass: float = 1.0) -> str:
    return (
        f'<link name="{name}"><inertial><origin xyz="0.1 0 0.05"/><mass value="{mass}"/>'
        '<inertia ixx="0.01" iyy="0.02" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial></link>'
    )


def joint(
    name: str,
    parent: str,
    child: str,
    kind: str = "revolute",
    *,
    xyz: str = "0 0 0.2",
    axis: str = "0 0 1",
    limit: str | None = None,
    extra: str = "",
) -> str:
    if limit is None:
        limit = (
            '<limit lower="-1.5" upper="1.5" effort="10" velocity="2"/>'
            if kind in ("revolute", "prismatic")
            else ""
        )
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="0.1 -0.2 0.3"/><axis xyz="{axis}"/>{limit}{extra}</joint>'
    )


def robot(name: str, *parts: str) -> str:
    return f'<?xml version="1.0"?>\n<robot name="{name}">' + "".join(parts) + "</robot>"


write = write_urdf_text


TWO_ARMS = robot(
    "two_arms",
    *(link(n) for n in ("base", "l1", "l2", "l_tool", "r1", "r2")),
    joint("lj1", "base", "l1"),
    joint("lj2", "l1", "l2", axis="0 1 0"),
    joint("l_fixed", "l2", "l_tool", "fixed", xyz="0.3 0 0"),
    joint("rj1", "base", "r1", xyz="0.4 0 0.1"),
    joint("rj2", "r1", "r2", axis="0 1 0"),
)
"""A tree: two 2-DoF arms on one base; the left one ends in a fixed tool link."""


@pytest.fixture
def two_arms(tmp_path: Path) -> Path:
    return write(tmp_path, "two_arms", TWO_ARMS)


def full_model(path: Path) -> pin.Model:
    return pin.buildModelFromUrdf(str(path))


def full_configuration(model: pin.Model, values: dict[str, float]) -> np.ndarray:
    q = pin.neutral(model)
    for name, value in values.items():
        q[model.joints[model.getJointId(name)].idx_q] = value
    return q


def assert_placement_close(actual: pin.SE3, expected: pin.SE3, what: str) -> None:
    err = float(np.max(np.abs(actual.homogeneous - expected.homogeneous)))
    assert err < ATOL_PLACEMENT, (
        f"{what}: max |difference| {err:.3e} >= {ATOL_PLACEMENT:g}\n"
        f"actual=\n{actual.homogeneous}\nexpected=\n{expected.homogeneous}"
    )


# ----------------------------------------------------------------------------- trees
def test_tree_gives_the_chain_to_the_chosen_tip(two_arms: Path) -> None:
    left = load_arm(two_arms, tip="l_tool")
    assert left.joint_names == ("lj1", "lj2"), left.joint_names
    assert (left.nq, left.nv) == (2, 2)
    assert (left.base, left.tip) == ("base", "l_tool")
    assert left.locked_joints == {"rj1": 0.0, "rj2": 0.0}, left.locked_joints
    right = load_arm(two_arms, tip="r2")
    assert right.joint_names == ("rj1", "rj2"), right.joint_names
    assert right.locked_joints == {"lj1": 0.0, "lj2": 0.0}, right.locked_joints


def test_tree_chain_kinematics_match_the_full_model(two_arms: Path) -> None:
    arm = load_arm(two_arms, tip="l_tool")
    model = full_model(two_arms)
    data = model.createData()
    rng = np.random.default_rng(SEED)
    for _ in range(10):
        q = rng.uniform(-1.5, 1.5, 2)
        q_full = full_configuration(model, {"lj1": q[0], "lj2": q[1]})
        pin.framesForwardKinematics(model, data, q_full)
        for frame in ("l1", "l2", "l_tool", "r1", "r2"):
            expected = data.oMf[model.getFrameId(frame)]
            assert_placement_close(arm.frame_placement(q, frame), expected, f"{frame} at {q}")


def test_locked_joint_values_are_honoured(two_arms: Path) -> None:
    locked = {"rj1": 0.5, "rj2": -0.7}
    arm = load_arm(two_arms, tip="l_tool", locked_joints=locked)
    at_zero = load_arm(two_arms, tip="l_tool")
    assert arm.locked_joints == locked, arm.locked_joints
    model = full_model(two_arms)
    data = model.createData()
    q = np.array([0.3, -0.4])
    q_full = full_configuration(model, {**locked, "lj1": 0.3, "lj2": -0.4})
    pin.framesForwardKinematics(model, data, q_full)
    for frame in ("r1", "r2", "l_tool"):
        expected = data.oMf[model.getFrameId(frame)]
        assert_placement_close(arm.frame_placement(q, frame), expected, f"{frame} locked")

    def change(frame: str) -> float:
        a = arm.frame_placement(q, frame).homogeneous
        b = at_zero.frame_placement(q, frame).homogeneous
        return float(np.max(np.abs(a - b)))

    assert change("r2") > 0.1, f"locking rj1, rj2 away from zero must move r2 ({change('r2')})"
    same = change("l_tool")
    assert same < ATOL_PLACEMENT, f"the locked arm must not move the tool ({same:.3e})"


def test_joint_of_the_chain_can_be_locked(two_arms: Path) -> None:
    arm = load_arm(two_arms, tip="l_tool", locked_joints={"lj2": 0.25})
    assert arm.joint_names == ("lj1",)
    assert arm.locked_joints["lj2"] == 0.25


def test_locked_joint_defaults_to_zero_clipped_into_its_limits(tmp_path: Path) -> None:
    text = robot(
        "offset_limits",
        link("base"),
        link("a"),
        link("b"),
        link("c"),
        joint("j1", "base", "a"),
        joint("j2", "base", "b", limit='<limit lower="0.2" upper="1" effort="1" velocity="1"/>'),
        joint("j3", "base", "c", limit='<limit lower="-1" upper="-0.3" effort="1" velocity="1"/>'),
    )
    arm = load_arm(write(tmp_path, "offset_limits", text), tip="a")
    assert arm.locked_joints == {"j2": 0.2, "j3": -0.3}, arm.locked_joints


def test_several_leaves_without_tip_lists_them(two_arms: Path) -> None:
    with pytest.raises(errors.AmbiguousTipError) as info:
        load_arm(two_arms)
    message = str(info.value)
    assert "l_tool" in message and "r2" in message, message
    assert isinstance(info.value, ValueError)


def test_single_leaf_is_the_default_tip(tmp_path: Path) -> None:
    text = robot(
        "serial",
        *(link(n) for n in ("base", "a", "b")),
        joint("j1", "base", "a"),
        joint("j2", "a", "b", axis="0 1 0"),
    )
    arm = load_arm(write(tmp_path, "serial", text))
    assert (arm.base, arm.tip, arm.joint_names) == ("base", "b", ("j1", "j2"))
    assert arm.name == "serial"


def test_mimic_joints_are_locked(tmp_path: Path) -> None:
    text = robot(
        "mimic",
        *(link(n) for n in ("base", "a", "b", "c")),
        joint("j1", "base", "a"),
        joint("j2", "a", "b", axis="0 1 0"),
        joint("j3", "b", "c", extra='<mimic joint="j2" multiplier="2" offset="0.1"/>'),
    )
    arm = load_arm(write(tmp_path, "mimic", text))
    assert arm.joint_names == ("j1", "j2"), arm.joint_names
    assert arm.locked_joints == {"j3": 0.0}, arm.locked_joints
    assert arm.nv == 2


# ------------------------------------------------------------------ continuous joints
def test_continuous_joints_become_revolute_with_their_limits(tmp_path: Path) -> None:
    text = robot(
        "continuous",
        *(link(n) for n in ("base", "a", "b", "c")),
        joint("c1", "base", "a", "continuous"),  # no <limit> at all
        joint(
            "c2",
            "a",
            "b",
            "continuous",
            axis="0 1 0",
            limit='<limit effort="5" velocity="3"/>',
        ),
        joint(
            "c3",
            "b",
            "c",
            "continuous",
            limit='<limit lower="-2" upper="2.5" effort="7" velocity="4"/>',
        ),
    )
    arm = load_arm(write(tmp_path, "continuous", text))
    assert (arm.nq, arm.nv) == (3, 3), (arm.nq, arm.nv)
    for index in range(1, arm.model.njoints):
        assert arm.model.joints[index].nq == 1, arm.model.joints[index].shortname()
    span = CONTINUOUS_RANGE_RAD
    np.testing.assert_array_equal(arm.lower_limits, [-span, -span, -2.0])
    np.testing.assert_array_equal(arm.upper_limits, [span, span, 2.5])
    np.testing.assert_array_equal(arm.effort_limits, [np.inf, 5.0, 7.0])
    np.testing.assert_array_equal(arm.velocity_limits, [np.inf, 3.0, 4.0])
    assert arm.mass_matrix(arm.q_nominal).shape == (3, 3)


# ------------------------------------------------------------------ floating joints
def test_floating_joint_on_the_chain_is_a_chain_error(tmp_path: Path) -> None:
    text = robot(
        "floating",
        *(link(n) for n in ("world", "base", "a")),
        joint("free", "world", "base", "floating"),
        joint("j1", "base", "a"),
    )
    with pytest.raises(errors.ChainError, match=r"free.*floating"):
        load_arm(write(tmp_path, "floating", text))


def test_floating_joint_above_the_base_is_locked(tmp_path: Path) -> None:
    text = robot(
        "floating",
        *(link(n) for n in ("world", "base", "a")),
        joint("free", "world", "base", "floating"),
        joint("j1", "base", "a"),
    )
    arm = load_arm(write(tmp_path, "floating", text), base="base")
    assert arm.joint_names == ("j1",)
    assert (arm.nq, arm.nv) == (1, 1)


# ----------------------------------------------------------------------------- errors
def test_missing_file(tmp_path: Path) -> None:
    missing = tmp_path / "missing.urdf"
    for call in (lambda: load_arm(missing), lambda: load_arm(str(missing))):
        with pytest.raises(errors.URDFNotFoundError, match=r"missing\.urdf") as info:
            call()
        assert isinstance(info.value, FileNotFoundError)
        assert isinstance(info.value, cartesian_lq.CartesianLQError)
    with pytest.raises(errors.URDFNotFoundError):
        load_chain(missing)
    with pytest.raises(errors.URDFNotFoundError):
        load_chain(tmp_path)  # a folder is not a URDF file


@pytest.mark.parametrize(
    "text",
    [
        '<robot name="cut"><link name="a"></robot',  # truncated tag
        "<robot name='x'><link name='a'/><link name='b'/>",  # no closing tag
        "not xml at all",
        "",
        '<robot name="empty"></robot>',  # well formed, no links
    ],
    ids=["truncated", "unclosed", "text", "empty", "no-links"],
)
def test_malformed_urdf(tmp_path: Path, text: str) -> None:
    with pytest.raises(errors.URDFError) as info:
        load_arm(write(tmp_path, "bad", text))
    assert isinstance(info.value, ValueError)
    assert "bad.urdf" in str(info.value), str(info.value)


def test_unknown_tip_and_base_list_the_links(two_arms: Path) -> None:
    for kwargs in ({"tip": "nope"}, {"tip": "r2", "base": "nope"}):
        with pytest.raises(errors.FrameNotFoundError) as info:
            load_arm(two_arms, **kwargs)
        message = str(info.value)
        assert "'nope'" in message and "l_tool" in message and "r1" in message, message
        assert info.value.name == "nope"
        assert "r2" in info.value.available
        assert isinstance(info.value, LookupError)


@pytest.mark.parametrize(("base", "tip"), [("l1", "r2"), ("l2", "l1"), ("l_tool", "l_tool")])
def test_base_not_above_tip(two_arms: Path, base: str, tip: str) -> None:
    with pytest.raises(errors.ChainError) as info:
        load_arm(two_arms, base=base, tip=tip)
    assert base in str(info.value) and tip in str(info.value), str(info.value)
    assert isinstance(info.value, ValueError)


def test_chain_without_movable_joint(tmp_path: Path) -> None:
    text = robot("rigid", link("base"), link("a"), joint("weld", "base", "a", "fixed"))
    with pytest.raises(errors.ChainError, match="no movable joint"):
        load_arm(write(tmp_path, "rigid", text))


def test_unknown_locked_joint_lists_the_joints(two_arms: Path) -> None:
    with pytest.raises(errors.FrameNotFoundError) as info:
        load_arm(two_arms, tip="r2", locked_joints={"elbow": 0.1})
    message = str(info.value)
    assert "'elbow'" in message and "lj1" in message and "rj2" in message, message


@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_non_finite_locked_value(two_arms: Path, value: float) -> None:
    with pytest.raises(errors.NonFiniteError, match="lj1"):
        load_arm(two_arms, tip="r2", locked_joints={"lj1": value})


def test_unknown_catalog_name() -> None:
    with pytest.raises(errors.UnknownRobotError) as info:
        load_arm("not_a_robot")
    message = str(info.value)
    assert "not_a_robot" in message and "panda" in message and "ur5" in message, message
    assert isinstance(info.value, LookupError)


@pytest.mark.parametrize(
    ("error", "builtin"),
    [
        (errors.URDFNotFoundError, FileNotFoundError),
        (errors.URDFError, ValueError),
        (errors.UnknownRobotError, LookupError),
        (errors.FrameNotFoundError, LookupError),
        (errors.AmbiguousTipError, ValueError),
        (errors.ChainError, ValueError),
        (errors.ShapeError, ValueError),
        (errors.NonFiniteError, ValueError),
        (errors.ParameterError, ValueError),
        (errors.ChartError, ValueError),
        (errors.DescriptionFormatError, ValueError),
        (errors.XacroError, ValueError),
        (errors.PackageNotFoundError, FileNotFoundError),
        (errors.MJCFError, ValueError),
        (errors.CoupledJointsError, ValueError),
    ],
)
def test_error_classes_derive_from_base_and_builtin(error: type, builtin: type) -> None:
    assert issubclass(error, cartesian_lq.CartesianLQError)
    assert issubclass(error, builtin)
    assert getattr(cartesian_lq, error.__name__) is error


def test_frame_not_found_error_message() -> None:
    error = errors.FrameNotFoundError("hnad", ["hand", "base", "hand"], what="link")
    assert str(error) == "unknown link 'hnad'; the links that exist are: base, hand"
    assert error.available == ["base", "hand"]


# ---------------------------------------------------------------- package:// URIs
def test_package_uris_resolve_against_package_dirs(tmp_path: Path) -> None:
    mesh = tmp_path / "my_robot" / "meshes" / "link.stl"
    mesh.parent.mkdir(parents=True)
    mesh.write_text("solid x\nendsolid x\n")
    uri = "package://my_robot/meshes/link.stl"
    assert resolve_package_uri(uri, [str(tmp_path)]) == mesh
    assert resolve_package_uri(uri, [str(tmp_path / "my_robot")]) == mesh
    assert resolve_package_uri(uri, [str(tmp_path / "elsewhere")]) is None
    assert resolve_package_uri(f"file://{mesh}", []) == mesh
    assert resolve_package_uri(str(tmp_path / "none.stl"), []) is None


def test_example_robot_data_is_searched() -> None:
    folder = example_robot_data_dir()
    assert (folder / "robots" / "panda_description").is_dir(), folder
    arm = load_arm("panda")
    assert str(folder.parent) in arm.package_dirs, arm.package_dirs


def test_undeclared_namespace_prefix_is_tolerated(tmp_path: Path) -> None:
    # yourdfpy strips elements with an undeclared prefix (xacro leftovers); keep that.
    text = robot(
        "leftover",
        '<xacro:property name="unused" value="1"/>',
        link("base"),
        link("a"),
        joint("j1", "base", "a"),
    )
    arm = load_arm(write(tmp_path, "leftover", text))
    assert arm.joint_names == ("j1",)


# --------------------------------------------------------------- the default tip
def plain_link(name: str) -> str:
    return f'<link name="{name}"/>'


def ur_like(*leaves: str) -> str:
    """A 2-joint arm on ``base_link``, ``base`` hung off the root by a fixed joint, and
    the ``leaves`` fixed to the last link."""
    return robot(
        "ur_like",
        *(link(n) for n in ("base_link", "l1", "l2")),
        *(plain_link(n) for n in ("base", *leaves)),
        joint("j1", "base_link", "l1"),
        joint("j2", "l1", "l2", axis="0 1 0"),
        joint("base_link-base", "base_link", "base", "fixed"),
        *(joint(f"l2-{name}", "l2", name, "fixed") for name in leaves),
    )


def test_leaf_through_no_movable_joint_is_no_tip(tmp_path: Path) -> None:
    arm = load_arm(write(tmp_path, "ur_like", ur_like("tool0")))
    assert (arm.base, arm.tip, arm.joint_names) == ("base_link", "tool0", ("j1", "j2")), arm


def test_conventional_names_break_the_tie_on_the_last_link(tmp_path: Path) -> None:
    cases = (
        (("ee_link", "tool0", "flange"), "tool0"),
        (("ee_link", "flange", "camera"), "flange"),
        (("camera", "ee_link"), "ee_link"),
        (("camera", "robot_tool0"), "robot_tool0"),
    )
    for index, (leaves, expected) in enumerate(cases):
        arm = load_arm(write(tmp_path, f"ur_like_{index}", ur_like(*leaves)))
        assert arm.tip == expected, (leaves, arm.tip)
    assert TIP_NAMES[0] == "tool0"


def test_unconventional_frames_on_the_last_link_make_it_the_tip(tmp_path: Path) -> None:
    """Frames fixed to the last link determine the arm: the tip is the deepest link
    common to every leaf, the last link itself, when none is named like a tool."""
    arm = load_arm(write(tmp_path, "camera_probe", ur_like("camera", "probe")))
    assert (arm.tip, arm.joint_names) == ("l2", ("j1", "j2")), arm
    assert arm.chain.tip_reason == "the deepest link common to every leaf", arm.chain
    assert arm.chain.tool_joints == () and arm.locked_joints == {}, arm.chain


def test_a_fork_before_the_last_arm_joint_is_asked_for(tmp_path: Path) -> None:
    """Two branches of arm joints (three and one) are two arms, whatever their lengths."""
    text = robot(
        "longer",
        *(link(n) for n in ("base", "a1", "a2", "a3", "b1")),
        joint("ja1", "base", "a1"),
        joint("ja2", "a1", "a2", axis="0 1 0"),
        joint("ja3", "a2", "a3", axis="0 1 0"),
        joint("jb1", "base", "b1", xyz="0.3 0 0"),
    )
    with pytest.raises(errors.AmbiguousTipError) as info:
        load_arm(write(tmp_path, "longer", text))
    message = str(info.value)
    assert "a3 (3 arm joints), b1 (1 arm joints)" in message and "\n" not in message, message
    assert info.value.candidates == (("a3", 3), ("b1", 1)), info.value.candidates
    arm = load_arm(write(tmp_path, "longer", text), tip="a3")
    assert (arm.tip, arm.joint_names, arm.locked_joints) == (
        "a3",
        ("ja1", "ja2", "ja3"),
        {"jb1": 0.0},
    )


def test_two_chains_list_their_joint_counts(two_arms: Path) -> None:
    with pytest.raises(errors.AmbiguousTipError) as info:
        load_arm(two_arms)
    message = str(info.value)
    assert "l_tool (2 arm joints)" in message and "r2 (2 arm joints)" in message
    assert "\n" not in message and "tip=" in message, message


def test_default_tip_below_a_given_base(two_arms: Path) -> None:
    urdf = read_urdf(two_arms)
    assert default_tip(urdf, two_arms, base="r1") == "r2"
    arm = load_arm(two_arms, base="l1")
    assert (arm.base, arm.tip, arm.joint_names) == ("l1", "l_tool", ("lj2",)), arm


# ------------------------------------------------------------------ frame lookup
def test_a_name_shared_by_a_joint_and_a_link_means_the_link(tmp_path: Path) -> None:
    text = robot(
        "clash",
        *(link(n) for n in ("base", "a", "b")),
        plain_link("tool"),
        joint("a", "base", "a"),  # a movable joint named like its child
        joint("j2", "a", "b", axis="0 1 0"),
        joint("tool", "b", "tool", "fixed", xyz="0.1 0 0"),  # a fixed one too
    )
    path = write(tmp_path, "clash", text)
    arm = load_arm(path, tip="tool")
    assert arm.joint_names == ("a", "j2"), arm.joint_names
    for name in ("tool", "a"):
        frame = arm.model.frames[arm.frame_id(name)]
        assert (frame.name, frame.type) == (name, pin.FrameType.BODY), frame
    assert arm.frame_id(None) == arm.frame_id("tool")
    q = np.array([0.3, -0.2])
    model = full_model(path)
    data = model.createData()
    pin.framesForwardKinematics(model, data, full_configuration(model, {"a": 0.3, "j2": -0.2}))
    expected = data.oMf[model.getFrameId("tool", pin.FrameType.BODY)]
    assert_placement_close(arm.frame_placement(q), expected, "tool")
    with pytest.raises(errors.FrameNotFoundError, match="unknown frame 'nowhere'"):
        arm.frame_id("nowhere")


def test_an_operational_frame_name_is_found_where_no_link_has_it(tmp_path: Path) -> None:
    arm = load_arm(write(tmp_path, "two_arms", TWO_ARMS), tip="l_tool")
    frame = arm.model.frames[arm.frame_id("lj2")]  # a joint's frame: no link of that name
    assert (frame.name, frame.type) == ("lj2", pin.FrameType.JOINT), frame


def test_srdf_state_is_read_from_the_preferred_usable_group_state(tmp_path: Path) -> None:
    urdf = tmp_path / "urdf" / "arm.urdf"
    urdf.parent.mkdir()
    urdf.write_text("<robot name='arm'/>")
    (tmp_path / "srdf").mkdir()
    state = '<group_state name="{}" group="arm"><joint name="{}" value="{}"/></group_state>'
    (tmp_path / "srdf" / "arm.srdf").write_text(
        "<robot name='arm'>"
        + state.format("first", "j1", 0.5)
        + state.format("home", "j1", 9.0)  # outside the limits even shifted by 2 pi: unusable
        + state.format("ready", "j1", 2 * math.pi - 0.25)  # inside once shifted by -2 pi
        + state.format("zero", "other", 0.0)  # names no joint of the chain
        + "</robot>"
    )
    (tmp_path / "srdf" / "broken.srdf").write_text("<robot")
    assert srdf_files(urdf) == [tmp_path / "srdf" / "arm.srdf", tmp_path / "srdf" / "broken.srdf"]
    positions, label = read_srdf_state(urdf, ["j1", "j2"], [-1.0, -1.0], [1.0, 1.0])
    assert label == "arm.srdf:ready" and positions == pytest.approx({"j1": -0.25})
    assert read_srdf_state(urdf, ["j2"], [-1.0], [1.0]) is None


# --------------------------------------------------------- example-robot-data arms
DETERMINED_ERD_ARMS = {
    "panda": "panda_hand_tcp",
    "ur3": "tool0",
    "ur5": "tool0",
    "ur10": "tool0",
    "kinova": "j2s6s200_end_effector",
    "xarm7": "link_eef",
    "z1": "link06",
    "so100": "gripper",
    "so101": "gripper_link",
    "anymal_kinova": "j2s6s200_end_effector",
    "b1_z1": "link06",
    "hextilt_arm": "flying_arm_5__gripper",
}
"""The example-robot-data arms whose tip the rule determines from their base, and the tip
it chooses; every other arm of the table is one of several arms (or an arm and a head)."""


def test_the_tip_rule_on_every_example_robot_data_arm() -> None:
    """From each table arm's base, the rule gives the hand-picked chain (the same joints)
    where one arm hangs below the base, and asks otherwise, listing two or more arms."""
    import warnings

    from cartesian_lq.apps import example_robot_data

    asked = []
    for entry in example_robot_data.entries():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            given = example_robot_data.load(entry)
            if entry.name not in DETERMINED_ERD_ARMS:
                with pytest.raises(errors.AmbiguousTipError) as info:
                    load_arm(entry.urdf_path(), base=entry.base)
                assert len(info.value.candidates) >= 2, (entry.name, info.value.candidates)
                asked.append(entry.name)
                continue
            chosen = load_arm(entry.urdf_path(), base=entry.base)
        assert chosen.tip == DETERMINED_ERD_ARMS[entry.name], (entry.name, chosen.tip)
        assert chosen.joint_names == given.joint_names, (entry.name, chosen.joint_names)
    assert len(asked) == len(example_robot_data.entries()) - len(DETERMINED_ERD_ARMS), asked
