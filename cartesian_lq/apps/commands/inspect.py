"""``cartesian-lq inspect FILE``: the chain the library would use, and what is missing."""

from __future__ import annotations

import argparse
import json

from ._options import (
    HelpFormatter,
    add_description_options,
    add_file_options,
    description_keywords,
    examples,
)

__all__ = ["register", "run"]


def register(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``inspect`` to the command line.

    Args:
        commands: the subcommands of ``cartesian-lq``.
    """
    parser = commands.add_parser(
        "inspect",
        help="show the chain a description gives: base, tip, joints, what is missing",
        description=(
            "Show the chain the library would use from a URDF, xacro or MJCF file (or a "
            "catalog arm): the base, the tip and why, each arm joint's range, speed and "
            "effort limits, rotor inertia and damping, the locked joints, what is missing "
            "and what follows from it, and the arms to choose from where the tip is open. "
            "Exit 0 for a usable arm, 2 with the reason otherwise."
        ),
        epilog=examples(
            ("cartesian-lq inspect robot.urdf", "what the library reads of a URDF"),
            ("cartesian-lq inspect panda.xml --json", "an MJCF file, as JSON for tools"),
            (
                "cartesian-lq inspect ur.urdf.xacro --xacro-arg ur_type:=ur5e "
                "--package-dir ~/ws/src",
                "a xacro file with an argument and its packages' folder",
            ),
        ),
        formatter_class=HelpFormatter,
    )
    parser.add_argument("source", help="a catalog name or a URDF, xacro or MJCF file")
    add_description_options(parser, "tip link (default: the tip rule's)", "base link")
    add_file_options(parser)
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Print the report of :func:`cartesian_lq.catalog.inspect_description`.

    Args:
        args: the parsed command line.

    Returns:
        0 for a usable arm, 2 otherwise (the reason printed).
    """
    from ...catalog import inspect_description

    report = inspect_description(
        args.source, tip=args.tip, base=args.base, **description_keywords(args)
    )
    if args.json:
        print(json.dumps(report.to_dict(), indent=2))
    else:
        print("\n".join(report.lines()))
    return 0 if report.usable else 2
