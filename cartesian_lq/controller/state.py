"""What both implementations of the servo step share: the frozen configuration and the state.

:class:`ServoConfig` is everything decided once, at construction (sizes, weights, the
scheme, the actuators, the chart policy); :class:`ServoState` is what a step carries to
the next: the warm start (R, h) and the orientation chart. An implementation of the
step takes the configuration (at its construction), the state and the inputs, and
returns the command, the new state and the diagnostics
(:data:`~cartesian_lq.controller.diagnostics.StepResult`); it never writes into the
state it was given, and never reaches into the controller.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .. import charts
from ..actuators import Actuators
from ..arm import Arm
from ..coordinates import CoordinateMap, TaskCoordinates
from .models import Accelerating, ReferenceModel
from .schemes import Exact, Preview, RiccatiScheme, Warm


@dataclass(frozen=True, eq=False)
class ServoConfig:
    """The controller's settings and the weights resolved to arrays (read-only by rule).

    Attributes:
        arm: the arm.
        task: the task coordinates.
        coordinates: task and extra coordinates bound to the arm.
        dt: sample time [s].
        scheme: the Riccati scheme.
        model: the reference model (:mod:`~cartesian_lq.controller.models`).
        acceleration_decay: λ = exp(−dt / τ), the accelerating model's persistence of
            the task acceleration per sample over its horizon (1: constant; 1 for the
            other models, unused).
        discretization: ``"euler"`` or ``"zoh"``.
        actuators: the actuator model (eq. 2).
        chart_policy: when to switch between Z-Y-Z and roll-pitch-yaw.
        m: dim(x1A) = p + extra coordinates.
        p: number of task coordinates.
        nx: m + nv.
        x1_weight: diagonal of Q11 and Q̃ (eq. 15, 17), shape (m,).
        Q22: task velocity weight, shape (p,).
        W: joint velocity weight, shape (nv,).
        P: input weight, shape (nv, nv).
        friction: V + C_a, shape (nv,) [N m s/rad].
        frame_id: Pinocchio index of the tracked frame.
        angle_rows: rows of x1A that are angles, shape (≤ 3,).
        limits: ``"off"``, ``"torque"`` or ``"all"`` (:attr:`cartesian_lq.limits.Limits.mode`).
        limit_table: what :func:`cartesian_lq.limits.velocity_window` reads, shape
            (TABLE_ROWS, nv).
        barrier: the range barrier of the extra coordinates' reference
            (:func:`cartesian_lq.redundancy.barrier_table`, shape (3, nv)), or None: off.
    """

    arm: Arm
    task: TaskCoordinates
    coordinates: CoordinateMap
    dt: float
    scheme: RiccatiScheme
    model: ReferenceModel
    acceleration_decay: float
    discretization: str
    actuators: Actuators
    chart_policy: charts.ChartPolicy
    m: int
    p: int
    nx: int
    x1_weight: np.ndarray
    Q22: np.ndarray
    W: np.ndarray
    P: np.ndarray
    friction: np.ndarray
    frame_id: int
    angle_rows: np.ndarray
    limits: str
    limit_table: np.ndarray
    barrier: np.ndarray | None = None

    @property
    def has_friction(self) -> bool:
        """Whether V + C_a is nonzero (the exact velocity response under friction)."""
        return bool(np.any(self.friction))

    @property
    def gain(self) -> np.ndarray:
        """B_a, shape (nv,)."""
        return self.actuators.gain

    @property
    def ideal_inertia(self) -> bool:
        """Whether J_a = 0 (M⁻¹ from Pinocchio, no factorisation)."""
        return not np.any(self.actuators.rotor_inertia)

    # cached: the input checks of every step that does not take the compiled path read them
    @cached_property
    def preview(self) -> bool:
        """Whether the scheme is a :class:`Preview`."""
        return isinstance(self.scheme, Preview)

    @cached_property
    def accelerating(self) -> bool:
        """Whether the model is :class:`~cartesian_lq.controller.models.Accelerating`."""
        return isinstance(self.model, Accelerating)

    @cached_property
    def acceleration_terms(self) -> tuple[str, ...]:
        """The accelerations the model includes (empty but for the accelerating model)."""
        return self.model.terms if isinstance(self.model, Accelerating) else ()

    @cached_property
    def acceleration_estimate(self) -> str | None:
        """The accelerating model's estimate (None for the other models)."""
        return self.model.estimate if isinstance(self.model, Accelerating) else None

    @cached_property
    def next_sample(self) -> bool:
        """Whether the accelerating model takes ṙ2 from the next sample (forward)."""
        return self.acceleration_estimate == "next_sample"

    @cached_property
    def window(self) -> bool:
        """Whether a step takes a reference window (a preview, or the next sample)."""
        return self.preview or self.next_sample

    @cached_property
    def samples(self) -> int:
        """Reference samples per step: N + 1 for preview, 2 for the next sample, else 1."""
        if isinstance(self.scheme, Preview):
            return self.scheme.horizon + 1
        return 2 if self.next_sample else 1

    @property
    def warm(self) -> Warm | None:
        """The warm passes this scheme carries from step to step (None: no warm start)."""
        scheme = self.scheme
        if isinstance(scheme, Warm):
            return scheme
        if isinstance(scheme, Preview):
            return scheme.terminal_passes
        return None

    @property
    def exact(self) -> bool:
        """Whether the scheme is :class:`Exact`."""
        return isinstance(self.scheme, Exact)


_new = object.__new__


class ServoState:
    """The warm start (R, h) and the orientation chart carried from one step to the next.

    With the ``"accelerating"`` reference model it also carries the costate's slope
    ``g`` (:func:`cartesian_lq.lq.accelerating_passes`) and the task reference velocity
    and task Jacobian of the last two samples in this chart, from which the step takes
    the reference's acceleration and the J̇q̇ drift by backward differences.

    Immutable by rule: an implementation returns a new state and never writes into the
    one it was given, so a state read from :attr:`CartesianLQController.state` stays
    what it was. R and h are None before the first step (and after a reset); a state
    made by the compiled path holds them in its output block (:attr:`block`, as
    ``block[at : at + nx²]`` and the next nx floats) and forms the (read-only) arrays
    only when they are read; so too the samples (``history``).

    Args:
        chart: ``"zyz"`` or ``"rpy"``.
        R: the Riccati matrix, shape (nx, nx), or None.
        h: the costate, shape (nx,), or None (with R).
        block: a compiled step's output block holding R and h, instead of R and h.
        at: where R starts in ``block``.
        nx: the state size (with ``block``).
        slope: the costate's slope g along the horizon, shape (nx,), or None.
        previous: (r2 in the chart's coordinates, shape (p,), task Jacobian J_A of the
            task rows, shape (p, nv)) of the previous sample in this chart, or None.
        before: the same of the sample before that one (in this chart), or None.
        history: instead of ``previous`` and ``before``, where ``block`` holds them:
            (r2, r2 before, J_A, J_A's task rows before, valid flags, p, nv) offsets
            and sizes of the compiled block (:data:`cartesian_lq._compiled.layout.
            OUTPUT`; ``before`` is None unless both valid flags are equal).
    """

    __slots__ = (
        "_R",
        "_before",
        "_h",
        "_previous",
        "at",
        "block",
        "chart",
        "history",
        "nx",
        "slope",
    )

    def __init__(
        self,
        chart: str,
        R: np.ndarray | None = None,
        h: np.ndarray | None = None,
        *,
        block: np.ndarray | None = None,
        at: int = 0,
        nx: int = 0,
        slope: np.ndarray | None = None,
        previous: tuple[np.ndarray, np.ndarray] | None = None,
        before: tuple[np.ndarray, np.ndarray] | None = None,
        history: tuple[int, ...] | None = None,
    ) -> None:
        self.chart = chart
        self.slope = slope
        self._previous = previous
        self._before = before
        self.history = history
        self._R = R
        self._h = h
        self.block = block
        self.at = at
        self.nx = nx

    @classmethod
    def of_block(
        cls,
        chart: str,
        block: np.ndarray,
        at: int,
        nx: int,
        slope: np.ndarray | None = None,
        history: tuple[int, ...] | None = None,
    ) -> ServoState:
        """The keyword-built state of a compiled step, built without the keyword call.

        ``ServoState(chart, block=block, at=at, nx=nx, slope=slope, history=history)``.
        The compiled path makes one state per step; this skips the keyword call's
        argument handling (``benchmarks/bench_step.py`` times the step).

        Args:
            chart: ``"zyz"`` or ``"rpy"``.
            block: the compiled step's output block holding R and h.
            at: where R starts in ``block`` (h follows it).
            nx: the state size (R is nx x nx, h is (nx,)).
            slope: the costate's slope g along the horizon, shape (nx,) (a view of
                ``block``), or None.
            history: offsets and sizes of the previous samples in ``block``, as the
                class takes them, or None.
        """
        state = _new(cls)
        state.chart = chart
        state.slope = slope
        state._previous = None
        state._before = None
        state.history = history
        state._R = None
        state._h = None
        state.block = block
        state.at = at
        state.nx = nx
        return state

    @property
    def previous(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(r2 (p,), J_A's task rows (p, nv)) of the previous sample in this chart, or None."""
        if self._previous is None and self.history is not None:
            self._read_history()
        return self._previous

    @previous.setter
    def previous(self, sample: tuple[np.ndarray, np.ndarray] | None) -> None:
        self._previous = sample

    @property
    def before(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The same of the sample before :attr:`previous` in this chart, or None."""
        if self._previous is None and self.history is not None:
            self._read_history()
        return self._before

    @before.setter
    def before(self, sample: tuple[np.ndarray, np.ndarray] | None) -> None:
        self._before = sample

    def _read_history(self) -> None:
        """``previous`` and ``before`` as views of the block (``history``'s offsets)."""
        block = self.block
        assert block is not None and self.history is not None, "a compiled state"
        r2, r2_before, J_A, J_before, valid, p, nv = self.history
        self._previous = (block[r2 : r2 + p], block[J_A : J_A + p * nv].reshape(p, nv))
        if block[valid + 1] == block[valid]:  # the sample before is of this chart too
            self._before = (
                block[r2_before : r2_before + p],
                block[J_before : J_before + p * nv].reshape(p, nv),
            )

    @property
    def R(self) -> np.ndarray | None:
        """The Riccati matrix the next step starts from, shape (nx, nx), or None."""
        if self._R is None and self.block is not None:
            nx, at = self.nx, self.at
            R = self.block[at : at + nx * nx].reshape(nx, nx)
            R.flags.writeable = False
            self._R = R
        return self._R

    @property
    def h(self) -> np.ndarray | None:
        """The costate the next step starts from, shape (nx,), or None."""
        if self._h is None and self.block is not None:
            start = self.at + self.nx * self.nx
            h = self.block[start : start + self.nx]
            h.flags.writeable = False
            self._h = h
        return self._h

    @property
    def warm(self) -> bool:
        """Whether the state holds a warm start."""
        return self._R is not None or self.block is not None

    def __repr__(self) -> str:
        return f"ServoState(chart={self.chart!r}, warm={self.warm})"


def carry_warm_start(
    config: ServoConfig, state: ServoState, rotation: np.ndarray, new: str
) -> ServoState:
    """The state in the chart ``new``: R and h expressed in its coordinates, z_old = T z_new.

    Args:
        config: the configuration.
        state: the state in its chart.
        rotation: the tracked frame's rotation in the base frame, shape (3, 3).
        new: the chart to carry the warm start into.
    """
    if not state.warm:
        return ServoState(new)
    old = state.chart
    old_angles = charts.angles_from_rotation(rotation, old)
    new_angles = charts.angles_from_rotation(rotation, new)
    # d(old angles) = E_old⁻¹ E_new d(new angles), E = J_ωE of each chart.
    block = charts.inverse_angular_velocity_matrix(
        old_angles, old
    ) @ charts.angular_velocity_matrix(new_angles, new)
    T = np.eye(config.nx)  # position, extra and velocity blocks unchanged
    T[3:6, 3:6] = block
    R = T.T @ state.R @ T
    R = 0.5 * (R + R.T)
    slope = None if state.slope is None else T.T @ state.slope
    return ServoState(new, R, T.T @ state.h, slope=slope)  # previous: of the old chart


def select_chart(
    config: ServoConfig, state: ServoState, rotation: np.ndarray
) -> tuple[ServoState, bool]:
    """The chart policy at ``rotation``: (the state, carried if the chart changes, switched).

    Args:
        config: the configuration (its chart policy).
        state: the state in its chart (returned as is if the chart stays).
        rotation: the tracked frame's rotation in the base frame, shape (3, 3).
    """
    new = config.chart_policy.select(rotation, state.chart)
    if new == state.chart:
        return state, False
    return carry_warm_start(config, state, rotation, new), True
