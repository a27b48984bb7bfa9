"""``cartesian-lq tune``: the least-torque weights meeting an accuracy under perturbations."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ...errors import ParameterError
from ._options import HelpFormatter, add_cluster_options, examples
from ._run import EXIT_NOT_MET, jsonable, print_error, say

__all__ = ["TUNE_KEYS", "register", "run"]

TUNE_KEYS = frozenset({"target_error_mm", "quantile", "seeds", "trials", "search", "sampler_seed"})
"""The keys of a sweep file's ``[tune]`` table."""


def register(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``tune`` to the command line.

    Args:
        commands: the subcommands of ``cartesian-lq``.
    """
    parser = commands.add_parser(
        "tune",
        help="search the least-torque weights meeting an accuracy under perturbations",
        description="Optuna search of the weight scales of the file's [base] run that "
        "meet [tune] target_error_mm at the quantile over the seeds' plants; prints "
        "weights to paste, writes OUT/tuned.json.",
        epilog=examples(
            ("cartesian-lq tune docs/sweeps/panda_tune.toml", "the weights, out/tune/tuned.json"),
            ("cartesian-lq tune tune.toml --trials 80 --workers 2", "more trials, 2 workers"),
        ),
        formatter_class=HelpFormatter,
    )
    add_cluster_options(parser, "out/tune")
    parser.add_argument("--trials", type=int, default=None, help="Optuna trials (default [tune])")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Search the weights, write OUT/tuned.json, print the weights to paste.

    Args:
        args: the parsed command line.

    Returns:
        The exit code: 0, or :data:`EXIT_NOT_MET` when no trial met the target.

    Raises:
        ParameterError: the file is not a tuning file (axes, no target, unknown keys).
    """
    import contextlib

    from ..._checks import positive_float
    from ...sweep import dask_executor
    from ...sweep.config import load_config
    from ...sweep.tune import tune

    config = load_config(args.config)
    options = dict(config.tune)
    runs = config.grid.runs()
    if config.grid.axes or len(config.grid.cases) > 1:
        raise ParameterError(
            f"{args.config}: tune takes one base run ([base], at most one case), not axes"
        )
    if "target_error_mm" not in options:
        raise ParameterError(f"{args.config}: [tune] needs target_error_mm (the accuracy asked)")
    unknown = sorted(set(options) - TUNE_KEYS)
    if unknown:
        raise ParameterError(
            f"{args.config}: unknown [tune] key(s) {', '.join(unknown)}; "
            f"the keys are {', '.join(sorted(TUNE_KEYS))}"
        )
    trials = args.trials if args.trials is not None else int(options.get("trials", 40))
    connect = dask_executor(args.scheduler) if args.scheduler else contextlib.nullcontext(None)
    with connect as executor:
        result = tune(
            runs[0],
            target_error=1e-3 * positive_float("target_error_mm", options["target_error_mm"]),
            quantile_level=float(options.get("quantile", 0.9)),
            seeds=int(options.get("seeds", config.grid.seeds or 8)),
            trials=trials,
            search=options.get("search"),
            executor=executor,
            workers=args.workers,
            sampler_seed=int(options.get("sampler_seed", 0)),
            progress=not args.quiet,
        )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    record = {
        "met": result.met,
        "message": result.message,
        "target_error_m": result.target_error,
        "quantile": result.quantile,
        "error_m": result.error,
        "torque": result.torque,
        "settings": result.settings.as_dict(),
        "code": result.code(),
        "trials": list(result.trials),
    }
    (out / "tuned.json").write_text(json.dumps(jsonable(record), indent=2) + "\n")
    say(args.quiet, result.code())
    say(args.quiet)
    say(args.quiet, f"{len(result.trials)} trials written to {out / 'tuned.json'}")
    if not result.met:
        print_error(result.message)
        return EXIT_NOT_MET
    return 0
