"""Accuracy of the costate-only preview against the Riccati sweep and the warm step.

Two sets of closed-loop runs, each controller variant on the same plant, reference,
weights and limits:

* the comparison's scenarios (:func:`cartesian_lq.studies.comparison.scenarios`, their
  own weights, ``model=Moving()``), horizon :data:`~cartesian_lq.studies.
  comparison.PREVIEW_HORIZON`; the steady maximum error is taken after each
  scenario's ``steady_from``;
* the default ``track`` circle (:func:`cartesian_lq.apps.track.run_track`, weights
  tuned for the warm step, 2 s at 1 ms) of ``--arms``, horizon ``--horizon``; the
  maximum error over the whole run, as ``track`` reports it.

Variants: ``Warm()`` (2 passes), ``Preview(N)`` (the costate sweep, the default),
``Preview(N, "stationary", "riccati")`` (the paper's sweep from the stationary terminal
cost, the preview before the costate sweep). Per run: the maximum position error
[mm] (steady part), the peak torque over all joints and the whole run [N m], the
fraction of samples with a saturated command.

``--sensitivity`` adds, on the two paths through singular configurations, both
previews with 8 warm passes and the costate preview with horizons 10 and 200 (printed
lines and JSON rows, not in the table).

Usage::

    python benchmarks/preview_accuracy.py --json preview_accuracy.json [--quick] [--sensitivity]
    python benchmarks/preview_accuracy.py --table preview_accuracy.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

import cartesian_lq as cl
from cartesian_lq.apps.track import run_track
from cartesian_lq.controller import Preview, Warm
from cartesian_lq.studies.comparison import PREVIEW_HORIZON, scenarios


def variants(horizon: int) -> dict[str, object]:
    """The three schemes compared, by label."""
    return {
        "warm": Warm(),
        "preview costate": Preview(horizon),
        "preview riccati + terminal": Preview(horizon, "stationary", "riccati"),
    }


def _row(case: str, label: str, horizon: int, result: cl.SimulationResult, t0: float, axes: str):
    metrics = result.metrics(min(t0, float(result.t[-1])), axes)
    whole = result.metrics(0.0, axes)
    finite = bool(whole["all_finite"])
    return {
        "case": case,
        "variant": label,
        "horizon": None if label == "warm" else horizon,
        "max_error_mm": metrics["max_position_error_mm"] if finite else None,
        "peak_torque_Nm": float(np.max(whole["peak_torque_Nm"])),
        "saturated_fraction": whole["saturated_fraction"],
        "all_finite": finite,
    }


def _scenario_run(scenario, scheme, duration: float) -> cl.SimulationResult:
    """One comparison scenario with ``scheme`` and the moving model, at 1 ms."""
    controller = cl.CartesianLQController(
        scenario.arm,
        coordinates=scenario.coordinates,
        dt=1e-3,
        weights=scenario.weights,
        extra=scenario.extra,
        riccati=scheme,
        model=cl.Moving(),
    )
    return scenario.run(controller, duration=duration)  # on the scenario's plant


def comparison_rows(quick: bool) -> list[dict[str, object]]:
    """Every comparison scenario with the three variants."""
    rows = []
    for scenario in scenarios():
        duration = min(scenario.duration, 1.0) if quick else scenario.duration
        for label, scheme in variants(PREVIEW_HORIZON).items():
            result = _scenario_run(scenario, scheme, duration)
            row = _row(
                scenario.name, label, PREVIEW_HORIZON, result, scenario.steady_from, scenario.axes
            )
            rows.append(row)
            print(_line(row), flush=True)
    return rows


SENSITIVITY_SCENARIOS = ("ur5_wrist", "four_link_stretch")
"""The comparison's paths through singular configurations, where the previews differ."""


def sensitivity_rows() -> list[dict[str, object]]:
    """Warm passes and horizon of both previews on :data:`SENSITIVITY_SCENARIOS`."""
    schemes = {
        "preview costate, Warm(8)": (Preview(PREVIEW_HORIZON, Warm(8)), PREVIEW_HORIZON),
        "preview riccati + terminal, Warm(8)": (
            Preview(PREVIEW_HORIZON, Warm(8), "riccati"),
            PREVIEW_HORIZON,
        ),
        "preview costate, N = 10": (Preview(10), 10),
        "preview costate, N = 200": (Preview(200), 200),
    }
    rows = []
    by_name = {scenario.name: scenario for scenario in scenarios()}
    for name in SENSITIVITY_SCENARIOS:
        scenario = by_name[name]
        for label, (scheme, horizon) in schemes.items():
            result = _scenario_run(scenario, scheme, scenario.duration)
            row = _row(name, label, horizon, result, scenario.steady_from, scenario.axes)
            rows.append(row)
            print(_line(row), flush=True)
    return rows


def track_rows(
    arms: list[str], horizon: int, quick: bool, weights: str = "tuned"
) -> list[dict[str, object]]:
    """The default track circle of each arm, weights tuned for the warm step (or Bryson's)."""
    rows = []
    for name in arms:
        # the moving model in every row: a preview's window carries the acceleration itself
        run = run_track(name, duration=0.2 if quick else 2.0, weights=weights, feedforward="moving")
        c = run.controller
        axes = "xy" if c.task.kind == "planar" else "xyz"
        for label, scheme in variants(horizon).items():
            controller = cl.CartesianLQController(
                run.arm,
                coordinates=c.task,
                dt=c.dt,
                weights=c.weights,
                extra=c.coordinates.extra,
                riccati=scheme,
                model=c.model,
            )
            duration = float(run.result.t[-1]) + c.dt
            result = cl.simulate(run.arm, controller, run.reference, run.q0, duration=duration)
            row = _row(f"track circle {name}", label, horizon, result, 0.0, axes)
            rows.append(row)
            print(_line(row), flush=True)
    return rows


def _line(row: dict[str, object]) -> str:
    error = row["max_error_mm"]
    shown = "diverged" if error is None else f"{error:.4g} mm"
    return (
        f"{row['case']:34s} {row['variant']:28s} max error {shown:>12s}  "
        f"peak torque {row['peak_torque_Nm']:8.1f} N m  saturated {row['saturated_fraction']:.3f}"
    )


def markdown(report: dict) -> str:
    """One line per case: each variant's maximum error and peak torque."""
    labels = list(variants(1))
    lines = [
        "| case | N | "
        + " | ".join(f"{label} max error [mm] / peak [N m]" for label in labels)
        + " |",
        "|---|---|" + "---|" * len(labels),
    ]
    cases: dict[str, dict[str, dict]] = {}
    for row in report["rows"]:
        if row["variant"] not in labels:
            continue
        cases.setdefault(row["case"], {})[row["variant"]] = row
    for case, by_variant in cases.items():
        horizon = next(r["horizon"] for r in by_variant.values() if r["horizon"] is not None)
        cells = []
        for label in labels:
            row = by_variant[label]
            error = row["max_error_mm"]
            shown = "diverged" if error is None else f"{error:.3g}"
            cells.append(f"{shown} / {row['peak_torque_Nm']:.0f}")
        lines.append(f"| {case} | {horizon} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="write the numbers to this file")
    parser.add_argument("--quick", action="store_true", help="short runs (a smoke test)")
    parser.add_argument("--arms", nargs="*", default=["panda", "ur5"], help="track circles")
    parser.add_argument("--horizon", type=int, default=100, help="track circles' horizon")
    parser.add_argument("--no-comparison", action="store_true", help="only the track circles")
    parser.add_argument(
        "--weights",
        choices=("tuned", "bryson"),
        default="tuned",
        help="track circles: weights tuned for the warm step (default) or Bryson's",
    )
    parser.add_argument(
        "--sensitivity",
        action="store_true",
        help="also 8 warm passes and horizons 10, 200 on the singular paths (printed lines)",
    )
    parser.add_argument("--table", type=Path, help="print the table of a JSON file and exit")
    args = parser.parse_args(argv)
    if args.table:
        print(markdown(json.loads(args.table.read_text())))
        return 0
    rows = [] if args.no_comparison else comparison_rows(args.quick)
    rows += track_rows(args.arms, args.horizon, args.quick, args.weights)
    if args.sensitivity:
        rows += sensitivity_rows()
    report = {"command": " ".join(["python", *sys.argv]), "rows": rows}
    print(markdown(report))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
