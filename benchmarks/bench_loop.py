"""The closed loop's period against the controller's step alone and the plant's step alone.

Per arm, in one process: ``ur5`` runs the README's quick start (a 5 cm circle, the
quick start's weights, dt = 1 ms); ``panda`` the default controller of
:func:`cartesian_lq.apps.track.setup_track` (its coordinates, extra coordinates,
Bryson weights and circle, no tuning). One unmeasured run first (kernels loaded), whose
record is then replayed. Each round times, one after the other:

* ``loop``: :func:`cartesian_lq.simulate` of ``--duration`` s, wall time / steps
  (everything a user waits for: the reference window, the loop, the recording and
  the derived quantities after it);
* ``step``: the same controller (reset) stepped through the recorded states and
  reference samples with :meth:`step_reference`, wall time / steps;
* ``plant``: :meth:`Plant.integrate` from the recorded states with the recorded
  commands, wall time / steps (the public call: its checks, clipping and copies,
  which the loop's own path skips);
* ``aba``: the ``4 * substeps`` calls of Pinocchio's ``aba`` that a period of the
  plant makes, at the recorded states (the part of the plant no compiled code
  removes while ABA is called through Pinocchio's Python binding).

The medians over ``--rounds`` rounds are reported, with ``loop / step`` (the
closed-loop period over the step alone), ``plant / step``, ``(loop - step - plant) /
step`` (the rest: reference views, recording, clipping, the derived quantities) and
the real-time factor dt / loop. The rounds interleave the four measurements so that a
burst of another process's load falls on all of them.

Usage (``PYTHONPATH`` chooses the tree measured; this script uses only the public API)::

    python benchmarks/bench_loop.py --json benchmarks/results/loop.json [--arms ur5 panda]
    python benchmarks/bench_loop.py --table benchmarks/results/loop.json
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_step import machine_info

import cartesian_lq as cl
from cartesian_lq.apps.track import setup_track
from cartesian_lq.references import Circle

DT = 1e-3
SUBSTEPS = 2  # simulate's default


def quick_start(name: str):
    """The README's quick start on ``name``: arm, controller, reference, q0."""
    arm = cl.load_arm(name)
    tip = arm.frame_placement(arm.q_nominal)
    center = tip.translation - [0.05, 0.0, 0.0]
    reference = Circle(center, radius=0.05, period=2.0, ramp_time=0.5).with_orientation(
        tip.rotation
    )
    weights = cl.Weights(
        task=[1e8] * 3 + [1e6] * 3,
        velocity=[1e4] * 3 + [1e2] * 3,
        torque=1.0 / (0.02 * arm.effort_limits) ** 2,
    )
    controller = cl.CartesianLQController(arm, coordinates="pose", dt=DT, weights=weights)
    return arm, controller, reference, arm.q_nominal


def default_setup(name: str):
    """The arm's default track setup with its Bryson weights: arm, controller, reference, q0."""
    setup = setup_track(name)
    controller = cl.CartesianLQController(
        setup.arm, coordinates=setup.task, dt=DT, weights=setup.weights, extra=setup.extra
    )
    return setup.arm, controller, setup.reference, setup.q0


SETUPS = {
    "ur5": ("README quick start", quick_start),
    "panda": ("default controller", default_setup),
}


def per_step(seconds: float, steps: int) -> float:
    return seconds / steps * 1e6


def bench_arm(name: str, duration: float, rounds: int) -> dict[str, object]:
    label, build = SETUPS[name]
    arm, controller, reference, q0 = build(name)
    run = cl.simulate(arm, controller, reference, q0, duration=duration)
    if not run.metrics()["all_finite"]:
        raise RuntimeError(f"{name}: the run diverged")
    steps = run.t.size
    q, v, commands = run.q, run.v, run.command
    samples = reference.window(0.0, DT, steps - 1 + (controller.horizon or 0))
    horizon = controller.horizon or 0
    targets = [
        samples.segment(k, horizon) if controller.needs_window else samples[k] for k in range(steps)
    ]
    plant = cl.Plant(arm)
    model, data = arm.model, arm.create_data()
    clock = time.perf_counter

    def loop() -> float:
        start = clock()
        cl.simulate(arm, controller, reference, q0, duration=duration)
        return per_step(clock() - start, steps)

    def step_alone() -> float:
        controller.reset()
        step = controller.step_reference
        start = clock()
        for k in range(steps):
            step(q[k], v[k], targets[k])
        return per_step(clock() - start, steps)

    def plant_alone() -> float:
        integrate = plant.integrate
        start = clock()
        for k in range(steps):
            integrate(q[k], v[k], commands[k], DT, SUBSTEPS)
        return per_step(clock() - start, steps)

    def aba_alone() -> float:
        aba = pin.aba
        calls = range(4 * SUBSTEPS)
        start = clock()
        for k in range(steps):
            qk, vk, uk = q[k], v[k], commands[k]
            for _ in calls:
                aba(model, data, qk, vk, uk)
        return per_step(clock() - start, steps)

    parts = {"loop": loop, "step": step_alone, "plant": plant_alone, "aba": aba_alone}
    times: dict[str, list[float]] = {key: [] for key in parts}
    for _ in range(rounds):
        for key, measure in parts.items():
            times[key].append(measure())
    median = {key: statistics.median(values) for key, values in times.items()}
    return {
        "setup": label,
        "nv": arm.nv,
        "integrator": run.meta["integrator"],
        "steps": steps,
        "median_us": median,
        "loop_over_step": median["loop"] / median["step"],
        "plant_over_step": median["plant"] / median["step"],
        "aba_over_step": median["aba"] / median["step"],
        "rest_over_step": (median["loop"] - median["step"] - median["plant"]) / median["step"],
        "real_time_factor": DT / (median["loop"] * 1e-6),
        "rounds_us": times,
        "max_position_error_mm": run.metrics()["max_position_error_mm"],
    }


def table(report: dict) -> str:
    lines = [
        "| arm | setup | loop [us] | step [us] | plant [us] | ABA [us] | loop/step | "
        "plant/step | rest/step | x real time |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, row in report["arms"].items():
        m = row["median_us"]
        lines.append(
            f"| {name} | {row['setup']} | {m['loop']:.1f} | {m['step']:.1f} | {m['plant']:.1f} "
            f"| {m['aba']:.1f} | {row['loop_over_step']:.2f} | {row['plant_over_step']:.2f} "
            f"| {row['rest_over_step']:.2f} | {row['real_time_factor']:.1f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arms", nargs="+", default=list(SETUPS), choices=list(SETUPS))
    parser.add_argument("--duration", type=float, default=2.0, help="simulated time [s]")
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--json", type=Path, help="write the report here")
    parser.add_argument("--table", type=Path, help="print the table of a written report")
    args = parser.parse_args(argv)
    if args.table:
        print(table(json.loads(args.table.read_text())))
        return 0
    report = {
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "command": " ".join(sys.argv),
        "tree": str(Path(cl.__file__).resolve().parent.parent),
        "duration_s": args.duration,
        "dt_s": DT,
        "substeps": SUBSTEPS,
        "rounds": args.rounds,
        "machine": machine_info(),
        "arms": {name: bench_arm(name, args.duration, args.rounds) for name in args.arms},
    }
    report["machine"]["load_average_after"] = list(np.round(os.getloadavg(), 2))
    print(table(report))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
