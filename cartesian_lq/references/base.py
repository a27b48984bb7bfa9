"""What every reference is: :class:`Reference`, and what it returns, samples and windows."""

from __future__ import annotations

import operator
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from .._checks import as_array, as_vector
from ..errors import NonFiniteError, ParameterError, PreviewWindowError, ShapeError
from ._inputs import _positive, _readonly, _rotation, _scalar

__all__ = ["Reference", "ReferenceSample", "ReferenceWindow"]

_Arrays = tuple[np.ndarray, np.ndarray, "np.ndarray | None", "np.ndarray | None"]
"""What :meth:`Reference.evaluate` returns: positions, velocities, rotations, rates."""


@dataclass(frozen=True, eq=False)
class ReferenceSample:
    """The reference at one instant, in the base frame. Arrays are read-only copies.

    Attributes:
        time: Time [s].
        position: Position, shape (3,) [m].
        velocity: Linear velocity ``dp/dt``, shape (3,) [m/s].
        rotation: Rotation tool -> base, shape (3, 3), or None for a position reference.
        angular_velocity: Angular velocity in the base frame, shape (3,) [rad/s], with
            ``dR/dt = [omega]_x R``; None exactly when ``rotation`` is None.
    """

    time: float
    position: np.ndarray
    velocity: np.ndarray
    rotation: np.ndarray | None = None
    angular_velocity: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "time", _scalar("time", self.time))
        for name, shape in (("position", (3,)), ("velocity", (3,))):
            value = np.array(as_array(name, getattr(self, name), shape))
            object.__setattr__(self, name, _readonly(value))
        if (self.rotation is None) != (self.angular_velocity is None):
            raise ShapeError("rotation and angular_velocity must be given together or not at all")
        if self.rotation is not None:
            rotation = np.array(as_array("rotation", self.rotation, (3, 3)))
            omega = np.array(as_array("angular_velocity", self.angular_velocity, (3,)))
            object.__setattr__(self, "rotation", _readonly(rotation))
            object.__setattr__(self, "angular_velocity", _readonly(omega))

    @property
    def has_orientation(self) -> bool:
        """True if the sample carries a rotation and an angular velocity."""
        return self.rotation is not None


@dataclass(frozen=True, eq=False)
class ReferenceWindow:
    """The reference at ``N + 1`` instants (a preview window), in the base frame.

    Arrays are read-only copies; ``len(window)`` is ``N + 1``, ``window[k]`` is the
    :class:`ReferenceSample` at ``times[k]``.

    Attributes:
        times: Times, shape (N+1,) [s].
        positions: Positions, shape (N+1, 3) [m].
        velocities: Linear velocities, shape (N+1, 3) [m/s].
        rotations: Rotations tool -> base, shape (N+1, 3, 3), or None.
        angular_velocities: Angular velocities in the base frame, shape (N+1, 3)
            [rad/s], or None exactly when ``rotations`` is None.
    """

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    rotations: np.ndarray | None = None
    angular_velocities: np.ndarray | None = None

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=float)
        if times.ndim != 1 or times.size < 1:
            raise ShapeError(f"times must have shape (N+1,) with N >= 0, got {times.shape}")
        count = times.size
        object.__setattr__(self, "times", _readonly(np.array(as_vector("times", times, count))))
        for name, shape in (("positions", (count, 3)), ("velocities", (count, 3))):
            value = np.array(as_array(name, getattr(self, name), shape))
            object.__setattr__(self, name, _readonly(value))
        if (self.rotations is None) != (self.angular_velocities is None):
            raise ShapeError(
                "rotations and angular_velocities must be given together or not at all"
            )
        if self.rotations is not None:
            rotations = np.array(as_array("rotations", self.rotations, (count, 3, 3)))
            omegas = np.array(as_array("angular_velocities", self.angular_velocities, (count, 3)))
            object.__setattr__(self, "rotations", _readonly(rotations))
            object.__setattr__(self, "angular_velocities", _readonly(omegas))

    def __len__(self) -> int:
        return int(self.times.size)

    def __getitem__(self, index: int) -> ReferenceSample:
        k = operator.index(index)
        if not -len(self) <= k < len(self):
            raise IndexError(f"sample {k} of a window of {len(self)}")
        return self._sample_view(k % len(self))

    def _sample_view(self, k: int) -> ReferenceSample:
        """Sample k as read-only views of this window's checked arrays (no copy, no check)."""
        sample = object.__new__(ReferenceSample)
        rotations, omegas = self.rotations, self.angular_velocities
        set_field = object.__setattr__
        set_field(sample, "time", float(self.times[k]))
        set_field(sample, "position", self.positions[k])
        set_field(sample, "velocity", self.velocities[k])
        set_field(sample, "rotation", None if rotations is None else rotations[k])
        set_field(sample, "angular_velocity", None if omegas is None else omegas[k])
        return sample

    def segment(self, start: int, steps: int) -> ReferenceWindow:
        """Samples ``start .. start + steps`` as a window of read-only views (no copy).

        Args:
            start: index of the first sample, >= 0.
            steps: number of steps N >= 0; the segment has N + 1 samples.

        Raises:
            PreviewWindowError: the window holds fewer samples than asked for.
        """
        stop = start + steps + 1
        if start < 0 or steps < 0 or stop > len(self):
            raise PreviewWindowError(
                f"samples {start}..{stop - 1} asked of a window of {len(self)}"
            )
        window = object.__new__(ReferenceWindow)
        rotations, omegas = self.rotations, self.angular_velocities
        for name, value in (
            ("times", self.times[start:stop]),
            ("positions", self.positions[start:stop]),
            ("velocities", self.velocities[start:stop]),
            ("rotations", None if rotations is None else rotations[start:stop]),
            ("angular_velocities", None if omegas is None else omegas[start:stop]),
        ):
            object.__setattr__(window, name, value)
        return window

    @property
    def has_orientation(self) -> bool:
        """True if the window carries rotations and angular velocities."""
        return self.rotations is not None


class Reference(ABC):
    """A Cartesian reference, position and optionally orientation, in the base frame.

    Subclasses implement one vectorised method, :meth:`evaluate`, and override
    :attr:`has_orientation` if they return rotations. :meth:`sample` and :meth:`window`
    check their arguments and are built on it, so a window equals the stacked samples
    exactly.
    """

    @abstractmethod
    def evaluate(self, times: np.ndarray) -> _Arrays:
        """The reference at several times (the one method a subclass implements).

        :meth:`sample` and :meth:`window` call it with finite times; they check their
        arguments, this method need not.

        Args:
            times: Times, shape (K,) [s], finite.

        Returns:
            ``(positions, velocities, rotations, angular_velocities)`` of shapes (K, 3)
            [m], (K, 3) [m/s], (K, 3, 3) or None, (K, 3) [rad/s] or None: the rotations
            tool -> base and the angular velocities in the base frame, both None
            without orientation.
        """

    @property
    def has_orientation(self) -> bool:
        """True if samples carry a rotation and an angular velocity."""
        return False

    def sample(self, t: float) -> ReferenceSample:
        """Evaluate the reference at one time.

        Args:
            t: Time [s].

        Returns:
            The reference at ``t``.

        Raises:
            NonFiniteError: ``t`` is NaN or infinite.
            ShapeError: ``t`` is not a scalar.
        """
        time = _scalar("t", t)
        positions, velocities, rotations, omegas = self.evaluate(np.array([time]))
        if rotations is None or omegas is None:
            return ReferenceSample(time, positions[0], velocities[0])
        return ReferenceSample(time, positions[0], velocities[0], rotations[0], omegas[0])

    def window(self, t: float, dt: float, steps: int) -> ReferenceWindow:
        """Evaluate the reference at ``t + k dt`` for ``k = 0, ..., steps``.

        Args:
            t: First time [s].
            dt: Time step [s], > 0.
            steps: Number of steps ``N`` >= 0; the window has ``N + 1`` samples.

        Returns:
            The window, with ``times = t + dt * arange(steps + 1)``.

        Raises:
            NonFiniteError: ``t`` or ``dt`` is NaN or infinite.
            ParameterError: ``dt <= 0``, or ``steps`` is not an integer >= 0.
        """
        start = _scalar("t", t)
        step = _positive("dt", dt)
        if isinstance(steps, bool):
            raise ParameterError(f"steps must be an integer >= 0, got {steps!r}")
        try:
            count = operator.index(steps)
        except TypeError as error:
            raise ParameterError(f"steps must be an integer >= 0, got {steps!r}") from error
        if count < 0:
            raise ParameterError(f"steps must be an integer >= 0, got {count}")
        times = start + step * np.arange(count + 1, dtype=float)
        if not np.all(np.isfinite(times)):
            raise NonFiniteError(
                f"window times overflow: t = {start}, dt = {step}, steps = {count}"
            )
        positions, velocities, rotations, omegas = self.evaluate(times)
        return ReferenceWindow(times, positions, velocities, rotations, omegas)

    def with_orientation(self, rotation: object) -> Reference:
        """Return this position path with a fixed orientation, for 6-D pose tracking.

        The position and velocity are this reference's; the rotation is ``rotation``
        at all times and the angular velocity is zero. Any orientation this reference
        has is replaced.

        Args:
            rotation: Rotation tool -> base, shape (3, 3); projected onto SO(3).

        Returns:
            A reference with :attr:`has_orientation` True.

        Raises:
            ShapeError: ``rotation`` is not of shape (3, 3).
            NonFiniteError: ``rotation`` contains NaN or infinity.
            ParameterError: ``rotation`` is not orthonormal with det 1 within 1e-6.
        """
        from .interpolated import PosePath  # here: interpolated.py builds on this module

        return PosePath(self, [0.0], _rotation("rotation", rotation)[None])
