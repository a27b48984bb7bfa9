"""cartesian_lq.ros without a running graph: messages, the pose stream, the prediction, settings.

Every conversion is checked against an independent computation: pinocchio's quaternion
for the rotations, the reference the path was sampled from, scipy's ODE solver for the
prediction, finite differences for the stream's velocities.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import assert_one_line, cached_arm, require_optional
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

require_optional("rclpy")

from geometry_msgs.msg import Transform  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint  # noqa: E402

from cartesian_lq.errors import ParameterError  # noqa: E402
from cartesian_lq.references import Circle, ConstantPose, Waypoints  # noqa: E402
from cartesian_lq.ros.messages import (  # noqa: E402
    JointOrder,
    MessageError,
    path_message,
    path_reference,
    pose_arrays,
    pose_message,
    stamp_seconds,
    time_message,
    trajectory_reference,
)
from cartesian_lq.ros.prediction import StatePredictor  # noqa: E402
from cartesian_lq.ros.settings import (  # noqa: E402
    ControllerSettings,
    SimulatedArmSettings,
    load_description,
)
from cartesian_lq.ros.stream import PoseStream  # noqa: E402

RNG = np.random.default_rng(17)


def random_rotation() -> np.ndarray:
    return Rotation.random(random_state=RNG).as_matrix()


def circle_reference():
    arm = cached_arm("ur5")
    tip = arm.frame_placement(arm.q_nominal)
    center = tip.translation - [0.05, 0.0, 0.0]
    circle = Circle(center, radius=0.05, period=2.0, ramp_time=0.5)
    return arm, circle.with_orientation(tip.rotation)


# ------------------------------------------------------------------------------ time
@pytest.mark.parametrize("seconds", [0.0, 1e-9, 0.5, 1797509787.689852])
def test_time_round_trip_to_the_nanosecond(seconds):
    message = time_message(seconds)
    assert 0 <= message.nanosec < 1_000_000_000
    assert abs(stamp_seconds(message) - seconds) <= 1e-9 * max(1.0, seconds) * 1e-6 + 5e-10


def test_a_negative_time_is_refused():
    with pytest.raises(MessageError) as info:
        time_message(-0.1)
    assert_one_line(info.value, "negative", "-0.1")


# ----------------------------------------------------------------------- joint state
def state_message(names, positions, velocities) -> JointState:
    message = JointState()
    message.name = list(names)
    message.position = [float(x) for x in positions]
    message.velocity = [float(x) for x in velocities]
    return message


def test_joint_state_is_read_by_name_in_the_arms_order():
    order = JointOrder(["a", "b", "c"])
    message = state_message(["gripper", "c", "a", "b"], [9.0, 3.0, 1.0, 2.0], [-9, -3, -1, -2])
    q, v = order.state(message)
    np.testing.assert_array_equal(q, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(v, [-1.0, -2.0, -3.0])
    # the cached index map follows a change of the names' order
    q, v = order.state(state_message(["b", "c", "a"], [2.0, 3.0, 1.0], [0, 0, 0]))
    np.testing.assert_array_equal(q, [1.0, 2.0, 3.0])


@pytest.mark.parametrize(
    ("names", "positions", "velocities", "named"),
    [
        (["a", "c"], [1.0, 3.0], [0.0, 0.0], "['b']"),
        (["a", "b", "c"], [1.0, 2.0, 3.0], [], "0 velocities"),
        (["a", "b", "c"], [1.0, float("nan"), 3.0], [0.0, 0.0, 0.0], "not finite"),
    ],
)
def test_a_bad_joint_state_is_refused_with_its_reason(names, positions, velocities, named):
    with pytest.raises(MessageError) as info:
        JointOrder(["a", "b", "c"]).state(state_message(names, positions, velocities))
    assert_one_line(info.value, named)


def test_commands_are_written_in_the_command_order_and_read_back():
    order = JointOrder(["a", "b", "c"], ["c", "a", "b"])
    command = np.array([1.0, 2.0, 3.0])  # a, b, c
    np.testing.assert_array_equal(order.to_command_order(command), [3.0, 1.0, 2.0])
    np.testing.assert_array_equal(order.from_command_order([3.0, 1.0, 2.0]), command)
    with pytest.raises(MessageError) as info:
        order.from_command_order([1.0, 2.0])
    assert_one_line(info.value, "2 entries", "3 joints")


def test_the_command_order_must_be_a_permutation_of_the_arms_joints():
    with pytest.raises(MessageError) as info:
        JointOrder(["a", "b", "c"], ["a", "b", "d"])
    assert_one_line(info.value, "missing ['c']", "['d']")


# ------------------------------------------------------------------------------ poses
def test_quaternion_to_rotation_agrees_with_pinocchio():
    for _ in range(20):
        rotation = random_rotation()
        message = pose_message(np.array([0.1, -0.2, 0.3]), rotation, 1.5, "base")
        quaternion = message.pose.orientation
        expected = pin.Quaternion(quaternion.w, quaternion.x, quaternion.y, quaternion.z)
        position, read = pose_arrays(message.pose)
        np.testing.assert_allclose(read, expected.matrix(), atol=1e-14)
        np.testing.assert_allclose(read, rotation, atol=1e-14)
        np.testing.assert_array_equal(position, [0.1, -0.2, 0.3])
    transform = Transform()
    transform.translation.x = 2.0
    transform.rotation.z, transform.rotation.w = np.sin(0.25), np.cos(0.25)  # 0.5 rad about z
    position, read = pose_arrays(transform)
    np.testing.assert_allclose(read, Rotation.from_euler("z", 0.5).as_matrix(), atol=1e-15)
    np.testing.assert_array_equal(position, [2.0, 0.0, 0.0])


def test_a_quaternion_that_is_not_unit_is_refused():
    message = pose_message(np.zeros(3), np.eye(3), 0.0, "")
    message.pose.orientation.w = 0.5
    with pytest.raises(MessageError) as info:
        pose_arrays(message.pose, "the goal")
    assert_one_line(info.value, "the goal", "unit quaternion", "norm 0.5")


# -------------------------------------------------------------------------- the path
def test_a_stamped_path_is_the_spline_through_its_poses():
    arm, circle = circle_reference()
    start = 1_797_509_787_500_000_000  # an absolute ROS time [ns]: the path starts there
    times = np.arange(0.0, 2.0 + 1e-9, 0.01)
    message = path_message(circle, times, arm.base)
    for k, stamped in enumerate(message.poses):  # restamp on the absolute clock
        stamp = start + round(times[k] * 1e9)
        stamped.header.stamp.sec, stamped.header.stamp.nanosec = divmod(stamp, 10**9)
    timed = path_reference(message, arm.base)
    assert timed.source == "path"
    assert isinstance(timed.reference, Waypoints)
    assert timed.start == start
    assert timed.time(start + 300_000_000) == pytest.approx(0.3, abs=1e-15)
    knots = timed.reference.window(0.0, 0.01, 200)
    # the knots are the poses at their stamps (exact to the nanosecond of the stamps)
    exact, _, rotations, _ = circle.evaluate(times)
    np.testing.assert_allclose(timed.reference.evaluate(times)[0], exact, atol=1e-15)
    # between the knots (after the ramp's C3 start) the spline is within 1e-8 m of the circle
    middle = np.arange(0.6, 1.9, 0.01) + 0.005
    positions, velocities, _, _ = timed.reference.evaluate(middle)
    truth, truth_velocity, _, _ = circle.evaluate(middle)
    assert np.abs(positions - truth).max() < 1e-8
    assert np.abs(velocities - truth_velocity).max() < 1e-5  # [m/s] of 0.16 m/s
    np.testing.assert_allclose(knots.rotations, np.repeat(rotations[:1], 201, axis=0), atol=1e-12)


def test_a_path_of_one_pose_is_a_set_point():
    message = Path()
    message.poses.append(pose_message(np.array([0.1, 0.2, 0.3]), np.eye(3), 4.0, "base"))
    timed = path_reference(message, "base")
    assert isinstance(timed.reference, ConstantPose)
    assert timed.start == 4_000_000_000


@pytest.mark.parametrize(
    ("stamps", "frame", "named"),
    [
        ([0.0, 0.0, 0.0], "base", "increase strictly"),
        ([0.0, 0.2, 0.1], "base", "points 1 and 2"),
        ([0.0, 0.1, 0.2], "world", "'world'"),
        ([], "base", "no pose"),
    ],
)
def test_a_bad_path_is_refused_with_its_reason(stamps, frame, named):
    message = Path()
    for t in stamps:
        message.poses.append(pose_message(np.zeros(3), np.eye(3), t, frame))
    with pytest.raises(MessageError) as info:
        path_reference(message, "base")
    assert_one_line(info.value, named)


# -------------------------------------------------------------------- the trajectory
def trajectory(times, stamp: float, transforms: int = 1) -> MultiDOFJointTrajectory:
    message = MultiDOFJointTrajectory()
    message.header.stamp = time_message(stamp)
    message.joint_names = ["tool"]
    for t in times:
        point = MultiDOFJointTrajectoryPoint()
        for _ in range(transforms):
            transform = Transform()
            transform.translation.x = float(t)  # 1 m/s along x
            transform.rotation.w = 1.0
            point.transforms.append(transform)
        whole = int(t)
        point.time_from_start.sec, point.time_from_start.nanosec = whole, round((t - whole) * 1e9)
        message.points.append(point)
    return message


def test_a_trajectory_starts_at_its_stamp_or_on_receipt():
    now = 30 * 10**9
    timed = trajectory_reference(trajectory([0.0, 0.5, 1.0], stamp=12.0), "base", now=now)
    assert timed.start == 12 * 10**9
    sample = timed.reference.sample(timed.time(12_500_000_000))
    np.testing.assert_allclose(sample.position, [0.5, 0.0, 0.0], atol=1e-15)
    timed = trajectory_reference(trajectory([0.0, 0.5, 1.0], stamp=0.0), "base", now=now)
    assert timed.start == now


def test_a_trajectory_with_two_transforms_per_point_is_refused():
    with pytest.raises(MessageError) as info:
        trajectory_reference(trajectory([0.0, 1.0], 0.0, transforms=2), "base", now=0)
    assert_one_line(info.value, "2 transforms", "one tool")


# -------------------------------------------------------------------------- the stream
def test_a_stream_at_constant_velocity_is_followed_exactly_between_its_poses():
    velocity, omega = np.array([0.1, -0.05, 0.02]), np.array([0.0, 0.3, -0.2])
    start_rotation = random_rotation()

    def pose(t):
        return velocity * t, Rotation.from_rotvec(omega * t).as_matrix() @ start_rotation

    ns = 10**9
    stream = PoseStream(extrapolation=0.05)
    first = stream.add(ns, *pose(1.00))
    assert not np.any(first.reference.sample(0.01).velocity)  # a first pose: a set point
    timed = stream.add(1_020_000_000, *pose(1.02))
    for t in (1.02, 1.03, 1.065):
        sample = timed.reference.sample(timed.time(round(t * ns)))
        position, rotation = pose(t)
        np.testing.assert_allclose(sample.position, position, atol=1e-15)
        np.testing.assert_allclose(sample.rotation, rotation, atol=1e-13)
        np.testing.assert_allclose(sample.velocity, velocity, atol=1e-13)
        np.testing.assert_allclose(sample.angular_velocity, omega, atol=1e-12)
        own = timed.time(round(t * ns))
        if own == 0.0:
            continue  # the last pose itself: held before it, so no central difference
        # the angular velocity is the one of dR/dt = [ω]x R (finite difference)
        h = 1e-6
        ahead = timed.reference.sample(own + h).rotation
        behind = timed.reference.sample(own - h).rotation
        skew = (ahead - behind) / (2 * h) @ sample.rotation.T
        np.testing.assert_allclose([skew[2, 1], skew[0, 2], skew[1, 0]], omega, atol=1e-8)
    late = timed.reference.sample(0.2)  # past the extrapolation: held
    np.testing.assert_allclose(late.position, pose(1.07)[0], atol=1e-15)
    assert not np.any(late.velocity) and not np.any(late.angular_velocity)


def test_a_stream_that_paused_restarts_as_a_set_point():
    stream = PoseStream(extrapolation=0.05)
    stream.add(10**9, np.zeros(3), np.eye(3))
    timed = stream.add(1_500_000_000, np.array([0.1, 0.0, 0.0]), np.eye(3))  # 0.5 s gap
    sample = timed.reference.sample(0.01)
    np.testing.assert_array_equal(sample.position, [0.1, 0.0, 0.0])
    assert not np.any(sample.velocity)


# ---------------------------------------------------------------------- the prediction
def test_the_prediction_integrates_the_commands_in_flight_in_their_order():
    arm = cached_arm("ur5")
    dt = 0.004
    predictor = StatePredictor(arm, dt, delay_periods=2)
    first, second = np.array([5.0, -20.0, 8.0, 1.0, -1.0, 0.5]), np.zeros(6)
    predictor.sent(np.full(6, 99.0))  # pushed out by the next two (only d are in flight)
    predictor.sent(first)
    predictor.sent(second)
    q0, v0 = arm.q_nominal.copy(), np.full(6, 0.1)
    q, v = predictor.predict(q0, v0)
    model, data = arm.model, arm.create_data()

    def held(command):
        def rate(_, x):
            return np.concatenate((x[6:], pin.aba(model, data, x[:6], x[6:], command)))

        return rate

    x = np.concatenate((q0, v0))
    for command in (first, second):  # the oldest first
        x = solve_ivp(held(command), (0.0, dt), x, rtol=1e-12, atol=1e-14).y[:, -1]
    np.testing.assert_allclose(q, x[:6], atol=1e-10)
    np.testing.assert_allclose(v, x[6:], atol=1e-8)
    assert predictor.horizon == pytest.approx(2 * dt)
    assert StatePredictor(arm, dt, 0).predict(q0, v0)[0] is q0  # d = 0: the state itself


# ------------------------------------------------------------------------- settings
def test_settings_need_an_arm_and_name_the_parameters():
    with pytest.raises(ParameterError) as info:
        ControllerSettings()
    assert_one_line(info.value, "robot_description", "arm")
    with pytest.raises(ParameterError) as info:
        ControllerSettings(arm="ur5", riccati="preview")
    assert_one_line(info.value, "horizon")
    with pytest.raises(ParameterError) as info:
        ControllerSettings(arm="ur5", delay_periods=-1)
    assert_one_line(info.value, "delay_periods")
    with pytest.raises(ParameterError) as info:
        SimulatedArmSettings(mode="fast")
    assert_one_line(info.value, "mode", "'realtime'", "'lockstep'")
    assert ControllerSettings(arm="ur5", controller_name="arm").command_topic == "/arm/commands"


def test_robot_description_text_gives_the_same_arm_as_its_file():
    arm = cached_arm("ur5")
    from_text = load_description(arm.urdf_path.read_text(), base=arm.base, tip=arm.tip)
    assert from_text.joint_names == arm.joint_names
    q = arm.q_nominal
    np.testing.assert_allclose(from_text.mass_matrix(q), arm.mass_matrix(q), atol=1e-12)


def test_explicit_weights_replace_the_rules():
    arm = cached_arm("ur5")
    settings = ControllerSettings(arm="ur5", torque_weight=tuple([2.0] * 6), dt=0.004)
    built = settings.build(arm)
    np.testing.assert_array_equal(built.controller.weights.torque, [2.0] * 6)
    assert built.controller.dt == 0.004
    assert built.joints.command_joints == arm.joint_names
