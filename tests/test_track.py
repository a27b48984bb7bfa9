"""run_track (cartesian_lq.apps.track) and its defaults (cartesian_lq.defaults).

Every catalog arm, every trajectory, arms outside the catalog.

Error bounds of the short runs (default weights, default 2 s period and 5 %-of-reach
size, dt = 2 ms, the whole run including the T/4 fade-in):

* ``planar`` and ``position`` coordinates: max tip position error < 0.5 mm
  (measured 0.03-0.07 mm on the circle);
* ``pose``: max position error < 0.5 mm (measured 0.02-0.21 mm) and max orientation
  error < 5 mrad (measured 0.02-1.6 mrad);
* torques: no sample saturated and every peak below half its effort limit
  (measured at most 27 %, mostly gravity).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from cartesian_lq import (
    CATALOG,
    CartesianLQController,
    FrameNotFoundError,
    JointPositions,
    ParameterError,
    RelativePosition,
    ShapeError,
    UnknownRobotError,
    URDFNotFoundError,
    defaults,
    load_arm,
)
from cartesian_lq.apps.track import run_track
from cartesian_lq.coordinates import CoordinateMap, TaskCoordinates
from cartesian_lq.defaults import (
    DEFAULT_PERIOD,
    LIMIT_MARGIN,
    SPEED_FRACTION,
    TORQUE_FRACTION,
    TRAJECTORIES,
    arm_reach,
    default_coordinates,
    default_extra,
    default_period,
    default_weights,
    joint_speed_ratio,
    make_trajectory,
    srdf_state,
    start_configuration,
    task_conditioning,
    trajectory_plane,
)
from cartesian_lq.loading import example_robot_data_dir

DT = 2e-3
DURATION = 1.0  # the 0.5 s fade-in, then 0.5 s at full speed
POSITION_BOUND_MM = 0.5
ORIENTATION_BOUND_RAD = 5e-3
TORQUE_BOUND = 0.5  # fraction of the effort limit
WELL_CONDITIONED = 0.05  # inverse condition number of the scaled task Jacobian

SUMMARY_KEYS = {
    "arm",
    "coordinates",
    "trajectory",
    "size",
    "period",
    "dt",
    "riccati",
    "feedforward",
    "max_position_error_mm",
    "rms_position_error_mm",
    "max_orientation_error_rad",
    "peak_torque_Nm",
    "saturated_fraction",
    "all_finite",
    "step_time_us_median",
}


def _check_tracking(run, label: str) -> None:
    s = run.summary
    assert s["all_finite"], f"{label}: the run diverged"
    assert s["max_position_error_mm"] < POSITION_BOUND_MM, (
        f"{label}: max position error {s['max_position_error_mm']:.4f} mm, "
        f"bound {POSITION_BOUND_MM} mm"
    )
    if s["coordinates"] == "pose":
        assert s["max_orientation_error_rad"] < ORIENTATION_BOUND_RAD, (
            f"{label}: max orientation error {s['max_orientation_error_rad']:.2e} rad, "
            f"bound {ORIENTATION_BOUND_RAD} rad"
        )
    else:
        assert s["max_orientation_error_rad"] is None
    assert s["saturated_fraction"] == 0.0, f"{label}: saturated {s['saturated_fraction']}"
    peak = np.asarray(s["peak_torque_Nm"])
    limit = np.asarray(run.arm.effort_limits)
    assert np.all(peak < TORQUE_BOUND * limit), (
        f"{label}: peak torques {peak} N m, limits {limit} N m, bound {TORQUE_BOUND} x limit"
    )


# --------------------------------------------------------------------------------------
# Every catalog arm
# --------------------------------------------------------------------------------------


SPEED_LIMITED = {"kinova"}
"""Arms whose circle at the 2 s period asks a joint for more than half its URDF speed
limit (the Kinova's base joint: 2.2 x its 0.63 rad/s), so that the default period is
longer (:func:`~cartesian_lq.defaults.default_period`)."""


@pytest.mark.parametrize("name", list(CATALOG))
def test_every_catalog_arm_tracks_the_default_circle(name):
    run = run_track(name, duration=DURATION, dt=DT)
    assert run.summary["limits"] == "all"
    assert (run.summary["period"] > DEFAULT_PERIOD) == (name in SPEED_LIMITED)
    assert run.result.metrics()["peak_speed_ratio"] <= SPEED_FRACTION + 0.05
    _check_tracking(run, name)
    s = run.summary
    assert SUMMARY_KEYS <= set(s), f"missing keys {SUMMARY_KEYS - set(s)}"
    json.dumps(s)  # JSON-ready
    assert s["arm"] == name
    assert s["coordinates"] == CATALOG[name].coordinates
    np.testing.assert_allclose(run.q0, CATALOG[name].q_nominal, atol=1e-12)
    assert run.controller.coordinates.size == run.arm.nv, "dim(x1A) must equal nv"
    # It starts at rest on its reference: zero error at t = 0 (up to the paper's
    # rounding of the four-link arm's r~1 = 0.1414 m for 0.1 sqrt(2) = 0.141421 m).
    np.testing.assert_allclose(run.result.coordinate_error[0], 0.0, atol=3e-5)
    p = run.controller.coordinates.task_size
    np.testing.assert_allclose(run.result.coordinate_error[0, :p], 0.0, atol=1e-12)


def test_the_speed_ratio_predicts_the_closed_loop_s_and_sets_the_default_period():
    """joint_speed_ratio (a kinematic preimage) against the clipped closed loop at 2 s.

    The clipped loop (``limits="torque"``) follows the circle at whatever joint speed it
    needs; its measured peak speed ratio over one fade-in and turn must match the
    prediction to 5 %. The default period stretches the circle to half the limit.
    """
    arm = load_arm("kinova")
    task = default_coordinates(arm)
    q0 = start_configuration(arm, task)
    reference = make_trajectory("circle", arm, q0, task, period=DEFAULT_PERIOD)
    span = 1.25 * DEFAULT_PERIOD
    predicted = joint_speed_ratio(arm, q0, reference, task, span)
    clipped = run_track(
        arm, period=DEFAULT_PERIOD, duration=span, dt=DT, weights="bryson", limits="torque"
    )
    measured = clipped.result.metrics()["peak_speed_ratio"]
    assert predicted == pytest.approx(measured, rel=0.05), (predicted, measured)
    assert predicted > 1.5  # the 2 s circle is beyond the Kinova's speed limits
    period = default_period("circle", arm, q0, task)
    assert period == pytest.approx(DEFAULT_PERIOD * predicted / SPEED_FRACTION, rel=1e-12)
    slower = make_trajectory("circle", arm, q0, task, period=period)
    stretched = joint_speed_ratio(arm, q0, slower, task, 1.25 * period)
    assert stretched == pytest.approx(SPEED_FRACTION, rel=0.01)  # speeds fall as 1/period
    np.testing.assert_array_equal(  # make_trajectory's default period is that one
        make_trajectory("circle", arm, q0, task).window(0.0, period / 6, 6).positions,
        slower.window(0.0, period / 6, 6).positions,
    )
    panda = load_arm("panda")
    assert default_period("circle", panda, panda.q_nominal) == DEFAULT_PERIOD


def test_catalog_extra_coordinates_are_the_catalogs():
    spatial = load_arm("macro_mini_spatial")
    (block,) = default_extra(spatial, "position")
    assert isinstance(block, RelativePosition)
    assert (block.frame, block.origin, block.axes) == ("tip", "mini_base", "xyz")
    planar = load_arm("four_link_planar")
    (block,) = default_extra(planar, "planar")
    assert (block.frame, block.origin, block.axes) == ("hand", "link2_end", "xy")
    np.testing.assert_allclose(block.reference, [0.1414, 0.0])


def test_a_catalog_arm_without_extra_coordinates_gets_the_rules():
    # the Panda's entry names none: at q_nominal, of its seven joints, holding joint 1
    # leaves the other six columns of the tool Jacobian best conditioned (inverse
    # condition 0.114; joint 3: 0.108, joint 5: 0.105, joint 7: 0.087, the pitch
    # joints 2, 4, 6 singular)
    panda = load_arm("panda")
    task = TaskCoordinates("pose", panda.tip)
    J = defaults._task_jacobian(panda, np.asarray(panda.q_nominal), task, arm_reach(panda))
    singular = [np.linalg.svd(np.delete(J, j, axis=1), compute_uv=False) for j in range(panda.nv)]
    scores = [s[-1] / s[0] for s in singular]
    assert int(np.argmax(scores)) == 0 and scores[0] > 1.02 * sorted(scores)[-2]
    (block,) = default_extra(panda, "pose")
    assert isinstance(block, JointPositions) and block.joints == ("panda_joint1",)
    np.testing.assert_allclose(block.reference, [panda.q_nominal[0]])


# --------------------------------------------------------------------------------------
# Every trajectory
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", TRAJECTORIES)
def test_every_trajectory_is_tracked_on_ur3(kind):
    run = run_track("ur3", trajectory=kind, duration=DURATION, dt=DT)
    _check_tracking(run, f"ur3 {kind}")
    assert run.summary["trajectory"] == kind


@pytest.fixture(scope="module")
def ur5():
    return load_arm("ur5")


@pytest.mark.parametrize("kind", TRAJECTORIES)
def test_trajectories_start_at_rest_on_the_tip_and_have_their_size(ur5, kind):
    q0 = np.asarray(ur5.q_nominal)
    size, period = 0.04, 1.5
    reference = make_trajectory(kind, ur5, q0, "pose", size, period)
    placement = ur5.frame_placement(q0)
    start = reference.sample(0.0)
    np.testing.assert_allclose(start.position, placement.translation, atol=1e-12)
    np.testing.assert_allclose(start.velocity, 0.0, atol=1e-12)
    np.testing.assert_allclose(start.rotation, placement.rotation, atol=1e-9)
    window = reference.window(0.0, 1e-3, round(2 * period / 1e-3))
    offsets = window.positions - placement.translation
    # Every path stays in the plane through the tip normal to the base-to-tip direction.
    _, _, normal = trajectory_plane(ur5, q0, "pose")
    np.testing.assert_allclose(offsets @ normal, 0.0, atol=1e-12)
    np.testing.assert_allclose(window.rotations, placement.rotation[None].repeat(len(offsets), 0))
    reach = np.linalg.norm(offsets, axis=1).max()
    expected = {"circle": 2 * size, "line": size, "figure8": size, "sine": size, "point": size}
    assert reach == pytest.approx(expected[kind], rel=2e-3), f"{kind}: extent {reach} m"
    # Velocities are the derivative of the positions (central differences, O(dt^2)).
    fd = (window.positions[2:] - window.positions[:-2]) / 2e-3
    np.testing.assert_allclose(window.velocities[1:-1], fd, atol=2e-5 * size / period * 100)


def test_the_planar_plane_is_the_base_xy_plane():
    arm = load_arm("four_link_planar")
    u, v, n = trajectory_plane(arm, arm.q_nominal, "planar")
    np.testing.assert_allclose(n, [0.0, 0.0, 1.0])
    tip = arm.frame_position(arm.q_nominal)
    assert abs(u @ tip) < 1e-12, "u is tangential (normal to the base-to-tip direction)"
    np.testing.assert_allclose(np.cross(u, v), n, atol=1e-12)


def test_default_size_is_a_fraction_of_the_reach():
    arm = load_arm("ur10")
    run = run_track(arm, duration=0.01, dt=DT)
    assert run.summary["size"] == pytest.approx(0.05 * arm_reach(arm))
    assert run.summary["period"] == 2.0


# --------------------------------------------------------------------------------------
# Weights
# --------------------------------------------------------------------------------------


def test_default_weights_follow_the_tolerances():
    arm = load_arm("macro_mini_spatial")
    extra = default_extra(arm, "position")
    weights = default_weights(arm, "position", extra)
    Q11, Q22, P, Qe, W = weights.resolve(3, 3, arm.nv)
    np.testing.assert_allclose(Q11, 1e8)  # 0.1 mm, the paper's
    np.testing.assert_allclose(Q22, 1e4)  # 10 mm/s, the paper's
    np.testing.assert_allclose(Qe, 1e4)  # 10 mm, the paper's
    np.testing.assert_allclose(P, 1.0 / (TORQUE_FRACTION * arm.effort_limits) ** 2)
    np.testing.assert_allclose(W, 0.0)
    # Joints with small effort limits (the positioner's) are weighted more heavily.
    assert P[3:].min() > P[:3].max()


def test_default_weights_of_a_pose_and_joint_extra():
    arm = load_arm("panda")
    extra = default_extra(arm, "pose")
    Q11, Q22, _, Qe, _ = default_weights(arm, "pose", extra).resolve(6, 1, arm.nv)
    np.testing.assert_allclose(Q11, [1e8] * 3 + [1e6] * 3)  # 0.1 mm, 1 mrad
    np.testing.assert_allclose(Q22, [1e4] * 3 + [1e2] * 3)  # 10 mm/s, 0.1 rad/s
    np.testing.assert_allclose(Qe, 1e2)  # 0.1 rad


def _chain_urdf(
    name: str,
    axes: list[str],
    offsets: list[tuple[float, float, float]],
    limits: list[float],
    efforts: list[float],
    tip_offset: tuple[float, float, float],
) -> str:
    links = ['<link name="base_link"/>']
    joints = []
    parent = "base_link"
    for i, (axis, offset, limit, effort) in enumerate(
        zip(axes, offsets, limits, efforts, strict=True), start=1
    ):
        link = f"link{i}"
        links.append(
            f'<link name="{link}"><inertial><origin xyz="0.1 0 0.05"/><mass value="{3.0 / i}"/>'
            '<inertia ixx="0.02" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/>'
            "</inertial></link>"
        )
        joints.append(
            f'<joint name="joint{i}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{link}"/><origin xyz="{offset[0]} {offset[1]} {offset[2]}"/>'
            f'<axis xyz="{axis}"/><limit lower="{-limit}" upper="{limit}" '
            f'effort="{effort}" velocity="3"/></joint>'
        )
        parent = link
    links.append('<link name="tip"/>')
    joints.append(
        f'<joint name="tip_joint" type="fixed"><parent link="{parent}"/><child link="tip"/>'
        f'<origin xyz="{tip_offset[0]} {tip_offset[1]} {tip_offset[2]}"/></joint>'
    )
    return f'<robot name="{name}">{"".join(links)}{"".join(joints)}</robot>'


def test_missing_effort_limits_get_a_finite_stand_in(tmp_path):
    path = tmp_path / "free.urdf"
    path.write_text(
        _chain_urdf(
            "free",
            ["0 0 1", "0 1 0", "0 1 0"],
            [(0, 0, 0.1), (0, 0, 0.2), (0.4, 0, 0)],
            [3.0, 2.0, 2.5],
            [0, 0, 0],
            (0.3, 0, 0),
        )
    )
    arm = load_arm(path)
    assert not np.any(np.isfinite(arm.effort_limits))
    _, _, P, _, _ = default_weights(arm, "position").resolve(3, 0, arm.nv)
    assert np.all(np.isfinite(P)) and np.all(P > 0.0), f"torque weights {P}"


# --------------------------------------------------------------------------------------
# Arms outside the catalog: coordinates, extra, start
# --------------------------------------------------------------------------------------


def _assert_good_start(arm, q0, coordinates) -> None:
    lower, upper = arm.lower_limits, arm.upper_limits
    span = upper - lower
    margin = np.minimum(q0 - lower, upper - q0) / span
    assert np.all(margin >= LIMIT_MARGIN - 1e-9), (
        f"start {q0} within {margin.min():.3f} of a range from its limits, required {LIMIT_MARGIN}"
    )
    conditioning = task_conditioning(arm, q0, coordinates)
    assert conditioning > WELL_CONDITIONED, (
        f"inverse condition number {conditioning:.4f} at the start, required > {WELL_CONDITIONED}"
    )


@pytest.fixture(scope="module")
def ur5_path_arm():
    path = example_robot_data_dir() / "robots/ur_description/urdf/ur5_robot.urdf"
    return load_arm(path, tip="tool0")


def test_ur5_from_its_path_gets_a_good_start(ur5_path_arm):
    arm = ur5_path_arm
    assert "catalog" not in arm.metadata
    assert default_coordinates(arm) == "pose"
    assert srdf_state(arm) is None, "the UR5 SRDF has no group_state"
    # The middle of the ranges is the stretched, singular arm; the start is not.
    middle = np.clip(0.5 * (arm.lower_limits + arm.upper_limits), -math.pi, math.pi)
    assert task_conditioning(arm, middle, "pose") < 1e-6
    q0 = start_configuration(arm, "pose")
    _assert_good_start(arm, q0, "pose")
    np.testing.assert_array_equal(q0, start_configuration(arm, "pose"), "deterministic")
    run = run_track(arm, duration=DURATION, dt=DT)
    _check_tracking(run, "ur5 from its path")
    np.testing.assert_allclose(run.q0, q0)


def test_panda_from_its_path_starts_near_the_srdf_default():
    path = example_robot_data_dir() / "robots/panda_description/urdf/panda.urdf"
    arm = load_arm(path, tip="panda_hand_tcp")
    found = srdf_state(arm)
    assert found is not None and found[1] == "panda.srdf:default"
    seed = found[0]
    q0 = start_configuration(arm, "pose")
    _assert_good_start(arm, q0, "pose")

    # The ascent raises the manipulability det(J Jᵀ) (J: frame Jacobian of the tip).
    def manipulability(q):
        J = arm.frame_jacobian(q)
        return np.linalg.det(J @ J.T)

    assert manipulability(q0) > manipulability(seed), (
        f"det(J J^T) {manipulability(q0):.4e} at the start, {manipulability(seed):.4e} at the seed"
    )
    assert np.linalg.norm(q0 - seed) <= 1.0 + 1e-9, "a few steps of at most 0.1 rad"
    (block,) = default_extra(arm, "pose", q0=q0)
    assert isinstance(block, JointPositions) and block.size == 1
    np.testing.assert_allclose(block.reference, q0[[arm.joint_index(block.joints[0])]])


def test_srdf_values_outside_the_limits_are_wrapped_or_rejected(tmp_path):
    urdf = _chain_urdf(
        "wrapped",
        ["0 0 1", "0 1 0", "0 1 0"],
        [(0, 0, 0.1), (0, 0, 0.2), (0.4, 0, 0)],
        [3.0, 2.0, 2.5],
        [40, 40, 20],
        (0.3, 0, 0),
    )
    (tmp_path / "urdf").mkdir()
    (tmp_path / "srdf").mkdir()
    (tmp_path / "urdf" / "wrapped.urdf").write_text(urdf)
    srdf = tmp_path / "srdf" / "wrapped.srdf"
    state = '<group_state name="{}" group="arm"><joint name="joint1" value="{}"/>'
    state += '<joint name="joint2" value="0.5"/><joint name="joint3" value="{}"/></group_state>'
    srdf.write_text('<robot name="wrapped">' + state.format("default", -5.5, 1.2) + "</robot>")
    arm = load_arm(tmp_path / "urdf" / "wrapped.urdf")
    q, label = srdf_state(arm)
    assert label == "wrapped.srdf:default"
    np.testing.assert_allclose(q, [-5.5 + 2 * math.pi, 0.5, 1.2])  # -5.5 is 0.78 rad
    srdf.write_text('<robot name="wrapped">' + state.format("default", 0.0, 3.0) + "</robot>")
    assert srdf_state(arm) is None, "3.0 rad is outside joint3's ±2.5 rad"


def _spatial_three_link(tmp_path: Path) -> Path:
    path = tmp_path / "three.urdf"
    path.write_text(
        _chain_urdf(
            "three",
            ["0 0 1", "0 1 0", "0 1 0"],
            [(0, 0, 0.1), (0, 0, 0.2), (0, 0, 0.4)],
            [3.0, 2.0, 2.5],
            [40, 40, 20],
            (0, 0, 0.3),
        )
    )
    return path


def _planar_three_link(tmp_path: Path) -> Path:
    path = tmp_path / "planar.urdf"
    path.write_text(
        _chain_urdf(
            "planar",
            ["0 0 1"] * 3,
            [(0, 0, 0), (0.4, 0, 0), (0.3, 0, 0)],
            [2.5, 2.5, 2.5],
            [40, 20, 10],
            (0.2, 0, 0),
        )
    )
    return path


def test_generated_spatial_three_link_arm(tmp_path):
    arm = load_arm(_spatial_three_link(tmp_path))
    assert default_coordinates(arm) == "position"
    assert default_extra(arm, "position") == ()
    # Every joint at the middle of its range: straight up, singular twice over.
    assert task_conditioning(arm, np.zeros(3), "position") < 1e-6
    q0 = start_configuration(arm, "position")
    _assert_good_start(arm, q0, "position")
    run = run_track(arm, duration=DURATION, dt=DT)
    _check_tracking(run, "generated spatial 3-link")


def test_generated_planar_three_link_arm(tmp_path):
    arm = load_arm(_planar_three_link(tmp_path))
    assert default_coordinates(arm) == "planar"
    q0 = start_configuration(arm, "planar")
    _assert_good_start(arm, q0, "planar")
    (block,) = default_extra(arm, "planar", q0=q0)
    assert isinstance(block, JointPositions) and block.size == 1
    # The joint left out is one whose removal keeps the task Jacobian best conditioned.
    J = CoordinateMap(arm, TaskCoordinates("planar")).compute(q0).jacobian
    scores = [task_conditioning_without(J, i) for i in range(3)]
    assert scores[arm.joint_index(block.joints[0])] == pytest.approx(max(scores))
    run = run_track(arm, duration=DURATION, dt=DT)
    _check_tracking(run, "generated planar 3-link")
    assert run.controller.coordinates.size == arm.nv


def task_conditioning_without(J: np.ndarray, column: int) -> float:
    singular = np.linalg.svd(np.delete(J, column, axis=1), compute_uv=False)
    return singular[-1] / singular[0]


def test_position_coordinates_on_a_six_joint_arm_get_three_joint_extras():
    arm = load_arm("ur5")
    extra = default_extra(arm, "position")
    assert sum(block.size for block in extra) == 3
    controller = CartesianLQController(
        arm,
        coordinates="position",
        dt=DT,
        weights=default_weights(arm, "position", extra),
        extra=extra,
    )
    J = controller.coordinates.compute(arm.q_nominal).jacobian
    assert J.shape == (6, 6) and abs(np.linalg.det(J)) > 1e-3


# --------------------------------------------------------------------------------------
# q0 override and bad inputs
# --------------------------------------------------------------------------------------


def test_q0_overrides_the_start():
    arm = load_arm("ur3")
    q0 = np.asarray(arm.q_nominal) + np.array([0.1, -0.1, 0.1, 0.0, 0.1, 0.0])
    run = run_track("ur3", q0=q0, duration=0.2, dt=DT)
    np.testing.assert_allclose(run.q0, q0)
    np.testing.assert_allclose(run.result.q[0], q0)
    np.testing.assert_allclose(
        run.reference.sample(0.0).position, arm.frame_position(q0), atol=1e-12
    )
    assert run.summary["all_finite"]


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"trajectory": "spiral"}, ParameterError),
        ({"size": -0.01}, ParameterError),
        ({"size": 0.0}, ParameterError),
        ({"period": -1.0}, ParameterError),
        ({"duration": -1.0}, ParameterError),
        ({"dt": 0.0}, ParameterError),
        ({"coordinates": "orientation"}, ParameterError),
        ({"riccati": "magic"}, ParameterError),
        ({"q0": [0.0] * 5}, ShapeError),
        ({"q0": [0.0, 0.0, 0.0, 0.0, 0.0, 7.0]}, ParameterError),
        ({"tip": "no_such_link"}, FrameNotFoundError),
    ],
)
def test_bad_inputs_raise_named_errors(kwargs, error):
    with pytest.raises(error):
        run_track("ur3", **{"duration": 0.01, **kwargs})


def test_unknown_arm_and_missing_file():
    with pytest.raises(UnknownRobotError, match="neither a catalog arm"):
        run_track("no_such_arm", duration=0.01)
    with pytest.raises(URDFNotFoundError):
        run_track("/no/such/arm.urdf", duration=0.01)


def test_make_trajectory_rejects_bad_inputs(ur5):
    with pytest.raises(ParameterError, match="trajectory"):
        make_trajectory("spiral", ur5, ur5.q_nominal, "pose")
    with pytest.raises(ParameterError, match="size"):
        make_trajectory("circle", ur5, ur5.q_nominal, "pose", size=-1.0)
    with pytest.raises(ParameterError, match="period"):
        make_trajectory("circle", ur5, ur5.q_nominal, "pose", period=0.0)


@pytest.mark.parametrize(
    "options",
    [
        {"riccati": "exact"},
        {"riccati": "preview", "horizon": 10},
        {"feedforward": "paper"},
        {"limit_barrier": 0.0},  # the range barrier off (cartesian_lq.redundancy)
    ],
)
def test_controller_options_are_forwarded(options):
    run = run_track("four_link_planar", duration=0.2, dt=DT, **options)
    for key, value in options.items():
        assert run.controller.settings_record()[key] == value
        assert run.summary[key] == value
    assert run.summary["all_finite"]
