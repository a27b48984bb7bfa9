"""The options several commands share, each group declared once.

Every function adds a group of arguments to a command's parser. Nothing here imports the
numerics: building the parser (and so ``--help``) loads no kernel, no Pinocchio and no
plotting library.
"""

from __future__ import annotations

import argparse
from typing import Any

__all__ = [
    "DEFAULT_PREVIEW_HORIZON",
    "EXAMPLES_HEADING",
    "LIBRARY_FEEDFORWARD",
    "TRAJECTORY_CHOICES",
    "HelpFormatter",
    "add_cluster_options",
    "add_description_options",
    "add_motion_options",
    "add_output_options",
    "add_scheme_options",
    "add_solver_options",
    "add_summary_options",
    "add_weights_option",
    "examples",
    "preview_horizon",
    "q0_list",
]

DEFAULT_PREVIEW_HORIZON = 100
"""Preview horizon [samples] used with ``--riccati preview`` when --horizon is not given."""
TRAJECTORY_CHOICES = ("circle", "line", "figure8", "sine", "point")
"""The standard trajectories (``cartesian_lq.defaults.TRAJECTORIES``, not imported here:
``--help`` should not load the numerics)."""
LIBRARY_FEEDFORWARD = "library"
"""``feedforward=`` of :func:`add_scheme_options` for the library's default reference model
(``--feedforward`` then defaults to None: :func:`cartesian_lq.apps.settings.default_feedforward`
of the scheme)."""


EXAMPLES_HEADING = "examples:"
"""The first line of every command's epilog."""


class HelpFormatter(argparse.HelpFormatter):
    """argparse's help, with the indented lines of a description or epilog kept as written.

    Prose is wrapped to the terminal as usual; a line that starts with two spaces (an
    example command) keeps its place and spacing.
    """

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        out: list[str] = []
        prose: list[str] = []
        for line in [*text.splitlines(), ""]:
            if line.strip() and not line.startswith("  "):
                prose.append(line)
                continue
            if prose:  # the paragraph before this line, wrapped
                out.append(super()._fill_text(" ".join(prose), width, indent))
                prose = []
            out.append(indent + line if line.strip() else "")
        return "\n".join(out[:-1])


def examples(*commands: tuple[str, str]) -> str:
    """A command's epilog: :data:`EXAMPLES_HEADING`, then each command below its comment.

    Args:
        commands: pairs of a command line as a user types it and what it does.

    Returns:
        The epilog: for each example a ``# comment`` line and the command's line.
    """
    lines = [line for command, comment in commands for line in (f"  # {comment}", f"  {command}")]
    return "\n".join([EXAMPLES_HEADING, *lines])


def preview_horizon(riccati: str, horizon: int | None) -> int | None:
    """``--horizon`` as given, or :data:`DEFAULT_PREVIEW_HORIZON` for a preview without one.

    Args:
        riccati: the ``--riccati`` choice.
        horizon: the ``--horizon`` given [samples], or None.

    Returns:
        The horizon to pass to the run [samples], or None.
    """
    if riccati == "preview" and horizon is None:
        return DEFAULT_PREVIEW_HORIZON
    return horizon


def q0_list(text: str) -> list[float]:
    """The ``--q0`` argument: comma-separated joint positions [rad].

    Args:
        text: the argument as typed.

    Returns:
        The positions [rad].
    """
    try:
        return [float(part) for part in text.split(",") if part.strip()]
    except ValueError as error:
        raise argparse.ArgumentTypeError(
            f"--q0 must be comma-separated numbers [rad], got {text!r}"
        ) from error


def add_description_options(parser: argparse.ArgumentParser, tip: str, base: str | None) -> None:
    """How to read the arm's description: ``--tip`` and, unless ``base`` is None, ``--base``.

    Args:
        parser: the command's parser.
        tip: help of ``--tip`` (the tracked link).
        base: help of ``--base`` (the base link); None: no ``--base``.
    """
    parser.add_argument("--tip", default=None, help=tip)
    if base is not None:
        parser.add_argument("--base", default=None, help=base)


def add_file_options(parser: argparse.ArgumentParser) -> None:
    """How to read a xacro or ROS description: ``--xacro-arg`` and ``--package-dir``.

    For the commands that load the arm themselves (``track``, ``inspect``);
    :func:`description_keywords` turns them into :func:`cartesian_lq.load_arm`'s
    keywords.

    Args:
        parser: the command's parser.
    """
    parser.add_argument(
        "--xacro-arg",
        action="append",
        default=[],
        type=xacro_argument,
        metavar="NAME:=VALUE",
        help="a xacro argument of the description (repeatable)",
    )
    parser.add_argument(
        "--package-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="a folder holding ROS packages for package:// and $(find) (repeatable)",
    )


def xacro_argument(text: str) -> tuple[str, str]:
    """``name:=value`` (the xacro tool's form) as (name, value).

    Args:
        text: the command-line word.

    Raises:
        argparse.ArgumentTypeError: no ``:=`` or an empty name.
    """
    name, separator, value = text.partition(":=")
    if not separator or not name.strip():
        raise argparse.ArgumentTypeError(f"--xacro-arg must be NAME:=VALUE, got {text!r}")
    return name.strip(), value


def description_keywords(args: argparse.Namespace) -> dict[str, Any]:
    """``package_dirs`` and ``xacro_args`` of :func:`cartesian_lq.load_arm` from the flags.

    Args:
        args: the parsed command line (of a parser with :func:`add_description_options`).
    """
    return {
        "package_dirs": list(getattr(args, "package_dir", []) or []) or None,
        "xacro_args": dict(getattr(args, "xacro_arg", []) or []) or None,
    }


def add_motion_options(
    parser: argparse.ArgumentParser,
    *,
    around: str,
    size: float | None,
    size_help: str,
    period: float | None,
    duration: float,
    duration_help: str,
) -> None:
    """``--trajectory``, ``--size`` [m], ``--period`` [s], ``--duration`` [s].

    Args:
        parser: the command's parser.
        around: what the trajectory is around, appended to its help ("" for nothing).
        size: default of ``--size`` [m]; None: the command derives it.
        size_help: the default as the help states it.
        period: default of ``--period`` [s]; None: the command derives it.
        duration: default of ``--duration`` [s].
        duration_help: help of ``--duration``.
    """
    parser.add_argument(
        "--trajectory",
        choices=TRAJECTORY_CHOICES,
        default="circle",
        help=f"trajectory{around} (default circle)",
    )
    parser.add_argument("--size", type=float, default=size, help=f"size [m] (default {size_help})")
    parser.add_argument("--period", type=float, default=period, help="period [s] (default 2)")
    parser.add_argument("--duration", type=float, default=duration, help=duration_help)


def add_summary_options(parser: argparse.ArgumentParser, quiet: str) -> None:
    """``--json FILE`` (the summary) and ``--quiet``.

    Args:
        parser: the command's parser.
        quiet: help of ``--quiet``.
    """
    parser.add_argument("--json", default=None, metavar="FILE", help="write the summary here")
    parser.add_argument("--quiet", action="store_true", help=quiet)


def add_output_options(parser: argparse.ArgumentParser, out: str) -> None:
    """``--out DIR`` (the figures), ``--json FILE`` and ``--quiet``.

    Args:
        parser: the command's parser.
        out: default folder of the figures.
    """
    parser.add_argument("--out", default=out, help=f"folder for the figures (default {out})")
    add_summary_options(parser, quiet="no progress bar and no printed output")


def add_scheme_options(
    parser: argparse.ArgumentParser, *, node: bool, feedforward: str | None = None
) -> None:
    """The controller's sample time and Riccati scheme (and, given, its reference model).

    Args:
        parser: the command's parser.
        node: options of the ROS node, every default None (the node's parameter keeps its
            own default); else the library's defaults, shown in the help.
        feedforward: default of ``--feedforward`` (:data:`LIBRARY_FEEDFORWARD`: the
            library's); None: no ``--feedforward``.
    """

    def default(value: object) -> object:
        return None if node else value

    parser.add_argument(
        "--dt",
        type=float,
        default=default(1e-3),
        help="control period [s] (default 0.004)" if node else "sample time [s] (default 1e-3)",
    )
    parser.add_argument(
        "--riccati",
        choices=("warm", "exact", "preview"),
        default=default("warm"),
        help=None
        if node
        else "warm passes from the previous sample (the paper), the exact stationary "
        "solution, or a preview of the reference window (default warm)",
    )
    parser.add_argument(
        "--iterations",
        type=int,
        default=default(2),
        help="warm passes per sample" if node else "warm Riccati passes per sample (default 2)",
    )
    if feedforward is not None:
        library = feedforward == LIBRARY_FEEDFORWARD
        parser.add_argument(
            "--feedforward",
            choices=("paper", "moving", "accelerating"),
            default=None if library else feedforward,
            help="reference model: eq. 8-14 as printed, a moving reference, or one with the "
            "task's acceleration (default "
            + ("accelerating; moving with --riccati preview" if library else feedforward)
            + ")",
        )
    parser.add_argument(
        "--horizon",
        type=int,
        default=None,
        help="preview horizon [samples]"
        if node
        else f"preview horizon [samples] (riccati preview only; default {DEFAULT_PREVIEW_HORIZON})",
    )


def add_solver_options(parser: argparse.ArgumentParser, feedforward: str) -> None:
    """:func:`add_scheme_options` of a simulated run, and ``--preview-sweep``.

    Args:
        parser: the command's parser.
        feedforward: default of ``--feedforward`` (see :func:`add_scheme_options`).
    """
    add_scheme_options(parser, node=False, feedforward=feedforward)
    parser.add_argument(
        "--preview-sweep",
        choices=("costate", "riccati"),
        default=None,
        help="riccati preview only: sweep the costate h alone with the stationary R "
        "(track's default) or the paper's finite-horizon Riccati sweep from R(N) = 0 "
        "(paper's default)",
    )


def add_weights_option(parser: argparse.ArgumentParser, default: str | None) -> None:
    """``--weights tuned|bryson``.

    Args:
        parser: the command's parser.
        default: the default choice; None: the run's own.
    """
    parser.add_argument(
        "--weights",
        choices=("tuned", "bryson"),
        default=default,
        help="torque weight tuned to the run (cartesian_lq.tuning), or the Bryson defaults"
        + ("" if default is None else f" (default {default})"),
    )


def add_cluster_options(parser: argparse.ArgumentParser, out: str) -> None:
    """The sweep file, ``--workers``, ``--scheduler``, ``--out`` and ``--quiet``.

    Args:
        parser: the command's parser.
        out: default output folder.
    """
    parser.add_argument("config", help="the sweep's TOML or YAML file (cartesian_lq.sweep.config)")
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help="local worker processes (default: every core); without --scheduler",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="a Dask scheduler (e.g. tcp://host:8786): run there instead of locally",
    )
    parser.add_argument("--out", default=out, help=f"output folder (default {out})")
    parser.add_argument(
        "--quiet", action="store_true", help="no progress bar and no printed output"
    )
