"""The constrained step (cartesian_lq.limits, limits="all") against independent computations.

* the QP's solution against a brute-force active-set enumeration (every assignment of
  each constraint to free / at its lower bound / at its upper bound, the KKT system of
  each, the best feasible one: the optimum of a convex QP), to 1e-7 relative;
* the speed window against a step-by-step braking simulation of the discrete model;
* limits="all" equal to limits="torque" (today's command) to the last bit wherever no
  limit is active, in both implementations;
* the compiled and the numpy step equal under active limits (1e-9 of the torques);
* finite commands within ±u_max, never an exception, under a fuzz of bad states;
* a closed-loop Panda run into joint 4's range limit that stays inside with "all" and
  goes past it with "torque" (the test can fail).
"""

from __future__ import annotations

import functools
import itertools

import numpy as np
import pytest

import cartesian_lq as cl
from cartesian_lq import limits
from cartesian_lq._compiled.limits import T_SETTINGS, velocity_window
from cartesian_lq.apps.track import run_track
from cartesian_lq.errors import ParameterError
from cartesian_lq.studies.limit_scenarios import joint_limit_reference

QP_RTOL = 1e-7


@functools.cache
def tracked(name: str):
    run = run_track(name, duration=0.03, weights="bryson")
    assert run.summary["all_finite"]
    return run


def controller(run, implementation: str, limits_mode: str) -> cl.CartesianLQController:
    return run.controller.with_options(implementation=implementation, limits=limits_mode)


# ------------------------------------------------------------------ the QP itself
def brute_force(H, x_star, A_rows, lower, upper):
    """min ½ (x − x*)ᵀ H (x − x*) s.t. lower <= [I; A] x <= upper, by enumeration."""
    n = H.shape[0]
    G = np.vstack((np.eye(n), A_rows))
    best, best_cost = None, np.inf
    for assignment in itertools.product((0, 1, 2), repeat=G.shape[0]):
        active = [i for i, a in enumerate(assignment) if a]
        if len(active) > n:
            continue
        target = np.array([lower[i] if assignment[i] == 1 else upper[i] for i in active])
        Ga = G[active]
        k = len(active)
        K = np.block([[H, Ga.T], [Ga, np.zeros((k, k))]])
        rhs = np.concatenate((H @ x_star, target))
        try:
            x = np.linalg.solve(K, rhs)[:n]
        except np.linalg.LinAlgError:
            continue
        values = G @ x
        if np.all(values >= lower - 1e-9) and np.all(values <= upper + 1e-9):
            cost = 0.5 * (x - x_star) @ H @ (x - x_star)
            if cost < best_cost:
                best, best_cost = x, cost
    return best


@pytest.mark.parametrize("seed", range(6))
def test_qp_solution_equals_brute_force_enumeration(seed):
    rng = np.random.default_rng(seed)
    nv = 3
    F = rng.standard_normal((nv, nv))
    S = F @ F.T + 0.5 * np.eye(nv)
    B_inv = rng.standard_normal((nv, nv)) + 2.0 * np.eye(nv)
    x_star = 3.0 * rng.standard_normal(nv)
    v = 0.2 * rng.standard_normal(nv)
    u_a0 = 0.5 * rng.standard_normal(nv)
    command_limit = np.full(nv, 2.5)
    speed = np.full(nv, 1.0)
    window = np.vstack((-speed, speed))
    window[1, seed % nv] = 0.3  # one range margin tighter than the speed limit
    qp = limits.LimitQP(nv)
    solution = qp.solve_problem(S, x_star, B_inv, u_a0, command_limit, v, window, speed)
    lower = np.concatenate((window[0] - v, -command_limit - u_a0))
    upper = np.concatenate((window[1] - v, command_limit - u_a0))
    expected = brute_force(S, x_star, B_inv, lower, upper)
    assert expected is not None, "the test problem must be feasible"
    assert solution.fallback is None
    scale = max(1.0, float(np.max(np.abs(expected))))
    assert np.max(np.abs(solution.x - expected)) <= QP_RTOL * scale
    np.testing.assert_allclose(solution.u, B_inv @ solution.x, rtol=0, atol=1e-7 * scale)
    # the flags name the bounds the solution sits on
    at_window = (np.abs(v + solution.x - window[0]) < 1e-7) | (
        np.abs(v + solution.x - window[1]) < 1e-7
    )
    assert np.array_equal(solution.limited & (limits.SPEED | limits.POSITION) != 0, at_window)
    # solved again by the same object: the same solution
    again = qp.solve_problem(S, x_star, B_inv, u_a0, command_limit, v, window, speed)
    assert np.max(np.abs(again.x - expected)) <= QP_RTOL * scale


def test_conflicting_limits_keep_the_torque_limits_and_relax_the_window():
    nv = 2
    S = np.eye(nv)
    B_inv = np.eye(nv) * 10.0  # 0.1 rad/s of velocity change per unit of command
    window = np.array([[2.0, -1.0], [3.0, 1.0]])  # joint 0 must speed up by 2 rad/s
    solution = limits.LimitQP(nv).solve_problem(
        S, np.zeros(nv), B_inv, np.zeros(nv), np.full(nv, 1.0), np.zeros(nv), window, np.ones(nv)
    )
    assert solution.fallback is not None and "relaxed" in solution.fallback
    assert np.all(np.abs(solution.u) <= 1.0 + 1e-12)
    assert solution.u[0] == pytest.approx(1.0, abs=1e-6)  # as close to the window as allowed


# ------------------------------------------------------------------ the window
def brake(q_next, v_next, a, dt):
    """Farthest position of the discrete model braking at ``a`` from (q(k+1), q̇(k+1))."""
    q, v, farthest = q_next, v_next, q_next
    while v > 0.0:
        q += dt * v
        farthest = max(farthest, q)
        v -= a * dt
    return farthest


@pytest.mark.parametrize("distance", [0.0, 1e-4, 0.01, 0.3])
def test_window_is_the_stopping_speed_of_the_discrete_model(distance):
    """One joint, no gravity: hi stops exactly within the limit; the formula's root."""
    dt, upper, u_max, inertia = 1e-3, 1.0, 10.0, 0.5
    table = np.zeros((8, 2))  # at least 2 columns: the settings row holds 2 values
    table[:, 0] = (-np.inf, upper, np.inf, 1.0, 0.0, u_max, 0.0, 0.0)
    table[T_SETTINGS, :2] = (dt, 0.5)
    a = 0.5 * u_max / inertia
    v = 0.0
    q = upper - distance
    window = np.empty((2, 1))
    velocity_window(np.array([q]), np.array([v]), np.array([[inertia]]), np.zeros(1), table, window)
    hi = window[1, 0]
    assert dt * hi + hi**2 / (2.0 * a) == pytest.approx(distance, rel=1e-12, abs=1e-15)
    assert brake(q, hi, a, dt) <= upper + 1e-15
    # and the python reading of the same function (the numpy step's) is the same
    other = np.empty((2, 1))
    velocity_window.py_func(
        np.array([q]), np.array([v]), np.array([[inertia]]), np.zeros(1), table, other
    )
    assert np.array_equal(window, other)


def test_window_speed_limit_and_past_the_limit():
    dt = 1e-3
    table = np.zeros((8, 2))
    table[:, 0] = (-1.0, 1.0, 2.0, 1.0, 0.0, np.inf, 0.0, 0.0)  # no torque limit
    table[:, 1] = (-1.0, 1.0, 2.0, 1.0, 0.0, 5.0, 0.0, 0.0)
    table[T_SETTINGS, :2] = (dt, 0.5)
    window = np.empty((2, 2))
    q = np.array([0.0, 1.0 + 1e-3])  # joint 1 past its upper limit, at rest
    velocity_window(q, np.zeros(2), np.eye(2), np.zeros(2), table, window)
    np.testing.assert_array_equal(window[:, 0], [-2.0, 2.0])  # far from both limits
    assert window[1, 1] == pytest.approx(-1.0)  # back by 1 mm in one sample: -1 rad/s


def test_limit_mode_errors():
    with pytest.raises(ParameterError, match="limits"):
        limits.limit_mode("hard")
    with pytest.raises(ParameterError, match="braking"):
        limits.limit_table(tracked("four_link_planar").arm, cl.Actuators.ideal(np.ones(4)), 1e-3, 0)


# ------------------------------------------------------------------ in the step
def replay_pair(run, first, second, states):
    """Step two controllers along ``states``; yields (u_first, u_second, diagnostics)."""
    for k, (q, v) in enumerate(zip(*states, strict=True)):
        target = run.reference.sample(k * run.controller.dt)
        a = first.step_reference(q, v, target)
        b = second.step_reference(q, v, target)
        yield a, b, first.diagnostics, second.diagnostics


@pytest.mark.parametrize("implementation", ["compiled", "numpy"])
@pytest.mark.parametrize("name", ["four_link_planar", "panda"])
def test_no_active_limit_is_todays_command(name, implementation):
    run = tracked(name)
    states = (run.result.q, run.result.v)
    pair = (controller(run, implementation, "all"), controller(run, implementation, "torque"))
    for a, b, d, e in replay_pair(run, *pair, states):
        assert not np.any(d.limited)
        np.testing.assert_array_equal(a, b)  # within 1e-12: the very same numbers
        assert d.fallback == e.fallback


def driven_states(run, joint: int, speed: float):
    """The run's states with ``joint`` put next to its upper limit and driven into it."""
    q, v = np.array(run.result.q), np.array(run.result.v)
    upper = run.arm.upper_limits[joint]
    q[:, joint] = upper - np.linspace(0.05, -0.01, q.shape[0])
    v[:, joint] = speed
    return q, v


def test_compiled_and_numpy_agree_under_active_limits():
    run = tracked("panda")
    states = driven_states(run, 3, 1.5)
    fast, reference = controller(run, "compiled", "all"), controller(run, "numpy", "all")
    active = 0
    for a, b, d, e in replay_pair(run, fast, reference, states):
        scale = float(np.max(np.abs(b)))
        assert np.max(np.abs(a - b)) <= 1e-7 * scale, (a, b)
        np.testing.assert_array_equal(d.limited, e.limited)
        assert d.fallback == e.fallback
        assert np.all(np.abs(a) <= run.arm.effort_limits)
        active += bool(d.limited[3] & (limits.POSITION | limits.SPEED))
    assert active >= 10, "joint 4 must meet its range limit in most steps"


@pytest.mark.parametrize("implementation", ["compiled", "numpy"])
def test_bad_states_give_finite_commands_within_the_limits(implementation):
    run = tracked("panda")
    arm = run.arm
    rng = np.random.default_rng(7)
    c = controller(run, implementation, "all")
    target = run.reference.sample(0.0)
    span = arm.upper_limits - arm.lower_limits
    for _ in range(60):
        q = arm.lower_limits + span * rng.uniform(-0.2, 1.2, arm.nv)
        v = arm.velocity_limits * rng.uniform(-5.0, 5.0, arm.nv)
        u = c.step_reference(q, v, target)
        assert np.all(np.isfinite(u)), (q, v, u)
        assert np.all(np.abs(u) <= arm.effort_limits), (q, v, u)


def test_panda_driven_into_joint_4_stays_inside():
    """Closed loop: the tool sent where joint 4 would fold past its lower limit."""
    arm = tracked("panda").arm
    reference, q0, duration = joint_limit_reference(arm)
    peaks = {}
    for mode in ("all", "torque"):
        run = controller(tracked("panda"), "compiled", mode)
        result = cl.simulate(arm, run, reference, q0, duration=duration)
        metrics = result.metrics()
        assert metrics["all_finite"]
        peaks[mode] = float(np.min(result.q[:, 3]))
        # the limit metrics against the recorded states
        margin = np.minimum(result.q - arm.lower_limits, arm.upper_limits - result.q).min(axis=0)
        np.testing.assert_allclose(metrics["range_margin"], margin, rtol=0, atol=1e-15)
        ratio = np.max(np.abs(result.v) / arm.velocity_limits)
        assert metrics["peak_speed_ratio"] == pytest.approx(ratio, rel=1e-15)
        at = np.any(
            (np.minimum(result.q - arm.lower_limits, arm.upper_limits - result.q) <= 1e-3)
            | (np.abs(result.v) >= 0.999 * arm.velocity_limits),
            axis=1,
        )
        assert metrics["time_at_limit_s"] == pytest.approx(at.sum() * result.dt)
        assert metrics["time_at_limit_s"] > 0.1
    lower = arm.lower_limits[3]
    assert peaks["torque"] < lower - 0.05, "the scenario must drive joint 4 past its limit"
    assert peaks["all"] >= lower - 1e-6, peaks


def test_describe_names_the_active_limits():
    flags = np.array([limits.TORQUE, 0, limits.POSITION | limits.SPEED], dtype=np.uint8)
    assert limits.describe(flags, ("a", "b", "c")) == "torque: a; speed: c; position: c"
    assert limits.describe(np.zeros(2, dtype=np.uint8)) == "none"
