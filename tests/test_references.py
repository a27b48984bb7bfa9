"""Tests of cartesian_lq.references.

Finite differences are central with step H = 1e-6 s; velocities and angular velocities
must match them to FD_TOL = 1e-6 (m/s or rad/s). For the fastest reference here (the
paper's, |d3p/dt3| ~ 0.01 (10 pi)^3 ~ 310 m/s^3) the truncation error is about
H^2 / 6 * 310 ~ 5e-11 and the rounding error about 2e-16 * 2 m / 2e-6 s ~ 2e-10, so
the tolerance leaves a wide margin while catching any missing factor (a ramp rate, an
omega) by orders of magnitude. Test times avoid the instants where a reference is
deliberately not differentiable (the ends of a Line, the key times of a PosePath).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cartesian_lq.errors import CartesianLQError, NonFiniteError, ParameterError, ShapeError
from cartesian_lq.references import (
    CallableReference,
    Circle,
    ConstantPose,
    FigureEight,
    Line,
    MinimumJerk,
    PaperReference,
    PosePath,
    Reference,
    ReferenceSample,
    ReferenceWindow,
    Sinusoid,
    Waypoints,
    plane_basis,
)

H = 1e-6
FD_TOL = 1e-6

ROT_A = Rotation.from_rotvec([0.3, -0.2, 0.5]).as_matrix()
ROT_B = Rotation.from_rotvec([-1.0, 0.7, 0.2]).as_matrix()
ROT_C = Rotation.from_rotvec([0.1, 1.9, -0.4]).as_matrix()


def _rz(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _spinning(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    position = np.array([0.5 + 0.1 * math.cos(2 * t), 0.1 * math.sin(2 * t), 0.3 * t])
    velocity = np.array([-0.2 * math.sin(2 * t), 0.2 * math.cos(2 * t), 0.3])
    rotation = _rz(1.5 * t) @ ROT_A
    return position, velocity, rotation, np.array([0.0, 0.0, 1.5])


def _planar(t: float) -> tuple[np.ndarray, np.ndarray]:
    return np.array([t**2, math.sin(t), 1.0]), np.array([2 * t, math.cos(t), 0.0])


def _times(low: float, high: float, count: int = 7, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(low, high, count)


# Each case: (id, factory, times at which the reference is smooth).
CASES: list[tuple[str, Callable[[], Reference], np.ndarray]] = [
    ("paper", PaperReference, _times(-0.1, 1.0)),
    ("paper-ramp", lambda: PaperReference(ramp_time=0.3), _times(-0.1, 1.0)),
    ("line", lambda: Line([0, 0, 0], [1, 2, -1], 2.0, start_time=0.5), _times(0.51, 2.49)),
    ("line-hold", lambda: Line([0, 0, 0], [1, 2, -1], 2.0, start_time=0.5), _times(2.6, 4.0)),
    ("line-speed", lambda: Line.with_speed([1, 0, 0], [1, 0.3, 0.4], 0.25), _times(0.01, 1.99)),
    ("minjerk", lambda: MinimumJerk([0.4, 0, 0.2], [0.6, -0.3, 0.5], 1.5, 0.2), _times(-1, 3)),
    ("circle", lambda: Circle([0.5, 0, 0.3], 0.1, 2.0, normal=(1, 2, 3), phase=0.4), _times(-1, 3)),
    (
        "circle-ramp-axes",
        lambda: Circle([0, 0, 1], 0.2, 1.0, axes=((1, 0, 0), (0, 1, 1)), ramp_time=0.5),
        _times(-0.2, 2.0),
    ),
    ("eight", lambda: FigureEight([0.5, 0, 0.3], 0.1, 2.0, normal=(0, 1, 0)), _times(-1, 3)),
    ("eight-ramp", lambda: FigureEight([0.5, 0, 0.3], 0.1, 2.0, ramp_time=1.0), _times(-1, 3)),
    ("sinusoid", lambda: Sinusoid([0.5, 0, 0.3], [0.1, 0.0, 0.05], 0.5, 0.3), _times(-1, 3)),
    (
        "sinusoid-ramp-phases",
        lambda: Sinusoid([0.5, 0, 0.3], [0.1, 0.1, 0.05], 0.5, [0, 1.57, 3], ramp_time=0.8),
        _times(-1, 3),
    ),
    ("constant", lambda: ConstantPose([0.1, 0.2, 0.3]), _times(-1, 3)),
    ("constant-rot", lambda: ConstantPose([0.1, 0.2, 0.3], ROT_A), _times(-1, 3)),
    (
        "waypoints",
        lambda: Waypoints([0, 0.5, 1.5, 2], [[0, 0, 0], [0.1, 0.2, 0], [0.3, 0, 0.1], [0, 0, 0]]),
        _times(0.01, 1.99),
    ),
    (
        "waypoints-rot",
        lambda: Waypoints(
            [0, 1, 2.5], [[0, 0, 0], [0.1, 0.2, 0], [0.3, 0, 0.1]], [ROT_A, ROT_B, ROT_C]
        ),
        _times(0.01, 2.49),
    ),
    (
        "posepath",
        lambda: PosePath(Circle([0, 0, 0], 0.1, 1.0), [0, 1, 2], [ROT_A, ROT_B, ROT_C]),
        np.concatenate([_times(-1, -0.01, 3), _times(0.01, 0.99, 3), _times(1.01, 1.99, 3)]),
    ),
    (
        "oriented-line",
        lambda: MinimumJerk([0, 0, 0], [1, 1, 1], 1).with_orientation(ROT_B),
        _times(-1, 2),
    ),
    ("callable", lambda: CallableReference(_planar), _times(-1, 3)),
    ("callable-rot", lambda: CallableReference(_spinning, True), _times(0.1, 3)),
]
IDS = [case[0] for case in CASES]


def _vee(matrix: np.ndarray) -> np.ndarray:
    return 0.5 * np.array(
        [matrix[2, 1] - matrix[1, 2], matrix[0, 2] - matrix[2, 0], matrix[1, 0] - matrix[0, 1]]
    )


def _assert_close(found: np.ndarray, expected: np.ndarray, tol: float, what: str) -> None:
    error = float(np.max(np.abs(np.asarray(found) - np.asarray(expected))))
    assert error <= tol, f"{what}: got {found}, expected {expected}, error {error:.3g} > {tol:g}"


@pytest.mark.parametrize(("name", "factory", "times"), CASES, ids=IDS)
def test_velocity_is_derivative_of_position(name, factory, times):
    reference = factory()
    for t in times:
        difference = (reference.sample(t + H).position - reference.sample(t - H).position) / (2 * H)
        _assert_close(reference.sample(t).velocity, difference, FD_TOL, f"{name} at t={t}")


ORIENTED = [case for case in CASES if case[1]().has_orientation]


def test_oriented_cases_are_the_expected_ones():
    assert {case[0] for case in ORIENTED} == {
        "constant-rot",
        "waypoints-rot",
        "posepath",
        "oriented-line",
        "callable-rot",
    }


@pytest.mark.parametrize(("name", "factory", "times"), ORIENTED, ids=[c[0] for c in ORIENTED])
def test_angular_velocity_is_rotation_rate_in_base_frame(name, factory, times):
    reference = factory()
    for t in times:
        sample = reference.sample(t)
        rate = (reference.sample(t + H).rotation - reference.sample(t - H).rotation) / (2 * H)
        expected = _vee(rate @ sample.rotation.T)
        _assert_close(sample.angular_velocity, expected, FD_TOL, f"{name} omega at t={t}")
        _assert_close(sample.rotation.T @ sample.rotation, np.eye(3), 1e-12, f"{name} R^T R")


@pytest.mark.parametrize(("name", "factory", "times"), CASES, ids=IDS)
def test_window_equals_stacked_samples_exactly(name, factory, times):
    reference = factory()
    window = reference.window(-0.37, 0.013, 250)
    assert isinstance(window, ReferenceWindow)
    assert len(window) == 251
    assert window.has_orientation == reference.has_orientation
    np.testing.assert_array_equal(window.times, -0.37 + 0.013 * np.arange(251))
    for k in range(len(window)):
        sample = reference.sample(-0.37 + k * 0.013)
        assert sample.time == window.times[k]
        np.testing.assert_array_equal(sample.position, window.positions[k])
        np.testing.assert_array_equal(sample.velocity, window.velocities[k])
        if reference.has_orientation:
            np.testing.assert_array_equal(sample.rotation, window.rotations[k])
            np.testing.assert_array_equal(sample.angular_velocity, window.angular_velocities[k])
        else:
            assert sample.rotation is None and sample.angular_velocity is None
            assert window.rotations is None and window.angular_velocities is None
        from_window = window[k]
        np.testing.assert_array_equal(from_window.position, sample.position)


def test_single_step_window_and_read_only_arrays():
    window = PaperReference().window(0.0, 0.001, 0)
    assert len(window) == 1
    with pytest.raises(ValueError):
        window.positions[0, 0] = 1.0
    sample = PaperReference().sample(0.0)
    with pytest.raises(ValueError):
        sample.velocity[0] = 1.0


# ------------------------------------------------------------------- PaperReference


def test_paper_reference_at_time_zero_and_defaults():
    reference = PaperReference()
    assert (reference.x0, reference.amplitude, reference.period, reference.y_speed) == (
        1.883,
        0.01,
        0.2,
        0.1,
    )
    sample = reference.sample(0.0)
    _assert_close(sample.position, [1.873, 0.0, 0.0], 1e-15, "p(0)")
    _assert_close(sample.velocity, [0.0, 0.1, 0.0], 1e-15, "v(0)")


def test_paper_reference_matches_formula():
    reference = PaperReference()
    for t in _times(0, 5, 20):
        x = 1.883 + 0.01 * math.sin(2 * math.pi * t / 0.2 - math.pi / 2)
        _assert_close(reference.sample(t).position, [x, 0.1 * t, 0.0], 1e-14, f"p({t})")
    # amplitude 10 mm (the formula), not the conclusion's 2 mm
    xs = reference.window(0.0, 0.001, 200).positions[:, 0]
    _assert_close(xs.max() - xs.min(), 0.02, 1e-9, "peak to peak x")


# ------------------------------------------------------------------------- ramps


RAMPED = [
    (PaperReference(ramp_time=0.3), PaperReference(), 0.3),
    (
        Circle([0, 0, 1], 0.2, 1.0, phase=0.7, ramp_time=0.5),
        Circle([0, 0, 1], 0.2, 1.0, phase=0.7),
        0.5,
    ),
    (FigureEight([0, 1, 0], 0.1, 2.0, ramp_time=1.0), FigureEight([0, 1, 0], 0.1, 2.0), 1.0),
    (
        Sinusoid([0, 0, 0], [0.1, 0.2, 0.0], 0.5, 0.2, ramp_time=0.8),
        Sinusoid([0, 0, 0], [0.1, 0.2, 0.0], 0.5, 0.2),
        0.8,
    ),
]


@pytest.mark.parametrize(
    ("ramped", "plain", "ramp"), RAMPED, ids=["paper", "circle", "eight", "sine"]
)
def test_ramps_start_at_rest_on_the_path_and_join_the_plain_motion(ramped, plain, ramp):
    start = ramped.sample(0.0)
    _assert_close(start.velocity, np.zeros(3), 0.0, "v(0)")
    _assert_close(start.position, plain.sample(0.0).position, 1e-15, "p(0)")
    _assert_close(ramped.sample(-2.0).position, start.position, 0.0, "hold before 0")
    _assert_close(ramped.sample(-2.0).velocity, np.zeros(3), 0.0, "v before 0")
    # zero acceleration at the start: v(h) = O(h^2)
    _assert_close(ramped.sample(1e-4).velocity, np.zeros(3), 1e-4, "v(1e-4)")
    for t in (ramp, ramp + 0.123, ramp + 1.7):
        later, shifted = ramped.sample(t), plain.sample(t - ramp / 2)
        _assert_close(later.position, shifted.position, 1e-12, f"p({t})")
        _assert_close(later.velocity, shifted.velocity, 1e-12, f"v({t})")


def test_unramped_paper_reference_has_a_velocity_step_at_zero():
    assert PaperReference().sample(0.0).velocity[1] == pytest.approx(0.1)


# ----------------------------------------------------------------- planar curves


@pytest.mark.parametrize("normal", [(0, 0, 1), (1, 0, 0), (0, 1, 0), (1, 2, 3), (-1, 1e-3, 0)])
def test_plane_basis_is_right_handed_and_orthonormal(normal):
    u, v, n = plane_basis(normal)
    basis = np.stack([u, v, n])
    _assert_close(basis @ basis.T, np.eye(3), 1e-14, "orthonormal")
    _assert_close(np.cross(u, v), n, 1e-14, "u x v = n")
    _assert_close(n, np.asarray(normal) / np.linalg.norm(normal), 1e-15, "n")
    assert plane_basis(normal)[0].tolist() == u.tolist()  # deterministic


def test_plane_basis_documented_cases():
    for normal, u, v in [
        ((0, 0, 1), (1, 0, 0), (0, 1, 0)),
        ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
        ((0, 1, 0), (1, 0, 0), (0, 0, -1)),
    ]:
        found = plane_basis(normal)
        _assert_close(found[0], u, 0.0, f"u for {normal}")
        _assert_close(found[1], v, 0.0, f"v for {normal}")
    u, v, n = plane_basis(axes=((2, 0, 0), (1, 1, 0)))
    _assert_close(np.stack([u, v, n]), np.eye(3), 1e-15, "axes")


@pytest.mark.parametrize("ramp", [0.0, 0.4])
def test_circle_radius_constant_and_in_plane(ramp):
    normal = np.array([1.0, 2.0, 3.0]) / math.sqrt(14)
    center = np.array([0.5, -0.2, 0.3])
    circle = Circle(center, 0.15, 0.8, normal=normal * 3, phase=1.0, ramp_time=ramp)
    window = circle.window(-0.5, 0.01, 300)
    offsets = window.positions - center
    _assert_close(np.linalg.norm(offsets, axis=1), np.full(301, 0.15), 1e-14, "radius")
    _assert_close(offsets @ normal, np.zeros(301), 1e-14, "distance to plane")
    _assert_close(window.velocities @ normal, np.zeros(301), 1e-14, "velocity out of plane")
    # counter-clockwise about the normal, at speed 2 pi r / T after the ramp
    late = circle.sample(ramp + 0.3)
    speed = 2 * math.pi * 0.15 / 0.8
    _assert_close(
        np.cross(late.position - center, late.velocity) @ normal, 0.15 * speed, 1e-12, "ccw"
    )


def test_circle_phase_and_period():
    circle = Circle([0, 0, 0], 2.0, 4.0, phase=math.pi / 2)
    _assert_close(circle.sample(0.0).position, [0, 2, 0], 1e-15, "phase")
    _assert_close(circle.sample(4.0).position, [0, 2, 0], 1e-14, "period")
    _assert_close(circle.sample(1.0).position, [-2, 0, 0], 1e-15, "quarter turn")


def test_figure_eight_is_gerono_lemniscate():
    eight = FigureEight([1, 1, 0], 0.2, 2.0, normal=(0, 0, 1))
    window = eight.window(0.0, 0.01, 200)
    x, y = (window.positions[:, :2] - 1.0).T / 0.2
    # Gerono lemniscate, with size 1: x^4 = x^2 - y^2
    _assert_close(x**4 - x**2 + y**2, np.zeros(201), 1e-12, "Gerono x^4 = x^2 - y^2")
    _assert_close(eight.sample(0.0).position, [1, 1, 0], 1e-15, "crossing at t = 0")
    assert np.ptp(window.positions[:, 0]) == pytest.approx(0.4, abs=1e-6)
    assert np.ptp(window.positions[:, 1]) == pytest.approx(0.2, abs=1e-3)


def test_sinusoid_values():
    sine = Sinusoid([1, 2, 3], [0.1, -0.2, 0.0], 0.5)
    _assert_close(sine.sample(0.125).position, [1.1, 1.8, 3.0], 1e-15, "quarter period")
    _assert_close(sine.sample(0.0).velocity, [0.1 * 4 * math.pi, -0.2 * 4 * math.pi, 0], 1e-14, "v")


# ------------------------------------------------------------ lines and waypoints


def test_line_constant_velocity_then_hold():
    line = Line([0, 0, 0], [1, 2, -1], 2.0, start_time=0.5)
    _assert_close(line.sample(0.0).position, [0, 0, 0], 0.0, "before")
    _assert_close(line.sample(0.0).velocity, [0, 0, 0], 0.0, "v before")
    _assert_close(line.sample(0.5).velocity, [0.5, 1, -0.5], 1e-15, "v at start")
    _assert_close(line.sample(1.5).position, [0.5, 1, -0.5], 1e-15, "half way")
    _assert_close(line.sample(2.5).position, [1, 2, -1], 1e-15, "end")
    _assert_close(line.sample(2.5).velocity, [0, 0, 0], 0.0, "v at end")
    fast = Line.with_speed([1, 0, 0], [1, 0.3, 0.4], 0.25)
    assert fast.duration == pytest.approx(2.0)
    _assert_close(np.linalg.norm(fast.sample(1.0).velocity), 0.25, 1e-15, "speed")


def test_minimum_jerk_endpoints_and_rest():
    start, goal = np.array([0.4, 0, 0.2]), np.array([0.6, -0.3, 0.5])
    move = MinimumJerk(start, goal, 1.5, start_time=0.2)
    for t, where in ((-1.0, start), (0.2, start), (1.7, goal), (9.0, goal)):
        sample = move.sample(t)
        _assert_close(sample.position, where, 1e-15, f"p({t})")
        _assert_close(sample.velocity, np.zeros(3), 0.0, f"v({t})")
    _assert_close(move.sample(0.95).position, (start + goal) / 2, 1e-15, "midpoint")
    peak = 1.875 * (goal - start) / 1.5  # 15/8 of the mean velocity
    _assert_close(move.sample(0.95).velocity, peak, 1e-14, "peak velocity")
    for t in (0.2, 1.7):  # zero acceleration at both ends
        acceleration = (move.sample(t + H).velocity - move.sample(t - H).velocity) / (2 * H)
        _assert_close(acceleration, np.zeros(3), 1e-4, f"a({t})")


def test_waypoints_pass_through_waypoints_and_hold():
    times = [0.0, 0.5, 1.5, 2.0]
    positions = np.array([[0, 0, 0], [0.1, 0.2, 0], [0.3, 0, 0.1], [0.2, 0.1, 0.4]])
    rotations = [ROT_A, ROT_B, ROT_C, ROT_A]
    path = Waypoints(times, positions, rotations)
    assert path.has_orientation
    for k, t in enumerate(times):
        sample = path.sample(t)
        _assert_close(sample.position, positions[k], 1e-14, f"waypoint {k}")
        _assert_close(sample.rotation, rotations[k], 1e-12, f"rotation {k}")
    for t in (0.0, 2.0, -1.0, 5.0):
        _assert_close(path.sample(t).velocity, np.zeros(3), 1e-14, f"clamped v({t})")
    _assert_close(path.sample(-1.0).position, positions[0], 0.0, "hold before")
    _assert_close(path.sample(5.0).position, positions[-1], 1e-14, "hold after")
    _assert_close(path.sample(5.0).angular_velocity, np.zeros(3), 0.0, "omega after")
    assert not Waypoints(times, positions).has_orientation


def test_waypoints_are_c2_inside():
    path = Waypoints([0, 0.5, 1.5, 2], [[0, 0, 0], [0.1, 0.2, 0], [0.3, 0, 0.1], [0, 0, 0]])

    def acceleration(t):
        return (path.sample(t + 1e-5).velocity - path.sample(t - 1e-5).velocity) / 2e-5

    for knot in (0.5, 1.5):
        _assert_close(acceleration(knot - 1e-3), acceleration(knot + 1e-3), 0.05, f"a at {knot}")


# ------------------------------------------------------------------- orientation


def test_pose_path_interpolates_keys_with_constant_rate():
    path = PosePath(ConstantPose([0, 0, 0]), [0, 1, 3], [ROT_A, ROT_B, ROT_C])
    for t, rotation in ((0.0, ROT_A), (1.0, ROT_B), (3.0, ROT_C), (-2.0, ROT_A), (7.0, ROT_C)):
        _assert_close(path.sample(t).rotation, rotation, 1e-12, f"R({t})")
    step = Rotation.from_matrix(ROT_C @ ROT_B.T).as_rotvec() / 2.0
    for t in (1.0, 1.5, 2.9):
        _assert_close(path.sample(t).angular_velocity, step, 1e-12, f"omega({t})")
    for t in (-1.0, 3.0, 4.0):
        _assert_close(path.sample(t).angular_velocity, np.zeros(3), 0.0, f"omega({t})")


def test_with_orientation_keeps_position_and_fixes_rotation():
    circle = Circle([0, 0, 0], 0.1, 1.0)
    posed = circle.with_orientation(ROT_B)
    assert posed.has_orientation and not circle.has_orientation
    for t in (0.0, 0.3, 12.0):
        _assert_close(posed.sample(t).position, circle.sample(t).position, 0.0, "p")
        _assert_close(posed.sample(t).rotation, ROT_B, 1e-15, "R")
        _assert_close(posed.sample(t).angular_velocity, np.zeros(3), 0.0, "omega")


def test_constant_pose_is_a_set_point():
    pose = ConstantPose([0.1, 0.2, 0.3], ROT_A)
    window = pose.window(0.0, 0.1, 5)
    _assert_close(window.positions, np.tile([0.1, 0.2, 0.3], (6, 1)), 0.0, "p")
    _assert_close(window.velocities, np.zeros((6, 3)), 0.0, "v")
    _assert_close(window.rotations, np.tile(ROT_A, (6, 1, 1)), 1e-15, "R")
    _assert_close(window.angular_velocities, np.zeros((6, 3)), 0.0, "omega")
    assert not ConstantPose([0, 0, 0]).has_orientation


def test_nearly_orthonormal_rotation_is_accepted_and_projected():
    noisy = ROT_A + 1e-8 * np.random.default_rng(1).standard_normal((3, 3))
    rotation = ConstantPose([0, 0, 0], noisy).rotation
    _assert_close(rotation.T @ rotation, np.eye(3), 1e-14, "projected")
    _assert_close(rotation, ROT_A, 1e-7, "close to input")


def test_callable_reference_returns_what_fn_returns():
    reference = CallableReference(_spinning, returns_orientation=True)
    sample = reference.sample(0.4)
    expected = _spinning(0.4)
    for found, want in zip(
        (sample.position, sample.velocity, sample.rotation, sample.angular_velocity),
        expected,
        strict=True,
    ):
        _assert_close(found, want, 1e-15, "callable")


# -------------------------------------------------------------------- bad inputs


NOT_ROTATION = np.diag([1.0, 1.0, 1.01])
REFLECTION = np.diag([1.0, 1.0, -1.0])

BAD = [
    # non-finite
    ("nan-t", lambda: PaperReference().sample(float("nan")), NonFiniteError),
    ("inf-t", lambda: PaperReference().sample(float("inf")), NonFiniteError),
    ("nan-window-t", lambda: PaperReference().window(float("nan"), 0.1, 3), NonFiniteError),
    ("nan-dt", lambda: PaperReference().window(0.0, float("nan"), 3), NonFiniteError),
    ("nan-period", lambda: PaperReference(period=float("nan")), NonFiniteError),
    ("nan-center", lambda: Circle([0, float("nan"), 0], 1, 1), NonFiniteError),
    ("inf-amplitude", lambda: Sinusoid([0, 0, 0], [0, np.inf, 0], 1), NonFiniteError),
    ("nan-position", lambda: ConstantPose([0, 0, np.nan]), NonFiniteError),
    ("nan-waypoint-time", lambda: Waypoints([0, np.nan], np.zeros((2, 3))), NonFiniteError),
    ("nan-waypoint", lambda: Waypoints([0, 1], [[0, 0, 0], [0, np.nan, 0]]), NonFiniteError),
    ("nan-key-time", lambda: PosePath(ConstantPose([0, 0, 0]), [np.nan], [ROT_A]), NonFiniteError),
    ("nan-rotation", lambda: ConstantPose([0, 0, 0], np.full((3, 3), np.nan)), NonFiniteError),
    ("nan-start-time", lambda: MinimumJerk([0, 0, 0], [1, 0, 0], 1, np.nan), NonFiniteError),
    ("nan-normal", lambda: Circle([0, 0, 0], 1, 1, normal=(0, 0, np.nan)), NonFiniteError),
    # shapes
    ("array-t", lambda: PaperReference().sample(np.array([0.0, 1.0])), ShapeError),
    ("center-2", lambda: Circle([0, 0], 1, 1), ShapeError),
    ("amplitude-2", lambda: Sinusoid([0, 0, 0], [1, 1], 1), ShapeError),
    ("phase-2", lambda: Sinusoid([0, 0, 0], [1, 1, 1], 1, phase=[0, 1]), ShapeError),
    ("start-4", lambda: Line([0, 0, 0, 0], [1, 0, 0], 1), ShapeError),
    ("goal-2", lambda: MinimumJerk([0, 0, 0], [1, 0], 1), ShapeError),
    ("normal-2", lambda: FigureEight([0, 0, 0], 1, 1, normal=(0, 1)), ShapeError),
    ("radius-array", lambda: Circle([0, 0, 0], [1.0, 2.0], 1), ShapeError),
    ("waypoints-2d", lambda: Waypoints([0, 1], np.zeros((2, 2))), ShapeError),
    ("waypoints-count", lambda: Waypoints([0, 1, 2], np.zeros((2, 3))), ShapeError),
    ("one-waypoint", lambda: Waypoints([0], np.zeros((1, 3))), ShapeError),
    ("waypoint-rot-count", lambda: Waypoints([0, 1], np.zeros((2, 3)), [ROT_A]), ShapeError),
    ("rotation-shape", lambda: ConstantPose([0, 0, 0], np.eye(2)), ShapeError),
    (
        "key-rot-shape",
        lambda: PosePath(ConstantPose([0, 0, 0]), [0, 1], np.zeros((2, 3))),
        ShapeError,
    ),
    (
        "key-times-2d",
        lambda: PosePath(ConstantPose([0, 0, 0]), [[0, 1]], [ROT_A, ROT_B]),
        ShapeError,
    ),
    ("orientation-shape", lambda: Circle([0, 0, 0], 1, 1).with_orientation(np.eye(4)), ShapeError),
    (
        "sample-half-rotation",
        lambda: ReferenceSample(0.0, np.zeros(3), np.zeros(3), np.eye(3)),
        ShapeError,
    ),
    # parameters
    ("period-0", lambda: PaperReference(period=0.0), ParameterError),
    ("period-neg", lambda: Circle([0, 0, 0], 1, -1), ParameterError),
    ("radius-0", lambda: Circle([0, 0, 0], 0, 1), ParameterError),
    ("radius-neg", lambda: Circle([0, 0, 0], -0.1, 1), ParameterError),
    ("size-0", lambda: FigureEight([0, 0, 0], 0, 1), ParameterError),
    ("eight-period-0", lambda: FigureEight([0, 0, 0], 1, 0), ParameterError),
    ("sine-period-neg", lambda: Sinusoid([0, 0, 0], [1, 0, 0], -2), ParameterError),
    ("duration-0", lambda: Line([0, 0, 0], [1, 0, 0], 0), ParameterError),
    ("duration-neg", lambda: MinimumJerk([0, 0, 0], [1, 0, 0], -1), ParameterError),
    ("speed-0", lambda: Line.with_speed([0, 0, 0], [1, 0, 0], 0), ParameterError),
    ("speed-no-distance", lambda: Line.with_speed([0, 0, 0], [0, 0, 0], 1), ParameterError),
    ("ramp-neg", lambda: Circle([0, 0, 0], 1, 1, ramp_time=-0.1), ParameterError),
    ("paper-ramp-neg", lambda: PaperReference(ramp_time=-1), ParameterError),
    ("string-period", lambda: Circle([0, 0, 0], 1, "fast"), ParameterError),
    ("dt-0", lambda: PaperReference().window(0.0, 0.0, 3), ParameterError),
    ("dt-neg", lambda: PaperReference().window(0.0, -0.1, 3), ParameterError),
    ("steps-neg", lambda: PaperReference().window(0.0, 0.1, -1), ParameterError),
    ("steps-float", lambda: PaperReference().window(0.0, 0.1, 2.5), ParameterError),
    ("steps-bool", lambda: PaperReference().window(0.0, 0.1, True), ParameterError),
    ("times-equal", lambda: Waypoints([0, 1, 1], np.zeros((3, 3))), ParameterError),
    ("times-decreasing", lambda: Waypoints([0, 2, 1], np.zeros((3, 3))), ParameterError),
    (
        "key-times-decreasing",
        lambda: PosePath(ConstantPose([0, 0, 0]), [1, 0], [ROT_A, ROT_B]),
        ParameterError,
    ),
    ("not-orthonormal", lambda: ConstantPose([0, 0, 0], NOT_ROTATION), ParameterError),
    ("reflection", lambda: ConstantPose([0, 0, 0], REFLECTION), ParameterError),
    (
        "orientation-reflection",
        lambda: Line([0, 0, 0], [1, 0, 0], 1).with_orientation(REFLECTION),
        ParameterError,
    ),
    (
        "waypoint-bad-rotation",
        lambda: Waypoints([0, 1], np.zeros((2, 3)), [ROT_A, NOT_ROTATION]),
        ParameterError,
    ),
    (
        "key-bad-rotation",
        lambda: PosePath(ConstantPose([0, 0, 0]), [0, 1], [REFLECTION, ROT_A]),
        ParameterError,
    ),
    ("zero-normal", lambda: Circle([0, 0, 0], 1, 1, normal=(0, 0, 0)), ParameterError),
    ("normal-and-axes", lambda: plane_basis((0, 0, 1), ((1, 0, 0), (0, 1, 0))), ParameterError),
    ("parallel-axes", lambda: Circle([0, 0, 0], 1, 1, axes=((1, 0, 0), (2, 0, 0))), ParameterError),
    ("not-a-reference", lambda: PosePath("circle", [0], [ROT_A]), ParameterError),
    ("not-callable", lambda: CallableReference(3.0), ParameterError),
]


@pytest.mark.parametrize(("name", "call", "error"), BAD, ids=[case[0] for case in BAD])
def test_bad_input_raises(name, call, error):
    with pytest.raises(error) as raised:
        call()
    assert isinstance(raised.value, CartesianLQError)
    assert isinstance(raised.value, ValueError)
    assert str(raised.value)


BAD_RETURNS = [
    ("too-few", lambda t: (np.zeros(3),), False, ShapeError),
    ("not-tuple", lambda t: np.zeros(3), False, ShapeError),
    ("missing-rotation", lambda t: (np.zeros(3), np.zeros(3)), True, ShapeError),
    ("position-shape", lambda t: (np.zeros(2), np.zeros(3)), False, ShapeError),
    ("velocity-nan", lambda t: (np.zeros(3), np.array([0, np.nan, 0])), False, NonFiniteError),
    (
        "rotation-shape",
        lambda t: (np.zeros(3), np.zeros(3), np.eye(2), np.zeros(3)),
        True,
        ShapeError,
    ),
    ("omega-shape", lambda t: (np.zeros(3), np.zeros(3), np.eye(3), np.zeros(4)), True, ShapeError),
    (
        "omega-inf",
        lambda t: (np.zeros(3), np.zeros(3), np.eye(3), np.full(3, np.inf)),
        True,
        NonFiniteError,
    ),
    (
        "not-rotation",
        lambda t: (np.zeros(3), np.zeros(3), NOT_ROTATION, np.zeros(3)),
        True,
        ParameterError,
    ),
]


@pytest.mark.parametrize(
    ("name", "fn", "oriented", "error"), BAD_RETURNS, ids=[case[0] for case in BAD_RETURNS]
)
def test_callable_reference_checks_what_fn_returns(name, fn, oriented, error):
    reference = CallableReference(fn, returns_orientation=oriented)
    with pytest.raises(error):
        reference.sample(0.0)
    with pytest.raises(error):
        reference.window(0.0, 0.1, 2)


# ------------------------------------------------------------------ the public hook
def test_a_subclass_implements_evaluate_and_gets_sample_and_window():
    class Still(Reference):
        def evaluate(self, times):
            return np.zeros((times.size, 3)) + times[:, None], np.ones((times.size, 3)), None, None

    window = Still().window(0.0, 0.5, 2)
    np.testing.assert_array_equal(window.positions[:, 0], [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(Still().sample(0.25).position, [0.25] * 3)
