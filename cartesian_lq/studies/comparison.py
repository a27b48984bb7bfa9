"""Cartesian LQ tracking side by side with the classical controllers.

:func:`run_comparison` runs eight controllers on seven scenarios, on the same plant
(the controller's own Pinocchio model, RK4, or a perturbed one), the same references
and the same actuator limits, and measures each run:

Controllers:

* ``LQ warm/paper``: the paper's method as printed (``riccati="warm"``,
  ``model=Paper()``);
* ``LQ moving``: warm Riccati passes with the reference's motion in the model
  (``model=Moving()``);
* ``LQ accelerating``: the same with the task's acceleration in the model
  (``model=Accelerating()``: the reference's acceleration and the J̇q̇ drift),
  the library's default controller;
* ``LQ next-sample``: the same with the reference's acceleration from the next sample
  (``Accelerating(estimate="next_sample")``: (r2(k+1) − r2(k))/dt, the mean over the
  hold interval, known from the first sample on), for a reference known one sample
  ahead;
* ``LQ preview``: finite-horizon preview over the next :data:`PREVIEW_HORIZON`
  samples (``Preview(N, sweep="riccati")``, ``model=Moving()``), R(N) = 0 as the paper;
* ``LQ preview+terminal``: the same with the stationary terminal cost
  (``preview_terminal="stationary"``);
* ``RR+PD``: resolved-rate IK (damped least squares) + computed-torque joint PD
  (:class:`~cartesian_lq.studies.baselines.ResolvedRateController`), the "conventional"
  scheme of the paper's introduction;
* ``OSC``: operational-space control
  (:class:`~cartesian_lq.studies.baselines.OperationalSpaceController`).

Scenarios (:func:`scenarios`):

* ``paper``: the paper's experiment (four-link arm, paper weights, reference, start);
* ``four_link_stretch``: the four-link hand goes out along x to 2.15 m and back, which
  asks the end of link 2 (the small manipulator's base, held 0.1414 m behind the hand by
  the extra coordinates) beyond the inner arm's 2 m reach: the inner arm passes through
  its stretched, singular configuration q2 = 0;
* ``panda_circle``: a 6-D pose circle on the Panda (position circle, yaw swinging ±0.3
  rad), starting at the nominal pose where the tool z axis is vertical (θ = 0 of the
  Z-Y-Z chart);
* ``ur5_wrist``: the UR5's tool pose along a joint sweep of wrist_2 from +0.35 to −0.35
  rad in 2 s (cosine timing, at rest at both ends: :class:`_JointSweepPose`), through
  the wrist singularity (wrist_1 and wrist_3 axes aligned) at t = 1 s;
* ``macro_mini``: the spatial macro-mini arm tracking a slow large move (0.3 m in 2 s)
  plus a fast small sinusoid (5 mm, 5 Hz);
* ``panda_payload``: ``panda_circle`` with a 1 kg point mass at the tool that no
  controller's model knows (:class:`~cartesian_lq.perturbations.PlantPerturbation`);
* ``panda_inertia``: ``panda_circle`` on a plant whose link masses and inertias are
  20 % off, alternately above and below the model (×1.2, ×0.8, ×1.2, … from the base).

Every controller is built on the nominal model; only the plant of the last two differs.

The LQ weights off the paper's arm are the paper's magnitudes (:data:`LQ_WEIGHTS`):
1e8 on the task error, 1e4 on the task velocity error and on the extra coordinates,
0.01 on the torques. The baselines use their documented defaults (ω_n = 50 rad/s).
Nothing is tuned per scenario.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..arm import Arm
from ..catalog import load_arm
from ..controller import (
    Accelerating,
    CartesianLQController,
    Moving,
    Paper,
    Preview,
    ReferenceModel,
    Warm,
)
from ..coordinates import ExtraCoordinate
from ..defaults import default_extra
from ..errors import CartesianLQError
from ..perturbations import PlantPerturbation
from ..references import (
    Circle,
    MinimumJerk,
    PosePath,
    Reference,
    Sinusoid,
    Waypoints,
)
from ..simulation import SimulationResult, simulate
from ..weights import Weights
from . import paper
from .baselines import OperationalSpaceController, ResolvedRateController

__all__ = [
    "CONTROLLERS",
    "DT",
    "LQ_WEIGHTS",
    "PREVIEW_HORIZON",
    "Scenario",
    "format_table",
    "make_controller",
    "run_comparison",
    "run_scenario",
    "scenarios",
]

DT = 1e-3
"""Sample time of every run [s]."""

PREVIEW_HORIZON = 50
"""Preview horizon of ``LQ preview`` [samples] (50 ms at :data:`DT`)."""

LQ_WEIGHTS = Weights(task=1e8, velocity=1e4, torque=0.01, extra=1e4)
"""LQ weights for the arms other than the paper's: the paper's magnitudes."""

CONTROLLERS = (
    "LQ warm/paper",
    "LQ moving",
    "LQ accelerating",
    "LQ next-sample",
    "LQ preview",
    "LQ preview+terminal",
    "RR+PD",
    "OSC",
)
"""Names of the compared controllers, in table order."""

_Arrays = tuple[np.ndarray, np.ndarray, "np.ndarray | None", "np.ndarray | None"]

PAYLOAD = 1.0
"""Point mass at the tool of ``panda_payload`` [kg], unknown to every controller."""

INERTIA_ERROR = 0.2
"""Relative error of each link's mass and inertia in ``panda_inertia`` (alternating sign)."""

QUICK_DURATION = 0.25
"""Duration of every run with ``quick=True`` [s]."""


@dataclass(frozen=True)
class Scenario:
    """One comparison scenario.

    Attributes:
        name: short name (table rows, figure files).
        description: one line.
        arm: the arm (controller model and plant).
        coordinates: task kind, ``"pose"``, ``"position"`` or ``"planar"``.
        extra: extra coordinates of the LQ controller (eq. 16).
        weights: LQ weights.
        reference: the reference.
        q0: initial configuration, shape (nq,) [rad]; the arm starts at rest.
        duration: full-length run [s].
        axes: position axes the error is measured on (``"xy"`` for planar tasks).
        steady_from: start of the "steady" part for the steady error [s].
        macro_frame: base of the small manipulator, for the frequency split, or None.
        fast_period: period of the fast motion [s] (for the split), or None.
        plant: the simulated arm when it differs from the controllers' model ``arm``
            (same joints and tool), or None.
    """

    name: str
    description: str
    arm: Arm
    coordinates: str
    extra: tuple[ExtraCoordinate, ...]
    weights: Weights
    reference: Reference
    q0: np.ndarray
    duration: float
    axes: str = "xyz"
    steady_from: float = 0.5
    macro_frame: str | None = None
    fast_period: float | None = None
    plant: Arm | None = None

    def run(
        self,
        controller: object,
        *,
        duration: float | None = None,
        plant: object | None = None,
        progress: object = False,
    ) -> SimulationResult:
        """``controller`` from rest at q0 along the reference, in :func:`simulate`.

        Args:
            controller: any controller of :func:`simulate`'s protocol.
            duration: simulated time [s]; default the scenario's.
            plant: the simulated arm or plant; default the scenario's ``plant`` (the
                model ``arm`` when that is None).
            progress: :func:`simulate`'s ``progress``.
        """
        return simulate(
            self.arm,
            controller,  # type: ignore[arg-type]
            self.reference,
            self.q0,
            duration=self.duration if duration is None else duration,
            plant=self.plant if plant is None else plant,  # type: ignore[arg-type]
            progress=progress,  # type: ignore[arg-type]
        )


class _SumReference(Reference):
    """Sum of position references (their orientations are ignored)."""

    def __init__(self, *parts: Reference, offset: np.ndarray | None = None) -> None:
        self.parts = parts
        self.offset = np.zeros(3) if offset is None else np.asarray(offset, dtype=float)

    def evaluate(self, times: np.ndarray) -> _Arrays:
        positions = np.zeros((times.size, 3)) + self.offset
        velocities = np.zeros((times.size, 3))
        for part in self.parts:
            p, v, _, _ = part.evaluate(times)
            positions = positions + p
            velocities = velocities + v
        return positions, velocities, None, None


class _JointSweepPose(Reference):
    """The tool's pose along the joint sweep q(t) = q_a + σ(t) (q_b − q_a), held outside.

    σ(t) = (1 − cos(π t / T)) / 2 on [0, T]: the joints start and stop at rest. Position
    and rotation by forward kinematics, velocity and angular velocity J(q) q̇ (base
    axes): exact, and zero at both ends like the joints' velocity. (Splined waypoints
    of the same path would not be: :class:`Waypoints`' rotation spline has free ends,
    whose angular velocity steps at t = 0 and t = T.)

    Args:
        arm: the arm (its tip frame is the tool).
        q_a, q_b: the sweep's ends, shape (nq,) [rad].
        duration: T [s], > 0.
    """

    def __init__(self, arm: Arm, q_a: np.ndarray, q_b: np.ndarray, duration: float) -> None:
        self.arm, self.duration = arm, float(duration)
        self.q_a = np.array(q_a, dtype=float)
        self.q_b = np.array(q_b, dtype=float)
        self._data = arm.create_data()
        self._tool = arm.frame_id(None)

    @property
    def has_orientation(self) -> bool:
        return True

    def configuration(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The sweep's q (K, nq) [rad] and q̇ (K, nv) [rad/s] at ``times`` (K,) [s]."""
        T = self.duration
        inside = (times >= 0.0) & (times <= T)
        phase = np.pi * np.clip(times, 0.0, T) / T
        sigma = 0.5 - 0.5 * np.cos(phase)
        rate = np.where(inside, 0.5 * np.pi / T * np.sin(phase), 0.0)
        step = self.q_b - self.q_a
        return self.q_a + sigma[:, None] * step, rate[:, None] * step

    def evaluate(self, times: np.ndarray) -> _Arrays:
        arm, data, tool = self.arm, self._data, self._tool
        qs, vs = self.configuration(times)
        positions, velocities = np.empty((times.size, 3)), np.empty((times.size, 3))
        rotations, omegas = np.empty((times.size, 3, 3)), np.empty((times.size, 3))
        for k, (q, v) in enumerate(zip(qs, vs, strict=True)):
            pin.computeJointJacobians(arm.model, data, q)
            pin.updateFramePlacements(arm.model, data)
            placement = arm.placement_from_data(data, tool)
            twist = arm.frame_jacobian_from_data(data, tool) @ v
            positions[k], rotations[k] = placement.translation, placement.rotation
            velocities[k], omegas[k] = twist[:3], twist[3:]
        return positions, velocities, rotations, omegas


def _rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def scenarios() -> list[Scenario]:
    """The seven comparison scenarios (see the module docstring)."""
    items = []

    arm = paper.paper_arm()
    items.append(
        Scenario(
            name="paper",
            description="paper section 4: four-link arm, 5 Hz x sinusoid + 0.1 m/s in y",
            arm=arm,
            coordinates="planar",
            extra=paper.paper_extra(),
            weights=Weights.paper(),
            reference=paper.paper_reference(),
            q0=paper.paper_initial_configuration(),
            duration=paper.DEFAULT_DURATION,
            axes="xy",
            steady_from=paper.START_UP,
            macro_frame=paper.LINK2_END,
            fast_period=0.2,
        )
    )

    q0 = paper.paper_initial_configuration()
    start = arm.frame_position(q0)
    out = start + np.array([2.15 - start[0], 0.0, 0.0])
    items.append(
        Scenario(
            name="four_link_stretch",
            description="four-link hand out to x = 2.15 m and back: inner arm through q2 = 0",
            arm=arm,
            coordinates="planar",
            extra=paper.paper_extra(),
            weights=Weights.paper(),
            reference=Waypoints([0.0, 1.5, 3.0], [start, out, start]),
            q0=q0,
            duration=3.0,
            axes="xy",
            steady_from=0.0,
        )
    )

    arm = load_arm("panda")
    q0 = np.array(arm.q_nominal)
    placement = arm.frame_placement(q0)
    radius, period = 0.1, 2.0
    normal, ramp_time = (1.0, 0.0, 0.0), 0.5
    offset = Circle(np.zeros(3), radius, period, normal=normal, ramp_time=ramp_time)
    offset_position = offset.sample(0.0).position
    circle = Circle(
        placement.translation - offset_position, radius, period, normal=normal, ramp_time=ramp_time
    )
    base_rotation = placement.rotation
    keys = [base_rotation, _rot_z(0.3) @ base_rotation, _rot_z(-0.3) @ base_rotation]
    panda_circle = Scenario(
        name="panda_circle",
        description="Panda 6-D circle (r = 0.1 m, 2 s), yaw ±0.3 rad, start at zyz θ = 0",
        arm=arm,
        coordinates="pose",
        extra=default_extra(arm, "pose", q0=q0),
        weights=LQ_WEIGHTS,
        reference=PosePath(circle, [0.0, 1.0, 3.0], keys),
        q0=q0,
        duration=3.0,
    )
    items.append(panda_circle)

    arm = load_arm("ur5")
    q_start = np.array(arm.q_nominal)
    q_start[4] = 0.35
    q_end = q_start.copy()
    q_end[4] = -0.35
    items.append(
        Scenario(
            name="ur5_wrist",
            description="UR5 tool pose, wrist_2 swept +0.35 -> -0.35 rad through 0, rest to rest",
            arm=arm,
            coordinates="pose",
            extra=(),
            weights=LQ_WEIGHTS,
            reference=_JointSweepPose(arm, q_start, q_end, 2.0),
            q0=q_start,
            duration=3.0,
            steady_from=0.0,
        )
    )

    arm = load_arm("macro_mini_spatial")
    q0 = np.array(arm.q_nominal)
    start = arm.frame_position(q0)
    slow = MinimumJerk(start, start + np.array([-0.2, 0.2, 0.1]), 2.0)
    fast = Sinusoid(np.zeros(3), (0.005, 0.0, 0.005), 0.2, ramp_time=0.2)
    items.append(
        Scenario(
            name="macro_mini",
            description="macro-mini arm: 0.3 m minimum-jerk move in 2 s + 5 mm, 5 Hz sinusoid",
            arm=arm,
            coordinates="position",
            extra=default_extra(arm, "position", q0=q0),
            weights=LQ_WEIGHTS,
            reference=_SumReference(slow, fast),
            q0=q0,
            duration=3.0,
            macro_frame="mini_base",
            fast_period=0.2,
        )
    )

    panda = panda_circle.arm
    payload = PlantPerturbation(payload=PAYLOAD).arm(panda)
    items.append(
        replace(
            panda_circle,
            name="panda_payload",
            description=f"panda_circle with {PAYLOAD:g} kg at the tool the model does not know",
            plant=payload,
        )
    )
    factors = tuple(1.0 + INERTIA_ERROR * (1.0 if i % 2 == 0 else -1.0) for i in range(panda.nv))
    inertia = PlantPerturbation(mass_scale=factors).arm(panda)
    items.append(
        replace(
            panda_circle,
            name="panda_inertia",
            description=(
                f"panda_circle, plant link masses and inertias ±{100 * INERTIA_ERROR:g} % "
                "(x1.2, x0.8, ... from the base)"
            ),
            plant=inertia,
        )
    )
    return items


def make_controller(
    name: str, scenario: Scenario
) -> CartesianLQController | ResolvedRateController | OperationalSpaceController:
    """Build the controller ``name`` (one of :data:`CONTROLLERS`) for ``scenario``.

    Args:
        name: the controller, one of :data:`CONTROLLERS`.
        scenario: the scenario whose arm, task, period and limits it takes.
    """
    arm, coordinates = scenario.arm, scenario.coordinates
    lq_settings: dict[str, tuple[Warm | Preview, ReferenceModel]] = {
        "LQ warm/paper": (Warm(), Paper()),
        "LQ moving": (Warm(), Moving()),
        "LQ accelerating": (Warm(), Accelerating()),
        "LQ next-sample": (Warm(), Accelerating(estimate="next_sample")),
        "LQ preview": (Preview(PREVIEW_HORIZON, "zero", "riccati"), Moving()),
        "LQ preview+terminal": (Preview(PREVIEW_HORIZON, "stationary", "riccati"), Moving()),
    }
    if name in lq_settings:
        scheme, model = lq_settings[name]
        return CartesianLQController(
            arm,
            coordinates=coordinates,
            dt=DT,
            weights=scenario.weights,
            extra=scenario.extra,
            riccati=scheme,
            model=model,
        )
    if name == "RR+PD":
        return ResolvedRateController(arm, coordinates=coordinates, dt=DT)
    if name == "OSC":
        return OperationalSpaceController(arm, coordinates=coordinates, dt=DT)
    raise KeyError(f"unknown controller {name!r}; known: {', '.join(CONTROLLERS)}")


def _high_pass(t: np.ndarray, values: np.ndarray, period: float) -> np.ndarray:
    """Values minus their moving average over one period (centred), per column."""
    if values.shape[0] < 3:
        return values[:0]
    width = max(1, round(period / (t[1] - t[0]))) if t.size > 1 else 1
    kernel = np.ones(width) / width
    smooth = np.column_stack(
        [np.convolve(values[:, i], kernel, mode="same") for i in range(values.shape[1])]
    )
    half = width // 2 + 1
    return (values - smooth)[half:-half] if values.shape[0] > 2 * half else values[:0]


def _frequency_split(scenario: Scenario, result: SimulationResult) -> dict[str, float | None]:
    """Share of the fast motion made by the small manipulator, and of the slow by the large."""
    if scenario.macro_frame is None or scenario.fast_period is None:
        return {}
    arm, data = scenario.arm, scenario.arm.create_data()
    frame_id = arm.frame_id(scenario.macro_frame)
    base = np.empty((result.q.shape[0], 3))
    for k, q in enumerate(result.q):
        pin.framesForwardKinematics(arm.model, data, q)
        base[k] = arm.placement_from_data(data, frame_id).translation
    mask = result.after(scenario.steady_from)
    t, tip, base = result.t[mask], result.tip_position[mask], base[mask]
    fast_tip = _high_pass(t, tip, scenario.fast_period)
    fast_small = _high_pass(t, tip - base, scenario.fast_period)
    if fast_tip.size == 0:
        return {"fast_share_small": None, "slow_share_large": None}
    fast = float(np.linalg.norm(fast_small.std(axis=0)) / np.linalg.norm(fast_tip.std(axis=0)))
    slow_tip = np.linalg.norm(tip[-1] - tip[0])
    slow = float(np.linalg.norm(base[-1] - base[0]) / slow_tip) if slow_tip > 1e-9 else None
    return {"fast_share_small": fast, "slow_share_large": slow}


def _summarise(scenario: Scenario, result: SimulationResult) -> dict[str, object]:
    metrics = result.metrics(0.0, scenario.axes)
    steady = result.metrics(min(scenario.steady_from, float(result.t[-1])), scenario.axes)
    limits = np.asarray(scenario.arm.effort_limits, dtype=float)
    peak = np.asarray(metrics["peak_torque_Nm"], dtype=float)
    rms = np.asarray(metrics["rms_torque_Nm"], dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        peak_fraction = np.where(np.isfinite(limits), peak / limits, 0.0)
    summary: dict[str, object] = {
        "max_error_mm": metrics["max_position_error_mm"],
        "rms_error_mm": metrics["rms_position_error_mm"],
        "steady_max_error_mm": steady["max_position_error_mm"],
        "max_orientation_error_rad": metrics["max_orientation_error_rad"],
        "peak_torque_Nm": float(peak.max()),
        "peak_torque_fraction_of_limit": float(peak_fraction.max()),
        "rms_torque_Nm": float(np.linalg.norm(rms)),
        "integral_u2": metrics["integral_u2"],
        "peak_joint_speed_rad_s": metrics["peak_joint_speed_rad_s"],
        "time_saturated_s": _time_at_limit(result, limits),
        "all_finite": metrics["all_finite"],
        "diverged": metrics["diverged"],
        "step_time_us_median": metrics["step_time_us_median"],
        "error": None,
    }
    summary.update(_frequency_split(scenario, result))
    if not metrics["all_finite"]:  # a run that diverged has no errors to report
        for key in ("max_error_mm", "rms_error_mm", "steady_max_error_mm"):
            summary[key] = None
        summary["max_orientation_error_rad"] = None
    return summary


def _time_at_limit(result: SimulationResult, limits: np.ndarray) -> float:
    """Time [s] during which some joint's applied command sits at its limit.

    Counted from the applied commands rather than ``result.saturated``: the
    controllers clip their own commands, so the plant never clips them again.
    """
    at_limit = np.abs(result.command) >= limits * (1.0 - 1e-9)
    return float(np.count_nonzero(np.any(at_limit, axis=1)) * result.dt)


def _error_norm(scenario: Scenario, result: SimulationResult) -> np.ndarray:
    rows = ["xyz".index(a) for a in scenario.axes]
    return np.linalg.norm(result.position_error[:, rows], axis=1)


def run_scenario(
    scenario: Scenario,
    *,
    duration: float | None = None,
    controllers: tuple[str, ...] = CONTROLLERS,
    progress: bool = False,
) -> tuple[dict[str, dict[str, object]], dict[str, SimulationResult]]:
    """Run the controllers on one scenario.

    A controller that raises (a :class:`CartesianLQError` or a numerical error) is
    recorded with its message in ``"error"`` rather than stopping the comparison.

    Args:
        scenario: the scenario.
        duration: simulated time [s]; default the scenario's.
        controllers: the controllers run, names of :data:`CONTROLLERS`.
        progress: show a progress bar per run.

    Returns:
        (summary per controller, SimulationResult per controller that ran).
    """
    duration = scenario.duration if duration is None else duration
    summaries: dict[str, dict[str, object]] = {}
    results: dict[str, SimulationResult] = {}
    for name in controllers:
        start = time.perf_counter()
        try:
            result = scenario.run(
                make_controller(name, scenario), duration=duration, progress=progress
            )
        except (CartesianLQError, np.linalg.LinAlgError, FloatingPointError) as error:
            summaries[name] = {"error": f"{type(error).__name__}: {error}"}
            continue
        summary = _summarise(scenario, result)
        summary["wall_time_s"] = time.perf_counter() - start
        summaries[name] = summary
        results[name] = result
    return summaries, results


def _plot(scenario: Scenario, results: dict[str, SimulationResult], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axis = plt.subplots(figsize=(7.0, 3.6))
    for name, result in results.items():
        error = np.maximum(_error_norm(scenario, result) * 1e3, 1e-6)
        axis.semilogy(result.t, error, label=name, linewidth=1.0)
    axis.set_xlabel("t [s]")
    axis.set_ylabel(f"|position error| ({scenario.axes}) [mm]")
    axis.set_title(f"{scenario.name}: {scenario.description}", fontsize=8)
    axis.grid(True, which="both", alpha=0.3)
    axis.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def run_comparison(
    out_dir: str | Path, *, quick: bool = False, progress: bool = True
) -> dict[str, object]:
    """Run every controller on every scenario; write figures and ``comparison.json``.

    Args:
        out_dir: folder for the figures (``error_<scenario>.png``) and the JSON.
        quick: runs of :data:`QUICK_DURATION` seconds instead of the full lengths
            (for tests; the singular points of the long paths are not reached).
        progress: print one line per scenario.

    Returns:
        JSON-serialisable summary: ``{"dt", "quick", "preview_horizon", "scenarios":
        {name: {"description", "duration", "controllers": {controller: metrics}}}}``;
        the metrics are listed in :func:`format_table` (errors [mm], torques [N m],
        ∫u² dt [N² m² s], speeds [rad/s], times [s] and [µs]).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    summary: dict[str, object] = {
        "dt": DT,
        "quick": bool(quick),
        "preview_horizon": PREVIEW_HORIZON,
        "scenarios": {},
    }
    for scenario in scenarios():
        duration = QUICK_DURATION if quick else scenario.duration
        start = time.perf_counter()
        runs, results = run_scenario(scenario, duration=duration)
        if results:
            _plot(scenario, results, out / f"error_{scenario.name}.png")
        summary["scenarios"][scenario.name] = {  # type: ignore[index]
            "description": scenario.description,
            "arm": scenario.arm.name,
            "duration": duration,
            "controllers": runs,
        }
        if progress:
            print(f"{scenario.name}: {time.perf_counter() - start:.1f} s", flush=True)
    summary = _json_safe(summary)  # type: ignore[assignment]
    (out / "comparison.json").write_text(json.dumps(summary, indent=2))
    return summary


def _json_safe(value: object) -> object:
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


_COLUMNS: tuple[tuple[str, str, Callable[[object], str]], ...] = (
    ("max_error_mm", "max err [mm]", lambda v: f"{v:.3g}"),
    ("rms_error_mm", "RMS err [mm]", lambda v: f"{v:.3g}"),
    ("steady_max_error_mm", "steady max [mm]", lambda v: f"{v:.3g}"),
    ("max_orientation_error_rad", "max rot err [rad]", lambda v: f"{v:.2g}"),
    ("peak_torque_Nm", "peak τ [N m]", lambda v: f"{v:.3g}"),
    ("rms_torque_Nm", "RMS τ [N m]", lambda v: f"{v:.3g}"),
    ("integral_u2", "∫u² dt", lambda v: f"{v:.3g}"),
    ("peak_joint_speed_rad_s", "peak q̇ [rad/s]", lambda v: f"{v:.3g}"),
    ("time_saturated_s", "saturated [s]", lambda v: f"{v:.3g}"),
    ("all_finite", "finite", lambda v: "yes" if v else "NO"),
    ("step_time_us_median", "step [µs]", lambda v: f"{v:.0f}"),
)


def format_table(summary: dict[str, object]) -> str:
    """A Markdown table of :func:`run_comparison`'s summary, one row per run.

    Columns: max, RMS and steady max position error [mm], max orientation error
    [rad], peak and RMS torque [N m] (peak over joints; RMS: norm over joints of
    the per-joint RMS), ∫u² dt [N² m² s], peak joint speed [rad/s], time saturated
    [s], all values finite, median controller step time [µs]. A run whose
    controller raised shows the error instead.

    Args:
        summary: what :func:`run_comparison` returns.
    """
    return runs_table(summary, _COLUMNS)


def runs_table(summary: dict[str, object], columns) -> str:
    """A Markdown table of a study's summary, one row per (scenario, controller) run.

    ``columns``: (metric key, title, formatter of a value) triples; a missing metric
    shows "–", a run whose controller raised shows the error instead.
    """
    header = ["scenario", "controller", *(title for _, title, _ in columns)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    scenarios: Any = summary["scenarios"]
    for name, scenario in scenarios.items():
        for controller, metrics in scenario["controllers"].items():
            if metrics.get("error"):
                cells = [name, controller, f"raised: {metrics['error'][:80]}"]
                cells += [""] * (len(header) - len(cells))
            else:
                cells = [name, controller]
                for key, _, fmt in columns:
                    value = metrics.get(key)
                    cells.append("–" if value is None else fmt(value))
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
