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

The loop's own code allocates nothing per cycle (``tests/test_franka_loop.py`` counts
it with tracemalloc): the log's rows, the state buffers, the shaper's arrays, one
reusable command object (``Torques``, its ``tau_J`` assigned from a memoryview of the
shaper's output) and the reference of every cycle exist before the first read and are
written in place; the cycle numbers are ``int`` objects made once (an ``int`` above 256
is a new object), the reference is found by a float key; the garbage collector is off
inside the loop. The runner's controller allocates nothing either
(``servo_buffers=True``: its command and diagnostics are buffers it reuses, which the
loop copies at once; the same test, with a 5 mm circle, in which no limit binds). What
remains per cycle is what pylibfranka makes (the state it returns, a list per array
attribute read, the conversion of ``tau_J``; README, "A real Franka").
"""

from __future__ import annotations

import gc
import math
import signal
import threading
import time
from collections.abc import Callable, Sequence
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


class TorqueCommand(Protocol):
    """The command ``writeOnce`` takes (pylibfranka's ``Torques``), reused every cycle."""

    tau_J: Sequence[float]
    """The joint torques [N m], assigned a sequence of 7 floats each cycle."""
    motion_finished: bool
    """Set on the last command: the motion ends, the robot takes over."""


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


def _fill_float_free_list() -> None:
    """Make and drop 100 floats (CPython keeps up to 100 freed floats for reuse).

    The floats of the next cycles (times, periods) are then served without an allocation.
    """
    floats = [k + 0.5 for k in range(100)]
    del floats


def _targets(samples: ReferenceWindow, horizon: int, window: bool) -> dict[float, Any]:
    """The controller's reference of every cycle, by sample number as a float key.

    A preview controller's window of ``horizon + 1`` samples, else the sample; views
    made once before the loop (no copy). The keys are floats so that the loop, which
    computes the sample number in float arithmetic, finds it without making an ``int``.
    """
    last = len(samples) - 1 - horizon
    if window:
        return {float(k): samples.segment(k, horizon) for k in range(last + 1)}
    return {float(k): samples[k] for k in range(last + 1)}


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
    write it, record the row. The shaper's and the log's kernels are compiled (or
    loaded) before the motion starts.

    Args:
        robot: a connected ``pylibfranka.Robot`` (or an object with its interface).
        controller: a controller of the :func:`~cartesian_lq.simulate` protocol whose
            command is the joint torque without gravity [N m] (the robot adds its own
            gravity compensation); ``dt`` must equal the shaper's.
        samples: the reference, one sample per cycle from t = 0, base frame.
        shaper: the torque limits and rate limiter (its last torque: what was sent).
        log: the record to fill (capacity: the samples plus the stop ramp).
        command: the command object written every cycle (``pylibfranka.Torques``): its
            ``tau_J`` is assigned each cycle, ``motion_finished`` set on the last.
        clock: wall clock [s].

    Returns:
        The :class:`LoopOutcome`; the rows are in ``log``.
    """
    nv = shaper.size
    q = np.zeros(log.q.shape[1])
    v = np.zeros(nv)
    desired = np.zeros(nv)  # the controller's command, as the shaper's kernel takes it
    error = np.full(log.error.shape[1], np.nan)
    errors_seen: list[str] = []
    reporter: Any = controller if hasattr(controller, "diagnostics") else None
    records_error = bool(log.error.shape[1]) and reporter is not None
    window = bool(getattr(controller, "needs_window", False))
    horizon = int(getattr(controller, "horizon", 0) or 0) if window else 0
    targets = _targets(samples, horizon, window)
    last_start = float(len(samples) - 1 - horizon)  # the last cycle's sample number
    rows = list(range(log.capacity))  # the cycle numbers, as objects made once
    sent_values = shaper.last.data  # what tau_J is assigned: the shaper's output
    dt = shaper.dt
    reason = COMPLETED
    control: Any = None
    robot_side = True  # starting the motion is the robot's side
    shaper.warm_up()
    log.warm_up()
    controller.reset()
    gc_was_enabled = gc.isenabled()
    with _StopRequest() as stop:
        try:
            command.motion_finished = False
            control = robot.start_torque_control()
            gc.disable()  # no collector pause inside the 1 kHz loop (and its stop ramp)
            start_time = math.nan
            last_read = math.nan
            _fill_float_free_list()
            for k in rows:
                robot_side = True  # an exception from here on is the robot's
                state, _duration = control.readOnce()
                robot_side = False
                now = clock()
                if state.current_errors:
                    robot_errors = _error_names(state.current_errors)
                    errors_seen.extend(robot_errors)
                    reason = f"robot error: {', '.join(robot_errors)}"
                    break
                if stop.requested:
                    reason = INTERRUPTED
                    break
                robot_time = state.time.to_sec()
                if k == 0:
                    start_time = robot_time
                elapsed = robot_time - start_time
                sample = (elapsed / dt + 0.5) // 1.0  # the sample number, a float
                if sample > last_start:
                    break  # the reference has ended: COMPLETED
                q[...] = state.q
                v[...] = state.dq
                desired[...] = controller.step_reference(q, v, targets[sample])
                shaper.shape(desired)
                command.tau_J = sent_values
                robot_side = True
                control.writeOnce(command)
                robot_side = False
                done = clock()
                if records_error:
                    diagnostics = reporter.diagnostics
                    if diagnostics is None:
                        error.fill(math.nan)
                    else:
                        error[...] = diagnostics.error
                log.store(
                    k, elapsed, sample, q, v, desired, shaper.last, shaper.limited, error,
                    state.O_T_EE, now - last_read, done - now,
                    float(state.control_command_success_rate), False,
                )  # fmt: skip
                last_read = now
                if shaper.nonfinite:
                    reason = "the controller returned a non-finite torque (held, then stopped)"
                    break
        except KeyboardInterrupt:  # outside the main thread SIGINT still raises
            reason = INTERRUPTED
        except Exception as error_raised:  # the robot or the controller failed: stop cleanly
            reason = f"{type(error_raised).__name__}: {' '.join(str(error_raised).split())}"
            if robot_side:
                # libfranka raised on a read or write: the robot has ended the motion
                # (a reflex, a lost connection); it takes no ramp, and reading on would
                # wait for a motion that is over
                control = None
                errors_seen.append(reason)
        try:
            ramp, finished, ramp_errors = _stop(robot, control, shaper, log, command, (q, v), clock)
        finally:
            if gc_was_enabled:
                gc.enable()
    errors_seen.extend(ramp_errors)
    return LoopOutcome(reason, tuple(dict.fromkeys(errors_seen)), ramp, finished)


def _stop(
    robot: _Robot,
    control: Any,
    shaper: TorqueShaper,
    log: RunLog,
    command: TorqueCommand,
    buffers: tuple[np.ndarray, np.ndarray],
    clock: Callable[[], float],
) -> tuple[int, bool, list[str]]:
    """Ramp the torque to zero at the rate limit, then end the motion; (cycles, finished, errors).

    The ramp's rows are appended to ``log`` (``ramping`` True, the controller's command
    zero) while there is room; like the loop's, its cycles allocate nothing of ours
    (``buffers``: the loop's q and q̇ arrays). Where writing fails (the robot ended the
    motion on an error), ``Robot.stop()``.
    """
    if control is None:  # the motion never started, or the robot has ended it
        return 0, False, []
    q, v = buffers
    errors: list[str] = []
    sent = 0  # ramp cycles written (rebound to enumerate's numbers: no new int)
    zeros = np.zeros(shaper.size)
    sent_values, zero_values = shaper.last.data, zeros.data
    # the log's row of each ramp cycle (None past its capacity), made before the ramp:
    # fed zeros, the shaper reaches zero in cycles_to_zero() cycles
    first = log.count
    ramp_rows = [
        k if k < log.capacity else None for k in range(first, first + shaper.cycles_to_zero())
    ]
    _fill_float_free_list()
    try:
        for cycle, k in enumerate(ramp_rows, 1):
            state, _duration = control.readOnce()
            now = clock()
            shaper.shape(zeros)
            command.tau_J = sent_values
            control.writeOnce(command)
            sent = cycle
            if state.current_errors:
                errors.extend(_error_names(state.current_errors))
            if k is not None:
                q[...] = state.q
                v[...] = state.dq
                log.store(
                    k, math.nan, 0.0, q, v, zeros, shaper.last, shaper.limited, None,
                    state.O_T_EE, math.nan, clock() - now,
                    float(state.control_command_success_rate), True,
                )  # fmt: skip
        control.readOnce()
        command.tau_J = zero_values
        command.motion_finished = True
        control.writeOnce(command)
        return sent, True, errors
    except Exception as error:
        errors.append(f"stop ramp: {type(error).__name__}: {' '.join(str(error).split())}")
        try:
            robot.stop()
        except Exception as stop_error:
            errors.append(f"stop: {type(stop_error).__name__}: {stop_error}")
        return sent, False, errors
