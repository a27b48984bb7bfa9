"""Reference input parsing: r1, r2 in the forms :meth:`CartesianLQController.step` takes.

:func:`reference_arrays` validates any accepted form into three arrays (positions,
rotations, velocities) with a leading sample axis; the compiled path reads the common
forms without these checks (:mod:`cartesian_lq.controller.compiled_step`) and calls
:func:`raise_non_finite` for what its kernel finds non-finite, so that both raise the
same errors.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from .._checks import as_array, as_vector
from ..errors import ParameterError, PreviewWindowError, ShapeError
from ..references import ReferenceSample, ReferenceWindow
from .state import ServoConfig

Arrays = tuple[np.ndarray, "np.ndarray | None", np.ndarray]
"""(positions (K, p_lin) [m], rotations (K, 3, 3) or None, velocities (K, p))."""


def reference_arrays(config: ServoConfig, r1: object, r2: object) -> Arrays:
    """Validate r1, r2 into (positions (K, p_lin), rotations (K, 3, 3) | None, r2 (K, p)).

    K is 1, N + 1 for preview, or 2 for the next-sample estimate (a longer window is
    cut to K samples).

    Args:
        config: the controller's configuration (task, window, sizes).
        r1: the position reference as :meth:`CartesianLQController.step` takes it: p
            numbers [m] (``"position"``, ``"planar"``), or a pose (``pinocchio.SE3``, a
            (4, 4) matrix or a pair (position (3,) [m], rotation (3, 3))); with a
            window, a sequence of K of them or an array with a leading sample axis.
        r2: the task velocity reference, shape (p,), or (K, p) with a window
            [m/s, rad/s].

    Raises:
        ShapeError, NonFiniteError: r1 or r2 malformed.
        PreviewWindowError: a controller that takes a window got none or a short one.
        ParameterError: a ReferenceSample or ReferenceWindow (for step_reference).
    """
    window = config.window
    pose = config.task.has_orientation
    p = config.p
    p_lin = 3 if pose else p
    if isinstance(r1, ReferenceSample | ReferenceWindow):
        raise ParameterError("pass a ReferenceSample/Window to step_reference, not step")
    if pose:
        positions, rotations = _poses(r1, _window_owner(config) if window else None)
    else:
        positions = _numbers("r1", r1)
        rotations = None
        if not window:
            positions = _single_sample("r1", positions, p_lin)
    velocities = _numbers("r2", r2)
    if not window:
        velocities = _single_sample("r2", velocities, p)
    count = positions.shape[0] if positions.ndim >= 1 else 0
    if window:
        needed = config.samples
        if positions.ndim != 2 or velocities.ndim != 2:
            raise PreviewWindowError(
                f"{_window_owner(config)} needs a window of {needed} reference samples "
                f"with a leading time axis, got r1 of shape {positions.shape} and r2 of "
                f"shape {velocities.shape}"
            )
        if min(count, velocities.shape[0]) < needed:
            raise PreviewWindowError(
                f"{_window_owner(config)} needs {needed} reference samples, got {count} "
                f"(r1) and {velocities.shape[0]} (r2)"
            )
        count = needed
    else:
        count = 1
    positions = as_array("r1 (position)", positions[:count], (count, p_lin))
    velocities = as_array("r2", velocities[:count], (count, p))
    if rotations is not None:
        rotations = as_array("r1 (rotation)", rotations[:count], (count, 3, 3))
    return positions, rotations, velocities


def sample_inputs(
    config: ServoConfig, reference: ReferenceSample | ReferenceWindow
) -> tuple[object, object]:
    """(r1, r2) in :meth:`~CartesianLQController.step`'s form from a sample or window.

    The sample's 3-D position and velocity are reduced to the task coordinates (x, y
    for ``"planar"``); for ``"pose"`` its rotation and angular velocity are used.

    Args:
        config: the controller's configuration (task, coordinates, window).
        reference: one sample, or a window of samples for a controller that takes one.

    Raises:
        ShapeError: pose coordinates and a reference without orientation.
    """
    if isinstance(reference, ReferenceSample):
        sample = reference
        positions = sample.position[None]
        velocity = sample.velocity[None]
        rotation = None if sample.rotation is None else sample.rotation[None]
        omega = None if sample.angular_velocity is None else sample.angular_velocity[None]
    else:
        positions = reference.positions
        velocity = reference.velocities
        rotation = reference.rotations
        omega = reference.angular_velocities
    if config.task.has_orientation:
        if rotation is None or omega is None:
            raise ShapeError(
                "pose coordinates need a reference with orientation (rotation and "
                "angular velocity); use Reference.with_orientation(rotation)"
            )
        r1: object = list(zip(positions, rotation, strict=True))
        r2: object = np.hstack((velocity, omega))
    else:
        rows = list(config.coordinates.components)
        r1, r2 = positions[:, rows], velocity[:, rows]
    if not config.window:
        r1 = r1[0]  # type: ignore[index]
        r2 = r2[0]  # type: ignore[index]
    return r1, r2


def raise_non_finite(
    config: ServoConfig,
    q: np.ndarray,
    v: np.ndarray,
    positions: np.ndarray,
    rotations: np.ndarray | None,
    velocities: np.ndarray,
) -> None:
    """Raise the reference's NonFiniteError for inputs the kernel found non-finite.

    Args:
        config: the controller's configuration (the arm's sizes, the task).
        q: the measured joint positions, shape (nq,) [rad].
        v: the measured joint velocities q̇, shape (nv,) [rad/s].
        positions: the reference positions, shape (K, p_lin) [m].
        rotations: the reference rotations, shape (K, 3, 3), or None.
        velocities: the reference task velocities r2, shape (K, p) [m/s, rad/s].
    """
    as_vector("q", q, config.arm.nq)
    as_vector("v", v, config.arm.nv)
    as_array("r1 (position)", positions, positions.shape)
    if config.task.has_orientation and rotations is not None:
        as_array("r1 (rotation)", rotations, rotations.shape)
    as_array("r2", velocities, velocities.shape)


def _window_owner(config: ServoConfig) -> str | None:
    """The option that makes a step take a window, as the errors name it (None: no window)."""
    if config.preview:
        return f"riccati='preview' (horizon {config.samples - 1})"
    if config.next_sample:
        return "Accelerating(estimate='next_sample') (the current and the next sample)"
    return None


def _poses(r1: object, owner: str | None) -> tuple[np.ndarray, np.ndarray]:
    """Positions (K, 3) and rotations (K, 3, 3) from SE3, (4, 4), pairs, or sequences.

    ``owner``: the option that makes the step take a window (:func:`_window_owner`),
    None for one sample.
    """
    items = [r1] if owner is None else _as_sequence(r1, owner)
    positions, rotations = [], []
    for item in items:
        if isinstance(item, pin.SE3):
            positions.append(item.translation)
            rotations.append(item.rotation)
            continue
        if isinstance(item, tuple | list) and len(item) == 2:
            positions.append(np.asarray(item[0], dtype=float))
            rotations.append(np.asarray(item[1], dtype=float))
            continue
        matrix = np.asarray(item, dtype=float)
        if matrix.shape != (4, 4):
            raise ShapeError(
                "a pose reference must be a pinocchio.SE3, a (4, 4) homogeneous matrix or a "
                f"pair (position (3,), rotation (3, 3)); got an array of shape {matrix.shape}"
            )
        positions.append(matrix[:3, 3])
        rotations.append(matrix[:3, :3])
    if not positions:
        raise PreviewWindowError("the pose reference window is empty")
    try:
        return np.array(positions, dtype=float), np.array(rotations, dtype=float)
    except ValueError as error:
        raise ShapeError(f"pose reference has inconsistent shapes: {error}") from error


def _numbers(name: str, value: object) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ShapeError(f"{name} must be an array of numbers, got {value!r}") from error


def _single_sample(name: str, array: np.ndarray, size: int) -> np.ndarray:
    """One reference sample of shape (size,) as a window of one, shape (1, size)."""
    if array.shape != (size,):
        raise ShapeError(
            f"{name} must have shape ({size},) (one sample; only riccati='preview' and "
            f"Accelerating(estimate='next_sample') take a window), got shape {array.shape}"
        )
    return array[None]


def _is_pose_pair(item: object) -> bool:
    """Whether ``item`` is one (position (3,), rotation (3, 3)) pair, not a window of two."""
    if not isinstance(item, tuple | list) or len(item) != 2:
        return False
    try:
        position = np.asarray(item[0], dtype=float)
        rotation = np.asarray(item[1], dtype=float)
    except (TypeError, ValueError):  # e.g. a window of two (position, rotation) pairs
        return False
    return position.shape == (3,) and rotation.shape == (3, 3)


def _as_sequence(r1: object, owner: str) -> list[object]:
    if isinstance(r1, pin.SE3) or _is_pose_pair(r1):
        raise PreviewWindowError(
            f"{owner} needs a window of poses (a sequence or an (N+1, 4, 4) array), "
            "got a single pose"
        )
    if isinstance(r1, np.ndarray):
        if r1.ndim != 3:
            raise PreviewWindowError(
                f"{owner}: a pose window must have shape (N+1, 4, 4), got {r1.shape}"
            )
        return list(r1)
    if isinstance(r1, Sequence):
        return list(r1)
    raise PreviewWindowError(f"{owner} needs a window of poses, got {type(r1).__name__}")
