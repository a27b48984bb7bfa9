"""The compiled servo kernel as the controller calls it (:mod:`cartesian_lq._compiled`).

The code lives in the package :mod:`cartesian_lq._compiled`: the step and its status
bits in :mod:`~cartesian_lq._compiled.servo`, its stages in
:mod:`~cartesian_lq._compiled.stages`, the work array's layout in
:mod:`~cartesian_lq._compiled.layout`, the dense loops shared with the plant in
:mod:`~cartesian_lq._compiled.dense`. This module is the one name the controller's glue
(:mod:`cartesian_lq.controller.fast_step`) calls through (``_kernels.servo_step``), so
that a test can replace the kernel in one place.
"""

from __future__ import annotations

from ._compiled import layout as _layout
from ._compiled.dense import _WITHOUT_RUNTIME, SlowKernelWarning, _runtime_switch
from ._compiled.layout import *  # noqa: F403  (the layout's names: its __all__ is the one list)
from ._compiled.limits import admissible, fast_qp_terms
from ._compiled.servo import (
    CHART_FIXED,
    CHART_SINGULAR,
    CHART_SWITCH,
    COSTATE_SINGULAR,
    NON_FINITE,
    NOT_POSITIVE_DEFINITE,
    WRONG_SIZES,
    servo_step,
)

__all__ = [
    "CHART_FIXED",
    "CHART_SINGULAR",
    "CHART_SWITCH",
    "COSTATE_SINGULAR",
    "NON_FINITE",
    "NOT_POSITIVE_DEFINITE",
    "WRONG_SIZES",
    "_WITHOUT_RUNTIME",
    "SlowKernelWarning",
    "_runtime_switch",
    "admissible",
    "fast_qp_terms",
    "servo_step",
    *_layout.__all__,
]
