"""The accelerating model's next-sample estimate: ṙ2 from the window's next sample.

* the estimate is the forward difference (r2(k+1) − r2(k)) / dt in chart coordinates,
  from the first sample on and across a chart switch, with J̇q̇ still the backward one;
* independent check: on a non-redundant arm at rest the first command's joint
  acceleration M⁻¹(u − g) tends to J⁻¹ a of the reference's acceleration a as the
  torque weight falls (the backward estimates give q̈ = 0 there: they have seen no
  motion yet);
* the step takes a window of two samples and says so when it gets one;
* closed loop, the comparison's UR5 wrist sweep (whose σ(t) = (1 − cos πt/T)/2 starts
  with a step of acceleration): below RR+PD's peak torque at a smaller error than the
  backward estimate's.

Both implementations, and the allocation-free step, are replayed against each other in
tests/test_fast_path.py (``WARM_VARIANTS``, the chart switches, the restart).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import typed_options

from cartesian_lq.controller import Accelerating, CartesianLQController, Preview, SchemeError
from cartesian_lq.controller.numpy_step import _task_acceleration
from cartesian_lq.controller.state import ServoState
from cartesian_lq.errors import ParameterError, PreviewWindowError
from cartesian_lq.studies import comparison
from cartesian_lq.weights import Weights

DT = 1e-3


def _controller(
    arm, coordinates="pose", torque=0.01, joint_velocity=0.0, **options
) -> CartesianLQController:
    """The comparison's weights (and a joint velocity weight for a redundant arm's task)."""
    return CartesianLQController(
        arm,
        coordinates=coordinates,
        dt=DT,
        weights=Weights(task=1e8, velocity=1e4, torque=torque, joint_velocity=joint_velocity),
        extra=(),
        **typed_options({"acceleration_estimate": "next_sample", **options}),
    )


def test_the_estimate_is_the_forward_difference_from_the_first_sample(panda):
    config = _controller(panda, "position", joint_velocity=1.0, implementation="numpy").config
    rng = np.random.default_rng(4)
    r2, r2_next, r2_1, r2_2 = rng.standard_normal((4, 3))
    J, J_1, J_2 = rng.standard_normal((3, 3, panda.nv))
    v = rng.standard_normal(panda.nv)
    forward = (r2_next - r2) / DT
    drift = (3 * J - 4 * J_1 + J_2) @ v / (2 * DT)
    tolerance = 1e-12 * np.abs(forward).max()
    first = ServoState("zyz")
    two = ServoState("zyz", previous=(r2_1, J_1), before=(r2_2, J_2))
    a_first = _task_acceleration(config, first, False, r2, J, v, r2_next)
    a_two = _task_acceleration(config, two, False, r2, J, v, r2_next)
    a_switched = _task_acceleration(config, two, True, r2, J, v, r2_next)
    assert np.abs(a_first - forward).max() <= tolerance  # no sample seen: still known
    assert np.abs(a_two - (forward - drift)).max() <= tolerance  # ṙ2 forward, J̇q̇ backward
    assert np.abs(a_switched - forward).max() <= tolerance  # no J of this chart before
    assert config.samples == 2 and config.window and not config.preview


@pytest.mark.parametrize("implementation", ["compiled", "numpy"])
def test_the_first_command_accelerates_the_joints_as_the_reference_asks(ur5, implementation):
    """At rest at a regular pose, a reference accelerating at a = (3 m/s² linear and 6
    rad/s² angular, mixed axes): M⁻¹(u − g) → J⁻¹ a as P falls; the backward estimate's
    first command is u = g (q̈ = 0).

    Measured: relative error of q̈ 1.2e-2 at P = 0.01, 3.3e-4 at P = 1e-4.
    """
    q = np.array(ur5.q_nominal)
    q[4] = 0.8  # wrist_2 away from its singularity
    v = np.zeros(ur5.nv)
    pose = ur5.frame_placement(q)
    a = np.array([0.3, -0.2, 0.4, 1.0, -2.0, 1.5])  # [m/s², rad/s²], base axes
    r2 = np.stack([np.zeros(6), DT * a])  # (2, 6): at rest now, then the next sample
    rotation = pin.exp3(0.5 * DT * DT * a[3:]) @ pose.rotation
    poses = np.stack(
        [pose.homogeneous, pin.SE3(rotation, pose.translation + 0.5 * DT * DT * a[:3]).homogeneous]
    )
    data = ur5.create_data()
    gravity = pin.computeGeneralizedGravity(ur5.model, data, q)
    M = pin.crba(ur5.model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    exact = np.linalg.solve(ur5.frame_jacobian(q), a)
    errors = []
    for torque in (1e-2, 1e-4):
        controller = _controller(ur5, torque=torque, limits="off", implementation=implementation)
        u = controller.step(q, v, poses, r2)
        errors.append(np.abs(np.linalg.solve(M, u - gravity) - exact).max() / np.abs(exact).max())
    assert errors[1] <= 1e-3 and errors[1] <= 0.05 * errors[0], errors
    backward = _controller(ur5, limits="off", implementation=implementation)
    backward = backward.with_options(model=Accelerating(estimate="second_order"))
    u = backward.step(q, v, poses[0], r2[0])
    assert np.abs(u - gravity).max() <= 1e-9 * np.abs(gravity).max()


def test_the_step_takes_the_current_and_the_next_sample(ur5):
    controller = _controller(ur5)
    assert controller.needs_window and controller.horizon == 1
    assert controller.model.estimate == "next_sample"
    q = np.array(ur5.q_nominal)
    pose = ur5.frame_placement(q)
    with pytest.raises(PreviewWindowError, match=r"next_sample.*needs a window of poses"):
        controller.step(q, np.zeros(ur5.nv), pose, np.zeros(6))
    one = np.zeros((1, 6))
    with pytest.raises(PreviewWindowError, match=r"next_sample.*needs 2 reference samples, got 1"):
        controller.step(q, np.zeros(ur5.nv), pose.homogeneous[None], one)
    plain = controller.with_options(model=Accelerating(estimate="first_order"))
    assert not plain.needs_window and plain.horizon is None


def test_the_next_sample_needs_the_accelerating_model_and_no_preview(ur5):
    with pytest.raises(ParameterError, match="acceleration_estimate='next_sample' needs"):
        _controller(ur5, feedforward="moving")
    with pytest.raises(SchemeError, match=r"Accelerating\(\) with a Preview"):
        _controller(ur5, feedforward="accelerating", riccati=Preview(5))


@pytest.fixture(scope="module")
def ur5_wrist():
    return {s.name: s for s in comparison.scenarios()}["ur5_wrist"]


def test_the_wrist_sweep_starts_below_the_baselines_peak_torque(ur5_wrist):
    """The first 0.1 s of ``ur5_wrist`` (its peak torques are there, on the shoulder).

    Measured: next-sample 30.91655 N m at 3.1e-6 mm; second-order 30.91715 N m at
    6.7e-5 mm (its torque peaks at t = 5 ms, catching up the first sample's lag);
    RR+PD 30.91665 N m at its second sample.
    """
    runs = {
        name: ur5_wrist.run(comparison.make_controller(name, ur5_wrist), duration=0.1)
        for name in ("LQ next-sample", "LQ accelerating", "RR+PD")
    }
    peak = {name: float(np.abs(run.command).max()) for name, run in runs.items()}
    error = {
        name: float(np.linalg.norm(run.position_error, axis=1).max()) for name, run in runs.items()
    }
    assert peak["LQ next-sample"] < peak["RR+PD"] < peak["LQ accelerating"], peak
    assert error["LQ next-sample"] <= 0.1 * error["LQ accelerating"], error
    assert error["LQ next-sample"] <= 0.1 * error["RR+PD"], error
