"""Straight moves and set points: a line at constant speed, a minimum-jerk move, a pose."""

from __future__ import annotations

import numpy as np

from .._checks import as_vector
from ..errors import ParameterError
from ._inputs import _fixed, _positive, _rotation, _scalar
from .base import Reference, _Arrays

__all__ = ["ConstantPose", "Line", "MinimumJerk"]


class Line(Reference):
    """A straight line at constant velocity from ``start`` to ``end``, then hold.

    ``p = start`` for ``t < t0``; ``p = start + (t - t0) / D (end - start)`` for
    ``t0 <= t < t0 + D``; ``p = end`` afterwards. The velocity is
    ``(end - start) / D`` on ``[t0, t0 + D)`` and zero elsewhere: it steps at both
    ends (use :class:`MinimumJerk` for a smooth start and stop).

    Args:
        start: Start position, shape (3,) [m].
        end: End position, shape (3,) [m].
        duration: Travel time ``D`` [s], > 0.
        start_time: Time ``t0`` at which the motion starts [s].
    """

    def __init__(
        self, start: object, end: object, duration: float, start_time: float = 0.0
    ) -> None:
        self.start = as_vector("start", start, 3)
        self.end = as_vector("end", end, 3)
        self.duration = _positive("duration", duration)
        self.start_time = _scalar("start_time", start_time)

    @classmethod
    def with_speed(cls, start: object, end: object, speed: float, start_time: float = 0.0) -> Line:
        """Build a line travelled at a given constant speed.

        Args:
            start: Start position, shape (3,) [m].
            end: End position, shape (3,) [m], different from ``start``.
            speed: Speed along the line [m/s], > 0.
            start_time: Time at which the motion starts [s].

        Returns:
            The line, with ``duration = |end - start| / speed``.

        Raises:
            ParameterError: ``speed <= 0`` or ``start == end``.
        """
        begin = as_vector("start", start, 3)
        finish = as_vector("end", end, 3)
        rate = _positive("speed", speed)
        distance = float(np.linalg.norm(finish - begin))
        if distance == 0.0:
            raise ParameterError("start and end coincide; a set point is a ConstantPose")
        return cls(begin, finish, distance / rate, start_time)

    def evaluate(self, times: np.ndarray) -> _Arrays:
        """The reference at ``times`` (see :meth:`Reference.evaluate`).

        Args:
            times: times, shape (K,) [s], finite.
        """
        elapsed = times - self.start_time
        moving = (elapsed >= 0.0) & (elapsed < self.duration)
        fraction = np.clip(elapsed / self.duration, 0.0, 1.0)
        delta = self.end - self.start
        positions = self.start + fraction[:, None] * delta
        velocities = np.where(moving[:, None], delta / self.duration, 0.0)
        return positions, velocities, None, None


class MinimumJerk(Reference):
    """A minimum-jerk straight-line move from ``start`` to ``goal``, then hold.

    ``p = start + s(tau) (goal - start)``, ``tau = clip((t - t0) / D, 0, 1)``,
    ``s = 10 tau^3 - 15 tau^4 + 6 tau^5``: the quintic with zero velocity and
    acceleration at both ends, so position is C2 for all ``t`` (holding ``start`` before
    ``t0`` and ``goal`` after ``t0 + D``).

    Args:
        start: Start position, shape (3,) [m].
        goal: Goal position, shape (3,) [m].
        duration: Move time ``D`` [s], > 0.
        start_time: Time ``t0`` at which the move starts [s].
    """

    def __init__(
        self, start: object, goal: object, duration: float, start_time: float = 0.0
    ) -> None:
        self.start = as_vector("start", start, 3)
        self.goal = as_vector("goal", goal, 3)
        self.duration = _positive("duration", duration)
        self.start_time = _scalar("start_time", start_time)

    def evaluate(self, times: np.ndarray) -> _Arrays:
        """The reference at ``times`` (see :meth:`Reference.evaluate`).

        Args:
            times: times, shape (K,) [s], finite.
        """
        tau = np.clip((times - self.start_time) / self.duration, 0.0, 1.0)
        shape = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        rate = 30.0 * tau**2 * (1.0 - tau) ** 2 / self.duration
        delta = self.goal - self.start
        positions = self.start + shape[:, None] * delta
        velocities = rate[:, None] * delta
        return positions, velocities, None, None


class ConstantPose(Reference):
    """A set point: fixed position and optionally fixed rotation, zero velocities.

    Args:
        position: Position, shape (3,) [m].
        rotation: Rotation tool -> base, shape (3, 3), projected onto SO(3); or None.
    """

    def __init__(self, position: object, rotation: object | None = None) -> None:
        self.position = as_vector("position", position, 3)
        self.rotation = None if rotation is None else _rotation("rotation", rotation)

    @property
    def has_orientation(self) -> bool:
        """True if a rotation was given."""
        return self.rotation is not None

    def evaluate(self, times: np.ndarray) -> _Arrays:
        """The reference at ``times`` (see :meth:`Reference.evaluate`).

        Args:
            times: times, shape (K,) [s], finite.
        """
        count = times.size
        positions = np.repeat(self.position[None], count, axis=0)
        return (positions, np.zeros((count, 3)), *_fixed(self.rotation, count))
