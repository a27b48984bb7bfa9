"""``cartesian-lq inspect FILE``: the chain the library would use, and what is missing."""

from __future__ import annotations

import argparse
import json

from ._options import add_description_options, description_keywords

__all__ = ["register", "run"]


def register(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``inspect`` to the command line.

    Args:
        commands: the subcommands of ``cartesian-lq``.
    """
    parser = commands.add_parser(
        "inspect", help="show the chain a description gives: base, tip, joints, what is missing"
    )
    parser.add_argument("source", help="a catalog name or a URDF, xacro or MJCF file")
    add_description_options(parser, "tip link (default: the tip rule's)", "base link")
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
