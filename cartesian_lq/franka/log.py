"""The record of a run on the robot: what was measured and sent, and the loop's timing.

:class:`RunLog` holds arrays allocated before the loop starts; the loop writes one row
per cycle into them (:meth:`RunLog.store`, one compiled call that allocates nothing),
nothing else. After the run,
:meth:`RunLog.result` turns the tracking part into a
:class:`~cartesian_lq.simulation.SimulationResult` (the figures and metrics of a
simulated run apply unchanged) and :meth:`RunLog.timing` summarises the loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._compiled.dense import compiled
from ..arm import Arm
from ..references import ReferenceWindow
from ..simulation import SimulationResult

__all__ = ["ROW_ARRAYS", "LoopTiming", "RunLog"]

ROW_ARRAYS = (
    "robot_time",
    "sample",
    "q",
    "v",
    "desired",
    "sent",
    "limited",
    "error",
    "tool_position",
    "period",
    "step_time",
    "ramping",
    "success_rate",
)
"""The per-cycle arrays of a :class:`RunLog` (what :meth:`RunLog.save` writes)."""


@dataclass(frozen=True)
class LoopTiming:
    """Timing of the 1 kHz loop over the tracking cycles (the stop ramp's rows excluded).

    Attributes:
        cycles: cycles run.
        period_mean_ms, period_median_ms, period_p99_ms, period_max_ms: wall-clock time
            between consecutive state reads [ms], over every tracking cycle but the
            first (no read before it): the mean is the window's time over its periods.
        step_median_us, step_p99_us, step_max_us: time from the state read to the
            command written, the Python side of one cycle [us].
        robot_time_s: time the robot's clock advanced over the run [s].
        missed_cycles: robot cycles that got no command from us (the robot's clock
            advanced by more than one cycle between two reads), summed.
        late_cycles: reads after which the robot's clock had advanced more than one cycle.
        overruns: cycles whose Python side took longer than one cycle.
        command_success_rate_min: lowest ``control_command_success_rate`` the robot
            reported (the fraction of the last 100 commands it received) from the second
            cycle on (the first state comes before any command), or None.
    """

    cycles: int
    period_mean_ms: float
    period_median_ms: float
    period_p99_ms: float
    period_max_ms: float
    step_median_us: float
    step_p99_us: float
    step_max_us: float
    robot_time_s: float
    missed_cycles: int
    late_cycles: int
    overruns: int
    command_success_rate_min: float | None

    def as_dict(self) -> dict[str, object]:
        """The fields as a JSON-ready dictionary."""
        return dict(self.__dict__)


class RunLog:
    """Arrays for ``capacity`` cycles of a 7-joint (``nv``) run, filled by the loop.

    Args:
        capacity: rows to allocate (tracking cycles plus the stop ramp's).
        nq, nv: configuration and velocity sizes.
        errors: size of the controller's coordinate error (0: not recorded).
        dt: the control cycle [s].

    Attributes (each with a leading axis of ``count`` rows after the run):
        robot_time: the robot's clock at each read, from the first read [s], (K,).
        sample: index of the reference sample the controller was given, (K,).
        q, v: measured joint positions [rad] and velocities [rad/s], (K, nq), (K, nv).
        desired: the controller's command u_a, gravity excluded, (K, nv) [N m].
        sent: the torque written to the robot (clipped, rate-limited), (K, nv) [N m].
        limited: per joint, whether ``sent`` differs from ``desired``, (K, nv).
        error: the controller's coordinate error Δx1A, (K, m) [m, rad], NaN if unknown.
        tool_position: the robot's own end-effector position (``O_T_EE``), (K, 3) [m].
        period: wall time since the previous read [s], (K,) (NaN for the first).
        step_time: wall time from the read to the write [s], (K,).
        ramping: whether the row belongs to the stop ramp, (K,).
        success_rate: the robot's ``control_command_success_rate``, (K,).
    """

    def __init__(self, capacity: int, nq: int, nv: int, errors: int, dt: float) -> None:
        self.dt = dt
        self._count = np.zeros(1, dtype=np.int64)  # written by the compiled store
        self.robot_time = np.zeros(capacity)
        self.sample = np.zeros(capacity, dtype=np.int64)
        self.q = np.zeros((capacity, nq))
        self.v = np.zeros((capacity, nv))
        self.desired = np.zeros((capacity, nv))
        self.sent = np.zeros((capacity, nv))
        self.limited = np.zeros((capacity, nv), dtype=bool)
        self.error = np.full((capacity, errors), np.nan)
        self.tool_position = np.full((capacity, 3), np.nan)
        self.period = np.full(capacity, np.nan)
        self.step_time = np.zeros(capacity)
        self.ramping = np.zeros(capacity, dtype=bool)
        self.success_rate = np.full(capacity, np.nan)
        self._no_error = np.full(0, np.nan)
        # what the compiled store writes, as one argument (a call with 20 arguments or
        # more would make a tuple of them: CPython keeps no free list of those)
        self._rows = (
            self.robot_time, self.sample, self.q, self.v, self.desired, self.sent,
            self.limited, self.error, self.tool_position, self.period, self.step_time,
            self.success_rate, self.ramping, self._count,
        )  # fmt: skip

    def store(
        self,
        k: int,
        elapsed: float,
        sample: float,
        q: np.ndarray,
        v: np.ndarray,
        desired: np.ndarray,
        sent: np.ndarray,
        limited: np.ndarray,
        error: np.ndarray | None,
        tool: list[float],
        period: float,
        step_time: float,
        success_rate: float,
        ramping: bool,
    ) -> None:
        """Write row ``k`` (one cycle) and make it the last: ``count`` = k + 1.

        Allocates nothing (every array is given, float64 and contiguous as the loop's
        buffers are; ``tool`` is the robot's ``O_T_EE``, column-major 4x4, whose
        translation, entries 12-14, is stored). ``sample`` is the reference sample's
        index (a whole number, as a float); ``error`` None leaves the row NaN.

        Args:
            k: the row (the cycle's index).
            elapsed: time since the start of the loop [s].
            sample: the reference sample's index.
            q: measured joint positions, shape (nq,) [rad].
            v: measured joint velocities, shape (nv,) [rad/s].
            desired: the controller's torque, shape (nv,) [N m].
            sent: the torque sent, shape (nv,) [N m].
            limited: per joint, whether the shaper limited it, shape (nv,).
            error: task error, shape of the task; None leaves the row NaN.
            tool: the robot's ``O_T_EE``, 16 entries, column-major.
            period: the cycle's period [s].
            step_time: the controller step's wall time [s].
            success_rate: libfranka's control command success rate, in [0, 1].
            ramping: whether the stop ramp was on.
        """
        errors = self._no_error if error is None else error
        _store_row(
            k, elapsed, sample, q, v, desired, sent, limited, errors, tool[12], tool[13],
            tool[14], period, step_time, success_rate, ramping, self._rows,
        )  # fmt: skip

    def warm_up(self) -> None:
        """Compile :meth:`store`'s kernel (or load it from numba's cache); no row changes."""
        scratch = RunLog(1, self.q.shape[1], self.v.shape[1], self.error.shape[1], self.dt)
        nq, nv, errors = self.q.shape[1], self.v.shape[1], self.error.shape[1]
        tool = [0.0] * 16
        scratch.store(
            0, 0.0, 0.0, np.zeros(nq), np.zeros(nv), np.zeros(nv), np.zeros(nv),
            np.zeros(nv, dtype=bool), np.zeros(errors), tool, 0.0, 0.0, 1.0, False,
        )  # fmt: skip
        scratch.store(
            0, 0.0, 0.0, np.zeros(nq), np.zeros(nv), np.zeros(nv), np.zeros(nv),
            np.zeros(nv, dtype=bool), None, tool, 0.0, 0.0, 1.0, True,
        )  # fmt: skip

    @property
    def count(self) -> int:
        """Rows filled (the first ``count`` rows hold cycles)."""
        return int(self._count[0])

    @count.setter
    def count(self, rows: int) -> None:
        self._count[0] = rows

    @property
    def capacity(self) -> int:
        """Rows allocated."""
        return int(self.robot_time.size)

    def save(self, path: str | Path) -> Path:
        """Write the filled rows to a ``.npz`` file (one array per attribute, ``dt``); the path.

        Args:
            path: the ``.npz`` file written.
        """
        target = Path(path)
        target.parent.mkdir(parents=True, exist_ok=True)
        rows = slice(0, self.count)
        arrays = {name: getattr(self, name)[rows] for name in ROW_ARRAYS}
        np.savez(target, dt=np.array(self.dt), **arrays)
        return target

    def tracking(self) -> np.ndarray:
        """Boolean mask of the filled rows that were not part of the stop ramp, (K,)."""
        return ~self.ramping[: self.count]

    def timing(self) -> LoopTiming:
        """Timing of the tracking cycles (see :class:`LoopTiming`)."""
        rows = np.flatnonzero(self.tracking())
        period = self.period[rows]
        period = period[np.isfinite(period)]
        step = self.step_time[rows]
        clock = self.robot_time[rows]
        advance = np.diff(clock) / self.dt if clock.size > 1 else np.zeros(0)
        cycles_between = np.rint(advance).astype(np.int64)
        rates = self.success_rate[rows[1:]]  # the first read comes before any command
        rates = rates[np.isfinite(rates)]

        def stat(values: np.ndarray, fn, scale: float) -> float:
            return float(fn(values)) * scale if values.size else float("nan")

        return LoopTiming(
            cycles=int(rows.size),
            period_mean_ms=stat(period, np.mean, 1e3),
            period_median_ms=stat(period, np.median, 1e3),
            period_p99_ms=stat(period, lambda x: np.percentile(x, 99), 1e3),
            period_max_ms=stat(period, np.max, 1e3),
            step_median_us=stat(step, np.median, 1e6),
            step_p99_us=stat(step, lambda x: np.percentile(x, 99), 1e6),
            step_max_us=stat(step, np.max, 1e6),
            robot_time_s=float(clock[-1] - clock[0]) if clock.size else 0.0,
            missed_cycles=int(np.sum(np.maximum(cycles_between - 1, 0))),
            late_cycles=int(np.sum(cycles_between > 1)),
            overruns=int(np.sum(step > self.dt)),
            command_success_rate_min=float(np.min(rates)) if rates.size else None,
        )

    def result(
        self,
        arm: Arm,
        samples: ReferenceWindow,
        frame: str | None = None,
        meta: dict | None = None,
    ) -> SimulationResult:
        """The tracking rows as a :class:`SimulationResult` (t = the robot's clock).

        ``command`` is the torque sent, gravity excluded (the robot adds its own
        gravity compensation); ``saturated`` marks the joints the shaper changed.
        Tip placements are the model's forward kinematics of the measured q.

        Args:
            arm: the controller's arm model.
            samples: the reference the run was given, one sample per cycle.
            frame: the tracked frame (default the arm's tip).
            meta: free-form description stored in the result.
        """
        rows = np.flatnonzero(self.tracking())
        count = rows.size
        q = self.q[rows]
        frame_id = arm.frame_id(frame)
        world, rotation = arm.world_trajectories(q, (frame_id,), frame_id)
        tip_position, tip_rotation = arm.base_from_world(world[frame_id], rotation)
        assert tip_rotation is not None  # asked for with rotation_id
        index = self.sample[rows]
        has_rotation = samples.rotations is not None
        errors = self.error[rows] if self.error.shape[1] else None
        return SimulationResult(
            t=self.robot_time[rows].copy(),
            q=q,
            v=self.v[rows],
            command=self.sent[rows],
            saturated=self.limited[rows],
            tip_position=tip_position,
            tip_rotation=tip_rotation,
            reference_position=samples.positions[index].copy(),
            reference_velocity=samples.velocities[index].copy(),
            reference_rotation=samples.rotations[index].copy() if has_rotation else None,  # type: ignore[index]
            coordinates=None,
            coordinate_error=errors,
            chart=np.full(count, "zyz", dtype="<U3"),
            step_time=self.step_time[rows].copy(),
            dt=self.dt,
            meta=dict(meta or {}),
            diverged=not bool(np.all(np.isfinite(q)) and np.all(np.isfinite(self.v[rows]))),
        )


@compiled
def _store_row(
    k, elapsed, sample, q, v, desired, sent, limited, error, x, y, z, period, step_time,
    success_rate, ramping, rows,
):  # fmt: skip  # pragma: no cover - compiled
    """Row k of every per-cycle array of a RunLog (``rows``), in place; an empty ``error``: NaN."""
    (
        robot_time_rows, sample_rows, q_rows, v_rows, desired_rows, sent_rows, limited_rows,
        error_rows, tool_rows, period_rows, step_rows, success_rows, ramping_rows, count,
    ) = rows  # fmt: skip
    robot_time_rows[k] = elapsed
    sample_rows[k] = int(sample)
    for i in range(q.size):
        q_rows[k, i] = q[i]
    for i in range(v.size):
        v_rows[k, i] = v[i]
        desired_rows[k, i] = desired[i]
        sent_rows[k, i] = sent[i]
        limited_rows[k, i] = limited[i]
    for i in range(error_rows.shape[1]):
        error_rows[k, i] = error[i] if error.size == error_rows.shape[1] else math.nan
    tool_rows[k, 0] = x
    tool_rows[k, 1] = y
    tool_rows[k, 2] = z
    period_rows[k] = period
    step_rows[k] = step_time
    success_rows[k] = success_rate
    ramping_rows[k] = ramping
    count[0] = k + 1
