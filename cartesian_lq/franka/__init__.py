"""Cartesian LQ torque control of a Franka arm (Panda, FR3) through libfranka, at 1 kHz.

An interface package (the ``[franka]`` extra, pylibfranka): it imports the library,
nothing in the library imports it.

* :mod:`~cartesian_lq.franka.torque`: :class:`TorqueShaper`, torque limits and Franka's
  rate limit on what is sent;
* :mod:`~cartesian_lq.franka.loop`: :func:`run_torque_loop`, the 1 kHz loop and its
  clean stop;
* :mod:`~cartesian_lq.franka.log`: :class:`RunLog`, the run's record and timing;
* :mod:`~cartesian_lq.franka.runner`: :func:`connect`, :func:`prepare`,
  :func:`rehearse`, :func:`run_on_robot`.
"""

from .log import LoopTiming, RunLog
from .loop import COMPLETED, INTERRUPTED, LoopOutcome, run_torque_loop
from .runner import (
    FRANKA_JOINTS,
    FrankaConnectionError,
    FrankaRun,
    FrankaSetup,
    FrankaUnavailableError,
    connect,
    libfranka_command,
    prepare,
    rehearse,
    run_on_robot,
)
from .torque import FRANKA_CYCLE, FRANKA_MAX_TORQUE_RATE, TorqueShaper

__all__ = [
    "COMPLETED",
    "FRANKA_CYCLE",
    "FRANKA_JOINTS",
    "FRANKA_MAX_TORQUE_RATE",
    "INTERRUPTED",
    "FrankaConnectionError",
    "FrankaRun",
    "FrankaSetup",
    "FrankaUnavailableError",
    "LoopOutcome",
    "LoopTiming",
    "RunLog",
    "TorqueShaper",
    "connect",
    "libfranka_command",
    "prepare",
    "rehearse",
    "run_on_robot",
    "run_torque_loop",
]
