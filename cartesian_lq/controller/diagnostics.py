"""What a step did: :class:`StepDiagnostics`, and its lazily sliced form for the compiled path."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import lq

if TYPE_CHECKING:
    from .state import ServoState

LinearModel = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""(Φ, Γ, Qbar, P, R) of one step."""


@dataclass
class StepDiagnostics:
    """What the last :meth:`CartesianLQController.step` did.

    Everything here belongs to the caller: no later step writes into it.

    Attributes:
        passes: Riccati passes done in this step (warm: ``iterations``; exact: 0 or
            the fallback passes; preview: the horizon, plus the terminal's passes).
        saturated: per joint, whether the command was clipped, shape (nv,).
        chart: orientation chart in use (``"zyz"`` or ``"rpy"``; ``"zyz"`` without
            orientation).
        chart_switched: whether the chart changed in this step.
        fallback: why the step did something other than asked, else None: e.g. the
            exact solve failed at a singular configuration and warm passes were used,
            the warm passes failed and the previous R, h were kept, or a preview
            sample lay exactly on a chart singularity.
        error: Δx1A, the coordinate error, shape (m,) [m, rad].
        correction: u of eq. (5), shape (nv,) [N m].
        limited: per joint the bits of the limits active at the command
            (:data:`cartesian_lq.limits.TORQUE`, ``SPEED``, ``POSITION``), shape (nv,)
            uint8; with ``limits="torque"`` the torque bit is the clipping.
        _model: the step's linear model (Φ, Γ, Qbar, P, R), or a callable that builds
            it on first access; read it through :meth:`linear_model`.
    """

    passes: int
    saturated: np.ndarray
    chart: str
    chart_switched: bool
    fallback: str | None
    error: np.ndarray
    correction: np.ndarray
    limited: np.ndarray
    _model: Callable[[], LinearModel] | LinearModel = field(repr=False)

    def linear_model(self) -> LinearModel:
        """(Φ, Γ, Qbar, P, R) of this step, built on access (the compiled step never forms Φ, Γ).

        Shapes (nx, nx), (nx, nv), (nx, nx), (nv, nv), (nx, nx).
        """
        if not isinstance(self._model, tuple):
            self._model = self._model()
        return self._model

    # The matrices one by one (for tests and debugging).
    _Phi = property(lambda self: self.linear_model()[0])
    _Gamma = property(lambda self: self.linear_model()[1])
    _Qbar = property(lambda self: self.linear_model()[2])
    _P = property(lambda self: self.linear_model()[3])
    _R = property(lambda self: self.linear_model()[4])

    @property
    def riccati_residual(self) -> float:
        """‖R − pass(R)‖_F / ‖R‖_F of the R used in this step (computed on access)."""
        Phi, Gamma, Qbar, P, R = self.linear_model()
        return lq.riccati_residual(R, Phi, Gamma, Qbar, P, validate=False)

    @property
    def spectral_radius(self) -> float:
        """Spectral radius of Φ − ΓK of this step's linear model (computed on access)."""
        Phi, Gamma, _Qbar, P, R = self.linear_model()
        K = lq.lq_gain(R, Phi, Gamma, P, validate=False)
        return lq.closed_loop_spectral_radius(Phi, Gamma, K, validate=False)


StepResult = tuple[np.ndarray, "ServoState", StepDiagnostics]
"""What an implementation of the step returns: (u_a (nv,), the new state, diagnostics)."""


class CompiledDiagnostics(StepDiagnostics):
    """:class:`StepDiagnostics` of a compiled step: arrays sliced from its output block.

    Args:
        sizes: (m, nv, passes).
        chart: the chart of the step.
        block: the step's output block (the caller's: never written again).
        model: (build, M, R): ``build(J_A, M, R)`` forms the linear model on access.
        limited: per joint the bits of the limits active at the command, shape (nv,)
            uint8, or None: the clipping flags of the block (the torque bit).
    """

    chart_switched: bool = False
    fallback: str | None = None

    def __init__(
        self,
        sizes: tuple[int, int, int],
        chart: str,
        block: np.ndarray,
        model: tuple,
        limited: np.ndarray | None = None,
    ) -> None:
        self._sizes = sizes
        self.chart = chart
        self._out = block
        self._model = model  # (build, M, R): built by linear_model()
        self._limited = limited

    @property
    def limited(self) -> np.ndarray:  # type: ignore[override]
        """Per joint the bits of the active limits, (nv,) uint8 (the clipping if none given)."""
        if self._limited is None:
            self._limited = self.saturated.astype(np.uint8)  # TORQUE == 1
        return self._limited

    @property
    def passes(self) -> int:  # type: ignore[override]
        """Riccati passes done in this step."""
        return self._sizes[2]

    @property
    def saturated(self) -> np.ndarray:  # type: ignore[override]
        """Per joint, whether the command was clipped, shape (nv,)."""
        m, nv, _ = self._sizes
        return self._out[2 * nv + m : 3 * nv + m] != 0.0

    @property
    def error(self) -> np.ndarray:  # type: ignore[override]
        """Δx1A, shape (m,) [m, rad]."""
        m, nv, _ = self._sizes
        return self._out[2 * nv : 2 * nv + m]

    @property
    def correction(self) -> np.ndarray:  # type: ignore[override]
        """U of eq. (5), shape (nv,) [N m]."""
        nv = self._sizes[1]
        return self._out[nv : 2 * nv]

    def linear_model(self) -> LinearModel:
        """(Φ, Γ, Qbar, P, R) of this step (see :meth:`StepDiagnostics.linear_model`)."""
        model: Any = self._model
        if len(model) == 3:
            build, M, R = model
            m, nv, _ = self._sizes
            J_A = self._out[3 * nv + m : 3 * nv + m + m * nv].reshape(m, nv)
            self._model = build(J_A, M, R)
        return self._model  # type: ignore[return-value]
