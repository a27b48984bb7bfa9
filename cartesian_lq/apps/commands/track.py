"""``cartesian-lq track``: a standard trajectory with a catalog arm or a URDF file."""

from __future__ import annotations

import argparse
from pathlib import Path

from ...errors import DivergedError
from ._options import (
    LIBRARY_FEEDFORWARD,
    HelpFormatter,
    add_description_options,
    add_file_options,
    add_motion_options,
    add_output_options,
    add_solver_options,
    add_weights_option,
    description_keywords,
    examples,
    preview_horizon,
    q0_list,
)
from ._run import check_times, prepare_kernels, say, write_json

__all__ = ["register", "run"]


def register(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``track`` to the command line.

    Args:
        commands: the subcommands of ``cartesian-lq``.
    """
    parser = commands.add_parser(
        "track",
        help="track a standard trajectory with a catalog arm or a URDF file",
        description="Track a standard trajectory around the arm's start tip pose, "
        "with default weights, coordinates and start derived from the arm.",
        epilog=examples(
            ("cartesian-lq track ur5", "the UR5's default circle, figures in out/track"),
            ("cartesian-lq track panda --trajectory figure8 --json out/panda.json", "a figure 8"),
            ("cartesian-lq track path/to/arm.urdf --tip tool0", "your own arm, its tool link"),
            (
                "cartesian-lq track ur.urdf.xacro --xacro-arg ur_type:=ur5e --package-dir src",
                "a xacro description, with its argument and its packages' folder",
            ),
            ("cartesian-lq track ur5 --riccati preview --duration 4", "a preview, for 4 s"),
        ),
        formatter_class=HelpFormatter,
    )
    parser.add_argument(
        "source", help="catalog name (see 'robots') or path to a URDF, xacro or MJCF file"
    )
    add_description_options(
        parser,
        tip="tip link (default: catalog's or the tip rule's)",
        base="base link (default: catalog's or root)",
    )
    add_file_options(parser)
    parser.add_argument(
        "--coordinates",
        choices=("pose", "position", "planar"),
        default=None,
        help="task coordinates of the tip (default from the arm)",
    )
    add_motion_options(
        parser,
        around="",
        size=None,
        size_help="5%% reach",
        period=None,
        duration=2.0,
        duration_help="simulated time [s] (default 2)",
    )
    add_solver_options(parser, feedforward=LIBRARY_FEEDFORWARD)
    parser.add_argument(
        "--acceleration-estimate",
        choices=("second_order", "first_order", "next_sample"),  # models.ACCELERATION_ESTIMATES
        default=None,
        help="accelerating model only: the task acceleration by the second-order backward "
        "difference of the samples (default), the first-order one (less noise gain), or "
        "the reference's from the next sample (next_sample: the mean over the hold interval)",
    )
    add_weights_option(parser, "tuned")
    parser.add_argument(
        "--target-error",
        type=float,
        default=None,
        help="the tuning's target tip error [mm] (default cartesian_lq.tuning.TARGET_ERROR)",
    )
    parser.add_argument(
        "--q0", type=q0_list, default=None, help="start configuration, comma-separated [rad]"
    )
    parser.add_argument(
        "--limits",
        choices=("all", "torque", "off"),
        default="all",
        help="torque, speed and range limits inside the step (all, default), the command "
        "clipped (torque) or none (off): cartesian_lq.limits",
    )
    parser.add_argument(
        "--limit-barrier",
        type=float,
        default=None,
        metavar="D0",
        help="width [rad or m] of the range barrier that moves the null space off the "
        "joint limits (cartesian_lq.redundancy); 0: off; default 0.3 with --limits all "
        "on an arm with extra coordinates",
    )
    add_output_options(parser, "out/track")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Load the arm, track the trajectory, write the figures, print the summary.

    Args:
        args: the parsed command line.

    Returns:
        The exit code (0).

    Raises:
        DivergedError: the run became non-finite.
    """
    import numpy as np

    from ...catalog import load_arm
    from ...studies import figures, paper
    from ...tuning import TARGET_ERROR
    from .. import track

    check_times(args)
    arm = load_arm(  # a wrong arm fails first
        args.source, tip=args.tip, base=args.base, **description_keywords(args)
    )
    arm.require_dynamics()
    prepare_kernels(args.quiet, friction=bool(np.any(arm.damping + arm.actuators.damping)))
    tracked = track.run_track(
        arm,
        coordinates=args.coordinates,
        trajectory=args.trajectory,
        size=args.size,
        period=args.period,
        duration=args.duration,
        dt=args.dt,
        riccati=args.riccati,
        iterations=args.iterations,
        feedforward=args.feedforward,
        acceleration_estimate=args.acceleration_estimate,
        horizon=preview_horizon(args.riccati, args.horizon),
        preview_sweep=args.preview_sweep,
        q0=args.q0,
        weights=args.weights,
        target_error=TARGET_ERROR if args.target_error is None else args.target_error * 1e-3,
        progress=not args.quiet,
        limits=args.limits,
        limit_barrier=args.limit_barrier,
    )
    if not tracked.summary["all_finite"]:
        write_json(args.json, tracked.summary, True)
        raise DivergedError(
            f"{tracked.summary['arm']}: the run diverged (non-finite state) after "
            f"{tracked.summary['diverged_at_s']:.4g} s of {args.duration:g} s; "
            "no error to report"
        )
    paths = figures.write_tracking_figures(tracked.result, args.out, prefix="track")
    say(args.quiet, paper.format_summary(tracked.summary))
    say(args.quiet)
    say(args.quiet, f"{len(paths)} figures written to {Path(args.out)}")
    write_json(args.json, tracked.summary, args.quiet)
    return 0
