"""Task coordinates (the tracked part of the pose p) and extra coordinates (eq. 16).

The controller's position state x1A stacks the task coordinates of the tip (selected
components of p = [x, y, z, angles] in the active chart) and the extra coordinates x̃1
of a redundant arm. :class:`CoordinateMap` binds both to an :class:`~cartesian_lq.Arm`
and evaluates x1A and its Jacobian J_A = ∂x1A/∂q from one Pinocchio kinematics pass.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from . import charts
from ._checks import as_vector
from .arm import Arm
from .errors import ParameterError

TASK_KINDS: dict[str, tuple[int, ...]] = {
    "pose": (0, 1, 2, 3, 4, 5),
    "position": (0, 1, 2),
    "planar": (0, 1),
}
"""Task coordinate kinds and the components of p = [x, y, z, a1, a2, a3] each tracks."""

_AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class TaskCoordinates:
    """Which components of the pose of ``frame`` a task tracks.

    Attributes:
        kind: ``"pose"`` (position and orientation, 6), ``"position"`` (x, y, z) or
            ``"planar"`` (x, y).
        frame: tracked frame; ``None`` is the arm's tip.
    """

    kind: str = "pose"
    frame: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in TASK_KINDS:
            raise ParameterError(
                f"task coordinates must be one of {', '.join(TASK_KINDS)}, got {self.kind!r}"
            )

    @property
    def size(self) -> int:
        """Number of task coordinates p."""
        return len(TASK_KINDS[self.kind])

    @property
    def has_orientation(self) -> bool:
        """Whether the orientation (Euler angles) is tracked."""
        return self.kind == "pose"


class ExtraCoordinate(ABC):
    """An extra coordinate block x̃1 of eq. (16), with a constant reference r̃1."""

    reference: np.ndarray | None

    @property
    @abstractmethod
    def size(self) -> int:
        """Number of coordinates in the block."""

    @abstractmethod
    def bind(self, arm: Arm) -> _BoundExtra:
        """Resolve names against ``arm``; raises FrameNotFoundError for unknown names.

        Args:
            arm: the arm whose frames and joints the names are.
        """

    @abstractmethod
    def label(self) -> str:
        """A short human-readable description."""


@dataclass(frozen=True)
class RelativePosition(ExtraCoordinate):
    """Position of ``frame`` relative to the origin of ``origin``, in base axes.

    The paper's x̃1 (section 4) is the hand relative to the end of link 2, the base of
    the small manipulator: ``RelativePosition("hand", "link2_end", "xy")``.

    Attributes:
        frame: the frame whose origin is measured.
        origin: the frame whose origin is the reference point.
        axes: base axes kept, a string over ``"xyz"``.
        reference: r̃1, shape (len(axes),) [m]; ``None``: its value at the arm's
            nominal configuration.
    """

    frame: str
    origin: str
    axes: str = "xyz"
    reference: np.ndarray | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if (
            not self.axes
            or any(a not in _AXES for a in self.axes)
            or len(set(self.axes)) != len(self.axes)
        ):
            raise ParameterError(f"axes must be distinct letters of 'xyz', got {self.axes!r}")
        if self.reference is not None:
            # A read-only copy: the frozen block must not follow the caller's array.
            reference = as_vector("extra reference", self.reference, len(self.axes)).copy()
            reference.setflags(write=False)
            object.__setattr__(self, "reference", reference)

    @property
    def size(self) -> int:
        """Number of axes kept."""
        return len(self.axes)

    def label(self) -> str:
        """E.g. ``hand - link2_end (xy)``."""
        return f"{self.frame} - {self.origin} ({self.axes})"

    def bind(self, arm: Arm) -> _BoundExtra:
        """Resolve the frames against ``arm``.

        Args:
            arm: the arm whose frames the names are.
        """
        return _BoundRelativePosition(
            arm.frame_id(self.frame), arm.frame_id(self.origin), [_AXES[a] for a in self.axes]
        )


@dataclass(frozen=True)
class JointPositions(ExtraCoordinate):
    """Selected joint positions as extra coordinates (e.g. an elbow joint of a 7-DoF arm).

    Attributes:
        joints: joint names.
        reference: shape (len(joints),) [rad]; ``None``: the nominal configuration.
    """

    joints: tuple[str, ...]
    reference: np.ndarray | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "joints", tuple(self.joints))
        if not self.joints:
            raise ParameterError("JointPositions needs at least one joint")
        if self.reference is not None:
            # A read-only copy: the frozen block must not follow the caller's array.
            reference = as_vector("extra reference", self.reference, len(self.joints)).copy()
            reference.setflags(write=False)
            object.__setattr__(self, "reference", reference)

    @property
    def size(self) -> int:
        """Number of joints."""
        return len(self.joints)

    def label(self) -> str:
        """E.g. ``q[panda_joint3]``."""
        return ", ".join(f"q[{name}]" for name in self.joints)

    def bind(self, arm: Arm) -> _BoundExtra:
        """Resolve the joints against ``arm``.

        Args:
            arm: the arm whose joints the names are.
        """
        return _BoundJointPositions([arm.joint_index(name) for name in self.joints])


def extra_from_spec(spec: Mapping[str, object]) -> ExtraCoordinate:
    """Build an extra coordinate from a catalog spec (see :class:`CatalogEntry`).

    Args:
        spec: the catalog's description of the block (its ``kind`` and names).
    """
    kind = spec.get("kind")
    reference = spec.get("reference")
    if kind == "relative_position":
        return RelativePosition(
            str(spec["frame"]),
            str(spec["origin"]),
            str(spec.get("axes", "xyz")),
            None if reference is None else np.asarray(reference, dtype=float),
        )
    if kind == "joint_positions":
        return JointPositions(tuple(spec["joints"]), reference)  # type: ignore[arg-type]
    raise ParameterError(f"unknown extra coordinate kind {kind!r}")


class _BoundExtra(ABC):
    size: int
    frames: tuple[int, ...] = ()
    """Frames whose world positions :meth:`values_batch` needs."""

    @abstractmethod
    def value(self, arm: Arm, data: pin.Data, q: np.ndarray) -> np.ndarray: ...

    def values_batch(
        self, arm: Arm, world_positions: dict[int, np.ndarray], q: np.ndarray
    ) -> np.ndarray | None:
        """Values at K recorded states, shape (K, size), or None if not vectorised."""
        return None

    @abstractmethod
    def jacobian(self, arm: Arm, data: pin.Data) -> np.ndarray: ...


class _BoundRelativePosition(_BoundExtra):
    def __init__(self, frame_id: int, origin_id: int, rows: list[int]) -> None:
        self.frame_id, self.origin_id, self.rows, self.size = frame_id, origin_id, rows, len(rows)
        self.frames = (frame_id, origin_id)

    def value(self, arm: Arm, data: pin.Data, q: np.ndarray) -> np.ndarray:
        offset = data.oMf[self.frame_id].translation - data.oMf[self.origin_id].translation
        return (arm._rotation_world_to_base @ offset)[self.rows]

    def values_batch(
        self, arm: Arm, world_positions: dict[int, np.ndarray], q: np.ndarray
    ) -> np.ndarray:
        offset = world_positions[self.frame_id] - world_positions[self.origin_id]
        return (offset @ arm._rotation_world_to_base.T)[:, self.rows]

    def jacobian(self, arm: Arm, data: pin.Data) -> np.ndarray:
        J_frame = arm.frame_jacobian_from_data(data, self.frame_id)
        J_origin = arm.frame_jacobian_from_data(data, self.origin_id)
        return (J_frame[:3] - J_origin[:3])[self.rows]


class _BoundJointPositions(_BoundExtra):
    def __init__(self, indices: list[int]) -> None:
        self.indices, self.size = indices, len(indices)

    def value(self, arm: Arm, data: pin.Data, q: np.ndarray) -> np.ndarray:
        return q[self.indices]

    def values_batch(
        self, arm: Arm, world_positions: dict[int, np.ndarray], q: np.ndarray
    ) -> np.ndarray:
        return q[:, self.indices]

    def jacobian(self, arm: Arm, data: pin.Data) -> np.ndarray:
        J = np.zeros((self.size, arm.nv))
        J[np.arange(self.size), self.indices] = 1.0
        return J


@dataclass
class CoordinateValues:
    """x1A, J_A and the tracked frame's placement at one configuration.

    Attributes:
        x1: task then extra coordinates, shape (m,) [m, rad].
        jacobian: ∂x1/∂q, shape (m, nv).
        position: tracked frame origin in the base frame, shape (3,) [m].
        rotation: tracked frame rotation in the base frame, shape (3, 3).
        chart: orientation chart of the angle components.
    """

    x1: np.ndarray
    jacobian: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    chart: str


class CoordinateMap:
    """Task and extra coordinates bound to an arm: evaluates x1A and J_A (eq. 3, 16).

    Args:
        arm: the arm.
        task: the task coordinates.
        extra: extra coordinate blocks (eq. 16), in order.
    """

    def __init__(
        self, arm: Arm, task: TaskCoordinates, extra: Sequence[ExtraCoordinate] = ()
    ) -> None:
        self.arm = arm
        self.task = task
        self.extra = tuple(extra)
        self._frame_id = arm.frame_id(task.frame)
        self._components = list(TASK_KINDS[task.kind])
        self._bound = [block.bind(arm) for block in self.extra]
        self.task_size = task.size
        self.extra_size = sum(block.size for block in self.extra)
        self.size = self.task_size + self.extra_size
        self._angle_mask = np.zeros(self.size, dtype=bool)
        if task.has_orientation:
            self._angle_mask[3:6] = True
        data = arm.create_data()
        q0 = np.asarray(arm.q_nominal)
        pin.framesForwardKinematics(arm.model, data, q0)
        references = []
        for block, bound in zip(self.extra, self._bound, strict=True):
            if block.reference is None:
                references.append(bound.value(arm, data, q0))
            else:
                references.append(np.asarray(block.reference, dtype=float))
        self.extra_reference = np.concatenate(references) if references else np.zeros(0)
        self.extra_reference.setflags(write=False)

    @property
    def angle_mask(self) -> np.ndarray:
        """Which entries of x1A are angles (wrapped in differences), shape (m,)."""
        return self._angle_mask

    def labels(self) -> list[str]:
        """One label per coordinate of x1A."""
        names = ["x", "y", "z", "a1", "a2", "a3"]
        labels = [names[i] for i in self._components]
        for block in self.extra:
            labels += [f"{block.label()}[{i}]" for i in range(block.size)]
        return labels

    def evaluate(self, data: pin.Data, q: np.ndarray, chart: str) -> CoordinateValues:
        """x1A and J_A at q.

        ``data`` must hold ``computeJointJacobians`` and ``updateFramePlacements`` at q.

        Args:
            data: Pinocchio data of the arm (see above).
            q: configuration, shape (nq,) [rad].
            chart: the Euler chart of the angles: ``"zyz"`` or ``"rpy"``.

        Returns:
            :class:`CoordinateValues` (x1 shape (m,), jacobian shape (m, nv)).
        """
        arm = self.arm
        placement = arm.placement_from_data(data, self._frame_id)
        J_frame = arm.frame_jacobian_from_data(data, self._frame_id)
        position = placement.translation
        rotation = placement.rotation
        if self.task.has_orientation:
            angles = charts.angles_from_rotation(rotation, chart)
            angle_rows = charts.inverse_angular_velocity_matrix(angles, chart) @ J_frame[3:]
            task_value = np.concatenate((position, angles))
            task_jacobian = np.vstack((J_frame[:3], angle_rows))
        else:
            task_value = position[self._components]
            task_jacobian = J_frame[self._components]
        if self._bound:
            x1 = np.concatenate([task_value, *(b.value(arm, data, q) for b in self._bound)])
            jacobian = np.vstack([task_jacobian, *(b.jacobian(arm, data) for b in self._bound)])
        else:
            x1, jacobian = task_value, task_jacobian
        return CoordinateValues(x1, jacobian, position, rotation, chart)

    def values(self, data: pin.Data, q: np.ndarray, chart: str) -> np.ndarray:
        """x1A only, shape (m,), from ``data`` holding frame placements at q.

        Cheaper than :meth:`evaluate` (no Jacobian): ``framesForwardKinematics`` is enough.

        Args:
            data: Pinocchio data of the arm (see above).
            q: configuration, shape (nq,) [rad].
            chart: the Euler chart of the angles: ``"zyz"`` or ``"rpy"``.
        """
        placement = self.arm.placement_from_data(data, self._frame_id)
        position = placement.translation
        if self.task.has_orientation:
            task_value = np.concatenate(
                (position, charts.angles_from_rotation(placement.rotation, chart))
            )
        else:
            task_value = position[self._components]
        if not self._bound:
            return task_value
        return np.concatenate([task_value, *(b.value(self.arm, data, q) for b in self._bound)])

    @property
    def frame_id(self) -> int:
        """Pinocchio index of the tracked frame."""
        return self._frame_id

    @property
    def components(self) -> tuple[int, ...]:
        """The components of p = [x, y, z, a1, a2, a3] the task tracks, in order."""
        return tuple(self._components)

    def extra_rows(self) -> tuple[tuple[str, int, int, int], ...] | None:
        """The extra coordinates row by row, for code that evaluates them without this map.

        Each row is ``("joint", joint index, 0, 0)`` (a :class:`JointPositions` entry) or
        ``("relative", frame id, origin frame id, base axis)`` (a :class:`RelativePosition`
        axis: base-axis component of the frame's origin minus the origin frame's).

        Returns:
            The rows, in x̃1's order, or None if a block is a user-defined
            :class:`ExtraCoordinate` (only :meth:`evaluate` knows it).
        """
        rows: list[tuple[str, int, int, int]] = []
        for bound in self._bound:
            if type(bound) is _BoundJointPositions:
                rows += [("joint", int(index), 0, 0) for index in bound.indices]
            elif type(bound) is _BoundRelativePosition:
                rows += [
                    ("relative", bound.frame_id, bound.origin_id, int(axis)) for axis in bound.rows
                ]
            else:
                return None
        return tuple(rows)

    def batch_frames(self) -> tuple[int, ...] | None:
        """Frames whose world positions :meth:`values_batch` needs (None: not vectorised)."""
        frames = {self._frame_id}
        for bound in self._bound:
            if type(bound).values_batch is _BoundExtra.values_batch:
                return None
            frames.update(bound.frames)
        return tuple(sorted(frames))

    def values_batch(
        self,
        q: np.ndarray,
        world_positions: dict[int, np.ndarray],
        position: np.ndarray,
        rotation: np.ndarray,
        chart: np.ndarray,
    ) -> np.ndarray:
        """x1A at K recorded states, shape (K, m), without per-state kinematics calls.

        Args:
            q: configurations, shape (K, nq) [rad].
            world_positions: world positions of :meth:`batch_frames`, each (K, 3) [m].
            position: the tracked frame in the base frame, shape (K, 3) [m].
            rotation: its rotation, shape (K, 3, 3).
            chart: chart of each state, shape (K,).
        """
        if self.task.has_orientation:
            angles = charts.angles_from_rotations(rotation.reshape(-1, 3, 3), chart)
            task_value = np.hstack((position, angles))
        else:
            task_value = position[:, self._components]
        # every extra is vectorised here (batch_frames() is not None): no None among them
        blocks: list[Any] = [b.values_batch(self.arm, world_positions, q) for b in self._bound]
        return np.hstack([task_value, *blocks]) if blocks else task_value

    def compute(self, q: object, chart: str = "zyz") -> CoordinateValues:
        """Convenience: run the kinematics at q (validated) and :meth:`evaluate`.

        Args:
            q: configuration, shape (nq,) [rad].
            chart: the Euler chart of the angles: ``"zyz"`` or ``"rpy"``.
        """
        q = self.arm.check_configuration(q)
        data = self.arm.create_data()
        pin.computeJointJacobians(self.arm.model, data, q)
        pin.updateFramePlacements(self.arm.model, data)
        return self.evaluate(data, q, chart)
