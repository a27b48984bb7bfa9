"""Sweep throughput: runs per second against the local workers, and the cost beyond simulating.

The same sweep (``--runs`` runs of ``--duration`` s on ``--arm``, each a different
seed of a ±20 % mass spread, Bryson weights) on the default process pool of 1 worker
and of every core, each from a cold pool (the workers' start-up is counted), after one
unmeasured run in this process (the kernels loaded, as the pool's fork inherits).
Per sweep:

* ``runs_per_s``: runs / wall time of the whole :func:`cartesian_lq.sweep.sweep` call
  (pool start, scheduling, pickling, journal and table written, pool shut down);
* ``overhead_in_worker``: Σ (wall time of a run in its worker − its simulation) /
  Σ simulation: loading the setup, building the controller, the plant, the metrics;
* ``overhead_total``: (workers × sweep wall time − Σ simulation) / Σ simulation:
  everything that is not the closed loop itself, idle workers at the end included
  (an upper bound: another process's load on a shared core counts here too).

Usage::

    python benchmarks/bench_sweep.py --json sweep.json [--arm panda --runs 16 --duration 2]
    python benchmarks/bench_sweep.py --table sweep.json
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

from bench_step import machine_info

from cartesian_lq.sweep import RunSettings, run_one, sweep
from cartesian_lq.sweep.executors import local_workers


def measure(arm: str, runs: int, duration: float, workers: int) -> dict[str, object]:
    settings = [
        RunSettings(arm, duration=duration, mass_spread=0.2, seed=seed) for seed in range(runs)
    ]
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        table = sweep(settings, workers=workers, out=folder, progress=False)
        wall = time.perf_counter() - start
    rows = table.to_pylist()
    failed = [row for row in rows if row["status"] != "ok"]
    simulated = sum(row["sim_time_s"] for row in rows)
    in_worker = sum(row["wall_time_s"] for row in rows)
    return {
        "workers": workers,
        "runs": runs,
        "failed": len(failed),
        "wall_s": wall,
        "runs_per_s": runs / wall,
        "simulation_s": simulated,
        "overhead_in_worker": (in_worker - simulated) / simulated,
        "overhead_total": (workers * wall - simulated) / simulated,
        "worker_processes": len({row["worker"] for row in rows}),
    }


def table(report: dict) -> str:
    lines = [
        f"{report['arm']}, {report['runs']} runs of {report['duration']:g} s, "
        f"{report['machine']['cores']} cores",
        "",
        "| workers | runs/s | speed-up | overhead in worker | overhead total |",
        "|---|---|---|---|---|",
    ]
    first = report["rows"][0]["runs_per_s"]
    for row in report["rows"]:
        lines.append(
            f"| {row['workers']} | {row['runs_per_s']:.3g} | {row['runs_per_s'] / first:.2f} "
            f"| {100 * row['overhead_in_worker']:.2f} % | {100 * row['overhead_total']:.1f} % |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arm", default="panda")
    parser.add_argument("--runs", type=int, default=16)
    parser.add_argument("--duration", type=float, default=2.0)
    parser.add_argument("--json", type=Path)
    parser.add_argument("--table", type=Path, help="print the table of a written report")
    args = parser.parse_args(argv)
    if args.table:
        print(table(json.loads(args.table.read_text())))
        return 0
    run_one(RunSettings(args.arm, duration=0.01))  # kernels and the arm loaded once here
    rows = [measure(args.arm, args.runs, args.duration, w) for w in sorted({1, local_workers()})]
    report = {
        "command": " ".join(["python", "benchmarks/bench_sweep.py", *(argv or sys.argv[1:])]),
        "arm": args.arm,
        "runs": args.runs,
        "duration": args.duration,
        "machine": machine_info(),
        "rows": rows,
    }
    if args.json:
        args.json.write_text(json.dumps(report, indent=1))
    print(table(report))
    return 1 if any(row["failed"] for row in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
