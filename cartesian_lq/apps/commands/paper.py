"""``cartesian-lq paper``: the paper's four-link experiment, its figures and its claims."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from ...errors import DivergedError
from ._options import (
    HelpFormatter,
    add_output_options,
    add_solver_options,
    examples,
    preview_horizon,
)
from ._run import check_times, prepare_kernels, progress_callback, say, write_json

if TYPE_CHECKING:
    from ...controller import RiccatiScheme

__all__ = ["paper_scheme", "register", "run"]


def paper_scheme(args: argparse.Namespace) -> RiccatiScheme:
    """The Riccati scheme of the flags, a preview as the paper's sweep by default.

    A preview is the paper's finite-horizon Riccati sweep (from R(N) = 0, as printed)
    unless ``--preview-sweep costate``.

    Args:
        args: the parsed command line (``riccati``, ``iterations``, ``costate``,
            ``horizon``, ``preview_sweep``).
    """
    from ..settings import scheme_from_options

    sweep = args.preview_sweep
    if args.riccati == "preview" and sweep is None:
        sweep = "riccati"  # the method as printed
    return scheme_from_options(
        args.riccati,
        iterations=args.iterations,
        costate=args.costate,
        horizon=preview_horizon(args.riccati, args.horizon),
        preview_sweep=sweep,
    )


def register(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``paper`` to the command line.

    Args:
        commands: the subcommands of ``cartesian-lq``.
    """
    parser = commands.add_parser(
        "paper",
        help="run the paper's four-link experiment (section 4) and check its claims",
        description="Run section 4 of the paper, write figures 3-8, print each claim "
        "with what this run measured. Defaults: the method as printed.",
        epilog=examples(
            ("cartesian-lq paper", "the method as printed: figures in out/paper, the claims"),
            ("cartesian-lq paper --feedforward moving", "the moving reference model"),
            ("cartesian-lq paper --riccati preview --horizon 100", "a preview of the window"),
            ("cartesian-lq paper --dt 0.002 --json out/paper.json", "2 ms samples, a summary"),
        ),
        formatter_class=HelpFormatter,
    )
    parser.add_argument(
        "--duration", type=float, default=1.0, help="simulated time [s] (default 1)"
    )
    add_solver_options(parser, feedforward="paper")
    parser.add_argument(
        "--costate",
        choices=("passes", "stationary"),
        default="passes",
        help="warm only: iterate h like R (the paper) or solve its stationary equation",
    )
    add_output_options(parser, "out/paper")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run the experiment, write its figures, print the claims and the summary.

    Args:
        args: the parsed command line.

    Returns:
        The exit code (0).

    Raises:
        DivergedError: the run became non-finite.
    """
    from ...studies import figures, paper
    from ..settings import model_from_options

    check_times(args)
    # the paper's arm has no friction; a cold cache: the numpy step, compiling aside
    implementation = prepare_kernels(args.quiet, friction=False, numpy_while_cold=True)
    scheme = paper_scheme(args)
    experiment = paper.run_paper_experiment(
        dt=args.dt,
        duration=args.duration,
        riccati=scheme,
        model=model_from_options(args.feedforward, scheme),
        implementation=implementation,
        progress=progress_callback(args.quiet) or False,
    )
    values = paper.summary(experiment)
    values["implementation"] = implementation  # the numpy step on a cold cache
    if not values["all_finite"]:
        values = {k: None if "error" in k else v for k, v in values.items()}
        write_json(args.json, values, True)
        raise DivergedError(
            f"the paper's run diverged (non-finite state) after "
            f"{experiment.result.t[-1]:.4g} s of {args.duration:g} s; no error to report "
            "(try a smaller --dt)"
        )
    claims = paper.claims(values)
    paths = figures.write_paper_figures(experiment, args.out)
    say(args.quiet, paper.format_claims_table(claims))
    say(args.quiet)
    say(args.quiet, paper.format_summary(values))
    say(args.quiet)
    say(args.quiet, f"{len(paths)} figures written to {Path(args.out)}")
    values["claims"] = [
        {"claim": c.text, "measured": c.measured, "holds": c.holds, "criterion": c.note}
        for c in claims
    ]
    write_json(args.json, values, args.quiet)
    return 0
