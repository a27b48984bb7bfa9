"""Orientation charts (Euler angle parametrisations) and the policy that switches them.

A chart writes a rotation ``R`` of SO(3) as three angles. Two charts are offered:

* ``"zyz"``: classical Euler angles ``[phi, theta, psi]`` with
  ``R = Rz(phi) Ry(theta) Rz(psi)`` and ``theta`` in [0, pi]. Singular where
  ``sin(theta) = 0``, i.e. where the tool z axis is parallel to the base z axis.
* ``"rpy"``: roll, pitch, yaw, stored in the order ``[roll, pitch, yaw]``, with
  ``R = Rz(yaw) Ry(pitch) Rx(roll)`` and ``pitch`` in [-pi/2, pi/2]. Singular where
  ``cos(pitch) = 0``, i.e. where the tool x axis is parallel to the base z axis.

Where one chart is singular the other is well conditioned, so a task that must pass
through every orientation can switch between them; :class:`ChartPolicy` decides when,
with hysteresis so that the switch never chatters.

Angular velocities are expressed in the base (world) frame throughout:
``dR/dt = [omega]_x R`` and ``omega = J_wE(angles) @ angle_rates``.

Everything here is pure numpy and works on one orientation at a time, except
:func:`angles_from_rotations`, the angles of a recorded run at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import overload

import numpy as np
from numpy.typing import ArrayLike

from ._checks import as_array, as_vector
from .errors import ChartError, NonFiniteError, ParameterError, ShapeError

__all__ = [
    "CHARTS",
    "SINGULAR_TOLERANCE",
    "ChartPolicy",
    "angle_difference",
    "angle_rates_from_angular_velocity",
    "angles_from_rotation",
    "angles_from_rotations",
    "angular_velocity_from_angle_rates",
    "angular_velocity_matrix",
    "convert_angle_rates",
    "convert_angles",
    "inverse_angular_velocity_matrix",
    "measure_of_entry",
    "policy_switches",
    "rotation_from_angles",
    "singularity_measure",
    "wrap_angle",
]

CHARTS: tuple[str, ...] = ("zyz", "rpy")
"""Names of the orientation charts, the paper's primary chart ("zyz") first."""

SINGULAR_TOLERANCE = 1e-12
"""Below this sin(theta) (zyz) or cos(pitch) (rpy) a rotation is exactly singular when
converted to angles: the first and last angles can then no longer be told apart in
floating point, and the documented convention is applied (:func:`angles_from_rotation`).
The compiled kernel (:mod:`cartesian_lq._compiled.orientation`) reads this constant."""

# The no-chattering argument of ChartPolicy needs sqrt(1 - switch_below**2) >= switch_below.
_MAX_SWITCH_BELOW = math.sqrt(0.5)


def _check_chart(chart: object) -> str:
    """Return ``chart`` if it names a chart, else raise :class:`ChartError`."""
    if not isinstance(chart, str) or chart not in CHARTS:
        valid = ", ".join(repr(name) for name in CHARTS)
        raise ChartError(f"unknown orientation chart {chart!r}; the valid charts are: {valid}")
    return chart


def _other_chart(chart: str) -> str:
    """Return the chart that is not ``chart``."""
    return CHARTS[1] if chart == CHARTS[0] else CHARTS[0]


def _rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _wrap_scalar(angle: float) -> float:
    return float(wrap_angle(angle))


@overload
def wrap_angle(angle: float) -> float: ...
@overload
def wrap_angle(angle: ArrayLike) -> float | np.ndarray: ...
def wrap_angle(angle: ArrayLike) -> float | np.ndarray:
    """Wrap angles into the half-open interval (-pi, pi].

    Args:
        angle: Angle(s) [rad], a scalar or an array of any shape.

    Returns:
        The angle(s) shifted by a multiple of 2 pi into (-pi, pi] [rad]: a float for a
        scalar input, else an array of the input's shape. Both pi and -pi map to pi.

    Raises:
        NonFiniteError: ``angle`` contains NaN or infinity.
    """
    array = as_array("angle", angle, np.shape(angle))
    shifted = math.pi - np.mod(math.pi - array, 2.0 * math.pi)
    # np.mod can round a tiny negative argument up to 2 pi itself, giving -pi.
    shifted = np.where(shifted <= -math.pi, shifted + 2.0 * math.pi, shifted)
    # Angles already in range are returned bit for bit, without the rounding of the shift.
    wrapped = np.where((array > -math.pi) & (array <= math.pi), array, shifted)
    if wrapped.ndim == 0:
        return float(wrapped)
    return wrapped


@overload
def angle_difference(a: float, b: float) -> float: ...
@overload
def angle_difference(a: ArrayLike, b: ArrayLike) -> float | np.ndarray: ...
def angle_difference(a: ArrayLike, b: ArrayLike) -> float | np.ndarray:
    """Return the wrapped difference ``a - b`` of angles, elementwise.

    Args:
        a: Angle(s) [rad], scalar or array.
        b: Angle(s) [rad], broadcastable against ``a``.

    Returns:
        ``wrap_angle(a - b)`` in (-pi, pi] [rad]: the shortest signed rotation from
        ``b`` to ``a``, small across the +-pi seam.

    Raises:
        NonFiniteError: ``a`` or ``b`` contains NaN or infinity.
    """
    first = np.asarray(a, dtype=float)
    second = np.asarray(b, dtype=float)
    if not (np.all(np.isfinite(first)) and np.all(np.isfinite(second))):
        raise NonFiniteError(f"angles must be finite, got a={first} and b={second}")
    return wrap_angle(first - second)


def rotation_from_angles(angles: ArrayLike, chart: str) -> np.ndarray:
    """Build the rotation matrix that the angles of a chart describe.

    Args:
        angles: Chart angles of shape (3,) [rad]: ``[phi, theta, psi]`` for "zyz",
            ``[roll, pitch, yaw]`` for "rpy". Any values are accepted.
        chart: One of :data:`CHARTS`.

    Returns:
        The rotation matrix of shape (3, 3): ``Rz(phi) Ry(theta) Rz(psi)`` for "zyz",
        ``Rz(yaw) Ry(pitch) Rx(roll)`` for "rpy".

    Raises:
        ChartError: ``chart`` is unknown.
        ShapeError: ``angles`` does not have shape (3,).
        NonFiniteError: ``angles`` contains NaN or infinity.
    """
    chart = _check_chart(chart)
    a = as_vector("angles", angles, 3)
    if chart == "zyz":
        return _rot_z(a[0]) @ _rot_y(a[1]) @ _rot_z(a[2])
    return _rot_z(a[2]) @ _rot_y(a[1]) @ _rot_x(a[0])


def angles_from_rotation(rotation: ArrayLike, chart: str) -> np.ndarray:
    """Return the angles of a rotation matrix in a chart.

    The two angles that fix one column of ``R`` (the z column for "zyz", the x column
    for "rpy") are read from that column with ``atan2``; the last angle is read from the
    remaining rotation about that axis. Only ``atan2`` of matrix entries is used, so a
    slightly non-orthonormal input (rounding, integration drift) gives the angles of a
    nearby rotation, and the rebuilt rotation matches the input to rounding even next
    to the singularity.

    At the singularity (``sin(theta)`` resp. ``cos(pitch)`` below 1e-12) only one
    combination of the first and last angles is defined. Convention:

    * "zyz": ``psi = 0`` and the whole rotation about z goes into ``phi``
      (``R = Rz(phi)`` at ``theta = 0``, ``R = Rz(phi) Ry(pi)`` at ``theta = pi``).
    * "rpy": ``roll = 0`` and the whole rotation about z goes into ``yaw``.

    Args:
        rotation: Rotation matrix of shape (3, 3).
        chart: One of :data:`CHARTS`.

    Returns:
        Angles of shape (3,) [rad]: ``[phi, theta, psi]`` with theta in [0, pi] for
        "zyz", ``[roll, pitch, yaw]`` with pitch in [-pi/2, pi/2] for "rpy"; the other
        two angles lie in (-pi, pi].

    Raises:
        ChartError: ``chart`` is unknown.
        ShapeError: ``rotation`` does not have shape (3, 3).
        NonFiniteError: ``rotation`` contains NaN or infinity.
    """
    chart = _check_chart(chart)
    R = as_array("rotation", rotation, (3, 3))
    if chart == "zyz":
        sin_theta = math.hypot(R[0, 2], R[1, 2])
        theta = math.atan2(sin_theta, R[2, 2])
        if sin_theta < SINGULAR_TOLERANCE:
            residual = R @ _rot_y(theta).T  # = Rz(phi) with psi = 0
            phi = math.atan2(residual[1, 0], residual[0, 0])
            return np.array([_wrap_scalar(phi), theta, 0.0])
        phi = math.atan2(R[1, 2], R[0, 2])
        residual = (_rot_z(phi) @ _rot_y(theta)).T @ R  # = Rz(psi)
        psi = math.atan2(residual[1, 0], residual[0, 0])
        return np.array([_wrap_scalar(phi), theta, _wrap_scalar(psi)])
    cos_pitch = math.hypot(R[0, 0], R[1, 0])
    pitch = math.atan2(-R[2, 0], cos_pitch)
    if cos_pitch < SINGULAR_TOLERANCE:
        residual = R @ _rot_y(pitch).T  # = Rz(yaw) with roll = 0
        yaw = math.atan2(residual[1, 0], residual[0, 0])
        return np.array([0.0, pitch, _wrap_scalar(yaw)])
    yaw = math.atan2(R[1, 0], R[0, 0])
    residual = (_rot_z(yaw) @ _rot_y(pitch)).T @ R  # = Rx(roll)
    roll = math.atan2(residual[2, 1], residual[1, 1])
    return np.array([_wrap_scalar(roll), pitch, _wrap_scalar(yaw)])


_hypot = np.frompyfunc(math.hypot, 2, 1)  # math's hypot, as angles_from_rotation reads it


def _rotations(axis: str, angles: np.ndarray) -> np.ndarray:
    """The elementary rotations about ``axis`` of K angles, shape (K, 3, 3)."""
    c, s = np.cos(angles), np.sin(angles)
    out = np.zeros((angles.size, 3, 3))
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    out[:, i, i], out[:, i, j], out[:, j, i], out[:, j, j] = c, -s, s, c
    out[:, 3 - i - j, 3 - i - j] = 1.0
    return out


def _batch_angles(R: np.ndarray, chart: str) -> np.ndarray:
    """:func:`angles_from_rotation` of K checked rotations (K, 3, 3) in one chart, (K, 3)."""
    out = np.zeros((R.shape[0], 3))
    if chart == "zyz":
        sine = _hypot(R[:, 0, 2], R[:, 1, 2]).astype(float)
        middle = np.arctan2(sine, R[:, 2, 2])
        first = np.arctan2(R[:, 1, 2], R[:, 0, 2])
        residual = np.matmul(_rotations("z", first), _rotations("y", middle))
        residual = np.matmul(residual.transpose(0, 2, 1), R)  # = Rz(psi)
        last = np.arctan2(residual[:, 1, 0], residual[:, 0, 0])
    else:
        sine = _hypot(R[:, 0, 0], R[:, 1, 0]).astype(float)  # cos(pitch)
        middle = np.arctan2(-R[:, 2, 0], sine)
        last = np.arctan2(R[:, 1, 0], R[:, 0, 0])
        residual = np.matmul(_rotations("z", last), _rotations("y", middle))
        residual = np.matmul(residual.transpose(0, 2, 1), R)  # = Rx(roll)
        first = np.arctan2(residual[:, 2, 1], residual[:, 1, 1])
    singular = sine < SINGULAR_TOLERANCE
    first, last = wrap_angle(first), wrap_angle(last)
    if np.any(singular):  # the whole rotation about z in phi (zyz) or yaw (rpy)
        pole = R[singular]
        residual = np.matmul(pole, _rotations("y", middle[singular]).transpose(0, 2, 1))
        about_z = wrap_angle(np.arctan2(residual[:, 1, 0], residual[:, 0, 0]))
        if chart == "zyz":
            first[singular], last[singular] = about_z, 0.0
        else:
            first[singular], last[singular] = 0.0, about_z
    out[:, 0], out[:, 1], out[:, 2] = first, middle, last
    return out


def angles_from_rotations(rotations: ArrayLike, chart: ArrayLike) -> np.ndarray:
    """Return the angles of K rotation matrices, each in its chart (vectorised).

    :func:`angles_from_rotation` of every rotation, with the same arithmetic (the same
    numbers where numpy's elementwise sine and cosine are the C library's).

    Args:
        rotations: Rotation matrices of shape (K, 3, 3).
        chart: One of :data:`CHARTS` for all of them, or one per rotation, shape (K,).

    Returns:
        Angles of shape (K, 3) [rad] (see :func:`angles_from_rotation`).

    Raises:
        ChartError: a chart is unknown.
        ShapeError: ``rotations`` does not have shape (K, 3, 3), or ``chart`` is neither
            one name nor K of them.
        NonFiniteError: ``rotations`` contains NaN or infinity.
    """
    R = np.asarray(rotations, dtype=float)
    if R.ndim != 3 or R.shape[1:] != (3, 3):
        raise ShapeError(f"rotations must have shape (K, 3, 3), got shape {R.shape}")
    R = as_array("rotations", R, R.shape)
    names = np.asarray(chart)
    if names.ndim == 0:
        return _batch_angles(R, _check_chart(str(names)))
    if names.shape != (R.shape[0],):
        raise ShapeError(f"chart must be one name or {R.shape[0]} of them, got {names.shape}")
    out = np.empty((R.shape[0], 3))
    for name in np.unique(names):
        rows = names == name
        out[rows] = _batch_angles(R[rows], _check_chart(str(name)))
    return out


def angular_velocity_matrix(angles: ArrayLike, chart: str) -> np.ndarray:
    """Return J_wE, mapping chart angle rates to the angular velocity in the base frame.

    ``omega = J_wE(angles) @ angle_rates`` with ``dR/dt = [omega]_x R``. Its columns are
    the base-frame axes of the three elementary rotations:

    * "zyz": ``ez``, ``Rz(phi) ey``, ``Rz(phi) Ry(theta) ez``; ``det = -sin(theta)``.
    * "rpy" (order roll, pitch, yaw): ``Rz(yaw) Ry(pitch) ex``, ``Rz(yaw) ey``, ``ez``;
      ``det = cos(pitch)``.

    Args:
        angles: Chart angles of shape (3,) [rad].
        chart: One of :data:`CHARTS`.

    Returns:
        J_wE of shape (3, 3), [rad/s]/[rad/s].

    Raises:
        ChartError: ``chart`` is unknown.
        ShapeError: ``angles`` does not have shape (3,).
        NonFiniteError: ``angles`` contains NaN or infinity.
    """
    chart = _check_chart(chart)
    a = as_vector("angles", angles, 3)
    if chart == "zyz":
        phi, theta = a[0], a[1]
        cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
        return np.array(
            [
                [0.0, -sf, cf * st],
                [0.0, cf, sf * st],
                [1.0, 0.0, ct],
            ]
        )
    pitch, yaw = a[1], a[2]
    cp, sp, cy, sy = math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, -sy, 0.0],
            [sy * cp, cy, 0.0],
            [-sp, 0.0, 1.0],
        ]
    )


def inverse_angular_velocity_matrix(angles: ArrayLike, chart: str) -> np.ndarray:
    """Return the closed-form inverse of :func:`angular_velocity_matrix`.

    ``angle_rates = J_wE(angles)^-1 @ omega``, with ``omega`` in the base frame:

    * "zyz", with ``c* = cos``, ``s* = sin`` of phi and theta::

          [[-cphi ctheta / stheta, -sphi ctheta / stheta, 1],
           [-sphi,                  cphi,                 0],
           [ cphi / stheta,         sphi / stheta,        0]]

    * "rpy", with ``c* = cos``, ``s* = sin`` of pitch and yaw::

          [[ cyaw / cpitch,          syaw / cpitch,         0],
           [-syaw,                   cyaw,                  0],
           [ cyaw spitch / cpitch,   syaw spitch / cpitch,  1]]

    The inverse is singular at the chart singularity: its Frobenius norm is
    ``sqrt(2 + s**2) / s`` with ``s = |sin(theta)|`` resp. ``|cos(pitch)|``, so it blows
    up like ``1 / s`` next to it. Switch charts (:class:`ChartPolicy`) well before.

    Args:
        angles: Chart angles of shape (3,) [rad].
        chart: One of :data:`CHARTS`.

    Returns:
        The inverse of J_wE, shape (3, 3), [rad/s]/[rad/s].

    Raises:
        ChartError: ``chart`` is unknown.
        ShapeError: ``angles`` does not have shape (3,).
        NonFiniteError: ``angles`` contains NaN or infinity.
        ParameterError: ``sin(theta)`` resp. ``cos(pitch)`` is exactly zero, where the
            inverse does not exist.
    """
    chart = _check_chart(chart)
    a = as_vector("angles", angles, 3)
    if chart == "zyz":
        phi, theta = a[0], a[1]
        cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
        if st == 0.0:
            raise ParameterError(
                f"zyz angles {a} are at the chart singularity sin(theta) = 0, "
                "where the inverse of J_wE does not exist; use the 'rpy' chart there"
            )
        return np.array(
            [
                [-cf * ct / st, -sf * ct / st, 1.0],
                [-sf, cf, 0.0],
                [cf / st, sf / st, 0.0],
            ]
        )
    pitch, yaw = a[1], a[2]
    cp, sp, cy, sy = math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    if cp == 0.0:
        raise ParameterError(
            f"rpy angles {a} are at the chart singularity cos(pitch) = 0, "
            "where the inverse of J_wE does not exist; use the 'zyz' chart there"
        )
    return np.array(
        [
            [cy / cp, sy / cp, 0.0],
            [-sy, cy, 0.0],
            [cy * sp / cp, sy * sp / cp, 1.0],
        ]
    )


def angular_velocity_from_angle_rates(
    angles: ArrayLike, angle_rates: ArrayLike, chart: str
) -> np.ndarray:
    """Return the base-frame angular velocity ``omega = J_wE(angles) @ angle_rates``.

    Args:
        angles: Chart angles of shape (3,) [rad].
        angle_rates: Time derivatives of the angles, shape (3,) [rad/s].
        chart: One of :data:`CHARTS`.

    Returns:
        Angular velocity in the base frame, shape (3,) [rad/s].

    Raises:
        ChartError: ``chart`` is unknown.
        ShapeError: an argument does not have shape (3,).
        NonFiniteError: an argument contains NaN or infinity.
    """
    rates = as_vector("angle_rates", angle_rates, 3)
    return angular_velocity_matrix(angles, chart) @ rates


def angle_rates_from_angular_velocity(
    angles: ArrayLike, angular_velocity: ArrayLike, chart: str
) -> np.ndarray:
    """Return the angle rates ``J_wE(angles)^-1 @ omega`` that produce an angular velocity.

    Args:
        angles: Chart angles of shape (3,) [rad].
        angular_velocity: Angular velocity in the base frame, shape (3,) [rad/s].
        chart: One of :data:`CHARTS`.

    Returns:
        Angle rates of shape (3,) [rad/s]; they grow like ``1 / sin(theta)`` resp.
        ``1 / cos(pitch)`` near the chart singularity.

    Raises:
        ChartError: ``chart`` is unknown.
        ShapeError: an argument does not have shape (3,).
        NonFiniteError: an argument contains NaN or infinity.
        ParameterError: the angles are exactly at the chart singularity.
    """
    omega = as_vector("angular_velocity", angular_velocity, 3)
    return inverse_angular_velocity_matrix(angles, chart) @ omega


def singularity_measure(rotation: ArrayLike, chart: str) -> float:
    """Return how far a rotation is from the singularity of a chart.

    ``sin(theta) = sqrt(1 - R[2, 2]**2)`` for "zyz", ``cos(pitch) = sqrt(1 - R[2, 0]**2)``
    for "rpy" (entries clipped to [-1, 1]). 0 at the singularity, 1 farthest from it.
    Where "zyz" is singular, ``R[2, 2] = +-1`` forces ``R[2, 0] = 0`` so "rpy" measures 1,
    and vice versa.

    Args:
        rotation: Rotation matrix of shape (3, 3).
        chart: One of :data:`CHARTS`.

    Returns:
        The measure, a float in [0, 1].

    Raises:
        ChartError: ``chart`` is unknown.
        ShapeError: ``rotation`` does not have shape (3, 3).
        NonFiniteError: ``rotation`` contains NaN or infinity.
    """
    chart = _check_chart(chart)
    R = as_array("rotation", rotation, (3, 3))
    return measure_of_entry(float(R[2, 2] if chart == "zyz" else R[2, 0]))


def measure_of_entry(entry: float) -> float:
    """:func:`singularity_measure` from the entry it reads: sqrt(1 − entry²), clipped.

    Plain float arithmetic: the compiled kernel compiles this very function.

    Args:
        entry: R[2, 2] ("zyz") or R[2, 0] ("rpy") of the rotation in the base frame.

    Returns:
        The measure, a float in [0, 1].
    """
    entry = min(1.0, max(-1.0, entry))
    return math.sqrt(1.0 - entry * entry)


def policy_switches(
    in_preferred: bool,
    preferred_measure: float,
    current_measure: float,
    switch_below: float,
    return_above: float,
) -> bool:
    """The rule of :class:`ChartPolicy`: whether to leave the current chart.

    The one statement of the policy: :meth:`ChartPolicy.select` and the compiled
    kernel (:mod:`cartesian_lq._compiled.orientation`, which compiles this function)
    both decide with it.

    Args:
        in_preferred: whether the current chart is the preferred one.
        preferred_measure: :func:`singularity_measure` of the preferred chart.
        current_measure: that of the current chart.
        switch_below: :attr:`ChartPolicy.switch_below`.
        return_above: :attr:`ChartPolicy.return_above`.

    Returns:
        True to switch to the other chart.
    """
    if in_preferred:
        return preferred_measure < switch_below
    return preferred_measure > return_above or current_measure < switch_below


def convert_angles(angles: ArrayLike, from_chart: str, to_chart: str) -> np.ndarray:
    """Convert angles from one chart to another through the rotation they describe.

    Args:
        angles: Angles of shape (3,) [rad] in ``from_chart``.
        from_chart: Chart of ``angles``, one of :data:`CHARTS`.
        to_chart: Chart wanted, one of :data:`CHARTS`.

    Returns:
        Angles of shape (3,) [rad] in ``to_chart``, in its canonical ranges (see
        :func:`angles_from_rotation`); with ``from_chart == to_chart`` this normalises
        the angles rather than copying them.

    Raises:
        ChartError: a chart is unknown.
        ShapeError: ``angles`` does not have shape (3,).
        NonFiniteError: ``angles`` contains NaN or infinity.
    """
    to_chart = _check_chart(to_chart)
    return angles_from_rotation(rotation_from_angles(angles, from_chart), to_chart)


def convert_angle_rates(
    angles: ArrayLike, angle_rates: ArrayLike, from_chart: str, to_chart: str
) -> tuple[np.ndarray, np.ndarray]:
    """Convert angles and their rates from one chart to another.

    The angles go through the rotation (:func:`convert_angles`), the rates through the
    base-frame angular velocity, which does not depend on the chart:
    ``new_rates = J_wE,to(new_angles)^-1 @ J_wE,from(angles) @ angle_rates``.

    Args:
        angles: Angles of shape (3,) [rad] in ``from_chart``.
        angle_rates: Their time derivatives, shape (3,) [rad/s].
        from_chart: Chart of ``angles``, one of :data:`CHARTS`.
        to_chart: Chart wanted, one of :data:`CHARTS`.

    Returns:
        ``(new_angles, new_rates)``, both of shape (3,), [rad] and [rad/s], in
        ``to_chart``.

    Raises:
        ChartError: a chart is unknown.
        ShapeError: an argument does not have shape (3,).
        NonFiniteError: an argument contains NaN or infinity.
        ParameterError: the new angles are exactly at the singularity of ``to_chart``.
    """
    omega = angular_velocity_from_angle_rates(angles, angle_rates, from_chart)
    new_angles = convert_angles(angles, from_chart, to_chart)
    new_rates = angle_rates_from_angular_velocity(new_angles, omega, to_chart)
    return new_angles, new_rates


def _threshold(name: str, value: object) -> float:
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as error:
        raise ParameterError(f"{name} must be a number in (0, 1), got {value!r}") from error
    if not 0.0 < number < 1.0:
        raise ParameterError(f"{name} must be in the open interval (0, 1), got {value!r}")
    return number


@dataclass(frozen=True)
class ChartPolicy:
    """When to leave the preferred chart for the other one, and when to come back.

    :meth:`select` looks at :func:`singularity_measure` of the current rotation:

    * in the preferred chart, switch to the other one when the preferred chart's
      measure drops below ``switch_below``;
    * in the other chart, switch back when the preferred chart's measure rises above
      ``return_above``, or when the other chart's own measure drops below
      ``switch_below``;
    * otherwise keep the current chart.

    The hysteresis makes chattering impossible. Leaving a chart at measure
    ``s < switch_below`` lands on a measure above ``sqrt(1 - switch_below**2)``: e.g.
    leaving "zyz" with ``sin(theta) < 0.2``, orthonormality gives
    ``|R[2, 0]| <= sqrt(1 - R[2, 2]**2) = sin(theta) < 0.2``, so
    ``cos(pitch) > sqrt(0.96) ~ 0.98``, far above 0.2, and the way back to "zyz" needs
    ``sin(theta)`` to grow past ``return_above = 0.5``. Returning, the preferred chart's
    measure is above ``return_above`` (or above ``sqrt(1 - switch_below**2)``), again
    above ``switch_below``. So every switch lands strictly inside the keep region, which
    is why ``switch_below <= sqrt(1/2)`` is required, and a path must move the measure
    across the whole gap between the thresholds to cause another switch.

    Attributes:
        switch_below: Measure under which a chart is left, in (0, sqrt(1/2)].
        return_above: Preferred chart's measure above which it is taken back, in
            (switch_below, 1).
        preferred: The chart used whenever it is well conditioned; "zyz" is the
            paper's primary chart.
    """

    switch_below: float = 0.2
    return_above: float = 0.5
    preferred: str = "zyz"

    def __post_init__(self) -> None:
        switch_below = _threshold("switch_below", self.switch_below)
        return_above = _threshold("return_above", self.return_above)
        if not switch_below < return_above:
            raise ParameterError(
                f"switch_below must be smaller than return_above, "
                f"got switch_below={switch_below} and return_above={return_above}"
            )
        if switch_below > _MAX_SWITCH_BELOW:
            raise ParameterError(
                f"switch_below must be at most sqrt(1/2) = {_MAX_SWITCH_BELOW:.6f} so that a "
                f"switch cannot chatter, got {switch_below}"
            )
        _check_chart(self.preferred)
        object.__setattr__(self, "switch_below", switch_below)
        object.__setattr__(self, "return_above", return_above)

    @property
    def fallback(self) -> str:
        """The chart used near the preferred chart's singularity."""
        return _other_chart(self.preferred)

    def select(self, rotation: ArrayLike, current_chart: str) -> str:
        """Return the chart to use for ``rotation`` when ``current_chart`` is active.

        Args:
            rotation: Rotation matrix of shape (3, 3).
            current_chart: The chart in use so far, one of :data:`CHARTS`.

        Returns:
            The chart to use from now on: ``current_chart`` or the other one.

        Raises:
            ChartError: ``current_chart`` is unknown.
            ShapeError: ``rotation`` does not have shape (3, 3).
            NonFiniteError: ``rotation`` contains NaN or infinity.
        """
        current_chart = _check_chart(current_chart)
        R = as_array("rotation", rotation, (3, 3))
        switch = policy_switches(
            current_chart == self.preferred,
            singularity_measure(R, self.preferred),
            singularity_measure(R, current_chart),
            self.switch_below,
            self.return_above,
        )
        return _other_chart(current_chart) if switch else current_chart
