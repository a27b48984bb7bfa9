"""The servo step: :class:`CartesianLQController`, its Riccati schemes and its diagnostics.

Modules:

* :mod:`~cartesian_lq.controller.cartesian`: the controller (construction, validation,
  :meth:`~CartesianLQController.step`);
* :mod:`~cartesian_lq.controller.schemes`: :class:`Warm`, :class:`Exact`,
  :class:`Preview` (frozen, typed);
* :mod:`~cartesian_lq.controller.state`: the frozen configuration and the
  :class:`ServoState` (R, h, chart) both implementations share;
* :mod:`~cartesian_lq.controller.reference_step`, :mod:`~cartesian_lq.controller.fast_step`:
  the numpy and the compiled implementation of one step, each taking the state and the
  inputs and returning the command, the new state and the diagnostics;
* :mod:`~cartesian_lq.controller.inputs`, :mod:`~cartesian_lq.controller.diagnostics`:
  reference parsing; what a step did;
* :mod:`~cartesian_lq.controller.threads`: :func:`servo_threads`.
"""

from .._kernels import SlowKernelWarning
from .cartesian import (
    ACCELERATION_ESTIMATES,
    COSTATE_MODES,
    DEFAULT_FEEDFORWARD,
    FEEDFORWARD_MODES,
    IMPLEMENTATIONS,
    PREVIEW_TERMINALS,
    RICCATI_MODES,
    AccelerationEstimate,
    CartesianLQController,
    default_feedforward,
)
from .diagnostics import StepDiagnostics
from .schemes import Exact, Preview, RiccatiScheme, SchemeError, Warm, scheme_from_options
from .state import ServoState
from .threads import servo_threads

__all__ = [
    "ACCELERATION_ESTIMATES",
    "COSTATE_MODES",
    "DEFAULT_FEEDFORWARD",
    "FEEDFORWARD_MODES",
    "IMPLEMENTATIONS",
    "PREVIEW_TERMINALS",
    "RICCATI_MODES",
    "AccelerationEstimate",
    "CartesianLQController",
    "Exact",
    "Preview",
    "RiccatiScheme",
    "SchemeError",
    "ServoState",
    "SlowKernelWarning",
    "StepDiagnostics",
    "Warm",
    "default_feedforward",
    "scheme_from_options",
    "servo_threads",
]
