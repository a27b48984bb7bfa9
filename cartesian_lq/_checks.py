"""Input checks shared by the public functions: shapes, finiteness, positivity."""

from __future__ import annotations

import numpy as np

from .errors import NonFiniteError, ParameterError, ShapeError


def as_vector(name: str, value: object, size: int) -> np.ndarray:
    """Return ``value`` as a finite float64 vector of shape (size,), or raise.

    Raises:
        ShapeError: ``value`` does not have ``size`` entries in one dimension.
        NonFiniteError: ``value`` contains NaN or infinity.
    """
    array = np.asarray(value, dtype=float)
    if array.shape != (size,):
        raise ShapeError(f"{name} must have shape ({size},), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise NonFiniteError(f"{name} must be finite, got {array}")
    return array


def as_array(name: str, value: object, shape: tuple[int, ...]) -> np.ndarray:
    """Return ``value`` as a finite float64 array of the given shape, or raise."""
    array = np.asarray(value, dtype=float)
    if array.shape != shape:
        raise ShapeError(f"{name} must have shape {shape}, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise NonFiniteError(f"{name} must be finite, got {array}")
    return array


def positive_float(name: str, value: object) -> float:
    """Return ``value`` as a finite float > 0, or raise :class:`ParameterError`."""
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as error:
        raise ParameterError(f"{name} must be a positive number, got {value!r}") from error
    if not np.isfinite(number) or number <= 0.0:
        raise ParameterError(f"{name} must be a positive finite number, got {value!r}")
    return number


def choice(name: str, value: str, options: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of ``options``, else raise :class:`ParameterError`."""
    if value not in options:
        allowed = ", ".join(map(repr, options))
        raise ParameterError(f"{name} must be one of {allowed}, got {value!r}")
    return value


def shape_of(value: object) -> tuple[int, ...]:
    """``np.shape(value)`` of any input (a user's nested lists as well as arrays)."""
    return tuple(np.shape(value))  # type: ignore[call-overload]
