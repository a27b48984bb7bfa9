"""Where the LQ controller lost to the baselines in ``cartesian-lq compare``, measured.

Two studies (issue 13), each one change at a time on the comparison's own arms,
weights, plants and controllers (:mod:`cartesian_lq.studies.comparison`):

* ``--wrist``: the UR5 path through the wrist singularity. The base is ``LQ
  accelerating``; the variants change the Riccati scheme (``Exact()``, ``Warm(8)``,
  the stationary costate), the chart (RPY preferred), the accelerating model's terms,
  the angle weights (1 rad counted as 0.1 m: Q11, Q22 of the angle rows × 0.01), and
  the reference: ``splined`` is the scenario's earlier reference (11 samples of the
  same joint sweep joined by :class:`~cartesian_lq.references.Waypoints`, whose
  rotation spline has free ends: its angular velocity steps from 0 to 86 mrad/s at
  t = 0 and back to 0 after t = 2 s), ``sweep`` the scenario's exact pose of the sweep.
  Per run: the maximum position error over the whole run and in three windows (start,
  the middle with the singularity at t = 1 s, the end), the maximum orientation error,
  the peak torque, the time at the torque limit.
* ``--panda``: the peak torque of ``panda_circle`` and ``panda_payload``: when and on
  which joint it occurs, the plant's gravity torque g(q) on that joint there and its
  largest value over the run, and the largest non-gravity torque |u − g(q)| of the run.
* ``--posture``: ``LQ accelerating`` on the Panda scenarios with each joint in turn as
  the one extra coordinate.
* ``--soft``: ``LQ accelerating`` on ``ur5_wrist`` with the torque weight P times 1, 10,
  100 and 1000: the steady maximum error and the peak torque, when and on which joint.

Usage::

    python benchmarks/comparison_causes.py --wrist --panda --posture --soft   # about 4 min
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np
import pinocchio as pin

from cartesian_lq.charts import ChartPolicy
from cartesian_lq.controller import Accelerating, CartesianLQController, Exact, Moving, Warm
from cartesian_lq.coordinates import extra_from_spec
from cartesian_lq.references import Waypoints
from cartesian_lq.simulation import SimulationResult, simulate
from cartesian_lq.studies import comparison
from cartesian_lq.weights import Weights

WINDOWS = ((0.0, 0.2), (0.2, 1.9), (1.9, 3.1))
"""Start, middle (the singular configuration at t = 1 s) and end windows [s]."""


def splined_reference(scenario: comparison.Scenario) -> Waypoints:
    """The ur5_wrist reference before the exact sweep: 11 poses of it, splined."""
    reference = scenario.reference
    times = np.linspace(0.0, 2.0, 11)
    positions, _, rotations, _ = reference.evaluate(times)
    return Waypoints(times, positions, rotations)


def wrist_variants(scenario: comparison.Scenario) -> list[tuple[str, dict]]:
    """(label, controller keywords changed from the base) for the wrist study."""
    weights = scenario.weights
    angles = 0.1**2  # 1 rad counted as 0.1 m
    task = np.array([1.0, 1.0, 1.0, angles, angles, angles])
    scaled = Weights(
        task=float(weights.task) * task,  # type: ignore[arg-type]
        velocity=float(weights.velocity) * task,  # type: ignore[arg-type]
        torque=weights.torque,
        extra=weights.extra,
    )
    return [
        ("LQ accelerating (base)", {}),
        ("LQ moving", {"model": Moving()}),
        ("Exact()", {"riccati": Exact()}),
        ("Warm(8)", {"riccati": Warm(8)}),
        ("Warm(costate='stationary')", {"riccati": Warm(costate="stationary")}),
        ("RPY chart preferred", {"chart_policy": ChartPolicy(preferred="rpy")}),
        ("acceleration ('reference',) only", {"model": Accelerating(terms=("reference",))}),
        ("acceleration ('drift',) only", {"model": Accelerating(terms=("drift",))}),
        ("angles weighted as 0.1 m", {"weights": scaled}),
    ]


def _row(label: str, scenario: comparison.Scenario, result: SimulationResult) -> str:
    t = result.t
    error = np.linalg.norm(result.position_error, axis=1) * 1e3
    rotation = np.asarray(result.orientation_error) * 1e3
    limits = np.asarray(scenario.arm.effort_limits)
    at_limit = np.any(np.abs(result.command) >= limits * (1.0 - 1e-9), axis=1)
    windows = [error[(t >= a) & (t < b)].max() for a, b in WINDOWS]
    cells = [
        label,
        f"{error.max():.3g}",
        *(f"{w:.3g}" for w in windows),
        f"{rotation.max():.3g}",
        f"{np.abs(result.command).max():.4g}",
        f"{np.count_nonzero(at_limit) * result.dt:.3g}",
    ]
    return "| " + " | ".join(cells) + " |"


def wrist_study() -> None:
    """Print the wrist study's table (one row per run)."""
    scenario = {s.name: s for s in comparison.scenarios()}["ur5_wrist"]
    print(
        "| reference: variant | max error [mm] | 0-0.2 s | 0.2-1.9 s | 1.9-3 s "
        "| max rotation error [mrad] | peak torque [N m] | at the limit [s] |"
    )
    print("|---|---|---|---|---|---|---|---|")
    references = (("splined", splined_reference(scenario)), ("sweep", scenario.reference))
    for reference_name, reference in references:
        case = replace(scenario, reference=reference)
        for label, changes in wrist_variants(case):
            settings = {
                "coordinates": case.coordinates,
                "dt": comparison.DT,
                "weights": case.weights,
                "extra": case.extra,
                "riccati": Warm(),
                "model": Accelerating(),
                **changes,
            }
            controller = CartesianLQController(case.arm, **settings)
            result = simulate(case.arm, controller, reference, case.q0, duration=case.duration)
            print(_row(f"{reference_name}: {label}", case, result), flush=True)
        for name in ("RR+PD", "OSC"):
            controller = comparison.make_controller(name, case)  # type: ignore[assignment]
            result = simulate(case.arm, controller, reference, case.q0, duration=case.duration)
            print(_row(f"{reference_name}: {name}", case, result), flush=True)


def panda_study() -> None:
    """Print where the peak torque of the Panda scenarios occurs, per controller."""
    print(
        "| scenario | controller | steady max error [mm] | peak torque [N m] | at t [s] "
        "| joint | its gravity torque there [N m] | largest over the run [N m] "
        "| max over the run of abs(u - g(q)) [N m] |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    cases = {s.name: s for s in comparison.scenarios()}
    for name in ("panda_circle", "panda_payload"):
        scenario = cases[name]
        plant = scenario.plant or scenario.arm
        data = plant.create_data()
        for controller_name in ("LQ moving", "LQ accelerating", "RR+PD", "OSC"):
            controller = comparison.make_controller(controller_name, scenario)
            result = scenario.run(controller)
            gravity = np.array(
                [pin.computeGeneralizedGravity(plant.model, data, q) for q in result.q]
            )
            command = np.abs(result.command)
            k = int(np.argmax(command.max(axis=1)))
            joint = int(np.argmax(command[k]))
            steady = result.metrics(scenario.steady_from, scenario.axes)
            cells = [
                name,
                controller_name,
                f"{steady['max_position_error_mm']:.3g}",
                f"{command[k, joint]:.4f}",
                f"{result.t[k]:.3f}",
                f"{joint + 1}",
                f"{gravity[k, joint]:.4f}",
                f"{np.abs(gravity[:, joint]).max():.4f}",
                f"{np.abs(result.command - gravity).max():.4f}",
            ]
            print("| " + " | ".join(cells) + " |", flush=True)


def posture_study() -> None:
    """Print ``LQ accelerating`` on the Panda scenarios with each joint as the extra coordinate.

    The Panda's one redundant degree of freedom is held by one extra coordinate (the
    library's, :func:`cartesian_lq.defaults.default_extra`: panda_joint1 at its nominal
    angle); another joint holds another posture of the same tool path, with another
    gravity load.
    """
    print("| scenario | extra coordinate | steady max error [mm] | peak torque [N m] |")
    print("|---|---|---|---|")
    cases = {s.name: s for s in comparison.scenarios()}
    for name in ("panda_circle", "panda_payload"):
        scenario = cases[name]
        model = scenario.arm.model
        for joint in (model.names[i] for i in range(1, model.njoints)):
            spec = {"kind": "joint_positions", "joints": (joint,)}
            case = replace(scenario, extra=(extra_from_spec(spec),))
            result = case.run(comparison.make_controller("LQ accelerating", case))
            steady = result.metrics(case.steady_from, case.axes)
            error = steady["max_position_error_mm"] if steady["all_finite"] else float("nan")
            peak = float(np.abs(result.command).max())
            print(f"| {name} | {joint} | {error:.3g} | {peak:.4f} |", flush=True)


def soft_study() -> None:
    """Print ``LQ accelerating`` on ``ur5_wrist`` with P times 1, 10, 100 and 1000."""
    print("| P factor | steady max error [mm] | peak torque [N m] | at t [s] | joint |")
    print("|---|---|---|---|---|")
    scenario = next(s for s in comparison.scenarios() if s.name == "ur5_wrist")
    for factor in (1.0, 10.0, 100.0, 1000.0):
        w = scenario.weights
        weights = Weights(task=w.task, velocity=w.velocity, torque=w.torque * factor, extra=w.extra)
        case = replace(scenario, weights=weights)
        result = case.run(comparison.make_controller("LQ accelerating", case))
        steady = result.metrics(scenario.steady_from, scenario.axes)
        command = np.abs(result.command)
        k, joint = np.unravel_index(np.argmax(command), command.shape)
        print(
            f"| {factor:g} | {steady['max_position_error_mm']:.3g} | {command.max():.7f} "
            f"| {result.t[k]:.3f} | {joint + 1} |",
            flush=True,
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--wrist", action="store_true", help="the UR5 wrist study")
    parser.add_argument("--panda", action="store_true", help="the Panda peak torque study")
    parser.add_argument(
        "--posture", action="store_true", help="the Panda with each joint as extra coordinate"
    )
    parser.add_argument(
        "--soft", action="store_true", help="the UR5 wrist path with softer torque weights"
    )
    args = parser.parse_args(argv)
    start = time.perf_counter()
    if args.wrist:
        wrist_study()
    if args.panda:
        panda_study()
    if args.posture:
        posture_study()
    if args.soft:
        soft_study()
    print(f"# {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
