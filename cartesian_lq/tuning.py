r"""Weights from the task: the least-torque torque weight that meets an accuracy target.

The default weights (:func:`cartesian_lq.defaults.default_weights`) are tolerances:
0.1 mm is worth 2 % of each joint's effort. On a real arm that loop can be soft (a
slow closed-loop mode, millimetres of error on the default circle), while a torque
weight P a hundred times smaller tracks far closer at the same peak torque, which
gravity sets. :func:`tune_weights` makes that choice from the task itself:

* the candidates are the default weights with P multiplied by each scale of a ladder,
  :data:`TORQUE_SCALES` = 1, 10^-1/2, 10^-1, ..., 10^-4 (softest first; everything but
  P stays as given);
* each candidate is judged by a rehearsal: the actual controller (same scheme, warm
  passes and all) run in closed loop on the run's own reference, from the run's own
  start, for the run's duration. A rung is *admissible* if the run is finite, never
  saturated, and every joint's peak torque is at most :data:`EFFORT_FRACTION` = 0.8 of
  its effort limit (:func:`~cartesian_lq.defaults.effort_scale` where the URDF gives
  none); it *meets the target* if also its largest tip position error is at most the
  target (:data:`TARGET_ERROR`);
* a rung is *too soft* if its run is finite, unsaturated and less accurate than the
  target. Stiffening shrinks the error (on every rung of every catalog arm), so the
  too-soft rungs come first; the first rung that is not too soft, the *boundary*, is
  found by a bracketing search over the ladder: the middle rung first, then the rung
  where the model "error ∝ √scale" puts the boundary, then bisection (at most 5
  rehearsals for the 9 rungs); the order of the probes does not change the boundary;
* if the boundary rung meets the target (admissible and accurate), it is chosen:
  the least-torque (largest P) weights that meet the target, ``met = True``;
* otherwise the target cannot be met with the margin (the stiffest rung is still too
  inaccurate, or the boundary rung saturates, diverges or exceeds the effort
  fraction) and ``met = False`` with a :class:`TargetNotMetWarning` and the reason in
  ``message``. The choice is then the stiffest admissible rung rehearsed; if none is
  admissible, the finite, unsaturated rung rehearsed with the least peak torque; if
  none is, the default (scale 1).

The peak torque is set by gravity and the motion, not by the gains: along the ladder it
moves by a few hundredths of the limit, which is why admissibility is judged
on the boundary rung only. The chosen rung's rehearsal is returned (controller and
record) so that a caller can use it as the run itself: on the default track circle
the tuning costs 1 or 2 extra runs (4 at most).

Each rehearsal also records the frozen closed loop at the start
(:func:`start_margins`): the spectral radius of Φ − ΓK with the stationary (DARE)
gain, and the gain margin of :func:`gain_margin`.
"""

from __future__ import annotations

import itertools
import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from . import lq
from ._checks import positive_float
from .arm import Arm
from .controller import CartesianLQController, ReferenceModel, RiccatiScheme
from .coordinates import ExtraCoordinate, TaskCoordinates
from .defaults import default_weights, effort_scale, task_coordinates
from .errors import CartesianLQError, ParameterError
from .limits import Limits
from .references import Reference
from .simulation import SimulationResult, simulate
from .weights import Weights

__all__ = [
    "EFFORT_FRACTION",
    "GAIN_MARGIN_BOUND",
    "TARGET_ERROR",
    "TORQUE_SCALES",
    "LoopMargins",
    "Rehearsal",
    "TargetNotMetWarning",
    "Tuning",
    "gain_margin",
    "start_margins",
    "tune_weights",
]

TORQUE_SCALES: tuple[float, ...] = tuple(10.0 ** (-k / 2) for k in range(9))
"""Factors on the default torque weight P tried by :func:`tune_weights`, softest first:
1, 10^-1/2, 10^-1, ..., 10^-4."""

TARGET_ERROR = 2e-5
"""Default accuracy target of :func:`tune_weights`: largest tip position error [m]."""

EFFORT_FRACTION = 0.8
"""A rehearsal is admissible only if every joint's peak torque is at most this fraction of
its effort limit (of :func:`~cartesian_lq.defaults.effort_scale` where unknown)."""

GAIN_MARGIN_BOUND = 100.0
""":func:`gain_margin` searches factors on Γ between 1/this and this."""

_GRID = 2.0 ** (1.0 / 8.0)
"""Ratio of consecutive factors on :func:`gain_margin`'s grid (9 % apart)."""

_BISECTIONS = 40


class TargetNotMetWarning(UserWarning):
    """:func:`tune_weights` found no admissible rung that meets the accuracy target."""


# --------------------------------------------------------------------------------------
# Margins of the frozen closed loop
# --------------------------------------------------------------------------------------


def gain_margin(
    Phi: np.ndarray, Gamma: np.ndarray, K: np.ndarray, *, bound: float = GAIN_MARGIN_BOUND
) -> tuple[float, float]:
    r"""Factors on the input matrix for which the frozen closed loop stays stable.

    The plant's input matrix may differ from the model's: with the feedback
    linearisation (5), Γ's lower block is dt (M + J_a)⁻¹ B_a, so a plant whose inertia
    is the model's divided by β (or whose actuators are β times as strong) has β Γ.
    The gain margin is the interval (β_min, β_max) around β = 1 such that

        ρ(Φ − β Γ K) < 1   for every β in (β_min, β_max),

    K the controller's gain. It is found on a geometric grid of ratio 2^(1/8) from
    β = 1 outwards, to 1/``bound`` and ``bound``, then refined by bisection between
    the last stable and the first unstable grid point (to 1e-12 relative). A band of
    instability narrower than the grid's spacing can be missed.

    Args:
        Phi: State transition matrix, shape (nx, nx).
        Gamma: Input matrix, shape (nx, nu).
        K: Gain of (12), shape (nu, nx).
        bound: Search limit, > 1: a margin equal to ``bound`` (or 1/``bound``) means
            "at least that".

    Returns:
        (β_min, β_max), dimensionless; (nan, nan) if the loop is unstable at β = 1.
    """
    bound = positive_float("bound", bound)
    if bound <= 1.0:
        raise ParameterError(f"bound must be > 1, got {bound}")
    GK = Gamma @ K

    def stable(beta: float) -> bool:
        return bool(np.max(np.abs(np.linalg.eigvals(Phi - beta * GK))) < 1.0)

    if not stable(1.0):
        return math.nan, math.nan

    def edge(ratio: float) -> float:
        inside, beta = 1.0, ratio
        while stable(beta):
            inside = beta
            if (beta >= bound) if ratio > 1.0 else (beta <= 1.0 / bound):
                return bound if ratio > 1.0 else 1.0 / bound
            beta = min(beta * ratio, bound) if ratio > 1.0 else max(beta * ratio, 1.0 / bound)
        outside = beta
        for _ in range(_BISECTIONS):
            middle = math.sqrt(inside * outside)
            if stable(middle):
                inside = middle
            else:
                outside = middle
        return inside

    return edge(1.0 / _GRID), edge(_GRID)


@dataclass(frozen=True)
class LoopMargins:
    """The frozen closed loop of a controller at one state (see :func:`start_margins`).

    Attributes:
        spectral_radius: ρ(Φ − ΓK), dimensionless (< 1: stable); nan if there is no
            stationary solution at that state.
        gain_margin: (β_min, β_max) of :func:`gain_margin`.
    """

    spectral_radius: float
    gain_margin: tuple[float, float]


def start_margins(
    controller: CartesianLQController, q0: object, reference: Reference
) -> LoopMargins:
    """Spectral radius and gain margin of the controller's loop frozen at the start.

    The linear model (Φ, Γ, Qbar, P) of eq. (7)–(8) at q0, at rest, on the reference's
    first sample (a fresh step of a copy of the controller), its stationary Riccati
    solution R (:func:`cartesian_lq.lq.stationary_riccati`, DARE) and gain K of (12):
    ρ(Φ − ΓK) and :func:`gain_margin` (Φ, Γ, K). With the warm scheme this is the loop
    the first sample starts from. The controller itself is not stepped.

    Args:
        controller: the controller (its settings are copied).
        q0: the start, shape (nq,) [rad].
        reference: the reference; its sample at t = 0 is used.

    Returns:
        The :class:`LoopMargins` (nan entries where no stationary solution exists).
    """
    probe = controller.with_weights()
    q0 = controller.arm.check_configuration(q0, "q0")
    horizon = getattr(probe, "horizon", None) if probe.needs_window else None
    target = reference.window(0.0, probe.dt, horizon) if horizon else reference.sample(0.0)
    probe.step_reference(q0, np.zeros(controller.arm.nv), target)
    diagnostics = probe.diagnostics
    if diagnostics is None:  # pragma: no cover - a step always leaves diagnostics
        return LoopMargins(math.nan, (math.nan, math.nan))
    Phi, Gamma, Qbar, P, _R = diagnostics.linear_model()
    try:
        R = lq.stationary_riccati(Phi, Gamma, Qbar, P)
    except CartesianLQError:
        return LoopMargins(math.nan, (math.nan, math.nan))
    K = lq.lq_gain(R, Phi, Gamma, P, validate=False)
    rho = lq.closed_loop_spectral_radius(Phi, Gamma, K, validate=False)
    return LoopMargins(rho, gain_margin(Phi, Gamma, K))


# --------------------------------------------------------------------------------------
# The search
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Rehearsal:
    """One rung's closed-loop rehearsal.

    Attributes:
        scale: the factor on the default torque weight P.
        max_position_error: largest tip position error over the run [m] (the tracked
            axes: x, y for planar); inf if the run is not finite.
        peak_torque_fraction: largest peak |u_a,i| / τ_i over the joints, τ the effort
            scale (dimensionless).
        saturated_fraction: share of the samples with a clipped command.
        finite: the run stayed finite.
        margins: the frozen loop at the start (:func:`start_margins`).
        seconds: wall-clock time of the rehearsal [s].
        admissible: finite, never saturated, peak torque fraction ≤ the effort fraction.
        meets_target: admissible and max position error ≤ the target.
    """

    scale: float
    max_position_error: float
    peak_torque_fraction: float
    saturated_fraction: float
    finite: bool
    margins: LoopMargins
    seconds: float
    admissible: bool
    meets_target: bool

    def as_dict(self) -> dict[str, object]:
        """JSON-ready, errors in mm."""
        error = self.max_position_error
        return {
            "torque_scale": self.scale,
            "max_position_error_mm": 1e3 * error if math.isfinite(error) else None,
            "peak_torque_fraction": self.peak_torque_fraction,
            "saturated_fraction": self.saturated_fraction,
            "all_finite": self.finite,
            "spectral_radius": self.margins.spectral_radius,
            "gain_margin": list(self.margins.gain_margin),
            "seconds": self.seconds,
            "admissible": self.admissible,
            "meets_target": self.meets_target,
        }


@dataclass(frozen=True)
class Tuning:
    """What :func:`tune_weights` chose, and why.

    Attributes:
        weights: the chosen weights (the given ones with P times ``scale``).
        scale: the chosen factor on P.
        met: whether the chosen rung meets the target (False: see ``message``).
        target_error: the target [m].
        effort_fraction: the admissible peak torque, as a fraction of the effort scale.
        scales: the ladder.
        rehearsals: every rehearsal, in the order run.
        chosen: the chosen rung's rehearsal.
        message: one line: what was chosen and why.
        controller: the chosen rung's rehearsal controller (after its run).
        result: the chosen rung's closed-loop record: the run itself.
    """

    weights: Weights
    scale: float
    met: bool
    target_error: float
    effort_fraction: float
    scales: tuple[float, ...]
    rehearsals: tuple[Rehearsal, ...]
    chosen: Rehearsal
    message: str
    controller: CartesianLQController
    result: SimulationResult

    def as_dict(self) -> dict[str, object]:
        """JSON-ready summary (errors in mm)."""
        return {
            "torque_scale": self.scale,
            "met": self.met,
            "target_error_mm": 1e3 * self.target_error,
            "effort_fraction": self.effort_fraction,
            "scales": list(self.scales),
            "message": self.message,
            "rehearsals": [rehearsal.as_dict() for rehearsal in self.rehearsals],
            "seconds": sum(rehearsal.seconds for rehearsal in self.rehearsals),
        }


def tune_weights(
    arm: Arm,
    reference: Reference,
    q0: object,
    *,
    dt: float,
    duration: float,
    coordinates: str | TaskCoordinates | None = None,
    extra: tuple[ExtraCoordinate, ...] | list[ExtraCoordinate] = (),
    weights: Weights | None = None,
    target_error: float = TARGET_ERROR,
    effort_fraction: float = EFFORT_FRACTION,
    scales: tuple[float, ...] = TORQUE_SCALES,
    riccati: str | RiccatiScheme = "warm",
    model: ReferenceModel | None = None,
    progress: bool | Callable[[int, int], None] = False,
    limits: str | Limits = "torque",
) -> Tuning:
    """The least-torque weights that track ``reference`` within ``target_error``.

    The rule (see the module docstring): the candidates are ``weights`` with the torque
    weight P times each of ``scales`` (softest first); each is rehearsed by running
    the controller on ``reference`` from ``q0`` at rest for ``duration`` in the
    controller's own plant model (:func:`~cartesian_lq.simulation.simulate`). A rung
    is admissible if the run is finite, never saturated and each joint's peak torque
    is at most ``effort_fraction`` of its effort scale; it meets the target if also
    its largest tip position error is at most ``target_error``. A bracketing search
    (middle rung, then the rung the model error ∝ √scale predicts, then bisection)
    finds the first rung that is not too soft (too soft: finite, unsaturated and less accurate
    than the target; the error is assumed to fall along the ladder):

    * it meets the target: chosen, ``met = True`` (the largest P that meets it);
    * it does not (inadmissible, or the ladder is exhausted): ``met = False``, a
      :class:`TargetNotMetWarning`, and the stiffest admissible rung rehearsed is
      chosen (if none: the unsaturated one with the least peak torque; if none: the
      default).

    Args:
        arm: the arm.
        reference: the run's reference (base frame).
        q0: the run's start, shape (nq,) [rad].
        dt: control period [s], > 0.
        duration: rehearsal (and run) duration [s], > 0.
        coordinates: task coordinates; default
            :func:`~cartesian_lq.defaults.default_coordinates`.
        extra: extra coordinate blocks (eq. 16).
        weights: the weights to scale; default
            :func:`~cartesian_lq.defaults.default_weights`.
        target_error: accuracy target [m], > 0.
        effort_fraction: admissible peak torque over effort scale, in (0, 1].
        scales: the ladder: positive factors on P, strictly decreasing.
        riccati: the controller's Riccati scheme (:class:`CartesianLQController`).
        model: the controller's reference model (:class:`CartesianLQController`;
            None: its default).
        progress: passed to each rehearsal's :func:`simulate`.
        limits: the rehearsals' ``limits`` (:class:`CartesianLQController`: a
            :class:`~cartesian_lq.limits.Limits` or a mode's name).

    Returns:
        The :class:`Tuning`; its ``controller`` and ``result`` are the chosen rung's
        rehearsal, reusable as the run.

    Raises:
        ParameterError: a bad target, effort fraction, ladder, dt or duration; and what
            :class:`CartesianLQController` raises for bad settings.
    """
    dt = positive_float("dt", dt)
    duration = positive_float("duration", duration)
    target_error = positive_float("target_error", target_error)
    effort_fraction = positive_float("effort_fraction", effort_fraction)
    if effort_fraction > 1.0:
        raise ParameterError(f"effort_fraction must be in (0, 1], got {effort_fraction}")
    scales = tuple(float(s) for s in scales)
    if not scales or not all(math.isfinite(s) and s > 0.0 for s in scales):
        raise ParameterError(f"scales must be positive and finite, got {scales}")
    if any(b >= a for a, b in itertools.pairwise(scales)):
        raise ParameterError(f"scales must be strictly decreasing (softest first), got {scales}")
    task = task_coordinates(arm, coordinates)
    q0 = arm.check_configuration(q0, "q0")
    extra = tuple(extra)
    base = default_weights(arm, task, extra) if weights is None else weights
    torque = np.asarray(base.torque, dtype=float)
    effort = effort_scale(arm)
    axes = "xy" if task.kind == "planar" else "xyz"
    runs: dict[int, tuple[Rehearsal, CartesianLQController, SimulationResult]] = {}
    order: list[int] = []

    def rehearse(index: int) -> Rehearsal:
        if index in runs:
            return runs[index][0]
        start = time.perf_counter()
        scaled = replace(base, torque=torque * scales[index])
        controller = CartesianLQController(
            arm,
            coordinates=task,
            dt=dt,
            weights=scaled,
            extra=extra,
            riccati=riccati,
            model=model,
            limits=limits,
        )
        result = simulate(arm, controller, reference, q0, duration=duration, progress=progress)
        metrics = result.metrics(axes=axes)
        finite = bool(metrics["all_finite"])
        error_mm = metrics["max_position_error_mm"]
        error = 1e-3 * float(error_mm) if finite and error_mm is not None else math.inf
        peak = np.asarray(metrics["peak_torque_Nm"], dtype=float)
        fraction = float(np.max(peak / effort)) if peak.size else 0.0
        if not math.isfinite(fraction):
            fraction = math.inf
        saturated = float(metrics["saturated_fraction"])
        admissible = finite and saturated == 0.0 and fraction <= effort_fraction
        margins = start_margins(controller, q0, reference)
        rehearsal = Rehearsal(
            scale=scales[index],
            max_position_error=error,
            peak_torque_fraction=fraction,
            saturated_fraction=saturated,
            finite=finite,
            margins=margins,
            seconds=time.perf_counter() - start,
            admissible=admissible,
            meets_target=admissible and error <= target_error,
        )
        runs[index] = (rehearsal, controller, result)
        order.append(index)
        return rehearsal

    def too_soft(index: int) -> bool:
        rehearsal = rehearse(index)
        usable = rehearsal.finite and rehearsal.saturated_fraction == 0.0
        return usable and rehearsal.max_position_error > target_error

    def predicted(index: int) -> int | None:
        """The boundary by the model error ∝ √scale from one rehearsal, None without one."""
        error = rehearse(index).max_position_error
        if not (math.isfinite(error) and error > 0.0):
            return None
        wanted = scales[index] * (target_error / error) ** 2
        return next((k for k, scale in enumerate(scales) if scale <= wanted), len(scales))

    low, high = 0, len(scales)  # rungs below low are too soft; from high on they are not
    last = None
    while low < high:
        middle = (low + high) // 2
        if len(order) == 1 and last is not None:  # second probe: where the model puts it
            guess = predicted(last)
            if guess is not None:
                middle = min(max(guess, low), high - 1)
                if not too_soft(last) and middle == last:
                    middle = max(last - 1, low)
        last = middle
        if too_soft(middle):
            low = middle + 1
        else:
            high = middle
    boundary = low
    target_mm = 1e3 * target_error
    if boundary < len(scales) and rehearse(boundary).meets_target:
        chosen_index, met = boundary, True
        chosen = rehearse(chosen_index)
        message = (
            f"torque weight x {scales[chosen_index]:.3g}: max error "
            f"{1e3 * chosen.max_position_error:.4f} mm <= target {target_mm:g} mm, "
            f"peak torque {chosen.peak_torque_fraction:.2f} of the limit"
        )
    else:
        met = False
        if boundary == len(scales):
            why = "the stiffest rung of the ladder is still too inaccurate"
        else:
            why = f"x {scales[boundary]:.3g} is inadmissible ({_why(rehearse(boundary))})"
        admissible = [k for k in order if runs[k][0].admissible]
        usable = [k for k in order if runs[k][0].finite and runs[k][0].saturated_fraction == 0]
        if admissible:
            chosen_index = max(admissible)
            pick = "the stiffest admissible rung rehearsed"
        elif usable:
            chosen_index = min(usable, key=lambda k: (runs[k][0].peak_torque_fraction, -k))
            pick = "no rung rehearsed is admissible; the least peak torque of those unsaturated"
        else:
            chosen_index = 0
            pick = "no rung rehearsed is finite and unsaturated; the default"
        chosen = rehearse(chosen_index)
        message = (
            f"target {target_mm:g} mm not met ({why}): torque weight x "
            f"{scales[chosen_index]:.3g} ({pick}) tracks within "
            f"{1e3 * chosen.max_position_error:.4f} mm, peak torque "
            f"{chosen.peak_torque_fraction:.2f} of the limit"
        )
    if not met:
        warnings.warn(f"{arm.name}: {message}", TargetNotMetWarning, stacklevel=2)
    _, controller, result = runs[chosen_index]
    return Tuning(
        weights=controller.weights,
        scale=scales[chosen_index],
        met=met,
        target_error=target_error,
        effort_fraction=effort_fraction,
        scales=scales,
        rehearsals=tuple(runs[index][0] for index in order),
        chosen=chosen,
        message=message,
        controller=controller,
        result=result,
    )


def _why(rehearsal: Rehearsal) -> str:
    """Why a rehearsal is inadmissible, in a few words."""
    if not rehearsal.finite:
        return "not finite"
    if rehearsal.saturated_fraction > 0.0:
        return f"saturated {100 * rehearsal.saturated_fraction:.1f} % of the samples"
    return f"peak torque {rehearsal.peak_torque_fraction:.2f} of the limit"
