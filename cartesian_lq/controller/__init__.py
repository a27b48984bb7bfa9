"""The servo step: :class:`CartesianLQController`, its typed settings and its diagnostics.

Modules:

* :mod:`~cartesian_lq.controller.cartesian`: the controller (construction, validation,
  :meth:`~CartesianLQController.step`) and its :class:`ControllerOptions`;
* :mod:`~cartesian_lq.controller.schemes`: the Riccati schemes :class:`Warm`,
  :class:`Exact`, :class:`Preview` (frozen, typed);
* :mod:`~cartesian_lq.controller.models`: the reference models :class:`Paper`,
  :class:`Moving`, :class:`Accelerating` (frozen, typed);
* :mod:`~cartesian_lq.controller.state`: the frozen configuration and the
  :class:`ServoState` (R, h, chart) both implementations share;
* :mod:`~cartesian_lq.controller.numpy_step`, :mod:`~cartesian_lq.controller.compiled_step`:
  the numpy (the oracle) and the compiled implementation of one step, each taking the
  state and the inputs and returning the command, the new state and the diagnostics;
* :mod:`~cartesian_lq.controller.inputs`, :mod:`~cartesian_lq.controller.diagnostics`:
  reference parsing; what a step did;
* :mod:`~cartesian_lq.controller.threads`: :func:`servo_threads`.
"""

from .._compiled.dense import SlowKernelWarning
from ..limits import Limits
from .cartesian import IMPLEMENTATIONS, CartesianLQController, ControllerOptions
from .diagnostics import StepDiagnostics
from .models import (
    ACCELERATION_ESTIMATES,
    Accelerating,
    AccelerationEstimate,
    Moving,
    Paper,
    ReferenceModel,
    default_model,
)
from .schemes import Exact, Preview, RiccatiScheme, SchemeError, Warm
from .state import ServoState
from .threads import servo_threads

__all__ = [
    "ACCELERATION_ESTIMATES",
    "IMPLEMENTATIONS",
    "Accelerating",
    "AccelerationEstimate",
    "CartesianLQController",
    "ControllerOptions",
    "Exact",
    "Limits",
    "Moving",
    "Paper",
    "Preview",
    "ReferenceModel",
    "RiccatiScheme",
    "SchemeError",
    "ServoState",
    "SlowKernelWarning",
    "StepDiagnostics",
    "Warm",
    "default_model",
    "servo_threads",
]
