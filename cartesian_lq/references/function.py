"""A reference computed by a user function, one time at a time."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .._checks import as_vector
from ..errors import ParameterError, ShapeError
from ._inputs import _rotation
from .base import Reference, _Arrays

__all__ = ["CallableReference"]


class CallableReference(Reference):
    """A reference computed by a user function, one time at a time.

    ``fn(t)`` takes a time [s] (a Python float) and returns ``(position, velocity)``,
    shapes (3,) [m] and (3,) [m/s], or, if ``returns_orientation``, ``(position,
    velocity, rotation, angular_velocity)`` with shapes (3, 3) and (3,) [rad/s], the
    angular velocity in the base frame. Every result is checked for shape, finiteness
    and (for rotations) orthonormality; that the velocities are the derivatives is the
    function's responsibility.

    Args:
        fn: The function.
        returns_orientation: Whether ``fn`` returns a rotation and angular velocity.

    Raises:
        ParameterError: ``fn`` is not callable.
    """

    def __init__(
        self, fn: Callable[[float], tuple[Any, ...]], returns_orientation: bool = False
    ) -> None:
        if not callable(fn):
            raise ParameterError(f"fn must be callable, got {type(fn).__name__}")
        self.fn = fn
        self.returns_orientation = bool(returns_orientation)

    @property
    def has_orientation(self) -> bool:
        """True if ``fn`` returns a rotation and an angular velocity."""
        return self.returns_orientation

    def evaluate(self, times: np.ndarray) -> _Arrays:
        """The reference at ``times`` (see :meth:`Reference.evaluate`).

        Args:
            times: times, shape (K,) [s], finite.
        """
        expected = 4 if self.returns_orientation else 2
        count = times.size
        positions = np.empty((count, 3))
        velocities = np.empty((count, 3))
        rotations = np.empty((count, 3, 3)) if self.returns_orientation else None
        omegas = np.empty((count, 3)) if self.returns_orientation else None
        for k, time in enumerate(times.tolist()):
            result = self.fn(time)
            if not isinstance(result, tuple | list) or len(result) != expected:
                found = len(result) if isinstance(result, tuple | list) else type(result).__name__
                raise ShapeError(
                    f"fn({time}) must return a tuple of {expected} arrays, got {found}"
                )
            where = f"fn({time})"
            positions[k] = as_vector(f"position returned by {where}", result[0], 3)
            velocities[k] = as_vector(f"velocity returned by {where}", result[1], 3)
            if rotations is not None and omegas is not None:
                rotations[k] = _rotation(f"rotation returned by {where}", result[2])
                omegas[k] = as_vector(f"angular velocity returned by {where}", result[3], 3)
        return positions, velocities, rotations, omegas
