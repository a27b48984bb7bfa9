"""Sanity checks of urdf/macro_mini_spatial.urdf (3-D macro/mini arm) with raw Pinocchio."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

URDF = Path(__file__).resolve().parent.parent / "urdf" / "macro_mini_spatial.urdf"

#: Nominal configuration, also documented in the URDF: (0, -45, 90, 0, -60, 120) deg.
Q_NOMINAL = np.array([0.0, -np.pi / 4, np.pi / 2, 0.0, -np.pi / 3, 2 * np.pi / 3])
JOINTS = ["macro_yaw", "macro_shoulder", "macro_elbow", "mini_1", "mini_2", "mini_3"]
TOTAL_MASS = 10.0 + 20.0 + 20.0 + 3 * 1.0
COND_BOUND = 5.0  # measured: 2.85 (tip, 3x6) and 2.83 (tip - mini_base, mini joints)
GRAVITY_MARGIN = 0.25  # gravity torque must stay below 25 % of the effort limit


@pytest.fixture(scope="module")
def model_data():
    model = pin.buildModelFromUrdf(str(URDF))
    return model, model.createData()


def position_jacobians(model, data, q):
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    j_tip = pin.getFrameJacobian(model, data, model.getFrameId("tip"), lwa)[:3]
    j_base = pin.getFrameJacobian(model, data, model.getFrameId("mini_base"), lwa)[:3]
    return j_tip.copy(), (j_tip - j_base)[:, 3:].copy()


def test_structure(model_data):
    model, _ = model_data
    assert model.nq == model.nv == 6
    assert [model.names[i] for i in range(1, model.njoints)] == JOINTS
    assert model.existFrame("mini_base")
    assert model.existFrame("tip")
    assert pin.computeTotalMass(model) == pytest.approx(TOTAL_MASS)
    np.testing.assert_allclose(model.effortLimit, [3000] * 3 + [100] * 3)
    assert np.all(model.velocityLimit > 0)


def test_nominal_inside_limits_and_in_front(model_data):
    model, data = model_data
    assert np.all(Q_NOMINAL > model.lowerPositionLimit + 0.2)
    assert np.all(Q_NOMINAL < model.upperPositionLimit - 0.2)
    pin.framesForwardKinematics(model, data, Q_NOMINAL)
    tip = data.oMf[model.getFrameId("tip")].translation
    assert tip[0] > 1.0, f"tip should be in front of the base: {tip!r}"
    # large arm bent, neither stretched nor folded
    assert 0.5 < abs(Q_NOMINAL[2]) < 2.5


def test_nominal_jacobians_well_conditioned(model_data):
    model, data = model_data
    j_full, j_mini = position_jacobians(model, data, Q_NOMINAL)
    c_full, c_mini = np.linalg.cond(j_full), np.linalg.cond(j_mini)
    assert c_full < COND_BOUND, f"cond(J_tip 3x6) = {c_full:.3f} >= {COND_BOUND}"
    assert c_mini < COND_BOUND, f"cond(J_tip-mini_base 3x3) = {c_mini:.3f} >= {COND_BOUND}"


def test_nominal_gravity_below_effort_limits(model_data):
    model, data = model_data
    g = pin.computeGeneralizedGravity(model, data, Q_NOMINAL)
    ratio = np.abs(g) / model.effortLimit
    assert np.all(ratio < GRAVITY_MARGIN), f"|g|/effort = {ratio!r}, g = {g!r}"
    assert np.max(np.abs(g[:3])) > 100.0, "gravity should load the large arm noticeably"
