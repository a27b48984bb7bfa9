"""What the moving reference model leaves out, each term measured.

The moving model (``model=Moving()``) propagates the error with the reference
velocity of the sample, c = [−dt r2; 0], frozen over its horizon, and the task velocity
with the Jacobian of the sample. Three terms are left out:

* ``reference``: the reference's acceleration ṙ2 (r2 is not constant over the horizon);
* ``drift``: the drift J̇q̇ of the task velocity at constant joint velocity (J is not
  constant either);
* ``exact``: the exact discretisation of the sample: the zero-order hold's Γ block
  J(M + J_a)⁻¹B_a dt²/2 and, with the accelerations, −dt²/2 a in the sample's drift.

:func:`run_model_terms` runs the same controller with each term switched on alone and
with all of them (:data:`VARIANTS`), on the comparison's scenarios
(:func:`cartesian_lq.studies.comparison.scenarios`: their weights, plants, steady error
after ``steady_from``) and on the default ``run_track`` circle of every catalog arm
(Bryson weights, the whole run), and reports each run's error and peak torque.
The share of a term is 1 − (error with it) / (error of the moving model).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..arm import Arm
from ..catalog import catalog_names
from ..controller import Accelerating, CartesianLQController, Moving, Warm
from ..coordinates import ExtraCoordinate, TaskCoordinates
from ..references import Reference
from ..simulation import simulate
from ..weights import Weights

__all__ = ["VARIANTS", "Case", "comparison_cases", "format_table", "run_model_terms", "track_cases"]

VARIANTS: dict[str, dict[str, object]] = {
    "moving": {"model": Moving()},
    "reference": {"model": Accelerating(terms=("reference",))},
    "drift": {"model": Accelerating(terms=("drift",))},
    "exact": {"model": Moving(), "discretization": "zoh"},
    "reference+drift": {"model": Accelerating()},
    "all": {"model": Accelerating(), "discretization": "zoh"},
}
"""The controller options of each variant (the rest is the case's)."""


@dataclass(frozen=True)
class Case:
    """One run to repeat with every variant.

    Attributes:
        name: table row.
        arm: the controller's model.
        coordinates: task coordinates.
        extra: extra coordinates (eq. 16).
        weights: LQ weights.
        reference: the reference.
        q0: start configuration, shape (nq,) [rad], at rest.
        duration: run length [s].
        dt: sample time [s].
        axes: position axes the error is measured on.
        error_from: the error is the largest after this time [s].
        plant: the simulated arm, if it differs from ``arm``.
    """

    name: str
    arm: Arm
    coordinates: str | TaskCoordinates
    extra: tuple[ExtraCoordinate, ...]
    weights: Weights
    reference: Reference
    q0: np.ndarray
    duration: float
    dt: float
    axes: str = "xyz"
    error_from: float = 0.0
    plant: Arm | None = None


def comparison_cases() -> list[Case]:
    """The comparison's scenarios (their weights, plants and steady windows), dt = 1 ms."""
    from .comparison import DT, scenarios

    return [
        Case(
            name=s.name,
            arm=s.arm,
            coordinates=s.coordinates,
            extra=s.extra,
            weights=s.weights,
            reference=s.reference,
            q0=s.q0,
            duration=s.duration,
            dt=DT,
            axes=s.axes,
            error_from=s.steady_from,
            plant=s.plant,
        )
        for s in scenarios()
    ]


def track_cases(
    names: Sequence[str] | None = None, *, dt: float = 1e-3, duration: float = 2.0
) -> list[Case]:
    """The default ``run_track`` circle of each catalog arm, Bryson weights, from rest.

    Args:
        names: catalog arms; default every one.
        dt: control period [s].
        duration: simulated time [s].
    """
    from ..catalog import load_arm
    from ..defaults import (
        DEFAULT_PERIOD,
        SIZE_FRACTION,
        arm_reach,
        default_extra,
        default_weights,
        make_trajectory,
        start_configuration,
        task_coordinates,
    )

    cases = []
    for name in names or catalog_names():
        arm = load_arm(name)
        task = task_coordinates(arm, None)
        q0 = start_configuration(arm, task)
        extra = default_extra(arm, task, q0=q0)
        reference = make_trajectory(
            "circle", arm, q0, task, SIZE_FRACTION * arm_reach(arm), DEFAULT_PERIOD
        )
        cases.append(
            Case(
                name=f"track {name}",
                arm=arm,
                coordinates=task,
                extra=tuple(extra),
                weights=default_weights(arm, task, extra),
                reference=reference,
                q0=q0,
                duration=duration,
                dt=dt,
                axes="xy" if task.kind == "planar" else "xyz",
            )
        )
    return cases


def _run(case: Case, options: dict[str, object]) -> dict[str, Any]:
    controller = CartesianLQController(
        case.arm,
        coordinates=case.coordinates,
        dt=case.dt,
        weights=case.weights,
        extra=case.extra,
        riccati=Warm(),
        **options,  # type: ignore[arg-type]
    )
    result = simulate(
        case.arm, controller, case.reference, case.q0, duration=case.duration, plant=case.plant
    )
    metrics = result.metrics(min(case.error_from, float(result.t[-1])), case.axes)
    finite = bool(metrics["all_finite"])
    return {
        "max_error_mm": metrics["max_position_error_mm"] if finite else None,
        "max_orientation_error_rad": metrics["max_orientation_error_rad"] if finite else None,
        "peak_torque_Nm": float(np.max(metrics["peak_torque_Nm"])),
        "all_finite": finite,
    }


def run_model_terms(
    cases: Sequence[Case],
    variants: Sequence[str] = tuple(VARIANTS),
    *,
    acceleration_time: float | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, dict[str, dict[str, Any]]]:
    """Every case with every variant: ``{case: {variant: metrics}}``.

    ``acceleration_time`` [s] is given to the accelerating variants (None: the
    controller's default; ``math.inf``: a constant acceleration over the horizon).

    The metrics of a run: ``max_error_mm`` (largest position error after the case's
    ``error_from`` [mm]; None for a run that did not stay finite),
    ``max_orientation_error_rad``, ``peak_torque_Nm`` (over joints and time),
    ``all_finite``, and ``share`` (1 − error / error of ``"moving"``; None without it).

    Args:
        cases: the cases run (:func:`track_cases`, the comparison's scenarios).
        variants: the reference models compared, names of :data:`VARIANTS`.
        acceleration_time: the accelerating variants' acceleration time [s] (see above).
        progress: called with a line of text after each run; None: silent.
    """
    table: dict[str, dict[str, dict[str, Any]]] = {}
    for case in cases:
        start = time.perf_counter()
        rows: dict[str, dict[str, Any]] = {}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # e.g. a slow-kernel warning of the numpy step
            for variant in variants:
                options = dict(VARIANTS[variant])
                model = options["model"]
                if acceleration_time is not None and isinstance(model, Accelerating):
                    options["model"] = replace(model, time=acceleration_time)
                rows[variant] = _run(case, options)
        base = rows.get("moving", {}).get("max_error_mm")
        for metrics in rows.values():
            error = metrics["max_error_mm"]
            metrics["share"] = None if base is None or error is None else 1.0 - error / base
        table[case.name] = rows
        if progress is not None:
            progress(f"{case.name}: {time.perf_counter() - start:.0f} s")
    return table


def format_table(table: dict[str, dict[str, dict[str, Any]]]) -> str:
    """Markdown: per case, each variant's max error [mm] and its share, peak torque.

    Args:
        table: what :func:`run_model_terms` returns.
    """
    variants = list(next(iter(table.values()))) if table else []
    header = ["case", *variants]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for name, rows in table.items():
        cells = [name]
        for variant in variants:
            metrics = rows[variant]
            error = metrics["max_error_mm"]
            if error is None:
                cells.append("diverged")
                continue
            share = metrics["share"]
            text = f"{error:.3g} mm"
            if variant != "moving" and share is not None:
                text += f" ({100 * share:+.0f} %)"
            cells.append(f"{text}, {metrics['peak_torque_Nm']:.0f} N m")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
