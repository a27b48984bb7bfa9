"""A Cartesian LQ run on a Franka (Panda or FR3): connect, set up from the measured state, run.

:func:`connect` opens pylibfranka's ``Robot``; :func:`prepare` builds, from the arm's
description and the configuration the robot reports, everything a run needs (the
controller's gravity-free model, the controller, the reference starting at the tool's
current pose, the torque shaper); :func:`rehearse` simulates that run with the library's
own plant (nothing is sent); :func:`run_on_robot` runs it in the 1 kHz loop
(:func:`~cartesian_lq.franka.loop.run_torque_loop`) and returns a :class:`FrankaRun`.

The robot compensates gravity itself, so the controller's model is
:meth:`Arm.without_gravity <cartesian_lq.Arm.without_gravity>`: eq. (5) without g,
n + (V + C_a) q̇ + u, saturated at the joints' effort limits, is the torque sent.
"""

from __future__ import annotations

import inspect
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from .._checks import as_vector, positive_float
from ..actuators import Actuators
from ..arm import Arm
from ..catalog import load_arm
from ..controller import CartesianLQController
from ..defaults import default_extra, default_weights, make_trajectory, task_coordinates
from ..errors import CartesianLQError, ParameterError
from ..references import Reference, ReferenceWindow
from ..simulation import Plant, SimulationResult, simulate
from .log import LoopTiming, RunLog
from .loop import LoopOutcome, TorqueCommand, run_torque_loop
from .torque import FRANKA_CYCLE, FRANKA_MAX_TORQUE_RATE, TorqueShaper, per_joint

__all__ = [
    "FRANKA_JOINTS",
    "FrankaConnectionError",
    "FrankaRun",
    "FrankaSetup",
    "FrankaUnavailableError",
    "connect",
    "libfranka_command",
    "prepare",
    "rehearse",
    "run_on_robot",
]

FRANKA_JOINTS = 7
"""Joints of a Panda or FR3 arm."""

DEFAULT_LIMITS = "all"
"""The controller's ``limits`` option a run asks for (joint ranges, speeds and torques
inside the step), where this version of the library's controller has it."""

REALTIME_CHOICES = ("enforce", "ignore")
"""pylibfranka's ``RealtimeConfig``: refuse without a real-time kernel, or connect anyway."""


class FrankaUnavailableError(CartesianLQError, ImportError):
    """pylibfranka (the ``[franka]`` extra) is not installed."""


class FrankaConnectionError(CartesianLQError, ConnectionError):
    """The robot could not be reached, or refused the connection."""


def _pylibfranka() -> Any:
    try:
        import pylibfranka
    except ImportError as error:
        raise FrankaUnavailableError(
            f"pylibfranka is not installed ({error}): pip install 'cartesian-lq[franka]'"
        ) from error
    return pylibfranka


def connect(host: str, realtime: str = "enforce") -> Any:
    """A ``pylibfranka.Robot`` connected to ``host``.

    Args:
        host: the robot's address (the Control box's FCI address, or a simulator's).
        realtime: ``"enforce"`` (libfranka refuses without a real-time kernel: what a
            real arm needs) or ``"ignore"`` (a simulator, or a test).

    Raises:
        FrankaUnavailableError: pylibfranka is not installed.
        FrankaConnectionError: the robot cannot be reached or refuses.
        ParameterError: an unknown ``realtime``.
    """
    if realtime not in REALTIME_CHOICES:
        raise ParameterError(f"realtime must be one of {REALTIME_CHOICES}, got {realtime!r}")
    franka = _pylibfranka()
    config = (
        franka.RealtimeConfig.kEnforce if realtime == "enforce" else franka.RealtimeConfig.kIgnore
    )
    try:
        return franka.Robot(host, config)
    except Exception as error:  # NetworkException, RealtimeException, IncompatibleVersion
        message = " ".join(str(error).split())
        raise FrankaConnectionError(
            f"cannot connect to the robot at {host!r}: {type(error).__name__}: {message}"
        ) from error


def libfranka_command(joints: int = FRANKA_JOINTS) -> TorqueCommand:
    """A zero ``pylibfranka.Torques``: the command :func:`run_torque_loop` reuses every cycle.

    Args:
        joints: the robot's number of joints.
    """
    command: TorqueCommand = _pylibfranka().Torques([0.0] * joints)
    return command


@dataclass(frozen=True)
class FrankaSetup:
    """Everything a run needs, built by :func:`prepare`.

    Attributes:
        arm: the controller's model, gravity removed (the robot compensates it).
        actuators: the joint model the controller assumes beyond the URDF (J_a, C_a).
        controller: the controller (dt = 1 ms).
        reference: the trajectory, base frame, starting at rest at the tool's pose at q0.
        samples: the reference at every cycle of the run, ``duration / dt`` samples.
        q0: the configuration the robot reported at set-up, shape (7,) [rad].
        shaper: torque limits and rate limiter of what is sent.
        trajectory, size, period, duration: the run's description [-, m, s, s].
        limits: the controller's ``limits`` option in force, or None where the
            controller has none (then the shaper's torque clip is the only limit).
    """

    arm: Arm
    actuators: Actuators
    controller: CartesianLQController
    reference: Reference
    samples: ReferenceWindow
    q0: np.ndarray
    shaper: TorqueShaper
    trajectory: str
    size: float
    period: float
    duration: float
    limits: str | None = None


def _limit_options(limits: str | None) -> dict[str, str]:
    """``{"limits": limits}`` where the controller takes it; {} for the default where not."""
    if limits is None:
        return {}
    if "limits" in inspect.signature(CartesianLQController).parameters:
        return {"limits": limits}
    if limits == DEFAULT_LIMITS:
        return {}
    raise ParameterError(
        f"limits={limits!r}: this version of CartesianLQController has no limits option"
    )


def _joint_values(name: str, value: object | None, nv: int, default: np.ndarray) -> np.ndarray:
    if value is None:
        return default.copy()
    array = as_vector(name, per_joint(value, nv), nv)
    if np.any(array < 0.0):
        raise ParameterError(f"{name} must be >= 0 per joint, got {array}")
    return array


def prepare(
    source: str | Path | Arm,
    q0: Sequence[float] | np.ndarray,
    *,
    tip: str | None = None,
    coordinates: str | None = None,
    trajectory: str = "circle",
    size: float = 0.05,
    period: float = 2.0,
    duration: float = 4.0,
    rotor_inertia: object | None = None,
    joint_damping: object | None = None,
    rate_limit: float = FRANKA_MAX_TORQUE_RATE,
    torque_scale: float = 1.0,
    limits: str | None = DEFAULT_LIMITS,
) -> FrankaSetup:
    """Build a run from the arm's description and the configuration the robot reports.

    Args:
        source: catalog name (``"panda"``), URDF path, or an :class:`Arm` (with gravity:
            it is removed here).
        q0: the robot's measured configuration, shape (7,) [rad], inside the joint limits.
        tip: the tracked link (default the description's tip).
        coordinates: ``"pose"`` (default) or ``"position"``.
        trajectory: one of :data:`~cartesian_lq.defaults.TRAJECTORIES`, around the tool's
            pose at q0 (:func:`~cartesian_lq.defaults.make_trajectory`).
        size: trajectory size [m] (a circle's radius), > 0.
        period: trajectory period [s], > 0.
        duration: length of the run [s], > 0.
        rotor_inertia: J_a the model adds per joint [kg m²] (scalar or (7,)); default 0.
            The robot does not compensate its motors' reflected inertia.
        joint_damping: the joints' viscous friction [N m s/rad] (scalar or (7,)),
            replacing the URDF's ``<dynamics damping>``; default the URDF's.
        rate_limit: the torque rate limit [N m/s], default Franka's 1000.
        torque_scale: factor on the default torque weight P
            (:func:`~cartesian_lq.defaults.default_weights`), > 0; above 1 the
            controller is softer (smaller gains, larger errors, more tolerant of a
            late cycle and of model errors).
        limits: the controller's ``limits`` option (default :data:`DEFAULT_LIMITS`, used
            where the controller has the option; None: none).

    Raises:
        ParameterError: not a 7-joint arm, q0 outside the limits, bad sizes or times.
        UnknownRobotError, URDFNotFoundError, ...: see :func:`~cartesian_lq.load_arm`.
    """
    duration = positive_float("duration", duration)
    torque_scale = positive_float("torque_scale", torque_scale)
    size = positive_float("size", size)
    period = positive_float("period", period)
    loaded = source if isinstance(source, Arm) else load_arm(source, tip=tip)
    if loaded.nv != FRANKA_JOINTS:
        raise ParameterError(
            f"{loaded.name} has {loaded.nv} joints; a Panda or FR3 arm has {FRANKA_JOINTS}"
        )
    arm = loaded.without_gravity()
    start = arm.check_configuration(q0, "q0").copy()
    outside = (start < arm.lower_limits) | (start > arm.upper_limits)
    if np.any(outside):
        names = ", ".join(arm.joint_names[i] for i in np.flatnonzero(outside))
        raise ParameterError(
            f"the robot's configuration is outside {arm.name}'s joint limits at {names}: "
            f"q = {np.round(start, 4).tolist()}; is this the robot's description?"
        )
    nv = arm.nv
    inertia = _joint_values("rotor_inertia", rotor_inertia, nv, np.zeros(nv))
    damping = _joint_values("joint_damping", joint_damping, nv, np.asarray(arm.damping))
    extra_damping = damping - arm.damping
    if np.any(extra_damping < -1e-12):
        raise ParameterError(
            f"joint_damping {damping} is below the URDF's damping {arm.damping}: "
            "the model cannot remove friction the description has"
        )
    actuators = Actuators(inertia, np.maximum(extra_damping, 0.0), np.ones(nv), arm.effort_limits)
    task = task_coordinates(arm, coordinates or "pose")
    extra = default_extra(arm, task, q0=start)
    weights = default_weights(arm, task, extra)
    weights = replace(weights, torque=np.asarray(weights.torque, dtype=float) * torque_scale)
    controller = CartesianLQController(
        arm,
        coordinates=task,
        dt=FRANKA_CYCLE,
        weights=weights,
        extra=extra,
        actuators=actuators,
        servo_buffers=True,  # the allocation-free step: the loop copies what it keeps
        **_limit_options(limits),  # type: ignore[arg-type]
    )
    reference = make_trajectory(trajectory, arm, start, task, size, period)
    steps = max(1, round(duration / FRANKA_CYCLE))
    samples = reference.window(0.0, FRANKA_CYCLE, steps - 1)
    shaper = TorqueShaper(arm.effort_limits, rate_limit, FRANKA_CYCLE)
    return FrankaSetup(
        arm, actuators, controller, reference, samples, start, shaper, trajectory, size,
        period, duration, _limit_options(limits).get("limits"),
    )  # fmt: skip


def rehearse(setup: FrankaSetup) -> SimulationResult:
    """The run simulated with the library's plant (the model itself, gravity compensated).

    Nothing is sent to the robot. The plant is the controller's model, so this shows
    what the controller asks of the arm (torques, their rates, saturation), not how
    well the real arm will follow.

    Args:
        setup: the run's arm, controller, reference and start (:func:`setup_run`).
    """
    controller = setup.controller.with_weights()
    plant = Plant(setup.arm, actuators=setup.actuators)
    return simulate(setup.arm, controller, setup.reference, setup.q0, duration=setup.duration,
                    plant=plant)  # fmt: skip


WARM_UP_STEPS = 3
"""Controller steps taken before the loop (the first compiled step compiles, or loads
the kernels from numba's cache; the warm scheme's first step runs the reference code)."""


def warm_up(controller: Any, setup: FrankaSetup) -> None:
    """Step ``controller`` at rest at q0 a few times, then reset it, and compile the shaper.

    Nothing compiles inside the loop afterwards.

    Raises:
        ParameterError: the controller's command is not ``nv`` finite torques (a scalar
            would be broadcast to every joint by the loop's buffer copy).
    """
    v = np.zeros(setup.arm.nv)
    window = bool(getattr(controller, "needs_window", False))
    horizon = int(getattr(controller, "horizon", 0) or 0) if window else 0
    count = min(WARM_UP_STEPS, max(1, len(setup.samples) - horizon))
    for k in range(count):
        target = setup.samples.segment(k, horizon) if window else setup.samples[k]
        command = np.asarray(controller.step_reference(setup.q0, v, target))
        if command.shape != (setup.arm.nv,) or not np.all(np.isfinite(command)):
            raise ParameterError(  # the loop copies it into the command buffer unchecked
                f"the controller's command at rest at q0 must be {setup.arm.nv} finite "
                f"torques, got shape {command.shape}: {command!r}"
            )
    controller.reset()
    setup.shaper.warm_up()


@dataclass(frozen=True)
class FrankaRun:
    """A run on the robot: its setup, record, outcome and summary.

    Attributes:
        setup: what :func:`prepare` built.
        log: every cycle's row (:class:`~cartesian_lq.franka.log.RunLog`).
        outcome: how the loop ended (:class:`~cartesian_lq.franka.loop.LoopOutcome`).
        result: the tracking cycles as a :class:`SimulationResult` (t: the robot's clock).
        timing: the loop's timing (:class:`~cartesian_lq.franka.log.LoopTiming`).
        tool_offset: robot's ``O_T_EE`` position minus the model's tip position at the
            first cycle, shape (3,) [m] (a check of the description against the robot;
            it includes the robot's flange-to-end-effector transform ``F_T_EE``).
        summary: JSON-ready numbers (see :func:`run_on_robot`).
    """

    setup: FrankaSetup
    log: RunLog
    outcome: LoopOutcome
    result: SimulationResult
    timing: LoopTiming
    tool_offset: np.ndarray
    summary: dict[str, object]

    @property
    def ok(self) -> bool:
        """Whether the run completed with no robot error (:attr:`LoopOutcome.ok`)."""
        return self.outcome.ok


def run_on_robot(
    robot: Any,
    setup: FrankaSetup,
    command: TorqueCommand | None = None,
    *,
    meta: dict | None = None,
) -> FrankaRun:
    """Run ``setup`` on a connected robot in the 1 kHz loop, then stop cleanly.

    Args:
        robot: a connected ``pylibfranka.Robot`` (or an object with its interface).
        setup: from :func:`prepare`, built from this robot's current configuration.
        command: the command object written every cycle (default a new
            pylibfranka ``Torques``: :func:`libfranka_command`).
        meta: extra entries for the result's ``meta`` and the summary.

    Returns:
        The :class:`FrankaRun`. Its ``summary`` holds ``stop_reason``, ``ok``,
        ``robot_errors``, ``ramp_cycles``, ``motion_finished``, the tracking errors
        ``max_position_error_mm``, ``rms_position_error_mm``,
        ``max_orientation_error_rad`` (None if no cycle ran), ``peak_torque_Nm`` (sent,
        per joint), ``limited_fraction`` (cycles in which the shaper changed the
        command), ``tool_offset_mm``, and the :class:`LoopTiming` fields.
    """
    command = command or libfranka_command()
    controller = setup.controller
    warm_up(controller, setup)
    errors = controller.coordinates.size
    ramp = setup.shaper.longest_ramp + 2  # and the final command
    log = RunLog(len(setup.samples) + ramp, setup.arm.nq, setup.arm.nv, errors, FRANKA_CYCLE)
    outcome = run_torque_loop(robot, controller, setup.samples, setup.shaper, log, command)
    description = {
        "arm": setup.arm.name,
        "trajectory": setup.trajectory,
        "size": setup.size,
        "period": setup.period,
        "duration": setup.duration,
        "limits": setup.limits,
        **(meta or {}),
    }
    result = log.result(setup.arm, setup.samples, controller.task.frame, description)
    timing = log.timing()
    tool_offset = np.full(3, np.nan)
    if result.t.size:
        tool_offset = log.tool_position[0] - result.tip_position[0]
    ran = result.t.size > 0
    metrics = result.metrics() if ran else {}
    summary: dict[str, object] = {
        **description,
        "q0": setup.q0.tolist(),
        "stop_reason": outcome.reason,
        "ok": outcome.ok,
        "robot_errors": list(outcome.robot_errors),
        "ramp_cycles": outcome.ramp_cycles,
        "motion_finished": outcome.finished,
        "max_position_error_mm": metrics.get("max_position_error_mm"),
        "rms_position_error_mm": metrics.get("rms_position_error_mm"),
        "max_orientation_error_rad": metrics.get("max_orientation_error_rad"),
        "peak_torque_Nm": metrics.get("peak_torque_Nm"),
        "limited_fraction": float(np.mean(np.any(result.saturated, axis=1))) if ran else None,
        "tool_offset_mm": (tool_offset * 1e3).tolist(),
        **timing.as_dict(),
    }
    return FrankaRun(setup, log, outcome, result, timing, tool_offset, summary)
