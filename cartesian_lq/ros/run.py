"""Start the controller node, the simulated arm, or both, in one process (``cartesian-lq ros``).

:func:`run_nodes` builds the nodes from plain parameter values (the command line's
options) and the ``--ros-args`` a ROS user passes (``-p name:=value``,
``--params-file``, remappings), spins them in one :class:`~.session.Session` until
Ctrl-C or ``duration``, shuts down in order and returns a summary of what flowed.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rclpy

from .._checks import choice
from .controller_node import CartesianLQNode
from .parameters import parameter_overrides
from .session import Session
from .simulated_arm import SimulatedArmNode

__all__ = ["ROLES", "run_nodes"]

ROLES = ("controller", "sim", "both")
"""What :func:`run_nodes` starts: the controller node, the simulated arm, or both."""


def run_nodes(
    role: str,
    *,
    controller: dict[str, Any] | None = None,
    simulation: dict[str, Any] | None = None,
    duration: float | None = None,
    domain_id: int | None = None,
    ros_args: Sequence[str] = (),
    record: str | Path | None = None,
) -> dict[str, Any]:
    """Run the nodes of ``role`` until Ctrl-C or ``duration`` [s]; return a summary.

    Args:
        role: one of :data:`ROLES`.
        controller: the controller node's parameters (``arm``, ``dt``, ...), overriding
            those of ``ros_args``.
        simulation: the simulated arm's parameters.
        duration: wall time to run [s]; None: until Ctrl-C.
        domain_id: the DDS domain (default ``ROS_DOMAIN_ID``).
        ros_args: ROS arguments (``--ros-args ...``) for the context.
        record: write the simulated arm's every period to this ``.npz`` file (``t``
            [s, the stamps' clock], ``q``, ``v``, ``command``).

    Returns:
        ``role``, ``seconds`` (wall time spun), and per node started: ``controller``
        (``dt``, ``delay_periods``, ``steps``, ``rate_hz``, ``state_age_ms_p50``/``p99``,
        ``step_time_us_p50``, ``states_rejected``, ``steps_failed``, ``references``),
        ``sim`` (``mode``, ``period``, ``steps``,
        ``rate_hz``, ``commands_received``, ``commands_rejected``, ``timeouts``,
        ``failure``).
    """
    role = choice("role", role, ROLES)
    session = Session(domain_id=domain_id, args=["cartesian_lq", *ros_args] if ros_args else None)
    nodes: dict[str, Any] = {}
    try:
        if role in ("controller", "both"):
            nodes["controller"] = session.add(
                CartesianLQNode(
                    context=session.context,
                    parameter_overrides=parameter_overrides(controller or {}),
                )
            )
        if role in ("sim", "both"):
            nodes["sim"] = session.add(
                SimulatedArmNode(
                    context=session.context,
                    record=record is not None,
                    parameter_overrides=parameter_overrides(simulation or {}),
                )
            )
        if duration is not None:
            timer = threading.Timer(duration, _shutdown, args=(session,))
            timer.daemon = True
            timer.start()
        if "sim" in nodes:
            nodes["sim"].start()
        started = time.perf_counter()
        session.spin()
        seconds = time.perf_counter() - started
    finally:
        session.close()
    summary: dict[str, Any] = {"role": role, "seconds": seconds}
    if "controller" in nodes:
        summary["controller"] = _controller_summary(nodes["controller"], seconds)
    if "sim" in nodes:
        summary["sim"] = _simulation_summary(nodes["sim"], seconds)
        if record is not None:
            np.savez_compressed(Path(record), **nodes["sim"].record())
            summary["sim"]["record"] = str(record)
    return summary


def _shutdown(session: Session) -> None:
    for node in session.nodes:  # the physics loop first: it publishes
        stop = getattr(node, "stop", None)
        if callable(stop):
            stop()
    if session.context.ok():
        rclpy.shutdown(context=session.context)


def _controller_summary(node: CartesianLQNode, seconds: float) -> dict[str, Any]:
    stats = node.statistics
    ages = np.array(stats.state_age) if stats.state_age else np.full(1, np.nan)
    times = np.array(stats.step_time) if stats.step_time else np.full(1, np.nan)
    return {
        "dt": node.settings.dt,
        "delay_periods": node.settings.delay_periods,
        "steps": stats.steps,
        "rate_hz": stats.steps / seconds if seconds > 0 else None,
        "state_age_ms_p50": 1e3 * float(np.median(ages)),
        "state_age_ms_p99": 1e3 * float(np.percentile(ages, 99)),
        "step_time_us_p50": 1e6 * float(np.median(times)),
        "states_rejected": stats.states_rejected,
        "steps_failed": stats.steps_failed,
        "references": stats.references,
    }


def _simulation_summary(node: SimulatedArmNode, seconds: float) -> dict[str, Any]:
    return {
        "mode": node.settings.mode,
        "period": node.settings.period,
        "steps": node.steps,
        "rate_hz": node.steps / seconds if seconds > 0 else None,
        "commands_received": node.commands_received,
        "commands_rejected": node.commands_rejected,
        "timeouts": node.timeouts,
        "round_trip_ms_p50": _percentile_ms(node.round_trips, 50),
        "round_trip_ms_p99": _percentile_ms(node.round_trips, 99),
        "failure": node.failure,
    }


def _percentile_ms(values: Sequence[float], percent: float) -> float | None:
    return 1e3 * float(np.percentile(np.array(values), percent)) if len(values) else None
