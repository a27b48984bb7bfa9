"""Tests of cartesian_lq.controller: the LQ tracking law on catalog arms, closed loop.

The closed-loop tests use a small simulator written here (RK4 on Pinocchio's ABA with
the URDF's viscous friction, a few substeps per sample, the command held over the
sample), so that they do not depend on the library's own simulator.

Run with ``-s`` to see the numbers the measurement tests print.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
import re
from unittest import mock

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg
from conftest import cached_arm, lq_controller

import cartesian_lq as cl
from cartesian_lq import lq
from cartesian_lq.controller import Preview, ServoState, compiled_step
from cartesian_lq.controller import state as servo_state
from cartesian_lq.defaults import default_extra
from cartesian_lq.errors import (
    CartesianLQError,
    NonFiniteError,
    NoStationarySolutionError,
    ParameterError,
    PreviewWindowError,
    ShapeError,
    WeightError,
)
from cartesian_lq.references import PaperReference

ARMS = cl.catalog_names()
PAPER_DT = 1e-3
PAPER_Q0 = np.radians([30.0, -60.0, 75.0, -90.0])
PAPER_EXTRA = (cl.RelativePosition("hand", "link2_end", "xy", reference=[0.1414, 0.0]),)
PAPER_Q22 = 1e4  # the velocity weight of Weights.paper()

#: Moderate weights for the generic arms: 1 mm (or 1 mrad) = 0.1 m/s = 1 N m = 1 cm extra.
GENERIC_WEIGHTS = cl.Weights(task=1e6, velocity=1e2, torque=1.0, extra=1e4)
#: Pose weights: 1 mm = 10 mrad = 1 N m.
POSE_WEIGHTS = cl.Weights(
    task=(1e6, 1e6, 1e6, 1e4, 1e4, 1e4), velocity=(1e2, 1e2, 1e2, 1.0, 1.0, 1.0), torque=1.0
)


# ----------------------------------------------------------------------------- helpers


def catalog_extra(arm: cl.Arm, *, nominal: bool = False) -> list:
    """The arm's default extra coordinates (the catalog's, else the library's rule:
    :func:`~cartesian_lq.defaults.default_extra`); ``nominal``: their reference is their
    value at q_nominal."""
    blocks = default_extra(arm, arm.metadata["coordinates"])
    if nominal:
        return [dataclasses.replace(block, reference=None) for block in blocks]
    return list(blocks)


def catalog_controller(name: str, *, nominal_extra: bool = False, **options):
    arm = cached_arm(name)
    options.setdefault("dt", PAPER_DT)
    options.setdefault("weights", GENERIC_WEIGHTS)
    controller = lq_controller(
        arm,
        coordinates=arm.metadata["coordinates"],
        extra=catalog_extra(arm, nominal=nominal_extra),
        **options,
    )
    return arm, controller


def tip_reference(arm: cl.Arm, coordinates: str, q: np.ndarray, offset=(0.0, 0.0, 0.0)):
    """A constant reference (r1, r2 = 0) at the tip pose at q, shifted by ``offset`` [m]."""
    placement = arm.frame_placement(q)
    position = placement.translation + np.asarray(offset, dtype=float)
    if coordinates == "planar":
        return position[:2], np.zeros(2)
    if coordinates == "position":
        return position, np.zeros(3)
    return (position, placement.rotation.copy()), np.zeros(6)


def paper_controller(**options) -> cl.CartesianLQController:
    options.setdefault("dt", PAPER_DT)
    options.setdefault("weights", cl.Weights.paper())
    return lq_controller(
        cached_arm("four_link_planar"), coordinates="planar", extra=PAPER_EXTRA, **options
    )


_PAPER_REFERENCE = PaperReference()


def paper_reference(t: float):
    sample = _PAPER_REFERENCE.sample(t)
    return sample.position[:2], sample.velocity[:2]


def simulate(controller, q0, v0, reference, steps: int, *, substeps: int = 2, observe=None):
    """Closed loop: RK4 with ``substeps`` per sample, command held; returns a record.

    ``reference(t) -> (r1, r2)``; ``observe(controller) -> anything`` is stored per step
    (default: the diagnostics). Record keys: t (K,), q (K, nq), v (K, nv), u (K, nv), obs.
    """
    arm = controller.arm
    model, data = arm.model, arm.model.createData()
    damping = np.asarray(arm.damping)
    h = controller.dt / substeps
    q, v = np.array(q0, dtype=float), np.array(v0, dtype=float)
    record = {"t": [], "q": [], "v": [], "u": [], "obs": []}

    def acceleration(q, v, u):
        return pin.aba(model, data, q, v, u - damping * v).copy()

    for k in range(steps):
        t = k * controller.dt
        r1, r2 = reference(t)
        u = controller.step(q, v, r1, r2)
        record["t"].append(t)
        record["q"].append(q.copy())
        record["v"].append(v.copy())
        record["u"].append(u.copy())
        record["obs"].append(controller.diagnostics if observe is None else observe(controller))
        for _ in range(substeps):
            a1 = acceleration(q, v, u)
            q2, v2 = q + 0.5 * h * v, v + 0.5 * h * a1
            a2 = acceleration(q2, v2, u)
            q3, v3 = q + 0.5 * h * v2, v + 0.5 * h * a2
            a3 = acceleration(q3, v3, u)
            q4, v4 = q + h * v3, v + h * a3
            a4 = acceleration(q4, v4, u)
            q = q + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4)
            v = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    for key in ("t", "q", "v", "u"):
        record[key] = np.array(record[key])
    return record


def relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def _observe_costate(controller):
    d = controller.diagnostics
    return d, controller.state.h.copy()


@functools.cache
def paper_run(feedforward: str, costate: str, iterations: int, riccati: str = "warm", steps=300):
    """The paper's experiment (section 4) at dt = 1 ms, closed loop, from rest at q0."""
    controller = paper_controller(
        feedforward=feedforward, costate=costate, iterations=iterations, riccati=riccati
    )
    record = simulate(
        controller, PAPER_Q0, np.zeros(4), paper_reference, steps, observe=_observe_costate
    )
    record["controller"] = controller
    return record


def paper_stationary_h(diagnostics, r2: np.ndarray, feedforward: str) -> np.ndarray:
    """The stationary solution of (14) for this step's R, Phi, Gamma (one linear solve)."""
    Phi, m = diagnostics._Phi, 4
    J_task = Phi[:2, m:] / PAPER_DT  # Euler: Phi = [[I, J dt], [0, I]]
    s = np.zeros(8)
    s[m:] = -J_task.T @ (PAPER_Q22 * r2)
    c = None
    if feedforward == "moving":
        c = np.zeros(8)
        c[:2] = -PAPER_DT * r2
    return lq.stationary_costate(diagnostics._R, Phi, diagnostics._Gamma, diagnostics._P, s, c)


def costate_gaps(record, feedforward: str) -> np.ndarray:
    """||h - h_stationary|| / ||h_stationary|| per step."""
    gaps = []
    for t, (diagnostics, h) in zip(record["t"], record["obs"], strict=True):
        _, r2 = paper_reference(t)
        h_stationary = paper_stationary_h(diagnostics, r2, feedforward)
        gaps.append(relative(h, h_stationary))
    return np.array(gaps)


def tracking_errors(record) -> np.ndarray:
    """||x1 - r1|| of the hand [m] per step (the paper's "control deviation")."""
    return np.array([np.linalg.norm(d.error[:2]) for d, _h in record["obs"]])


# ------------------------------------------------------- warm scheme converges to DARE

WARM_CASES = {
    "four_link_planar": ("planar", PAPER_EXTRA),
    "ur5": ("pose", ()),
    "macro_mini_spatial": ("position", None),  # None: the catalog's extra coordinates
    "panda": ("pose", None),
}


@pytest.mark.parametrize("name", list(WARM_CASES))
def test_warm_passes_converge_to_scipy_dare(name):
    """Warm steps at a frozen state approach scipy's DARE at the rate rho^2 per pass.

    dt = 10 ms keeps the number of passes small (rho is farther from 1).
    """
    coordinates, extra = WARM_CASES[name]
    arm = cached_arm(name)
    extra = catalog_extra(arm) if extra is None else list(extra)
    rng = np.random.default_rng(sum(map(ord, name)))
    # the moving model: the accelerating one's slope g (the jump from q_a to q_b is one
    # sample's huge acceleration) settles some steps after R, which this test is not about
    options = dict(
        coordinates=coordinates,
        dt=1e-2,
        weights=GENERIC_WEIGHTS,
        extra=extra,
        feedforward="moving",
    )
    warm = lq_controller(arm, riccati="warm", iterations=3, **options)
    exact = lq_controller(arm, riccati="exact", **options)
    q_nominal = np.asarray(arm.q_nominal)
    q_a = q_nominal + rng.uniform(-0.3, 0.3, arm.nv)
    q_b = q_nominal + rng.uniform(-0.3, 0.3, arm.nv)
    v_b = rng.normal(0.0, 0.2, arm.nv)
    warm.step(q_a, rng.normal(0.0, 0.2, arm.nv), *tip_reference(arm, coordinates, q_a))
    assert warm.diagnostics.passes == 0, "the first warm step is an exact solve"
    r1, r2 = tip_reference(arm, coordinates, q_b, offset=rng.uniform(-0.01, 0.01, 3))

    warm.step(q_b, v_b, r1, r2)
    first = warm.diagnostics
    R_dare = scipy.linalg.solve_discrete_are(first._Phi, first._Gamma, first._Qbar, first._P)
    error0 = relative(first._R, R_dare)
    assert error0 > 1e-4, f"the start at another state must be off the DARE, got {error0:.2e}"
    rho = first.spectral_radius
    assert 0.0 < rho < 1.0
    # the error contracts by about rho^2 per pass; allow twice the predicted passes
    predicted = math.log(1e-6 / error0) / math.log(rho**2)
    cap_steps = int(2.0 * predicted / 3) + 10
    errors = [error0]
    for _ in range(cap_steps):
        warm.step(q_b, v_b, r1, r2)
        d = warm.diagnostics
        assert d.passes == 3 and d.fallback is None
        np.testing.assert_array_equal(d._Phi, first._Phi)
        np.testing.assert_array_equal(d._Qbar, first._Qbar)
        errors.append(relative(d._R, R_dare))
        if errors[-1] < 1e-6:
            break
    assert errors[-1] < 1e-6, (
        f"{name}: ||R - R_dare|| / ||R_dare|| = {errors[-1]:.2e} after {len(errors) - 1} warm "
        f"steps (3 passes each), want < 1e-6 within {cap_steps} steps; rho = {rho:.5f}, "
        f"start {error0:.2e}, predicted {predicted:.0f} passes"
    )
    assert warm.diagnostics.riccati_residual < 1e-6
    exact.step(q_b, v_b, r1, r2)
    if exact.chart == warm.chart:  # hysteresis may keep the warm one in the other chart
        rel = relative(exact.diagnostics._R, R_dare)
        assert rel < 1e-9, f"exact controller's R vs scipy DARE: {rel:.2e} (tolerance 1e-9)"
        du = relative(warm.diagnostics.correction, exact.diagnostics.correction)
        assert du < 1e-5, f"converged warm u vs exact u: relative {du:.2e} (tolerance 1e-5)"


def test_warm_passes_at_the_paper_rate_need_thousands_of_passes():
    """At dt = 1 ms (rho = 0.9987 at this state) the warm passes of the controller's own
    matrices reach the DARE to 1e-6 only after thousands of passes, as rho^2 predicts."""
    controller = paper_controller(riccati="warm", iterations=1, weights=GENERIC_WEIGHTS)
    q_a, q_b = PAPER_Q0, PAPER_Q0 + np.radians([5.0, -5.0, 10.0, -10.0])
    controller.step(q_a, np.zeros(4), *tip_reference(controller.arm, "planar", q_a))
    controller.step(q_b, np.zeros(4), *tip_reference(controller.arm, "planar", q_b))
    d = controller.diagnostics
    R_dare = scipy.linalg.solve_discrete_are(d._Phi, d._Gamma, d._Qbar, d._P)
    R, h, zeros = d._R, np.zeros(8), np.zeros(8)
    error0 = relative(R, R_dare)
    rho = d.spectral_radius
    predicted = math.log(1e-6 / error0) / math.log(rho**2)
    passes = 0
    while relative(R, R_dare) >= 1e-6 and passes < 3 * predicted:
        R, h = lq.warm_passes(R, h, d._Phi, d._Gamma, d._Qbar, d._P, zeros, None, 50)
        passes += 50
    final = relative(R, R_dare)
    assert final < 1e-6, f"after {passes} passes: {final:.2e} (want < 1e-6)"
    assert passes > 1000, f"expected thousands of passes at 1 ms, needed {passes}"
    assert 0.5 * predicted < passes < 1.5 * predicted + 50, (
        f"{passes} passes vs {predicted:.0f} predicted by rho^2 = {rho**2:.6f}"
    )


# ------------------------------------------------- warm vs exact along the paper's run


@pytest.mark.parametrize(("feedforward", "tolerance"), [("paper", 0.03), ("moving", 0.05)])
def test_warm_and_exact_torques_along_the_paper_trajectory(feedforward, tolerance):
    """0.3 s of the paper's experiment; the exact controller sees the warm run's states.

    costate='stationary' isolates the lag of R (the passes of h are measured below).
    Measured (iterations 2): largest per-joint deviation 1.6 % (paper), 3.1 % (moving)
    of that joint's peak torque; riccati_residual at most 6e-5.
    """
    record = paper_run(feedforward, "stationary", 2)
    exact = paper_controller(feedforward=feedforward, riccati="exact")
    deviations, peaks, residuals = [], [], []
    for k, t in enumerate(record["t"]):
        u_exact = exact.step(record["q"][k], record["v"][k], *paper_reference(t))
        deviations.append(np.abs(record["u"][k] - u_exact))
        peaks.append(np.abs(u_exact))
        residuals.append(record["obs"][k][0].riccati_residual)
    ratio = np.max(deviations, axis=0) / np.max(peaks, axis=0)
    assert np.all(np.isfinite(record["u"]))
    assert np.all(ratio < tolerance), (
        f"max |u_warm - u_exact| / max |u_exact| per joint = {ratio.round(4)}, "
        f"tolerance {tolerance}"
    )
    assert max(residuals) < 1e-4, f"warm riccati_residual up to {max(residuals):.2e} (< 1e-4)"
    assert residuals[0] < 1e-12, "the first step is an exact solve"


# --------------------------------------------------------------------------- preview


@pytest.mark.parametrize("feedforward", ["paper", "moving"])
def test_long_preview_on_constant_velocity_approaches_stationary_law(feedforward):
    """Constant-velocity reference: u of the Riccati preview(N) from R(N) = 0 -> u of the
    exact stationary law; the costate preview (stationary R and terminal) is it at every N.

    Measured at this state (dt = 1 ms, rho = 0.996): relative gap 0.3-0.5 (N = 100),
    2e-4-6e-4 (N = 1000), < 1e-8 (N = 3000).
    """
    arm = cached_arm("four_link_planar")
    q = PAPER_Q0 + 0.05
    v = np.array([0.1, -0.2, 0.3, 0.1])
    velocity = np.array([0.05, 0.1])
    r1 = arm.frame_position(q)[:2] + np.array([0.002, -0.001])
    exact = paper_controller(riccati="exact", feedforward=feedforward)
    exact.step(q, v, r1, velocity)
    u_exact = exact.diagnostics.correction
    gaps = {}
    for horizon in (100, 1000, 3000):
        preview = paper_controller(
            riccati=Preview(horizon, "zero", "riccati"), feedforward=feedforward
        )
        k = np.arange(horizon + 1)[:, None]
        window_r1 = r1 + k * PAPER_DT * velocity
        window_r2 = np.repeat(velocity[None], horizon + 1, axis=0)
        preview.step(q, v, window_r1, window_r2)
        assert preview.diagnostics.passes == horizon
        gaps[horizon] = relative(preview.diagnostics.correction, u_exact)
        if horizon <= 1000:  # the first step: the exact stationary R and terminal h
            costate = paper_controller(riccati=Preview(horizon), feedforward=feedforward)
            costate.step(q, v, window_r1, window_r2)
            gap = relative(costate.diagnostics.correction, u_exact)
            assert gap < 1e-9, f"costate preview N={horizon} vs stationary: {gap:.2e} (< 1e-9)"
    assert gaps[100] > gaps[1000] > gaps[3000], f"gaps {gaps} must shrink with the horizon"
    assert gaps[3000] < 1e-6, f"preview N=3000 vs stationary: relative {gaps[3000]:.2e} (< 1e-6)"


# ------------------------------------------------------------ zero correction at rest


@pytest.mark.parametrize("feedforward", ["paper", "moving"])
@pytest.mark.parametrize("name", ARMS)
def test_zero_correction_on_a_constant_reference_at_rest(name, feedforward):
    """At rest on its own pose (extra coordinates at their nominal value): u = 0 and
    u_a = g(q) (gravity compensation), for the exact first step and warm steps after."""
    arm, controller = catalog_controller(name, nominal_extra=True, feedforward=feedforward)
    q = np.asarray(arm.q_nominal)
    r1, r2 = tip_reference(arm, arm.metadata["coordinates"], q)
    gravity = arm.gravity(q)
    for _ in range(3):
        u_a = controller.step(q, np.zeros(arm.nv), r1, r2)
        d = controller.diagnostics
        assert np.max(np.abs(d.error)) < 1e-12, f"{name}: error {d.error}"
        assert np.max(np.abs(d.correction)) < 1e-9, f"{name}: correction u = {d.correction} N m"
        np.testing.assert_allclose(
            u_a, gravity, rtol=1e-10, atol=1e-9, err_msg=f"{name}: u_a vs gravity"
        )
        assert not d.saturated.any()
    assert d.passes == controller.scheme.iterations


# ------------------------------------------------------------ set-point, closed loop


@pytest.mark.parametrize("name", ARMS)
def test_set_point_cost_to_go_decreases_monotonically(name):
    """A set-point 4.1 cm from the nominal tip (same orientation), from rest, warm law.

    The honest monotone measure is the LQ cost-to-go V = 1/2 z'Rz (R of each step): for
    the linear model with the exact R it is a Lyapunov function; the warm R is within
    1e-4 of it. Measured: V falls by at least 0.27 % every sample on every arm (the same
    with riccati='exact'); V(0.4 s) / V(0) is 0.08 (four-link), 0.06 (macro-mini),
    5e-5 (panda), 5e-9 (ur3), 3e-5 (ur5), 4e-4 (ur10), 3e-8 (kinova). The error norm is
    *not* monotone: it overshoots after 70-600 samples on every arm, so it is not
    asserted to decrease step by step.
    """
    arm, controller = catalog_controller(name, riccati="warm")
    coordinates = arm.metadata["coordinates"]
    q0 = np.asarray(arm.q_nominal)
    r1, r2 = tip_reference(arm, coordinates, q0, offset=(0.03, -0.02, 0.02))
    record = simulate(controller, q0, np.zeros(arm.nv), lambda t: (r1, r2), 400)
    assert np.all(np.isfinite(record["u"]))
    values = np.array(
        [
            0.5 * np.concatenate((d.error, v)) @ d._R @ np.concatenate((d.error, v))
            for d, v in zip(record["obs"], record["v"], strict=True)
        ]
    )
    live = values > 1e-12 * values[0]  # below that, rounding
    increments = np.diff(values)[live[:-1]]
    worst = float(np.max(increments / values[:-1][live[:-1]]))
    assert worst < -1e-4, f"{name}: V changed by a relative {worst:.2e} in one step (< -1e-4)"
    assert values[-1] < 0.1 * values[0], (
        f"{name}: V fell only from {values[0]:.3g} to {values[-1]:.3g} in 0.4 s (want < 10 %)"
    )
    position = lambda d: d.error[: 2 if coordinates == "planar" else 3]  # noqa: E731
    first, last = record["obs"][0], record["obs"][-1]
    assert np.linalg.norm(position(last)) < 0.1 * np.linalg.norm(position(first))


# ------------------------------------------------------ the paper's form and h of (14)


def test_controller_u_equals_the_paper_phi_inverse_form():
    controller = paper_controller(feedforward="paper", riccati="warm")
    arm = controller.arm
    q = PAPER_Q0 + np.array([0.02, -0.03, 0.04, 0.01])
    v = np.array([0.1, -0.2, 0.3, 0.1])
    for k in range(3):  # exact first step, then warm steps
        r1 = arm.frame_position(q)[:2] + 0.001 * k
        controller.step(q, v, r1, np.array([0.3, 0.1]))
        d = controller.diagnostics
        z = np.concatenate((d.error, v))
        u_paper = lq.control_paper_form(z, d._R, controller.state.h, d._Phi, d._Gamma, d._P)
        rel = relative(d.correction, u_paper)
        assert rel < 1e-10, f"step {k}: u vs paper form, relative {rel:.2e} (tolerance 1e-10)"


@pytest.mark.parametrize("riccati", ["exact", "warm"])
def test_stationary_h_equals_the_closed_form(riccati):
    """h = [Q22 r2 / dt; 0] (x1A = hand (2) + extra (2), so Q22 is padded with zeros)."""
    options = dict(feedforward="paper", riccati=riccati)
    if riccati == "warm":
        options["costate"] = "stationary"
    controller = paper_controller(**options)
    arm = controller.arm
    q = PAPER_Q0 + 0.05
    r2 = np.array([0.3, 0.1])
    for _ in range(2):
        controller.step(q, np.array([0.1, -0.2, 0.3, 0.1]), arm.frame_position(q)[:2], r2)
        h_closed = lq.stationary_costate_paper_closed_form(
            np.array([PAPER_Q22, PAPER_Q22, 0.0, 0.0]), np.r_[r2, 0.0, 0.0], PAPER_DT, 4
        )
        rel = relative(controller.state.h, h_closed)
        assert rel < 1e-9, f"h = {controller.state.h} vs closed form {h_closed}: {rel:.2e} (1e-9)"
        feedforward = controller.diagnostics._Gamma.T @ controller.state.h
        assert np.max(np.abs(feedforward)) < 1e-9 * np.max(np.abs(h_closed)) * PAPER_DT


# ------------------------------------------------------------- the paper's experiment


def test_costate_passes_lag_their_stationary_value():
    """How far the passes of (14) leave h from its stationary value (0.3 s, dt = 1 ms).

    Measured (max over 0.3 s / median), paper feedforward: 0.99 / 0.29 (1 pass),
    0.50 / 0.15 (2), 0.32 / 0.09 (3); moving: 0.32 / 0.16, 0.40 / 0.16, 0.47 / 0.15.
    With costate='stationary' the gap is rounding. Loose honest bounds: the passes lag
    by more than 5 % at some point and by less than 150 %; more passes shrink the lag
    of the paper model.
    """
    worst = {}
    for feedforward in ("paper", "moving"):
        for iterations in (1, 2, 3):
            gaps = costate_gaps(paper_run(feedforward, "passes", iterations), feedforward)
            worst[feedforward, iterations] = float(gaps.max())
            assert gaps[0] < 1e-12, "the first step solves h exactly"
            assert 0.05 < gaps.max() < 1.5, (
                f"{feedforward}, {iterations} passes: max gap {gaps.max():.3f}, "
                "expected between 0.05 and 1.5"
            )
        gaps = costate_gaps(paper_run(feedforward, "stationary", 2), feedforward)
        assert gaps.max() < 1e-12, f"costate='stationary': gap {gaps.max():.2e} (< 1e-12)"
    assert worst["paper", 1] > worst["paper", 2] > worst["paper", 3]


def test_paper_experiment_measurements():
    """Print the paper experiment's numbers (-s); assert only their honest ordering."""
    lines = ["paper experiment, four-link arm, dt = 1 ms, 0.3 s, Weights.paper()"]
    errors = {}
    for feedforward in ("paper", "moving"):
        for costate, iterations in (("passes", 1), ("passes", 2), ("passes", 3), ("stationary", 2)):
            record = paper_run(feedforward, costate, iterations)
            gaps = costate_gaps(record, feedforward)
            error = tracking_errors(record)
            late = record["t"] >= 0.1
            errors[feedforward, costate, iterations] = float(error[late].max())
            lines.append(
                f"  feedforward={feedforward:6s} costate={costate:10s} iterations={iterations}: "
                f"h gap max {gaps.max():.3g} median {np.median(gaps):.3g}; "
                f"tracking error max {1e3 * error.max():.3f} mm, after 0.1 s "
                f"{1e3 * error[late].max():.3f} mm"
            )
    print("\n".join(lines))
    # the printed method lags the moving reference by millimetres; the moving model does not
    for costate, iterations in (("passes", 2), ("stationary", 2)):
        paper = errors["paper", costate, iterations]
        moving = errors["moving", costate, iterations]
        assert moving < 0.25 * paper, f"{costate}: moving {moving:.2e} m vs paper {paper:.2e} m"
    assert errors["paper", "stationary", 2] > 1e-3, "the paper model's lag is above 1 mm"
    assert errors["moving", "stationary", 2] < 3e-4, "the moving model tracks within 0.3 mm"


# ------------------------------------------------------------------- chart switching


def _tilt_through_vertical(arm: cl.Arm, duration: float):
    """A pose path that tilts the tool's z axis through straight down and 0.6 rad past.

    R(t) = exp(alpha(t) n) R0 with a minimum-jerk alpha; omega = alpha'(t) n (base).
    """
    q0 = np.asarray(arm.q_nominal)
    start = arm.frame_placement(q0)
    R0, p0 = start.rotation.copy(), start.translation.copy()
    axis = np.cross(R0[:, 2], [0.0, 0.0, -1.0])
    to_vertical = math.asin(np.linalg.norm(axis))
    axis /= np.linalg.norm(axis)
    total = to_vertical + 0.6

    def reference(t: float):
        tau = min(max(t / duration, 0.0), 1.0)
        alpha = total * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
        rate = total * (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / duration
        return (p0, pin.exp3(alpha * axis) @ R0), np.concatenate((np.zeros(3), rate * axis))

    return q0, reference


@pytest.mark.parametrize(("costate", "jump_tolerance"), [("passes", 1.5), ("stationary", 3.0)])
def test_chart_switches_through_vertical_and_back(costate, jump_tolerance):
    """ur5: the tool z axis passes through vertical (zyz theta = pi, sin theta = 0).

    Measured: zyz -> rpy at sample 211, back to zyz at 593; torque and physical error
    continuous. At the first switch the carried warm start is 0.21 N m from a fresh
    exact solve (correction 4.4 N m, 5 %), an uncarried one 25 N m (6x the correction).
    At the switch back (zyz measure 0.5) the new chart's Q11 weighs the rotation
    differently from the old one, so the carried R (the old cost's value function in
    new coordinates) is not the new chart's solution: 2.0 N m from exact (correction
    5.0 N m, 41 %), decaying to 0.13 N m within 55 samples (carry or not).

    The cost itself changes at a switch (Q11, Q22 weigh the angles of the chart in
    use). Passes of (14) spread that change over many samples; the stationary costate
    takes it at once: measured torque step 0.144 N m at the switch back against at most
    0.058 N m between other samples, hence the looser tolerance for it.
    """
    arm = cached_arm("ur5")
    q0, reference = _tilt_through_vertical(arm, 0.8)
    options = dict(coordinates="pose", dt=PAPER_DT, weights=POSE_WEIGHTS)
    controller = lq_controller(arm, riccati="warm", costate=costate, **options)
    record = simulate(controller, q0, np.zeros(arm.nv), reference, 900)
    diagnostics = record["obs"]
    charts_used = [d.chart for d in diagnostics]
    switches = [k for k, d in enumerate(diagnostics) if d.chart_switched]
    assert charts_used[0] == "zyz"
    assert [charts_used[k] for k in switches] == ["rpy", "zyz"], f"switches at {switches}"
    assert np.all(np.isfinite(record["u"]))

    # continuity: torques and the physical tracking error across each switch
    jumps = np.linalg.norm(np.diff(record["u"], axis=0), axis=1)
    position_error, rotation_error = [], []
    for k, q in enumerate(record["q"]):
        (p_ref, R_ref), _ = reference(record["t"][k])
        tip = arm.frame_placement(q)
        position_error.append(np.linalg.norm(tip.translation - p_ref))
        rotation_error.append(np.linalg.norm(pin.log3(R_ref.T @ tip.rotation)))
    for errors in (np.array(position_error), np.array(rotation_error)):
        steps = np.abs(np.diff(errors))
        for k in switches:
            assert steps[k - 1] <= np.max(np.delete(steps, k - 1)), "error jump at a switch"
    for k in switches:
        others = np.delete(jumps, [k - 1])
        assert jumps[k - 1] <= jump_tolerance * others.max(), (
            f"torque jump {jumps[k - 1]:.3g} N m at the switch at {k}, "
            f"largest elsewhere {others.max():.3g} (tolerance {jump_tolerance}x)"
        )
    assert max(rotation_error) < 0.06, f"rotation error up to {max(rotation_error):.4f} rad"
    assert max(position_error) < 2e-3, f"position error up to {max(position_error):.2e} m"

    # the carried warm start vs a fresh exact solve, on the recorded states
    carrying = lq_controller(arm, riccati="warm", costate="stationary", **options)
    forgetting = lq_controller(arm, riccati="warm", costate="stationary", **options)
    exact = lq_controller(arm, riccati="exact", **options)

    def forget(config, state, rotation, new):  # the R of the old chart, untransformed
        return ServoState(new, state.R, state.h)

    carried, uncarried, sizes = [], [], []
    for k, t in enumerate(record["t"][: switches[1] + 60]):
        arguments = (record["q"][k], record["v"][k], *reference(t))
        for controller in (carrying, forgetting, exact):
            with contextlib.ExitStack() as stack:
                if controller is forgetting:
                    for module in (servo_state, compiled_step):
                        stack.enter_context(mock.patch.object(module, "carry_warm_start", forget))
                controller.step(*arguments)
            assert controller.chart == charts_used[k]
        u_exact = exact.diagnostics.correction
        carried.append(np.linalg.norm(carrying.diagnostics.correction - u_exact))
        uncarried.append(np.linalg.norm(forgetting.diagnostics.correction - u_exact))
        sizes.append(np.linalg.norm(u_exact))
    carried, uncarried, sizes = np.array(carried), np.array(uncarried), np.array(sizes)
    first = switches[0]
    after = slice(first, first + 10)
    print(
        f"chart switches at samples {switches}; |u_warm - u_exact| [N m] around the first: "
        f"carried {carried[first - 1 : first + 3].round(3)}, uncarried "
        f"{uncarried[first - 1 : first + 3].round(3)}, "
        f"|u_exact| {sizes[first : first + 3].round(3)}"
        f"; around the second: carried {carried[switches[1] - 1 : switches[1] + 3].round(3)}, "
        f"+55: {carried[switches[1] + 55]:.3f}, |u_exact| {sizes[switches[1]]:.3f}"
    )
    assert np.all(carried[after] < 0.05 * sizes[after] + 0.05), (
        f"carried warm start vs exact after the switch: {carried[after].round(3)} N m, "
        f"corrections {sizes[after].round(2)} N m (tolerance 5 % + 0.05 N m)"
    )
    assert np.all(uncarried[after] > 20.0 * carried[after]), (
        f"uncarried {uncarried[after].round(2)} vs carried {carried[after].round(3)} N m"
    )
    back = switches[1]
    assert carried[back] < 0.6 * sizes[back], (
        f"switch back: {carried[back]:.3f} N m vs correction {sizes[back]:.3f} N m"
    )
    assert carried[back + 55] < 0.1 * sizes[back + 55] + 0.05, "the gap decays in 55 samples"


# ------------------------------------------------------------------------- saturation


def test_saturation_flags_and_limits():
    arm = cached_arm("four_link_planar")
    limit = np.array([0.5, 0.5, 0.05, 100.0])
    actuators = cl.Actuators(np.zeros(4), np.zeros(4), np.ones(4), limit)
    controller = paper_controller(actuators=actuators)
    r1 = arm.frame_position(PAPER_Q0)[:2] + np.array([0.02, 0.01])
    u_a = controller.step(PAPER_Q0, np.zeros(4), r1, np.zeros(2))
    d = controller.diagnostics
    assert np.all(np.abs(u_a) <= limit), f"|u_a| = {np.abs(u_a)} > limit {limit}"
    np.testing.assert_array_equal(d.saturated, [True, True, True, False])
    np.testing.assert_array_equal(u_a[:3], np.sign(d.correction[:3]) * limit[:3])
    assert abs(u_a[3]) < limit[3] and u_a[3] == d.correction[3]  # planar: no gravity
    record = simulate(controller, PAPER_Q0, np.zeros(4), lambda t: (r1, np.zeros(2)), 100)
    assert np.all(np.abs(record["u"]) <= limit)
    assert np.all(np.isfinite(record["q"]))


def test_default_actuators_use_the_urdf_effort_limits():
    arm, controller = catalog_controller("ur5")
    np.testing.assert_array_equal(controller.actuators.command_limit, arm.effort_limits)


# ------------------------------------------------------------------------- diagnostics


def test_diagnostics_and_reset():
    controller = paper_controller(iterations=3)
    assert controller.diagnostics is None
    args = (PAPER_Q0, np.zeros(4), *paper_reference(0.0))
    controller.step(*args)
    assert controller.diagnostics.passes == 0 and controller.diagnostics.chart == "zyz"
    controller.step(*args)
    d = controller.diagnostics
    assert d.passes == 3 and not d.chart_switched and d.fallback is None
    assert d.error.shape == (4,) and d.correction.shape == (4,) and d.saturated.shape == (4,)
    assert 0.99 < d.spectral_radius < 1.0, f"spectral radius {d.spectral_radius}"
    controller.reset()
    assert controller.diagnostics is None
    controller.step(*args)
    assert controller.diagnostics.passes == 0, "after reset() the first step is exact again"


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("weights", "message"),
    [
        (cl.Weights(task=(1.0, 1.0, 1.0), velocity=1.0, torque=1.0, extra=1.0), "shape (2,)"),
        (cl.Weights(task=1.0, velocity=-1.0, torque=1.0, extra=1.0), ">= 0"),
        (cl.Weights(task=1.0, velocity=1.0, torque=(1.0, 1.0, 0.0, 1.0), extra=1.0), "> 0"),
        (cl.Weights(task=np.inf, velocity=1.0, torque=1.0, extra=1.0), "finite"),
        (cl.Weights(task=1.0, velocity=1.0, torque=1.0, extra=np.nan), "finite"),
        (cl.Weights(task=1.0, velocity=1.0, torque=1.0, extra=0.0), "> 0"),
        ("paper", "Weights"),
    ],
)
def test_bad_weights(weights, message):
    with pytest.raises(WeightError, match=re.escape(message)):
        paper_controller(weights=weights)


@pytest.mark.parametrize(
    "options",
    [
        dict(dt=0.0),
        dict(dt=-1e-3),
        dict(dt=float("nan")),
        dict(iterations=0),
        dict(iterations=1.5),
        dict(riccati="dare"),
        dict(feedforward="optimal"),
        dict(costate="iterate"),
        dict(discretization="rk4"),
        dict(riccati="preview"),
        dict(riccati="preview", horizon=0),
        dict(horizon=10),
    ],
    ids=repr,
)
def test_bad_parameters(options):
    with pytest.raises(ParameterError):
        paper_controller(**options)


def _stepped_nothing(controller):
    return controller.diagnostics is None


@pytest.mark.parametrize(
    ("r1", "r2"),
    [
        (np.array([1.8, 0.0]), np.zeros(2)),  # no window
        (np.zeros((3, 2)), np.zeros((3, 2))),  # window of 3 for N = 5
        (np.zeros((6, 2)), np.zeros(2)),  # r2 without a window
    ],
)
def test_preview_window_errors(r1, r2):
    controller = paper_controller(riccati="preview", horizon=5)
    with pytest.raises(PreviewWindowError):
        controller.step(PAPER_Q0, np.zeros(4), r1, r2)
    assert _stepped_nothing(controller)


def test_pose_preview_window_errors():
    arm = cached_arm("ur5")
    controller = lq_controller(
        arm, coordinates="pose", dt=PAPER_DT, weights=POSE_WEIGHTS, riccati="preview", horizon=3
    )
    q = np.asarray(arm.q_nominal)
    pose = arm.frame_placement(q)
    for r1, r2 in [
        (pose, np.zeros((4, 6))),
        ((pose.translation, pose.rotation), np.zeros((4, 6))),
        (pose.homogeneous, np.zeros((4, 6))),
        ([pose] * 2, np.zeros((2, 6))),
        ([], np.zeros((4, 6))),
    ]:
        with pytest.raises(PreviewWindowError):
            controller.step(q, np.zeros(6), r1, r2)
    assert _stepped_nothing(controller)
    u = controller.step(q, np.zeros(6), [pose] * 4, np.zeros((4, 6)))
    np.testing.assert_allclose(u, arm.gravity(q), rtol=1e-10, atol=1e-9)
    # a window of two (position, rotation) pairs is a window, not one pair
    short = lq_controller(
        arm, coordinates="pose", dt=PAPER_DT, weights=POSE_WEIGHTS, riccati="preview", horizon=1
    )
    for window in ([(pose.translation, pose.rotation)] * 2, [pose] * 2, [pose.homogeneous] * 2):
        u = short.step(q, np.zeros(6), window, np.zeros((2, 6)))
        np.testing.assert_allclose(u, arm.gravity(q), rtol=1e-10, atol=1e-9)
    reference = cl.references.ConstantPose(pose.translation, pose.rotation)
    u = short.step_reference(q, np.zeros(6), reference.window(0.0, PAPER_DT, 1))
    np.testing.assert_allclose(u, arm.gravity(q), rtol=1e-10, atol=1e-9)


NAN, INF = float("nan"), float("inf")


@pytest.mark.parametrize(
    ("which", "bad"),
    [
        ("q", np.array([NAN, 0.0, 0.0, 0.0])),
        ("q", np.array([0.0, INF, 0.0, 0.0])),
        ("v", np.array([0.0, 0.0, NAN, 0.0])),
        ("v", np.array([0.0, 0.0, 0.0, -INF])),
        ("r1", np.array([NAN, 0.0])),
        ("r1", np.array([1.8, INF])),
        ("r2", np.array([0.0, NAN])),
        ("r2", np.array([-INF, 0.0])),
    ],
)
def test_non_finite_input(which, bad):
    controller = paper_controller()
    args = dict(q=PAPER_Q0, v=np.zeros(4), r1=np.array([1.87, 0.0]), r2=np.zeros(2))
    if which == "q":
        bad = PAPER_Q0 + bad
    args[which] = bad
    with pytest.raises(NonFiniteError, match=which):
        controller.step(**args)
    assert _stepped_nothing(controller)


@pytest.mark.parametrize(
    ("which", "bad"),
    [
        ("q", np.zeros(3)),
        ("q", np.zeros((4, 1))),
        ("v", np.zeros(5)),
        ("r1", np.zeros(3)),
        ("r1", 1.87),
        ("r1", np.zeros((2, 2))),  # a window for a non-preview controller
        ("r1", "hand"),
        ("r2", np.zeros(4)),
        ("r2", np.zeros((1, 2))),
        ("r2", None),
    ],
    ids=repr,
)
def test_wrong_shapes(which, bad):
    controller = paper_controller()
    args = dict(q=PAPER_Q0, v=np.zeros(4), r1=np.array([1.87, 0.0]), r2=np.zeros(2))
    args[which] = bad
    with pytest.raises(ShapeError, match=which):
        controller.step(**args)
    assert _stepped_nothing(controller)


def test_pose_reference_shapes_and_non_finite():
    arm = cached_arm("ur5")
    controller = lq_controller(arm, coordinates="pose", dt=PAPER_DT, weights=POSE_WEIGHTS)
    q = np.asarray(arm.q_nominal)
    pose = arm.frame_placement(q)
    with pytest.raises(ShapeError):
        controller.step(q, np.zeros(6), pose.translation, np.zeros(6))
    with pytest.raises(ShapeError):
        controller.step(q, np.zeros(6), pose, np.zeros(3))
    with pytest.raises(NonFiniteError):
        controller.step(q, np.zeros(6), (pose.translation + NAN, pose.rotation), np.zeros(6))
    with pytest.raises(NonFiniteError):
        controller.step(q, np.zeros(6), np.full((4, 4), INF), np.zeros(6))
    with pytest.raises(NonFiniteError):
        controller.step(q, np.zeros(6), pose, np.r_[0.0, 0.0, 0.0, NAN, 0.0, 0.0])
    assert _stepped_nothing(controller)
    for r1 in (pose, pose.homogeneous, (pose.translation, pose.rotation)):
        np.testing.assert_allclose(
            controller.step(q, np.zeros(6), r1, np.zeros(6)), arm.gravity(q), atol=1e-9
        )


def test_panda_pose_without_extra_needs_a_joint_velocity_weight():
    arm = cached_arm("panda")
    weights = cl.Weights(task=1e6, velocity=1e2, torque=1.0)
    with pytest.raises(NoStationarySolutionError, match=r"6 coordinates .* 7 joints"):
        lq_controller(arm, coordinates="pose", dt=PAPER_DT, weights=weights)
    damped = cl.Weights(task=1e6, velocity=1e2, torque=1.0, joint_velocity=1e-3)
    controller = lq_controller(arm, coordinates="pose", dt=PAPER_DT, weights=damped)
    q = np.asarray(arm.q_nominal)
    r1, r2 = tip_reference(arm, "pose", q, offset=(0.01, 0.0, 0.0))
    record = simulate(controller, q, np.zeros(7), lambda t: (r1, r2), 200)
    assert np.all(np.isfinite(record["u"]))
    errors = [np.linalg.norm(d.error[:3]) for d in record["obs"]]
    assert errors[-1] < 0.2 * errors[0], f"position error {errors[0]:.4f} -> {errors[-1]:.4f} m"


def test_more_coordinates_than_joints_has_no_stationary_solution():
    arm = cached_arm("four_link_planar")
    with pytest.raises(NoStationarySolutionError, match=r"6 coordinates .* 4 joints"):
        lq_controller(arm, coordinates="pose", dt=PAPER_DT, weights=GENERIC_WEIGHTS)
    with pytest.raises(NoStationarySolutionError):  # a joint-velocity weight does not help
        lq_controller(
            arm,
            coordinates="pose",
            dt=PAPER_DT,
            weights=cl.Weights(task=1.0, velocity=1.0, torque=1.0, joint_velocity=1.0),
        )


def test_errors_are_library_errors_and_value_errors():
    for error in (
        WeightError,
        ParameterError,
        PreviewWindowError,
        NonFiniteError,
        ShapeError,
        NoStationarySolutionError,
    ):
        assert issubclass(error, CartesianLQError) and issubclass(error, ValueError)


def test_preview_terminal_option_is_checked_and_reported():
    arm = cached_arm("four_link_planar")
    with pytest.raises(cl.ParameterError, match="preview_terminal"):
        lq_controller(
            arm,
            coordinates="planar",
            dt=PAPER_DT,
            weights=cl.Weights.paper(),
            extra=PAPER_EXTRA,
            riccati="preview",
            horizon=10,
            preview_terminal="infinite",
        )


def test_with_weights_is_a_fresh_controller_with_the_same_settings():
    original = paper_controller(riccati=cl.controller.Warm(iterations=3), discretization="zoh")
    q = np.radians([30.0, -60.0, 75.0, -90.0])
    r1, r2 = paper_reference(0.0)
    u = original.step(q, np.zeros(4), r1, r2)
    copy = original.with_weights()
    assert copy is not original and copy.state.R is None  # no warm start carried
    for name in ("scheme", "model", "discretization", "implementation", "dt"):
        assert getattr(copy, name) == getattr(original, name), name
    np.testing.assert_array_equal(copy.step(q, np.zeros(4), r1, r2), u)
    paper = cl.Weights.paper()
    softer = original.with_weights(dataclasses.replace(paper, torque=np.asarray(paper.torque) * 10))
    assert softer.weights is not original.weights and softer.scheme == original.scheme
