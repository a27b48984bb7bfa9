"""Every catalog arm: loads with its expected chain, limits and friction, and runs.

One parametrised smoke test over the whole catalog, in the spirit of
mujoco_menagerie's ``test/model_test.py``: deterministic excitation, every dynamics and
kinematics term finite and of the right shape.
"""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from conftest import cached_arm

from cartesian_lq import CATALOG, catalog_names, charts, errors, load_arm

SEED = 20240612

EXPECTED_JOINTS = {
    "four_link_planar": ("joint1", "joint2", "joint3", "joint4"),
    "macro_mini_spatial": (
        "macro_yaw",
        "macro_shoulder",
        "macro_elbow",
        "mini_1",
        "mini_2",
        "mini_3",
    ),
    "panda": tuple(f"panda_joint{i}" for i in range(1, 8)),
    "ur3": (
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ),
    "kinova": tuple(f"j2s6s200_joint_{i}" for i in range(1, 7)),
}
EXPECTED_JOINTS["ur5"] = EXPECTED_JOINTS["ur10"] = EXPECTED_JOINTS["ur3"]
EXPECTED_DOF = {name: len(joints) for name, joints in EXPECTED_JOINTS.items()}


@functools.cache
def parsed_urdf(name: str) -> yourdfpy.URDF:
    """yourdfpy's own parse of the catalog file, an independent reading of the URDF."""
    return yourdfpy.URDF.load(
        str(CATALOG[name].urdf()),
        build_scene_graph=False,
        build_collision_scene_graph=False,
        load_meshes=False,
        load_collision_meshes=False,
    )


def test_catalog_holds_the_expected_arms() -> None:
    assert set(catalog_names()) == set(EXPECTED_DOF), catalog_names()
    assert tuple(CATALOG) == catalog_names()


@pytest.mark.parametrize("name", catalog_names())
def test_catalog_arm_structure(name: str) -> None:
    arm = cached_arm(name)
    entry = CATALOG[name]
    assert (arm.nq, arm.nv) == (EXPECTED_DOF[name], EXPECTED_DOF[name]), (arm.nq, arm.nv)
    assert arm.joint_names == EXPECTED_JOINTS[name], arm.joint_names
    assert tuple(arm.model.names[1:]) == arm.joint_names
    assert (arm.base, arm.tip) == (entry.base, entry.tip)
    assert arm.name == name and arm.metadata["catalog"] == name
    assert arm.urdf_path == entry.urdf()
    for locked in entry.locked_joints:
        assert locked in arm.locked_joints, (locked, arm.locked_joints)
    assert len(entry.q_nominal) == arm.nq
    np.testing.assert_array_equal(arm.q_nominal, entry.q_nominal)
    inside = (arm.lower_limits <= arm.q_nominal) & (arm.q_nominal <= arm.upper_limits)
    assert inside.all(), (
        f"{name}: q_nominal {arm.q_nominal} outside [{arm.lower_limits}, {arm.upper_limits}]"
    )


@pytest.mark.parametrize("name", catalog_names())
def test_catalog_arm_limits_and_damping_match_the_urdf(name: str) -> None:
    arm = cached_arm(name)
    joints = parsed_urdf(name).joint_map
    assert np.all(np.isfinite(arm.effort_limits)) and np.all(arm.effort_limits > 0.0), (
        f"{name}: effort limits must be finite and positive, got {arm.effort_limits}"
    )
    assert np.all(arm.velocity_limits > 0.0), arm.velocity_limits
    for index, joint_name in enumerate(arm.joint_names):
        joint = joints[joint_name]
        assert arm.effort_limits[index] == float(joint.limit.effort), (joint_name, joint.limit)
        assert arm.velocity_limits[index] == float(joint.limit.velocity), (joint_name, joint.limit)
        damping = joint.dynamics.damping if joint.dynamics is not None else None
        expected = 0.0 if damping is None else float(damping)
        assert arm.damping[index] == expected, (
            f"{name}.{joint_name}: damping {arm.damping[index]} != URDF {expected}"
        )
        if joint.type == "revolute":
            assert arm.lower_limits[index] == float(joint.limit.lower)
            assert arm.upper_limits[index] == float(joint.limit.upper)
    np.testing.assert_array_equal(arm.friction_matrix, np.diag(arm.damping))


def test_panda_damping_is_read_from_the_urdf() -> None:
    arm = cached_arm("panda")
    np.testing.assert_array_equal(arm.damping, np.full(7, 0.003))


@pytest.mark.parametrize("name", catalog_names())
def test_catalog_arm_smoke(name: str) -> None:
    """Deterministic excitation: every term finite and shaped; a short rollout stays finite."""
    arm = cached_arm(name)
    nv = arm.nv
    rng = np.random.default_rng([SEED, catalog_names().index(name)])
    q = arm.random_configuration(rng, margin=0.05)
    v = rng.normal(size=nv)
    assert np.all(q >= arm.lower_limits) and np.all(q <= arm.upper_limits), q
    M = arm.mass_matrix(q)
    terms = {
        "M": (M, (nv, nv)),
        "n": (arm.nonlinear_effects(q, v), (nv,)),
        "g": (arm.gravity(q), (nv,)),
        "qdd": (arm.forward_dynamics(q, v, np.zeros(nv)), (nv,)),
        "pose zyz": (arm.pose(q), (6,)),
        "pose rpy": (arm.pose(q, chart="rpy"), (6,)),
        "frame J": (arm.frame_jacobian(q), (6, nv)),
    }
    for chart in ("zyz", "rpy"):  # the planar arm sits on the zyz singularity
        if charts.singularity_measure(arm.frame_rotation(q), chart) > 1e-3:
            terms[f"J {chart}"] = (arm.pose_jacobian(q, chart=chart), (6, nv))
    assert any(key.startswith("J ") for key in terms), "no chart away from its singularity"
    for what, (value, shape) in terms.items():
        assert value.shape == shape, f"{name} {what}: shape {value.shape} != {shape}"
        assert np.all(np.isfinite(value)), f"{name} {what} not finite: {value}"
    np.linalg.cholesky(M)
    # Rollout: semi-implicit Euler, gravity compensation plus a sinusoidal excitation
    # of 1 % of the effort limits, 200 steps of 1 ms.
    dt = 1e-3
    for k in range(200):
        tau = arm.gravity(q) + 0.01 * arm.effort_limits * np.sin(0.05 * k + np.arange(nv))
        v = v + dt * arm.forward_dynamics(q, v, tau)
        q = pin.integrate(arm.model, q, dt * v)
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(v)), (q, v)


@pytest.mark.parametrize("name", catalog_names())
def test_catalog_extra_coordinates_bind(name: str) -> None:
    from cartesian_lq.coordinates import CoordinateMap, TaskCoordinates, extra_from_spec

    arm = cached_arm(name)
    extra = [extra_from_spec(spec) for spec in arm.metadata.get("extra", ())]
    task = TaskCoordinates(arm.metadata["coordinates"])
    coordinates = CoordinateMap(arm, task, extra)
    values = coordinates.compute(arm.q_nominal)
    assert values.x1.shape == (coordinates.size,)
    assert values.jacobian.shape == (coordinates.size, arm.nv)
    assert len(coordinates.labels()) == coordinates.size


def test_catalog_arm_with_another_tip_uses_midrange_nominal() -> None:
    arm = load_arm("panda", tip="panda_link4")
    assert arm.joint_names == tuple(f"panda_joint{i}" for i in range(1, 5))
    expected = 0.5 * (np.maximum(arm.lower_limits, -np.pi) + np.minimum(arm.upper_limits, np.pi))
    np.testing.assert_allclose(arm.q_nominal, expected, rtol=0, atol=1e-15)
    assert "extra" not in arm.metadata


def test_catalog_q_nominal_override_is_checked() -> None:
    q = np.full(7, 0.1)
    arm = load_arm("panda", q_nominal=q)
    np.testing.assert_array_equal(arm.q_nominal, q)
    with pytest.raises(errors.ShapeError, match=r"\(7,\)"):
        load_arm("panda", q_nominal=np.zeros(6))
    with pytest.raises(errors.NonFiniteError):
        load_arm("panda", q_nominal=np.full(7, np.nan))


def test_catalog_errors() -> None:
    with pytest.raises(errors.UnknownRobotError, match="four_link_planar"):
        load_arm("pandaa")
    with pytest.raises(errors.URDFNotFoundError):
        load_arm("robots/pandaa.urdf")
    with pytest.raises(errors.FrameNotFoundError, match="panda_hand_tcp"):
        load_arm("panda", tip="panda_hnad")
    with pytest.raises(errors.ChainError):
        load_arm("panda", base="panda_link5", tip="panda_link3")
