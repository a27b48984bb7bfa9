"""Simulation throughput of the paper experiment: simulated seconds per wall second.

Runs :func:`cartesian_lq.paper.run_paper_experiment` (the official number), then the
same closed loop through :func:`cartesian_lq.simulate` with a timed plant, to split
the wall time into controller steps, plant integration (RK4 on ABA, the default 2
substeps) and the rest (recording, reference sampling). Both controller implementations.

Usage::

    python benchmarks/bench_simulation.py --json simulation.json [--duration 2.0]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from bench_step import machine_info

from cartesian_lq import paper
from cartesian_lq.controller import servo_threads
from cartesian_lq.simulation import Plant, simulate


class TimedPlant(Plant):
    """A :class:`Plant` that adds up the wall time of :meth:`integrate`."""

    seconds = 0.0

    def integrate(self, q, v, command, dt, substeps):
        start = time.perf_counter()
        result = super().integrate(q, v, command, dt, substeps)
        self.seconds += time.perf_counter() - start
        return result


def split(duration: float, implementation: str) -> dict[str, float]:
    """Wall time of one run split into controller, plant and the rest [s]."""
    arm = paper.paper_arm()
    controller = paper.paper_controller(arm)
    if implementation == "reference":
        controller = type(controller)(
            arm,
            coordinates="planar",
            dt=controller.dt,
            weights=controller.weights,
            extra=controller.coordinates.extra,
            feedforward=controller.feedforward,
            costate=controller.costate,
            iterations=controller.iterations,
            implementation="reference",
        )
    plant = TimedPlant(arm)
    start = time.perf_counter()
    result = simulate(
        arm,
        controller,
        paper.paper_reference(),
        paper.paper_initial_configuration(),
        duration=duration,
        plant=plant,
    )
    wall = time.perf_counter() - start
    control = float(np.sum(result.step_time))
    return {
        "implementation": implementation,
        "wall_s": wall,
        "controller_s": control,
        "plant_s": plant.seconds,
        "rest_s": wall - control - plant.seconds,
        "realtime_factor": duration / wall,
        "controller_step_us_median": float(np.median(result.step_time) * 1e6),
        "plant_period_us": plant.seconds / result.t.size * 1e6,
    }


def median_split(duration: float, implementation: str, repeats: int) -> dict[str, float]:
    """:func:`split` of the run with the median wall time among ``repeats`` runs."""
    runs = sorted(
        (split(duration, implementation) for _ in range(repeats)), key=lambda r: r["wall_s"]
    )
    return runs[len(runs) // 2]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path)
    parser.add_argument("--duration", type=float, default=paper.DEFAULT_DURATION)
    parser.add_argument("--repeats", type=int, default=7, help="runs per measurement (median)")
    args = parser.parse_args(argv)
    report: dict[str, object] = {"command": " ".join(["python", *sys.argv])}
    with servo_threads(1):
        report["machine"] = machine_info()
        paper.run_paper_experiment(duration=0.01)  # load the compiled kernels
        walls = []
        for _ in range(args.repeats):
            start = time.perf_counter()
            paper.run_paper_experiment(duration=args.duration)
            walls.append(time.perf_counter() - start)
        wall = sorted(walls)[len(walls) // 2]  # the middle run, as median_split
        report["paper_experiment"] = {
            "duration_s": args.duration,
            "repeats": args.repeats,
            "wall_s": wall,
            "wall_s_all": walls,
            "realtime_factor": args.duration / wall,
        }
        print(
            f"run_paper_experiment: {args.duration:g} s simulated in {wall:.3f} s wall (median "
            f"of {args.repeats}): {args.duration / wall:.1f}x real time"
        )
        report["split"] = [
            median_split(args.duration, impl, args.repeats) for impl in ("fast", "reference")
        ]
    for row in report["split"]:
        ms = {key: row[key] * 1e3 for key in ("wall_s", "controller_s", "plant_s", "rest_s")}
        print(
            f"{row['implementation']:9s} wall {ms['wall_s']:.1f} ms = controller "
            f"{ms['controller_s']:.1f} + plant {ms['plant_s']:.1f} + rest {ms['rest_s']:.1f};"
            f" {row['realtime_factor']:.1f}x real time; step {row['controller_step_us_median']:.1f}"
            f" us, plant {row['plant_period_us']:.1f} us per period"
        )
    if args.json:
        args.json.write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
