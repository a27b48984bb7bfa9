"""The standard figures of a sweep: error against torque with its Pareto front, distributions.

* ``error_vs_torque.png``: every finished run, its largest tip error [mm] against its
  peak torque (a fraction of the effort limit), one colour per variant, the runs'
  Pareto front drawn through;
* ``pareto.png``: per variant, the q-quantiles (default 0.9) of both; the front of the
  design choices (the settings that vary but the plant's) drawn for each plant
  condition (the plant's settings that vary: payload, masses, friction, noise,
  jitter), each point of a front labelled with its design;
* ``error_distributions.png`` (when some variant has several seeds): the distribution
  of the largest tip error per variant under its perturbations (box: quartiles,
  whiskers: 5 % and 95 %).

Written with matplotlib's Agg backend (headless).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .settings import PLANT_SETTINGS
from .statistics import pareto_front, quantile, variant_columns

__all__ = ["write_sweep_figures"]

ERROR = "max_position_error_mm"
TORQUE = "peak_torque_fraction"


def _label(row: Mapping[str, Any], names: Sequence[str]) -> str:
    return ", ".join(f"{name}={_short(row[name])}" for name in names) or "all runs"


def _short(value: object) -> str:
    return f"{value:.3g}" if isinstance(value, float) else str(value)


def write_sweep_figures(
    rows: Sequence[Mapping[str, Any]], folder: str | Path, *, q: float = 0.9
) -> list[Path]:
    """Write the standard figures of a sweep's rows to ``folder``; their paths.

    Args:
        rows: the sweep's rows (``table.to_pylist()``).
        folder: output folder (created).
        q: the quantile of ``pareto.png``.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    names = [name for name in variant_columns(rows) if name != "label"] or (
        ["label"] if len({row["label"] for row in rows}) > 1 else []
    )
    ok = [row for row in rows if row["status"] == "ok" and row[TORQUE] is not None]
    finished_ids = {id(row) for row in ok}
    groups: dict[str, list[Mapping[str, Any]]] = {}
    for row in rows:
        groups.setdefault(_label(row, names), []).append(row)
    paths = []

    figure, axes = plt.subplots(figsize=(7, 5))
    for label, members in groups.items():
        finished = [row for row in members if id(row) in finished_ids]
        if finished:
            axes.scatter(
                [row[TORQUE] for row in finished],
                [row[ERROR] for row in finished],
                s=12,
                label=label if len(groups) <= 12 else None,
            )
    front = pareto_front([(row[TORQUE], row[ERROR]) for row in ok])
    axes.plot(
        [ok[i][TORQUE] for i in front], [ok[i][ERROR] for i in front], "k-", lw=1, label="front"
    )
    axes.set_xlabel("peak torque / effort limit")
    axes.set_ylabel("largest tip error [mm]")
    axes.set_yscale("log")
    failed = len(rows) - len(ok)
    axes.set_title(f"{len(ok)} runs" + (f" ({failed} failed, not shown)" if failed else ""))
    axes.legend(fontsize=7)
    paths.append(_save(figure, folder / "error_vs_torque.png"))

    # the front of the design choices under each plant condition (payload, masses...)
    conditions = [name for name in names if name in PLANT_SETTINGS]
    designs = [name for name in names if name not in PLANT_SETTINGS]
    by_condition: dict[str, list[tuple[str, tuple[float, float]]]] = {}
    for members in groups.values():
        point = (
            quantile([row[TORQUE] if row["status"] == "ok" else None for row in members], q),
            quantile([row[ERROR] if row["status"] == "ok" else None for row in members], q),
        )
        condition = _label(members[0], conditions) if conditions else ""
        by_condition.setdefault(condition, []).append((_label(members[0], designs), point))
    figure, axes = plt.subplots(figsize=(7, 5))
    on_front = 0
    for condition, entries in by_condition.items():
        points = [point for _, point in entries]
        finite = [p for p in points if math.isfinite(p[0]) and math.isfinite(p[1])]
        (line,) = axes.plot([], [], "o-", ms=4, label=condition or None)
        axes.scatter([p[0] for p in finite], [p[1] for p in finite], s=10, c="0.7", zorder=1)
        best = pareto_front(points)
        on_front += len(best)
        line.set_data([points[i][0] for i in best], [points[i][1] for i in best])
        for i in best:
            axes.annotate(
                entries[i][0], points[i], fontsize=6, xytext=(3, 3), textcoords="offset points"
            )
    axes.set_xlabel(f"peak torque / effort limit, {100 * q:g} % quantile")
    axes.set_ylabel(f"largest tip error [mm], {100 * q:g} % quantile")
    axes.set_yscale("log")
    variants = sum(len(entries) for entries in by_condition.values())
    axes.set_title(
        f"{variants} variants; the front of "
        + (", ".join(designs) or "the variants")
        + (f" per {', '.join(conditions)}" if conditions else "")
        + f" ({on_front} points)"
    )
    if conditions:
        axes.legend(fontsize=7)
    paths.append(_save(figure, folder / "pareto.png"))

    if any(len(members) > 1 for members in groups.values()):
        figure, axes = plt.subplots(figsize=(7, max(3.0, 0.3 * len(groups) + 1)))
        data = [
            [row[ERROR] for row in members if id(row) in finished_ids]
            for members in groups.values()
        ]
        kept = [(label, values) for label, values in zip(groups, data, strict=True) if values]
        labels = [label for label, _ in kept]
        version = tuple(int(part) for part in matplotlib.__version__.split(".")[:2])
        layout: dict[str, Any] = (
            {"orientation": "horizontal", "tick_labels": labels}
            if version >= (3, 10)
            else {"vert": False, "labels": labels}
        )
        axes.boxplot([values for _, values in kept], whis=(5, 95), **layout)
        axes.set_xscale("log")
        axes.set_xlabel("largest tip error [mm]")
        axes.tick_params(axis="y", labelsize=6)
        axes.set_title("tip error under the perturbations (box: quartiles, whiskers: 5-95 %)")
        paths.append(_save(figure, folder / "error_distributions.png"))
    return paths


def _save(figure: Any, path: Path) -> Path:
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    import matplotlib.pyplot as plt

    plt.close(figure)
    return path
