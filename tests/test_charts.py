"""Tests of cartesian_lq.charts: angle parametrisations of SO(3) and the switching policy."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from cartesian_lq import charts
from cartesian_lq.charts import (
    CHARTS,
    ChartPolicy,
    angle_difference,
    angle_rates_from_angular_velocity,
    angles_from_rotation,
    angular_velocity_from_angle_rates,
    angular_velocity_matrix,
    convert_angle_rates,
    convert_angles,
    inverse_angular_velocity_matrix,
    rotation_from_angles,
    singularity_measure,
    wrap_angle,
)
from cartesian_lq.errors import ChartError, NonFiniteError, ParameterError, ShapeError

SEED = 20240611
HYPOTHESIS = settings(derandomize=True, max_examples=200, deadline=None, database=None)
OTHER = {"zyz": "rpy", "rpy": "zyz"}


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """Uniform random rotation from a normalised Gaussian quaternion."""
    q = rng.standard_normal(4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def vee(skew: np.ndarray) -> np.ndarray:
    return np.array([skew[2, 1], skew[0, 2], skew[1, 0]])


def max_abs(a: np.ndarray) -> float:
    return float(np.max(np.abs(a)))


# ---------------------------------------------------------------- strategies

angle = st.floats(-math.pi, math.pi, allow_nan=False)
rate = st.floats(-3.0, 3.0, allow_nan=False)
rates3 = st.tuples(rate, rate, rate).map(np.array)
small = st.floats(1e-9, 1e-3, allow_nan=False)


@st.composite
def near_singular_zyz(draw: st.DrawFn) -> np.ndarray:
    eps = draw(small)
    theta = draw(st.sampled_from([eps, math.pi - eps, 0.0, math.pi]))
    return np.array([draw(angle), theta, draw(angle)])


@st.composite
def near_singular_rpy(draw: st.DrawFn) -> np.ndarray:
    eps = draw(small)
    pitch = draw(st.sampled_from([math.pi / 2 - eps, -math.pi / 2 + eps, math.pi / 2]))
    pitch = pitch * draw(st.sampled_from([1.0, -1.0]))
    return np.array([draw(angle), pitch, draw(angle)])


@st.composite
def regular_angles(draw: st.DrawFn, chart: str, margin: float = 0.1) -> np.ndarray:
    if chart == "zyz":
        middle = draw(st.floats(margin, math.pi - margin))
    else:
        middle = draw(st.floats(-math.pi / 2 + margin, math.pi / 2 - margin))
    return np.array([draw(angle), middle, draw(angle)])


# ---------------------------------------------------------------- definitions


def test_charts_constant() -> None:
    assert CHARTS == ("zyz", "rpy")
    assert set(charts.__all__) >= {"CHARTS", "ChartPolicy", "wrap_angle"}


def test_rotation_from_angles_matches_definitions() -> None:
    phi, theta, psi = 0.3, 1.1, -2.0
    expected = rot_z(phi) @ rot_y(theta) @ rot_z(psi)
    got = rotation_from_angles([phi, theta, psi], "zyz")
    assert np.allclose(got, expected, atol=1e-15, rtol=0), f"{got} != {expected}"
    roll, pitch, yaw = 0.3, -0.7, 2.5
    expected = rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)
    got = rotation_from_angles([roll, pitch, yaw], "rpy")
    assert np.allclose(got, expected, atol=1e-15, rtol=0), f"{got} != {expected}"


# ---------------------------------------------------------------- round trips


@pytest.mark.parametrize("chart", CHARTS)
def test_rotation_round_trip_random(chart: str) -> None:
    rng = np.random.default_rng(SEED)
    for _ in range(500):
        R = random_rotation(rng)
        angles = angles_from_rotation(R, chart)
        rebuilt = rotation_from_angles(angles, chart)
        error = max_abs(rebuilt - R)
        assert error < 1e-12, f"{chart}: rebuild error {error:.3e} >= 1e-12 for angles {angles}"


@pytest.mark.parametrize("chart", CHARTS)
def test_angles_are_in_canonical_ranges(chart: str) -> None:
    rng = np.random.default_rng(SEED + 1)
    for _ in range(500):
        a = angles_from_rotation(random_rotation(rng), chart)
        for k in (0, 2):
            assert -math.pi < a[k] <= math.pi, f"{chart}: angle {k} = {a[k]} outside (-pi, pi]"
        if chart == "zyz":
            assert 0.0 <= a[1] <= math.pi, f"theta = {a[1]} outside [0, pi]"
        else:
            assert -math.pi / 2 <= a[1] <= math.pi / 2, f"pitch = {a[1]} outside [-pi/2, pi/2]"


@pytest.mark.parametrize("chart", CHARTS)
@HYPOTHESIS
@given(data=st.data())
def test_angles_round_trip_away_from_singularity(chart: str, data: st.DataObject) -> None:
    angles = data.draw(regular_angles(chart))
    back = angles_from_rotation(rotation_from_angles(angles, chart), chart)
    error = max_abs(angle_difference(back, angles))
    assert error < 1e-12, f"{chart}: {angles} -> {back}, error {error:.3e} >= 1e-12"


@HYPOTHESIS
@given(angles=near_singular_zyz())
def test_rebuild_near_zyz_singularity(angles: np.ndarray) -> None:
    R = rotation_from_angles(angles, "zyz")
    back = angles_from_rotation(R, "zyz")
    error = max_abs(rotation_from_angles(back, "zyz") - R)
    assert error < 1e-9, f"{angles} -> {back}: rebuild error {error:.3e} >= 1e-9"
    theta_error = abs(back[1] - angles[1])
    assert theta_error < 1e-12, f"theta {angles[1]} -> {back[1]}"


@HYPOTHESIS
@given(angles=near_singular_rpy())
def test_rebuild_near_rpy_singularity(angles: np.ndarray) -> None:
    R = rotation_from_angles(angles, "rpy")
    back = angles_from_rotation(R, "rpy")
    error = max_abs(rotation_from_angles(back, "rpy") - R)
    assert error < 1e-9, f"{angles} -> {back}: rebuild error {error:.3e} >= 1e-9"
    pitch_error = abs(back[1] - angles[1])
    assert pitch_error < 1e-12, f"pitch {angles[1]} -> {back[1]}"


def test_singular_conventions() -> None:
    got = angles_from_rotation(rot_z(0.7), "zyz")
    assert np.allclose(got, [0.7, 0.0, 0.0], atol=1e-15, rtol=0), f"theta = 0: got {got}"
    got = angles_from_rotation(rot_z(0.9) @ rot_y(math.pi) @ rot_z(0.4), "zyz")
    assert np.allclose(got, [0.5, math.pi, 0.0], atol=1e-15, rtol=0), f"theta = pi: got {got}"
    got = angles_from_rotation(rot_z(0.9) @ rot_y(math.pi / 2) @ rot_x(0.4), "rpy")
    assert np.allclose(got, [0.0, math.pi / 2, 0.5], atol=1e-15, rtol=0), f"pitch = +90: {got}"
    got = angles_from_rotation(rot_z(0.9) @ rot_y(-math.pi / 2) @ rot_x(0.4), "rpy")
    assert np.allclose(got, [0.0, -math.pi / 2, 1.3], atol=1e-15, rtol=0), f"pitch = -90: {got}"


@pytest.mark.parametrize("chart", CHARTS)
def test_slightly_non_orthonormal_input(chart: str) -> None:
    rng = np.random.default_rng(SEED + 2)
    for _ in range(100):
        R = random_rotation(rng)
        perturbed = R * (1.0 + 1e-8) + 1e-9 * rng.standard_normal((3, 3))
        error = max_abs(rotation_from_angles(angles_from_rotation(perturbed, chart), chart) - R)
        assert error < 1e-7, f"{chart}: rebuild of perturbed rotation off by {error:.3e}"
        measure = singularity_measure(R * (1.0 + 1e-8), chart)
        assert 0.0 <= measure <= 1.0, f"measure {measure} outside [0, 1]"
    assert singularity_measure(np.eye(3) * (1 + 1e-12), "zyz") == 0.0


# ---------------------------------------------------------------- angular velocity


@pytest.mark.parametrize("chart", CHARTS)
@HYPOTHESIS
@given(data=st.data(), rates=rates3)
def test_angular_velocity_matrix_finite_differences(
    chart: str, data: st.DataObject, rates: np.ndarray
) -> None:
    angles = data.draw(st.tuples(angle, angle, angle).map(np.array))
    eps = 1e-5
    R = rotation_from_angles(angles, chart)
    dR = (
        rotation_from_angles(angles + eps * rates, chart)
        - rotation_from_angles(angles - eps * rates, chart)
    ) / (2 * eps)
    skew = dR @ R.T
    omega_fd = vee(0.5 * (skew - skew.T))
    omega = angular_velocity_matrix(angles, chart) @ rates
    error = max_abs(omega - omega_fd)
    assert error < 1e-7, f"{chart}: omega {omega} vs finite differences {omega_fd}, {error:.3e}"
    same = angular_velocity_from_angle_rates(angles, rates, chart)
    assert np.array_equal(same, omega), f"{same} != {omega}"


@pytest.mark.parametrize("chart", CHARTS)
@HYPOTHESIS
@given(data=st.data())
def test_inverse_times_matrix_is_identity(chart: str, data: st.DataObject) -> None:
    angles = data.draw(regular_angles(chart))
    product = inverse_angular_velocity_matrix(angles, chart) @ angular_velocity_matrix(
        angles, chart
    )
    error = max_abs(product - np.eye(3))
    assert error < 1e-10, f"{chart} at {angles}: |J^-1 J - I| = {error:.3e} >= 1e-10"


@pytest.mark.parametrize("chart", CHARTS)
@HYPOTHESIS
@given(angles=st.tuples(angle, angle, angle).map(np.array), omega=rates3)
def test_rates_and_angular_velocity_round_trip(
    chart: str, angles: np.ndarray, omega: np.ndarray
) -> None:
    distance = abs(math.sin(angles[1]) if chart == "zyz" else math.cos(angles[1]))
    assume(distance > 0.05)
    rates = angle_rates_from_angular_velocity(angles, omega, chart)
    back = angular_velocity_from_angle_rates(angles, rates, chart)
    error = max_abs(back - omega)
    tolerance = 1e-13 / distance
    assert error < tolerance, f"{chart}: {omega} -> {back}, {error:.3e} >= {tolerance:.1e}"


@HYPOTHESIS
@given(angles=st.tuples(angle, st.floats(-4.0, 4.0), angle).map(np.array))
def test_determinants(angles: np.ndarray) -> None:
    det_zyz = np.linalg.det(angular_velocity_matrix(angles, "zyz"))
    expected = -math.sin(angles[1])
    assert abs(det_zyz - expected) < 1e-14, f"zyz det {det_zyz} != -sin(theta) = {expected}"
    det_rpy = np.linalg.det(angular_velocity_matrix(angles, "rpy"))
    expected = math.cos(angles[1])
    assert abs(det_rpy - expected) < 1e-14, f"rpy det {det_rpy} != cos(pitch) = {expected}"


@pytest.mark.parametrize("chart", CHARTS)
@pytest.mark.parametrize("distance", [1e-1, 1e-3, 1e-6, 1e-9])
def test_inverse_norm_blows_up_like_one_over_distance(chart: str, distance: float) -> None:
    middle = distance if chart == "zyz" else math.pi / 2 - distance
    angles = np.array([0.4, middle, -1.2])
    s = math.sin(middle) if chart == "zyz" else math.cos(middle)
    norm = np.linalg.norm(inverse_angular_velocity_matrix(angles, chart))
    expected = math.sqrt(2.0 + s * s) / s
    assert abs(norm / expected - 1.0) < 1e-12, f"{chart}: norm {norm} != {expected}"
    assert norm > 1.0 / distance, f"{chart}: norm {norm} does not blow up at {distance}"


def test_inverse_at_exact_zyz_singularity_raises() -> None:
    for theta in (0.0, -0.0):
        with pytest.raises(ParameterError, match="singularity"):
            inverse_angular_velocity_matrix([0.1, theta, 0.2], "zyz")
        with pytest.raises(ParameterError, match="singularity"):
            angle_rates_from_angular_velocity([0.1, theta, 0.2], [0.0, 0.0, 1.0], "zyz")


def test_inverse_at_rpy_singularity_is_huge() -> None:
    # cos(pi / 2) is 6e-17 in floating point, not 0: the inverse is huge but finite.
    inverse = inverse_angular_velocity_matrix([0.1, math.pi / 2, 0.0], "rpy")
    peak = max_abs(inverse)
    assert np.all(np.isfinite(inverse)) and peak > 1e15, f"max |J^-1| = {peak:.3e}"


# ---------------------------------------------------------------- singularity measure


@HYPOTHESIS
@given(angles=st.tuples(angle, angle, angle).map(np.array))
def test_singularity_measure_values(angles: np.ndarray) -> None:
    R = rotation_from_angles(angles, "zyz")
    zyz = singularity_measure(R, "zyz")
    assert abs(zyz - abs(math.sin(angles[1]))) < 1e-7, f"{zyz} != |sin(theta)|"
    R = rotation_from_angles(angles, "rpy")
    rpy = singularity_measure(R, "rpy")
    assert abs(rpy - abs(math.cos(angles[1]))) < 1e-7, f"{rpy} != |cos(pitch)|"
    for chart in CHARTS:
        value = singularity_measure(R, chart)
        assert 0.0 <= value <= 1.0 and isinstance(value, float), f"{chart}: {value}"


def test_singularity_measures_are_complementary() -> None:
    for R in (np.eye(3), rot_z(0.4) @ rot_y(math.pi) @ rot_z(1.0)):
        assert singularity_measure(R, "zyz") < 1e-7
        assert singularity_measure(R, "rpy") == 1.0
    R = rot_z(0.4) @ rot_y(math.pi / 2) @ rot_x(1.0)
    assert singularity_measure(R, "rpy") < 1e-7
    assert singularity_measure(R, "zyz") > 1.0 - 1e-15


# ---------------------------------------------------------------- wrapping


@HYPOTHESIS
@given(a=st.floats(-1e4, 1e4, allow_nan=False))
def test_wrap_angle_range_and_equivalence(a: float) -> None:
    w = wrap_angle(a)
    assert isinstance(w, float)
    assert -math.pi < w <= math.pi, f"wrap({a}) = {w} outside (-pi, pi]"
    turns = (a - w) / (2 * math.pi)
    assert abs(turns - round(turns)) < 1e-9, f"wrap({a}) = {w} is not a 2 pi shift"


def test_wrap_angle_seam() -> None:
    assert wrap_angle(math.pi) == math.pi
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(3 * math.pi) == math.pi
    assert wrap_angle(0.0) == 0.0
    assert wrap_angle(-1e-20) == -1e-20
    array = wrap_angle(np.array([[math.pi, -math.pi], [7.0, -7.0]]))
    assert isinstance(array, np.ndarray) and array.shape == (2, 2)
    assert np.allclose(array, [[math.pi, math.pi], [7.0 - 2 * math.pi, 2 * math.pi - 7.0]])
    d = angle_difference(math.pi - 0.01, -math.pi + 0.01)
    assert abs(d - (-0.02)) < 1e-12, f"difference across the seam {d} != -0.02"
    d = angle_difference(np.array([-math.pi + 0.01, 0.5]), np.array([math.pi - 0.01, 0.2]))
    assert np.allclose(d, [0.02, 0.3], atol=1e-12, rtol=0), f"{d}"


# ---------------------------------------------------------------- conversions


@pytest.mark.parametrize("from_chart", CHARTS)
@HYPOTHESIS
@given(data=st.data(), rates=rates3)
def test_convert_round_trip_and_omega(
    from_chart: str, data: st.DataObject, rates: np.ndarray
) -> None:
    to_chart = OTHER[from_chart]
    angles = data.draw(regular_angles(from_chart))
    R = rotation_from_angles(angles, from_chart)
    assume(singularity_measure(R, to_chart) > 0.1)
    new_angles = convert_angles(angles, from_chart, to_chart)
    error = max_abs(rotation_from_angles(new_angles, to_chart) - R)
    assert error < 1e-12, f"converted angles describe another rotation, {error:.3e}"
    new_angles2, new_rates = convert_angle_rates(angles, rates, from_chart, to_chart)
    assert np.array_equal(new_angles2, new_angles)
    omega = angular_velocity_from_angle_rates(angles, rates, from_chart)
    omega_new = angular_velocity_from_angle_rates(new_angles, new_rates, to_chart)
    error = max_abs(omega_new - omega)
    assert error < 1e-10, f"omega {omega} != {omega_new} after conversion ({error:.3e})"
    back_angles, back_rates = convert_angle_rates(new_angles, new_rates, to_chart, from_chart)
    assert max_abs(angle_difference(back_angles, angles)) < 1e-11, f"{angles} -> {back_angles}"
    assert max_abs(back_rates - rates) < 1e-9, f"{rates} -> {back_rates}"


def test_convert_same_chart_normalises() -> None:
    got = convert_angles([0.3, -0.5, 0.2], "zyz", "zyz")
    expected = [0.3 - math.pi, 0.5, 0.2 - math.pi]
    assert np.allclose(got, expected, atol=1e-12, rtol=0), f"{got} != {expected}"


# ---------------------------------------------------------------- policy


def run_policy(policy: ChartPolicy, rotations: list[np.ndarray], start: str) -> list[str]:
    chart = start
    active = []
    for R in rotations:
        chart = policy.select(R, chart)
        active.append(chart)
    return active


def check_policy_rules(policy: ChartPolicy, rotations: list[np.ndarray], active: list[str]):
    """Every decision must follow the stated thresholds exactly."""
    previous = active[0]
    for k, (R, chart) in enumerate(zip(rotations, active, strict=True)):
        m_pref = singularity_measure(R, policy.preferred)
        m_other = singularity_measure(R, policy.fallback)
        if previous == policy.preferred:
            expected = policy.fallback if m_pref < policy.switch_below else policy.preferred
        else:
            leave = m_pref > policy.return_above or m_other < policy.switch_below
            expected = policy.preferred if leave else policy.fallback
        assert chart == expected, (
            f"sample {k}: was {previous}, measures {policy.preferred}={m_pref:.4f} "
            f"{policy.fallback}={m_other:.4f}, chose {chart}, expected {expected}"
        )
        previous = chart


def count_switches(active: list) -> int:
    return sum(a != b for a, b in itertools.pairwise(active))


def check_continuity(rotations: list[np.ndarray], active: list[str], bound: float) -> None:
    previous = None
    for k, (R, chart) in enumerate(zip(rotations, active, strict=True)):
        angles = angles_from_rotation(R, chart)
        if previous is not None and previous[0] == chart:
            jump = max_abs(angle_difference(angles, previous[1]))
            assert jump < bound, f"sample {k}: {chart} angles jump by {jump:.4f} >= {bound}"
        previous = (chart, angles)


def dwell(center: float, rng: np.random.Generator, amplitude: float = 0.03) -> np.ndarray:
    return center + rng.uniform(-amplitude, amplitude, 60)


def test_policy_across_zyz_singularity_with_noise() -> None:
    rng = np.random.default_rng(SEED + 3)
    down = math.asin(0.2)  # sin(theta) = switch_below
    back = math.asin(0.5)  # sin(theta) = return_above
    t = np.concatenate(
        [
            np.linspace(0.6, down + 0.01, 40),
            dwell(down, rng),  # dwell at the switch threshold, going back and forth
            np.linspace(down, -back, 60),
            dwell(-back, rng),  # dwell at the return threshold
            np.linspace(-back, -down, 30),
            dwell(-down, rng),
            np.linspace(-down, back, 60),
            dwell(back, rng),
            np.linspace(back, 0.6, 10),
        ]
    )
    assert np.max(np.abs(np.diff(t))) < 0.07, "the path must be sampled densely"
    rotations = [rot_z(0.3) @ rot_y(float(x)) @ rot_z(0.2) for x in t]
    policy = ChartPolicy()
    measure = np.abs(np.sin(t))
    crossings = sum(count_switches(list(measure < level)) for level in (policy.switch_below, 0.5))
    assert crossings > 20, f"the noisy path crosses the thresholds only {crossings} times"
    active = run_policy(policy, rotations, "zyz")
    check_policy_rules(policy, rotations, active)
    switches = count_switches(active)
    assert switches == 4, f"expected 4 switches (2 crossings x 2), got {switches}: {active}"
    assert active[0] == "zyz" and active[-1] == "zyz"
    zero = int(np.argmin(np.abs(t[:200])))
    assert active[zero] == "rpy", f"at theta = {t[zero]} the active chart is {active[zero]}"
    check_continuity(rotations, active, bound=0.1)
    # first switch happens at the first sample where sin(theta) < 0.2, not earlier or later
    first = active.index("rpy")
    below = [k for k, x in enumerate(t) if abs(math.sin(x)) < 0.2]
    assert first == below[0], f"first switch at {first}, first sample below 0.2 is {below[0]}"


def test_policy_across_pitch_ninety_degrees() -> None:
    rng = np.random.default_rng(SEED + 4)
    leave = math.acos(0.2)  # cos(pitch) = switch_below, pitch = t below 90 deg
    back = math.acos(-0.5)  # cos(pitch) = return_above, pitch = 180 deg - t above 90 deg
    t = np.concatenate(
        [
            np.linspace(1.0, leave - 0.01, 30),
            dwell(leave, rng),
            np.linspace(leave, back, 70),
            dwell(back, rng),
            np.linspace(back, 2.3, 20),
        ]
    )
    assert np.max(np.abs(np.diff(t))) < 0.07 and t.min() < math.pi / 2 < t.max()
    rotations = [rot_z(0.4) @ rot_y(float(x)) @ rot_x(0.3) for x in t]

    zyz_first = ChartPolicy()
    active = run_policy(zyz_first, rotations, "zyz")
    assert set(active) == {"zyz"}, "zyz is well conditioned at pitch = 90 deg"
    check_continuity(rotations, active, bound=0.1)

    rpy_first = ChartPolicy(preferred="rpy")
    active = run_policy(rpy_first, rotations, "rpy")
    check_policy_rules(rpy_first, rotations, active)
    switches = count_switches(active)
    assert switches == 2, f"expected 2 switches (to zyz and back), got {switches}: {active}"
    k = active.index("zyz")
    below = [j for j, x in enumerate(t) if abs(math.cos(x)) < 0.2]
    assert k == below[0], f"switch to zyz at sample {k}, first sample below 0.2 is {below[0]}"
    assert singularity_measure(rotations[k], "zyz") > math.sqrt(0.96)
    ninety = int(np.argmin(np.abs(t - math.pi / 2)))
    assert active[ninety] == "zyz", f"at pitch = {t[ninety]} the active chart is rpy"
    check_continuity(rotations, active, bound=0.1)


@HYPOTHESIS
@given(angles=st.tuples(angle, angle, angle).map(np.array), chart=st.sampled_from(CHARTS))
def test_policy_never_chatters_on_a_fixed_rotation(angles: np.ndarray, chart: str) -> None:
    R = rotation_from_angles(angles, "zyz")
    policy = ChartPolicy()
    first = policy.select(R, chart)
    second = policy.select(R, first)
    assert second == first, f"{chart} -> {first} -> {second} for the same rotation"


def test_policy_return_by_own_measure() -> None:
    policy = ChartPolicy()
    # sin(theta) between the thresholds, but cos(pitch) < 0.2: rpy must be left
    R = rot_y(math.pi / 2 - 0.1)
    assert 0.2 < singularity_measure(R, "zyz") and singularity_measure(R, "rpy") < 0.2
    assert policy.select(R, "rpy") == "zyz"
    assert policy.select(rot_y(0.3), "rpy") == "rpy"  # 0.2 < sin(theta) = 0.295 < 0.5


# ---------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "call",
    [
        lambda c: rotation_from_angles([0, 0, 0], c),
        lambda c: angles_from_rotation(np.eye(3), c),
        lambda c: angular_velocity_matrix([0, 1, 0], c),
        lambda c: inverse_angular_velocity_matrix([0, 1, 0], c),
        lambda c: singularity_measure(np.eye(3), c),
        lambda c: convert_angles([0, 1, 0], "zyz", c),
        lambda c: convert_angles([0, 1, 0], c, "zyz"),
        lambda c: ChartPolicy().select(np.eye(3), c),
        lambda c: ChartPolicy(preferred=c),
    ],
)
@pytest.mark.parametrize("bad", ["xyz", "ZYZ", 3, None])
def test_unknown_chart(call, bad) -> None:
    with pytest.raises(ChartError, match=r"'zyz', 'rpy'") as info:
        call(bad)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    ("switch_below", "return_above"),
    [(0.0, 0.5), (-0.1, 0.5), (0.5, 0.5), (0.6, 0.5), (0.2, 1.0), (0.2, 1.5), (0.75, 0.9),
     (math.nan, 0.5), (0.2, math.inf), ("a", 0.5), (None, 0.5)],
)  # fmt: skip
def test_bad_policy_thresholds(switch_below, return_above) -> None:
    with pytest.raises(ParameterError):
        ChartPolicy(switch_below=switch_below, return_above=return_above)


def test_policy_is_frozen_and_normalises() -> None:
    policy = ChartPolicy(switch_below=1 / 10, return_above=0.7)
    assert policy.fallback == "rpy"
    assert ChartPolicy(preferred="rpy").fallback == "zyz"
    with pytest.raises(AttributeError):
        policy.switch_below = 0.3  # type: ignore[misc]


@pytest.mark.parametrize(
    "call",
    [
        lambda: rotation_from_angles([0, 0], "zyz"),
        lambda: rotation_from_angles(np.zeros((3, 1)), "rpy"),
        lambda: angles_from_rotation(np.eye(4), "zyz"),
        lambda: angles_from_rotation(np.zeros(9), "zyz"),
        lambda: angular_velocity_matrix([0, 1, 0, 0], "zyz"),
        lambda: inverse_angular_velocity_matrix(0.5, "rpy"),
        lambda: angle_rates_from_angular_velocity([0, 1, 0], [1, 2], "zyz"),
        lambda: angular_velocity_from_angle_rates([0, 1, 0], [[1, 2, 3]], "zyz"),
        lambda: singularity_measure(np.eye(2), "rpy"),
        lambda: convert_angle_rates([0, 1, 0], [1, 2], "zyz", "rpy"),
        lambda: ChartPolicy().select(np.eye(2), "zyz"),
    ],
)
def test_wrong_shapes(call) -> None:
    with pytest.raises(ShapeError, match="shape"):
        call()


@pytest.mark.parametrize(
    "call",
    [
        lambda: rotation_from_angles([0, math.nan, 0], "zyz"),
        lambda: angles_from_rotation(np.full((3, 3), math.nan), "rpy"),
        lambda: angular_velocity_matrix([0, math.inf, 0], "rpy"),
        lambda: angle_rates_from_angular_velocity([0, 1, 0], [math.nan, 0, 0], "zyz"),
        lambda: singularity_measure(np.diag([1.0, 1.0, math.nan]), "zyz"),
        lambda: wrap_angle(math.nan),
        lambda: wrap_angle(np.array([0.0, math.inf])),
        lambda: angle_difference(0.0, math.nan),
        lambda: ChartPolicy().select(np.diag([1.0, math.nan, 1.0]), "zyz"),
    ],
)
def test_non_finite(call) -> None:
    with pytest.raises(NonFiniteError, match="finite"):
        call()


@pytest.mark.parametrize("chart", CHARTS)
def test_compiled_rate_map_is_the_inverse_rate_matrix_of_the_angles(chart: str) -> None:
    """The kernel's E⁻¹ straight from R (no angles) against charts' E⁻¹ of the angles.

    Random rotations, and rotations 1e-3 ... 1e-13 rad from the chart's singularity (the
    last inside SINGULAR_TOLERANCE, where the map goes through the angles): equal to
    1e-13 of E⁻¹'s largest entry, which grows as 1 / (distance to the singularity).
    """
    from cartesian_lq._compiled.orientation import rate_map

    rng = np.random.default_rng(SEED)
    code = CHARTS.index(chart)
    singular = np.array([0.3, 0.0, -0.7]) if chart == "zyz" else np.array([0.3, math.pi / 2, -0.7])
    rotations = [rotation_from_angles(rng.uniform(-3.0, 3.0, 3), chart) for _ in range(50)]
    for gap in (1e-3, 1e-6, 1e-9, 1e-11, 1e-13):
        near = singular + np.array([0.0, gap if chart == "zyz" else -gap, 0.0])
        rotations.append(rotation_from_angles(near, chart))
    E, scratch = np.empty((3, 3)), np.empty(3)
    for R in rotations:
        expected = inverse_angular_velocity_matrix(angles_from_rotation(R, chart), chart)
        assert rate_map(np.ascontiguousarray(R), code, scratch, E)
        scale = np.abs(expected).max()
        assert np.abs(E - expected).max() <= 1e-13 * scale, (R, E, expected)
