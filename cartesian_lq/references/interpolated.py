"""References through given samples: waypoints splined, key rotations slerped."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation, RotationSpline, Slerp

from .._checks import as_array
from ..errors import ParameterError
from ._inputs import _fixed, _increasing_times, _rotations
from .base import Reference, _Arrays

__all__ = ["PosePath", "Waypoints"]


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
        """The reference at ``times`` (see :meth:`Reference.evaluate`).

        Args:
            times: times, shape (K,) [s], finite.
        """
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
        """The reference at ``times`` (see :meth:`Reference.evaluate`).

        Args:
            times: times, shape (K,) [s], finite.
        """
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
