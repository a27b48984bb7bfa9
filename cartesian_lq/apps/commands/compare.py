"""``cartesian-lq compare``: the LQ variants against the baselines on standard tasks."""

from __future__ import annotations

import argparse
from typing import Any

from ...errors import DivergedError
from ._options import HelpFormatter, add_output_options, examples
from ._run import prepare_kernels, say, write_json

__all__ = ["register", "run"]


def register(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``compare`` to the command line.

    Args:
        commands: the subcommands of ``cartesian-lq``.
    """
    parser = commands.add_parser(
        "compare",
        help="compare the LQ variants and baselines on standard tasks",
        description="Run the LQ variants and the classical baselines on the standard "
        "scenarios, print their errors and torques, write the figures; then the limit "
        "scenarios on the MuJoCo plant (unless --no-limits).",
        epilog=examples(
            ("cartesian-lq compare --quick", "short runs: a smoke test"),
            ("cartesian-lq compare --json out/compare.json", "every scenario, its table saved"),
            ("cartesian-lq compare --no-limits", "without the limit scenarios"),
        ),
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    parser.add_argument(
        "--no-limits",
        dest="limits",
        action="store_false",
        help="skip the limit scenarios (clipped and constrained LQ, baselines; MuJoCo plant "
        "with its joint limits on)",
    )
    add_output_options(parser, "out/compare")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run the comparison (and the limit study), print the tables, write the summary.

    Args:
        args: the parsed command line.

    Returns:
        The exit code (0).

    Raises:
        DivergedError: a run became non-finite.
    """
    from ...studies.comparison import format_table, run_comparison

    prepare_kernels(args.quiet)
    values = run_comparison(args.out, quick=args.quick, progress=not args.quiet)
    say(args.quiet, format_table(values))
    if args.limits:
        from ...studies.limit_study import format_limit_table, run_limit_study

        study = run_limit_study(quick=args.quick, progress=not args.quiet)
        say(args.quiet, f"Limits ({study['plant']}):\n" + format_limit_table(study))
        values = {**values, "limits": study}
    write_json(args.json, values, args.quiet)
    scenarios: Any = values.get("scenarios", {})
    failed = [
        f"{name}/{controller}"
        for name, scenario in scenarios.items()
        for controller, metrics in scenario["controllers"].items()
        if not metrics.get("error") and not metrics.get("all_finite")
    ]
    if failed:
        raise DivergedError(
            f"{len(failed)} run(s) diverged (non-finite state): {', '.join(failed)}; "
            "their errors are not reported"
        )
    return 0
