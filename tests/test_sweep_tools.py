"""What reads and summarises a sweep: quantiles, the Pareto front, configurations, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import assert_one_line, require_optional

pa = require_optional("pyarrow")
yaml = require_optional("yaml")

from cartesian_lq import ParameterError  # noqa: E402
from cartesian_lq.apps.cli import EXIT_DIVERGED, main  # noqa: E402
from cartesian_lq.sweep import load_config, pareto_front, quantile, robustness  # noqa: E402
from cartesian_lq.sweep.plots import write_sweep_figures  # noqa: E402

ARM = "four_link_planar"


# --------------------------------------------------------------------- quantiles
def brute_quantile(values, q):
    """The smallest sample v with at least a fraction q of the samples <= v."""
    array = sorted(np.inf if v is None else v for v in values)
    return next(v for v in array if sum(w <= v for w in array) >= q * len(array) - 1e-12)


@pytest.mark.parametrize("q", [0.0, 0.1, 0.5, 0.9, 0.95, 1.0])
def test_the_quantile_is_the_order_statistic(q):
    rng = np.random.default_rng(4)
    for size in (1, 2, 7, 20):
        values = list(rng.exponential(size=size))
        assert quantile(values, q) == brute_quantile(values, q), (size, q)


def test_failed_runs_count_as_infinite():
    values = [1.0, 2.0, None, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]
    assert quantile(values, 0.9) == 9.0
    assert quantile(values, 0.95) == np.inf
    with pytest.raises(ParameterError) as info:
        quantile(values, 1.5)
    assert_one_line(info.value, "1.5")


def test_the_front_is_the_points_nothing_dominates():
    rng = np.random.default_rng(7)
    points = [tuple(p) for p in rng.integers(0, 12, size=(60, 2)).astype(float)]
    points += [(np.inf, 0.0), (0.5, np.nan)]
    front = set(pareto_front(points))

    def dominated(i):
        x, y = points[i]
        return any(
            a <= x and b <= y and (a < x or b < y)
            for j, (a, b) in enumerate(points)
            if j != i and np.isfinite(a) and np.isfinite(b)
        )

    finite = [i for i, (x, y) in enumerate(points) if np.isfinite(x) and np.isfinite(y)]
    expected = {i for i in finite if not dominated(i)}
    # of identical points on the front, one is kept
    assert {points[i] for i in front} == {points[i] for i in expected}
    assert len(front) == len({points[i] for i in expected})


def test_robustness_groups_the_seeds_of_each_variant():
    rows = []
    for scale in (1.0, 0.1):
        for seed in range(4):
            error = scale * (seed + 1)
            rows.append(
                {
                    **{name: None for name in ("tip", "base", "coordinates", "size", "period")},
                    "arm": ARM,
                    "torque_scale": scale,
                    "seed": seed,
                    "status": "error" if (scale, seed) == (0.1, 3) else "ok",
                    "max_position_error_mm": error,
                    "peak_torque_fraction": 0.5 / scale,
                }
            )
    full = [{**_defaults(), **row} for row in rows]
    summary = robustness(full, quantiles=(0.5, 1.0))
    assert [entry["torque_scale"] for entry in summary] == [1.0, 0.1]
    first, second = summary
    assert (first["runs"], first["failed"], second["failed"]) == (4, 0, 1)
    assert first["error_mm_q50"] == 2.0 and first["error_mm_q100"] == 4.0
    assert second["error_mm_q50"] == pytest.approx(0.2) and second["error_mm_q100"] == np.inf
    assert first["torque_q50"] == 0.5


def _defaults():
    from cartesian_lq.sweep import RunSettings

    return RunSettings(ARM).as_dict()


# ------------------------------------------------------------------ configuration
TOML = """
seeds = 2
format = "csv"
[base]
arm = "four_link_planar"
duration = 0.05
mass_spread = 0.1
[axes]
torque_scale = [1.0, 0.1]
[[cases]]
riccati = "warm"
[[cases]]
riccati = "preview"
horizon = 5
"""


def test_toml_and_yaml_describe_the_same_grid(tmp_path):
    toml_path = tmp_path / "grid.toml"
    toml_path.write_text(TOML)
    yaml_path = tmp_path / "grid.yaml"
    import tomllib

    yaml_path.write_text(yaml.safe_dump(tomllib.loads(TOML)))
    from_toml, from_yaml = load_config(toml_path), load_config(yaml_path)
    assert from_toml.grid.runs() == from_yaml.grid.runs()
    assert len(from_toml.grid.runs()) == 2 * 2 * 2 and from_toml.table_format == "csv"


@pytest.mark.parametrize(
    ("text", "named"),
    [
        ("[base]\narm = 'four_link_planar'\n[axis]\ndt = [1e-3]\n", "axis"),
        ("[base]\narm = 'four_link_planar'\n[axes]\ndt = 1e-3\n", "dt"),
        ("format = 'xlsx'\n[base]\narm = 'four_link_planar'\n", "xlsx"),
        ("[base\narm = 1\n", "TOML"),
    ],
)
def test_a_bad_configuration_names_its_problem(tmp_path, text, named):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ParameterError) as info:
        load_config(path)
    assert_one_line(info.value, named, "bad.toml")


# ------------------------------------------------------------------------ figures
def test_the_standard_figures_are_written(tmp_path):
    rows = []
    for index, (scale, seed) in enumerate([(1.0, 0), (1.0, 1), (0.1, 0), (0.1, 1)]):
        row = {**_defaults(), "torque_scale": scale, "seed": seed, "run": index}
        failed = (scale, seed) == (0.1, 1)
        row.update(
            status="diverged" if failed else "ok",
            max_position_error_mm=None if failed else 0.01 * (seed + 1) / scale,
            peak_torque_fraction=0.2 + 0.1 * seed,
        )
        rows.append(row)
    paths = write_sweep_figures(rows, tmp_path)
    names = sorted(path.name for path in paths)
    assert names == ["error_distributions.png", "error_vs_torque.png", "pareto.png"]
    for path in paths:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------------------- CLI
@pytest.fixture(scope="module")
def scheduler():
    """The address of an in-process Dask cluster (one worker, two threads)."""
    distributed = require_optional("distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as cluster:
        yield cluster.scheduler_address


def test_the_sweep_command_runs_on_a_dask_scheduler(tmp_path, capsys, scheduler):
    config = tmp_path / "grid.toml"
    config.write_text(TOML.replace('format = "csv"', 'format = "parquet"'))
    out = tmp_path / "out"
    code = main(["sweep", str(config), "--scheduler", scheduler, "--out", str(out), "--quiet"])
    assert code == 0, capsys.readouterr().err
    table = pa.parquet.read_table(out / "runs.parquet")
    assert table.num_rows == 8 and set(table.column("status").to_pylist()) == {"ok"}
    summary = json.loads((out / "robustness.json").read_text())
    assert len(summary) == 4 and all(entry["runs"] == 2 for entry in summary)
    assert {p.name for p in out.glob("*.png")} == {
        "error_vs_torque.png",
        "pareto.png",
        "error_distributions.png",
    }


def test_a_sweep_with_failed_runs_does_not_report_success(tmp_path, capsys, scheduler):
    config = tmp_path / "grid.toml"
    config.write_text(
        '[base]\nduration = 0.05\n[axes]\narm = ["four_link_planar", "no_such_arm"]\n'
    )
    out = tmp_path / "out"
    code = main(["sweep", str(config), "--scheduler", scheduler, "--out", str(out), "--quiet"])
    assert code == EXIT_DIVERGED
    err = capsys.readouterr().err
    assert "1 of 2 runs failed" in err and "UnknownRobotError" in err and "\n" == err[-1]
    assert err.count("\n") == 1


def test_the_commands_refuse_a_bad_file_before_starting_workers(tmp_path, capsys):
    config = tmp_path / "grid.toml"
    config.write_text("[base]\narm = 'four_link_planar'\n[axes]\nweight = [1]\n")
    assert main(["sweep", str(config), "--quiet"]) == 2
    assert "weight" in capsys.readouterr().err
    assert main(["tune", str(config), "--quiet"]) == 2
    config.write_text("[base]\narm = 'four_link_planar'\n")
    assert main(["tune", str(config), "--quiet"]) == 2
    assert "target_error_mm" in capsys.readouterr().err


def test_the_report_pivots_a_measure_of_two_settings(tmp_path, capsys):
    from cartesian_lq.sweep.report import main as report
    from cartesian_lq.sweep.table import rows_to_table, write_table

    rows = []
    for index, (scale, payload, seed) in enumerate(
        (s, p, k) for s in (1.0, 0.1) for p in (0.0, 2.0) for k in (0, 1)
    ):
        row = {**_defaults(), "torque_scale": scale, "payload": payload, "seed": seed}
        row.update(
            run=index,
            key=str(index),
            status="ok",
            max_position_error_mm=scale + payload + seed,
            peak_torque_fraction=0.5,
        )
        rows.append(row)
    path = write_table(rows_to_table(rows), tmp_path / "runs.parquet")
    args = [str(path), "--rows", "torque_scale", "--columns", "payload", "--quantile", "1.0"]
    assert report([*args, "--measure", "error_mm_q100"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[2] == "| torque_scale \\ payload | 0 | 2 |"
    assert lines[4:6] == ["| 1 | 2 | 4 |", "| 0.1 | 1.1 | 3.1 |"]
    assert report([*args, "--measure", "no_such"]) == 2
    assert "no_such" in capsys.readouterr().err


def test_the_documented_configurations_load():
    from pathlib import Path

    folder = Path(__file__).resolve().parent.parent / "docs" / "sweeps"
    configs = sorted(folder.glob("*.toml"))
    assert configs, f"no configuration in {folder}"
    for path in configs:
        config = load_config(path)
        assert config.grid.runs(), path.name
    assert len(load_config(folder / "panda_payload.toml").grid.runs()) == 7 * 4 * 8
    assert load_config(folder / "panda_tune.toml").tune["target_error_mm"] == 0.1
