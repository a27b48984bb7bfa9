"""The accelerating reference model: the task's acceleration in the LQ model (issue 13).

* :func:`cartesian_lq.lq.accelerating_passes` and
  :func:`~cartesian_lq.lq.stationary_accelerating_costate` against a long backward
  recursion of (14) with linearly growing s(j), c(j) (an independent computation);
* the controller's backward differences against Pinocchio's classical acceleration
  (J̇q̇) and an analytic reference;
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


@pytest.fixture(scope="module")
def circle_run():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return run_track("four_link_planar", duration=0.3, dt=2e-3, weights="bryson")


def _replay(circle_run, **options):
    base = circle_run.controller
    controller = CartesianLQController(
        circle_run.arm,
        coordinates=base.task,
        dt=base.dt,
        weights=base.weights,
        extra=base.coordinates.extra,
        implementation="reference",
        **options,
    )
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
