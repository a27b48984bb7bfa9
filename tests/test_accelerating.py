"""The accelerating reference model: the task's acceleration in the LQ model.

* :func:`cartesian_lq.lq.accelerating_passes` and
  :func:`~cartesian_lq.lq.stationary_accelerating_costate` against a long backward
  recursion of (14) with linearly growing s(j), c(j) (an independent computation);
* the controller's backward differences against Pinocchio's classical acceleration
  (J̇q̇) and an analytic reference; the second-order estimate's error falls as dt²
  (the first-order one's as dt), and its start rule;
* with no acceleration term the accelerating model is the moving model, step by step;
* closed loop: the error of a short circle falls, at the same peak torque.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg

from cartesian_lq import lq
from cartesian_lq.apps.track import run_track
from cartesian_lq.controller import (
    DEFAULT_FEEDFORWARD,
    CartesianLQController,
    Preview,
    SchemeError,
    Warm,
    default_feedforward,
)
from cartesian_lq.controller.reference_step import _task_acceleration
from cartesian_lq.controller.state import ServoState
from cartesian_lq.defaults import default_extra, default_weights
from cartesian_lq.errors import CartesianLQDeprecationWarning, ParameterError
from cartesian_lq.simulation import simulate


def _random_problem(seed: int, nx: int = 4, nu: int = 2):
    rng = np.random.default_rng(seed)
    Phi = np.eye(nx) + 0.1 * rng.standard_normal((nx, nx))
    Gamma = rng.standard_normal((nx, nu))
    L = rng.standard_normal((nx, nx))
    Qbar = L @ L.T + np.eye(nx)
    P = np.diag(rng.uniform(0.5, 2.0, nu))
    s, c, ds, dc = (rng.standard_normal(nx) for _ in range(4))
    return Phi, Gamma, Qbar, P, s, c, ds, dc


def _recursion_h1(R, Phi, Gamma, P, s, c, ds, dc, horizon, decay=1.0):
    """h(1) of (14) run backward from h(horizon) = 0 with s(j) = s + sigma(j) ds, etc.

    sigma(j) = 1 + decay + ... + decay^(j-1) (j for decay = 1), summed term by term.
    """
    K = np.linalg.solve(P + Gamma.T @ R @ Gamma, Gamma.T @ R @ Phi)
    A_cl = Phi - Gamma @ K
    sigma = np.concatenate(([0.0], np.cumsum(decay ** np.arange(horizon))))
    h = np.zeros(Phi.shape[0])
    for j in range(horizon - 1, 0, -1):
        h = A_cl.T @ (h + R @ (c + sigma[j] * dc)) + s + sigma[j] * ds
    return h, A_cl


@pytest.mark.parametrize(("seed", "decay"), [(0, 1.0), (1, 1.0), (2, 1.0), (0, 0.9), (1, 0.5)])
def test_stationary_accelerating_costate_is_the_limit_of_the_growing_recursion(seed, decay):
    Phi, Gamma, Qbar, P, s, c, ds, dc = _random_problem(seed)
    R = scipy.linalg.solve_discrete_are(Phi, Gamma, Qbar, P)
    h1, beta = lq.stationary_accelerating_costate(R, Phi, Gamma, P, s, c, ds, dc, decay=decay)
    expected, A_cl = _recursion_h1(R, Phi, Gamma, P, s, c, ds, dc, horizon=4000, decay=decay)
    rho = max(abs(np.linalg.eigvals(A_cl)))
    assert rho < 0.99, f"test problem too slow to converge in the horizon: rho = {rho}"
    scale = np.abs(expected).max()
    assert np.abs(h1 - expected).max() <= 1e-9 * scale, (h1, expected)
    if decay == 1.0:  # the slope is the costate of (ds, dc): (I - A_cl^T) beta = ...
        expected_beta = lq.stationary_costate(R, Phi, Gamma, P, ds, dc)
        assert np.allclose(beta, expected_beta, rtol=0.0, atol=1e-12 * scale)


@pytest.mark.parametrize(("seed", "decay"), [(0, 1.0), (1, 0.8)])
def test_accelerating_passes_keep_the_fixed_point_and_reduce_to_warm_passes(seed, decay):
    Phi, Gamma, Qbar, P, s, c, ds, dc = _random_problem(seed)
    R = scipy.linalg.solve_discrete_are(Phi, Gamma, Qbar, P)
    h1, beta = lq.stationary_accelerating_costate(R, Phi, Gamma, P, s, c, ds, dc, decay=decay)
    # the fixed point: alpha = h(1) - beta at the current sample gives h(1), beta again
    R_out, h_out, g_out = lq.accelerating_passes(
        R, h1 - beta, beta, Phi, Gamma, Qbar, P, s, c, ds, dc, iterations=3, decay=decay
    )
    scale = np.abs(h1).max()
    assert np.abs(R_out - R).max() <= 1e-9 * np.abs(R).max()
    assert np.abs(h_out - h1).max() <= 1e-9 * scale, (h_out, h1)
    assert np.abs(g_out - beta).max() <= 1e-9 * np.abs(beta).max(), (g_out, beta)
    # no growth: the same R, h as the paper's passes, and a zero slope
    zero = np.zeros_like(s)
    h0 = np.random.default_rng(seed).standard_normal(s.size)
    R_a, h_a, g_a = lq.accelerating_passes(
        R, h0, zero, Phi, Gamma, Qbar, P, s, c, zero, zero, iterations=2
    )
    R_w, h_w = lq.warm_passes(R, h0, Phi, Gamma, Qbar, P, s, c, iterations=2)
    assert np.array_equal(g_a, zero)
    assert np.allclose(R_a, R_w, rtol=1e-14, atol=0.0)
    assert np.allclose(h_a, h_w, rtol=1e-13, atol=1e-13 * np.abs(h_w).max())


def _position_controller(arm, **options):
    return CartesianLQController(
        arm,
        coordinates="position",
        dt=1e-3,
        weights=_weights(),
        extra=(),
        implementation="reference",
        **options,
    )


def _weights():
    from cartesian_lq.weights import Weights

    return Weights(task=1e8, velocity=1e4, torque=0.01, joint_velocity=1.0)


def test_drift_is_the_frames_classical_acceleration(panda):
    """(J(k) − J(k−1)) q̇ / dt against Pinocchio's J̇q̇ (classical acceleration at q̈ = 0)."""
    controller = _position_controller(panda, feedforward="accelerating", acceleration=("drift",))
    config = controller.config
    rng = np.random.default_rng(3)
    q = np.array(panda.q_nominal) + 0.1 * rng.standard_normal(panda.nv)
    v = rng.standard_normal(panda.nv)
    h = 1e-6  # the backward difference is first order: error O(h |J̈| |q̇|²)
    J_now = panda.frame_jacobian(q)[:3]
    J_before = panda.frame_jacobian(q - h * v)[:3]
    state = ServoState("zyz", previous=(np.zeros(3), J_before))
    a = _task_acceleration(config, state, False, np.zeros(3), J_now, v) * (config.dt / h)
    model, data = panda.model, panda.create_data()
    pin.forwardKinematics(model, data, q, v, np.zeros(panda.nv))
    pin.updateFramePlacements(model, data)
    frame_id = panda.tip_frame_id
    classical = pin.getFrameClassicalAcceleration(
        model, data, frame_id, pin.LOCAL_WORLD_ALIGNED
    ).linear
    # the arm's base frame is Pinocchio's world frame for the catalog Panda
    assert np.abs(-a - classical).max() <= 1e-5 * np.abs(classical).max(), (-a, classical)


def test_reference_acceleration_is_the_backward_difference_of_r2(panda):
    controller = _position_controller(
        panda, feedforward="accelerating", acceleration=("reference",)
    )
    config = controller.config
    J = panda.frame_jacobian(np.array(panda.q_nominal))[:3]
    before, now = np.array([0.1, -0.2, 0.3]), np.array([0.1003, -0.2, 0.2995])
    state = ServoState("zyz", previous=(before, J))
    a = _task_acceleration(config, state, False, now, J, np.ones(panda.nv))
    assert np.allclose(a, (now - before) / config.dt, rtol=1e-12, atol=0.0)
    assert np.array_equal(_task_acceleration(config, state, True, now, J, np.ones(7)), 0 * a)
    first = ServoState("zyz")
    assert np.array_equal(_task_acceleration(config, first, False, now, J, np.ones(7)), 0 * a)


def _smooth_path(arm, seed: int = 5):
    """An analytic joint path q(t), q̇(t) and task reference r2(t), ṙ2(t) [m/s, m/s²]."""
    rng = np.random.default_rng(seed)
    nv = arm.nv
    amplitude = 0.3 * rng.uniform(0.5, 1.0, nv)
    rate = 2.0 * np.pi * rng.uniform(0.5, 1.5, nv)
    phase = rng.uniform(0.0, 2.0 * np.pi, nv)
    q0 = np.array(arm.q_nominal)
    c, omega = np.array([0.1, -0.05, 0.08]), np.array([3.0, 5.0, 7.0])
    return (
        lambda t: q0 + amplitude * np.sin(rate * t + phase),
        lambda t: amplitude * rate * np.cos(rate * t + phase),
        lambda t: c * np.sin(omega * t),
        lambda t: c * omega * np.cos(omega * t),
    )


def _estimate_error(arm, estimate: str, dt: float, t: float = 0.37) -> tuple[float, float]:
    """(max |a − a_exact| [m/s²], max |a_exact|) of the estimate from samples at t − 2dt..t.

    a_exact = ṙ2(t) − J̇q̇ with J̇ from Pinocchio's ``getFrameJacobianTimeVariation``.
    """
    q, v, r2, r2_rate = _smooth_path(arm)
    controller = CartesianLQController(
        arm,
        coordinates="position",
        dt=dt,
        weights=_weights(),
        extra=(),
        implementation="reference",
        acceleration_estimate=estimate,
    )

    def J(s: float) -> np.ndarray:
        return arm.frame_jacobian(q(s))[:3]

    state = ServoState(
        "zyz", previous=(r2(t - dt), J(t - dt)), before=(r2(t - 2 * dt), J(t - 2 * dt))
    )
    a = _task_acceleration(controller.config, state, False, r2(t), J(t), v(t))
    model, data = arm.model, arm.create_data()
    pin.computeJointJacobiansTimeVariation(model, data, q(t), v(t))
    J_rate = pin.getFrameJacobianTimeVariation(
        model, data, arm.tip_frame_id, pin.LOCAL_WORLD_ALIGNED
    )[:3]
    exact = r2_rate(t) - J_rate @ v(t)  # the catalog Panda's base is Pinocchio's world
    return float(np.abs(a - exact).max()), float(np.abs(exact).max())


def test_second_order_estimate_error_falls_as_dt_squared(panda):
    """Halving dt quarters the second-order error and halves the first-order one.

    Measured (Panda, analytic path, t = 0.37 s, |a| = 2.5 m/s²): second order 1.4e-3,
    3.4e-4, 8.4e-5, 2.1e-5 m/s² at dt = 4, 2, 1, 0.5 ms (ratios 4.02, 4.01, 4.01);
    first order 3.1e-2 ... 3.9e-3 (ratios 2.01, 2.00, 2.00).
    """
    steps = (4e-3, 2e-3, 1e-3, 5e-4)
    second = np.array([_estimate_error(panda, "second_order", dt)[0] for dt in steps])
    first = np.array([_estimate_error(panda, "first_order", dt)[0] for dt in steps])
    scale = _estimate_error(panda, "second_order", 1e-3)[1]
    assert np.all(np.abs(second[:-1] / second[1:] - 4.0) <= 0.05), second
    assert np.all(np.abs(first[:-1] / first[1:] - 2.0) <= 0.02), first
    assert second[2] <= 5e-5 * scale, (second[2], scale)  # 3.4e-5 relative at 1 ms


def test_second_order_estimate_starts_like_the_first_order_one(panda):
    """a = 0 with no sample of this chart before; first order with one; second with two."""
    controller = _position_controller(panda)
    config = controller.config
    assert controller.acceleration_estimate == config.acceleration_estimate == "second_order"
    rng = np.random.default_rng(8)
    r2, r2_1, r2_2 = rng.standard_normal((3, 3))
    J, J_1, J_2 = rng.standard_normal((3, 3, panda.nv))
    v = rng.standard_normal(panda.nv)
    dt = config.dt
    first = (r2 - r2_1) / dt - (J - J_1) @ v / dt
    second = (3 * r2 - 4 * r2_1 + r2_2) / (2 * dt) - (3 * J - 4 * J_1 + J_2) @ v / (2 * dt)
    one = ServoState("zyz", previous=(r2_1, J_1))
    two = ServoState("zyz", previous=(r2_1, J_1), before=(r2_2, J_2))
    tolerance = 1e-12 * np.abs(second).max()
    assert np.array_equal(_task_acceleration(config, ServoState("zyz"), False, r2, J, v), 0 * r2)
    assert np.abs(_task_acceleration(config, one, False, r2, J, v) - first).max() <= tolerance
    assert np.abs(_task_acceleration(config, two, False, r2, J, v) - second).max() <= tolerance
    assert np.array_equal(_task_acceleration(config, two, True, r2, J, v), 0 * r2)  # switched
    first_order = _position_controller(panda, acceleration_estimate="first_order").config
    a = _task_acceleration(first_order, two, False, r2, J, v)
    assert np.abs(a - first).max() <= tolerance


@pytest.mark.parametrize("implementation", ["reference", "fast"])
def test_the_state_carries_the_last_two_samples(circle_run, implementation):
    """After a step: previous = this sample's (r2, J), before = the last step's previous."""
    controller = _like(circle_run, implementation=implementation)
    result, reference = circle_run.result, circle_run.reference
    kept = []
    for k in range(4):
        controller.step_reference(result.q[k], result.v[k], reference.sample(result.t[k]))
        state = controller.state
        kept.append(tuple(np.array(x) for x in state.previous))
        if k == 0:
            assert state.before is None, "the first step has no sample before it"
        else:
            for x, y in zip(state.before, kept[k - 1], strict=True):
                np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(kept[k][0], reference.sample(result.t[k]).velocity[:2])
    controller.reset()
    assert controller.state.previous is None and controller.state.before is None


@pytest.fixture(scope="module")
def circle_run():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return run_track("four_link_planar", duration=0.3, dt=2e-3, weights="bryson")


def _like(circle_run, **options) -> CartesianLQController:
    """The track run's arm, coordinates, dt, weights and extra coordinates; ``options``
    for the rest (the constructor's defaults otherwise, not the run's)."""
    base = circle_run.controller
    return CartesianLQController(
        circle_run.arm,
        coordinates=base.task,
        dt=base.dt,
        weights=base.weights,
        extra=base.coordinates.extra,
        **options,
    )


def _replay(circle_run, **options):
    controller = _like(circle_run, implementation="reference", **options)
    return simulate(circle_run.arm, controller, circle_run.reference, circle_run.q0, duration=0.3)


def test_no_acceleration_term_is_the_moving_model(circle_run):
    moving = _replay(circle_run, feedforward="moving")
    none = _replay(circle_run, feedforward="accelerating", acceleration=())
    scale = np.abs(moving.command).max()
    assert np.abs(moving.command - none.command).max() <= 1e-12 * scale


def test_acceleration_cuts_the_circle_error(circle_run):
    """Four-link circle, 0.3 s at dt = 2 ms, Bryson weights.

    Measured with acceleration_time = inf: 0.00036 against 0.029 mm, peak torque 27
    against 22 N m (following the path closely takes the torque the lagging moving
    model does not spend yet).
    """
    moving = _replay(circle_run, feedforward="moving").metrics(axes="xy")
    accelerating = _replay(
        circle_run, feedforward="accelerating", acceleration_time=math.inf
    ).metrics(axes="xy")
    assert accelerating["max_position_error_mm"] < 0.1 * moving["max_position_error_mm"], (
        accelerating["max_position_error_mm"],
        moving["max_position_error_mm"],
    )
    peak_a = np.max(accelerating["peak_torque_Nm"])
    peak_m = np.max(moving["peak_torque_Nm"])
    assert peak_a <= 1.5 * peak_m, (peak_a, peak_m)


def test_bad_acceleration_options_raise(four_link):
    options = {"coordinates": "planar", "dt": 1e-3, "weights": _weights()}
    with pytest.raises(ParameterError, match="feedforward='accelerating'"):
        CartesianLQController(
            four_link, feedforward="moving", acceleration=("reference",), **options
        )
    with pytest.raises(ParameterError, match="distinct names"):
        CartesianLQController(
            four_link, feedforward="accelerating", acceleration=("jerk",), **options
        )
    with pytest.raises(ParameterError, match="sequence"):
        CartesianLQController(
            four_link, feedforward="accelerating", acceleration="drift", **options
        )
    with pytest.raises(ParameterError, match="acceleration_time must be"):
        CartesianLQController(
            four_link, feedforward="accelerating", acceleration_time=0.0, **options
        )
    with pytest.raises(ParameterError, match=r"acceleration_time=0\.1 needs"):
        CartesianLQController(four_link, feedforward="paper", acceleration_time=0.1, **options)
    with pytest.raises(ParameterError, match="acceleration_estimate must be one of"):
        CartesianLQController(four_link, acceleration_estimate="bdf3", **options)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="acceleration_estimate='first_order' needs"):
        CartesianLQController(
            four_link, feedforward="moving", acceleration_estimate="first_order", **options
        )
    with pytest.raises(SchemeError, match="window already carries"):
        CartesianLQController(
            four_link, feedforward="accelerating", riccati=Preview(horizon=5), **options
        )
    warm = CartesianLQController(
        four_link, feedforward="accelerating", riccati=Warm(costate="stationary"), **options
    )
    assert warm.acceleration == ("reference", "drift")


def test_the_default_model_is_accelerating_and_moving_with_a_preview(four_link):
    """feedforward=None: the accelerating model, except with a preview (its window)."""
    options = {"coordinates": "planar", "dt": 1e-3, "weights": _weights()}
    assert CartesianLQController(four_link, **options).feedforward == "accelerating"
    assert CartesianLQController(four_link, riccati="exact", **options).feedforward == (
        "accelerating"
    )
    preview = CartesianLQController(four_link, riccati=Preview(horizon=5), **options)
    assert preview.feedforward == "moving"
    with pytest.warns(CartesianLQDeprecationWarning):
        legacy = CartesianLQController(four_link, riccati="preview", horizon=5, **options)
    assert legacy.feedforward == "moving"
    assert default_feedforward(Warm()) == DEFAULT_FEEDFORWARD == "accelerating"
    assert default_feedforward("preview") == "moving"
    explicit = CartesianLQController(four_link, feedforward="moving", **options)
    assert explicit.feedforward == "moving"
    assert explicit.with_weights().feedforward == "moving"


@pytest.mark.parametrize("estimate", ["second_order", "first_order"])
def test_a_reference_that_jumps_every_sample_gives_finite_equal_torques(panda, estimate):
    """r2 alternating ±2 m/s, ±20 rad/s each sample: the estimate is huge, never non-finite.

    Both implementations (the compiled one from its second step) return finite torques,
    within the limits (clipped), equal to 1e-9 of the step's largest.
    """
    extra = default_extra(panda, "pose")
    options = dict(
        coordinates="pose",
        dt=1e-3,
        weights=default_weights(panda, "pose", extra),
        extra=extra,
        acceleration_estimate=estimate,
    )
    fast = CartesianLQController(panda, implementation="fast", **options)
    reference = CartesianLQController(panda, implementation="reference", **options)
    q = np.array(panda.q_nominal)
    q[5] += 0.4  # away from the Z-Y-Z singularity of the nominal tool pose
    v = np.zeros(panda.nv)
    pose = panda.frame_placement(q)
    limits = np.asarray(panda.effort_limits)
    for k in range(12):
        sign = 1.0 if k % 2 else -1.0
        r2 = sign * np.array([2.0, -2.0, 2.0, 20.0, -20.0, 20.0])
        u_fast = fast.step(q, v, pose, r2)
        u_reference = reference.step(q, v, pose, r2)
        assert np.all(np.isfinite(u_fast)) and np.all(np.isfinite(u_reference)), k
        assert np.all(np.abs(u_fast) <= limits * (1 + 1e-12)), (k, u_fast)
        scale = np.abs(u_reference).max()
        assert np.abs(u_fast - u_reference).max() <= 1e-9 * scale, (k, u_fast, u_reference)
    assert fast.compiled and type(fast.diagnostics).__name__ == "FastDiagnostics"
