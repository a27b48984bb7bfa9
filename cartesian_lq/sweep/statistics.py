"""What a sweep's table says: quantiles per controller variant, and the Pareto front.

A *variant* is a run's settings but its seed: the runs of one variant differ only in
the plant drawn, its sensor noise and its jitter (Monte-Carlo over
:class:`~cartesian_lq.perturbations.PerturbationModel`). :func:`robustness` gives,
per variant, the empirical quantiles of the largest tip error and the peak torque.
A run that diverged or raised has no error: it counts as an infinite error and an
infinite torque, so a quantile is finite only if the failures are rarer than its
tail (the quantiles are order statistics, never interpolated: ``numpy.quantile``'s
``inverted_cdf``, the smallest value v with at least a fraction q of the runs <= v).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import ParameterError
from .settings import SETTING_NAMES

__all__ = ["QUANTILES", "pareto_front", "quantile", "robustness", "variant_columns"]

QUANTILES = (0.5, 0.9, 0.99, 1.0)
"""The quantiles :func:`robustness` reports by default (1.0: the worst run)."""

MEASURES = {"max_position_error_mm": "error_mm", "peak_torque_fraction": "torque"}
"""The row columns summarised, and their short names in the summary's columns."""


def quantile(values: Sequence[float | None], q: float) -> float:
    """The empirical q-quantile (an order statistic) of ``values``; None counts as inf.

    Args:
        values: the values; None counts as inf.
        q: the quantile, in [0, 1].

    Raises:
        ParameterError: q outside [0, 1], or no values.
    """
    if not 0.0 <= q <= 1.0:
        raise ParameterError(f"a quantile is in [0, 1], got {q}")
    if not values:
        raise ParameterError("the quantile of no runs")
    array = np.array([math.inf if v is None else float(v) for v in values])
    array[np.isnan(array)] = math.inf
    return float(np.quantile(array, q, method="inverted_cdf"))


def variant_columns(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The settings that vary across ``rows``, but the seed (the variants' names).

    Args:
        rows: the table's rows.
    """
    return [
        name
        for name in SETTING_NAMES
        if name != "seed" and len({_hashable(row[name]) for row in rows}) > 1
    ]


def _hashable(value: object) -> object:
    return tuple(value) if isinstance(value, list) else value


def _measure(row: Mapping[str, Any], name: str) -> float | None:
    return row[name] if row["status"] == "ok" else None


def robustness(
    rows: Iterable[Mapping[str, Any]], quantiles: Sequence[float] = QUANTILES
) -> list[dict[str, Any]]:
    """Per variant: its settings that vary, its run counts, the quantiles of its measures.

    Args:
        rows: a sweep's rows (``table.to_pylist()``).
        quantiles: the quantiles, each in [0, 1].

    Returns:
        One dict per variant, in the order of their first run: the varying settings
        (:func:`variant_columns`), ``runs``, ``failed`` (diverged or raised), and for
        each quantile q ``error_mm_q{100 q}`` (largest tip error [mm]) and
        ``torque_q{100 q}`` (peak torque over the effort limit), inf where the
        failures reach that quantile.
    """
    listed = list(rows)
    names = variant_columns(listed)
    groups: dict[tuple, list[Mapping[str, Any]]] = {}
    for row in listed:
        groups.setdefault(tuple(_hashable(row[name]) for name in names), []).append(row)
    summary = []
    for key, members in groups.items():
        entry: dict[str, Any] = dict(zip(names, key, strict=True))
        entry["runs"] = len(members)
        entry["failed"] = sum(row["status"] != "ok" for row in members)
        for column, short in MEASURES.items():
            values = [_measure(row, column) for row in members]
            for q in quantiles:
                entry[f"{short}_q{100 * q:g}"] = quantile(values, q)
        summary.append(entry)
    return summary


def pareto_front(points: Sequence[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats on both coordinates (both minimised).

    A point is dominated if another is <= on both coordinates and < on one. The front
    is returned sorted by the first coordinate; points with a non-finite coordinate
    are never on it. O(n log n): a sweep in the order of the first coordinate.

    Args:
        points: (first, second) coordinates of each point.
    """
    order = sorted(
        (i for i, (x, y) in enumerate(points) if math.isfinite(x) and math.isfinite(y)),
        key=lambda i: (points[i][0], points[i][1]),
    )
    front: list[int] = []
    best = math.inf
    for index in order:
        y = points[index][1]
        if y < best:
            front.append(index)
            best = y
    return front


def format_robustness(summary: Sequence[Mapping[str, Any]]) -> str:
    """The summary as an aligned text table (numbers to 4 significant digits)."""
    if not summary:
        return "(no runs)"
    columns = list(summary[0])
    cells = [[_cell(entry[name]) for name in columns] for entry in summary]
    widths = [max(len(name), *(len(row[i]) for row in cells)) for i, name in enumerate(columns)]
    lines = ["  ".join(name.rjust(w) for name, w in zip(columns, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.rjust(w) for c, w in zip(row, widths, strict=True)) for row in cells]
    return "\n".join(lines)


def _cell(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)
