"""Task and extra coordinates (eq. 3, 16): values, Jacobians, references, labels, checks."""

from __future__ import annotations

from pathlib import Path

import analytic_four_link as afl
import numpy as np
import pinocchio as pin
import pytest
from conftest import PANDA_FROM_LINK2, cached_arm

from cartesian_lq import JointPositions, RelativePosition, TaskCoordinates, charts, errors
from cartesian_lq.arm import Arm
from cartesian_lq.coordinates import TASK_KINDS, CoordinateMap, extra_from_spec

HERE = Path(__file__).resolve().parent

SEED = 20240614
RTOL_ANALYTIC = 1e-10
FD_STEP = 1e-6
FD_RTOL = 1e-6


def arm_named(name: str) -> Arm:
    if name == "panda_from_link2":
        return cached_arm("panda", **PANDA_FROM_LINK2)
    return cached_arm(name)


def rel_err(actual, expected) -> float:
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    return float(np.max(np.abs(actual - expected)) / max(1.0, float(np.max(np.abs(expected)))))


def paper_map(reference=None) -> CoordinateMap:
    arm = arm_named("four_link_planar")
    extra = RelativePosition("hand", "link2_end", "xy", reference)
    return CoordinateMap(arm, TaskCoordinates("planar"), [extra])


# ------------------------------------------------------------------ the paper's x1
def test_four_link_coordinates_match_the_analytic_model() -> None:
    coordinates = paper_map()
    assert (coordinates.task_size, coordinates.extra_size, coordinates.size) == (2, 2, 4)
    rng = np.random.default_rng(SEED)
    for _ in range(100):
        q = rng.uniform(-np.pi, np.pi, 4)
        values = coordinates.compute(q)
        expected_x1 = np.concatenate((afl.hand_position(q), afl.hand_relative_to_link2_end(q)))
        for what, actual, expected in (
            ("x1", values.x1, expected_x1),
            ("J_A", values.jacobian, afl.jacobian_q(q)),
        ):
            err = rel_err(actual, expected)
            assert err < RTOL_ANALYTIC, (
                f"{what}: relative error {err:.3e} >= {RTOL_ANALYTIC:g} at q={q!r}\n"
                f"pinocchio={actual!r}\nanalytic={expected!r}"
            )
        position = np.append(afl.hand_position(q), 0.0)
        assert rel_err(values.position, position) < RTOL_ANALYTIC


def test_extra_reference_defaults_to_its_value_at_q_nominal() -> None:
    arm = arm_named("four_link_planar")
    coordinates = paper_map()
    expected = afl.hand_relative_to_link2_end(arm.q_nominal)
    err = rel_err(coordinates.extra_reference, expected)
    assert err < RTOL_ANALYTIC, f"default reference {coordinates.extra_reference} vs {expected}"
    assert not coordinates.extra_reference.flags.writeable
    given = paper_map(reference=(0.1414, 0.0))
    np.testing.assert_array_equal(given.extra_reference, [0.1414, 0.0])


def test_joint_positions_reference_defaults_to_q_nominal() -> None:
    arm = arm_named("panda")
    extra = [
        JointPositions(("panda_joint3", "panda_joint1")),
        JointPositions(("panda_joint7",), [0.5]),
    ]
    coordinates = CoordinateMap(arm, TaskCoordinates("position"), extra)
    expected = [arm.q_nominal[2], arm.q_nominal[0], 0.5]
    np.testing.assert_array_equal(coordinates.extra_reference, expected)


def test_joint_positions_rows() -> None:
    arm = arm_named("panda")
    coordinates = CoordinateMap(
        arm, TaskCoordinates("position"), [JointPositions(("panda_joint3", "panda_joint1"))]
    )
    q = arm.random_configuration(np.random.default_rng(SEED))
    values = coordinates.compute(q)
    np.testing.assert_array_equal(values.x1[3:], q[[2, 0]])
    expected = np.zeros((2, 7))
    expected[0, 2] = expected[1, 0] = 1.0
    np.testing.assert_array_equal(values.jacobian[3:], expected)
    np.testing.assert_array_equal(values.x1[:3], arm.frame_position(q))
    np.testing.assert_array_equal(values.jacobian[:3], arm.frame_jacobian(q)[:3])


# ------------------------------------------------------------ finite differences
@pytest.mark.parametrize("name", ["macro_mini_spatial", "panda", "panda_from_link2"])
def test_relative_position_jacobian_matches_finite_differences(name: str) -> None:
    arm = arm_named(name)
    origin = {"macro_mini_spatial": "mini_base"}.get(name, "panda_link4")
    frame = {"macro_mini_spatial": "tip"}.get(name, "panda_hand_tcp")
    coordinates = CoordinateMap(
        arm, TaskCoordinates("position"), [RelativePosition(frame, origin, "zx")]
    )
    rng = np.random.default_rng([SEED, len(name)])
    for _ in range(6):
        q = arm.random_configuration(rng)
        values = coordinates.compute(q)
        expected_value = (arm.frame_position(q, frame) - arm.frame_position(q, origin))[[2, 0]]
        assert rel_err(values.x1[3:], expected_value) < 1e-12, (values.x1, expected_value)
        columns = []
        for i in range(arm.nv):
            step = np.zeros(arm.nv)
            step[i] = FD_STEP
            plus = coordinates.compute(pin.integrate(arm.model, q, step)).x1
            minus = coordinates.compute(pin.integrate(arm.model, q, -step)).x1
            columns.append((plus - minus) / (2 * FD_STEP))
        err = rel_err(values.jacobian, np.column_stack(columns))
        assert err < FD_RTOL, f"{name}: J_A vs finite differences {err:.3e} >= {FD_RTOL:g}"


@pytest.mark.parametrize("chart", ["zyz", "rpy"])
def test_pose_task_matches_arm_pose(chart: str) -> None:
    arm = arm_named("panda_from_link2")
    coordinates = CoordinateMap(arm, TaskCoordinates("pose", "panda_link7"))
    q = arm.q_nominal
    values = coordinates.compute(q, chart)
    np.testing.assert_array_equal(values.x1, arm.pose(q, "panda_link7", chart))
    np.testing.assert_allclose(
        values.jacobian, arm.pose_jacobian(q, "panda_link7", chart), rtol=0, atol=1e-14
    )
    np.testing.assert_array_equal(values.rotation, arm.frame_rotation(q, "panda_link7"))
    assert values.chart == chart
    np.testing.assert_array_equal(coordinates.angle_mask, [False] * 3 + [True] * 3)
    rebuilt = charts.rotation_from_angles(values.x1[3:], chart)
    assert np.max(np.abs(rebuilt - values.rotation)) < 1e-12


# ------------------------------------------------------------------ labels, kinds
def test_labels() -> None:
    assert paper_map().labels() == [
        "x",
        "y",
        "hand - link2_end (xy)[0]",
        "hand - link2_end (xy)[1]",
    ]
    arm = arm_named("panda")
    coordinates = CoordinateMap(arm, TaskCoordinates("pose"), [JointPositions(["panda_joint3"])])
    assert coordinates.labels() == ["x", "y", "z", "a1", "a2", "a3", "q[panda_joint3][0]"]
    assert not coordinates.angle_mask[6]


@pytest.mark.parametrize(("kind", "size"), [("pose", 6), ("position", 3), ("planar", 2)])
def test_task_kinds(kind: str, size: int) -> None:
    task = TaskCoordinates(kind)
    assert task.size == size == len(TASK_KINDS[kind])
    assert task.has_orientation == (kind == "pose")


def test_extra_from_spec() -> None:
    relative = extra_from_spec({"kind": "relative_position", "frame": "a", "origin": "b"})
    assert relative == RelativePosition("a", "b", "xyz")
    joints = extra_from_spec({"kind": "joint_positions", "joints": ["j1"], "reference": [0.1]})
    assert joints == JointPositions(("j1",))
    np.testing.assert_array_equal(joints.reference, [0.1])
    with pytest.raises(errors.ParameterError, match="'spline'"):
        extra_from_spec({"kind": "spline"})


def test_reference_is_a_read_only_copy() -> None:
    for make in (
        lambda r: RelativePosition("hand", "link2_end", "xy", r),
        lambda r: JointPositions(("joint1", "joint2"), r),
    ):
        reference = np.array([0.1, 0.2])
        extra = make(reference)
        reference[0] = 9.0
        assert reference.flags.writeable
        assert extra.reference[0] == 0.1, extra.reference
        with pytest.raises(ValueError):
            extra.reference[1] = 0.0


# ----------------------------------------------------------------------- bad input
@pytest.mark.parametrize("axes", ["", "xq", "xx", "X", "xyzx"])
def test_bad_axes(axes: str) -> None:
    with pytest.raises(errors.ParameterError, match="axes") as info:
        RelativePosition("hand", "link2_end", axes)
    assert isinstance(info.value, ValueError)


def test_bad_coordinates() -> None:
    with pytest.raises(errors.ParameterError, match="'orientation'"):
        TaskCoordinates("orientation")
    with pytest.raises(errors.ParameterError, match="at least one joint"):
        JointPositions(())
    with pytest.raises(errors.ShapeError, match=r"\(2,\)"):
        RelativePosition("hand", "link2_end", "xy", [0.1, 0.2, 0.3])
    with pytest.raises(errors.NonFiniteError):
        JointPositions(("joint1",), [np.nan])
    arm = arm_named("four_link_planar")
    with pytest.raises(errors.FrameNotFoundError, match="link2_end"):
        CoordinateMap(arm, TaskCoordinates("planar"), [RelativePosition("hand", "link_2", "xy")])
    with pytest.raises(errors.FrameNotFoundError, match="joint4"):
        CoordinateMap(arm, TaskCoordinates("planar"), [JointPositions(("joint5",))])
    with pytest.raises(errors.FrameNotFoundError, match="hand"):
        CoordinateMap(arm, TaskCoordinates("planar", "hnad"))
    coordinates = paper_map()
    with pytest.raises(errors.ShapeError):
        coordinates.compute(np.zeros(3))
    with pytest.raises(errors.NonFiniteError):
        coordinates.compute(np.array([0.0, np.inf, 0.0, 0.0]))
    pose = CoordinateMap(arm_named("panda"), TaskCoordinates("pose"))
    with pytest.raises(errors.ChartError):
        pose.compute(arm_named("panda").q_nominal, "euler")
