"""References that drive an arm into its limits (the ``limits`` scenarios of the comparison).

Each function returns ``(reference, q0, duration)``: a reference that a controller
without limits would follow past a joint's range or speed limit, the start
configuration [rad] and the run's length [s].

* :func:`joint_limit_reference`: a tool pose that only a joint beyond its range reaches
  (the Panda's joint 4 folded past −3.0718 rad): the pose of the arm with that joint
  set ``beyond`` [rad] past its limit, reached by a minimum-jerk move.
* :func:`speed_limit_reference`: a tool rotation about a wrist joint's axis faster than
  that joint may turn (the UR5's last wrist joint at ``factor`` × its speed limit).
* :func:`out_of_reach_reference`: a target beyond the reach along the tool's direction
  from the base.
"""

from __future__ import annotations

import numpy as np

from ..arm import Arm
from ..defaults import arm_reach, start_configuration
from ..references import ConstantPose, MinimumJerk, PosePath, Reference, Waypoints


def _tool_pose(arm: Arm, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    placement = arm.frame_placement(q)
    return np.array(placement.translation), np.array(placement.rotation)


def joint_limit_reference(
    arm: Arm,
    joint: int = 3,
    *,
    side: str = "lower",
    start: float = 0.5,
    beyond: float = 0.15,
    move_time: float = 0.6,
    hold_time: float = 0.6,
) -> tuple[Reference, np.ndarray, float]:
    """The tool sent to where ``joint`` would be ``beyond`` [rad] past one of its limits.

    The start is the arm's start configuration with ``joint`` ``start`` [rad] inside its
    ``side`` (``"lower"`` or ``"upper"``) limit; the goal pose is the tool's pose with
    ``joint`` ``beyond`` past it (every other joint unchanged); a minimum-jerk move of
    ``move_time`` [s] with the rotation slerped, then held for ``hold_time`` [s]. For
    the Panda's joint 4 (elbow) and its lower limit the goal brings the wrist nearer the
    shoulder than the elbow can fold: no configuration inside the ranges reaches it.

    Args:
        arm: the arm.
        joint: index of the joint driven past its limit.
        side: ``"lower"`` or ``"upper"``: which limit.
        start: how far inside the limit the joint starts [rad].
        beyond: how far past the limit the goal would put the joint [rad].
        move_time: duration of the move [s].
        hold_time: how long the goal is held after the move [s].
    """
    q0 = np.array(start_configuration(arm, "pose"))
    sign = -1.0 if side == "lower" else 1.0
    limit = float(arm.lower_limits[joint] if side == "lower" else arm.upper_limits[joint])
    q0[joint] = limit - sign * start
    goal = q0.copy()
    goal[joint] = limit + sign * beyond
    p0, R0 = _tool_pose(arm, q0)
    p1, R1 = _tool_pose(arm, goal)
    path = PosePath(MinimumJerk(p0, p1, move_time), [0.0, move_time], np.stack((R0, R1)))
    return path, q0, move_time + hold_time


def speed_limit_reference(
    arm: Arm, joint: int | None = None, *, factor: float = 1.5, turn: float = 1.5
) -> tuple[Reference, np.ndarray, float]:
    """The tool turned about ``joint``'s axis (default the last) at ``factor`` × its limit.

    The tool's position held, its rotation that of the arm turning ``joint`` alone by
    ``turn`` [rad] at ``factor`` times the joint's speed limit (constant rate after a
    short start), then held.

    Args:
        arm: the arm.
        joint: index of the joint whose axis the tool turns about; default the last.
        factor: the turning rate over the joint's speed limit.
        turn: the angle turned [rad].
    """
    joint = arm.nv - 1 if joint is None else joint
    q0 = np.array(start_configuration(arm, "pose"))
    speed = float(arm.velocity_limits[joint]) * factor
    move = turn / speed
    times = np.linspace(0.0, move, 9)
    rotations = []
    positions = []
    for t in times:
        q = q0.copy()
        q[joint] += speed * t
        p, R = _tool_pose(arm, q)
        rotations.append(R)
        positions.append(p)
    reference = Waypoints(times, np.array(positions), rotations=np.array(rotations))
    return reference, q0, move + 0.4


def out_of_reach_reference(
    arm: Arm, *, factor: float = 1.3, move_time: float = 0.8
) -> tuple[Reference, np.ndarray, float]:
    """A position target ``factor`` × the reach from the base, along the tool's direction.

    Args:
        arm: the arm.
        factor: distance of the target from the base, in reaches (> 1: out of reach).
        move_time: duration of the move to the target [s].
    """
    q0 = np.array(start_configuration(arm, "position"))
    p0 = _tool_pose(arm, q0)[0]
    direction = p0 / max(float(np.linalg.norm(p0)), 1e-9)
    goal = direction * factor * arm_reach(arm)
    return MinimumJerk(p0, goal, move_time), q0, move_time + 0.6


def hold_reference(arm: Arm, q0: np.ndarray) -> Reference:
    """The tool held where it is at ``q0`` (pose).

    Args:
        arm: the arm.
        q0: the configuration whose tool pose is held, shape (nq,) [rad].
    """
    p, R = _tool_pose(arm, q0)
    return ConstantPose(p, R)


__all__ = [
    "hold_reference",
    "joint_limit_reference",
    "out_of_reach_reference",
    "speed_limit_reference",
]
