"""Tests of the classical baselines: resolved-rate + computed torque, and OSC."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from cartesian_lq import (
    CartesianLQError,
    FrameNotFoundError,
    NonFiniteError,
    ParameterError,
    ShapeError,
    TaskCoordinates,
    load_arm,
)
from cartesian_lq.references import Circle, ConstantPose, ReferenceSample
from cartesian_lq.simulation import simulate
from cartesian_lq.studies import paper
from cartesian_lq.studies.baselines import (
    OperationalSpaceController,
    ResolvedRateController,
    damped_pseudoinverse,
    damped_task_inertia,
    task_error,
)

BASELINES = (ResolvedRateController, OperationalSpaceController)
DT = 1e-3


def _hold(arm, q, pose: bool) -> ReferenceSample:
    placement = arm.frame_placement(q)
    if pose:
        return ReferenceSample(
            0.0, placement.translation, np.zeros(3), placement.rotation, np.zeros(3)
        )
    return ReferenceSample(0.0, placement.translation, np.zeros(3))


# ------------------------------------------------------------------ tracking
@pytest.mark.parametrize("cls", BASELINES, ids=lambda c: c.__name__)
def test_tracks_a_pose_circle_on_ur5(cls, ur5):
    q0 = np.array(ur5.q_nominal)
    placement = ur5.frame_placement(q0)
    reference = Circle(
        placement.translation - np.array([0.1, 0.0, 0.0]), 0.1, 2.0, ramp_time=0.5
    ).with_orientation(placement.rotation)
    controller = cls(ur5, coordinates="pose", dt=DT)
    result = simulate(ur5, controller, reference, q0, duration=1.5)
    metrics = result.metrics()
    # Measured: RR+PD 0.013 mm, OSC 0.004 mm; orientation < 2e-6 rad.
    assert metrics["max_position_error_mm"] < 0.1, metrics["max_position_error_mm"]
    assert metrics["max_orientation_error_rad"] < 1e-4, metrics["max_orientation_error_rad"]
    assert metrics["all_finite"] and metrics["saturated_fraction"] == 0.0


@pytest.mark.parametrize("cls", BASELINES, ids=lambda c: c.__name__)
def test_tracks_the_paper_reference_on_four_link(cls, four_link):
    controller = cls(four_link, coordinates="planar", dt=DT)
    result = simulate(
        four_link,
        controller,
        paper.paper_reference(),
        paper.paper_initial_configuration(),
        duration=0.6,
    )
    overall = result.metrics(0.0, "xy")
    steady = result.metrics(paper.START_UP, "xy")
    # Measured: max 0.77 mm (the start, where the reference velocity steps), RMS 0.17 mm.
    assert overall["max_position_error_mm"] < 1.0, overall["max_position_error_mm"]
    assert steady["max_position_error_mm"] < 0.5, steady["max_position_error_mm"]
    assert overall["all_finite"]


# ----------------------------------------------------- zero command at rest
@pytest.mark.parametrize("cls", BASELINES, ids=lambda c: c.__name__)
@pytest.mark.parametrize(
    ("name", "kind", "seed"),
    [("four_link_planar", "planar", None), ("ur5", "pose", 3), ("panda", "pose", None)],
)
def test_only_gravity_compensation_at_rest_on_the_reference(cls, name, kind, seed):
    arm = load_arm(name)
    if seed is None:  # redundant arms: at the posture target, else the posture acts
        q = np.array(arm.q_nominal)
    else:
        q = arm.random_configuration(np.random.default_rng(seed), margin=0.2)
    controller = cls(arm, coordinates=kind, dt=DT)
    command = controller.step_reference(q, np.zeros(arm.nv), _hold(arm, q, kind == "pose"))
    gravity = arm.gravity(q)
    np.testing.assert_allclose(command, gravity, atol=1e-8 * max(1.0, np.abs(gravity).max()))
    assert np.allclose(controller.diagnostics.error, 0.0, atol=1e-12)


# ----------------------------------------------------------------- pieces
def test_osc_drift_matches_finite_differences(panda):
    controller = OperationalSpaceController(panda, coordinates="pose", dt=DT)
    rng = np.random.default_rng(0)
    q = panda.random_configuration(rng, margin=0.1)
    v = rng.normal(size=panda.nv)
    controller._kinematics(q)
    drift = controller._drift(q, v)
    h = 1e-6
    J_plus = panda.frame_jacobian(pin.integrate(panda.model, q, h * v))
    J_minus = panda.frame_jacobian(pin.integrate(panda.model, q, -h * v))
    expected = (J_plus - J_minus) @ v / (2 * h)
    np.testing.assert_allclose(drift, expected, atol=1e-6)


def test_damped_pseudoinverse_is_exact_away_from_singularities_and_bounded_at_them():
    J = np.array([[1.0, 0.0, 0.0], [0.0, 0.5, 0.0]])
    pinv, lam, sigma_min, N = damped_pseudoinverse(J, damping=0.05, singular_region=0.05)
    np.testing.assert_allclose(pinv, np.linalg.pinv(J), atol=1e-14)
    assert lam == 0.0 and sigma_min == 0.5
    np.testing.assert_allclose(N, np.diag([0.0, 0.0, 1.0]), atol=1e-14)
    singular = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    pinv, lam, sigma_min, _ = damped_pseudoinverse(singular, damping=0.05, singular_region=0.05)
    assert lam == pytest.approx(0.05) and sigma_min == 0.0
    assert np.all(np.isfinite(pinv)) and np.abs(pinv).max() <= 1.0 + 1e-12


def test_damped_task_inertia_is_exact_away_from_singularities_and_bounded_at_them():
    A = np.array([[2.0, 0.1], [0.1, 0.01]])  # mixed scales, well conditioned after scaling
    Lambda, mu, s_min = damped_task_inertia(A, damping=0.02, singular_region=0.02)
    assert mu == 0.0 and s_min > 0.02
    np.testing.assert_allclose(Lambda, np.linalg.inv(A), rtol=1e-12)
    singular = np.array([[1.0, 1.0], [1.0, 1.0]])
    Lambda, mu, s_min = damped_task_inertia(singular, damping=0.02, singular_region=0.02)
    assert s_min == pytest.approx(0.0, abs=1e-12) and mu == pytest.approx(0.02)
    assert np.all(np.isfinite(Lambda)) and np.abs(Lambda).max() < 1.0
    zero_row = np.diag([1.0, 0.0])  # a task row the arm cannot move at all
    Lambda, _, _ = damped_task_inertia(zero_row, damping=0.02, singular_region=0.02)
    assert np.all(np.isfinite(Lambda))


def test_task_error_uses_the_log_map():
    task = TaskCoordinates("pose")
    angle = 0.3
    R = pin.exp3(np.array([0.0, 0.0, angle]))
    error = task_error(task, np.ones(3), R, np.zeros(3), np.eye(3))
    np.testing.assert_allclose(error, [1.0, 1.0, 1.0, 0.0, 0.0, angle], atol=1e-14)
    planar = task_error(TaskCoordinates("planar"), np.ones(3), R, np.zeros(3), None)
    assert planar.shape == (2,)


@pytest.mark.parametrize("cls", BASELINES, ids=lambda c: c.__name__)
def test_interface_for_the_simulator(cls, ur5):
    controller = cls(ur5, coordinates="pose", dt=DT)
    assert controller.needs_window is False and controller.horizon is None
    assert controller.diagnostics is None
    assert controller.coordinates.size == 6 and controller.task.kind == "pose"
    q = np.array(ur5.q_nominal)
    controller.step_reference(q, np.zeros(6), _hold(ur5, q, True))
    diagnostics = controller.diagnostics
    assert diagnostics.chart in ("zyz", "rpy")
    assert diagnostics.error.shape == (6,) and diagnostics.saturated.shape == (6,)
    controller.reset()
    assert controller.diagnostics is None


@pytest.mark.parametrize("cls", BASELINES, ids=lambda c: c.__name__)
def test_command_is_saturated_far_from_the_reference(cls, ur5):
    q = np.array(ur5.q_nominal)
    placement = ur5.frame_placement(q)
    far = ConstantPose(placement.translation + np.array([0.4, 0.3, -0.2]), placement.rotation)
    controller = cls(ur5, coordinates="pose", dt=DT)
    command = controller.step_reference(q, np.zeros(6), far.sample(0.0))
    assert np.all(np.abs(command) <= ur5.effort_limits + 1e-12)
    result = simulate(ur5, cls(ur5, coordinates="pose", dt=DT), far, q, duration=0.3)
    metrics = result.metrics()
    assert metrics["all_finite"]
    peak = np.asarray(metrics["peak_torque_Nm"])
    assert np.all(peak <= ur5.effort_limits + 1e-9), peak


# -------------------------------------------------------------- bad input
@pytest.mark.parametrize("cls", BASELINES, ids=lambda c: c.__name__)
def test_bad_inputs_raise_named_errors(cls, ur5):
    q = np.array(ur5.q_nominal)
    sample = _hold(ur5, q, True)
    controller = cls(ur5, coordinates="pose", dt=DT)
    bad_q = q.copy()
    bad_q[2] = np.nan
    with pytest.raises(NonFiniteError, match="q must be finite"):
        controller.step_reference(bad_q, np.zeros(6), sample)
    with pytest.raises(NonFiniteError, match="v must be finite"):
        controller.step_reference(q, np.full(6, np.inf), sample)
    with pytest.raises(ShapeError, match=r"q must have shape \(6,\)"):
        controller.step_reference(q[:5], np.zeros(6), sample)
    with pytest.raises(ShapeError, match="orientation"):
        controller.step_reference(q, np.zeros(6), ReferenceSample(0.0, np.zeros(3), np.zeros(3)))
    with pytest.raises(ParameterError, match="ReferenceSample"):
        controller.step_reference(q, np.zeros(6), (np.zeros(3), np.zeros(3)))
    for dt in (0.0, -1e-3, np.nan):
        with pytest.raises(ParameterError, match="dt must be a positive"):
            cls(ur5, dt=dt)
    with pytest.raises(FrameNotFoundError, match="tool0"):
        cls(ur5, coordinates=TaskCoordinates("pose", "no_such_frame"), dt=DT)
    with pytest.raises(ParameterError, match="must be one of"):
        cls(ur5, coordinates="orientation", dt=DT)
    with pytest.raises(ParameterError, match="natural_frequency"):
        cls(ur5, dt=DT, natural_frequency=-1.0)
    with pytest.raises(ShapeError, match="posture"):
        cls(ur5, dt=DT, posture=np.zeros(3))
    assert issubclass(NonFiniteError, CartesianLQError)


def test_resolved_rate_rejects_an_unstable_ik_gain(ur5):
    with pytest.raises(ParameterError, match="ik_gain"):
        ResolvedRateController(ur5, dt=0.1, ik_gain=50.0)


def test_resolved_rate_scales_the_joint_reference_to_the_velocity_limits(ur5):
    q = np.array(ur5.q_nominal)
    placement = ur5.frame_placement(q)
    far = ReferenceSample(
        0.0,
        placement.translation + np.array([1.0, 0.0, 0.0]),
        np.zeros(3),
        placement.rotation,
        np.zeros(3),
    )
    controller = ResolvedRateController(ur5, dt=DT, ik_gain=500.0)
    controller.step_reference(q, np.zeros(6), far)
    _, v_d = controller.joint_reference
    assert np.all(np.abs(v_d) <= ur5.velocity_limits * (1 + 1e-12))
    assert controller.diagnostics.speed_scale < 1.0
