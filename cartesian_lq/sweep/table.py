"""A sweep's rows: the journal a sweep appends to as runs finish, and the tidy table.

The journal (``runs.jsonl`` in the output folder) gets one JSON line per finished run,
flushed as it arrives, so that an interrupted sweep loses only the runs in flight; a
restarted sweep reads it and skips the keys it holds. The table is built from rows
with one fixed schema (:func:`schema`): the run's index and key, its settings, its
status and error, its metrics; Parquet keeps the per-joint lists as lists, CSV writes
them as JSON text.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any

import pyarrow as pa

from ..errors import ParameterError
from .runner import LIST_METRICS, METRICS
from .settings import RunSettings

__all__ = ["FORMATS", "JOURNAL", "Journal", "rows_to_table", "schema", "write_table"]

JOURNAL = "runs.jsonl"
"""The journal's file name in a sweep's output folder."""

FORMATS = ("parquet", "csv")
"""The table formats :func:`write_table` writes."""

_KINDS = {
    "str": pa.string(),
    "str | None": pa.string(),
    "float": pa.float64(),
    "float | None": pa.float64(),
    "int": pa.int64(),
    "int | None": pa.int64(),
    "bool": pa.bool_(),
    "list": pa.list_(pa.float64()),
}


def schema() -> pa.Schema:
    """The table's columns: ``run``, ``key``, the settings, ``status``, ``error``, metrics."""
    columns = [pa.field("run", pa.int64()), pa.field("key", pa.string())]
    columns += [pa.field(f.name, _KINDS[str(f.type)]) for f in fields(RunSettings)]
    columns += [pa.field("status", pa.string()), pa.field("error", pa.string())]
    columns += [pa.field(name, _KINDS[kind]) for name, kind in METRICS.items()]
    return pa.schema(columns)


def rows_to_table(rows: Iterable[Mapping[str, Any]]) -> pa.Table:
    """The rows as a table of :func:`schema`, in the order given.

    Args:
        rows: the rows (mappings of :func:`schema`'s columns).
    """
    return pa.Table.from_pylist([dict(row) for row in rows], schema=schema())


def write_table(table: pa.Table, path: str | Path) -> Path:
    """Write ``table`` as Parquet or CSV (by the suffix), atomically; returns the path.

    Args:
        table: the table.
        path: the file written: ``.parquet`` or ``.csv``.

    Raises:
        ParameterError: a suffix other than ``.parquet`` or ``.csv``.
    """
    path = Path(path)
    kind = path.suffix.lstrip(".").lower()
    if kind not in FORMATS:
        raise ParameterError(f"a sweep table is .parquet or .csv, got {path.name!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    if kind == "parquet":
        import pyarrow.parquet as pq

        pq.write_table(table, partial)
    else:
        import pyarrow.csv as pacsv

        for name in LIST_METRICS:
            index = table.schema.get_field_index(name)
            text = pa.array(
                [None if v is None else json.dumps(v) for v in table.column(name).to_pylist()],
                pa.string(),
            )
            table = table.set_column(index, name, text)
        pacsv.write_csv(table, partial)
    os.replace(partial, path)
    return path


class Journal:
    """The rows a sweep has finished, on disk: one JSON line each, appended and flushed.

    Args:
        path: the journal file (created on the first row).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def read(self) -> dict[str, dict[str, Any]]:
        """The rows written so far by key (the last row of a key wins).

        A last line cut short by an interruption is ignored.
        """
        if not self.path.exists():
            return {}
        rows: dict[str, dict[str, Any]] = {}
        with self.path.open() as lines:
            for line in lines:
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:
                    continue  # the line being written when the sweep was stopped
                if isinstance(row, dict) and "key" in row:
                    rows[row["key"]] = row
        return rows

    def append(self, row: Mapping[str, Any]) -> None:
        """Write one row and flush it to the disk (after a line an interruption cut short).

        Args:
            row: the row (a mapping of :func:`schema`'s columns).
        """
        self.path.parent.mkdir(parents=True, exist_ok=True)
        cut = False
        if self.path.exists() and self.path.stat().st_size:
            with self.path.open("rb") as existing:
                existing.seek(-1, os.SEEK_END)
                cut = existing.read(1) != b"\n"
        with self.path.open("a") as journal:
            journal.write(("\n" if cut else "") + json.dumps(dict(row)) + "\n")
            journal.flush()
            os.fsync(journal.fileno())
