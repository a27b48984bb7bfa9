"""The reused buffers of the allocation-free step (``servo_buffers=True``).

Two :class:`ServoBank` objects, used in turn: each holds an output block, a mass
matrix, the command (a view of its block), a :class:`ServoState` whose R, h (and the
accelerating model's slope and previous sample) are views of its block, and a
:class:`ServoDiagnostics` reading its block, all made once. A step writes the bank
that does not hold the state it starts from, so the kernel never writes the block it
reads; what a step returns (command, state, diagnostics) is then rewritten by the step
after the next one.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .diagnostics import CompiledDiagnostics
from .state import ServoState


class ServoDiagnostics(CompiledDiagnostics):
    """:class:`CompiledDiagnostics` made once per bank and refilled by every step it serves.

    ``error`` and ``correction`` are views of the bank's block made once (reading them
    makes nothing); ``saturated``, ``limited`` and :meth:`linear_model` are formed on
    access, as in :class:`CompiledDiagnostics`.

    Args:
        sizes: (m, nv, passes).
        block: the bank's output block.
        model: (build, M, block) as :class:`CompiledDiagnostics` takes it.
    """

    def __init__(self, sizes: tuple[int, int, int], block: np.ndarray, model: tuple) -> None:
        super().__init__(sizes, "zyz", block, model, None)
        self._error = super().error  # the views CompiledDiagnostics reads, made once
        self._correction = super().correction
        self._model_of_block = model
        self.chart_switched = False  # every attribute a step sets exists from here on
        self.fallback = None

    def refill(self, chart: str, limited: np.ndarray | None) -> ServoDiagnostics:
        """This object as the diagnostics of the step just written into the bank.

        Args:
            chart: the orientation chart of that step (``"zyz"`` or ``"rpy"``).
            limited: per joint the bits of the limits active at its command, shape
                (nv,) uint8, or None: the clipping flags of the block.
        """
        self.chart = chart
        self.chart_switched = False
        self.fallback = None
        self._limited = limited
        self._model = self._model_of_block
        return self

    @property
    def error(self) -> np.ndarray:  # type: ignore[override]
        """Δx1A, shape (m,) [m, rad] (a view of the bank's block, made once)."""
        return self._error

    @property
    def correction(self) -> np.ndarray:  # type: ignore[override]
        """U of eq. (5), shape (nv,) [N m] (a view of the bank's block, made once)."""
        return self._correction


class ServoBank:
    """One of the two sets of buffers of the allocation-free step.

    Args:
        block_size: floats of the output block.
        nv: joints.
        at: where R starts in the block (then h).
        nx: the state size (R is nx x nx, h is (nx,)).
        slope_state: the accelerating model's (g start, stop, the samples' history)
            in the block (``CompiledStep.slope_state``), or None.
        sizes: (m, nv, passes) of the diagnostics.
        build_model: the diagnostics' builder of the linear model.
        saturated_at: (start, stop) of the clipped flags in the block
            (``CompiledStep.saturated_at``).
    """

    __slots__ = ("M", "block", "command", "diagnostics", "flags", "state")

    def __init__(
        self,
        block_size: int,
        nv: int,
        at: int,
        nx: int,
        slope_state: tuple | None,
        sizes: tuple[int, int, int],
        build_model: Callable,
        saturated_at: tuple[int, int],
    ) -> None:
        self.block = block = np.zeros(block_size)
        self.M = np.zeros((nv, nv))
        self.command = block[:nv]
        self.flags = block[saturated_at[0] : saturated_at[1]]  # the clipped flags
        slope, history = None, None
        if slope_state is not None:
            g, g_end, history = slope_state
            slope = block[g:g_end]
        self.state = ServoState.of_block("zyz", block, at, nx, slope, history)
        self.diagnostics = ServoDiagnostics(sizes, block, (build_model, self.M, block))

    def state_after(self, chart: str) -> ServoState:
        """The bank's state as the state after the step just written into it.

        R, h and the slope are views of the block made once; the previous samples are
        read from the block again when asked for (whether the one before the last is of
        this chart depends on the block's values).

        Args:
            chart: the orientation chart of that step (``"zyz"`` or ``"rpy"``).
        """
        state = self.state
        state.chart = chart
        state.previous = None  # read from the block (history) again when asked for
        state.before = None
        return state
