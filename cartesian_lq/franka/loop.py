"""The 1 kHz torque loop: read the state, step the controller, shape and send the torque.

:func:`run_torque_loop` drives any robot with pylibfranka's interface (``Robot``'s
``start_torque_control`` and ``stop``; the active control's ``readOnce`` and
``writeOnce``) and any controller of :func:`~cartesian_lq.simulate`'s protocol. It ends
in a clean stop whatever ends the run (the reference's last sample, Ctrl-C, a robot
error, an exception, a non-finite command): the torque ramps to zero at the rate limit
(:meth:`TorqueShaper.shape` fed zeros), then a last zero command marked
``motion_finished`` hands the arm back to the robot; where a ramp command cannot be
written, ``Robot.stop()`` is called instead. Where libfranka itself raised (the robot
aborted the motion: a reflex, a lost connection), the motion is over: nothing more is
sent and the error is reported.

Nothing is kept per cycle: the log's rows, the state buffers and the shaper's arrays
exist before the first read and are written in place, and the garbage collector is off
inside the loop. Each cycle still makes short-lived objects: pylibfranka's state and
its lists, the ``Torques`` command and the list it is built from, the reference
sample's view and the controller's command array.
"""

from __future__ import annotations

import gc
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ..references import ReferenceWindow
from ..simulation import Controller
from .log import RunLog
from .torque import TorqueShaper

__all__ = [
    "COMPLETED",
    "INTERRUPTED",
    "LoopOutcome",
    "TorqueCommand",
    "run_torque_loop",
]

COMPLETED = "completed"
"""Stop reason of a run that reached the reference's last sample."""
INTERRUPTED = "interrupted"
"""Stop reason of a run stopped by Ctrl-C (SIGINT)."""

TorqueCommand = Callable[[list[float], bool], Any]
"""Builds the command object ``writeOnce`` takes: (torques [N m], motion finished)."""


class _ActiveControl(Protocol):
    def readOnce(self) -> tuple[Any, Any]: ...

    def writeOnce(self, command: Any) -> None: ...


class _Robot(Protocol):
    def start_torque_control(self) -> _ActiveControl: ...

    def stop(self) -> None: ...


@dataclass(frozen=True)
class LoopOutcome:
    """How a loop ended.

    Attributes:
        reason: :data:`COMPLETED`, :data:`INTERRUPTED`, or what went wrong (one line).
        robot_errors: the robot's error names seen during the run (empty if none).
        ramp_cycles: cycles of the stop ramp that were sent.
        finished: whether the motion was ended with ``motion_finished`` (else
            ``Robot.stop()`` was called, or the robot had ended it).
    """

    reason: str
    robot_errors: tuple[str, ...]
    ramp_cycles: int
    finished: bool

    @property
    def ok(self) -> bool:
        """Whether the run completed with no robot error."""
        return self.reason == COMPLETED and not self.robot_errors


class _StopRequest:
    """A SIGINT handler that asks the loop to stop instead of raising mid-cycle."""

    def __init__(self) -> None:
        self.requested = False
        self._previous: Any = None
        self._installed = False

    def __enter__(self) -> _StopRequest:
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handle)
            self._installed = True
        return self

    def _handle(self, signum: int, frame: object) -> None:
        self.requested = True

    def __exit__(self, *exc: object) -> None:
        if self._installed:
            signal.signal(signal.SIGINT, self._previous)


def _error_names(errors: object) -> tuple[str, ...]:
    """The names of the active errors of a pylibfranka ``Errors`` (empty if none)."""
    if not errors:
        return ()
    text = str(errors).strip().strip("[]")
    return tuple(name.strip() for name in text.split(",") if name.strip()) or (text,)


def run_torque_loop(
    robot: _Robot,
    controller: Controller,
    samples: ReferenceWindow,
    shaper: TorqueShaper,
    log: RunLog,
    command: TorqueCommand,
    *,
    clock: Callable[[], float] = time.perf_counter,
) -> LoopOutcome:
    """Track ``samples`` with ``controller`` on ``robot`` until they end, then stop cleanly.

    Each cycle: read the state (q, q̇, the robot's clock, its errors), pick the reference
    sample at the robot's elapsed time (a cycle the robot ran without us skips its
    sample), step the controller, shape its command (clip, rate limit, never NaN),
    write it, record the row.

    Args:
        robot: a connected ``pylibfranka.Robot`` (or an object with its interface).
        controller: a controller of the :func:`~cartesian_lq.simulate` protocol whose
            command is the joint torque without gravity [N m] (the robot adds its own
            gravity compensation); ``dt`` must equal the shaper's.
        samples: the reference, one sample per cycle from t = 0, base frame.
        shaper: the torque limits and rate limiter (its last torque: what was sent).
        log: the record to fill (capacity: the samples plus the stop ramp).
        command: builds the command object from (torques, motion finished).
        clock: wall clock [s].

    Returns:
        The :class:`LoopOutcome`; the rows are in ``log``.
    """
    nv = shaper.size
    q = np.zeros(log.q.shape[1])
    v = np.zeros(nv)
    zeros = np.zeros(nv)
    steps = len(samples)
    capacity = log.capacity
    errors_seen: list[str] = []
    reporter: Any = controller if hasattr(controller, "diagnostics") else None
    error_rows = log.error.shape[1]
    window = bool(getattr(controller, "needs_window", False))
    horizon = int(getattr(controller, "horizon", 0) or 0) if window else 0
    reason = COMPLETED
    control: Any = None
    robot_side = True  # starting the motion is the robot's side
    controller.reset()
    gc_was_enabled = gc.isenabled()
    with _StopRequest() as stop:
        try:
            control = robot.start_torque_control()
            gc.disable()  # no collector pause inside the 1 kHz loop
            start_time = None
            last_read = float("nan")
            k = 0
            while k < capacity:
                robot_side = True  # an exception from here on is the robot's
                state, _duration = control.readOnce()
                robot_side = False
                now = clock()
                robot_errors = _error_names(state.current_errors)
                if robot_errors:
                    errors_seen.extend(robot_errors)
                    reason = f"robot error: {', '.join(robot_errors)}"
                    break
                if stop.requested:
                    reason = INTERRUPTED
                    break
                robot_time = state.time.to_sec()
                if start_time is None:
                    start_time = robot_time
                elapsed = robot_time - start_time
                index = round(elapsed / shaper.dt)
                if index + horizon >= steps:
                    break  # the reference has ended: COMPLETED
                q[:] = state.q
                v[:] = state.dq
                target = samples.segment(index, horizon) if window else samples[index]
                desired = controller.step_reference(q, v, target)
                sent = shaper.shape(desired)
                message = command(sent.tolist(), False)
                robot_side = True
                control.writeOnce(message)
                robot_side = False
                done = clock()
                log.robot_time[k] = elapsed
                log.sample[k] = index
                log.q[k] = q
                log.v[k] = v
                log.desired[k] = desired
                log.sent[k] = sent
                log.limited[k] = shaper.limited
                pose = state.O_T_EE
                log.tool_position[k] = pose[12:15]
                log.period[k] = now - last_read
                log.step_time[k] = done - now
                log.success_rate[k] = state.control_command_success_rate
                diagnostics = reporter.diagnostics if reporter is not None else None
                if error_rows and diagnostics is not None:
                    log.error[k] = diagnostics.error
                last_read = now
                k += 1
                log.count = k
                if shaper.nonfinite:
                    reason = "the controller returned a non-finite torque (held, then stopped)"
                    break
        except KeyboardInterrupt:  # outside the main thread SIGINT still raises
            reason = INTERRUPTED
        except Exception as error:  # the robot or the controller failed: stop cleanly
            reason = f"{type(error).__name__}: {' '.join(str(error).split())}"
            if robot_side:
                # libfranka raised on a read or write: the robot has ended the motion
                # (a reflex, a lost connection); it takes no ramp, and reading on would
                # wait for a motion that is over
                control = None
                errors_seen.append(reason)
        finally:
            if gc_was_enabled:
                gc.enable()
        ramp, finished, ramp_errors = _stop(robot, control, shaper, log, command, zeros, clock)
    errors_seen.extend(ramp_errors)
    return LoopOutcome(reason, tuple(dict.fromkeys(errors_seen)), ramp, finished)


def _stop(
    robot: _Robot,
    control: Any,
    shaper: TorqueShaper,
    log: RunLog,
    command: TorqueCommand,
    zeros: np.ndarray,
    clock: Callable[[], float],
) -> tuple[int, bool, list[str]]:
    """Ramp the torque to zero at the rate limit, then end the motion; (cycles, finished, errors).

    The ramp's rows are appended to ``log`` (``ramping`` True) while there is room.
    Where writing fails (the robot ended the motion on an error), ``Robot.stop()``.
    """
    if control is None:  # the motion never started, or the robot has ended it
        return 0, False, []
    errors: list[str] = []
    cycles = 0
    try:
        while shaper.cycles_to_zero() > 0:
            state, _duration = control.readOnce()
            now = clock()
            sent = shaper.shape(zeros)
            control.writeOnce(command(sent.tolist(), False))
            cycles += 1
            k = log.count
            if k < log.capacity:
                log.robot_time[k] = np.nan
                log.q[k] = state.q
                log.v[k] = state.dq
                log.sent[k] = sent
                log.ramping[k] = True
                log.step_time[k] = clock() - now
                log.count = k + 1
            errors.extend(_error_names(state.current_errors))
        control.readOnce()
        control.writeOnce(command(zeros.tolist(), True))
        return cycles, True, errors
    except Exception as error:
        errors.append(f"stop ramp: {type(error).__name__}: {' '.join(str(error).split())}")
        try:
            robot.stop()
        except Exception as stop_error:
            errors.append(f"stop: {type(stop_error).__name__}: {stop_error}")
        return cycles, False, errors
