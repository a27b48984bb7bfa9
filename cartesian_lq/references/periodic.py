r"""Periodic references: the paper's, a circle, a figure eight, a sinusoid; their plane.

Each takes an optional ``ramp_time`` ``T_r`` [s]. The motion then runs on a warped clock
``s(t)`` instead of ``t``: ``s = 0`` for ``t <= 0``; ``ds/dt = 10 tau^3 - 15 tau^4 + 6
tau^5`` with ``tau = t / T_r`` for ``0 < t < T_r``; ``ds/dt = 1`` (``s = t - T_r / 2``)
afterwards. The path itself is unchanged (a circle keeps its radius), it starts at rest
at its ``t = 0`` point with zero acceleration, the position is C3 in time, and after the
ramp the motion lags the un-ramped one by ``T_r / 2``. The velocity returned includes the
factor ``ds/dt``.
"""

from __future__ import annotations

import math

import numpy as np

from .._checks import as_vector
from ..errors import ParameterError, ShapeError
from ._inputs import _nonnegative, _positive, _scalar
from .base import Reference, _Arrays

__all__ = ["Circle", "FigureEight", "PaperReference", "Sinusoid", "plane_basis"]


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
        """The reference at ``times`` (see :meth:`Reference.evaluate`).

        Args:
            times: times, shape (K,) [s], finite.
        """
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
        """The reference at ``times`` (see :meth:`Reference.evaluate`).

        Args:
            times: times, shape (K,) [s], finite.
        """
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
        """The reference at ``times`` (see :meth:`Reference.evaluate`).

        Args:
            times: times, shape (K,) [s], finite.
        """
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
        """The reference at ``times`` (see :meth:`Reference.evaluate`).

        Args:
            times: times, shape (K,) [s], finite.
        """
        clock, rate = _ramp_clock(times, self.ramp_time)
        omega = 2.0 * math.pi / self.period
        angle = omega * clock[:, None] + self.phase
        positions = self.center + self.amplitude * np.sin(angle)
        velocities = (omega * rate)[:, None] * self.amplitude * np.cos(angle)
        return positions, velocities, None, None
