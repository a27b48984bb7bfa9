r"""``cartesian-lq track``: a standard trajectory with any arm, every setting defaulted.

:func:`run_track` loads an arm (a catalog name or a URDF path), takes its task
coordinates, extra coordinates, weights, start configuration and trajectory from
:mod:`cartesian_lq.defaults`, simulates the closed loop and summarises it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._checks import choice, positive_float
from ..arm import Arm
from ..catalog import load_arm
from ..controller import AccelerationEstimate, CartesianLQController
from ..coordinates import ExtraCoordinate, TaskCoordinates
from ..defaults import (
    RAMP_FRACTION,
    SIZE_FRACTION,
    TRAJECTORIES,
    arm_reach,
    default_extra,
    default_period,
    default_weights,
    make_trajectory,
    start_configuration,
    task_coordinates,
)
from ..errors import ParameterError
from ..references import Reference
from ..simulation import SimulationResult, simulate
from ..tuning import TARGET_ERROR, start_margins, tune_weights
from ..weights import Weights
from .settings import limits_from_options, model_from_options, scheme_from_options

__all__ = ["WEIGHT_CHOICES", "TrackRun", "TrackSetup", "run_track", "setup_track"]

_RECORDED = (
    "riccati",
    "iterations",
    "feedforward",
    "acceleration_estimate",
    "horizon",
    "limits",
    "limit_barrier",
)
"""The controller's settings a run's summary holds (:meth:`~cartesian_lq.controller.
CartesianLQController.settings_record`)."""

WEIGHT_CHOICES = ("tuned", "bryson")
"""``run_track(weights=...)``: tuned by :func:`~cartesian_lq.tuning.tune_weights` or the
tolerances of :func:`~cartesian_lq.defaults.default_weights` as they are."""


# --------------------------------------------------------------------------------------
# Result
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TrackRun:
    """Everything one :func:`run_track` call built and measured.

    Attributes:
        arm: the arm.
        controller: the controller (its ``weights``, ``coordinates`` hold the defaults).
        reference: the trajectory tracked (base frame).
        q0: start configuration, shape (nq,) [rad].
        result: the closed-loop record.
        summary: JSON-ready numbers and settings (see :func:`run_track`).
    """

    arm: Arm
    controller: CartesianLQController
    reference: Reference
    q0: np.ndarray
    result: SimulationResult
    summary: dict[str, object]


# --------------------------------------------------------------------------------------
# The run
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class TrackSetup:
    """What a standard track run is made of before any weights are tuned or run.

    Attributes:
        arm: the arm.
        task: its task coordinates.
        q0: start configuration, shape (nq,) [rad].
        extra: the extra coordinate blocks (eq. 16), referenced at q0.
        weights: the tolerance (Bryson) weights of
            :func:`~cartesian_lq.defaults.default_weights`.
        trajectory: the trajectory's name (one of
            :data:`~cartesian_lq.defaults.TRAJECTORIES`).
        size: trajectory size [m].
        period: trajectory period [s].
        reference: the trajectory (base frame).
    """

    arm: Arm
    task: TaskCoordinates
    q0: np.ndarray
    extra: tuple[ExtraCoordinate, ...]
    weights: Weights
    trajectory: str
    size: float
    period: float
    reference: Reference


def setup_track(
    source: str | Path | Arm,
    *,
    tip: str | None = None,
    base: str | None = None,
    coordinates: str | None = None,
    trajectory: str = "circle",
    size: float | None = None,
    period: float | None = None,
    q0: object | None = None,
) -> TrackSetup:
    """The arm, coordinates, start, extra coordinates, weights and trajectory of a track run.

    The part of :func:`run_track` that derives every setting from the arm (the
    arguments mean the same); the sweeps build their runs on it too.

    Args:
        source: catalog name, URDF path, or an :class:`Arm`.
        tip: tip link (see :func:`load_arm`); not with an :class:`Arm`.
        base: base link (see :func:`load_arm`); not with an :class:`Arm`.
        coordinates: ``"pose"``, ``"position"`` or ``"planar"``; default
            :func:`~cartesian_lq.defaults.default_coordinates`.
        trajectory: one of :data:`~cartesian_lq.defaults.TRAJECTORIES`.
        size: trajectory size [m], > 0; default 5 % of the reach.
        period: trajectory period [s], > 0; default
            :func:`~cartesian_lq.defaults.default_period`.
        q0: start configuration, shape (nq,) [rad], inside the joint limits; default
            :func:`~cartesian_lq.defaults.start_configuration`.

    Raises:
        As :func:`run_track`, but for the controller's options.
    """
    kind = choice("trajectory", trajectory, TRAJECTORIES)
    if size is not None:
        size = positive_float("size", size)
    if period is not None:
        period = positive_float("period", period)
    if isinstance(source, Arm):
        if tip is not None or base is not None:
            raise ParameterError("tip and base select a chain when loading; the arm is loaded")
        arm = source
    else:
        arm = load_arm(source, tip=tip, base=base)
    arm.require_dynamics()  # before the start search: a kinematic-only arm fails here
    task = task_coordinates(arm, coordinates)
    if q0 is None:
        start = start_configuration(arm, task)
    else:
        start = arm.check_configuration(q0, "q0")
        outside = (start < arm.lower_limits) | (start > arm.upper_limits)
        if np.any(outside):
            names = [arm.joint_names[i] for i in np.flatnonzero(outside)]
            raise ParameterError(
                f"q0 is outside the joint limits at {', '.join(names)}: q0 = {start}, "
                f"limits {arm.lower_limits} .. {arm.upper_limits}"
            )
    extra = tuple(default_extra(arm, task, q0=start))
    bryson = default_weights(arm, task, extra)
    size = SIZE_FRACTION * arm_reach(arm) if size is None else size
    period = default_period(kind, arm, start, task, size) if period is None else period
    reference = make_trajectory(kind, arm, start, task, size, period)
    return TrackSetup(arm, task, start, extra, bryson, kind, size, period, reference)


def run_track(
    source: str | Path | Arm,
    *,
    tip: str | None = None,
    base: str | None = None,
    coordinates: str | None = None,
    trajectory: str = "circle",
    size: float | None = None,
    period: float | None = None,
    duration: float = 2.0,
    dt: float = 1e-3,
    riccati: str = "warm",
    iterations: int = 2,
    feedforward: str | None = None,
    acceleration_estimate: AccelerationEstimate | None = None,
    horizon: int | None = None,
    preview_sweep: str | None = None,
    q0: object | None = None,
    weights: str = "tuned",
    target_error: float = TARGET_ERROR,
    progress: bool = False,
    limits: str = "all",
    limit_barrier: float | None = None,
) -> TrackRun:
    """Track a standard trajectory with any arm, every setting defaulted from the arm.

    Loads the arm, then takes from :mod:`cartesian_lq.defaults` its
    ``default_coordinates``, ``start_configuration`` (unless ``q0`` is given),
    ``default_extra`` (references at q0), ``default_weights`` and ``make_trajectory``,
    builds a :class:`CartesianLQController` and runs :func:`simulate` from rest at q0.
    By default the torque weight is first tuned to the trajectory
    (:func:`~cartesian_lq.tuning.tune_weights`: the least-torque rung of a ladder of
    factors on P whose closed-loop rehearsal of this very run tracks within
    ``target_error``, unsaturated, peak torques at most 0.8 of the limits); the chosen
    rung's rehearsal is the run.

    Args:
        source: catalog name, URDF path, or an :class:`Arm`.
        tip: tip link (see :func:`load_arm`); not with an :class:`Arm`.
        base: base link (see :func:`load_arm`); not with an :class:`Arm`.
        coordinates: ``"pose"``, ``"position"`` or ``"planar"``; default
            :func:`~cartesian_lq.defaults.default_coordinates`.
        trajectory: one of :data:`~cartesian_lq.defaults.TRAJECTORIES`.
        size: trajectory size [m]; default 5 % of the reach.
        period: trajectory period [s]; default
            :func:`~cartesian_lq.defaults.default_period` (2 s, longer where a joint
            would need more than half its speed limit).
        duration: simulated time [s], > 0.
        dt: control period [s], > 0.
        riccati: ``"warm"``, ``"exact"`` or ``"preview"`` (:class:`CartesianLQController`).
        iterations: warm Riccati passes per sample, >= 1.
        feedforward: ``"accelerating"``, ``"moving"`` or ``"paper"``
            (:class:`CartesianLQController`); default
            :func:`~cartesian_lq.apps.settings.default_feedforward` (``"accelerating"``,
            ``"moving"`` with a preview).
        acceleration_estimate: ``"second_order"``, ``"first_order"`` or
            ``"next_sample"``, how the accelerating model estimates the task
            acceleration (:class:`CartesianLQController`); default (None)
            ``"second_order"``.
        horizon: preview horizon [samples], with ``riccati="preview"`` only.
        preview_sweep: ``"costate"`` (the default preview) or ``"riccati"`` (the
            paper's finite-horizon sweep from R(N) = 0), with ``riccati="preview"`` only.
        q0: start configuration, shape (nq,) [rad], inside the joint limits.
        weights: ``"tuned"`` (default) or ``"bryson"`` (the tolerances of
            :func:`~cartesian_lq.defaults.default_weights`, no rehearsal).
        target_error: accuracy target of the tuning [m], > 0.
        progress: show a progress bar (of each rehearsal when tuning).
        limits: ``"all"`` (default: torque, speed and range limits kept inside the step),
            ``"torque"`` (the command clipped) or ``"off"`` (:mod:`cartesian_lq.limits`).
        limit_barrier: width [rad or m] of the range barrier on the extra coordinates
            (:mod:`cartesian_lq.redundancy`), 0: off; default (None) 0.3 with
            ``limits="all"`` on an arm with extra coordinates.

    Returns:
        A :class:`TrackRun`. Its ``summary`` holds ``arm``, ``nv``, ``coordinates``,
        ``extra`` (labels), ``trajectory``, ``size`` [m], ``period`` [s],
        ``ramp_time`` [s], ``duration`` [s], ``dt`` [s], ``riccati``, ``iterations``,
        ``feedforward``, ``acceleration_estimate`` (None for the other models),
        ``horizon``, ``q0`` [rad], ``max_position_error_mm``,
        ``rms_position_error_mm`` (over the tracked axes: x, y for planar),
        ``max_orientation_error_rad`` (None without orientation),
        ``peak_torque_Nm`` and ``effort_limit_Nm`` (per joint, None if unlimited),
        ``peak_torque_fraction`` (largest peak over limit), ``saturated_fraction``,
        ``all_finite``, ``diverged``, ``diverged_at_s`` (the time of the last sample
        recorded, None for a finite run), ``step_time_us_median``, ``weights``
        (``"tuned"`` or ``"bryson"``), ``torque_scale`` (the factor on the default P),
        ``tuning`` (:meth:`Tuning.as_dict <cartesian_lq.tuning.Tuning.as_dict>`: the
        target, every rehearsal, whether the target was met and why; None for
        ``"bryson"``), ``spectral_radius`` and ``gain_margin`` (the frozen loop at the
        start, :func:`~cartesian_lq.tuning.start_margins`). A run that diverged or
        became non-finite has None for its three errors: it has none.

    Raises:
        UnknownRobotError, URDFNotFoundError, FrameNotFoundError...: see
            :func:`load_arm`.
        ParameterError: an unknown trajectory or coordinates, size, period, duration
            or dt not positive, q0 outside the joint limits, bad controller options.
        ShapeError, NonFiniteError: a malformed q0.
        MissingDynamicsError: the arm has no masses, or a joint moves none
            (:meth:`Arm.require_dynamics`).
    """
    weights = choice("weights", weights, WEIGHT_CHOICES)
    duration = positive_float("duration", duration)
    dt = positive_float("dt", dt)
    setup = setup_track(
        source,
        tip=tip,
        base=base,
        coordinates=coordinates,
        trajectory=trajectory,
        size=size,
        period=period,
        q0=q0,
    )
    arm, task, start, extra, bryson = setup.arm, setup.task, setup.q0, setup.extra, setup.weights
    kind, size, period, reference = setup.trajectory, setup.size, setup.period, setup.reference
    scheme = scheme_from_options(
        riccati, iterations=iterations, horizon=horizon, preview_sweep=preview_sweep
    )
    model = model_from_options(feedforward, scheme, acceleration_estimate=acceleration_estimate)
    kept = limits_from_options(limits, limit_barrier)
    tuning = None
    if weights == "tuned":
        tuning = tune_weights(
            arm,
            reference,
            start,
            dt=dt,
            duration=duration,
            coordinates=task,
            extra=extra,
            weights=bryson,
            target_error=target_error,
            riccati=scheme,
            model=model,
            progress=progress,
            limits=kept,
        )
        controller, result, margins = tuning.controller, tuning.result, tuning.chosen.margins
    else:
        controller = CartesianLQController(
            arm,
            coordinates=task,
            dt=dt,
            weights=bryson,
            extra=extra,
            riccati=scheme,
            model=model,
            limits=kept,
        )
        result = simulate(arm, controller, reference, start, duration=duration, progress=progress)
        margins = start_margins(controller, start, reference)
    axes = "xy" if task.kind == "planar" else "xyz"
    metrics = result.metrics(axes=axes)
    effort = np.asarray(arm.effort_limits, dtype=float)
    peak = np.asarray(metrics["peak_torque_Nm"], dtype=float)
    finite = np.isfinite(effort)
    happened = bool(metrics["all_finite"])
    if not happened:  # the errors of a run that did not happen are no errors
        for key in ("max_position_error_mm", "rms_position_error_mm", "max_orientation_error_rad"):
            metrics[key] = None
    record = controller.settings_record()
    summary: dict[str, object] = {
        "arm": arm.name,
        "nv": arm.nv,
        "base": arm.base,
        "tip": arm.tip,
        "tip_reason": arm.chain.tip_reason,
        "locked_joints": dict(arm.locked_joints),
        "coordinates": task.kind,
        "extra": [block.label() for block in extra],
        "trajectory": kind,
        "size": size,
        "period": period,
        "ramp_time": RAMP_FRACTION * period if kind in ("circle", "figure8", "sine") else 0.0,
        "duration": duration,
        "dt": dt,
        **{name: record[name] for name in _RECORDED},
        "q0": start.tolist(),
        "max_position_error_mm": metrics["max_position_error_mm"],
        "rms_position_error_mm": metrics["rms_position_error_mm"],
        "max_orientation_error_rad": metrics["max_orientation_error_rad"],
        "peak_torque_Nm": peak.tolist(),
        "effort_limit_Nm": [float(x) if f else None for x, f in zip(effort, finite, strict=True)],
        "peak_torque_fraction": float(np.max(peak[finite] / effort[finite]))
        if np.any(finite)
        else None,
        "saturated_fraction": metrics["saturated_fraction"],
        "all_finite": metrics["all_finite"],
        "diverged": metrics["diverged"],
        "diverged_at_s": None if happened else float(result.t[-1]) if result.t.size else 0.0,
        "step_time_us_median": metrics["step_time_us_median"],
        "weights": weights,
        "torque_scale": 1.0 if tuning is None else tuning.scale,
        "tuning": None if tuning is None else tuning.as_dict(),
        "spectral_radius": margins.spectral_radius,
        "gain_margin": list(margins.gain_margin),
    }
    return TrackRun(arm, controller, reference, start, result, summary)
