"""Input checks of the references: scalars, rotations, time stamps; fixed orientations."""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from .._checks import as_array, as_vector
from ..errors import NonFiniteError, ParameterError, ShapeError

ROTATION_TOLERANCE = 1e-6
"""Largest accepted deviation of ``R^T R`` from ``I`` and of ``det R`` from 1."""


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


def _readonly(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


def _fixed(rotation: np.ndarray | None, count: int) -> tuple[np.ndarray | None, np.ndarray | None]:
    if rotation is None:
        return None, None
    return np.repeat(rotation[None], count, axis=0), np.zeros((count, 3))
