"""One run of a sweep, in whatever process or thread executes it: settings in, a row out.

:func:`run_one` is what an executor calls. It never raises for a run that fails: the
error becomes the row's ``status`` and ``error`` (a failing run is a row, not a lost
sweep). Each process (or thread) loads an arm, derives a track setup and warms the
compiled kernels once (:func:`warm_worker`), not per run: the caches are per thread,
since an :class:`~cartesian_lq.arm.Arm` shares one Pinocchio ``Data`` between its
methods.
"""

from __future__ import annotations

import dataclasses
import math
import os
import socket
import threading
import time
from typing import Any

import numpy as np

from ..apps.settings import model_from_options, scheme_from_options
from ..apps.track import TrackSetup, setup_track
from ..apps.warmup import compile_kernels
from ..arm import Arm
from ..catalog import load_arm
from ..controller import CartesianLQController, servo_threads
from ..defaults import effort_scale
from ..simulation import simulate
from ..tuning import tune_weights
from ..weights import Weights
from .settings import RunSettings, run_key

__all__ = [
    "LIST_METRICS",
    "METRICS",
    "TIMING_COLUMNS",
    "run_one",
    "warm_worker",
]

METRICS: dict[str, str] = {
    "max_position_error_mm": "float",
    "rms_position_error_mm": "float",
    "max_orientation_error_rad": "float",
    "peak_torque_Nm": "list",
    "rms_torque_Nm": "list",
    "peak_torque_max_Nm": "float",
    "peak_torque_fraction": "float",
    "integral_u2": "float",
    "peak_joint_speed_rad_s": "float",
    "saturated_fraction": "float",
    "all_finite": "bool",
    "diverged": "bool",
    "step_time_us_median": "float",
    "step_time_us_p99": "float",
    "torque_factor": "float",
    "tuning_met": "bool",
    "sim_time_s": "float",
    "wall_time_s": "float",
    "worker": "str",
}
"""The row's measured columns and their kinds: every key of
:meth:`~cartesian_lq.simulation.SimulationResult.metrics`, and

* ``peak_torque_max_Nm``: the largest joint's peak |u_a| [N m];
* ``peak_torque_fraction``: the largest peak |u_a,i| / τ_i, τ the effort limit (the
  stand-in of :func:`~cartesian_lq.defaults.effort_scale` where the URDF gives none);
* ``torque_factor``: the factor on the default torque weight P the run used
  (``torque_scale``, times the tuned factor with ``weights="tuned"``);
* ``tuning_met``: whether the tuning met its target (None without tuning);
* ``sim_time_s``: wall time of the closed-loop simulation alone [s];
* ``wall_time_s``: wall time of the whole run in its worker, setup included [s];
* ``worker``: ``host:pid`` of the process that ran it.
"""

LIST_METRICS = tuple(name for name, kind in METRICS.items() if kind == "list")
"""The per-joint columns (lists of nv values)."""

TIMING_COLUMNS = (
    "step_time_us_median",
    "step_time_us_p99",
    "sim_time_s",
    "wall_time_s",
    "worker",
)
"""The columns that measure the machine, not the run: two executions of the same run
agree bit for bit on every other column."""

STATUSES = ("ok", "diverged", "error")
"""A row's ``status``: finite run; diverged or non-finite (its errors None); raised."""

_local = threading.local()
_warm_lock = threading.Lock()


def warm_worker() -> None:
    """Load (or compile) the numba kernels in this process, once; the pool's initializer."""
    with _warm_lock:
        compile_kernels(friction=True)


def _arm(settings: RunSettings) -> Arm:
    cache: dict[tuple, Arm] = _local.__dict__.setdefault("arms", {})
    key = (settings.arm, settings.tip, settings.base)
    if key not in cache:
        cache[key] = load_arm(settings.arm, tip=settings.tip, base=settings.base)
    return cache[key]


def _setup(settings: RunSettings) -> TrackSetup:
    cache: dict[tuple, TrackSetup] = _local.__dict__.setdefault("setups", {})
    key = (
        settings.arm,
        settings.tip,
        settings.base,
        settings.coordinates,
        settings.trajectory,
        settings.size,
        settings.period,
    )
    if key not in cache:
        cache[key] = setup_track(
            _arm(settings),
            coordinates=settings.coordinates,
            trajectory=settings.trajectory,
            size=settings.size,
            period=settings.period,
        )
    return cache[key]


def scaled_weights(weights: Weights, settings: RunSettings) -> Weights:
    """``weights`` with Q11, Q22 and P times the run's task, velocity and torque scales."""
    return dataclasses.replace(
        weights,
        task=np.asarray(weights.task, dtype=float) * settings.task_scale,
        velocity=np.asarray(weights.velocity, dtype=float) * settings.velocity_scale,
        torque=np.asarray(weights.torque, dtype=float) * settings.torque_scale,
    )


def _worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def empty_row(settings: RunSettings, index: int) -> dict[str, Any]:
    """The row of a run before it is measured: index, key, settings, every metric None."""
    return {
        "run": index,
        "key": run_key(settings),
        **settings.as_dict(),
        "status": "error",
        "error": None,
        **dict.fromkeys(METRICS),
    }


def run_one(settings: RunSettings, index: int = 0) -> dict[str, Any]:
    """Run ``settings`` and return its row (see :data:`METRICS`); never raises for the run.

    Args:
        settings: the run.
        index: its position in the sweep (the row's ``run``).

    Returns:
        ``run``, ``key`` (:func:`~cartesian_lq.sweep.settings.run_key`), every field of
        :class:`RunSettings`, ``status`` (one of :data:`STATUSES`), ``error`` (the
        exception's type and message, or None) and the :data:`METRICS`. A run that
        diverged has None for its three errors (it has none).
    """
    start = time.perf_counter()
    row = empty_row(settings, index)
    try:
        with servo_threads(1):
            row.update(_measure(settings))
    except Exception as error:  # a failing run is a row: its error, never a lost sweep
        row["status"] = "error"
        row["error"] = f"{type(error).__name__}: {' '.join(str(error).split())}"
    row["wall_time_s"] = time.perf_counter() - start
    row["worker"] = _worker_name()
    return row


def _measure(settings: RunSettings) -> dict[str, Any]:
    warm_worker()
    setup = _setup(settings)
    arm, task = setup.arm, setup.task
    scheme = scheme_from_options(
        settings.riccati, iterations=settings.iterations, horizon=settings.horizon
    )
    model = model_from_options(settings.feedforward, scheme)
    weights = scaled_weights(setup.weights, settings)
    factor, met = settings.torque_scale, None
    if settings.weights == "tuned":
        tuning = tune_weights(
            arm,
            setup.reference,
            setup.q0,
            dt=settings.dt,
            duration=settings.duration,
            coordinates=task,
            extra=setup.extra,
            weights=weights,
            target_error=settings.target_error,
            riccati=scheme,
            model=model,
        )
        weights, factor, met = tuning.weights, factor * tuning.scale, tuning.met
    perturbation = settings.perturbation_model().sample(arm.nv, settings.seed)
    controller = CartesianLQController(
        arm,
        coordinates=task,
        dt=settings.dt,
        weights=weights,
        extra=setup.extra,
        riccati=scheme,
        model=model,
    )
    plant = None if perturbation.is_nominal else perturbation.plant(arm)
    clock = time.perf_counter()
    result = simulate(
        arm,
        controller,
        setup.reference,
        setup.q0,
        duration=settings.duration,
        plant=plant,
        substeps=settings.substeps,
        noise=perturbation.sensor_noise(),
    )
    simulated = time.perf_counter() - clock
    metrics = result.metrics(axes="xy" if task.kind == "planar" else "xyz")
    finite = bool(metrics["all_finite"])
    if not finite:
        for name in ("max_position_error_mm", "rms_position_error_mm", "max_orientation_error_rad"):
            metrics[name] = None
    peak = np.asarray(metrics["peak_torque_Nm"], dtype=float)
    fraction = float(np.max(peak / effort_scale(arm))) if peak.size else 0.0
    return {
        **metrics,
        "status": "ok" if finite else "diverged",
        "error": None,
        "peak_torque_max_Nm": float(peak.max()) if peak.size else 0.0,
        "peak_torque_fraction": fraction if math.isfinite(fraction) else None,
        "torque_factor": float(factor),
        "tuning_met": met,
        "sim_time_s": simulated,
    }
