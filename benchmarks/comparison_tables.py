"""The README's comparison tables and issue 13's targets, from ``cartesian-lq compare --json``.

Three tables from one summary (:func:`cartesian_lq.studies.comparison.run_comparison`'s
JSON), one row per scenario:

* steady maximum position error and peak torque of every controller (a run at the
  torque limit also shows its time there);
* the median step time of every controller [µs];
* the targets: the best baseline (the smaller steady error of RR+PD and OSC), the LQ
  variants whose steady error is at most its error at a peak torque at most its peak
  torque (target a), and the default LQ controller's error over the best baseline's
  (target b: at most 2).

Usage::

    cartesian-lq compare --no-limits --json out/compare.json
    python benchmarks/comparison_tables.py out/compare.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from cartesian_lq.studies.comparison import CONTROLLERS

DEFAULT_LQ = "LQ accelerating"
"""The comparison's row of the library's default controller."""
BASELINES = ("RR+PD", "OSC")


def _cell(run: dict) -> str:
    text = f"{run['steady_max_error_mm']:.3g} mm, {run['peak_torque_Nm']:.0f} N m"
    if run.get("time_saturated_s", 0.0) > 0.0:
        text += f", sat. {run['time_saturated_s']:.2g} s"
    return text


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def error_torque_table(scenarios: dict) -> str:
    """Steady max error and peak torque, one column per controller."""
    rows = [
        [name, *(_cell(scenario["controllers"][c]) for c in CONTROLLERS)]
        for name, scenario in scenarios.items()
    ]
    return _table(["scenario", *CONTROLLERS], rows)


def step_time_table(scenarios: dict) -> str:
    """Median step time [µs], one column per controller."""
    rows = [
        [name, *(f"{scenario['controllers'][c]['step_time_us_median']:.0f}" for c in CONTROLLERS)]
        for name, scenario in scenarios.items()
    ]
    return _table(["scenario", *CONTROLLERS], rows)


def targets_table(scenarios: dict) -> str:
    """Target (a) and (b) per scenario, with the numbers they compare (full precision)."""
    rows = []
    for name, scenario in scenarios.items():
        runs = scenario["controllers"]
        best = min(BASELINES, key=lambda c: runs[c]["steady_max_error_mm"])
        error, torque = runs[best]["steady_max_error_mm"], runs[best]["peak_torque_Nm"]
        meeting = [
            f"{c} ({runs[c]['steady_max_error_mm']:.3g} mm, {runs[c]['peak_torque_Nm']:.6g} N m)"
            for c in CONTROLLERS
            if c.startswith("LQ")
            and runs[c]["steady_max_error_mm"] <= error
            and runs[c]["peak_torque_Nm"] <= torque
        ]
        ratio = runs[DEFAULT_LQ]["steady_max_error_mm"] / error
        rows.append(
            [
                name,
                f"{best}: {error:.3g} mm, {torque:.6g} N m",
                "; ".join(meeting) or "none",
                f"{ratio:.2f}",
            ]
        )
    header = ["scenario", "best baseline", "LQ at most its error and peak torque (a)"]
    return _table([*header, f"{DEFAULT_LQ} / best baseline (b)"], rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("summary", type=Path, help="the JSON of cartesian-lq compare --json")
    args = parser.parse_args(argv)
    scenarios = json.loads(args.summary.read_text())["scenarios"]
    for table in (error_torque_table, step_time_table, targets_table):
        print(table(scenarios))
        print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
