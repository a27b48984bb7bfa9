"""A stream of stamped poses (``geometry_msgs/PoseStamped``) as a reference.

Between two poses of a stream the controller still needs the pose and its velocity at
every sample. From the last two poses (p0, R0) at t0 and (p1, R1) at t1 the stream
reference is the constant-velocity motion through the last one,

    p(t) = p1 + v (t − t1),            v = (p1 − p0) / (t1 − t0)
    R(t) = exp([ω]ₓ (t − t1)) R1,      ω = log(R1 R0ᵀ) / (t1 − t0)  (base frame)

extrapolated for at most ``extrapolation`` seconds after t1 and held (zero velocity)
from then on; before t1 it is the last pose held. It is exact for a stream of a motion
at constant linear and angular velocity, whatever its rate. A first pose, or one that
follows the previous after more than ``extrapolation`` (the stream paused), is a set
point: zero velocity.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from .._checks import positive_float
from ..references import Reference
from .messages import TimedReference

__all__ = ["DEFAULT_EXTRAPOLATION", "ConstantVelocityPose", "PoseStream"]

DEFAULT_EXTRAPOLATION = 0.05
"""Longest extrapolation after the last pose of a stream [s] (then the pose is held)."""


class ConstantVelocityPose(Reference):
    """From time 0: a pose moving at constant velocity for ``duration``, then held.

    Args:
        position: p at time 0, shape (3,) [m].
        rotation: R at time 0, tool -> base, shape (3, 3).
        velocity: v, shape (3,) [m/s].
        angular_velocity: ω in the base frame, shape (3,) [rad/s].
        duration: how long the motion lasts [s], >= 0; held before 0 and after it.
    """

    def __init__(
        self,
        position: np.ndarray,
        rotation: np.ndarray,
        velocity: np.ndarray,
        angular_velocity: np.ndarray,
        duration: float,
    ) -> None:
        self.position = np.array(position, dtype=float)
        self.rotation = np.array(rotation, dtype=float)
        self.velocity = np.array(velocity, dtype=float)
        self.angular_velocity = np.array(angular_velocity, dtype=float)
        self.duration = float(duration)

    @property
    def has_orientation(self) -> bool:
        """Always True."""
        return True

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, ...]:  # type: ignore[override]
        """The reference at ``times`` (see :meth:`Reference.evaluate`).

        Args:
            times: times, shape (K,) [s], finite.
        """
        tau = np.clip(times, 0.0, self.duration)
        moving = ((times >= 0.0) & (times < self.duration))[:, None]
        positions = self.position + tau[:, None] * self.velocity
        turns = Rotation.from_rotvec(tau[:, None] * self.angular_velocity)
        rotations = (turns * Rotation.from_matrix(self.rotation)).as_matrix().reshape(-1, 3, 3)
        velocities = np.where(moving, self.velocity, 0.0)
        omegas = np.where(moving, self.angular_velocity, 0.0)
        return positions, velocities, rotations, omegas


class PoseStream:
    """Turns each new stamped pose of a stream into a :class:`TimedReference`.

    Args:
        extrapolation: longest extrapolation after the last pose [s], > 0.
    """

    def __init__(self, extrapolation: float = DEFAULT_EXTRAPOLATION) -> None:
        self.extrapolation = positive_float("extrapolation", extrapolation)
        self._last: tuple[int, np.ndarray, np.ndarray] | None = None

    def reset(self) -> None:
        """Forget the previous pose: the next one is a set point."""
        self._last = None

    def add(self, stamp: int, position: np.ndarray, rotation: np.ndarray) -> TimedReference:
        """The reference after the pose (position (3,) [m], rotation (3, 3)) at ``stamp`` [ns].

        A pose stamped at or before the previous one restarts the stream (set point).

        Args:
            stamp: the pose's stamp [ns].
            position: position, shape (3,) [m].
            rotation: rotation tool -> base, shape (3, 3).
        """
        velocity, omega = np.zeros(3), np.zeros(3)
        last = self._last
        if last is not None:
            gap = 1e-9 * (stamp - last[0])
            if 0.0 < gap <= self.extrapolation:
                velocity = (position - last[1]) / gap
                step = Rotation.from_matrix(rotation) * Rotation.from_matrix(last[2]).inv()
                omega = step.as_rotvec() / gap
        self._last = (stamp, np.array(position, dtype=float), np.array(rotation, dtype=float))
        moving = bool(np.any(velocity) or np.any(omega))
        motion = ConstantVelocityPose(
            position, rotation, velocity, omega, self.extrapolation if moving else 0.0
        )
        return TimedReference(motion, stamp, "pose")
