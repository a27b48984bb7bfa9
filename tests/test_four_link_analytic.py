"""Pinocchio on urdf/four_link_planar.urdf against the paper's analytic model (eq. 18-19).

The checks are written as functions of (model, data) with raw Pinocchio; a second set runs
the same comparisons through the library's ``Arm`` API once ``cartesian_lq.arm`` exists.
Tolerance: norm-wise relative error max|a - b| / max(max|b|, 1) below 1e-10 (the floor of 1
keeps the measure meaningful where the reference vector is close to zero).
"""

from __future__ import annotations

from pathlib import Path

import analytic_four_link as afl
import numpy as np
import pinocchio as pin
import pytest

import cartesian_lq

HERE = Path(__file__).resolve().parent
URDF = HERE.parent / "urdf" / "four_link_planar.urdf"


RTOL = 1e-10
N_STATES = 120
SEED = 20240518
Q_PAPER = np.deg2rad([30.0, -60.0, 75.0, -90.0])


def rel_err(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1.0))


def assert_close(actual, expected, what: str, q, v=None):
    err = rel_err(actual, expected)
    assert err < RTOL, (
        f"{what}: relative error {err:.3e} >= {RTOL:g} at q={q!r}, v={v!r}\n"
        f"pinocchio=\n{np.asarray(actual)!r}\nanalytic=\n{np.asarray(expected)!r}"
    )


def random_states(n=N_STATES, seed=SEED):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.uniform(-np.pi, np.pi, 4), rng.normal(size=4)


# ---------------------------------------------------------------------------------------------
# raw Pinocchio helpers
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def model_data():
    model = pin.buildModelFromUrdf(str(URDF))
    return model, model.createData()


def pin_mass_matrix(model, data, q):
    m = pin.crba(model, data, q)
    return np.triu(m) + np.triu(m, 1).T


def pin_coriolis(model, data, q, v):
    """Nonlinear effects minus gravity: nle(q, v) - g(q)."""
    nle = pin.nonLinearEffects(model, data, q, v).copy()
    return nle - pin.computeGeneralizedGravity(model, data, q)


def pin_coriolis_rnea(model, data, q, v):
    """rnea with zero acceleration and gravity switched off (on a copy of the model)."""
    m0 = model.copy()
    m0.gravity.linear[:] = 0.0
    return pin.rnea(m0, m0.createData(), q, v, np.zeros(model.nv)).copy()


def pin_position(model, data, q, frame):
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId(frame)].translation.copy()


def pin_jacobian(model, data, q, frame):
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    return pin.getFrameJacobian(
        model, data, model.getFrameId(frame), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    ).copy()


# ---------------------------------------------------------------------------------------------
# checks written against (model, data)
# ---------------------------------------------------------------------------------------------


def check_mass_matrix(mass_matrix):
    for q, _ in random_states():
        assert_close(mass_matrix(q), afl.mass_matrix_q(q), "M(q)", q)


def check_coriolis(coriolis):
    for q, v in random_states():
        assert_close(coriolis(q, v), afl.nonlinear_effects_q(q, v), "Coriolis/centrifugal", q, v)


def check_gravity_zero(gravity):
    for q, _ in random_states(n=20):
        g = gravity(q)
        assert np.max(np.abs(g)) < 1e-10, f"g(q) should vanish (axes along z): g={g!r}, q={q!r}"


def check_positions(position):
    for q, _ in random_states():
        hand, l2e = position(q, "hand"), position(q, "link2_end")
        assert_close(hand[:2], afl.hand_position(q), "hand (x, y)", q)
        assert_close((hand - l2e)[:2], afl.hand_relative_to_link2_end(q), "(x~, y~)", q)
        assert_close(l2e[:2], afl.link2_end_position(q), "link2_end (x, y)", q)
        assert abs(hand[2]) < 1e-12 and abs(l2e[2]) < 1e-12, "planar arm must stay at z = 0"


def check_jacobians(jacobian):
    for q, _ in random_states():
        j_hand, j_l2e = jacobian(q, "hand"), jacobian(q, "link2_end")
        assert j_hand.shape == (6, 4)
        stacked = np.vstack([j_hand[:2], (j_hand - j_l2e)[:2]])
        assert_close(stacked, afl.jacobian_q(q), "Jacobian rows (x, y, x~, y~)", q)


def check_paper_initial_state(position):
    hand, l2e = position(Q_PAPER, "hand"), position(Q_PAPER, "link2_end")
    rel = hand - l2e
    assert abs(hand[0] - 1.8735) < 1e-4, f"x = {hand[0]:.6f}, expected 1.8735 (paper: 1.873)"
    assert abs(hand[1]) < 1e-4, f"y = {hand[1]:.6f}, expected 0"
    assert abs(rel[0] - 0.1414) < 1e-4, f"x~ = {rel[0]:.6f}, expected 0.1414"
    assert abs(rel[1]) < 1e-4, f"y~ = {rel[1]:.6f}, expected 0"


# ---------------------------------------------------------------------------------------------
# analytic model self-consistency
# ---------------------------------------------------------------------------------------------


def test_inertia_terms_values():
    j = afl.inertia_terms()
    assert j["J11"] == pytest.approx(20 / 3 + 22)
    assert j["J12"] == pytest.approx(12.0)
    assert j["J13"] == pytest.approx(0.15)
    assert j["J44"] == pytest.approx(0.01 / 3)


def test_coriolis_matches_transcription_of_eq19():
    for q, w in random_states(n=50):
        assert_close(afl.coriolis_omega(q, w), afl.coriolis_omega_explicit(q, w), "c(q, w)", q, w)


def test_input_matrix_of_eq19_is_T_inverse_transpose():
    b = np.array([[1, -1, 0, 0], [0, 1, -1, 0], [0, 0, 1, -1], [0, 0, 0, 1]], dtype=float)
    np.testing.assert_allclose(b, np.linalg.inv(afl.T.T), atol=1e-15)


def test_omega_form_and_q_form_give_same_acceleration():
    """M_omega omegadot = c + T^-T u  <=>  M_q qdd + nle = u  (sign check of nle)."""
    rng = np.random.default_rng(SEED + 1)
    for q, v in random_states(n=30):
        u = rng.normal(size=4) * 10
        wdot = afl.forward_dynamics_omega(q, afl.T @ v, u)
        qdd = np.linalg.solve(afl.mass_matrix_q(q), u - afl.nonlinear_effects_q(q, v))
        assert_close(afl.T @ qdd, wdot, "omegadot", q, v)


def test_jacobian_matches_finite_differences():
    eps = 1e-6
    for q, _ in random_states(n=10):

        def f(qq):
            return np.concatenate([afl.hand_position(qq), afl.hand_relative_to_link2_end(qq)])

        num = np.column_stack([(f(q + eps * e) - f(q - eps * e)) / (2 * eps) for e in np.eye(4)])
        np.testing.assert_allclose(afl.jacobian_q(q), num, atol=1e-8)


# ---------------------------------------------------------------------------------------------
# raw Pinocchio vs analytic
# ---------------------------------------------------------------------------------------------


def test_urdf_structure(model_data):
    model, _ = model_data
    assert model.nq == model.nv == 4
    assert [model.names[i] for i in range(1, model.njoints)] == [f"joint{i}" for i in range(1, 5)]
    for frame in ("base_link", "link2_end", "hand"):
        assert model.existFrame(frame), frame
    assert pin.computeTotalMass(model) == pytest.approx(42.0)
    assert np.all(np.abs(Q_PAPER) < 0.8 * model.upperPositionLimit)
    np.testing.assert_allclose(model.effortLimit, [2000, 2000, 200, 200])
    np.testing.assert_allclose(model.velocityLimit, [10, 10, 10, 10])


def test_pin_mass_matrix(model_data):
    model, data = model_data
    check_mass_matrix(lambda q: pin_mass_matrix(model, data, q))


def test_pin_coriolis_nle_minus_gravity(model_data):
    model, data = model_data
    check_coriolis(lambda q, v: pin_coriolis(model, data, q, v))


def test_pin_coriolis_rnea_without_gravity(model_data):
    model, data = model_data
    check_coriolis(lambda q, v: pin_coriolis_rnea(model, data, q, v))


def test_pin_gravity_is_zero(model_data):
    model, data = model_data
    check_gravity_zero(lambda q: pin.computeGeneralizedGravity(model, data, q).copy())


def test_pin_positions(model_data):
    model, data = model_data
    check_positions(lambda q, f: pin_position(model, data, q, f))


def test_pin_jacobians(model_data):
    model, data = model_data
    check_jacobians(lambda q, f: pin_jacobian(model, data, q, f))


def test_pin_paper_initial_state(model_data):
    model, data = model_data
    check_paper_initial_state(lambda q, f: pin_position(model, data, q, f))


# ---------------------------------------------------------------------------------------------
# the same checks through the library API (skipped until cartesian_lq.arm exists)
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def arm():
    return cartesian_lq.load_arm("four_link_planar")


def test_arm_mass_matrix(arm):
    def mass_matrix(q):
        m = np.asarray(arm.mass_matrix(q))
        assert m.shape == (4, 4)
        return m

    check_mass_matrix(mass_matrix)


def test_arm_nonlinear_effects(arm):
    def coriolis(q, v):
        n = np.asarray(arm.nonlinear_effects(q, v))
        assert n.shape == (4,)
        return n

    check_coriolis(coriolis)


def test_arm_gravity_is_zero(arm):
    check_gravity_zero(lambda q: np.asarray(arm.gravity(q)))


def test_arm_positions(arm):
    def position(q, frame):
        p = np.asarray(arm.frame_position(q, frame))
        assert p.shape == (3,)
        return p

    check_positions(position)
    check_paper_initial_state(position)


def test_arm_jacobians(arm):
    check_jacobians(lambda q, f: np.asarray(arm.frame_jacobian(q, f)))
