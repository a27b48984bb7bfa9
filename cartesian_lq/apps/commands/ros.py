"""``cartesian-lq ros``: the controller as a ROS 2 node, a simulated arm, or both."""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from ...errors import DivergedError
from ._options import (
    HelpFormatter,
    add_description_options,
    add_scheme_options,
    add_summary_options,
    add_weights_option,
    examples,
)
from ._run import print_error, say, write_json

__all__ = ["register", "run", "split_ros_args"]


def register(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``ros`` to the command line.

    Args:
        commands: the subcommands of ``cartesian-lq``.
    """
    parser = commands.add_parser(
        "ros",
        help="run the controller as a ROS 2 node, a simulated arm, or both (extra ros2)",
        description="Start the Cartesian LQ controller node (JointState in, efforts out on "
        "/<controller>/commands), the simulated arm behind the same topics, or both in one "
        "process. Options set the nodes' parameters; anything after --ros-args goes to ROS "
        "(-p name:=value, --params-file FILE, remappings). 'launch-file' prints the path "
        "of the launch description for ros2 launch.",
        epilog=examples(
            ("cartesian-lq ros both ur5", "the controller and a simulated UR5 (Ctrl-C)"),
            ("cartesian-lq ros sim ur5 --mode lockstep", "the simulated arm alone"),
            (
                "cartesian-lq ros controller ur5 --ros-args -p dt:=0.002",
                "the controller node, a ROS parameter",
            ),
            ("ros2 launch $(cartesian-lq ros launch-file) arm:=ur5 sim:=true", "with ros2"),
        ),
        formatter_class=HelpFormatter,
    )
    parser.add_argument("role", choices=("controller", "sim", "both", "launch-file"))
    parser.add_argument(
        "source",
        nargs="?",
        default=None,
        help="catalog name or URDF path (else the robot_description parameter)",
    )
    add_description_options(parser, tip="tip link", base="base link")
    parser.add_argument(
        "--controller-name",
        default=None,
        help="the forward command controller's name: efforts on /NAME/commands "
        "(default effort_controller)",
    )
    add_scheme_options(parser, node=True)
    parser.add_argument(
        "--period", type=float, default=None, help="simulated arm's period [s] (default dt)"
    )
    add_weights_option(parser, None)
    parser.add_argument(
        "--delay-periods",
        type=int,
        default=None,
        help="periods a command takes to act, predicted over (default 1; 0 in lock-step)",
    )
    parser.add_argument("--mode", choices=("realtime", "lockstep"), default=None)
    parser.add_argument(
        "--duration", type=float, default=None, help="run time [s] (default: Ctrl-C)"
    )
    parser.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID of the nodes")
    parser.add_argument(
        "--record",
        default=None,
        metavar="FILE",
        help="sim: write every period (t, q, v, command) to this .npz file",
    )
    add_summary_options(parser, quiet="print nothing but errors")
    parser.set_defaults(handler=run)


def split_ros_args(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """``argv`` before ``--ros-args``, and ``--ros-args ...`` (for rclpy) itself.

    Args:
        argv: the command line's arguments.

    Returns:
        The arguments for ``cartesian-lq`` and those for ROS (empty without ``--ros-args``).
    """
    argv = list(argv)
    if "--ros-args" not in argv:
        return argv, []
    index = argv.index("--ros-args")
    return argv[:index], argv[index:]


def _short(value: object) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def run(args: argparse.Namespace) -> int:
    """Run the node(s) until ``--duration`` or Ctrl-C, print and write their summary.

    Args:
        args: the parsed command line, with ``ros_args`` (what follows ``--ros-args``).

    Returns:
        The exit code: 0, or 1 without the ros2 extra.

    Raises:
        DivergedError: the simulated arm stopped.
    """
    try:
        from ...ros.run import run_nodes
    except ImportError as error:  # rclpy or a message package (the ros2 extra)
        print_error(f"'ros' needs the ros2 extra (pip install 'cartesian-lq[ros2]'): {error}")
        return 1
    if args.role == "launch-file":
        from importlib.resources import files

        print(files("cartesian_lq.ros") / "launch" / "cartesian_lq.launch.py")
        return 0
    if args.duration is not None:
        from ..._checks import positive_float

        positive_float("duration", args.duration)
    common = {"arm": args.source, "tip": args.tip, "base": args.base}
    common["controller_name"] = args.controller_name
    controller = {
        **common,
        "dt": args.dt,
        "riccati": args.riccati,
        "iterations": args.iterations,
        "horizon": args.horizon,
        "weights": args.weights,
        "delay_periods": args.delay_periods,
    }
    if args.mode == "lockstep" and args.delay_periods is None:
        controller["delay_periods"] = 0  # the lock-step arm applies each command at once
    simulation = {**common, "period": args.period or args.dt, "mode": args.mode}
    summary = run_nodes(
        args.role,
        controller={k: v for k, v in controller.items() if v is not None},
        simulation={k: v for k, v in simulation.items() if v is not None},
        duration=args.duration,
        domain_id=args.domain_id,
        ros_args=args.ros_args,
        record=args.record,
    )
    for name in ("controller", "sim"):
        part = summary.get(name)
        if part:
            shown = ", ".join(f"{k} {_short(v)}" for k, v in part.items())
            say(args.quiet, f"{name}: {shown}")
    write_json(args.json, summary, args.quiet)
    failure = summary.get("sim", {}).get("failure")
    if failure:
        raise DivergedError(f"the simulated arm stopped: {failure}")
    return 0
