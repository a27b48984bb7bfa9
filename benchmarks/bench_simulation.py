"""Simulation throughput of the paper experiment: simulated seconds per wall second.

Runs :func:`cartesian_lq.studies.paper.run_paper_experiment` (the official number), then the
same closed loop through :func:`cartesian_lq.simulate` with a timed plant, to split
the wall time into controller steps, plant integration (RK4 on ABA, the default 2
substeps) and the rest (recording, reference sampling). Both controller implementations.

With ``--plants``, also the plant's cost per control period on damped arms (issue 11):
the exponential RK4 scheme at the default 2 substeps against classical RK4 at the
substeps its stability needs (h λ_max <= 2.78 / 1.2, a 20 % margin), and MuJoCo's
``implicitfast`` at its default 0.1 ms step, medians over blocks of periods.

Usage::

    python benchmarks/bench_simulation.py --json simulation.json [--duration 2.0] [--plants]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from bench_step import machine_info

from cartesian_lq.controller import servo_threads
from cartesian_lq.simulation import Plant, simulate
from cartesian_lq.studies import paper

EXAMPLE_ROBOTS = (
    Path(sys.prefix) / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}"
) / "site-packages/cmeel.prefix/share/example-robot-data/robots"
RK4_LIMIT = 2.785
"""RK4's real-axis stability limit |h λ|."""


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
            model=controller.model,
            riccati=controller.scheme,
            implementation="numpy",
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


def _period_us(plant, arm, substeps: int, blocks: int, periods: int = 50) -> float:
    """Median over ``blocks`` of the mean wall time of one :meth:`Plant.integrate` [us]."""
    q, v = np.array(arm.q_nominal, dtype=float), np.zeros(arm.nv)
    command = arm.gravity(q)
    plant.integrate(q, v, command, 1e-3, substeps)  # compiled kernels loaded
    times = []
    for _ in range(blocks):
        start = time.perf_counter()
        for _ in range(periods):
            plant.integrate(q, v, command, 1e-3, substeps)
        times.append((time.perf_counter() - start) / periods * 1e6)
    return float(np.median(times))


def plant_costs(blocks: int) -> list[dict[str, object]]:
    """Cost per 1 ms period of each plant scheme on damped and undamped arms."""
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    from description_fixtures import stiff_damping

    from cartesian_lq import load_arm

    arms = {"ur5 (no friction)": load_arm("ur5"), "panda": load_arm("panda")}
    tiago = EXAMPLE_ROBOTS / "tiago_description/robots/tiago_no_hand.urdf"
    if tiago.exists():
        arms["tiago arm"] = load_arm(tiago, tip="arm_tool_link", base="torso_lift_link")
    import tempfile

    folder = Path(tempfile.mkdtemp())
    arms["stiff wrist 1e3"] = load_arm(stiff_damping(folder, 1e3))
    try:
        from cartesian_lq.mujoco_plant import MujocoPlant
    except ImportError:  # pragma: no cover - without the extra
        MujocoPlant = None
    rows = []
    for name, arm in arms.items():
        plant = Plant(arm)
        rate = float(plant.friction_rates(arm.q_nominal)[-1]) * 1e-3
        stable = max(2, int(np.ceil(rate * 1.2 / RK4_LIMIT)))
        runs = [(plant.scheme, plant, 2), ("rk4", Plant(arm, integrator="rk4"), stable)]
        if MujocoPlant is not None:
            runs.append(("mujoco-implicitfast", MujocoPlant(arm), 2))
        for scheme, candidate, substeps in runs:
            rows.append(
                {
                    "arm": name,
                    "friction_rate_dt": rate,
                    "scheme": scheme,
                    "substeps": substeps,
                    "period_us_median": _period_us(candidate, arm, substeps, blocks),
                }
            )
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path)
    parser.add_argument("--duration", type=float, default=paper.DEFAULT_DURATION)
    parser.add_argument("--repeats", type=int, default=7, help="runs per measurement (median)")
    parser.add_argument("--plants", action="store_true", help="plant cost on damped arms")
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
    if args.plants:
        with servo_threads(1):
            report["plants"] = plant_costs(blocks=max(5, args.repeats))
        for row in report["plants"]:
            print(
                f"{row['arm']:18s} λ dt {row['friction_rate_dt']:8.3g}  {row['scheme']:20s} "
                f"{row['substeps']:3d} substeps  {row['period_us_median']:8.1f} us per period"
            )
    if args.json:
        args.json.write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
