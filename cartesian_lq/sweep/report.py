r"""A sweep's quantiles as a Markdown table, from its written table (the README's tables).

::

    python -m cartesian_lq.sweep.report OUT/runs.parquet --rows torque_scale \
        --columns payload --measure error_mm_q90 --measure torque_q90

prints one table per measure of :func:`~cartesian_lq.sweep.statistics.robustness`: a
row per value of ``--rows``, a column per value of ``--columns``; without ``--rows``
every variant is a line with the measures as columns.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from .statistics import robustness

__all__ = ["main", "markdown_pivot"]


def _cell(value: object) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def markdown_pivot(
    summary: Sequence[Mapping[str, Any]], rows: str, columns: str, measure: str
) -> str:
    """``measure`` of each variant at (``rows`` value, ``columns`` value), as Markdown.

    Args:
        summary: the summary rows (:func:`~cartesian_lq.sweep.statistics.robustness`).
        rows: the setting whose values make the rows.
        columns: the setting whose values make the columns.
        measure: the summary column shown in the cells.

    Raises:
        ParameterError: a name that is not a column of the summary, or two variants at
            one cell (another setting varies too).
    """
    for name in (rows, columns, measure):
        if summary and name not in summary[0]:
            raise ParameterError(f"{name!r} is not a column; the columns are {list(summary[0])}")
    row_values = list(dict.fromkeys(entry[rows] for entry in summary))
    column_values = list(dict.fromkeys(entry[columns] for entry in summary))
    cells: dict[tuple, object] = {}
    for entry in summary:
        key = (entry[rows], entry[columns])
        if key in cells:
            raise ParameterError(f"two variants at {rows}={key[0]}, {columns}={key[1]}")
        cells[key] = entry[measure]
    lines = [
        f"| {rows} \\ {columns} | " + " | ".join(_cell(v) for v in column_values) + " |",
        "|---" * (len(column_values) + 1) + "|",
    ]
    for value in row_values:
        row = [_cell(cells.get((value, c), "")) for c in column_values]
        lines.append(f"| {_cell(value)} | " + " | ".join(row) + " |")
    return "\n".join(lines)


def markdown_lines(summary: Sequence[Mapping[str, Any]], measures: Sequence[str]) -> str:
    """Every variant a line: its varying settings, runs, failed and ``measures``."""
    if not summary:
        return "(no runs)"
    quantile_columns = {name for name in summary[0] if "_q" in name}
    names = [n for n in summary[0] if n not in quantile_columns] + list(measures)
    lines = ["| " + " | ".join(names) + " |", "|---" * len(names) + "|"]
    lines += ["| " + " | ".join(_cell(entry[n]) for n in names) + " |" for entry in summary]
    return "\n".join(lines)


def _read_rows(path: Path) -> list[dict[str, Any]]:
    if path.suffix == ".parquet":
        import pyarrow.parquet as pq

        return pq.read_table(path).to_pylist()
    if path.suffix == ".csv":
        import pyarrow.csv as pacsv

        return pacsv.read_csv(path).to_pylist()
    raise ParameterError(f"a sweep table is .parquet or .csv, got {path.name!r}")


def main(argv: Sequence[str] | None = None) -> int:
    """Print the tables; returns the exit code (2 on a bad argument).

    Args:
        argv: the command line without the program name; default ``sys.argv[1:]``.
    """
    parser = argparse.ArgumentParser(prog="python -m cartesian_lq.sweep.report")
    parser.add_argument("table", type=Path, help="a sweep's runs.parquet or runs.csv")
    parser.add_argument("--rows", default=None, help="the setting down the rows")
    parser.add_argument("--columns", default=None, help="the setting across the columns")
    parser.add_argument(
        "--measure", action="append", default=None, help="e.g. error_mm_q90 (repeatable)"
    )
    parser.add_argument(
        "--quantile", type=float, action="append", default=None, help="default 0.5 0.9 1"
    )
    args = parser.parse_args(argv)
    quantiles = tuple(args.quantile or (0.5, 0.9, 1.0))
    measures = args.measure or [f"error_mm_q{100 * q:g}" for q in quantiles]
    try:
        summary = robustness(_read_rows(args.table), quantiles=quantiles)
        if (args.rows is None) != (args.columns is None):
            raise ParameterError("give both --rows and --columns, or neither")
        if args.rows is None:
            print(markdown_lines(summary, measures))
        else:
            for measure in measures:
                print(f"{measure}:\n")
                print(markdown_pivot(summary, args.rows, args.columns, measure))
                print()
    except ParameterError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
