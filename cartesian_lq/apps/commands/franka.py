"""``cartesian-lq franka``: a trajectory on a Franka arm (Panda, FR3) through libfranka."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ._options import (
    HelpFormatter,
    add_description_options,
    add_motion_options,
    add_summary_options,
    examples,
)
from ._run import EXIT_DIVERGED, PROG, print_error, say, write_json

__all__ = ["register", "run"]


def register(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``franka`` to the command line.

    Args:
        commands: the subcommands of ``cartesian-lq``.
    """
    parser = commands.add_parser(
        "franka",
        help="track a trajectory with a Franka arm (Panda, FR3) through libfranka, at 1 kHz",
        description="Connect to the arm, start at its current pose, track a trajectory "
        "with joint torques (gravity left to the robot), stop cleanly. Needs the [franka] "
        "extra; a real arm needs a real-time kernel and FCI enabled (see the README).",
        epilog=examples(
            (
                "cartesian-lq franka 172.16.0.2 --arm fr3.urdf --size 0.01 --dry-run",
                "reads the state, simulates, sends nothing",
            ),
            (
                "cartesian-lq franka 172.16.0.2 --arm fr3.urdf --size 0.01",
                "a 1 cm circle for 4 s (Ctrl-C stops the arm)",
            ),
        ),
        formatter_class=HelpFormatter,
    )
    parser.add_argument("host", help="the robot's (or a simulator's) address")
    parser.add_argument(
        "--arm",
        default="panda",
        help="catalog name or URDF of the robot (default panda; an FR3: its URDF)",
    )
    add_description_options(parser, tip="tracked link (default the description's)", base=None)
    add_motion_options(
        parser,
        around=" around the tool's current pose",
        size=0.05,
        size_help="0.05",
        period=2.0,
        duration=4.0,
        duration_help="run time [s] (default 4)",
    )
    parser.add_argument(
        "--rotor-inertia",
        type=float,
        default=None,
        help="reflected rotor inertia the model adds per joint [kg m^2] (default 0)",
    )
    parser.add_argument(
        "--joint-damping",
        type=float,
        default=None,
        help="viscous joint friction the model assumes [N m s/rad] (default the URDF's)",
    )
    parser.add_argument(
        "--torque-scale",
        type=float,
        default=100.0,
        help="factor on the default torque weight; larger is softer (default 100, the "
        "setting tested on the protocol simulator)",
    )
    parser.add_argument(
        "--realtime",
        choices=("enforce", "ignore"),
        default="enforce",
        help="libfranka's real-time check: enforce (a real arm) or ignore (a simulator)",
    )
    parser.add_argument(
        "--dry-run",
        action="store_true",
        help="read the arm's state, simulate the run on the model, send nothing",
    )
    parser.add_argument(
        "--log", default=None, metavar="FILE.npz", help="write every cycle's record here"
    )
    add_summary_options(parser, quiet="print nothing but errors")
    parser.set_defaults(handler=run)


def _step_statistics(seconds: Any) -> dict[str, float]:
    """Median, 99th percentile and maximum of step times [s], in µs (the run's key names)."""
    import numpy as np

    if not len(seconds):
        return {}
    micro = np.asarray(seconds) * 1e6
    return {
        "step_median_us": float(np.median(micro)),
        "step_p99_us": float(np.percentile(micro, 99)),
        "step_max_us": float(np.max(micro)),
    }


def run(args: argparse.Namespace) -> int:
    """Connect, track (or rehearse with ``--dry-run``), print and write the summary.

    Args:
        args: the parsed command line.

    Returns:
        The exit code: 0, 1 without libfranka or a robot, :data:`EXIT_DIVERGED` when
        the run did not complete, 130 when Ctrl-C stopped the arm.
    """
    try:
        from ...franka import runner
    except ImportError as error:  # pragma: no cover - the package ships with the library
        raise ModuleNotFoundError(str(error), name="cartesian_lq.franka") from error
    from ...studies import paper

    try:
        robot = runner.connect(args.host, realtime=args.realtime)
    except runner.FrankaUnavailableError as error:
        print_error(error)
        return 1
    state = robot.read_once()
    setup = runner.prepare(
        args.arm,
        list(state.q),
        tip=args.tip,
        trajectory=args.trajectory,
        size=args.size,
        period=args.period,
        duration=args.duration,
        rotor_inertia=args.rotor_inertia,
        joint_damping=args.joint_damping,
        torque_scale=args.torque_scale,
    )
    meta = {"host": args.host, "torque_scale": args.torque_scale}
    if args.dry_run:
        rehearsal = runner.rehearse(setup)
        metrics = rehearsal.metrics()
        values: dict[str, object] = {
            **meta,
            "dry_run": True,
            "arm": setup.arm.name,
            "q0": setup.q0.tolist(),
            "trajectory": setup.trajectory,
            "size": setup.size,
            "duration": setup.duration,
            "predicted_max_position_error_mm": metrics["max_position_error_mm"],
            "predicted_peak_torque_Nm": metrics["peak_torque_Nm"],
            "predicted_saturated_fraction": metrics["saturated_fraction"],
            "all_finite": metrics["all_finite"],
            # the controller's step on this machine (the loop's share of a 1 ms cycle), the
            # first (it compiles the kernels or loads them) left out; the loop's period and
            # missed cycles exist only on the robot
            **_step_statistics(rehearsal.step_time[1:]),
        }
        say(args.quiet, "dry run: nothing was sent to the robot; the run simulated on the model:")
        say(args.quiet, paper.format_summary(values))
        say(
            args.quiet,
            "step_*: the controller's step here, its first (compiling) left out; the loop's "
            "period, missed cycles and overruns are measured on the robot (a run without "
            "--dry-run prints them)",
        )
        write_json(args.json, values, args.quiet)
        return 0 if metrics["all_finite"] else EXIT_DIVERGED
    say(
        args.quiet,
        f"tracking a {args.size * 1e3:g} mm {args.trajectory} for {args.duration:g} s on "
        f"{args.host} (Ctrl-C stops the arm)...",
    )
    result = runner.run_on_robot(robot, setup, meta=meta)
    say(args.quiet, paper.format_summary(result.summary))
    write_json(args.json, result.summary, args.quiet)
    if args.log is not None:
        say(args.quiet, f"every cycle written to {result.log.save(args.log)}")
    if result.outcome.reason == "interrupted":
        print(f"{PROG}: interrupted: the arm was stopped", file=sys.stderr)
        return 130
    if not result.ok:
        errors = ", ".join(result.outcome.robot_errors)
        print_error(
            f"the run did not complete: {result.outcome.reason}"
            + (f" ({errors})" if errors else "")
        )
        return EXIT_DIVERGED
    return 0
