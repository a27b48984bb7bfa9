"""Cartesian references: where the tool should be, how fast it should move, over time.

A reference is given physically, in the arm's base frame:

* position ``p(t)`` [m], shape (3,),
* linear velocity ``v(t) = dp/dt`` [m/s], shape (3,),
* optionally a rotation ``R(t)``, shape (3, 3), mapping tool coordinates to base
  coordinates, and its angular velocity ``omega(t)`` [rad/s], shape (3,), expressed in
  the base frame, so that ``dR/dt = [omega]_x R``.

A controller later expresses these in its own task coordinates (Euler angles, charts...).
Every reference here returns a velocity that is the exact time derivative of its
position (and an angular velocity consistent with its rotation), so that the velocity
part of a tracking error never fights the position part.

Every position-only reference can be turned into a 6-D pose reference with a fixed
orientation by :meth:`Reference.with_orientation`; :class:`PosePath` attaches a
time-varying orientation to any position path.

Periodic references (:class:`PaperReference`, :class:`Circle`, :class:`FigureEight`,
:class:`Sinusoid`) take an optional ``ramp_time`` ``T_r`` [s]. The motion then runs on a
warped clock ``s(t)`` instead of ``t``: ``s = 0`` for ``t <= 0``;
``ds/dt = 10 tau^3 - 15 tau^4 + 6 tau^5`` with ``tau = t / T_r`` for ``0 < t < T_r``;
``ds/dt = 1`` (``s = t - T_r / 2``) afterwards. The path itself is unchanged (a circle
keeps its radius), it starts at rest at its ``t = 0`` point with zero acceleration, the
position is C3 in time, and after the ramp the motion lags the un-ramped one by
``T_r / 2``. The velocity returned includes the factor ``ds/dt``.
"""

from __future__ import annotations

import math
import operator
import warnings
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation, RotationSpline, Slerp

from ._checks import as_array, as_vector
from .errors import (
    CartesianLQDeprecationWarning,
    NonFiniteError,
    ParameterError,
    PreviewWindowError,
    ShapeError,
)

__all__ = [
    "CallableReference",
    "Circle",
    "ConstantPose",
    "FigureEight",
    "Line",
    "MinimumJerk",
    "PaperReference",
    "PosePath",
    "Reference",
    "ReferenceSample",
    "ReferenceWindow",
    "Sinusoid",
    "Waypoints",
    "plane_basis",
]

ROTATION_TOLERANCE = 1e-6
"""Largest accepted deviation of ``R^T R`` from ``I`` and of ``det R`` from 1."""

_Arrays = tuple[np.ndarray, np.ndarray, "np.ndarray | None", "np.ndarray | None"]


# --------------------------------------------------------------------------------------
# Input checks specific to references
# --------------------------------------------------------------------------------------


def _scalar(name: str, value: object) -> float:
    """Return ``value`` as a finite float; ShapeError if not a scalar, NonFiniteError."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ParameterError(f"{name} must be a real number, got {value!r}") from error
    if array.shape != ():
        raise ShapeError(f"{name} must be a scalar, got shape {array.shape}")
    number = float(array)
    if not math.isfinite(number):
        raise NonFiniteError(f"{name} must be finite, got {number}")
    return number


def _positive(name: str, value: object) -> float:
    number = _scalar(name, value)
    if number <= 0.0:
        raise ParameterError(f"{name} must be > 0, got {number}")
    return number


def _nonnegative(name: str, value: object) -> float:
    number = _scalar(name, value)
    if number < 0.0:
        raise ParameterError(f"{name} must be >= 0, got {number}")
    return number


def _rotation(name: str, value: object) -> np.ndarray:
    """Check a rotation matrix and return its projection onto SO(3).

    Raises:
        ShapeError: not of shape (3, 3).
        NonFiniteError: NaN or infinity.
        ParameterError: ``R^T R`` or ``det R`` deviates from ``I`` / 1 by more than
            :data:`ROTATION_TOLERANCE` (no dedicated error class exists for this).
    """
    matrix = as_array(name, value, (3, 3))
    deviation = float(np.max(np.abs(matrix.T @ matrix - np.eye(3))))
    determinant = float(np.linalg.det(matrix))
    if deviation > ROTATION_TOLERANCE or abs(determinant - 1.0) > ROTATION_TOLERANCE:
        raise ParameterError(
            f"{name} must be a rotation matrix (R^T R = I and det R = 1 within "
            f"{ROTATION_TOLERANCE:g}), got max|R^T R - I| = {deviation:.3g} and "
            f"det R = {determinant:.6g}"
        )
    left, _, right = np.linalg.svd(matrix)
    return left @ right


def _rotations(name: str, value: object, count: int) -> np.ndarray:
    if isinstance(value, Rotation):
        value = value.as_matrix()
    stack = as_array(name, value, (count, 3, 3))
    return np.stack([_rotation(f"{name}[{k}]", stack[k]) for k in range(count)])


def _increasing_times(name: str, value: object, minimum: int) -> np.ndarray:
    times = np.asarray(value, dtype=float)
    if times.ndim != 1 or times.size < minimum:
        raise ShapeError(
            f"{name} must have shape (M,) with M >= {minimum}, got shape {times.shape}"
        )
    times = as_vector(name, times, times.size)
    steps = np.diff(times)
    if np.any(steps <= 0.0):
        k = int(np.argmax(steps <= 0.0))
        raise ParameterError(
            f"{name} must be strictly increasing, got {name}[{k}] = {times[k]} "
            f"followed by {name}[{k + 1}] = {times[k + 1]}"
        )
    return times


def plane_basis(
    normal: object | None = None, axes: tuple[object, object] | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return a right-handed orthonormal basis ``(u, v, n)`` of a plane in the base frame.

    The plane is given either by its normal or by two in-plane axes, never both.

    * From ``normal``: ``n = normal / |normal|``; ``e`` is the base axis (x, y, z) with the
      smallest ``|n_i|`` (the first such axis on ties); ``u`` is ``e`` with its component
      along ``n`` removed, normalised; ``v = n x u``. The default normal (0, 0, 1) gives
      ``u = x``, ``v = y``; normal x gives ``u = y``, ``v = z``; normal y gives ``u = x``,
      ``v = -z``.
    * From ``axes = (a, b)``: Gram-Schmidt, ``u = a / |a|``, ``v`` = ``b`` minus its
      component along ``u``, normalised, and ``n = u x v``.

    Args:
        normal: Plane normal, shape (3,), any non-zero length. Default (0, 0, 1).
        axes: Two non-parallel in-plane directions, each of shape (3,).

    Returns:
        ``(u, v, n)``, each of shape (3,), unit length, with ``u x v = n``.

    Raises:
        ShapeError: A vector is not of shape (3,).
        NonFiniteError: A vector contains NaN or infinity.
        ParameterError: Both or a zero normal given, or the axes are (nearly) parallel.
    """
    if axes is not None:
        if normal is not None:
            raise ParameterError("give either normal or axes, not both")
        if len(axes) != 2:
            raise ShapeError(f"axes must be two vectors of shape (3,), got {len(axes)}")
        first = as_vector("axes[0]", axes[0], 3)
        second = as_vector("axes[1]", axes[1], 3)
        length = float(np.linalg.norm(first))
        if length <= 1e-12:
            raise ParameterError(f"axes[0] must be non-zero, got {first}")
        u = first / length
        rest = second - (second @ u) * u
        rest_length = float(np.linalg.norm(rest))
        if rest_length <= 1e-9 * max(float(np.linalg.norm(second)), 1e-300):
            raise ParameterError(f"axes must not be parallel, got {first} and {second}")
        v = rest / rest_length
        return u, v, np.cross(u, v)
    n = as_vector("normal", (0.0, 0.0, 1.0) if normal is None else normal, 3)
    length = float(np.linalg.norm(n))
    if length <= 1e-12:
        raise ParameterError(f"normal must be non-zero, got {n}")
    n = n / length
    axis = np.zeros(3)
    axis[int(np.argmin(np.abs(n)))] = 1.0
    u = axis - (axis @ n) * n
    u /= np.linalg.norm(u)
    return u, np.cross(n, u), n


def _ramp_clock(times: np.ndarray, ramp_time: float) -> tuple[np.ndarray, np.ndarray]:
    """Warped time ``s(t)`` and ``ds/dt`` for a C2 fade-in of length ``ramp_time``."""
    if ramp_time == 0.0:
        return times.copy(), np.ones_like(times)
    tau = np.clip(times / ramp_time, 0.0, 1.0)
    during = ramp_time * tau**4 * (2.5 - 3.0 * tau + tau**2)
    rate = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    after = times >= ramp_time
    clock = np.where(after, times - 0.5 * ramp_time, during)
    return clock, np.where(after, 1.0, rate)


def _skew_vee(matrix: np.ndarray) -> np.ndarray:
    return 0.5 * np.array(
        [matrix[2, 1] - matrix[1, 2], matrix[0, 2] - matrix[2, 0], matrix[1, 0] - matrix[0, 1]]
    )


def _readonly(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


# --------------------------------------------------------------------------------------
# Result types
# --------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------
# Base class
# --------------------------------------------------------------------------------------


class Reference(ABC):
    """A Cartesian reference, position and optionally orientation, in the base frame.

    Subclasses implement one vectorised method, :meth:`evaluate`, and override
    :attr:`has_orientation` if they return rotations. :meth:`sample` and :meth:`window`
    check their arguments and are built on it, so a window equals the stacked samples
    exactly.

    A subclass written for an earlier release that overrides ``_evaluate`` instead
    still works for this release: its ``_evaluate`` serves as :meth:`evaluate`, with a
    :class:`DeprecationWarning` when the class is defined.
    """

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        legacy = cls.__dict__.get("_evaluate")
        if legacy is not None and "evaluate" not in cls.__dict__:
            warnings.warn(
                f"{cls.__module__}.{cls.__qualname__} overrides Reference._evaluate, "
                "deprecated since 0.1 and removed in the next release: rename it to "
                "evaluate",
                CartesianLQDeprecationWarning,
                stacklevel=3,  # __init_subclass__, ABCMeta.__new__, the class statement
            )
            cls.evaluate = legacy  # type: ignore[method-assign]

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

    def _evaluate(self, times: np.ndarray) -> _Arrays:
        """Deprecated alias of :meth:`evaluate` (removed in the next release)."""
        warnings.warn(
            "Reference._evaluate is deprecated: call evaluate",
            CartesianLQDeprecationWarning,
            stacklevel=2,
        )
        return self.evaluate(times)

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
        return PosePath(self, [0.0], _rotation("rotation", rotation)[None])


def _fixed(rotation: np.ndarray | None, count: int) -> tuple[np.ndarray | None, np.ndarray | None]:
    if rotation is None:
        return None, None
    return np.repeat(rotation[None], count, axis=0), np.zeros((count, 3))


# --------------------------------------------------------------------------------------
# Position references
# --------------------------------------------------------------------------------------


class PaperReference(Reference):
    """The reference of the paper's four-link simulation (section 4), in the xy-plane.

    ``p(t) = [x0 + a sin(2 pi t / T - pi / 2), c t, 0]``, ``v(t) = dp/dt`` exactly:
    a fast sinusoid in x about ``x0`` and a slow constant speed in y. At ``t = 0`` the
    position is ``(x0 - a, 0, 0) = (1.873, 0, 0)`` m, which is where the paper's arm
    starts, but the velocity is ``(0, c, 0)``, a step for an arm starting at rest;
    ``ramp_time`` > 0 fades it in (see the module docstring).

    The paper's conclusion speaks of "an amplitude of 2 mm"; that contradicts its own
    formula, whose amplitude is 0.01 m = 10 mm. We use the formula.

    Args:
        x0: Centre of the x oscillation [m].
        amplitude: Amplitude ``a`` of the x oscillation [m].
        period: Period ``T`` of the x oscillation [s], > 0 (0.2 s = 5 Hz).
        y_speed: Speed ``c`` along y [m/s].
        ramp_time: Length of the C2 fade-in [s], >= 0; 0 (the paper) for none.
    """

    def __init__(
        self,
        x0: float = 1.883,
        amplitude: float = 0.01,
        period: float = 0.2,
        y_speed: float = 0.1,
        ramp_time: float = 0.0,
    ) -> None:
        self.x0 = _scalar("x0", x0)
        self.amplitude = _scalar("amplitude", amplitude)
        self.period = _positive("period", period)
        self.y_speed = _scalar("y_speed", y_speed)
        self.ramp_time = _nonnegative("ramp_time", ramp_time)

    def evaluate(self, times: np.ndarray) -> _Arrays:
        """The reference at ``times`` (see :meth:`Reference.evaluate`)."""
        clock, rate = _ramp_clock(times, self.ramp_time)
        omega = 2.0 * math.pi / self.period
        angle = omega * clock - 0.5 * math.pi
        positions = np.zeros((times.size, 3))
        velocities = np.zeros((times.size, 3))
        positions[:, 0] = self.x0 + self.amplitude * np.sin(angle)
        positions[:, 1] = self.y_speed * clock
        velocities[:, 0] = self.amplitude * omega * np.cos(angle) * rate
        velocities[:, 1] = self.y_speed * rate
        return positions, velocities, None, None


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
        """The reference at ``times`` (see :meth:`Reference.evaluate`)."""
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
        """The reference at ``times`` (see :meth:`Reference.evaluate`)."""
        tau = np.clip((times - self.start_time) / self.duration, 0.0, 1.0)
        shape = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        rate = 30.0 * tau**2 * (1.0 - tau) ** 2 / self.duration
        delta = self.goal - self.start
        positions = self.start + shape[:, None] * delta
        velocities = rate[:, None] * delta
        return positions, velocities, None, None


class _PlanarPeriodic(Reference):
    """Shared parts of the periodic curves drawn in a plane (u, v) around a centre."""

    def __init__(
        self,
        center: object,
        period: float,
        normal: object | None,
        axes: tuple[object, object] | None,
        phase: float,
        ramp_time: float,
    ) -> None:
        self.center = as_vector("center", center, 3)
        self.period = _positive("period", period)
        self.u, self.v, self.normal = plane_basis(normal, axes)
        self.phase = _scalar("phase", phase)
        self.ramp_time = _nonnegative("ramp_time", ramp_time)

    def _angle(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Angle ``theta = 2 pi s / T + phase`` [rad] and ``d theta / dt`` [rad/s]."""
        clock, rate = _ramp_clock(times, self.ramp_time)
        omega = 2.0 * math.pi / self.period
        return omega * clock + self.phase, omega * rate


class Circle(_PlanarPeriodic):
    """A circle at constant speed, counter-clockwise about the plane normal.

    ``p = c + r (cos theta u + sin theta v)``, ``theta = 2 pi t / T + phase``, with
    ``(u, v, n)`` from :func:`plane_basis` (default: the xy-plane, starting on +x).

    Args:
        center: Centre ``c``, shape (3,) [m].
        radius: Radius ``r`` [m], > 0.
        period: Time per revolution ``T`` [s], > 0.
        normal: Plane normal, shape (3,); default (0, 0, 1). Not with ``axes``.
        phase: Angle at ``t = 0`` [rad], measured from ``u`` towards ``v``.
        axes: Two in-plane directions instead of ``normal`` (see :func:`plane_basis`).
        ramp_time: Length of the C2 fade-in [s], >= 0; 0 for none.
    """

    def __init__(
        self,
        center: object,
        radius: float,
        period: float,
        normal: object | None = None,
        phase: float = 0.0,
        axes: tuple[object, object] | None = None,
        ramp_time: float = 0.0,
    ) -> None:
        super().__init__(center, period, normal, axes, phase, ramp_time)
        self.radius = _positive("radius", radius)

    def evaluate(self, times: np.ndarray) -> _Arrays:
        """The reference at ``times`` (see :meth:`Reference.evaluate`)."""
        theta, rate = self._angle(times)
        cos, sin = np.cos(theta)[:, None], np.sin(theta)[:, None]
        positions = self.center + self.radius * (cos * self.u + sin * self.v)
        velocities = (self.radius * rate)[:, None] * (cos * self.v - sin * self.u)
        return positions, velocities, None, None


class FigureEight(_PlanarPeriodic):
    """A figure eight: the lemniscate of Gerono, i.e. the 1:2 Lissajous curve.

    ``p = c + a (sin theta u + sin theta cos theta v)``, ``theta = 2 pi t / T + phase``:
    ``2a`` wide along ``u``, ``a`` high along ``v``, crossing itself at ``c`` (where it
    is at ``t = 0`` for ``phase = 0``), one full eight per period.

    Args:
        center: Centre ``c`` (the crossing point), shape (3,) [m].
        size: Half width ``a`` along ``u`` [m], > 0.
        period: Time per eight ``T`` [s], > 0.
        normal: Plane normal, shape (3,); default (0, 0, 1). Not with ``axes``.
        phase: Angle at ``t = 0`` [rad].
        axes: Two in-plane directions instead of ``normal`` (see :func:`plane_basis`).
        ramp_time: Length of the C2 fade-in [s], >= 0; 0 for none.
    """

    def __init__(
        self,
        center: object,
        size: float,
        period: float,
        normal: object | None = None,
        phase: float = 0.0,
        axes: tuple[object, object] | None = None,
        ramp_time: float = 0.0,
    ) -> None:
        super().__init__(center, period, normal, axes, phase, ramp_time)
        self.size = _positive("size", size)

    def evaluate(self, times: np.ndarray) -> _Arrays:
        """The reference at ``times`` (see :meth:`Reference.evaluate`)."""
        theta, rate = self._angle(times)
        sin = np.sin(theta)[:, None]
        positions = self.center + self.size * (
            sin * self.u + (0.5 * np.sin(2.0 * theta))[:, None] * self.v
        )
        along = np.cos(theta)[:, None] * self.u + np.cos(2.0 * theta)[:, None] * self.v
        velocities = (self.size * rate)[:, None] * along
        return positions, velocities, None, None


class Sinusoid(Reference):
    """A sinusoid about a centre, per axis: ``p_i = c_i + A_i sin(2 pi t / T + phi_i)``.

    With a scalar phase the motion is a straight oscillation along the direction of
    ``A``, in any direction; a phase per axis gives ellipses (Lissajous 1:1) in any
    plane.

    Args:
        center: Centre ``c``, shape (3,) [m].
        amplitude: Amplitudes ``A``, shape (3,) [m].
        period: Period ``T`` [s], > 0.
        phase: Phase [rad], a scalar or shape (3,).
        ramp_time: Length of the C2 fade-in [s], >= 0; 0 for none.
    """

    def __init__(
        self,
        center: object,
        amplitude: object,
        period: float,
        phase: object = 0.0,
        ramp_time: float = 0.0,
    ) -> None:
        self.center = as_vector("center", center, 3)
        self.amplitude = as_vector("amplitude", amplitude, 3)
        self.period = _positive("period", period)
        if np.ndim(phase) == 0:  # type: ignore[arg-type]
            self.phase = np.full(3, _scalar("phase", phase))
        else:
            self.phase = as_vector("phase", phase, 3)
        self.ramp_time = _nonnegative("ramp_time", ramp_time)

    def evaluate(self, times: np.ndarray) -> _Arrays:
        """The reference at ``times`` (see :meth:`Reference.evaluate`)."""
        clock, rate = _ramp_clock(times, self.ramp_time)
        omega = 2.0 * math.pi / self.period
        angle = omega * clock[:, None] + self.phase
        positions = self.center + self.amplitude * np.sin(angle)
        velocities = (omega * rate)[:, None] * self.amplitude * np.cos(angle)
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
        """The reference at ``times`` (see :meth:`Reference.evaluate`)."""
        count = times.size
        positions = np.repeat(self.position[None], count, axis=0)
        return (positions, np.zeros((count, 3)), *_fixed(self.rotation, count))


# --------------------------------------------------------------------------------------
# Interpolated references
# --------------------------------------------------------------------------------------


class Waypoints(Reference):
    """Time-stamped waypoints joined by a C2 cubic spline, held after the last one.

    Positions: :class:`scipy.interpolate.CubicSpline` with clamped ends (zero velocity at
    the first and last waypoint); the velocity is the spline's exact derivative. Before
    the first and after the last time the end waypoint is held with zero velocity (C1
    there, since the end acceleration of a clamped spline is not zero).

    Rotations (optional): :class:`scipy.spatial.transform.RotationSpline`, whose angular
    rate and acceleration are continuous; its body-frame rate is mapped to the base
    frame, ``omega = R omega_body``. Its ends are not clamped: the angular velocity at
    the first and last time is in general not zero, and the held rotation outside
    ``[times[0], times[-1]]`` has zero angular velocity, so omega steps there.

    Args:
        times: Waypoint times, shape (M,) [s], M >= 2, strictly increasing.
        positions: Waypoint positions, shape (M, 3) [m].
        rotations: Waypoint rotations tool -> base, shape (M, 3, 3) or a scipy
            ``Rotation`` of length M; or None.

    Raises:
        ShapeError: Wrong shapes.
        NonFiniteError: NaN or infinity in any input.
        ParameterError: Times not strictly increasing, or a matrix not a rotation.
    """

    def __init__(self, times: object, positions: object, rotations: object | None = None) -> None:
        self.times = _increasing_times("times", times, 2)
        count = self.times.size
        self.positions = as_array("positions", positions, (count, 3))
        self._spline = CubicSpline(self.times, self.positions, axis=0, bc_type="clamped")
        self._rate = self._spline.derivative()
        self.rotations: np.ndarray | None = None
        self._rotation_spline: RotationSpline | None = None
        if rotations is not None:
            self.rotations = _rotations("rotations", rotations, count)
            self._rotation_spline = RotationSpline(self.times, Rotation.from_matrix(self.rotations))

    @property
    def has_orientation(self) -> bool:
        """True if rotations were given."""
        return self.rotations is not None

    def evaluate(self, times: np.ndarray) -> _Arrays:
        """The reference at ``times`` (see :meth:`Reference.evaluate`)."""
        inside = (times >= self.times[0]) & (times <= self.times[-1])
        clipped = np.clip(times, self.times[0], self.times[-1])
        positions = self._spline(clipped)
        velocities = np.where(inside[:, None], self._rate(clipped), 0.0)
        if self._rotation_spline is None:
            return positions, velocities, None, None
        rotations = self._rotation_spline(clipped).as_matrix().reshape(-1, 3, 3)
        body = np.asarray(self._rotation_spline(clipped, 1)).reshape(-1, 3)
        omegas = np.where(inside[:, None], np.einsum("kij,kj->ki", rotations, body), 0.0)
        return positions, velocities, rotations, omegas


class PosePath(Reference):
    """A position reference with an orientation slerped between key rotations.

    The position and linear velocity are those of ``position_reference``. Between key
    times ``t_k < t_{k+1}`` the rotation is the spherical linear interpolation
    (:class:`scipy.spatial.transform.Slerp`) ``R(t) = R_k exp(tau [delta_k]_x)``,
    ``tau = (t - t_k) / (t_{k+1} - t_k)``, ``delta_k = log(R_k^T R_{k+1})``: a rotation
    at constant rate about a fixed axis. The angular velocity in the base frame is
    therefore piecewise constant, ``omega = R_k delta_k / (t_{k+1} - t_k)`` on
    ``[t_k, t_{k+1})``; it steps at the key times (use :class:`Waypoints` with rotations
    for a continuous rate). Before the first and from the last key time on, the end
    rotation is held with zero angular velocity. A single key rotation gives a fixed
    orientation.

    Args:
        position_reference: Any reference; its orientation, if any, is ignored.
        times: Key times, shape (M,) [s], M >= 1, strictly increasing.
        rotations: Key rotations tool -> base, shape (M, 3, 3) or a scipy ``Rotation``
            of length M; each projected onto SO(3).

    Raises:
        ShapeError: Wrong shapes.
        NonFiniteError: NaN or infinity in any input.
        ParameterError: Times not strictly increasing, a matrix not a rotation, or
            ``position_reference`` not a :class:`Reference`.
    """

    def __init__(self, position_reference: Reference, times: object, rotations: object) -> None:
        if not isinstance(position_reference, Reference):
            raise ParameterError(
                f"position_reference must be a Reference, got {type(position_reference).__name__}"
            )
        self.position_reference = position_reference
        self.times = _increasing_times("times", times, 1)
        self.rotations = _rotations("rotations", rotations, self.times.size)
        self._slerp: Slerp | None = None
        if self.times.size >= 2:
            keys = Rotation.from_matrix(self.rotations)
            self._slerp = Slerp(self.times, keys)
            steps = (keys[:-1].inv() * keys[1:]).as_rotvec()
            world = np.einsum("kij,kj->ki", self.rotations[:-1], steps)
            self._segment_omegas = world / np.diff(self.times)[:, None]

    @property
    def has_orientation(self) -> bool:
        """Always True."""
        return True

    def evaluate(self, times: np.ndarray) -> _Arrays:
        """The reference at ``times`` (see :meth:`Reference.evaluate`)."""
        positions, velocities, _, _ = self.position_reference.evaluate(times)
        count = times.size
        if self._slerp is None:
            rotations, omegas = _fixed(self.rotations[0], count)
            return positions, velocities, rotations, omegas
        clipped = np.clip(times, self.times[0], self.times[-1])
        rotations = self._slerp(clipped).as_matrix().reshape(-1, 3, 3)
        segment = np.searchsorted(self.times, times, side="right") - 1
        inside = (segment >= 0) & (segment < self.times.size - 1)
        omegas = np.zeros((count, 3))
        omegas[inside] = self._segment_omegas[segment[inside]]
        return positions, velocities, rotations, omegas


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
        """The reference at ``times`` (see :meth:`Reference.evaluate`)."""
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
