"""Sweeps: the grid, a run's row, the executors (serial, process pool, Dask), the restart."""

from __future__ import annotations

import json
from concurrent.futures import Executor, Future

import numpy as np
import pytest
from conftest import assert_one_line, require_optional

pa = require_optional("pyarrow")

from cartesian_lq import ParameterError  # noqa: E402
from cartesian_lq.apps.track import run_track, setup_track  # noqa: E402
from cartesian_lq.controller import CartesianLQController, Warm  # noqa: E402
from cartesian_lq.perturbations import PlantPerturbation  # noqa: E402
from cartesian_lq.simulation import simulate  # noqa: E402
from cartesian_lq.sweep import (  # noqa: E402
    TIMING_COLUMNS,
    Grid,
    RunSettings,
    SerialExecutor,
    run_key,
    run_one,
    sweep,
)
from cartesian_lq.sweep.table import JOURNAL, Journal  # noqa: E402

ARM = "four_link_planar"
SHORT = 0.1
"""Duration of the test runs [s]: 100 samples."""


def small_grid() -> Grid:
    return Grid(
        base={"arm": ARM, "duration": SHORT},
        axes={"torque_scale": [1.0, 0.1], "payload": [0.0, 2.0]},
    )


def measured(table):
    """The table without the columns that measure the machine."""
    return table.select([name for name in table.column_names if name not in TIMING_COLUMNS])


# ------------------------------------------------------------------------- grid
def test_a_grid_crosses_its_cases_with_the_product_of_its_axes():
    grid = Grid(
        base={"arm": ARM},
        axes={"dt": [1e-3, 2e-3], "payload": [0.0, 1.0, 2.0]},
        cases=[{"riccati": "warm"}, {"riccati": "preview", "horizon": 10}],
        seeds=2,
    )
    runs = grid.runs()
    assert len(runs) == 2 * 2 * 3 * 2
    first = [(r.riccati, r.dt, r.payload, r.seed) for r in runs[:5]]
    assert first == [
        ("warm", 1e-3, 0.0, 0),
        ("warm", 1e-3, 0.0, 1),
        ("warm", 1e-3, 1.0, 0),
        ("warm", 1e-3, 1.0, 1),
        ("warm", 1e-3, 2.0, 0),
    ]
    assert runs[12].riccati == "preview" and runs[12].horizon == 10
    assert len({run_key(r) for r in runs}) == len(runs)


def test_a_key_is_the_settings_not_the_object():
    assert run_key(RunSettings(ARM, payload=1)) == run_key(RunSettings(ARM, payload=1.0))
    assert run_key(RunSettings(ARM, payload=1.0)) != run_key(RunSettings(ARM, payload=1.5))


@pytest.mark.parametrize(
    ("grid", "named"),
    [
        (lambda: Grid(base={"arm": ARM}, axes={"torque": [1.0]}), "torque"),
        (lambda: Grid(base={"arm": ARM}, axes={"dt": []}), "dt"),
        (lambda: Grid(base={"arm": ARM}, axes={"dt": [1e-3, 1e-3]}).runs(), "same settings"),
        (lambda: Grid(base={"arm": ARM}, axes={"dt": [-1.0]}).runs(), "dt"),
        (lambda: Grid(base={"arm": ARM}, axes={"riccati": ["preview"]}).runs(), "horizon"),
        (lambda: Grid(axes={"dt": [1e-3]}).runs(), "arm"),
        (lambda: Grid(base={"arm": ARM, "payload_spread": 1.0}).runs(), "payload_spread"),
    ],
)
def test_a_bad_grid_is_refused_with_the_setting_named(grid, named):
    with pytest.raises(ParameterError) as info:
        grid()
    assert_one_line(info.value, named)


# -------------------------------------------------------------------------- rows
def test_a_row_is_the_track_run_of_its_settings():
    """The unperturbed row against cartesian-lq track's own run (Bryson weights)."""
    row = run_one(RunSettings(ARM, duration=SHORT))
    track = run_track(ARM, duration=SHORT, weights="bryson")
    assert row["status"] == "ok" and row["error"] is None
    for name in ("max_position_error_mm", "rms_position_error_mm", "saturated_fraction"):
        assert row[name] == track.summary[name], name
    assert row["peak_torque_Nm"] == track.summary["peak_torque_Nm"]
    assert row["torque_factor"] == 1.0 and row["tuning_met"] is None


def test_a_perturbed_row_runs_the_perturbed_plant(four_link):
    settings = RunSettings(ARM, duration=SHORT, payload=2.0, friction=0.3, torque_scale=0.1)
    row = run_one(settings)
    setup = setup_track(four_link)
    weights = setup.weights
    controller = CartesianLQController(
        four_link,
        coordinates=setup.task,
        dt=1e-3,
        weights=type(weights)(
            task=weights.task,
            velocity=weights.velocity,
            torque=np.asarray(weights.torque) * 0.1,
            extra=weights.extra,
            joint_velocity=weights.joint_velocity,
        ),
        extra=setup.extra,
        riccati=Warm(),
    )
    plant = PlantPerturbation(payload=2.0, friction=(0.3,) * 4).plant(four_link)
    result = simulate(four_link, controller, setup.reference, setup.q0, duration=SHORT, plant=plant)
    expected = result.metrics(axes="xy")
    assert row["max_position_error_mm"] == expected["max_position_error_mm"]
    assert row["peak_torque_Nm"] == expected["peak_torque_Nm"]
    nominal = run_one(RunSettings(ARM, duration=SHORT, torque_scale=0.1))
    assert row["max_position_error_mm"] > 2 * nominal["max_position_error_mm"]


def test_a_failing_run_is_a_row_with_its_error():
    row = run_one(RunSettings("no_such_arm", duration=SHORT))
    assert row["status"] == "error"
    assert row["error"].startswith("UnknownRobotError") and "no_such_arm" in row["error"]
    assert row["max_position_error_mm"] is None and row["worker"]


def test_a_diverged_run_has_no_errors_and_the_sweep_goes_on(tmp_path):
    diverging = RunSettings(ARM, dt=0.01, duration=0.3, torque_scale=1e-8, mass_scale=0.05)
    runs = [diverging, RunSettings("no_such_arm", duration=SHORT), RunSettings(ARM, duration=SHORT)]
    table = sweep(runs, executor=SerialExecutor(), out=tmp_path, progress=False)
    rows = table.to_pylist()
    assert [row["status"] for row in rows] == ["diverged", "error", "ok"]
    assert rows[0]["max_position_error_mm"] is None and rows[0]["all_finite"] is False
    assert rows[2]["max_position_error_mm"] > 0.0


# --------------------------------------------------------------------- executors
def test_the_process_pool_and_dask_give_the_serial_table_bit_for_bit(tmp_path):
    distributed = require_optional("distributed")
    grid = small_grid()
    serial = sweep(grid, executor=SerialExecutor(), progress=False)
    assert serial.num_rows == 4 and set(serial.column("status").to_pylist()) == {"ok"}
    pool = sweep(grid, workers=2, progress=False, out=tmp_path / "pool")
    assert measured(pool).equals(measured(serial))
    assert len(set(pool.column("worker").to_pylist())) >= 1
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        dask = sweep(grid, executor=client.get_executor(), progress=False)
    assert measured(dask).equals(measured(serial))
    written = pa.parquet.read_table(tmp_path / "pool" / "runs.parquet")
    assert written.equals(pool)


class _Interrupted(Executor):
    """Serial, but Ctrl-C at the ``stop``-th submission; counts what it ran."""

    def __init__(self, stop: int | None = None) -> None:
        self.stop, self.submitted = stop, 0

    def submit(self, fn, /, *args, **kwargs) -> Future:
        self.submitted += 1
        if self.submitted == self.stop:
            raise KeyboardInterrupt
        return SerialExecutor().submit(fn, *args, **kwargs)


def test_an_interrupted_sweep_resumes_where_it_stopped(tmp_path):
    grid = small_grid()
    with pytest.raises(KeyboardInterrupt):
        sweep(grid, executor=_Interrupted(stop=4), out=tmp_path, progress=False, in_flight=1)
    journal = Journal(tmp_path / JOURNAL)
    assert len(journal.read()) == 3
    with (tmp_path / JOURNAL).open("a") as lines:
        lines.write('{"key": "cut short by the interrupt')  # a half-written last line
    resumed = _Interrupted()
    table = sweep(grid, executor=resumed, out=tmp_path, progress=False)
    assert resumed.submitted == 1, "the resumed sweep ran again runs already written"
    fresh = sweep(grid, executor=SerialExecutor(), progress=False)
    assert measured(table).equals(measured(fresh))
    again = _Interrupted()
    sweep(grid, executor=again, out=tmp_path, progress=False)
    assert again.submitted == 0


def test_a_csv_table_writes_the_joint_lists_as_json(tmp_path):
    runs = [RunSettings(ARM, duration=SHORT)]
    table = sweep(runs, executor=SerialExecutor(), out=tmp_path, table_format="csv", progress=False)
    written = pa.csv.read_csv(tmp_path / "runs.csv")
    peaks = json.loads(written.column("peak_torque_Nm")[0].as_py())
    assert peaks == table.column("peak_torque_Nm")[0].as_py()
    assert written.column("max_position_error_mm")[0].as_py() == pytest.approx(
        table.column("max_position_error_mm")[0].as_py(), rel=1e-15
    )
