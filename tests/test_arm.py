"""The Arm: dynamics terms (eq. 1), pose and Jacobians (eq. 3) in the base frame, checks.

Jacobians are checked against central finite differences (step 1e-6, taken with
``pin.integrate``) on seeded random configurations of every catalog arm and of a Panda
whose base is ``panda_link2`` (two locked joints above it, so that the base frame is
rotated and lifted with respect to the URDF root).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_arm

from cartesian_lq import Actuators, Arm, catalog_names, charts, errors, load_arm

SEED = 20240613
FD_STEP = 1e-6
FD_RTOL = 1e-6
"""Finite differences: max |J - J_fd| <= FD_RTOL * max(1, max |J_fd|)."""
DYN_RTOL = 1e-9
"""Dynamics identities: max |lhs - rhs| <= DYN_RTOL * max(1, largest term)."""
ROT_ATOL = 1e-12
SAMPLES = 6
SINGULAR_BELOW = 0.2
"""Samples whose chart measure (sin theta, cos pitch) is below this are skipped."""

PANDA_LINK2_LOCKS = {"panda_joint1": 0.4, "panda_joint2": -0.3}
ARM_CASES = (*catalog_names(), "panda_from_link2")


def arm_case(case: str) -> Arm:
    if case == "panda_from_link2":
        locks = tuple(PANDA_LINK2_LOCKS.items())
        return cached_arm("panda", base="panda_link2", locked_joints=locks)
    return cached_arm(case)


def rng_for(case: str, salt: int = 0) -> np.random.Generator:
    return np.random.default_rng([SEED, ARM_CASES.index(case), salt])


def max_rel_err(actual: np.ndarray, expected: np.ndarray) -> float:
    actual, expected = np.asarray(actual), np.asarray(expected)
    return float(np.max(np.abs(actual - expected)) / max(1.0, float(np.max(np.abs(expected)))))


def central_difference(arm: Arm, q: np.ndarray, function, difference=np.subtract) -> np.ndarray:
    """Columns (f(q + h e_i) - f(q - h e_i)) / 2h, steps taken with pin.integrate."""
    columns = []
    for i in range(arm.nv):
        step = np.zeros(arm.nv)
        step[i] = FD_STEP
        plus = function(pin.integrate(arm.model, q, step))
        minus = function(pin.integrate(arm.model, q, -step))
        columns.append(difference(plus, minus) / (2.0 * FD_STEP))
    return np.column_stack(columns)


def pose_difference(plus: np.ndarray, minus: np.ndarray) -> np.ndarray:
    """Pose difference with wrapped angle components."""
    return np.concatenate((plus[:3] - minus[:3], charts.angle_difference(plus[3:], minus[3:])))


def vee(skew: np.ndarray) -> np.ndarray:
    return np.array([skew[2, 1] - skew[1, 2], skew[0, 2] - skew[2, 0], skew[1, 0] - skew[0, 1]]) / 2


# --------------------------------------------------------------------- kinematics
@pytest.mark.parametrize("chart", ["zyz", "rpy"])
@pytest.mark.parametrize("case", ARM_CASES)
def test_pose_jacobian_matches_finite_differences(case: str, chart: str) -> None:
    arm = arm_case(case)
    rng = rng_for(case, 1)
    tested = 0
    for _ in range(4 * SAMPLES):
        q = arm.random_configuration(rng, margin=0.01)
        measure = charts.singularity_measure(arm.frame_rotation(q), chart)
        if measure < SINGULAR_BELOW:
            continue
        J = arm.pose_jacobian(q, chart=chart)
        J_fd = central_difference(arm, q, lambda x: arm.pose(x, chart=chart), pose_difference)
        err = max_rel_err(J, J_fd)
        assert err < FD_RTOL, (
            f"{case} {chart}: pose_jacobian vs finite differences, relative error "
            f"{err:.3e} >= {FD_RTOL:g} at q={q!r} (chart measure {measure:.3f})"
        )
        tested += 1
        if tested == SAMPLES:
            break
    if case == "four_link_planar" and chart == "zyz":
        assert tested == 0  # planar: z axes only, always at the zyz singularity
        pytest.skip("the planar arm is always at the zyz singularity (sin theta = 0)")
    assert tested == SAMPLES, f"{case} {chart}: only {tested} samples away from the singularity"


@pytest.mark.parametrize("chart", ["zyz", "rpy"])
@pytest.mark.parametrize("case", ARM_CASES)
def test_pose_angles_rebuild_the_rotation(case: str, chart: str) -> None:
    arm = arm_case(case)
    rng = rng_for(case, 2)
    for _ in range(SAMPLES):
        q = arm.random_configuration(rng)
        pose = arm.pose(q, chart=chart)
        rotation = arm.frame_rotation(q)
        rebuilt = charts.rotation_from_angles(pose[3:], chart)
        err = float(np.max(np.abs(rebuilt - rotation)))
        assert err < ROT_ATOL, f"{case} {chart}: |R(angles) - R| = {err:.3e} >= {ROT_ATOL:g}"
        np.testing.assert_array_equal(pose[:3], arm.frame_position(q))


@pytest.mark.parametrize("case", ARM_CASES)
def test_frame_jacobian_matches_finite_differences(case: str) -> None:
    arm = arm_case(case)
    rng = rng_for(case, 3)
    frames = (arm.tip, arm.model.frames[arm.model.nframes // 2].name)
    for _ in range(SAMPLES):
        q = arm.random_configuration(rng)
        for frame in frames:
            J = arm.frame_jacobian(q, frame)
            linear_fd = central_difference(arm, q, lambda x, f=frame: arm.frame_position(x, f))
            dR = central_difference(
                arm, q, lambda x, f=frame: arm.frame_rotation(x, f).ravel()
            ).T.reshape(arm.nv, 3, 3)
            rotation = arm.frame_rotation(q, frame)
            angular_fd = np.column_stack([vee(dR_i @ rotation.T) for dR_i in dR])
            for what, rows, fd in (("linear", J[:3], linear_fd), ("angular", J[3:], angular_fd)):
                err = max_rel_err(rows, fd)
                assert err < FD_RTOL, (
                    f"{case} {frame} {what} Jacobian vs finite differences: relative error "
                    f"{err:.3e} >= {FD_RTOL:g} at q={q!r}"
                )


def test_pose_jacobian_angle_rows_are_the_paper_product() -> None:
    arm = arm_case("macro_mini_spatial")
    q = arm.q_nominal
    for chart in ("zyz", "rpy"):
        angles = arm.pose(q, chart=chart)[3:]
        expected = charts.inverse_angular_velocity_matrix(angles, chart) @ arm.frame_jacobian(q)[3:]
        err = float(np.max(np.abs(arm.pose_jacobian(q, chart=chart)[3:] - expected)))
        assert err < 1e-14, f"{chart}: angle rows differ from J_wE^-1 J_wq by {err:.3e}"


# ---------------------------------------------------------------- base frame
def test_positions_are_expressed_in_a_base_that_is_not_the_root() -> None:
    arm = arm_case("panda_from_link2")
    assert arm.joint_names == tuple(f"panda_joint{i}" for i in range(3, 8))
    full = pin.buildModelFromUrdf(str(arm.urdf_path))
    data = full.createData()
    rng = rng_for("panda_from_link2", 4)
    frames = ("panda_link3", "panda_link6", "panda_hand_tcp", "panda_leftfinger")
    for _ in range(SAMPLES):
        q = arm.random_configuration(rng)
        q_full = pin.neutral(full)
        for name, value in {
            **PANDA_LINK2_LOCKS,
            **dict(zip(arm.joint_names, q, strict=True)),
        }.items():
            q_full[full.joints[full.getJointId(name)].idx_q] = value
        pin.framesForwardKinematics(full, data, q_full)
        world_to_base = data.oMf[full.getFrameId("panda_link2")]
        err = float(np.max(np.abs(arm.base_in_world.homogeneous - world_to_base.homogeneous)))
        assert err < ROT_ATOL, f"base_in_world differs from the full model's oMb by {err:.3e}"
        for frame in frames:
            expected = world_to_base.actInv(data.oMf[full.getFrameId(frame)])
            actual = arm.frame_placement(q, frame)
            err = float(np.max(np.abs(actual.homogeneous - expected.homogeneous)))
            assert err < ROT_ATOL, (
                f"{frame}: frame_placement vs inverse(oMb) oMf of the full model: "
                f"{err:.3e} >= {ROT_ATOL:g} at q={q!r}"
            )
        # Dynamics of the chain joints are the full model's rows and columns.
        idx = [full.joints[full.getJointId(name)].idx_v for name in arm.joint_names]
        M_full = pin.crba(full, data, q_full)
        M_full = np.triu(M_full) + np.triu(M_full, 1).T
        g_full = pin.computeGeneralizedGravity(full, data, q_full)
        err_M = max_rel_err(arm.mass_matrix(q), M_full[np.ix_(idx, idx)])
        err_g = max_rel_err(arm.gravity(q), g_full[idx])
        assert err_M < DYN_RTOL and err_g < DYN_RTOL, (err_M, err_g, DYN_RTOL)


def test_locked_joints_above_the_base_do_not_change_base_frame_kinematics() -> None:
    moved = arm_case("panda_from_link2")
    still = load_arm("panda", base="panda_link2")
    assert not np.allclose(moved.base_in_world.rotation, still.base_in_world.rotation)
    q = moved.q_nominal
    for frame in ("panda_link5", "panda_hand_tcp"):
        diff = (
            moved.frame_placement(q, frame).homogeneous
            - still.frame_placement(q, frame).homogeneous
        )
        assert np.max(np.abs(diff)) < ROT_ATOL, (frame, diff)
    np.testing.assert_allclose(moved.frame_jacobian(q), still.frame_jacobian(q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(moved.mass_matrix(q), still.mass_matrix(q), rtol=0, atol=1e-12)
    # Gravity, seen from a tilted base, does change.
    assert np.max(np.abs(moved.gravity(q) - still.gravity(q))) > 1e-2


# ----------------------------------------------------------------- dynamics
@pytest.mark.parametrize("case", ARM_CASES)
def test_mass_matrix_is_symmetric_positive_definite(case: str) -> None:
    arm = arm_case(case)
    rng = rng_for(case, 5)
    for _ in range(SAMPLES):
        q = arm.random_configuration(rng)
        M = arm.mass_matrix(q)
        assert M.shape == (arm.nv, arm.nv)
        np.testing.assert_array_equal(M, M.T, err_msg=f"{case}: M not exactly symmetric")
        smallest = float(np.linalg.eigvalsh(M)[0])
        assert smallest > 0.0, f"{case}: smallest eigenvalue of M is {smallest:.3e} at q={q!r}"


@pytest.mark.parametrize("case", ARM_CASES)
def test_nonlinear_effects_plus_gravity_is_rnea(case: str) -> None:
    arm = arm_case(case)
    data = arm.create_data()
    rng = rng_for(case, 6)
    for _ in range(SAMPLES):
        q, v = arm.random_configuration(rng), rng.normal(size=arm.nv)
        total = arm.nonlinear_effects(q, v) + arm.gravity(q)
        expected = pin.rnea(arm.model, data, q, v, np.zeros(arm.nv))
        err = max_rel_err(total, expected)
        assert err < DYN_RTOL, f"{case}: n + g vs rnea(q, v, 0): {err:.3e} >= {DYN_RTOL:g}"
        zero_v = arm.nonlinear_effects(q, np.zeros(arm.nv))
        assert np.max(np.abs(zero_v)) < 1e-12, f"{case}: n(q, 0) = {zero_v}, expected 0"


@pytest.mark.parametrize("case", ARM_CASES)
def test_forward_dynamics_solves_eq1(case: str) -> None:
    arm = arm_case(case)
    rng = rng_for(case, 7)
    V = arm.friction_matrix
    for _ in range(SAMPLES):
        q, v = arm.random_configuration(rng), rng.normal(size=arm.nv)
        tau = rng.uniform(-0.2, 0.2, arm.nv) * arm.effort_limits
        qdd = arm.forward_dynamics(q, v, tau)
        M, n, g = arm.mass_matrix(q), arm.nonlinear_effects(q, v), arm.gravity(q)
        terms = (M @ qdd, n, g, V @ v, tau)
        err = float(np.max(np.abs(M @ qdd + n + g + V @ v - tau)))
        scale = max(1.0, *(float(np.max(np.abs(t))) for t in terms))
        assert err <= DYN_RTOL * scale, (
            f"{case}: |M qdd + n + g + V v - tau| = {err:.3e} > {DYN_RTOL:g} * {scale:.3g}"
        )
        with_ideal = arm.forward_dynamics(q, v, tau, arm.actuators)
        err = max_rel_err(with_ideal, qdd)
        assert err < DYN_RTOL, f"{case}: ideal actuators change qdd by {err:.3e}"


@pytest.mark.parametrize("case", ARM_CASES)
def test_forward_dynamics_with_actuators_solves_eq1_and_eq2(case: str) -> None:
    arm = arm_case(case)
    rng = rng_for(case, 8)
    nv = arm.nv
    actuators = Actuators(
        rotor_inertia=rng.uniform(0.01, 0.5, nv),
        damping=rng.uniform(0.0, 2.0, nv),
        gain=rng.uniform(0.5, 50.0, nv) * rng.choice([-1.0, 1.0], nv),
        command_limit=np.full(nv, np.inf),
    )
    V = arm.friction_matrix
    for _ in range(SAMPLES):
        q, v = arm.random_configuration(rng), rng.normal(size=nv)
        u = rng.normal(size=nv)
        qdd = arm.forward_dynamics(q, v, u, actuators)
        M, n, g = arm.mass_matrix(q), arm.nonlinear_effects(q, v), arm.gravity(q)
        lhs = (M + np.diag(actuators.rotor_inertia)) @ qdd + n + g
        lhs = lhs + (V + np.diag(actuators.damping)) @ v
        rhs = actuators.gain * u
        scale = max(1.0, float(np.max(np.abs(rhs))), float(np.max(np.abs(g))))
        err = float(np.max(np.abs(lhs - rhs)))
        assert err <= DYN_RTOL * scale, (
            f"{case}: |(M + Ja) qdd + n + g + (V + Ca) v - Ba u| = {err:.3e} > "
            f"{DYN_RTOL:g} * {scale:.3g}"
        )


def test_forward_dynamics_uses_urdf_damping() -> None:
    arm = arm_case("panda")
    q, v = arm.q_nominal, np.linspace(-1.0, 1.0, 7)
    tau = arm.gravity(q) + arm.nonlinear_effects(q, v)
    qdd = arm.forward_dynamics(q, v, tau)
    expected = np.linalg.solve(arm.mass_matrix(q), -0.003 * v)
    err = max_rel_err(qdd, expected)
    assert err < DYN_RTOL, f"qdd under pure damping: {err:.3e} vs M^-1(-V v)"


# ------------------------------------------------------------ never mutated
def model_snapshot(model: pin.Model) -> dict[str, object]:
    snapshot: dict[str, object] = {
        "sizes": (model.nq, model.nv, model.njoints, model.nframes, model.name),
        "names": tuple(model.names),
        "gravity": np.array(model.gravity.vector),
    }
    for attribute in (
        "lowerPositionLimit",
        "upperPositionLimit",
        "effortLimit",
        "velocityLimit",
        "damping",
        "friction",
        "armature",
        "rotorInertia",
    ):
        snapshot[attribute] = np.array(getattr(model, attribute))
    for index in range(model.njoints):
        inertia = model.inertias[index]
        snapshot[f"inertia{index}"] = (
            inertia.mass,
            np.array(inertia.lever),
            np.array(inertia.inertia),
        )
        snapshot[f"placement{index}"] = np.array(model.jointPlacements[index].homogeneous)
    for index, frame in enumerate(model.frames):
        snapshot[f"frame{index}"] = (frame.name, frame.parentJoint, frame.placement.homogeneous)
    return snapshot


def assert_same_snapshot(before: dict, after: dict) -> None:
    assert before.keys() == after.keys()
    for key in before:
        a, b = before[key], after[key]
        if isinstance(a, tuple):
            for x, y in zip(a, b, strict=True):
                assert np.array_equal(x, y), f"model changed: {key}: {x} -> {y}"
        else:
            assert np.array_equal(a, b), f"model changed: {key}: {a} -> {b}"


@pytest.mark.parametrize("case", ["four_link_planar", "panda", "panda_from_link2"])
def test_model_is_never_mutated(case: str) -> None:
    arm = (
        load_arm("panda", base="panda_link2", locked_joints=PANDA_LINK2_LOCKS)
        if (case == "panda_from_link2")
        else load_arm(case)
    )
    before = model_snapshot(arm.model)
    rng = rng_for(case, 9)
    q, v = arm.random_configuration(rng), rng.normal(size=arm.nv)
    tau = rng.normal(size=arm.nv)
    actuators = Actuators(
        np.full(arm.nv, 0.1), np.full(arm.nv, 0.2), np.full(arm.nv, 2.0), [1.0] * arm.nv
    )
    arm.mass_matrix(q)
    arm.nonlinear_effects(q, v)
    arm.gravity(q)
    arm.forward_dynamics(q, v, tau)
    arm.forward_dynamics(q, v, tau, actuators)
    for frame in (None, arm.base, arm.model.frames[-1].name):
        arm.frame_placement(q, frame)
        arm.frame_position(q, frame)
        arm.frame_rotation(q, frame)
        arm.frame_jacobian(q, frame)
        for chart in ("zyz", "rpy"):
            arm.pose(q, frame, chart)
            if charts.singularity_measure(arm.frame_rotation(q, frame), chart) > 1e-3:
                arm.pose_jacobian(q, frame, chart)
    arm.random_configuration(rng)
    scaled = arm.with_inertia_scaled(2.0)
    scaled.mass_matrix(q)
    assert_same_snapshot(before, model_snapshot(arm.model))
    assert scaled.model is not arm.model


@pytest.mark.parametrize("case", ARM_CASES)
def test_with_inertia_scaled_doubles_the_mass_matrix_exactly(case: str) -> None:
    arm = arm_case(case)
    scaled = arm.with_inertia_scaled(2.0)
    rng = rng_for(case, 10)
    for _ in range(3):
        q, v = arm.random_configuration(rng), rng.normal(size=arm.nv)
        np.testing.assert_array_equal(scaled.mass_matrix(q), 2.0 * arm.mass_matrix(q))
        np.testing.assert_array_equal(scaled.gravity(q), 2.0 * arm.gravity(q))
        np.testing.assert_array_equal(
            scaled.nonlinear_effects(q, v), 2.0 * arm.nonlinear_effects(q, v)
        )
        np.testing.assert_array_equal(scaled.pose(q, chart="rpy"), arm.pose(q, chart="rpy"))
    for attribute in ("joint_names", "base", "tip", "locked_joints"):
        assert getattr(scaled, attribute) == getattr(arm, attribute), attribute
    for attribute in ("q_nominal", "effort_limits", "velocity_limits", "damping", "lower_limits"):
        np.testing.assert_array_equal(getattr(scaled, attribute), getattr(arm, attribute))


@pytest.mark.parametrize("case", ["panda", "ur5", "panda_from_link2"])
def test_without_gravity_removes_g_and_keeps_every_other_term(case: str) -> None:
    arm = arm_case(case)
    free = arm.without_gravity()
    rng = rng_for(case, 11)
    for _ in range(3):
        q, v = arm.random_configuration(rng), rng.normal(size=arm.nv)
        assert np.linalg.norm(arm.gravity(q)) > 0.1  # the case has gravity to remove
        np.testing.assert_array_equal(free.gravity(q), np.zeros(arm.nv))
        np.testing.assert_array_equal(free.mass_matrix(q), arm.mass_matrix(q))
        np.testing.assert_allclose(
            free.nonlinear_effects(q, v), arm.nonlinear_effects(q, v), rtol=0, atol=1e-12
        )
        # rnea without gravity is M qdd + n: Pinocchio's own, independent of the model copy
        a = rng.normal(size=arm.nv)
        expected = pin.rnea(arm.model, arm.model.createData(), q, v, a) - arm.gravity(q)
        np.testing.assert_allclose(
            pin.rnea(free.model, free.model.createData(), q, v, a), expected, atol=1e-10
        )
        np.testing.assert_array_equal(free.pose(q), arm.pose(q))
    np.testing.assert_array_equal(arm.model.gravity.linear, [0.0, 0.0, -9.81])  # unchanged
    assert free.joint_names == arm.joint_names and free.tip == arm.tip


@pytest.mark.parametrize("factor", [0.0, -1.0, np.nan, np.inf])
def test_with_inertia_scaled_rejects_bad_factors(factor: float) -> None:
    with pytest.raises(errors.ParameterError, match="factor"):
        arm_case("panda").with_inertia_scaled(factor)


def test_exposed_arrays_are_read_only_and_not_aliased() -> None:
    q_user = np.full(7, 0.2)
    arm = load_arm("panda", q_nominal=q_user)
    q_user[0] = 1.0  # the caller's array stays theirs
    assert q_user.flags.writeable
    assert arm.q_nominal[0] == 0.2, arm.q_nominal
    for attribute in ("q_nominal", "lower_limits", "upper_limits", "effort_limits", "damping"):
        with pytest.raises(ValueError):
            getattr(arm, attribute)[0] = 0.0


# ----------------------------------------------------------------- helpers
def test_random_configuration_is_seeded_and_inside_the_limits() -> None:
    arm = arm_case("kinova")
    first = arm.random_configuration(np.random.default_rng(1), margin=0.1)
    again = arm.random_configuration(np.random.default_rng(1), margin=0.1)
    np.testing.assert_array_equal(first, again)
    rng = np.random.default_rng(2)
    for _ in range(50):
        q = arm.random_configuration(rng)
        assert np.all(q >= arm.lower_limits) and np.all(q <= arm.upper_limits), q
        assert np.all(np.abs(q) <= np.pi + 1e-15), q


def test_frame_lookup() -> None:
    arm = arm_case("panda")
    assert arm.frame_id(None) == arm.tip_frame_id == arm.model.getFrameId("panda_hand_tcp")
    assert arm.joint_index("panda_joint4") == 3
    with pytest.raises(errors.FrameNotFoundError, match="panda_joint4") as info:
        arm.joint_index("panda_finger_joint1")
    assert info.value.available == sorted(arm.joint_names)
    assert repr(arm) == "Arm('panda', nv=7, base='panda_link0', tip='panda_hand_tcp')"


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "method",
    [
        lambda arm, q: arm.mass_matrix(q),
        lambda arm, q: arm.gravity(q),
        lambda arm, q: arm.nonlinear_effects(q, np.zeros(arm.nv)),
        lambda arm, q: arm.forward_dynamics(q, np.zeros(arm.nv), np.zeros(arm.nv)),
        lambda arm, q: arm.frame_placement(q),
        lambda arm, q: arm.frame_jacobian(q),
        lambda arm, q: arm.pose(q),
        lambda arm, q: arm.pose_jacobian(q, chart="rpy"),
    ],
    ids=["M", "g", "n", "fd", "placement", "frame_jacobian", "pose", "pose_jacobian"],
)
def test_bad_configurations(method) -> None:
    arm = arm_case("panda")
    for bad in (np.zeros(6), np.zeros(8), np.zeros((7, 1)), 0.0):
        with pytest.raises(errors.ShapeError, match=r"q must have shape \(7,\), got shape") as info:
            method(arm, bad)
        assert isinstance(info.value, ValueError)
    for value in (np.nan, np.inf, -np.inf):
        q = np.array(arm.q_nominal)
        q[2] = value
        with pytest.raises(errors.NonFiniteError, match="q must be finite") as info:
            method(arm, q)
        assert isinstance(info.value, ValueError)


def test_bad_velocities_torques_and_actuators() -> None:
    arm = arm_case("panda")
    q = arm.q_nominal
    with pytest.raises(errors.ShapeError, match=r"v must have shape \(7,\)"):
        arm.nonlinear_effects(q, np.zeros(3))
    with pytest.raises(errors.NonFiniteError, match="v must be finite"):
        arm.forward_dynamics(q, np.full(7, np.nan), np.zeros(7))
    with pytest.raises(errors.ShapeError, match=r"tau must have shape \(7,\)"):
        arm.forward_dynamics(q, np.zeros(7), np.zeros(6))
    small = Actuators.ideal(np.ones(6))
    with pytest.raises(errors.ShapeError, match="6 joints"):
        arm.forward_dynamics(q, np.zeros(7), np.zeros(7), small)


def test_unknown_frame_lists_the_frames() -> None:
    arm = arm_case("panda")
    for call in (
        lambda: arm.pose(arm.q_nominal, "hand"),
        lambda: arm.frame_jacobian(arm.q_nominal, "hand"),
        lambda: arm.frame_position(arm.q_nominal, "hand"),
        lambda: arm.frame_id(3),  # not a name
    ):
        with pytest.raises(errors.FrameNotFoundError) as info:
            call()
        message = str(info.value)
        assert "panda_hand_tcp" in message and "panda_link3" in message, message
        assert isinstance(info.value, LookupError)


@pytest.mark.parametrize("chart", ["xyz", "ZYZ", "", None])
def test_unknown_chart(chart) -> None:
    arm = arm_case("panda")
    for call in (arm.pose, arm.pose_jacobian):
        with pytest.raises(errors.ChartError, match="zyz") as info:
            call(arm.q_nominal, chart=chart)
        assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("case", ["four_link_planar", "ur5", "panda_from_link2"])
def test_frame_positions_along_a_trajectory_equal_the_single_pose_calls(case):
    """The batch (one kinematics pass per row, base frame) against frame_position per row.

    panda_from_link2 has a base away from the world: the base-frame conversion is tested.
    Tolerance 1e-14 m: the same products, the base conversion done as one matrix product.
    """
    arm = arm_case(case)
    rng = rng_for(case, 11)
    q = np.array([arm.random_configuration(rng) for _ in range(5)])
    for frame in (None, arm.model.frames[-1].name):
        expected = np.array([arm.frame_position(qk, frame) for qk in q])
        np.testing.assert_allclose(arm.frame_positions(q, frame), expected, rtol=0, atol=1e-14)
    rotation = np.array([arm.frame_rotation(qk) for qk in q])
    world, world_rotation = arm.world_trajectories(q, (arm.frame_id(None),), arm.frame_id(None))
    _, in_base = arm.base_from_world(world[arm.frame_id(None)], world_rotation)
    np.testing.assert_allclose(in_base, rotation, rtol=0, atol=1e-14)


def test_frame_positions_reject_bad_trajectories():
    arm = arm_case("four_link_planar")
    with pytest.raises(errors.ShapeError, match=r"\(K, 4\)"):
        arm.frame_positions(np.zeros(4))
    with pytest.raises(errors.NonFiniteError):
        arm.frame_positions(np.full((3, 4), np.nan))
    with pytest.raises(errors.FrameNotFoundError):
        arm.frame_positions(np.zeros((3, 4)), "no_such_frame")
