"""``cartesian-lq warmup``: compile the numba kernels into the cache now (an image, a CI job)."""

from __future__ import annotations

import argparse

from ._options import HelpFormatter, examples

__all__ = ["register", "run"]


def register(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``warmup`` to the command line.

    Args:
        commands: the subcommands of ``cartesian-lq``.
    """
    parser = commands.add_parser(
        "warmup",
        help="compile the numba kernels into the cache (prepare an image or a CI cache)",
        description="Compile the servo and plant kernels into numba's cache, in the "
        "foreground, so that later runs start at once. The cache is NUMBA_CACHE_DIR when "
        "set, else the package's __pycache__ folders: in a container or a CI job, set "
        "NUMBA_CACHE_DIR to a folder that is kept and run this once.",
        epilog=examples(
            ("cartesian-lq warmup", "compile what is not cached yet, say where and how long"),
            ("NUMBA_CACHE_DIR=/opt/numba cartesian-lq warmup", "fill a cache an image keeps"),
            ("cartesian-lq warmup --check", "exit 1 if a run would compile (nothing compiled)"),
        ),
        formatter_class=HelpFormatter,
    )
    parser.add_argument(
        "--check",
        action="store_true",
        help="only report whether the cache holds every kernel (exit 0) or not (exit 1)",
    )
    parser.add_argument(
        "--no-friction",
        dest="friction",
        action="store_false",
        help="skip the plant's exponential scheme (used only by arms with viscous friction)",
    )
    parser.add_argument("--quiet", action="store_true", help="print nothing")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Compile (or, with ``--check``, probe) the kernels and say where they are cached.

    Args:
        args: the parsed command line.

    Returns:
        The exit code: 0, or 1 when ``--check`` finds a kernel not cached.
    """
    from ..warmup import cache_location, compile_kernels, kernels_cached
    from ._run import say

    location = cache_location()
    if args.check:
        cached = kernels_cached(friction=args.friction)
        say(args.quiet, f"numba cache {location}: " + ("ready" if cached else "not ready"))
        return 0 if cached else 1

    def announce() -> None:
        say(args.quiet, f"compiling the servo and plant kernels into {location}...")

    report = compile_kernels(announce, friction=args.friction)
    if report.cold:
        say(
            args.quiet,
            f"compiled {len(report.compiled)} kernels in {report.compile_seconds:.1f} s; "
            "later runs load them from the cache",
        )
    else:
        say(args.quiet, f"numba cache {location}: every kernel is cached already")
    return 0
