"""The benchmark scripts run and write the keys their results pages read (no timing is asserted).

A tenth of the steps (``--quick``) on the four-link arm, and a 50 ms paper run: this
checks the scripts, not the speed (which only the scripts themselves measure).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from conftest import require_optional

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


@pytest.fixture(scope="module")
def scripts():
    sys.path.insert(0, str(BENCHMARKS))
    try:
        import bench_simulation
        import bench_step

        yield bench_step, bench_simulation
    finally:
        sys.path.remove(str(BENCHMARKS))


def test_step_benchmark_writes_every_variant_with_its_ratio(scripts, tmp_path):
    bench_step, _ = scripts
    target = tmp_path / "step.json"
    args = ["--quick", "--no-compile", "--rounds", "2", "--arms", "four_link_planar"]
    assert bench_step.main([*args, "--json", str(target)]) == 0
    report = json.loads(target.read_text())
    assert {"command", "machine", "rows"} <= report.keys()
    assert report["machine"]["blas"] and report["machine"]["cores"]
    rows = report["rows"]
    variants = {
        (r["mode"], r["implementation"], r["passes"], r["horizon"], r["terminal"], r["sweep"])
        for r in rows
    }
    assert variants == {
        ("exact", "numpy", None, None, None, None),
        ("warm", "compiled", 1, None, None, None),
        ("warm", "compiled", 2, None, None, None),
        ("warm", "compiled", 3, None, None, None),
        ("warm", "numpy", 2, None, None, None),
        *(("preview", "compiled", None, n, "stationary", "costate") for n in (25, 50, 100)),
        *(("preview", "compiled", None, n, "zero", "riccati") for n in (25, 50, 100)),
        ("preview", "compiled", None, 50, "stationary", "riccati"),
    }
    assert [r["estimate"] for r in rows].count("next_sample") == 1  # warm 2, its window
    summary = bench_step.summary_markdown(report).splitlines()
    assert len(summary) == 3 and summary[2].startswith("| four_link_planar |")
    base = next(r for r in rows if r["limits"] == "torque" and not r["driven"])
    moving = next(r for r in rows if r["feedforward"] == "moving")
    assert summary[2].split(" | ")[2] == f"{moving['median_us'] / base['median_us']:.2f}"
    exact = next(r for r in rows if r["mode"] == "exact")
    warm = next(r for r in rows if r["mode"] == "warm" and r["passes"] == 2)
    for row in rows:
        assert row["arm"] == "four_link_planar" and row["steps"] >= 20
        assert 0.0 < row["median_us"] <= row["p99_us"]
        assert row["speedup_vs_exact"] == pytest.approx(exact["median_us"] / row["median_us"])
        assert row["vs_warm"] == pytest.approx(row["median_us"] / warm["median_us"])
    table = bench_step.markdown(report)
    assert len(table.splitlines()) == 2 + len(rows)
    assert "preview riccati + terminal" in table and "preview costate" in table
    previews = bench_step.preview_markdown(report).splitlines()
    assert len(previews) == 3 and previews[2].startswith("| four_link_planar |")


def test_simulation_benchmark_splits_the_wall_time(scripts, tmp_path):
    _, bench_simulation = scripts
    target = tmp_path / "simulation.json"
    args = ["--duration", "0.05", "--repeats", "1", "--json", str(target)]
    assert bench_simulation.main(args) == 0
    report = json.loads(target.read_text())
    assert report["paper_experiment"]["realtime_factor"] > 0.0
    for row, implementation in zip(report["split"], ("fast", "reference"), strict=True):
        assert row["implementation"] == implementation
        # the timed parts lie inside the wall time, with the loop's own work left over
        assert 0.0 < row["controller_s"] < row["wall_s"]
        assert 0.0 < row["plant_s"] < row["wall_s"]
        assert row["rest_s"] > 0.0


def test_step_benchmark_tabulates_the_compile_times(scripts):
    bench_step, _ = scripts
    row = {"import_s": 4.0, "warm_up_s": 25.0, "compile_s": 24.0, "kernels_compiled": 31}
    report = {"compile": {"cold_cache": row, "warm_cache": dict(row, kernels_compiled=0)}}
    lines = bench_step.compile_markdown(report).splitlines()
    assert len(lines) == 4 and lines[2].startswith("| cold") and lines[3].endswith("| 0 |")


def test_sweep_benchmark_measures_every_pool_size(tmp_path):
    require_optional("pyarrow")
    sys.path.insert(0, str(BENCHMARKS))
    try:
        import bench_sweep
    finally:
        sys.path.remove(str(BENCHMARKS))
    target = tmp_path / "sweep.json"
    args = ["--arm", "four_link_planar", "--runs", "2", "--duration", "0.05"]
    assert bench_sweep.main([*args, "--json", str(target)]) == 0
    report = json.loads(target.read_text())
    from cartesian_lq.sweep.executors import local_workers

    assert [row["workers"] for row in report["rows"]] == sorted({1, local_workers()})
    for row in report["rows"]:
        assert row["runs"] == 2 and row["failed"] == 0
        assert 0.0 < row["simulation_s"] < row["workers"] * row["wall_s"]
        assert row["overhead_in_worker"] > 0.0 and row["overhead_total"] > row["overhead_in_worker"]
    assert len(bench_sweep.table(report).splitlines()) == 4 + len(report["rows"])


def test_preview_accuracy_compares_the_three_schemes(tmp_path):
    sys.path.insert(0, str(BENCHMARKS))
    try:
        import preview_accuracy
    finally:
        sys.path.remove(str(BENCHMARKS))
    target = tmp_path / "accuracy.json"
    args = ["--quick", "--no-comparison", "--arms", "four_link_planar", "--horizon", "5"]
    args += ["--weights", "bryson"]
    assert preview_accuracy.main([*args, "--json", str(target)]) == 0
    report = json.loads(target.read_text())
    rows = report["rows"]
    assert [r["variant"] for r in rows] == list(preview_accuracy.variants(5))
    for row in rows:
        assert row["all_finite"] and row["max_error_mm"] > 0.0 and row["peak_torque_Nm"] > 0.0
    table = preview_accuracy.markdown(report)
    assert len(table.splitlines()) == 3 and "track circle four_link_planar | 5 |" in table


def test_comparison_tables_name_the_variants_that_meet_the_targets(tmp_path, capsys):
    """Two made-up scenarios: one where only LQ preview is at most OSC's error and
    torque, one where an LQ run is more accurate but 1 mN m above RR+PD's torque."""
    sys.path.insert(0, str(BENCHMARKS))
    try:
        import comparison_tables
    finally:
        sys.path.remove(str(BENCHMARKS))
    from cartesian_lq.studies.comparison import CONTROLLERS

    def runs(values: dict[str, tuple[float, float]]) -> dict:
        plain = {"steady_max_error_mm": 1.0, "peak_torque_Nm": 1.0, "step_time_us_median": 9.0}
        out = {name: dict(plain) for name in CONTROLLERS}
        for name, (error, torque) in values.items():
            out[name].update(steady_max_error_mm=error, peak_torque_Nm=torque)
        return {"controllers": out}

    summary = {
        "scenarios": {
            "one": runs({"OSC": (0.5, 2.0), "RR+PD": (0.7, 0.5), "LQ preview": (0.4, 1.5)}),
            "two": runs({"RR+PD": (0.2, 30.0), "LQ accelerating": (0.1, 30.001)}),
        }
    }
    path = tmp_path / "compare.json"
    path.write_text(json.dumps(summary))
    assert comparison_tables.main([str(path)]) == 0
    rows = {
        line.split(" | ")[0].strip("| "): line
        for line in capsys.readouterr().out.splitlines()
        if "OSC: " in line or "RR+PD: " in line  # the targets table's rows
    }
    assert "LQ preview (0.4 mm, 1.5 N m)" in rows["one"]
    assert rows["one"].endswith("| 2.00 |")  # LQ accelerating's 1.0 mm over OSC's 0.5
    assert "| none |" in rows["two"] and rows["two"].endswith("| 0.50 |")


def test_first_run_benchmark_runs_the_readme_quick_start_and_stores_every_case():
    """The quick start it runs is the README's block; the stored run has every case."""
    sys.path.insert(0, str(BENCHMARKS))
    try:
        import bench_first_run
    finally:
        sys.path.remove(str(BENCHMARKS))
    code = bench_first_run.quick_start()
    readme = (BENCHMARKS.parent / "README.md").read_text()
    assert code in readme and "cl.simulate(" in code and "print(" in code
    compile(code, "quick_start.py", "exec")  # it parses
    stored = json.loads((BENCHMARKS / "results" / "first_run.json").read_text())
    assert list(stored["cases"]) == ["paper", "quick start", "warmup"]
    paper_said = " ".join(stored["cases"]["paper"]["rounds"][0]["first"]["stderr"])
    assert "this run steps the numpy implementation" in paper_said, paper_said


def test_the_announced_compile_time_is_the_stored_measurement():
    """COMPILE_ESTIMATE_S is the stored warmup's median CPU time, to 10 s (not a guess)."""
    from cartesian_lq.apps.warmup import COMPILE_ESTIMATE_S

    stored = json.loads((BENCHMARKS / "results" / "first_run.json").read_text())
    measured = stored["cases"]["warmup"]["first_cpu_s_median"]
    assert round(measured, -1) == COMPILE_ESTIMATE_S, (measured, COMPILE_ESTIMATE_S)
