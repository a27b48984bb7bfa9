"""The controller node over ROS 2 topics in real time: rates, latency, tracking error.

Each variant runs the controller node (this process) against the simulated arm in real
time, in this process or in a process of its own (``cartesian-lq ros sim --record``),
on localhost with a domain id of its own, tracking the 5 cm circle of the tests sent as
a ``nav_msgs/Path`` stamped on the ROS clock. Measured: the physics and control rates,
the one-way state latency (receipt − stamp at the controller), the arm's state-to-next-
command time, the controller's step time, and the tip's error against the path over
the circle after its ramp (from the simulated arm's record). The lock-step run (no
delay, the closed loop of ``simulate``) is the accuracy the topics cost nothing of.

    python benchmarks/bench_ros.py --json ros.json          # ~2 min
    python benchmarks/bench_ros.py --table ros.json         # the table of the README
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from nav_msgs.msg import Path as PathMessage

import cartesian_lq as cl
from cartesian_lq.references import Circle
from cartesian_lq.ros import CartesianLQNode, ControllerSettings, Session, SimulatedArmNode
from cartesian_lq.ros.messages import path_message, path_reference
from cartesian_lq.ros.parameters import parameter_overrides

ARM = "ur5"
LEAD = 1.0
"""The path starts this long after the run [s] (the arm holds its pose before)."""
CIRCLE = 2.0
"""The circle's duration [s] (one turn, ramped in over 0.5 s)."""
RAMP = 0.5


def circle_path(arm, start_ns: int):
    tip = arm.frame_placement(arm.q_nominal)
    circle = Circle(tip.translation - [0.05, 0.0, 0.0], radius=0.05, period=2.0, ramp_time=RAMP)
    reference = circle.with_orientation(tip.rotation)
    message = path_message(reference, np.arange(0.0, CIRCLE + 0.2, 0.01), arm.base)
    for k, stamped in enumerate(message.poses):
        stamp = start_ns + round(k * 0.01 * 1e9)
        stamped.header.stamp.sec, stamped.header.stamp.nanosec = divmod(stamp, 10**9)
    return message


def tracking_error(arm, record: dict, message) -> dict[str, float | None]:
    """Largest and rms tip error [mm] over the circle after its ramp."""
    timed = path_reference(message, arm.base)
    own = (np.asarray(record["t"]) * 1e9 - timed.start) * 1e-9  # [s] from the path's start
    inside = (own >= RAMP) & (own <= CIRCLE)
    if not np.any(inside):
        return {"max_error_mm": None, "rms_error_mm": None}
    tips = np.array([arm.frame_placement(q).translation for q in record["q"][inside]])
    error = np.linalg.norm(tips - timed.reference.evaluate(own[inside])[0], axis=1)
    return {
        "max_error_mm": 1e3 * float(error.max()),
        "rms_error_mm": 1e3 * float(np.sqrt(np.mean(error**2))),
    }


def run_variant(arm, *, period: float, delay: int, separate: bool, domain: int) -> dict:
    controller_parameters = {"arm": ARM, "dt": period, "delay_periods": delay}
    sim_parameters = {"arm": ARM, "period": period, "mode": "realtime"}
    duration = LEAD + CIRCLE + 0.5
    session = Session(domain_id=domain)
    folder = tempfile.mkdtemp(prefix="bench_ros_")
    record_file = Path(folder) / "sim.npz"
    process = None
    try:
        controller = session.add(
            CartesianLQNode(
                context=session.context,
                parameter_overrides=parameter_overrides(controller_parameters),
            )
        )
        simulated = None
        if separate:
            command = [sys.executable, "-m", "cartesian_lq.apps.cli", "ros", "sim", ARM]
            command += ["--period", str(period), "--domain-id", str(domain), "--quiet"]
            command += ["--duration", str(duration + 8.0), "--record", str(record_file)]
            process = subprocess.Popen(command, env=os.environ.copy())
        else:
            simulated = session.add(
                SimulatedArmNode(
                    context=session.context,
                    record=True,
                    parameter_overrides=parameter_overrides(sim_parameters),
                )
            )
        path_publisher = controller.create_publisher(
            PathMessage, "/cartesian_lq/reference_path", 10
        )
        session.start()
        deadline = time.monotonic() + 60.0
        while controller.statistics.steps == 0 and time.monotonic() < deadline:
            if simulated is not None:
                simulated.start()
            time.sleep(0.05)  # the separate arm imports, loads and starts publishing
        while path_publisher.get_subscription_count() == 0:
            time.sleep(0.01)
        start_ns = controller.get_clock().now().nanoseconds + round(LEAD * 1e9)
        message = circle_path(arm, start_ns)
        path_publisher.publish(message)
        first_steps = controller.statistics.steps
        started = time.perf_counter()
        time.sleep(duration)
        seconds = time.perf_counter() - started
        steps = controller.statistics.steps - first_steps
        ages = np.array(controller.statistics.state_age)
        step_times = np.array(controller.statistics.step_time)
        if simulated is not None:
            simulated.stop()
            record = simulated.record()
            sim = {
                "steps": simulated.steps,
                "commands_received": simulated.commands_received,
                "timeouts": simulated.timeouts,
                "round_trip_ms_p50": 1e3 * float(np.median(simulated.round_trips)),
                "round_trip_ms_p99": 1e3 * float(np.percentile(simulated.round_trips, 99)),
            }
    finally:
        session.close()
    if process is not None:
        process.wait(timeout=120)
        with np.load(record_file) as archive:
            record = {name: archive[name] for name in archive.files}
        sim = {"steps": int(record["t"].size)}
    window = (record["t"] * 1e9 >= start_ns) & (record["t"] * 1e9 <= start_ns + duration * 1e9)
    rate = float(np.sum(window)) / duration
    return {
        "period_ms": 1e3 * period,
        "delay_periods": delay,
        "arm_process": "separate" if separate else "same",
        "physics_rate_hz": rate,
        "control_rate_hz": steps / seconds,
        "state_age_ms_p50": 1e3 * float(np.median(ages)),
        "state_age_ms_p99": 1e3 * float(np.percentile(ages, 99)),
        "step_time_us_p50": 1e6 * float(np.median(step_times)),
        **{f"sim_{k}": v for k, v in sim.items() if k != "steps"},
        **tracking_error(arm, record, message),
    }


def lockstep_reference(arm, period: float) -> dict:
    """The same circle in the closed loop of simulate() (= the lock-step ROS run)."""
    message = circle_path(arm, 0)
    reference = path_reference(message, arm.base).reference
    settings = ControllerSettings(arm=ARM, dt=period)
    controller = settings.build(arm).controller
    result = cl.simulate(
        arm, controller, reference, arm.q_nominal, duration=CIRCLE, substeps=round(period / 5e-4)
    )
    error = np.linalg.norm(result.position_error[result.after(RAMP)], axis=1)
    return {
        "period_ms": 1e3 * period,
        "delay_periods": 0,
        "arm_process": "lock-step",
        "max_error_mm": 1e3 * float(error.max()),
        "rms_error_mm": 1e3 * float(np.sqrt(np.mean(error**2))),
    }


def table(rows: list[dict]) -> str:
    lines = [
        "| arm process | period [ms] | predicted periods | physics [Hz] | control [Hz] | "
        "state age p50 / p99 [ms] | state to command p50 / p99 [ms] | step p50 [us] | "
        "max / rms error [mm] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]

    def number(row, key, digits=1):
        value = row.get(key)
        return "" if value is None else f"{value:.{digits}f}"

    for row in rows:
        ages = (
            f"{number(row, 'state_age_ms_p50', 2)} / {number(row, 'state_age_ms_p99', 2)}"
            if "state_age_ms_p50" in row
            else ""
        )
        trips = (
            f"{number(row, 'sim_round_trip_ms_p50', 2)} / {number(row, 'sim_round_trip_ms_p99', 2)}"
            if "sim_round_trip_ms_p50" in row
            else ""
        )
        lines.append(
            f"| {row['arm_process']} | {row['period_ms']:g} | {row['delay_periods']} | "
            f"{number(row, 'physics_rate_hz', 0)} | {number(row, 'control_rate_hz', 0)} | "
            f"{ages} | {trips} | {number(row, 'step_time_us_p50', 0)} | "
            f"{number(row, 'max_error_mm', 3)} / {number(row, 'rms_error_mm', 3)} |"
        )
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=None, help="write the results here")
    parser.add_argument("--table", default=None, metavar="JSON", help="print the table of a run")
    parser.add_argument("--quick", action="store_true", help="one real-time variant only")
    args = parser.parse_args()
    if args.table:
        print(table(json.loads(Path(args.table).read_text())["rows"]))
        return 0
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    arm = cl.load_arm(ARM)
    variants = (
        [(0.004, 1, True)]
        if args.quick
        else [
            (0.004, 0, True),
            (0.004, 1, True),
            (0.002, 1, True),
            (0.004, 1, False),
        ]
    )
    rows = [lockstep_reference(arm, 0.004), lockstep_reference(arm, 0.002)]
    load = [os.getloadavg()[0]]
    for index, (period, delay, separate) in enumerate(variants):
        domain = 1 + (os.getpid() + 7 * index) % 100
        rows.append(run_variant(arm, period=period, delay=delay, separate=separate, domain=domain))
        load.append(os.getloadavg()[0])
        print(table(rows[-1:]).splitlines()[-1], flush=True)
    machine = {
        "python": platform.python_version(),
        "processor": platform.processor() or platform.machine(),
        "cores": os.cpu_count(),
        "load_average_1min": load,
    }
    results = {"machine": machine, "rows": rows}
    print(table(rows))
    print(f"load average (1 min) during the runs: {', '.join(f'{x:.1f}' for x in load)}")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
