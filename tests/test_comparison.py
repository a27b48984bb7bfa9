"""Tests of the controller comparison: structure of the summary, figures, table."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from cartesian_lq import CartesianLQController, Moving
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
        # Measured over 0.25 s: 0.0007 (UR5) to 0.47 mm (paper start-up).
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
        model=Moving(),
    )
    result = simulate(
        scenario.arm, controller, scenario.reference, scenario.q0, duration=scenario.duration
    )
    metrics = result.metrics(0.0, scenario.axes)
    assert metrics["all_finite"]
    assert metrics["max_position_error_mm"] < 0.05, metrics["max_position_error_mm"]
    assert np.all(np.abs(result.command) <= scenario.arm.effort_limits + 1e-9)


def test_the_ur5_wrist_reference_is_the_sweeps_pose_with_its_exact_rates():
    """Pose = forward kinematics of the sweep; rates = central differences of it.

    The rates are checked against differences of the reference's own pose (position
    and the rotation's log, step 1e-5 s: truncation ~1e-10 relative), and are zero at
    rest before, at and after the ends: no step in the angular velocity, which the
    earlier splined waypoints had (86 mrad/s at t = 0 and t = 2 s).
    """
    scenario = {s.name: s for s in scenarios()}["ur5_wrist"]
    arm, reference = scenario.arm, scenario.reference
    times = np.array([0.013, 0.4, 0.999, 1.0, 1.37, 1.994])
    step = 1e-5
    p, v, R, w = reference.evaluate(times)
    p_plus, _, R_plus, _ = reference.evaluate(times + step)
    p_minus, _, R_minus, _ = reference.evaluate(times - step)
    np.testing.assert_allclose(v, (p_plus - p_minus) / (2 * step), rtol=0, atol=1e-9)
    for k in range(times.size):
        omega = pin.log3(R_plus[k] @ R_minus[k].T) / (2 * step)
        np.testing.assert_allclose(w[k], omega, rtol=0, atol=1e-8)
    assert np.abs(w).max() > 0.3  # the wrist does turn (0.52 rad/s at t = 1 s)
    q_middle = scenario.q0.copy()
    q_middle[4] = 0.0  # wrist_2 = 0 at t = T/2: the singular configuration
    middle = arm.frame_placement(q_middle)
    np.testing.assert_allclose(p[3], middle.translation, rtol=0, atol=1e-12)
    np.testing.assert_allclose(R[3], middle.rotation, rtol=0, atol=1e-12)
    _, v_ends, _, w_ends = reference.evaluate(np.array([-0.001, 0.0, 2.0, 2.001]))
    assert np.abs(v_ends).max() < 1e-12 and np.abs(w_ends).max() < 1e-12


def test_lq_accelerating_is_more_accurate_than_rr_pd_through_the_wrist_singularity():
    """Measured: 6.8e-5 against 1.1e-3 mm; both peak at gravity (30.917 N m) at the start."""
    scenario = {s.name: s for s in scenarios()}["ur5_wrist"]
    errors = {}
    for name in ("LQ accelerating", "RR+PD"):
        controller = make_controller(name, scenario)
        result = simulate(
            scenario.arm, controller, scenario.reference, scenario.q0, duration=scenario.duration
        )
        metrics = result.metrics(scenario.steady_from, scenario.axes)
        assert metrics["all_finite"], name
        assert np.all(np.abs(result.command) < scenario.arm.effort_limits), name
        errors[name] = metrics["max_position_error_mm"]
    assert errors["LQ accelerating"] < 0.25 * errors["RR+PD"], errors
