"""The sweep: every run of a grid on an executor, one row each, resumable.

:func:`sweep` submits the runs not yet in the output folder's journal to the executor,
appends each row to the journal as it arrives (progress bar over runs), and returns
the tidy table of every run of the grid in the grid's order, written as Parquet or
CSV. Each run is the pure function :func:`~cartesian_lq.sweep.runner.run_one` of its
settings, so the table does not depend on the executor: only the
:data:`~cartesian_lq.sweep.runner.TIMING_COLUMNS` measure the machine.
"""

from __future__ import annotations

import contextlib
import itertools
import sys
from collections.abc import Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from pathlib import Path
from typing import Any

import pyarrow as pa

from ..errors import ParameterError
from .executors import local_executor, local_workers
from .runner import empty_row, run_one
from .settings import Grid, RunSettings, run_key
from .table import FORMATS, JOURNAL, Journal, rows_to_table, write_table

__all__ = ["TABLE", "sweep"]

TABLE = "runs"
"""The table's file stem in the output folder (``runs.parquet`` or ``runs.csv``)."""


@contextlib.contextmanager
def _executor(executor: Executor | None, workers: int | None) -> Iterator[Executor]:
    if executor is not None:
        yield executor
        return
    pool = local_executor(workers)
    try:
        yield pool
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _progress(progress: bool, total: int, done: int) -> Any:
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=done, unit="run", file=sys.stderr, desc="sweep")


def _rows(
    pool: Executor, pending: list[tuple[int, RunSettings]], window: int
) -> Iterator[dict[str, Any]]:
    """The rows of ``pending`` as they finish, at most ``window`` runs in flight.

    A call the executor failed yields an error row marked ``_executor_failed``. On an
    interruption, the runs in flight are cancelled (those that can be).
    """
    queue = iter(pending)
    futures: dict[Future, tuple[int, RunSettings]] = {}
    try:
        while True:
            for index, settings in itertools.islice(queue, window - len(futures)):
                futures[pool.submit(run_one, settings, index)] = (index, settings)
            if not futures:
                return
            done, _ = wait(futures, return_when=FIRST_COMPLETED)
            for future in done:
                index, settings = futures.pop(future)
                try:
                    row = future.result()
                except Exception as error:  # the executor failed, not the run
                    row = empty_row(settings, index)
                    row["error"] = f"executor: {type(error).__name__}: {error}"
                    row["_executor_failed"] = True
                yield row
    except BaseException:
        for future in futures:
            future.cancel()
        raise


def sweep(
    grid: Grid | Iterable[RunSettings],
    *,
    executor: Executor | None = None,
    workers: int | None = None,
    out: str | Path | None = None,
    table_format: str = "parquet",
    progress: bool = True,
    in_flight: int | None = None,
) -> pa.Table:
    """Run every run of ``grid`` on ``executor``; the table of their rows.

    Args:
        grid: a :class:`Grid`, or the runs themselves (:class:`RunSettings`).
        executor: any :class:`concurrent.futures.Executor` (a Dask client's
            ``get_executor()``, :class:`~cartesian_lq.sweep.executors.SerialExecutor`...);
            default a process pool on ``workers`` local cores
            (:func:`~cartesian_lq.sweep.executors.local_executor`), shut down at the end.
        workers: the default pool's size (default: every core this process may use).
        out: output folder: the journal ``runs.jsonl`` (runs already in it are skipped:
            a restarted sweep resumes) and the table ``runs.parquet`` or ``runs.csv``;
            None keeps nothing on disk.
        table_format: ``"parquet"`` or ``"csv"``.
        progress: a progress bar over the runs (stderr).
        in_flight: the most runs submitted and not yet collected at any time (bounds
            the futures of a huge sweep); default twice the default pool's workers, or
            256 on a given executor.

    Returns:
        The table (:func:`~cartesian_lq.sweep.table.schema`): one row per run of the
        grid, in the grid's order. A run that raised is a row with ``status="error"``
        and its ``error``; a run that diverged has ``status="diverged"``. A call the
        executor itself failed (a worker process killed, say) is a row with its error
        too, but is not journaled: a restart runs it again.

    Raises:
        ParameterError: a bad grid (see :class:`Grid`), format or worker count.
    """
    if in_flight is not None and (
        isinstance(in_flight, bool) or not isinstance(in_flight, int) or in_flight < 1
    ):
        raise ParameterError(f"in_flight must be an integer >= 1, got {in_flight!r}")
    if table_format not in FORMATS:
        raise ParameterError(f"table_format must be one of {FORMATS}, got {table_format!r}")
    runs = grid.runs() if isinstance(grid, Grid) else Grid.of(grid)
    keys = [run_key(settings) for settings in runs]
    journal = None if out is None else Journal(Path(out) / JOURNAL)
    rows: dict[str, dict[str, Any]] = {}
    if journal is not None:
        written = journal.read()
        rows = {key: written[key] for key in keys if key in written}
    pending = [(index, runs[index]) for index, key in enumerate(keys) if key not in rows]
    if pending:
        with _executor(executor, workers) as pool:  # before the bar's thread (fork)
            default = 2 * (workers or local_workers()) if executor is None else 256
            bar = _progress(progress, len(runs), len(runs) - len(pending))
            try:
                for row in _rows(pool, pending, in_flight or default):
                    if not row.pop("_executor_failed", False) and journal is not None:
                        journal.append(row)
                    rows[row["key"]] = row
                    if bar is not None:
                        bar.update(1)
            finally:
                if bar is not None:
                    bar.close()
    ordered = [{**rows[key], "run": index} for index, key in enumerate(keys)]
    table = rows_to_table(ordered)
    if out is not None:
        write_table(table, Path(out) / f"{TABLE}.{table_format}")
    return table
