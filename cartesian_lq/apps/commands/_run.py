"""What the commands' run functions share: printing, progress bars, kernels, the summary.

Nothing here imports the numerics at import time; each helper imports what it needs when
it runs.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path

__all__ = [
    "EXIT_DIVERGED",
    "EXIT_NOT_MET",
    "PROG",
    "PROGRESS_DELAY",
    "check_times",
    "jsonable",
    "prepare_kernels",
    "print_error",
    "progress_callback",
    "say",
    "write_json",
]

PROG = "cartesian-lq"
PROGRESS_DELAY = 2.0
"""A progress bar is shown once a run has taken this long [s]."""
EXIT_DIVERGED = 3
"""Exit code of a command one of whose simulated runs diverged or became non-finite."""
EXIT_NOT_MET = 4
"""Exit code of ``tune`` when no trial met the accuracy target."""


def print_error(message: object) -> None:
    """Print ``cartesian-lq: error: MESSAGE`` on stderr, the message on one line.

    Args:
        message: what went wrong (an exception or a string); its whitespace, newlines
            included, becomes single spaces.
    """
    print(f"{PROG}: error: {' '.join(str(message).split())}", file=sys.stderr, flush=True)


def say(quiet: bool, text: str = "") -> None:
    """Print ``text`` on stdout unless ``quiet``.

    Args:
        quiet: the command's ``--quiet``.
        text: the line(s) to print.
    """
    if not quiet:
        print(text)


def progress_callback(quiet: bool) -> Callable[[int, int], None] | None:
    """A simulate() progress callback drawing a tqdm bar after :data:`PROGRESS_DELAY`.

    Args:
        quiet: the command's ``--quiet`` (then no bar: None).

    Returns:
        ``update(k, total)``, called after sample ``k`` of ``total``; None when quiet.
    """
    if quiet:
        return None
    from tqdm.auto import tqdm

    state: dict[str, object] = {}

    def update(k: int, total: int) -> None:
        bar = state.get("bar")
        if bar is None:
            bar = state["bar"] = tqdm(
                total=total, unit="step", leave=False, delay=PROGRESS_DELAY, file=sys.stderr
            )
        bar.update(1)  # type: ignore[attr-defined]
        if k + 1 == total:
            bar.close()  # type: ignore[attr-defined]
            state.pop("bar")

    return update


def prepare_kernels(quiet: bool, friction: bool = True, *, numpy_while_cold: bool = False) -> str:
    """Load the compiled kernels before a run; on a cold cache say what happens instead.

    With a warm cache nothing is printed. With a cold one (a fresh install, a container
    without a kept ``NUMBA_CACHE_DIR``), either the kernels are compiled now, the run
    waiting for it (announced with its expected duration, then its measured one), or,
    with ``numpy_while_cold``, the run steps the numpy implementation at once while a
    detached process compiles them into the cache for the next runs
    (:func:`~cartesian_lq.apps.warmup.start_background_compile`).

    Args:
        quiet: the command's ``--quiet`` (then nothing is said).
        friction: whether the run's plant has viscous friction (its exponential scheme
            is compiled only then).
        numpy_while_cold: on a cold cache, do not wait: step the numpy implementation.

    Returns:
        The controller implementation the run should use: ``"compiled"``, or ``"numpy"``
        (a cold cache with ``numpy_while_cold``).
    """
    from ..warmup import (
        COMPILE_ESTIMATE_S,
        background_compile_running,
        cache_location,
        compile_kernels,
        kernels_cached,
        start_background_compile,
    )

    def tell(text: str) -> None:
        if not quiet:
            print(text, file=sys.stderr, flush=True)

    if numpy_while_cold and not kernels_cached(friction=friction):
        running = background_compile_running()
        if not running:
            start_background_compile(friction=friction)
        compiling = (
            "a background process is compiling them"
            if running
            else "compiling them in a background process"
        )
        tell(
            f"the numba kernels are not compiled yet (cache {cache_location()}): this run "
            "steps the numpy implementation (the same commands to 1e-9, slower per step); "
            f"{compiling} for the next runs (about {COMPILE_ESTIMATE_S:.0f} s; "
            "'cartesian-lq warmup' compiles in the foreground)"
        )
        return "numpy"

    def announce() -> None:
        tell(
            f"compiling the servo and plant kernels (first run only, about "
            f"{COMPILE_ESTIMATE_S:.0f} s; 'cartesian-lq warmup' does it ahead)..."
        )

    report = compile_kernels(announce, friction=friction)
    if report.cold:
        tell(f"compiled in {report.compile_seconds:.1f} s")
    return "compiled"


def check_times(args: argparse.Namespace) -> None:
    """The run's duration and dt, checked before the kernels are compiled for nothing.

    Args:
        args: the parsed command line, with ``duration`` [s] and ``dt`` [s].
    """
    from ..._checks import positive_float  # numpy: not for --help

    positive_float("duration", args.duration)
    positive_float("dt", args.dt)


def jsonable(value: object) -> object:
    """NaN and infinities become None (JSON has neither); containers recursively.

    Args:
        value: a number, string, container or array.

    Returns:
        ``value`` with every array a list and every non-finite float None.
    """
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if hasattr(value, "tolist"):
        return jsonable(value.tolist())
    return value


def write_json(path: str | None, values: dict[str, object], quiet: bool) -> None:
    """Write the summary to ``path`` (nothing when None) and say where.

    Args:
        path: the command's ``--json FILE``, or None.
        values: the summary.
        quiet: the command's ``--quiet``.
    """
    if path is None:
        return
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps(jsonable(values), indent=2) + "\n")
    say(quiet, f"summary written to {target}")
