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
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numba.core import event

from ..catalog import load_arm
from ..controller import CartesianLQController, Preview, Warm
from ..defaults import default_coordinates, default_extra, default_weights, make_trajectory
from ..simulation import Plant, simulate

__all__ = ["COMPILE_ESTIMATE_S", "CompileReport", "compile_kernels"]

COMPILE_ESTIMATE_S = 60.0
"""What the commands announce for a cold compile [s]; the measured cold and warm times
are in ``benchmarks/results/step.json`` (``compile``, from ``benchmarks/bench_step.py``)."""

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
