"""The Cartesian LQ controller as a ROS 2 node, on the topics ros2_control users have.

Topics (``~`` is the node's name):

* in, ``JointState`` on ``joint_states_topic`` (default ``/joint_states``): each one is
  a control step. Joints are read by name, in any order, other joints ignored.
* in, the reference, in the arm's base frame, whichever arrives last wins:
  ``~/reference_pose`` (``geometry_msgs/PoseStamped``, a stream:
  :mod:`~cartesian_lq.ros.stream`), ``~/reference_path`` (``nav_msgs/Path`` with
  stamps) or ``~/reference_trajectory`` (``trajectory_msgs/MultiDOFJointTrajectory``).
  Before the first one the arm holds the tip pose of the first state.
* out, ``/<controller_name>/commands`` (``std_msgs/Float64MultiArray``): u_a [N m] per
  joint in the ``joints`` order, the input of ros2_control's
  ``forward_command_controller`` on the effort interface.
* out, ``~/tracking_error`` (``geometry_msgs/Vector3Stamped``): the task position error
  x − r [m] of each step, in the base frame, stamped with its state.
* out, ``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``) every
  ``diagnostics_period``: the tracking error, saturation, limits, rates, latency.

Time: the controller's clock is the stamps of the joint states; a path's stamps and a
trajectory's start are on it. Each step predicts the state over ``delay_periods``
(:mod:`~cartesian_lq.ros.prediction`) and samples the reference there.

The servo callback never raises: a state it cannot use (missing joints, not finite)
or a step that fails is counted, logged (throttled) and answered with no command, so
the hardware side's own policy applies (the simulated arm's timeout; note that
ros2_control's forward command controller holds its last command).
"""

from __future__ import annotations

import importlib
import time
from collections import deque
from dataclasses import dataclass

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Path
from rclpy.node import Node
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import MultiDOFJointTrajectory

from ..errors import CartesianLQError
from ..references import ConstantPose, ReferenceSample, ReferenceWindow
from .messages import (
    MessageError,
    TimedReference,
    command_message,
    path_reference,
    pose_arrays,
    stamp_nanoseconds,
    trajectory_reference,
)
from .parameters import declare_settings
from .prediction import StatePredictor
from .settings import Built, ControllerSettings
from .stream import PoseStream

__all__ = ["CartesianLQNode", "ServoStatistics"]

WINDOW = 5000
"""Steps kept for the latency and step-time statistics."""


@dataclass
class ServoStatistics:
    """Counters of the servo callback since the start.

    Attributes:
        steps: commands published.
        states_rejected: joint states that could not be used.
        steps_failed: steps that gave no usable command.
        references: references accepted.
        references_rejected: references refused.
        state_age: receipt time − stamp of the recent states [s] (ROS clock: meaningful
            when the stamps are on it, i.e. not in lock-step).
        step_time: wall time of the recent steps, prediction included [s].
        max_error: largest |x − r| of the task position since the last diagnostics [m].
        saturated_steps: steps since the last diagnostics with any joint clipped.
        limited_steps: steps since the last diagnostics with a speed or position limit
            active (the controller's ``limits="all"``, where the library has it).
        window_steps: steps since the last diagnostics.
    """

    steps: int = 0
    states_rejected: int = 0
    steps_failed: int = 0
    references: int = 0
    references_rejected: int = 0
    max_error: float = 0.0
    saturated_steps: int = 0
    limited_steps: int = 0
    window_steps: int = 0

    def __post_init__(self) -> None:
        self.state_age: deque[float] = deque(maxlen=WINDOW)
        self.step_time: deque[float] = deque(maxlen=WINDOW)


class CartesianLQNode(Node):
    """The controller node (parameters: :class:`~cartesian_lq.ros.settings.ControllerSettings`).

    Args:
        name: the node's name.
        built: an arm and controller already built (tests; default from the parameters).
        **node_options: passed to :class:`rclpy.node.Node` (``context``,
            ``parameter_overrides``, ``cli_args``, ``namespace``).

    Attributes:
        settings: the parameters read.
        arm, controller: the model and the controller.
        statistics: :class:`ServoStatistics`.
        reference: the reference in use (None before the first state).
    """

    def __init__(self, name: str = "cartesian_lq", *, built: Built | None = None, **node_options):
        super().__init__(name, **node_options)
        self.settings = declare_settings(self, ControllerSettings)
        s = self.settings
        self.built = built if built is not None else s.build()
        self.arm, self.controller = self.built.arm, self.built.controller
        self.joints = self.built.joints
        self.predictor = StatePredictor(self.arm, s.dt, s.delay_periods, self.controller.actuators)
        self.stream = PoseStream(s.extrapolation)
        self.statistics = ServoStatistics()
        self.reference: TimedReference | None = None
        self._last_stamp: int | None = None
        self._saturated = np.zeros(self.arm.nv, dtype=bool)
        self._limited = np.zeros(self.arm.nv, dtype=bool)
        self._limit_bits = _speed_and_position_bits()
        self._error = np.zeros(3)
        qos = QoSProfile(depth=1)
        self._commands = self.create_publisher(Float64MultiArray, s.command_topic, qos)
        self._errors = self.create_publisher(Vector3Stamped, "~/tracking_error", qos)
        self._diagnostics = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_subscription(JointState, s.joint_states_topic, self._on_state, qos)
        self.create_subscription(PoseStamped, "~/reference_pose", self._on_pose, 10)
        self.create_subscription(Path, "~/reference_path", self._on_path, 10)
        self.create_subscription(
            MultiDOFJointTrajectory, "~/reference_trajectory", self._on_trajectory, 10
        )
        self._warm_up()
        self._window_start = time.perf_counter()
        self.create_timer(s.diagnostics_period, self._publish_diagnostics)
        self.get_logger().info(
            f"{self.arm.name} ({self.arm.base} -> {self.arm.tip}, {self.arm.nv} joints), "
            f"{self.controller.task.kind} at dt = {s.dt:g} s, riccati {s.riccati}, "
            f"weights {s.weights}, predicting {s.delay_periods} period(s): states from "
            f"{s.joint_states_topic}, efforts to {s.command_topic}"
        )

    def _warm_up(self) -> None:
        """Two steps and one prediction at the nominal pose, then forgotten.

        The first call of each compiled kernel loads it or, with a cold
        cache, compiles it: time that must not fall on the first
        states, while the arm waits for its commands. The first step of a warm scheme
        is the stationary start (the reference code); the second runs the kernel. The
        state is a writable array, as the messages' are: numba compiles a read-only one
        (``q_nominal``) as another type.
        """
        q = np.array(self.arm.q_nominal)
        placement = self.arm.frame_placement(q)
        hold = TimedReference(ConstantPose(placement.translation, placement.rotation), 0, "hold")
        reference, self.reference = self.reference, hold
        self._step(q, np.zeros(self.arm.nv), 0)
        self._step(q, np.zeros(self.arm.nv), 0)
        StatePredictor(self.arm, self.settings.dt, 1).predict(q, np.zeros(self.arm.nv))
        self.controller.reset()
        self.reference = reference
        self.statistics.references = 0

    # -------------------------------------------------------------- references
    def set_reference(self, reference: TimedReference) -> None:
        """Use ``reference`` from the next step on (the topics call this).

        Args:
            reference: the reference and its clock.
        """
        self.reference = reference
        self.statistics.references += 1

    def _clock_now(self) -> int:
        """The controller's clock: the latest state's stamp, else the ROS clock [ns]."""
        if self._last_stamp is not None:
            return self._last_stamp
        return int(self.get_clock().now().nanoseconds)

    def _refuse(self, what: str, error: Exception) -> None:
        self.statistics.references_rejected += 1
        self.get_logger().error(f"{what} refused: {error}", throttle_duration_sec=1.0)

    def _on_pose(self, message: PoseStamped) -> None:
        try:
            if message.header.frame_id not in ("", self.arm.base):
                raise MessageError(
                    f"the pose is in frame {message.header.frame_id!r}, the base is "
                    f"{self.arm.base!r}"
                )
            position, rotation = pose_arrays(message.pose, "the reference pose")
            stamp = stamp_nanoseconds(message.header.stamp) or self._clock_now()
            self.set_reference(self.stream.add(stamp, position, rotation))
        except CartesianLQError as error:
            self._refuse("reference pose", error)

    def _on_path(self, message: Path) -> None:
        try:
            self.set_reference(path_reference(message, self.arm.base))
            self.stream.reset()
        except CartesianLQError as error:
            self._refuse("reference path", error)

    def _on_trajectory(self, message: MultiDOFJointTrajectory) -> None:
        try:
            self.set_reference(trajectory_reference(message, self.arm.base, self._clock_now()))
            self.stream.reset()
        except CartesianLQError as error:
            self._refuse("reference trajectory", error)

    # ------------------------------------------------------------------- servo
    def _on_state(self, message: JointState) -> None:
        received = int(self.get_clock().now().nanoseconds)
        stats = self.statistics
        try:
            q, v = self.joints.state(message)
        except MessageError as error:
            stats.states_rejected += 1
            self.get_logger().error(f"joint state refused: {error}", throttle_duration_sec=1.0)
            return
        stamp = stamp_nanoseconds(message.header.stamp)
        self._last_stamp = stamp
        stats.state_age.append(1e-9 * (received - stamp))
        started = time.perf_counter()
        try:
            command = self._step(q, v, stamp)
        except Exception as error:  # the servo callback never raises (it would end the spin)
            command = None
            self.get_logger().error(
                f"step failed: {type(error).__name__}: {error}", throttle_duration_sec=1.0
            )
        if command is None or not np.all(np.isfinite(command)):
            stats.steps_failed += 1
            return
        self._commands.publish(command_message(self.joints.to_command_order(command)))
        self.predictor.sent(command)
        stats.step_time.append(time.perf_counter() - started)
        stats.steps += 1
        stats.window_steps += 1
        self._report_step(stamp)

    def _step(self, q: np.ndarray, v: np.ndarray, stamp: int) -> np.ndarray:
        reference = self.reference
        if reference is None:  # hold the pose of the first state
            placement = self.arm.frame_placement(q)
            hold = ConstantPose(placement.translation, placement.rotation)
            reference = TimedReference(hold, stamp, "hold")
            self.set_reference(reference)
        q_ahead, v_ahead = self.predictor.predict(q, v)
        t = reference.time(stamp) + self.predictor.horizon
        controller = self.controller
        target: ReferenceSample | ReferenceWindow
        if controller.needs_window:
            target = reference.reference.window(t, controller.dt, controller.horizon or 0)
        else:
            target = reference.reference.sample(t)
        return controller.step_reference(q_ahead, v_ahead, target)

    def _report_step(self, stamp: int) -> None:
        diagnostics = self.controller.diagnostics
        if diagnostics is None:
            return
        error = np.asarray(diagnostics.error, dtype=float)
        position = min(3, self.controller.coordinates.task_size)
        self._error[:] = 0.0
        self._error[:position] = error[:position]
        stats = self.statistics
        stats.max_error = max(stats.max_error, float(np.linalg.norm(self._error)))
        self._saturated = np.asarray(diagnostics.saturated, dtype=bool)
        stats.saturated_steps += bool(np.any(self._saturated))
        limited = getattr(diagnostics, "limited", None)
        if limited is not None and self._limit_bits:
            self._limited = (np.asarray(limited, dtype=np.uint8) & self._limit_bits) != 0
            stats.limited_steps += bool(np.any(self._limited))
        message = Vector3Stamped()
        message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        message.header.frame_id = self.arm.base
        message.vector.x, message.vector.y, message.vector.z = (float(x) for x in self._error)
        self._errors.publish(message)

    # ------------------------------------------------------------- diagnostics
    def diagnostic_status(self) -> DiagnosticStatus:
        """The status published on ``/diagnostics`` (over the steps since the last one)."""
        stats = self.statistics
        now = time.perf_counter()
        span = max(now - self._window_start, 1e-9)
        limited = [
            name for name, flag in zip(self.arm.joint_names, self._limited, strict=True) if flag
        ]
        saturated = [
            name for name, flag in zip(self.arm.joint_names, self._saturated, strict=True) if flag
        ]
        ages = np.array(stats.state_age) if stats.state_age else np.zeros(1)
        times = np.array(stats.step_time) if stats.step_time else np.zeros(1)
        status = DiagnosticStatus()
        status.name = f"{self.get_name()}: Cartesian LQ controller"
        status.hardware_id = self.arm.name
        if stats.window_steps == 0:
            status.level, status.message = DiagnosticStatus.WARN, "no joint state"
        elif stats.saturated_steps or stats.limited_steps:
            status.level, status.message = DiagnosticStatus.WARN, "saturated or limited"
        else:
            status.level, status.message = DiagnosticStatus.OK, "tracking"
        values = {
            "reference": "none" if self.reference is None else self.reference.source,
            "max position error [mm]": f"{1e3 * stats.max_error:.4f}",
            "position error [mm]": f"{1e3 * float(np.linalg.norm(self._error)):.4f}",
            "saturated steps": str(stats.saturated_steps),
            "saturated joints": ", ".join(saturated),
            "limited steps": str(stats.limited_steps),
            "limited joints": ", ".join(limited),
            "control rate [Hz]": f"{stats.window_steps / span:.1f}",
            "steps": str(stats.steps),
            "states rejected": str(stats.states_rejected),
            "steps failed": str(stats.steps_failed),
            "references rejected": str(stats.references_rejected),
            "state age p50 [ms]": f"{1e3 * float(np.median(ages)):.3f}",
            "state age p99 [ms]": f"{1e3 * float(np.percentile(ages, 99)):.3f}",
            "step time p50 [us]": f"{1e6 * float(np.median(times)):.1f}",
            "prediction [ms]": f"{1e3 * self.predictor.horizon:.3f}",
        }
        status.values = [KeyValue(key=key, value=value) for key, value in values.items()]
        return status

    def _publish_diagnostics(self) -> None:
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        array.status = [self.diagnostic_status()]
        self._diagnostics.publish(array)
        stats = self.statistics
        stats.max_error, stats.saturated_steps, stats.window_steps = 0.0, 0, 0
        stats.limited_steps = 0
        self._window_start = time.perf_counter()


def _speed_and_position_bits() -> int:
    """The speed and position bits of ``StepDiagnostics.limited`` (0 without limits).

    Read from :mod:`cartesian_lq.limits` where this version of the library has it.
    """
    try:
        limits = importlib.import_module("cartesian_lq.limits")
    except ImportError:
        return 0
    return int(getattr(limits, "SPEED", 0)) | int(getattr(limits, "POSITION", 0))
