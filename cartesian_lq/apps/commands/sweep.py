"""``cartesian-lq sweep``: a grid of closed-loop runs on every core or a Dask cluster."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ...errors import DivergedError
from ._options import HelpFormatter, add_cluster_options, examples
from ._run import jsonable, say

__all__ = ["register", "run"]


def register(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``sweep`` to the command line.

    Args:
        commands: the subcommands of ``cartesian-lq``.
    """
    parser = commands.add_parser(
        "sweep",
        help="run a grid of closed-loop runs on all cores or a Dask cluster (sweep extra)",
        description="Run every run of the grid a TOML or YAML file describes; write the "
        "table (runs.parquet or runs.csv), error-against-torque, Pareto and error "
        "distribution figures and the quantiles per variant (robustness.json). A "
        "restarted sweep skips the runs already in OUT/runs.jsonl.",
        epilog=examples(
            ("cartesian-lq sweep docs/sweeps/panda_payload.toml", "on every local core"),
            (
                "cartesian-lq sweep grid.toml --scheduler tcp://host:8786 --out out/grid",
                "on a Dask cluster",
            ),
        ),
        formatter_class=HelpFormatter,
    )
    add_cluster_options(parser, "out/sweep")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run the grid, write the table, the figures and robustness.json, print the quantiles.

    Args:
        args: the parsed command line.

    Returns:
        The exit code (0).

    Raises:
        DivergedError: a run diverged or raised (its row says why).
    """
    import contextlib

    from ...sweep import dask_executor, sweep
    from ...sweep.config import load_config
    from ...sweep.engine import TABLE
    from ...sweep.plots import write_sweep_figures
    from ...sweep.statistics import format_robustness, robustness

    config = load_config(args.config)
    runs = config.grid.runs()  # a bad grid fails before any worker starts
    out = Path(args.out)
    say(args.quiet, f"{len(runs)} runs from {args.config}")
    connect = dask_executor(args.scheduler) if args.scheduler else contextlib.nullcontext(None)
    with connect as executor:
        table = sweep(
            runs,
            executor=executor,
            workers=args.workers,
            out=out,
            table_format=config.table_format,
            progress=not args.quiet,
        )
    rows = table.to_pylist()
    summary = robustness(rows)
    paths = write_sweep_figures(rows, out)
    (out / "robustness.json").write_text(json.dumps(jsonable(summary), indent=2) + "\n")
    statuses = [row["status"] for row in rows]
    say(args.quiet, format_robustness(summary))
    say(args.quiet)
    say(
        args.quiet,
        f"{statuses.count('ok')} ok, {statuses.count('diverged')} diverged, "
        f"{statuses.count('error')} raised; table {out / f'{TABLE}.{config.table_format}'}, "
        f"{len(paths)} figures and robustness.json in {out}",
    )
    failed = len(rows) - statuses.count("ok")
    if failed:
        first = next(row for row in rows if row["status"] != "ok")
        raise DivergedError(
            f"{failed} of {len(rows)} runs failed (diverged or raised; first: run "
            f"{first['run']}, {first['error'] or 'diverged'}); their rows say why"
        )
    return 0
