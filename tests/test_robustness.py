"""Robustness: singular configurations, model error, out-of-reach references,
property-based Jacobian checks near chart singularities and joint limits, bad inputs.

Measured bounds (dt = 1 ms, RK4 plant; reported in the README):

* paper experiment, LQ ``feedforward="moving"``, max hand error over t >= 0.2 s:
  nominal 0.149 mm; plant inertias x0.8 0.120 mm, x1.2 0.179 mm; sensor noise
  (1e-5 rad, 1e-3 rad/s) 0.153 mm; constant disturbance (20, 20, 2, 2) N m 0.807 mm.
  With ``feedforward="paper"`` all five lie in 3.75-4.00 mm.
* UR5 pose circle (r = 0.1 m, 2 s), LQ moving (default costate), max error: nominal
  0.055 mm, x0.8 0.092 mm, x1.2 0.120 mm, noise 0.059 mm, disturbance
  (5, 5, 5, 1, 1, 1) N m 0.139 mm; orientation below 7e-4 rad in every case.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pinocchio as pin
import pytest
from conftest import lq_controller, write_urdf_text
from hypothesis import given, settings
from hypothesis import strategies as st

from cartesian_lq import (
    CartesianLQController,
    CartesianLQError,
    ChainError,
    FrameNotFoundError,
    Moving,
    NonFiniteError,
    NoStationarySolutionError,
    Paper,
    ParameterError,
    PreviewWindowError,
    RelativePosition,
    ShapeError,
    TaskCoordinates,
    UnknownRobotError,
    URDFError,
    URDFNotFoundError,
    WeightError,
    Weights,
    charts,
    load_arm,
)
from cartesian_lq.coordinates import CoordinateMap
from cartesian_lq.defaults import default_extra
from cartesian_lq.references import Circle, ConstantPose, ReferenceSample, Waypoints
from cartesian_lq.simulation import SensorNoise, simulate
from cartesian_lq.studies import paper
from cartesian_lq.studies.baselines import OperationalSpaceController, ResolvedRateController
from cartesian_lq.studies.comparison import LQ_WEIGHTS, scenarios

DT = 1e-3


@pytest.fixture(scope="module")
def scenario_map():
    return {scenario.name: scenario for scenario in scenarios()}


def _lq(arm, kind, weights, extra=(), riccati="warm", feedforward="moving", dt=DT, **kwargs):
    return lq_controller(
        arm,
        coordinates=kind,
        dt=dt,
        weights=weights,
        extra=extra,
        riccati=riccati,
        feedforward=feedforward,
        **kwargs,
    )


def _four_link_lq(arm, riccati="warm"):
    return _lq(arm, "planar", Weights.paper(), paper.paper_extra(), riccati)


def _ur5_lq(arm, riccati="warm"):
    return _lq(arm, "pose", LQ_WEIGHTS, (), riccati)


def _hold_pose(arm, q):
    placement = arm.frame_placement(q)
    return ConstantPose(placement.translation, placement.rotation)


def _within_limits(arm, command):
    return bool(np.all(np.abs(command) <= arm.effort_limits * (1 + 1e-12)))


# ------------------------------------------------------------------ singular
STRETCHED = np.radians([0.0, 0.0, 75.0, -90.0])  # inner arm straight, q2 = 0
UR5_WRIST = np.array([0.3, -1.2, 1.5, -1.9, 0.0, 0.2])  # wrist_2 = 0: axes 4, 6 aligned


@pytest.mark.parametrize("riccati", ["warm", "exact"])
@pytest.mark.parametrize("case", ["four_link_q2_0", "ur5_wrist_2_0"])
def test_lq_first_step_at_an_exact_singularity_does_not_raise(case, riccati, four_link, ur5):
    if case == "four_link_q2_0":
        controller = _four_link_lq(four_link, riccati)
        command = controller.step(
            STRETCHED, np.zeros(4), four_link.frame_position(STRETCHED)[:2], np.zeros(2)
        )
        arm = four_link
    else:
        controller = _ur5_lq(ur5, riccati)
        sample = _hold_pose(ur5, UR5_WRIST).sample(0.0)
        command = controller.step_reference(UR5_WRIST, np.zeros(6), sample)
        arm = ur5
    assert np.all(np.isfinite(command)) and _within_limits(arm, command)
    assert controller.diagnostics.fallback is not None  # the singular start is reported
    # and the servo loop goes on from there without raising
    for _ in range(5):
        command = (
            controller.step(
                STRETCHED, np.zeros(4), four_link.frame_position(STRETCHED)[:2], np.zeros(2)
            )
            if case == "four_link_q2_0"
            else controller.step_reference(UR5_WRIST, np.zeros(6), sample)
        )
        assert np.all(np.isfinite(command)) and _within_limits(arm, command)


@pytest.mark.parametrize("riccati", ["warm", "exact"])
@pytest.mark.parametrize("offset", [1e-6, 1e-3])
def test_lq_near_singular_starts_give_finite_bounded_torques(riccati, offset, four_link, ur5):
    q = STRETCHED.copy()
    q[1] = offset
    controller = _four_link_lq(four_link, riccati)
    result = simulate(
        four_link,
        controller,
        ConstantPose(four_link.frame_position(q)),
        q,
        duration=0.3 if riccati == "warm" else 0.15,
    )
    metrics = result.metrics(0.0, "xy")
    assert metrics["all_finite"], metrics
    # The extra coordinates pull the small arm to r~1 (it starts 50 mm off): the hand
    # dips by at most ~11 mm (measured 11.2 mm over 1 s) and comes back.
    assert metrics["max_position_error_mm"] < 15.0, metrics["max_position_error_mm"]
    assert _within_limits(four_link, result.command.max(axis=0))

    q = UR5_WRIST.copy()
    q[4] = offset
    controller = _ur5_lq(ur5, riccati)
    result = simulate(
        ur5, controller, _hold_pose(ur5, q), q, duration=0.2 if riccati == "warm" else 0.1
    )
    metrics = result.metrics()
    assert metrics["all_finite"]
    assert metrics["max_position_error_mm"] < 1e-3, metrics["max_position_error_mm"]
    assert np.all(np.abs(result.command) <= ur5.effort_limits + 1e-9)


@pytest.mark.parametrize(
    ("name", "recover_from", "bound_mm"),
    [("four_link_stretch", 2.5, 0.05), ("ur5_wrist", 2.0, 0.05)],
)
def test_lq_passes_through_a_singular_path_and_recovers(name, recover_from, bound_mm, scenario_map):
    scenario = scenario_map[name]
    controller = _lq(scenario.arm, scenario.coordinates, scenario.weights, scenario.extra)
    result = simulate(
        scenario.arm, controller, scenario.reference, scenario.q0, duration=scenario.duration
    )
    overall = result.metrics(0.0, scenario.axes)
    after = result.metrics(recover_from, scenario.axes)
    assert overall["all_finite"]
    assert np.all(np.abs(result.command) <= scenario.arm.effort_limits + 1e-9)
    # Measured (warm): four-link 0.013 mm over the whole path, UR5 0.0008 mm.
    assert overall["max_position_error_mm"] < 5 * bound_mm, overall["max_position_error_mm"]
    assert after["max_position_error_mm"] < bound_mm, after["max_position_error_mm"]


def test_exact_riccati_falls_back_at_the_wrist_singularity_and_recovers(ur5):
    """A short sweep of wrist_2 through 0 (0.2 s) in ``riccati="exact"``: no raise."""
    q_start = UR5_WRIST.copy()
    q_start[4] = 0.05
    q_end = UR5_WRIST.copy()
    q_end[4] = -0.05
    times = np.linspace(0.0, 0.2, 9)
    poses = [ur5.frame_placement(q_start + s * (q_end - q_start)) for s in times / 0.2]
    reference = Waypoints(
        times, [p.translation for p in poses], np.array([p.rotation for p in poses])
    )
    controller = _ur5_lq(ur5, "exact")
    result = simulate(ur5, controller, reference, q_start, duration=0.3)
    metrics = result.metrics()
    assert metrics["all_finite"]
    assert np.all(np.abs(result.command) <= ur5.effort_limits + 1e-9)
    assert np.abs(result.q[:, 4]).min() < 2e-3  # the wrist did go through the singularity
    # Measured: 0.113 mm while sweeping (the waypoint velocity starts and stops).
    assert metrics["max_position_error_mm"] < 0.25, metrics["max_position_error_mm"]
    assert result.metrics(0.25)["max_position_error_mm"] < 0.05


@pytest.mark.parametrize(
    "costate",
    [
        "passes",
        pytest.param(
            "stationary",
            marks=pytest.mark.xfail(
                strict=True,
                reason="known limit of the costate='stationary' option (hence not the "
                "default): h = lq.stationary_costate(R, ...) right after "
                "the inner arm passes q2 = 0 on four_link_stretch gives a 2000 N m "
                "(saturated) command at t = 1.584 s, q = (-0.045, 0.093, 0.66, -1.45); "
                "costate='passes' peaks at 15.2 N m on the same path",
            ),
        ),
    ],
)
def test_lq_torque_stays_moderate_through_the_stretched_inner_arm(costate, scenario_map):
    scenario = scenario_map["four_link_stretch"]
    controller = _lq(scenario.arm, "planar", scenario.weights, scenario.extra, costate=costate)
    result = simulate(scenario.arm, controller, scenario.reference, scenario.q0, duration=1.7)
    peak = float(np.abs(result.command).max())
    assert peak < 100.0, f"peak |u_a| = {peak:.1f} N m (passes: 15.2 N m)"


def test_the_singular_four_link_path_reaches_the_stretched_inner_arm(scenario_map):
    scenario = scenario_map["four_link_stretch"]
    controller = _lq(scenario.arm, "planar", scenario.weights, scenario.extra)
    result = simulate(scenario.arm, controller, scenario.reference, scenario.q0, duration=3.0)
    assert np.abs(result.q[:, 1]).min() < 0.02, np.abs(result.q[:, 1]).min()


@pytest.mark.parametrize("kind", ["lq", "rr", "osc"])
def test_euler_chart_singularity_at_the_panda_nominal(kind, panda):
    q = np.array(panda.q_nominal)
    rotation = panda.frame_rotation(q)
    assert charts.singularity_measure(rotation, "zyz") < 1e-3  # θ = 0 of Z-Y-Z
    if kind == "lq":
        extra = default_extra(panda, "pose")
        controller = _lq(panda, "pose", LQ_WEIGHTS, extra)
    elif kind == "rr":
        controller = ResolvedRateController(panda, dt=DT)
    else:
        controller = OperationalSpaceController(panda, dt=DT)
    result = simulate(panda, controller, _hold_pose(panda, q), q, duration=0.2)
    metrics = result.metrics()
    assert metrics["all_finite"]
    assert metrics["max_position_error_mm"] < 1e-3
    assert set(result.chart) <= {"zyz", "rpy"}
    if kind == "lq":
        assert result.chart[0] == "rpy"


# ---------------------------------------------------------------- model error
MODEL_ERRORS = {
    "nominal": ({}, 0.25),
    "inertia x0.8": ({"plant": 0.8}, 0.25),
    "inertia x1.2": ({"plant": 1.2}, 0.25),
    "sensor noise": ({"noise": SensorNoise(1e-5, 1e-3, seed=1)}, 0.25),
    "disturbance": ({"disturbance": (20.0, 20.0, 2.0, 2.0)}, 1.0),
}


def _condition(arm, spec):
    kwargs = dict(spec)
    if "plant" in kwargs:
        kwargs["plant"] = arm.with_inertia_scaled(kwargs["plant"])
    if "disturbance" in kwargs:
        kwargs["disturbance"] = np.asarray(kwargs["disturbance"], dtype=float)
    return kwargs


@pytest.mark.parametrize("condition", list(MODEL_ERRORS))
def test_paper_experiment_error_stays_bounded_under_model_error(condition, four_link):
    spec, bound_mm = MODEL_ERRORS[condition]
    controller = paper.paper_controller(four_link, model=Moving())
    result = simulate(
        four_link,
        controller,
        paper.paper_reference(),
        paper.paper_initial_configuration(),
        duration=1.0,
        **_condition(four_link, spec),
    )
    metrics = result.metrics(paper.START_UP, "xy")
    assert metrics["all_finite"]
    assert metrics["max_position_error_mm"] < bound_mm, (
        f"{condition}: {metrics['max_position_error_mm']:.4f} mm >= {bound_mm} mm"
    )


@pytest.mark.parametrize("condition", ["inertia x0.8", "inertia x1.2", "disturbance"])
def test_paper_feedforward_error_stays_bounded_under_model_error(condition, four_link):
    spec, _ = MODEL_ERRORS[condition]
    controller = paper.paper_controller(four_link, model=Paper())
    result = simulate(
        four_link,
        controller,
        paper.paper_reference(),
        paper.paper_initial_configuration(),
        duration=1.0,
        **_condition(four_link, spec),
    )
    value = result.metrics(paper.START_UP, "xy")["max_position_error_mm"]
    assert value < 5.0, f"{condition}: {value:.3f} mm (measured 3.75-4.00 mm)"


@pytest.mark.parametrize(
    ("condition", "spec"),
    [
        ("inertia x0.8", {"plant": 0.8}),
        ("inertia x1.2", {"plant": 1.2}),
        ("sensor noise", {"noise": SensorNoise(1e-5, 1e-3, seed=1)}),
        ("disturbance", {"disturbance": (5.0, 5.0, 5.0, 1.0, 1.0, 1.0)}),
    ],
)
def test_ur5_circle_error_stays_bounded_under_model_error(condition, spec, ur5):
    q0 = np.array(ur5.q_nominal)
    placement = ur5.frame_placement(q0)
    reference = Circle(
        placement.translation - np.array([0.1, 0.0, 0.0]), 0.1, 2.0, ramp_time=0.5
    ).with_orientation(placement.rotation)
    result = simulate(ur5, _ur5_lq(ur5), reference, q0, duration=1.5, **_condition(ur5, spec))
    metrics = result.metrics()
    assert metrics["all_finite"]
    assert metrics["max_position_error_mm"] < 0.25, (condition, metrics["max_position_error_mm"])
    assert metrics["max_orientation_error_rad"] < 1e-3, metrics["max_orientation_error_rad"]


# ------------------------------------------------- out of reach, far starts
@pytest.mark.parametrize("controller_kind", ["warm", "exact", "rr", "osc"])
def test_reference_out_of_reach_keeps_torques_within_limits(controller_kind, four_link):
    reference = ConstantPose([3.0, 0.5, 0.0])  # the arm reaches 2.2 m
    if controller_kind in ("warm", "exact"):
        controller = _four_link_lq(four_link, controller_kind)
    elif controller_kind == "rr":
        controller = ResolvedRateController(four_link, coordinates="planar", dt=DT)
    else:
        controller = OperationalSpaceController(four_link, coordinates="planar", dt=DT)
    duration = 0.2 if controller_kind == "exact" else 0.5  # the exact scheme solves a DARE per step
    result = simulate(
        four_link, controller, reference, paper.paper_initial_configuration(), duration=duration
    )
    assert result.metrics()["all_finite"] and not result.diverged
    assert np.all(np.abs(result.command) <= four_link.effort_limits + 1e-9)


@pytest.mark.parametrize("controller_kind", ["warm", "exact", "rr", "osc"])
def test_start_far_from_the_reference_saturates_without_nan(controller_kind, ur5):
    q0 = np.array(ur5.q_nominal)
    placement = ur5.frame_placement(q0)
    target = ConstantPose(
        placement.translation + np.array([-0.3, 0.3, 0.2]),
        pin.exp3(np.array([0.0, 0.0, 0.8])) @ placement.rotation,
    )
    if controller_kind in ("warm", "exact"):
        controller = _ur5_lq(ur5, controller_kind)
    elif controller_kind == "rr":
        controller = ResolvedRateController(ur5, dt=DT)
    else:
        controller = OperationalSpaceController(ur5, dt=DT)
    duration = 0.2 if controller_kind == "exact" else 0.5  # the exact scheme solves a DARE per step
    result = simulate(ur5, controller, target, q0, duration=duration)
    assert result.metrics()["all_finite"]
    at_limit = np.abs(result.command) >= ur5.effort_limits * (1 - 1e-9)
    assert np.all(np.abs(result.command) <= ur5.effort_limits + 1e-9)
    if controller_kind != "rr":  # the IK's own gain limits the RR's joint reference
        assert at_limit.any(), "expected the torque limits to be reached"


# ------------------------------------------------------------ property based
def _fd_angle_rates(arm, q, direction, chart, h):
    plus = arm.pose(pin.integrate(arm.model, q, h * direction), chart=chart)
    minus = arm.pose(pin.integrate(arm.model, q, -h * direction), chart=chart)
    delta = plus - minus
    delta[3:] = charts.wrap_angle(delta[3:])
    return delta / (2 * h)


def _check_pose_jacobian(arm, q, direction, chart):
    measure = charts.singularity_measure(arm.frame_rotation(q), chart)
    if measure < 1e-3:
        return  # the chart's own singularity: J's angle rows do not exist
    h = 1e-6 * min(1.0, measure)
    analytic = arm.pose_jacobian(q, chart=chart) @ direction
    numeric = _fd_angle_rates(arm, q, direction, chart, h)
    scale = max(1.0, float(np.abs(analytic).max()))
    tolerance = 1e-5 * scale / measure
    error = float(np.abs(analytic - numeric).max())
    assert error < tolerance, (
        f"pose_jacobian vs central differences: {error:.3g} >= {tolerance:.3g} "
        f"(chart {chart}, measure {measure:.3g}, q {q})"
    )


_unit = st.lists(st.floats(-1.0, 1.0), min_size=7, max_size=7).filter(
    lambda values: np.linalg.norm(values) > 0.1
)


@settings(derandomize=True, max_examples=40, deadline=None)
@given(
    perturbation=st.lists(st.floats(-0.05, 0.05), min_size=7, max_size=7),
    direction=_unit,
)
def test_pose_jacobian_near_the_zyz_singularity(panda, perturbation, direction):
    """Panda near its nominal, where the tool z axis is vertical (θ = 0 of Z-Y-Z)."""
    q = np.array(panda.q_nominal) + np.asarray(perturbation) * np.array(
        [0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0]
    )  # joints 2, 4, 6 tilt the tool; 1, 3, 5, 7 keep it vertical
    d = np.asarray(direction) / np.linalg.norm(direction)
    _check_pose_jacobian(panda, q, d, "zyz")
    _check_pose_jacobian(panda, q, d, "rpy")


@settings(derandomize=True, max_examples=40, deadline=None)
@given(
    name=st.sampled_from(["ur5", "panda"]),
    side=st.lists(st.booleans(), min_size=7, max_size=7),
    inset=st.floats(0.0, 1e-3),
    fraction=st.lists(st.floats(0.05, 0.95), min_size=7, max_size=7),
    direction=_unit,
)
def test_pose_jacobian_near_joint_limits(name, side, inset, fraction, direction):
    arm = _ARMS[name]
    nv = arm.nv
    lower = np.maximum(arm.lower_limits, -np.pi)
    upper = np.minimum(arm.upper_limits, np.pi)
    span = upper - lower
    q = lower + np.asarray(fraction[:nv]) * span
    at_limit = np.asarray(side[:nv])
    first = slice(0, min(3, nv))  # three joints pinned at a limit
    q[first] = np.where(
        at_limit[first], upper[first] - inset * span[first], lower[first] + inset * span[first]
    )
    d = np.asarray(direction[:nv])
    d = d / max(np.linalg.norm(d), 1e-12)
    for chart in ("zyz", "rpy"):
        _check_pose_jacobian(arm, q, d, chart)


_ARMS = {"ur5": load_arm("ur5"), "panda": load_arm("panda")}


@settings(derandomize=True, max_examples=25, deadline=None)
@given(q2=st.floats(-1e-2, 1e-2), direction=st.lists(st.floats(-1, 1), min_size=4, max_size=4))
def test_coordinate_jacobian_near_the_stretched_inner_arm(four_link, q2, direction):
    """x1A = [hand xy, hand - link2_end xy] near q2 = 0, against central differences."""
    coordinate_map = CoordinateMap(
        four_link, TaskCoordinates("planar"), (RelativePosition("hand", "link2_end", "xy"),)
    )
    q = np.array([0.2, q2, 1.0, -1.2])
    d = np.asarray(direction)
    if np.linalg.norm(d) < 1e-3:
        return
    h = 1e-6
    analytic = coordinate_map.compute(q).jacobian @ d
    numeric = (coordinate_map.compute(q + h * d).x1 - coordinate_map.compute(q - h * d).x1) / (
        2 * h
    )
    np.testing.assert_allclose(analytic, numeric, atol=1e-7)


# ---------------------------------------------------------------- bad inputs
_write = write_urdf_text


def _bad_input_cases(tmp_path, four_link, ur5):
    q = np.array(ur5.q_nominal)
    sample = _hold_pose(ur5, q).sample(0.0)
    lq = _ur5_lq(ur5)
    nan_q = q.copy()
    nan_q[0] = np.nan
    preview = _lq(ur5, "pose", LQ_WEIGHTS, (), "preview", horizon=50)
    window = _hold_pose(ur5, q).window(0.0, DT, 10)
    malformed = _write(tmp_path, "malformed.urdf", "<robot name='x'><link name='a'>")
    empty = _write(tmp_path, "empty.urdf", "<robot name='x'></robot>")
    return [
        ("malformed URDF", lambda: load_arm(malformed), URDFError, "not well-formed"),
        ("URDF without links", lambda: load_arm(empty), URDFError, "no links"),
        (
            "missing URDF",
            lambda: load_arm(tmp_path / "nope.urdf"),
            URDFNotFoundError,
            "no URDF file",
        ),
        ("unknown robot", lambda: load_arm("no_such_robot"), UnknownRobotError, "catalog"),
        ("unknown tip", lambda: load_arm("ur5", tip="no_link"), FrameNotFoundError, "exist are"),
        ("tip above base", lambda: load_arm("ur5", base="tool0", tip="base_link"), ChainError, ""),
        (
            "unknown task frame",
            lambda: _lq(ur5, TaskCoordinates("pose", "no_frame"), LQ_WEIGHTS),
            FrameNotFoundError,
            "tool0",
        ),
        (
            "NaN in q",
            lambda: lq.step_reference(nan_q, np.zeros(6), sample),
            NonFiniteError,
            "q must be finite",
        ),
        (
            "inf in v",
            lambda: lq.step_reference(q, np.full(6, np.inf), sample),
            NonFiniteError,
            "v must be finite",
        ),
        (
            "NaN in a reference",
            lambda: ReferenceSample(0.0, [np.nan, 0, 0], np.zeros(3)),
            NonFiniteError,
            "position must be finite",
        ),
        (
            "NaN in r2",
            lambda: lq.step(q, np.zeros(6), (np.zeros(3), np.eye(3)), np.full(6, np.nan)),
            NonFiniteError,
            "r2",
        ),
        (
            "NaN in weights",
            lambda: _lq(ur5, "pose", Weights(np.nan, 1.0, 1.0)),
            WeightError,
            "finite",
        ),
        (
            "inf in weights",
            lambda: _lq(ur5, "pose", Weights(1.0, np.inf, 1.0)),
            WeightError,
            "finite",
        ),
        (
            "q of the wrong shape",
            lambda: lq.step_reference(q[:4], np.zeros(6), sample),
            ShapeError,
            r"shape \(6,\)",
        ),
        (
            "v of the wrong shape",
            lambda: lq.step_reference(q, np.zeros(7), sample),
            ShapeError,
            r"shape \(6,\)",
        ),
        (
            "r2 of the wrong shape",
            lambda: lq.step(q, np.zeros(6), (np.zeros(3), np.eye(3)), np.zeros(5)),
            ShapeError,
            "r2",
        ),
        (
            "weights of the wrong shape",
            lambda: _lq(ur5, "pose", Weights(np.ones(4), 1.0, 1.0)),
            WeightError,
            r"\(6,\)",
        ),
        (
            "pose reference without orientation",
            lambda: lq.step_reference(
                q, np.zeros(6), ReferenceSample(0.0, np.zeros(3), np.zeros(3))
            ),
            ShapeError,
            "orientation",
        ),
        (
            "dt = 0",
            lambda: _lq(ur5, "pose", LQ_WEIGHTS, dt=0.0),
            ParameterError,
            "dt must be a positive",
        ),
        (
            "dt < 0",
            lambda: _lq(ur5, "pose", LQ_WEIGHTS, dt=-1e-3),
            ParameterError,
            "dt must be a positive",
        ),
        (
            "zero torque weight",
            lambda: _lq(ur5, "pose", Weights(1.0, 1.0, 0.0)),
            WeightError,
            "torque weight P must be > 0",
        ),
        (
            "negative torque weight",
            lambda: _lq(ur5, "pose", Weights(1.0, 1.0, -1.0)),
            WeightError,
            "torque weight P must be > 0",
        ),
        (
            "preview window too short",
            lambda: preview.step_reference(q, np.zeros(6), window),
            PreviewWindowError,
            "needs 51 reference samples",
        ),
        (
            "preview without horizon",
            lambda: _lq(ur5, "pose", LQ_WEIGHTS, (), "preview"),
            ParameterError,
            "horizon",
        ),
        (
            "unknown riccati mode",
            lambda: _lq(ur5, "pose", LQ_WEIGHTS, (), "fast"),
            ParameterError,
            "must be one of",
        ),
        (
            "too many coordinates",
            lambda: _lq(four_link, "pose", Weights.paper()),
            NoStationarySolutionError,
            "coordinates",
        ),
    ]


def test_bad_inputs_raise_named_errors_with_a_message(tmp_path, four_link, ur5):
    failures = []
    for label, call, error, message in _bad_input_cases(tmp_path, four_link, ur5):
        try:
            call()
        except error as raised:
            assert isinstance(raised, CartesianLQError), label
            if message and not re.search(message, str(raised)):
                failures.append(f"{label}: message {str(raised)[:200]!r} lacks {message!r}")
        except Exception as raised:  # collect and report every case
            failures.append(f"{label}: raised {type(raised).__name__}: {raised}")
        else:
            failures.append(f"{label}: did not raise {error.__name__}")
    assert not failures, "\n".join(failures)


def test_a_missing_mesh_is_not_an_error_for_control(tmp_path):
    urdf = _write(
        tmp_path,
        "mesh.urdf",
        """<robot name="m">
  <link name="base"/>
  <link name="l1">
    <visual><geometry><mesh filename="does_not_exist.dae"/></geometry></visual>
    <inertial><mass value="1"/><origin xyz="0.5 0 0"/>
      <inertia ixx="0.01" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="l2">
    <visual><geometry><mesh filename="package://nowhere/missing.stl"/></geometry></visual>
    <inertial><mass value="1"/><origin xyz="0.5 0 0"/>
      <inertia ixx="0.01" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="l2"/><child link="tip"/>
    <origin xyz="1 0 0"/></joint>
</robot>""",
    )
    arm = load_arm(urdf)  # a MeshWarning is allowed, an error is not
    controller = CartesianLQController(
        arm, coordinates="planar", dt=DT, weights=Weights(1e4, 1e2, 1.0)
    )
    q = np.array([0.3, 0.6])
    command = controller.step(q, np.zeros(2), arm.frame_position(q)[:2], [0.0, 0.0])
    assert np.all(np.isfinite(command)) and math.isfinite(float(command[0]))
