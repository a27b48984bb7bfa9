"""``cartesian-lq robots``: the catalog's arms, their degrees of freedom, tips and files."""

from __future__ import annotations

import argparse

from ...errors import CartesianLQError
from ._options import HelpFormatter, examples

__all__ = ["register", "run"]


def register(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``robots`` to the command line.

    Args:
        commands: the subcommands of ``cartesian-lq``.
    """
    parser = commands.add_parser(
        "robots",
        help="list the catalog's arms",
        description="List the catalog's arms: name, degrees of freedom, tip link and source file.",
        epilog=examples(("cartesian-lq robots", "every arm 'track' knows by name")),
        formatter_class=HelpFormatter,
    )
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Print one row per catalog arm: name, DoF, tip and source file.

    Args:
        args: the parsed command line.

    Returns:
        The exit code (0).
    """
    from ...catalog import CATALOG, load_arm

    rows = [("name", "DoF", "tip", "source file")]
    for name, entry in CATALOG.items():
        try:
            dof = str(load_arm(name).nv)
            source = str(entry.urdf())
        except CartesianLQError as error:  # e.g. example-robot-data not installed
            dof, source = "?", f"unavailable: {error}"
        rows.append((name, dof, entry.tip, source))
    widths = [max(len(row[i]) for row in rows) for i in range(3)]
    for index, row in enumerate(rows):
        print("  ".join([*(row[i].ljust(widths[i]) for i in range(3)), row[3]]))
        if index == 0:
            print("  ".join("-" * w for w in [*widths, len(row[3])]))
    return 0
