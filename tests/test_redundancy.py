"""The range barrier on the extra coordinates (cartesian_lq.redundancy) against independent checks.

* the potential's gradient against central finite differences, on both sides of every
  joint, inside the barrier, in its tangent part and past the limit;
* the null-space directions N: the task rows of J_A map them to zero and the extra rows
  to the identity, and they are the least-norm such motions (in J_A's row space), for a
  square J_A and a redundant one;
* the shift: its stationarity condition NᵀNΔ + Nᵀ∇Φ = 0, and a decrease of the potential
  along the self-motion it asks for, against finite differences of Φ;
* the compiled shift equal to the numpy one (relative extras, planar and position
  tasks, the base rotated); the whole step's equality is in tests/test_fast_path.py;
* closed loop: a short Panda run into joint 1's range limit keeps a margin with the
  barrier, the constrained step's QP binds far less often, and the task error does not
  grow, against the same run without it (the test can fail: without the barrier the
  joint reaches its limit).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

import cartesian_lq as cl
from cartesian_lq import limits, redundancy
from cartesian_lq._compiled import barrier as compiled_barrier
from cartesian_lq.apps.track import run_track
from cartesian_lq.catalog import load_arm
from cartesian_lq.coordinates import CoordinateMap, JointPositions, TaskCoordinates
from cartesian_lq.errors import ParameterError
from cartesian_lq.studies.comparison import DT, LQ_WEIGHTS
from cartesian_lq.studies.limit_scenarios import joint_limit_reference
from cartesian_lq.studies.limit_study import _held

FD_STEP = 1e-6
FD_RTOL = 1e-6


@functools.cache
def tracked(name: str):
    run = run_track(name, duration=0.02, weights="bryson")
    assert run.summary["all_finite"]
    return run


def near_limits(arm: cl.Arm, rng: np.random.Generator, count: int) -> np.ndarray:
    """Configurations with every joint within 0.4 rad of one of its limits (some past)."""
    lower, upper = np.asarray(arm.lower_limits), np.asarray(arm.upper_limits)
    depth = rng.uniform(-0.05, 0.4, (count, arm.nv))
    side = rng.integers(0, 2, (count, arm.nv)).astype(bool)
    return np.where(side, lower + depth, upper - depth)


# ------------------------------------------------------------------- the potential
def test_gradient_matches_finite_differences():
    arm = load_arm("panda")
    table = redundancy.barrier_table(arm)
    rng = np.random.default_rng(3)
    checked = 0
    for q in near_limits(arm, rng, 40):
        gradient = redundancy.limit_gradient(q, table)
        for j in range(arm.nv):
            d = min(q[j] - table[0, j], table[1, j] - q[j])
            d0 = table[2, j]
            if abs(d - d0) < 1e-4 or abs(d - 0.1 * d0) < 1e-4:  # the kinks of C¹
                continue
            step = np.zeros(arm.nv)
            step[j] = FD_STEP
            plus = redundancy.limit_potential(q + step, table)
            minus = redundancy.limit_potential(q - step, table)
            fd = (plus - minus) / (2 * FD_STEP)
            assert abs(gradient[j] - fd) <= FD_RTOL * max(abs(fd), 1.0), (
                f"joint {j} at distance {d:.4f}: gradient {gradient[j]:.9g} vs FD {fd:.9g}"
            )
            checked += gradient[j] != 0.0
    assert checked > 100, "most joints must lie inside their barrier"


def test_potential_shape():
    """Zero beyond d0, ½ (d0 − d)² to first order near the edge, finite past the limit."""
    arm = load_arm("panda")
    table = redundancy.barrier_table(arm, 0.3)
    q = np.asarray(arm.q_nominal, dtype=float).copy()
    assert redundancy.limit_potential(q, table) == 0.0  # every joint > 0.3 from its limits
    assert not np.any(redundancy.limit_gradient(q, table))
    j, lower = 0, arm.lower_limits[0]
    for depth, expected in ((0.299, 0.5e-6), (0.29, 0.5e-4)):
        q[j] = lower + depth
        w = 0.3 * (0.3 / depth - 1.0)
        assert redundancy.limit_potential(q, table) == pytest.approx(0.5 * w * w, rel=1e-12)
        assert redundancy.limit_potential(q, table) == pytest.approx(expected, rel=0.1)
        assert redundancy.limit_gradient(q, table)[j] < 0.0, "pushes up, away from lower"
    q[j] = lower - 0.1  # past the limit: the tangent, finite and steeper
    past = redundancy.limit_gradient(q, table)[j]
    q[j] = lower + 0.03
    assert np.isfinite(past) and past < redundancy.limit_gradient(q, table)[j] < 0.0
    # a quarter of a short range at most
    short = redundancy.barrier_table(arm, 10.0)
    np.testing.assert_allclose(short[2], 0.25 * (arm.upper_limits - arm.lower_limits))


@pytest.mark.parametrize("value", [-0.1, float("nan"), float("inf"), True, "0.3"])
def test_barrier_width_is_checked(value):
    with pytest.raises(ParameterError, match="limit_barrier"):
        redundancy.barrier_table(load_arm("panda"), value)


# ------------------------------------------------------------------ the null space
@pytest.mark.parametrize("name", ["panda", "four_link_planar", "macro_mini_spatial"])
def test_null_space_directions(name):
    run = tracked(name)
    cmap, q = run.controller.coordinates, run.result.q[0]
    chart = run.controller.chart_policy.select(run.arm.frame_placement(q).rotation, "zyz")
    J = cmap.compute(q, chart).jacobian
    p, m = cmap.task_size, cmap.size
    N = redundancy.null_space_directions(J, p)
    target = np.zeros((m, m - p))
    target[p:] = np.eye(m - p)
    np.testing.assert_allclose(
        J @ N, target, rtol=0, atol=1e-10 * np.abs(J).max() * np.abs(N).max()
    )
    np.testing.assert_allclose(N, np.linalg.inv(J)[:, p:], rtol=0, atol=1e-9 * np.abs(N).max())


def test_null_space_directions_of_a_redundant_map():
    """m < nv (a position task with one extra joint): the least-norm motion by lstsq."""
    arm = load_arm("panda")
    cmap = CoordinateMap(arm, TaskCoordinates("position"), [JointPositions(("panda_joint3",))])
    J = cmap.compute(arm.q_nominal).jacobian
    N = redundancy.null_space_directions(J, 3)
    expected = np.linalg.lstsq(J, np.array([0.0, 0.0, 0.0, 1.0]), rcond=None)[0]
    np.testing.assert_allclose(N[:, 0], expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["panda", "four_link_planar", "macro_mini_spatial"])
def test_shift_is_the_stationary_point_and_lowers_the_potential(name):
    run = tracked(name)
    arm, cmap = run.arm, run.controller.coordinates
    table = redundancy.barrier_table(arm)
    p = cmap.task_size
    rng = np.random.default_rng(5)
    q0 = np.asarray(run.result.q[0])
    moved = 0
    for _ in range(20):
        q = q0.copy()
        j = rng.integers(arm.nv)
        q[j] = arm.lower_limits[j] + rng.uniform(0.05, 0.28)  # one joint inside
        J = cmap.compute(q).jacobian
        N = redundancy.null_space_directions(J, p)
        gradient = redundancy.limit_gradient(q, table)
        shift = redundancy.extra_reference_shift(q, J, p, table)
        motion = N @ shift
        if np.max(np.abs(motion)) < table[2].max() * (1 - 1e-12):  # not scaled down
            np.testing.assert_allclose(
                N.T @ N @ shift, -N.T @ gradient, rtol=0, atol=1e-10 * np.abs(N.T @ gradient).max()
            )
        if np.max(np.abs(motion)) > 1e-6:
            # the potential's slope along the motion, by finite differences: downhill
            epsilon = 1e-6 / np.max(np.abs(motion))
            plus = redundancy.limit_potential(q + epsilon * motion, table)
            minus = redundancy.limit_potential(q - epsilon * motion, table)
            slope = (plus - minus) / (2 * epsilon)
            assert slope == pytest.approx(gradient @ motion, rel=1e-5, abs=1e-12)
            assert slope < 0.0, (name, j, slope)
            moved += 1
    assert moved >= 5, "the null space must move most of the joints"


# --------------------------------------------------------- the compiled shift
@pytest.mark.parametrize(
    ("name", "coordinates"),
    [
        ("panda", None),
        ("panda", "position"),
        ("four_link_planar", None),
        ("macro_mini_spatial", None),
    ],
)
def test_compiled_shift_equals_numpy(name, coordinates):
    """The kernel's barrier_shift (its own Cholesky solves) against numpy's, on J_A."""
    run = run_track(name, coordinates=coordinates, duration=0.01, weights="bryson")
    config = run.controller.config
    assert config.barrier is not None, "limits='all' with extra coordinates: barrier on"
    m, p, nv = config.m, config.p, run.arm.nv
    square, small = np.zeros((2, m, m)), np.zeros((2, m - p, m - p))
    Nt, vectors = np.zeros((m - p, nv)), np.zeros((4, m + nv))
    rng = np.random.default_rng(11)
    shifted = 0
    for q in near_limits(run.arm, rng, 25):
        J_A = config.coordinates.compute(q, "rpy").jacobian
        z = rng.normal(size=m + nv)
        shift = redundancy.extra_reference_shift(q, J_A, p, config.barrier)
        expected = z.copy()
        expected[p:m] -= shift
        moved = compiled_barrier.barrier_shift(
            q, J_A, p, config.barrier, square, small, Nt, vectors, z
        )
        assert moved == bool(np.any(shift)), (q, shift)
        np.testing.assert_allclose(z, expected, rtol=1e-10, atol=1e-12, err_msg=f"{name} at {q}")
        shifted += moved
    assert shifted >= 10


def test_compiled_constants_are_the_modules():
    assert compiled_barrier.INNER_FRACTION == redundancy.INNER_FRACTION
    assert (compiled_barrier.B_LOWER, compiled_barrier.B_UPPER, compiled_barrier.B_WIDTH) == (
        redundancy.B_LOWER,
        redundancy.B_UPPER,
        redundancy.B_WIDTH,
    )


# ---------------------------------------------------------------- the controller
def test_barrier_option():
    run = tracked("panda")
    c = run.controller
    kwargs = dict(coordinates=c.task, dt=c.dt, weights=c.weights)
    extra = c.coordinates.extra
    arm = run.arm
    assert cl.CartesianLQController(arm, extra=extra, limits="all", **kwargs).limits.barrier == 0.3
    assert cl.CartesianLQController(arm, extra=extra, limits="torque", **kwargs).limits.barrier == 0
    on = cl.CartesianLQController(arm, extra=extra, limits=cl.Limits(barrier=0.2), **kwargs)
    assert on.limits.barrier == 0.2 and on.with_weights().limits.barrier == 0.2
    off = cl.CartesianLQController(arm, extra=extra, limits=cl.Limits("all", barrier=0), **kwargs)
    assert off.config.barrier is None
    ur5 = tracked("ur5").controller  # 6 joints, a pose: no extra coordinates
    six = dict(coordinates=ur5.task, dt=ur5.dt, weights=ur5.weights)
    assert cl.CartesianLQController(ur5.arm, limits="all", **six).limits.barrier == 0.0
    with pytest.raises(ParameterError, match="no extra coordinates"):
        cl.CartesianLQController(ur5.arm, limits=cl.Limits(barrier=0.3), **six)
    for bad in (-1.0, float("nan"), "x"):
        with pytest.raises(ParameterError, match="Limits: barrier"):
            cl.CartesianLQController(arm, extra=extra, limits=cl.Limits(barrier=bad), **kwargs)


def test_panda_run_into_joint_1_keeps_a_margin_with_the_barrier():
    """The tool sent where joint 1 would turn 0.15 rad past its upper limit (reachable
    inside the ranges by another elbow angle): the null space keeps the joint off it."""
    panda = load_arm("panda")
    reference, q0, _ = joint_limit_reference(panda, 0, side="upper")
    extra = (_held(panda, "panda_joint3", q0),)  # the elbow's turn held, as in the limit study
    runs = {}
    for barrier in (0.0, redundancy.RANGE_BARRIER):
        controller = cl.CartesianLQController(
            panda,
            coordinates="pose",
            dt=DT,
            weights=LQ_WEIGHTS,
            extra=extra,
            limits=cl.Limits("all", barrier=barrier),
        )
        bound = [0]

        def count(k: int, total: int, controller=controller, bound=bound) -> None:
            bound[0] += bool(
                np.any(controller.diagnostics.limited & (limits.SPEED | limits.POSITION))
            )

        result = cl.simulate(panda, controller, reference, q0, duration=0.8, progress=count)
        metrics = result.metrics()
        assert metrics["all_finite"]
        runs[barrier] = (metrics["range_margin"][0], bound[0], metrics["max_position_error_mm"])
    (margin_off, bound_off, error_off), (margin_on, bound_on, error_on) = runs.values()
    assert margin_off < 1e-3 and bound_off > 100, f"the scenario must reach the limit: {runs}"
    assert margin_on > 0.05, f"the barrier keeps joint 1 off its limit: {runs}"
    assert bound_on < 0.1 * bound_off, runs
    assert error_on <= 1.05 * error_off + 0.01, f"task error [mm] not larger: {runs}"
