"""Limits in the comparison: the clipped and the constrained LQ step beside the baselines.

:func:`run_limit_study` runs five controllers on five scenarios that drive an arm into
its limits, on MuJoCo's plant with its joint range limits switched on (the independent
plant, :class:`~cartesian_lq.mujoco_plant.MujocoPlant` ``joint_limits=True``: a joint
driven into its range stops there like a hard stop), and reports per run how near each
joint came to its range (negative: past it, into MuJoCo's stop), the peak speed as a
fraction of the URDF's limit, the time at a limit, and the Cartesian error.

Controllers (the same weights for both LQ rows,
:data:`~cartesian_lq.studies.comparison.LQ_WEIGHTS`):

* ``LQ clipped``: ``limits="torque"``, the command clipped to ±u_max after the fact;
* ``LQ limits``: ``limits="all"``, the constrained step of :mod:`cartesian_lq.limits`,
  with the range barrier on the extra coordinates where there are any
  (:mod:`cartesian_lq.redundancy`: the null space keeps a joint off its limit);
* ``LQ limits, no barrier``: the same with ``Limits("all", barrier=0)`` (only in the scenarios
  with extra coordinates): what the barrier adds;
* ``RR+PD``: resolved rate with its usual limit handling: the joint reference's speed
  scaled to the velocity limits, the joint reference clipped to the ranges, the torque
  clipped;
* ``OSC``: operational-space control, the torque clipped.

Scenarios (:func:`limit_scenarios`, references in :mod:`.limit_scenarios`):

* ``panda_joint4``: the Panda's tool sent where its elbow (joint 4) would fold 0.15 rad
  past its lower limit;
* ``panda_joint1``: the Panda's tool sent where joint 1 would turn 0.15 rad past its
  upper limit, with the elbow angle held (joint 3, the extra coordinate): a pose that
  another elbow angle reaches inside the ranges;
* ``ur5_wrist_speed``: the UR5's tool turned about its last wrist axis at 1.5 × that
  joint's speed limit;
* ``ur5_out_of_reach``: a UR5 position target 1.3 × the reach from the base;
* ``four_link_stretch``: the comparison's stretched four-link arm (inner arm through
  q2 = 0).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..catalog import load_arm
from ..controller import CartesianLQController, Warm
from ..coordinates import ExtraCoordinate, JointPositions
from ..defaults import default_extra, task_coordinates
from ..errors import CartesianLQError
from ..limits import Limits
from ..simulation import SimulationResult
from . import limit_scenarios as drives
from .baselines import OperationalSpaceController, ResolvedRateController
from .comparison import DT, LQ_WEIGHTS, QUICK_DURATION, Scenario, runs_table, scenarios

__all__ = ["LIMIT_CONTROLLERS", "format_limit_table", "limit_scenarios", "run_limit_study"]

LIMIT_CONTROLLERS = ("LQ clipped", "LQ limits", "LQ limits, no barrier", "RR+PD", "OSC")
"""The controllers of the limit study, in table order."""


def _extra(arm, coordinates: str, q0: np.ndarray) -> tuple[ExtraCoordinate, ...]:
    return tuple(default_extra(arm, task_coordinates(arm, coordinates), q0=q0))


def _held(arm, joint: str, q0: np.ndarray) -> JointPositions:
    """``joint`` held at its angle in q0 as the extra coordinate.

    The Panda scenarios hold the elbow's turn (joint 3), whatever :func:`default_extra`
    picks: the study sends the tool where joint 1, free in the self-motion, meets its
    limit, and the barrier moves the elbow to keep it off.
    """
    return JointPositions((joint,), np.array([q0[arm.joint_names.index(joint)]], dtype=float))


def limit_scenarios() -> list[Scenario]:
    """The five scenarios of the limit study (see the module docstring)."""
    items = []
    panda = load_arm("panda")
    for joint, side, motion in ((3, "lower", "fold"), (0, "upper", "turn")):
        reference, q0, duration = drives.joint_limit_reference(panda, joint, side=side)
        items.append(
            Scenario(
                name=f"panda_joint{joint + 1}",
                description=f"Panda tool sent where joint {joint + 1} would {motion} 0.15 rad "
                f"past its {side} limit",
                arm=panda,
                coordinates="pose",
                extra=(_held(panda, "panda_joint3", q0),),
                weights=LQ_WEIGHTS,
                reference=reference,
                q0=q0,
                duration=duration,
                steady_from=0.0,
            )
        )
    ur5 = load_arm("ur5")
    reference, q0, duration = drives.speed_limit_reference(ur5)
    items.append(
        Scenario(
            name="ur5_wrist_speed",
            description="UR5 tool turned about wrist_3 at 1.5 x its speed limit",
            arm=ur5,
            coordinates="pose",
            extra=(),
            weights=LQ_WEIGHTS,
            reference=reference,
            q0=q0,
            duration=duration,
            steady_from=0.0,
        )
    )
    reference, q0, duration = drives.out_of_reach_reference(ur5)
    items.append(
        Scenario(
            name="ur5_out_of_reach",
            description="UR5 position target at 1.3 x its reach",
            arm=ur5,
            coordinates="position",
            extra=_extra(ur5, "position", q0),
            weights=LQ_WEIGHTS,
            reference=reference,
            q0=q0,
            duration=duration,
            steady_from=0.0,
        )
    )
    items.extend(s for s in scenarios() if s.name == "four_link_stretch")
    return items


def make_limit_controller(name: str, scenario: Scenario) -> Any:
    """The controller ``name`` (one of :data:`LIMIT_CONTROLLERS`) for ``scenario``."""
    arm, coordinates = scenario.arm, scenario.coordinates
    if name in ("LQ clipped", "LQ limits", "LQ limits, no barrier"):
        return CartesianLQController(
            arm,
            coordinates=coordinates,
            dt=DT,
            weights=scenario.weights,
            extra=scenario.extra,
            riccati=Warm(),
            limits=Limits(
                "torque" if name == "LQ clipped" else "all",
                barrier=0.0 if name == "LQ limits, no barrier" else None,
            ),
        )
    if name == "RR+PD":
        return ResolvedRateController(arm, coordinates=coordinates, dt=DT, limit_joint_range=True)
    if name == "OSC":
        return OperationalSpaceController(arm, coordinates=coordinates, dt=DT)
    raise KeyError(f"unknown controller {name!r}; known: {', '.join(LIMIT_CONTROLLERS)}")


def _plant(scenario: Scenario, mujoco: bool):
    if not mujoco:
        return None
    from ..mujoco_plant import MujocoPlant

    return MujocoPlant(scenario.arm, joint_limits=True)


class _LimitedSteps:
    """A :func:`simulate` progress callback that counts the steps with a limit active.

    A limit active at the command: :attr:`StepDiagnostics.limited` nonzero (for the
    clipped step: the command clipped).
    """

    def __init__(self, controller: Any) -> None:
        self.controller, self.count = controller, 0

    def __call__(self, k: int, total: int) -> None:
        self.count += bool(np.any(self.controller.diagnostics.limited))


def _summary(scenario: Scenario, result: SimulationResult) -> dict[str, object]:
    metrics = result.metrics(0.0, scenario.axes)
    margins = [m for m in metrics["range_margin"] or () if m is not None]
    rows = ["xyz".index(a) for a in scenario.axes]
    distance = np.linalg.norm(result.position_error[:, rows], axis=1)
    return {
        "max_error_mm": metrics["max_position_error_mm"],
        "final_error_mm": float(distance[-1] * 1e3) if distance.size else None,
        "closest_range_margin_rad": min(margins) if margins else None,
        "range_margin_rad": metrics["range_margin"],
        "peak_speed_ratio": metrics["peak_speed_ratio"],
        "time_at_limit_s": metrics["time_at_limit_s"],
        "peak_torque_fraction": float(
            np.max(
                np.abs(result.command)
                / np.where(np.isfinite(scenario.arm.effort_limits), scenario.arm.effort_limits, 1)
            )
        ),
        "all_finite": metrics["all_finite"],
        "step_time_us_median": metrics["step_time_us_median"],
        "error": None,
    }


def run_limit_study(
    *, quick: bool = False, mujoco: bool | None = None, progress: bool = False
) -> dict[str, object]:
    """Every controller of :data:`LIMIT_CONTROLLERS` on every :func:`limit_scenarios`.

    Args:
        quick: runs of :data:`~.comparison.QUICK_DURATION` seconds.
        mujoco: judge on MuJoCo's plant with its joint limits on (else the controller's
            own model, which has no limits); default: MuJoCo where it is installed.
        progress: print one line per scenario.

    Returns:
        ``{"plant", "scenarios": {name: {"description", "duration", "controllers":
        {controller: metrics}}}}``, the metrics those of :func:`format_limit_table`.
    """
    if mujoco is None:
        import importlib.util

        mujoco = importlib.util.find_spec("mujoco") is not None
    out: dict[str, Any] = {
        "plant": "mujoco, joint limits on" if mujoco else "model",
        "scenarios": {},
    }
    for scenario in limit_scenarios():
        duration = QUICK_DURATION if quick else scenario.duration
        start = time.perf_counter()
        runs: dict[str, object] = {}
        for name in LIMIT_CONTROLLERS:
            if name == "LQ limits, no barrier" and not scenario.extra:
                continue  # no extra coordinates: the same run as "LQ limits"
            try:
                controller = make_limit_controller(name, scenario)
                limited = (
                    _LimitedSteps(controller)
                    if isinstance(controller, CartesianLQController)
                    else None
                )
                result = scenario.run(
                    controller,
                    duration=duration,
                    plant=_plant(scenario, mujoco),
                    progress=limited or False,
                )
            except (CartesianLQError, np.linalg.LinAlgError, FloatingPointError) as error:
                runs[name] = {"error": f"{type(error).__name__}: {error}"}
                continue
            runs[name] = {
                **_summary(scenario, result),
                "limited_steps": None if limited is None else limited.count,
            }
        out["scenarios"][scenario.name] = {
            "description": scenario.description,
            "duration": duration,
            "controllers": runs,
        }
        if progress:
            print(f"{scenario.name}: {time.perf_counter() - start:.1f} s", flush=True)
    return out


_COLUMNS = (
    ("max_error_mm", "max err [mm]", "{:.3g}"),
    ("final_error_mm", "final err [mm]", "{:.3g}"),
    ("closest_range_margin_rad", "closest to range [rad]", "{:+.3g}"),
    ("peak_speed_ratio", "peak q̇ / limit", "{:.3g}"),
    ("time_at_limit_s", "at a limit [s]", "{:.3g}"),
    ("limited_steps", "steps limited", "{:d}"),
    ("peak_torque_fraction", "peak τ / limit", "{:.3g}"),
    ("step_time_us_median", "step [µs]", "{:.0f}"),
)


def format_limit_table(summary: dict[str, object]) -> str:
    """A Markdown table of :func:`run_limit_study`, one row per run.

    Columns: max and final position error [mm], the closest approach of any joint to
    its range (negative: past it) [rad or m], the peak speed over the limit, the time
    some joint was at a range or speed limit [s], the LQ steps with a limit active at
    the command (the constrained step's QP bound; the clipped step clipped), the peak
    torque over its limit, the median step [µs].

    Args:
        summary: what :func:`run_limit_study` returns.
    """
    return runs_table(summary, [(key, title, fmt.format) for key, title, fmt in _COLUMNS])


def main(argv: list[str] | None = None) -> int:
    """``python -m cartesian_lq.studies.limit_study [--quick] [--json FILE]``: the table."""
    import argparse
    import json

    parser = argparse.ArgumentParser(description="the limit study of cartesian-lq compare")
    parser.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    parser.add_argument("--json", default=None, help="write the summary here")
    args = parser.parse_args(argv)
    summary = run_limit_study(quick=args.quick, progress=True)
    print(f"plant: {summary['plant']}")
    print(format_limit_table(summary))
    if args.json:
        with open(args.json, "w") as stream:
            json.dump(summary, stream, indent=1, default=float)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
