"""The first run: compile the compiled kernels before a command's work, and say so.

The servo step and the plant are numba kernels compiled with ``cache=True``: the first
process after an install (or after a change to a kernel's source) compiles them, every
later one loads the machine code from numba's cache. :func:`compile_kernels` runs a
few samples of small closed loops that reach every kernel entry a run uses (the warm
passes, the preview sweep with its stationary terminal cost, the controller's and the
plant's friction models), so that a command's progress bar starts on a warm cache.

Whether numba compiles is read from numba itself, not guessed: a dispatcher that finds
its signature in the cache loads it silently, one that does not broadcasts a
``"numba:compile"`` event (:mod:`numba.core.event`) before compiling. The first such
event calls ``on_compile`` (the command prints what is happening); with a warm cache
there is none and nothing is printed.

Where the machine code is kept: numba's cache, in ``NUMBA_CACHE_DIR`` when that is set,
else in the ``__pycache__`` folders beside the kernels' sources
(:func:`cache_location`). A container or a CI job that should not compile on every run
sets ``NUMBA_CACHE_DIR`` to a folder it keeps (an image layer, a CI cache) and runs
``cartesian-lq warmup`` once to fill it. A command that finds the cache cold need not
wait for the compile: :func:`kernels_cached` says so without compiling anything, and
:func:`start_background_compile` compiles in a separate, detached process (one at a
time per cache: :data:`LOCK_NAME`) while the command steps the numpy implementation.
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numba
import numpy as np
from numba.core import event

from ..catalog import load_arm
from ..controller import CartesianLQController, Preview, Warm
from ..defaults import default_coordinates, default_extra, default_weights, make_trajectory
from ..simulation import Plant, simulate

__all__ = [
    "COMPILE_ESTIMATE_S",
    "LOCK_NAME",
    "CompileReport",
    "background_compile_running",
    "cache_location",
    "compile_kernels",
    "kernels_cached",
    "start_background_compile",
]

COMPILE_ESTIMATE_S = 60.0
"""What the commands announce for a cold compile [s]: the median CPU time of
``cartesian-lq warmup`` on a fresh cache, to 10 s (``benchmarks/results/first_run.json``,
case ``warmup``, from ``benchmarks/bench_first_run.py``); the wall time where a core is
free, longer on a loaded machine."""

_ARM = "four_link_planar"
_SAMPLES = 3
_DT = 1e-3
_DAMPING = 1.0
"""Viscous friction [N m s/rad] of the actuators of the friction run (any nonzero value)."""
_loaded: set[bool] = set()
"""The ``friction`` arguments :func:`compile_kernels` has run with in this process."""


@dataclasses.dataclass(frozen=True)
class CompileReport:
    """What :func:`compile_kernels` did.

    Attributes:
        compiled: the kernels numba compiled (qualified names, in order); empty when
            every kernel came from the cache.
        seconds: wall time of the whole warm-up [s].
        compile_seconds: from the start of the first compilation to the end of the
            warm-up [s]; 0 when nothing was compiled.
    """

    compiled: tuple[str, ...]
    seconds: float
    compile_seconds: float

    @property
    def cold(self) -> bool:
        """Whether numba compiled anything (a cold or stale cache)."""
        return bool(self.compiled)


class _CompileListener(event.Listener):
    """Records the dispatchers that compile; calls ``on_first`` when the first starts."""

    def __init__(self, on_first: Callable[[], None] | None) -> None:
        self.on_first = on_first
        self.names: list[str] = []
        self.started: float | None = None

    def on_start(self, event_: event.Event) -> None:
        if self.started is None:
            self.started = time.perf_counter()
            if self.on_first is not None:
                self.on_first()
        dispatcher = event_.data["dispatcher"]
        self.names.append(getattr(dispatcher, "__qualname__", repr(dispatcher)))

    def on_end(self, event_: event.Event) -> None:
        pass


def _closed_loops(friction: bool) -> None:
    """A few samples of every kernel path: warm, preview + terminal, friction if asked."""
    arm = load_arm(_ARM)
    coordinates = default_coordinates(arm)
    extra = default_extra(arm, coordinates)
    weights = default_weights(arm, coordinates, extra)
    q0 = np.array(arm.q_nominal, dtype=float)
    reference = make_trajectory("circle", arm, q0, coordinates)
    damped = dataclasses.replace(arm.actuators, damping=np.full(arm.nv, _DAMPING))
    runs: list[tuple[dict[str, Any], Plant | None]] = [
        ({"riccati": Warm()}, None),
        ({"riccati": Preview(horizon=4, terminal="stationary")}, None),
    ]
    if friction:  # the controller's friction model and the plant's exponential scheme
        runs.append(({"riccati": Warm(), "actuators": damped}, Plant(arm, actuators=damped)))
    for options, plant in runs:
        controller = CartesianLQController(
            arm, coordinates=coordinates, dt=_DT, weights=weights, extra=extra, **options
        )
        simulate(arm, controller, reference, q0, duration=_SAMPLES * _DT, plant=plant)


class _ColdCache(BaseException):
    """Raised by :class:`_Probe` at numba's first compile: the probe compiles nothing.

    A ``BaseException``, so that no ``except Exception`` on the way (the controller's
    fallbacks) can swallow it.
    """


class _Probe(event.Listener):
    """Stops the warm-up at numba's first compile, before it starts."""

    def on_start(self, event_: event.Event) -> None:
        raise _ColdCache

    def on_end(self, event_: event.Event) -> None:
        pass


def kernels_cached(*, friction: bool = True) -> bool:
    """Whether every kernel a run uses loads from numba's cache; nothing is compiled.

    Runs :func:`compile_kernels`'s closed loops and stops at the first kernel numba
    would compile (its ``"numba:compile"`` event, sent before the compile starts). When
    every kernel loads, they stay loaded: a later :func:`compile_kernels` returns at once.

    Args:
        friction: also the plant's exponential scheme (as in :func:`compile_kernels`).

    Returns:
        True when nothing needs compiling (the kernels are now loaded).
    """
    if friction in _loaded or True in _loaded:
        return True
    try:
        with event.install_listener("numba:compile", _Probe()):
            _closed_loops(friction)
    except _ColdCache:
        return False
    _loaded.add(friction)
    return True


def cache_location() -> Path:
    """The folder of numba's cache of the kernels: ``NUMBA_CACHE_DIR``, else ``__pycache__``.

    Without ``NUMBA_CACHE_DIR`` numba writes beside each kernel's source; this returns
    the servo kernel's (``cartesian_lq/_compiled/__pycache__``). (numba falls back to a
    per-user folder where the package's folder is not writable.)
    """
    if numba.config.CACHE_DIR:
        return Path(numba.config.CACHE_DIR)
    return Path(__file__).resolve().parent.parent / "_compiled" / "__pycache__"


LOCK_NAME = "cartesian_lq-warmup.lock"
"""The file in :func:`cache_location` that a background compile holds (its process id)."""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def background_compile_running() -> bool:
    """Whether a background compile (:func:`start_background_compile`) holds the cache.

    A lock left by a process that no longer runs is removed.
    """
    lock = cache_location() / LOCK_NAME
    try:
        pid = int(lock.read_text().strip() or 0)
    except (OSError, ValueError):
        return False
    if pid and _alive(pid):
        return True
    lock.unlink(missing_ok=True)
    return False


_BACKGROUND = (
    "import sys\n"
    "from cartesian_lq.apps.warmup import _compile_holding_lock\n"
    "_compile_holding_lock(sys.argv[1], sys.argv[2] == 'friction')\n"
)


def start_background_compile(*, friction: bool = True) -> int | None:
    """Compile the kernels in a detached process that outlives this one.

    It runs :func:`compile_kernels` into the same cache (the environment is passed on)
    and removes :data:`LOCK_NAME` when done; its output is discarded. At most one per
    cache: when one is running already, none is started.

    Args:
        friction: also the plant's exponential scheme (as in :func:`compile_kernels`).

    Returns:
        The new process's id; None when one was running already.
    """
    if background_compile_running():
        return None
    folder = cache_location()
    folder.mkdir(parents=True, exist_ok=True)
    lock = folder / LOCK_NAME
    try:
        descriptor = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:  # another command started one just now
        return None
    process = subprocess.Popen(
        [sys.executable, "-c", _BACKGROUND, str(lock), "friction" if friction else "plain"],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # not stopped with this command's terminal
    )
    with os.fdopen(descriptor, "w") as file:
        file.write(str(process.pid))
    process.returncode = 0  # detached on purpose: no "still running" warning at exit
    return process.pid


BACKGROUND_NICENESS = 10
"""How much the background compile lowers its scheduling priority (``os.nice``): the run
that started it keeps a core when the machine has no free one."""


def _compile_holding_lock(lock: str, friction: bool) -> None:
    """The background process: :func:`compile_kernels` at a lower priority, lock removed."""
    try:
        if hasattr(os, "nice"):
            os.nice(BACKGROUND_NICENESS)
        compile_kernels(friction=friction)
    finally:
        Path(lock).unlink(missing_ok=True)


def compile_kernels(
    on_compile: Callable[[], None] | None = None, *, friction: bool = True
) -> CompileReport:
    """Compile the servo and plant kernels now, or load them from numba's cache.

    Once per process and kind: a second call returns at once (the kernels are loaded),
    with an empty report.

    Args:
        on_compile: called once, just before numba starts compiling (not at all when
            every kernel is in the cache): the place to tell the user to wait.
        friction: also the plant's exponential scheme, which only arms with viscous
            friction use (:class:`~cartesian_lq.simulation.Plant`); without it a first
            run on such an arm compiles that scheme when its plant first steps.

    Returns:
        The :class:`CompileReport`.
    """
    if friction in _loaded or True in _loaded:
        return CompileReport((), 0.0, 0.0)
    listener = _CompileListener(on_compile)
    start = time.perf_counter()
    with event.install_listener("numba:compile", listener):
        _closed_loops(friction)
    end = time.perf_counter()
    _loaded.add(friction)
    compile_seconds = 0.0 if listener.started is None else end - listener.started
    return CompileReport(tuple(listener.names), end - start, compile_seconds)
