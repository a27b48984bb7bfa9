"""The ``cartesian-lq`` command: robots, paper, track, compare, sweep, tune, ros and franka.

Exit codes: 0 on success, 2 on a user mistake (bad argument, unknown arm or frame, any
:class:`~cartesian_lq.errors.CartesianLQError`) with a one-line message on stderr and no
traceback, 3 when a simulated run diverged or became non-finite (one line on stderr, no
summary printed: it would show errors of a run that did not happen; ``--json`` still
writes it, with those errors null), 1 when a part of the library the command needs is
missing (or a library of the optional extra it needs: ``sweep`` and ``tune`` need the
``sweep`` extra, ``ros`` the ``ros2`` extra, ``franka`` the ``franka`` extra), 4 when
``tune`` did not meet its target, 130 on Ctrl-C. ``franka`` (a run on a real arm) exits
3 when the run did not complete (a robot error, a lost connection: the arm was stopped)
and 130 when Ctrl-C stopped it (the arm was stopped cleanly first).
Warnings print as one line each, ``cartesian-lq: warning: MESSAGE`` (never the source
file, line number and line of code that warned), errors as one line,
``cartesian-lq: error: MESSAGE``.
A progress bar (tqdm) appears for runs that take more than a couple of seconds;
``--quiet`` turns it, the warnings and everything else but errors off. ``paper``, ``track`` and
``compare`` compile the numba kernels before their work starts
(:func:`~cartesian_lq.apps.warmup.compile_kernels`); when the cache is cold (the first
run after an install) they say so on stderr, and how long it took.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence
from typing import TextIO

from ..errors import CartesianLQError, DivergedError
from .commands import COMMANDS
from .commands._options import HelpFormatter, examples
from .commands._run import EXIT_DIVERGED, PROG, print_error
from .commands.ros import split_ros_args

__all__ = ["EXIT_DIVERGED", "build_parser", "main", "show_warning"]

EXIT_USER_ERROR = 2
"""Exit code of a user mistake: a bad argument or any CartesianLQError."""
EXIT_MISSING = 1
"""Exit code of a command that needs a module that is not installed."""
EXIT_INTERRUPTED = 130
"""Exit code on Ctrl-C."""
EXTRA_MODULES = {"pyarrow": "sweep", "distributed": "sweep", "optuna": "sweep", "yaml": "sweep"}
"""Third-party modules of the optional extras, by the extra that installs them."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``cartesian-lq``: every command module's parser under it.

    Returns:
        The parser; each command's namespace carries its ``handler``.
    """
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Cartesian LQ trajectory tracking for URDF arms (Pinocchio).",
        epilog=examples(
            ("cartesian-lq robots", "the arms known by name"),
            ("cartesian-lq track ur5", "the UR5 tracks a circle: figures and a summary"),
            ("cartesian-lq paper", "the paper's experiment and its claims"),
            ("cartesian-lq track --help", "a command's options and examples"),
        ),
        formatter_class=HelpFormatter,
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.register(commands)
    return parser


def show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """Print a warning as ``cartesian-lq: warning: ...``, one line, on stderr.

    The replacement of :func:`warnings.showwarning` while a command runs: the user reads
    what is wrong, not the library's source file, line number and line of code. A
    warning of another library keeps its category's name in front of the message.
    A progress bar on the terminal is cleared for the line and drawn again below it.

    Args:
        message: the warning.
        category: its class.
        filename: the source file that warned (not shown).
        lineno: the line that warned (not shown).
        file: where to print (default stderr).
        line: the source line (not shown).
    """
    text = " ".join(str(message).split())
    if not category.__module__.startswith("cartesian_lq"):
        text = f"{category.__name__}: {text}"
    text = f"{PROG}: warning: {text}"
    stream = sys.stderr if file is None else file
    if "tqdm" in sys.modules:  # a bar may be on the terminal
        from tqdm import tqdm

        tqdm.write(text, file=stream)
    else:
        print(text, file=stream, flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``cartesian-lq`` with ``argv`` (default ``sys.argv[1:]``); return the exit code.

    Args:
        argv: the command line's arguments, without the program name.

    Returns:
        The exit code (see the module's documentation).
    """
    parser = build_parser()
    argv, ros_args = split_ros_args(sys.argv[1:] if argv is None else argv)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:  # argparse has printed its usage line and error
        return int(exit_.code or 0)
    args.ros_args = ros_args
    with warnings.catch_warnings():  # restores the filters and showwarning on return
        if getattr(args, "quiet", False):  # errors only
            warnings.simplefilter("ignore")
        warnings.showwarning = show_warning
        return _run_command(args)


def _run_command(args: argparse.Namespace) -> int:
    """Run the parsed command; every failure the user can act on is one line on stderr."""
    try:
        return int(args.handler(args))
    except DivergedError as error:
        print_error(error)
        return EXIT_DIVERGED
    except CartesianLQError as error:
        print_error(error)
        return EXIT_USER_ERROR
    except ModuleNotFoundError as error:
        name = error.name or ""
        extra = EXTRA_MODULES.get(name.partition(".")[0])
        if extra is not None:
            print_error(
                f"'{args.command}' needs {name}, not installed "
                f"(pip install 'cartesian-lq[{extra}]')"
            )
            return EXIT_MISSING
        if not name.startswith("cartesian_lq."):
            raise
        print_error(f"'{args.command}' needs {error.name}, not installed")
        return EXIT_MISSING
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
