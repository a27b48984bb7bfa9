"""The accelerating model's estimate of a = ṙ2 − J̇q̇: the controller's three and two limiters.

A controller that takes (r1, r2) only estimates the task acceleration from the samples
it has seen (:func:`cartesian_lq.controller.numpy_step._task_acceleration`).
Estimates compared, each from the same samples r2(k), J(k) and the current q̇(k), and
for ``next`` the next reference sample r2(k+1):

* ``backward``: (r2(k) − r2(k−1))/dt − (J(k) − J(k−1)) q̇(k)/dt, first order (it is the
  acceleration at k − 1/2; the controller's ``Accelerating(estimate="first_order")``);
* ``bdf2``: the second-order backward difference (3 x(k) − 4 x(k−1) + x(k−2))/(2 dt)
  of r2 and of J, the acceleration at k to O(dt²) (the controller's default,
  ``"second_order"``);
* ``minmod``: per component the smaller of the last two ``backward`` estimates where
  they agree in sign, else 0 (a slope limiter: a one-sample step of r2 is not
  carried over the horizon);
* ``median3``: per component the median of the last three ``backward`` estimates;
* ``next``: ṙ2 ≈ (r2(k+1) − r2(k))/dt from the next sample, the mean over the hold
  interval, with J̇q̇ by ``bdf2`` (the controller's ``"next_sample"``: the step takes a
  window of two samples).

Each backward estimate starts like the controller: a = 0 on the first sample and the one
after a chart switch, ``backward`` until it has the samples it needs. Runs: ``LQ
accelerating`` on the comparison's scenarios (their weights, plants, steady windows);
``backward``, ``bdf2`` and ``next`` are the controller's own (compiled step),
``minmod`` and ``median3`` the numpy step (``implementation="numpy"``) with its
first-order estimate swapped by this script;
and ``ur5_splined``, the UR5 scenario's earlier reference whose angular velocity steps
at both ends (``benchmarks/comparison_causes.py``). Per run: the steady maximum
position error [mm], the peak torque [N m] and the time at the torque limit [s].

Usage::

    python benchmarks/acceleration_estimates.py [--scenarios paper macro_mini ...]   # ~6 min
"""

from __future__ import annotations

import argparse
import contextlib
import time
import warnings
from collections.abc import Callable, Iterator
from dataclasses import replace

import numpy as np

from cartesian_lq.controller import Accelerating, CartesianLQController, Warm, numpy_step
from cartesian_lq.studies import comparison

ESTIMATES = ("backward", "bdf2", "minmod", "median3", "next")
SCENARIOS = ("paper", "four_link_stretch", "macro_mini", "ur5_wrist", "ur5_splined", "panda_circle")


CONTROLLER_ESTIMATES = {"backward": "first_order", "bdf2": "second_order", "next": "next_sample"}
"""The estimates the controller has (``Accelerating.estimate``); the others are swapped in."""


def _limiter(kind: str) -> Callable[..., np.ndarray]:
    """A replacement of ``_task_acceleration`` (first order) computing ``kind``."""
    backward = numpy_step._task_acceleration
    estimates: list[np.ndarray] = []  # the backward estimates of this chart, oldest first

    def estimate(config, state, switched, r2, J_task, v, r2_next=None):
        a = backward(config, state, switched, r2, J_task, v, r2_next)
        if state.previous is None or switched:  # no previous sample in this chart
            estimates.clear()
            return a
        estimates.append(a)
        del estimates[:-3]
        if kind == "minmod":
            if len(estimates) < 2:
                return a
            x, y = estimates[-2], estimates[-1]
            return np.where(x * y > 0.0, np.sign(y) * np.minimum(abs(x), abs(y)), 0.0)
        if len(estimates) < 3:  # median3
            return a
        return np.median(np.array(estimates), axis=0)

    return estimate


@contextlib.contextmanager
def _estimate(kind: str) -> Iterator[None]:
    """The numpy step with the limiter ``kind`` (restored on exit); nothing for the others."""
    if kind in CONTROLLER_ESTIMATES:
        yield
        return
    original = numpy_step._task_acceleration
    numpy_step._task_acceleration = _limiter(kind)  # type: ignore[assignment]
    try:
        yield
    finally:
        numpy_step._task_acceleration = original  # type: ignore[assignment]


def _scenario(name: str) -> comparison.Scenario:
    from comparison_causes import splined_reference

    by_name = {s.name: s for s in comparison.scenarios()}
    if name == "ur5_splined":
        base = by_name["ur5_wrist"]
        return replace(base, name=name, reference=splined_reference(base))
    return by_name[name]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="*", default=list(SCENARIOS), choices=SCENARIOS)
    args = parser.parse_args(argv)
    print("| scenario | " + " | ".join(ESTIMATES) + " |")
    print("|---|" + "---|" * len(ESTIMATES))
    start = time.perf_counter()
    for name in args.scenarios:
        scenario = _scenario(name)
        cells = [name]
        for kind in ESTIMATES:
            controller = CartesianLQController(
                scenario.arm,
                coordinates=scenario.coordinates,
                dt=comparison.DT,
                weights=scenario.weights,
                extra=scenario.extra,
                riccati=Warm(),
                model=Accelerating(estimate=CONTROLLER_ESTIMATES.get(kind, "first_order")),
                implementation="compiled" if kind in CONTROLLER_ESTIMATES else "numpy",
            )
            with _estimate(kind), warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the numpy step's slow-path warning
                result = scenario.run(controller)
            steady = result.metrics(scenario.steady_from, scenario.axes)
            limits = np.asarray(scenario.arm.effort_limits)
            at_limit = np.any(np.abs(result.command) >= limits * (1.0 - 1e-9), axis=1)
            text = (
                f"{steady['max_position_error_mm']:.3g} mm, {np.abs(result.command).max():.4g} N m"
            )
            if at_limit.any():
                text += f", sat. {np.count_nonzero(at_limit) * result.dt:.3g} s"
            cells.append(text)
        print("| " + " | ".join(cells) + " |", flush=True)
    print(f"# {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
