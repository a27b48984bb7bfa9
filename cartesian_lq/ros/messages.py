"""ROS 2 messages to and from the library's arrays and references.

Conventions, read from the message definitions:

* ``builtin_interfaces/Time`` and ``Duration`` are (sec, nanosec). The controller's
  clock is the ``JointState`` stamps, kept as integer nanoseconds: a float of seconds
  since 1970 resolves only 0.24 µs, so differences of stamps are taken in integers and
  only the difference becomes a float (:meth:`TimedReference.time`).
* ``geometry_msgs/Quaternion`` is (x, y, z, w), Hamilton convention, the rotation
  tool -> frame; scipy's ``Rotation.from_quat`` reads the same order.
* ``nav_msgs/Path``: a sequence of ``PoseStamped``; each stamp is the absolute time at
  which the tool should be at that pose.
* ``trajectory_msgs/MultiDOFJointTrajectory``: ``header.stamp`` is the start (zero: "on
  receipt", the ROS convention for trajectories), each point's ``time_from_start`` is
  relative to it, ``transforms[0]`` is the tool's pose. The points' ``velocities`` are
  not read: the spline's derivative is the velocity (see
  :class:`~cartesian_lq.references.Waypoints`).
* ``std_msgs/Float64MultiArray`` on ``/<controller>/commands``: one effort per joint in
  the order of the forward command controller's ``joints`` parameter, no layout
  (ros2_control's ``forward_command_controller`` reads ``data`` only).

Every reference is expressed in the arm's base frame: a message whose ``frame_id`` is
neither empty nor the base link is refused (no tf2 here: transforming between frames is
the sender's job).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Duration as DurationMsg
from builtin_interfaces.msg import Time as TimeMsg
from geometry_msgs.msg import Pose, PoseStamped, Quaternion, Transform
from nav_msgs.msg import Path
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import MultiDOFJointTrajectory

from ..errors import CartesianLQError
from ..references import ConstantPose, Reference, Waypoints

__all__ = [
    "QUATERNION_TOLERANCE",
    "JointOrder",
    "MessageError",
    "TimedReference",
    "command_message",
    "path_message",
    "path_reference",
    "pose_arrays",
    "pose_message",
    "stamp_nanoseconds",
    "stamp_seconds",
    "time_message",
    "trajectory_reference",
]

QUATERNION_TOLERANCE = 1e-3
"""Largest accepted | |q| − 1 | of a message's quaternion (it is normalised within it)."""


class MessageError(CartesianLQError, ValueError):
    """A message that cannot be used: missing joints, bad quaternion, wrong frame, no time."""


# ------------------------------------------------------------------------------ time
def stamp_seconds(stamp: TimeMsg | DurationMsg) -> float:
    """A ``builtin_interfaces/Time`` or ``Duration`` in seconds [s].

    A time since 1970 resolves 0.24 µs as a float: use :func:`stamp_nanoseconds` for
    differences.

    Args:
        stamp: the time or duration.
    """
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def stamp_nanoseconds(stamp: TimeMsg | DurationMsg) -> int:
    """A ``builtin_interfaces/Time`` or ``Duration`` in integer nanoseconds [ns].

    Args:
        stamp: the time or duration.
    """
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def time_message(seconds: float) -> TimeMsg:
    """``builtin_interfaces/Time`` of ``seconds`` >= 0 [s], rounded to the nanosecond.

    Args:
        seconds: the time [s], >= 0.
    """
    total = round(seconds * 1e9)
    if total < 0:
        raise MessageError(f"a ROS time cannot be negative, got {seconds} s")
    return TimeMsg(sec=total // 1_000_000_000, nanosec=total % 1_000_000_000)


# ----------------------------------------------------------------------- joint state
class JointOrder:
    """Reads a ``JointState`` into the arm's joint order, and writes commands in another.

    Messages may list joints in any order and more joints than the arm's (a gripper,
    another arm); the index map of a message's name list is computed once and reused
    while the names stay the same.

    Args:
        arm_joints: the arm's joint names, base to tip, shape (nv,).
        command_joints: the order of the command array (the forward command
            controller's ``joints`` parameter); default the arm's order.

    Raises:
        MessageError: ``command_joints`` is not a permutation of ``arm_joints``.
    """

    def __init__(
        self, arm_joints: Sequence[str], command_joints: Sequence[str] | None = None
    ) -> None:
        self.arm_joints = tuple(arm_joints)
        self.command_joints = tuple(command_joints) if command_joints else self.arm_joints
        if sorted(self.command_joints) != sorted(self.arm_joints):
            missing = sorted(set(self.arm_joints) - set(self.command_joints))
            unknown = sorted(set(self.command_joints) - set(self.arm_joints))
            raise MessageError(
                f"the command joints must be the arm's joints in some order: missing "
                f"{missing}, not the arm's {unknown} (the arm's: {list(self.arm_joints)})"
            )
        position = {name: k for k, name in enumerate(self.arm_joints)}
        self._to_command = np.array([position[name] for name in self.command_joints])
        self._names: tuple[str, ...] | None = None
        self._index = np.zeros(0, dtype=int)

    @property
    def nv(self) -> int:
        """Number of joints."""
        return len(self.arm_joints)

    def _indices(self, names: Sequence[str]) -> np.ndarray:
        key = tuple(names)
        if key != self._names:
            where = {name: k for k, name in enumerate(key)}
            missing = [name for name in self.arm_joints if name not in where]
            if missing:
                raise MessageError(
                    f"the joint state lacks the arm's joints {missing} (it has {list(key)})"
                )
            self._index = np.array([where[name] for name in self.arm_joints])
            self._names = key
        return self._index

    def state(self, message: JointState) -> tuple[np.ndarray, np.ndarray]:
        """(q, q̇) of the arm's joints, shapes (nv,) [rad or m], (nv,) [rad/s or m/s].

        Args:
            message: the arm's joint state (any order, any other joints).

        Raises:
            MessageError: a joint missing, position or velocity arrays shorter than
                the names, or a non-finite value.
        """
        count = len(message.name)
        if len(message.position) != count or len(message.velocity) != count:
            raise MessageError(
                f"the joint state has {count} names, {len(message.position)} positions and "
                f"{len(message.velocity)} velocities: the controller needs one position and "
                "one velocity per name"
            )
        index = self._indices(message.name)
        q = np.asarray(message.position, dtype=float)[index]
        v = np.asarray(message.velocity, dtype=float)[index]
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            raise MessageError(f"the joint state is not finite: q = {q}, q̇ = {v}")
        return q, v

    def state_message(
        self, q: np.ndarray, v: np.ndarray, effort: np.ndarray, stamp: float
    ) -> JointState:
        """A ``JointState`` of the arm's joints in the arm's order (q, q̇, effort [N m]).

        Args:
            q: joint positions, shape (nv,) [rad or m].
            v: joint velocities, shape (nv,) [rad/s or m/s].
            effort: joint efforts, shape (nv,) [N m or N].
            stamp: the message's stamp [s].
        """
        message = JointState()
        message.header.stamp = time_message(stamp)
        message.name = list(self.arm_joints)
        message.position = q.tolist()
        message.velocity = v.tolist()
        message.effort = effort.tolist()
        return message

    def to_command_order(self, command: np.ndarray) -> np.ndarray:
        """A command in the arm's order, shape (nv,), rearranged to the command order.

        Args:
            command: the command in the arm's order, shape (nv,).
        """
        return command[self._to_command]

    def from_command_order(self, data: Sequence[float]) -> np.ndarray:
        """A command array in the command order, shape (nv,), back in the arm's order.

        Args:
            data: the command in the command order, nv entries.

        Raises:
            MessageError: not nv entries, or not finite.
        """
        values = np.asarray(data, dtype=float)
        if values.shape != (self.nv,):
            raise MessageError(
                f"the command has {values.size} entries, the arm {self.nv} joints "
                f"({list(self.command_joints)})"
            )
        if not np.all(np.isfinite(values)):
            raise MessageError(f"the command is not finite: {values}")
        arm = np.empty(self.nv)
        arm[self._to_command] = values
        return arm


def command_message(command: np.ndarray) -> Float64MultiArray:
    """The forward command controller's message: ``data`` only, shape (nv,) [N m].

    Args:
        command: the torque command, shape (nv,) [N m].
    """
    message = Float64MultiArray()
    message.data = command.tolist()
    return message


# ------------------------------------------------------------------------------ poses
def _rotation(quaternion: Quaternion, where: str) -> np.ndarray:
    xyzw = np.array([quaternion.x, quaternion.y, quaternion.z, quaternion.w], dtype=float)
    norm = float(np.linalg.norm(xyzw))
    if not math.isfinite(norm) or abs(norm - 1.0) > QUATERNION_TOLERANCE:
        raise MessageError(
            f"{where}: the orientation must be a unit quaternion (x, y, z, w) within "
            f"{QUATERNION_TOLERANCE:g}, got {xyzw.tolist()} of norm {norm:.6g}"
        )
    return Rotation.from_quat(xyzw / norm).as_matrix()


def pose_arrays(pose: Pose | Transform, where: str = "pose") -> tuple[np.ndarray, np.ndarray]:
    """(position (3,) [m], rotation tool -> frame (3, 3)) of a ``Pose`` or ``Transform``.

    Args:
        pose: the message.
        where: what the message is, for the error message.

    Raises:
        MessageError: a non-finite position or a quaternion that is not unit.
    """
    if isinstance(pose, Transform):
        point, quaternion = pose.translation, pose.rotation
    else:
        point, quaternion = pose.position, pose.orientation
    position = np.array([point.x, point.y, point.z], dtype=float)
    if not np.all(np.isfinite(position)):
        raise MessageError(f"{where}: the position is not finite: {position.tolist()}")
    return position, _rotation(quaternion, where)


def pose_message(
    position: np.ndarray, rotation: np.ndarray, stamp: float, frame_id: str
) -> PoseStamped:
    """A ``PoseStamped`` of a position (3,) [m] and rotation (3, 3) at ``stamp`` [s].

    Args:
        position: position, shape (3,) [m].
        rotation: rotation tool -> frame, shape (3, 3).
        stamp: the message's stamp [s].
        frame_id: the frame the pose is in.
    """
    message = PoseStamped()
    message.header.stamp = time_message(stamp)
    message.header.frame_id = frame_id
    message.pose.position.x, message.pose.position.y, message.pose.position.z = (
        float(x) for x in position
    )
    x, y, z, w = Rotation.from_matrix(rotation).as_quat()
    orientation = message.pose.orientation
    orientation.x, orientation.y = float(x), float(y)
    orientation.z, orientation.w = float(z), float(w)
    return message


def path_message(reference: Reference, times: np.ndarray, frame_id: str) -> Path:
    """A ``nav_msgs/Path`` of ``reference`` sampled at ``times`` (M,) [s] (its stamps).

    The reference must have an orientation (a position-only one is given the identity).

    Args:
        reference: the reference sampled.
        times: the sample times, shape (M,) [s].
        frame_id: the frame the poses are in (the arm's base).
    """
    positions, _, rotations, _ = reference.evaluate(np.asarray(times, dtype=float))
    message = Path()
    message.header.frame_id = frame_id
    message.header.stamp = time_message(float(times[0]))
    for k, t in enumerate(np.asarray(times, dtype=float)):
        rotation = np.eye(3) if rotations is None else rotations[k]
        message.poses.append(pose_message(positions[k], rotation, float(t), frame_id))
    return message


# ------------------------------------------------------------------------ references
@dataclass(frozen=True)
class TimedReference:
    """A reference on the controller's clock: ``reference`` at ``t - start``.

    Attributes:
        reference: a pose reference (base frame), its own time from 0 [s].
        start: the clock time [ns] of the reference's time 0 (a ROS time, e.g. a stamp).
        source: what message it came from (``"pose"``, ``"path"``, ``"trajectory"``,
            ``"hold"``), for the diagnostics.
    """

    reference: Reference
    start: int
    source: str

    def time(self, clock: int) -> float:
        """The reference's own time [s] at a clock time [ns].

        Args:
            clock: a clock time [ns].
        """
        return 1e-9 * (clock - self.start)


def _check_frame(frame_id: str, base: str, where: str) -> None:
    if frame_id not in ("", base):
        raise MessageError(
            f"{where} is in frame {frame_id!r}, the controller's base is {base!r}: send "
            "references in the base frame (or with an empty frame_id)"
        )


def _waypoints(
    times: np.ndarray, positions: np.ndarray, rotations: np.ndarray, where: str
) -> Reference:
    if times.size == 1:
        return ConstantPose(positions[0], rotations[0])
    steps = np.diff(times)
    if np.any(steps <= 0.0):
        k = int(np.argmax(steps <= 0.0))
        raise MessageError(
            f"{where}: the times must increase strictly, got {times[k]:.9f} s then "
            f"{times[k + 1]:.9f} s at points {k} and {k + 1}"
        )
    return Waypoints(times, positions, rotations)


def path_reference(message: Path, base: str) -> TimedReference:
    """A ``nav_msgs/Path`` with stamps as a reference (a spline through its poses).

    The reference's time 0 is the first pose's stamp (the times of the others are
    differences of integer stamps: exact to the nanosecond); a single pose is a set point
    from its stamp on. Held at the last pose after the last stamp.

    Args:
        message: the path; every pose stamped, stamps strictly increasing.
        base: the controller's base link (the frame the poses must be in).

    Raises:
        MessageError: no pose, stamps not strictly increasing (a path without stamps
            has them all zero), another frame, a bad quaternion.
    """
    if not message.poses:
        raise MessageError("the path has no pose")
    _check_frame(message.header.frame_id, base, "the path")
    count = len(message.poses)
    stamps = [stamp_nanoseconds(stamped.header.stamp) for stamped in message.poses]
    start = stamps[0]
    times = 1e-9 * np.array([stamp - start for stamp in stamps], dtype=float)
    positions = np.empty((count, 3))
    rotations = np.empty((count, 3, 3))
    for k, stamped in enumerate(message.poses):
        _check_frame(stamped.header.frame_id, base, f"pose {k} of the path")
        positions[k], rotations[k] = pose_arrays(stamped.pose, f"pose {k} of the path")
    return TimedReference(_waypoints(times, positions, rotations, "the path"), start, "path")


def trajectory_reference(message: MultiDOFJointTrajectory, base: str, now: int) -> TimedReference:
    """A ``MultiDOFJointTrajectory`` of the tool's pose as a reference.

    Args:
        message: one multi-DOF joint (the tool), each point with one transform.
        base: the controller's base link (the frame of the header).
        now: the clock time [ns] used where ``header.stamp`` is zero ("on receipt").

    Raises:
        MessageError: no point, not exactly one transform per point, times not
            strictly increasing, another frame, a bad quaternion.
    """
    if not message.points:
        raise MessageError("the trajectory has no point")
    _check_frame(message.header.frame_id, base, "the trajectory")
    count = len(message.points)
    times = np.empty(count)
    positions = np.empty((count, 3))
    rotations = np.empty((count, 3, 3))
    for k, point in enumerate(message.points):
        if len(point.transforms) != 1:
            raise MessageError(
                f"point {k} of the trajectory has {len(point.transforms)} transforms: the "
                "controller tracks one tool, one transform per point"
            )
        times[k] = stamp_seconds(point.time_from_start)
        positions[k], rotations[k] = pose_arrays(
            point.transforms[0], f"point {k} of the trajectory"
        )
    stamp = stamp_nanoseconds(message.header.stamp)
    start = now if stamp == 0 else stamp
    return TimedReference(
        _waypoints(times, positions, rotations, "the trajectory"), start, "trajectory"
    )
