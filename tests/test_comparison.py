"""Tests of the controller comparison: structure of the summary, figures, table."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cartesian_lq import CartesianLQController
from cartesian_lq.controller import Preview
from cartesian_lq.simulation import simulate
from cartesian_lq.studies.comparison import (
    CONTROLLERS,
    DT,
    PREVIEW_HORIZON,
    format_table,
    make_controller,
    run_comparison,
    scenarios,
)

SCENARIOS = (
    "paper",
    "four_link_stretch",
    "panda_circle",
    "ur5_wrist",
    "macro_mini",
    "panda_payload",
    "panda_inertia",
)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("comparison")
    return out, run_comparison(out, quick=True, progress=False)


def test_quick_comparison_runs_every_controller_on_every_scenario(quick):
    out, summary = quick
    assert tuple(summary["scenarios"]) == SCENARIOS
    json.loads(json.dumps(summary))  # JSON-serialisable
    assert json.loads((out / "comparison.json").read_text()) == summary
    for name, scenario in summary["scenarios"].items():
        assert tuple(scenario["controllers"]) == CONTROLLERS, name
        assert (out / f"error_{name}.png").stat().st_size > 1000
        for controller, metrics in scenario["controllers"].items():
            assert metrics["error"] is None, (name, controller, metrics["error"])
            assert metrics["all_finite"], (name, controller)
            assert metrics["peak_torque_fraction_of_limit"] <= 1.0 + 1e-9
            assert metrics["max_error_mm"] >= metrics["rms_error_mm"] >= 0.0
            assert metrics["step_time_us_median"] > 0.0


def test_quick_comparison_tracks_with_the_moving_feedforward(quick):
    _, summary = quick
    for name, scenario in summary["scenarios"].items():
        # Measured over 0.25 s: 0.0094 (UR5) to 0.47 mm (paper start-up).
        assert scenario["controllers"]["LQ moving"]["max_error_mm"] < 1.0, name


def test_format_table_has_one_row_per_run(quick):
    _, summary = quick
    table = format_table(summary)
    lines = table.splitlines()
    assert len(lines) == 2 + len(SCENARIOS) * len(CONTROLLERS)
    assert "max err [mm]" in lines[0] and "| paper | OSC |" in table


def test_format_table_shows_a_controller_that_raised():
    summary = {"scenarios": {"s": {"controllers": {"c": {"error": "ShapeError: bad"}}}}}
    assert "raised: ShapeError: bad" in format_table(summary)


def test_scenarios_start_on_their_reference():
    for scenario in scenarios():
        start = scenario.arm.frame_position(scenario.q0)
        reference = scenario.reference.sample(0.0).position
        rows = ["xyz".index(a) for a in scenario.axes]
        # The paper's q(0) puts the hand 0.47 mm from its printed x(0) = 1.873 m.
        tolerance = 5e-4 if scenario.name == "paper" else 1e-9
        assert np.linalg.norm((start - reference)[rows]) < tolerance, scenario.name


@pytest.mark.xfail(
    strict=True,
    reason=f"riccati='preview' with horizon {PREVIEW_HORIZON} and R(N) = 0 (the paper's "
    "boundary; preview_terminal='stationary' is the remedy, tested below) is not "
    "stabilising on these redundant arms: macro_mini diverges at t = 2.55 s (error "
    "2.4 m, 3000 N m) after the mini joints drift; four_link_stretch reaches 3.9 mm and "
    "381 N m at t ~ 1 s. Horizon 200 tracks both (0.007 and 0.009 mm)",
)
@pytest.mark.parametrize("name", ["macro_mini", "four_link_stretch"])
def test_lq_preview_stays_bounded_on_the_redundant_scenarios(name):
    scenario = {s.name: s for s in scenarios()}[name]
    controller = make_controller("LQ preview", scenario)
    result = simulate(
        scenario.arm, controller, scenario.reference, scenario.q0, duration=scenario.duration
    )
    metrics = result.metrics(0.0, scenario.axes)
    assert metrics["max_position_error_mm"] < 1.0, metrics["max_position_error_mm"]


@pytest.mark.parametrize("name", ["macro_mini", "four_link_stretch"])
def test_lq_preview_with_a_stationary_terminal_cost_stays_bounded(name):
    """The receding-horizon remedy: R(N), h(N) = the stationary solution (kept by passes).

    Measured at horizon 50: macro_mini 0.0052 mm, four_link_stretch 0.0136 mm (against
    2.3 m and 3.9 mm with R(N) = 0); peak torques 334 and 37 N m.
    """
    scenario = {s.name: s for s in scenarios()}[name]
    controller = CartesianLQController(
        scenario.arm,
        coordinates=scenario.coordinates,
        dt=DT,
        weights=scenario.weights,
        extra=scenario.extra,
        riccati=Preview(PREVIEW_HORIZON, terminal="stationary", sweep="riccati"),
        feedforward="moving",
    )
    result = simulate(
        scenario.arm, controller, scenario.reference, scenario.q0, duration=scenario.duration
    )
    metrics = result.metrics(0.0, scenario.axes)
    assert metrics["all_finite"]
    assert metrics["max_position_error_mm"] < 0.05, metrics["max_position_error_mm"]
    assert np.all(np.abs(result.command) <= scenario.arm.effort_limits + 1e-9)
