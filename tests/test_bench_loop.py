"""benchmarks/bench_loop.py runs and writes each measurement and ratio (no timing asserted)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


def test_loop_benchmark_writes_the_period_the_step_and_the_plant(tmp_path, capsys):
    sys.path.insert(0, str(BENCHMARKS))
    try:
        import bench_loop
    finally:
        sys.path.remove(str(BENCHMARKS))
    target = tmp_path / "loop.json"
    args = ["--arms", "ur5", "--duration", "0.02", "--rounds", "2", "--json", str(target)]
    assert bench_loop.main(args) == 0
    report = json.loads(target.read_text())
    assert {"date", "command", "machine", "arms"} <= report.keys()
    assert report["machine"]["cpu"] and report["machine"]["cores"]
    row = report["arms"]["ur5"]
    assert set(row["median_us"]) == {"loop", "step", "plant", "aba"}
    assert all(len(values) == 2 for values in row["rounds_us"].values())
    median = row["median_us"]
    assert row["loop_over_step"] == median["loop"] / median["step"]
    assert row["steps"] == 20 and row["integrator"] == "rk4"
    assert bench_loop.main(["--table", str(target)]) == 0
    assert "| ur5 | README quick start |" in capsys.readouterr().out
