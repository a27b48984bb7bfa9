"""Tests of cartesian_lq.state_space: discretisation, feedback linearisation, weights."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from cartesian_lq import state_space
from cartesian_lq.errors import (
    CartesianLQError,
    NonFiniteError,
    ParameterError,
    ShapeError,
    WeightError,
)
from cartesian_lq.state_space import (
    continuous_model,
    discretize,
    feedback_linearization,
    linear_weight,
    measurement_matrix,
    state_weight,
)

SHAPES = [(1, 1), (2, 2), (3, 2), (2, 4), (4, 4), (6, 7)]


def random_model(rng: np.random.Generator, nx1: int, nv: int):
    J = rng.normal(size=(nx1, nv))
    L = rng.normal(size=(nv, nv))
    M = L @ L.T + nv * np.eye(nv)
    Ba = np.diag(rng.uniform(0.5, 2.0, size=nv))
    return J, np.linalg.solve(M, Ba)


def augmented_expm(J, Minv_Ba, dt):
    """Exact ZOH discretisation: expm([[A, B], [0, 0]] dt) = [[Phi, Gamma], [0, I]]."""
    A, B = continuous_model(J, Minv_Ba)
    nx, nu = B.shape
    Maug = np.zeros((nx + nu, nx + nu))
    Maug[:nx, :nx] = A
    Maug[:nx, nx:] = B
    E = scipy.linalg.expm(Maug * dt)
    return E[:nx, :nx], E[:nx, nx:], Maug


@pytest.mark.parametrize(("nx1", "nv"), SHAPES)
@pytest.mark.parametrize("dt", [1e-3, 1e-2, 0.3])
def test_zoh_equals_expm_of_augmented_matrix(nx1, nv, dt):
    rng = np.random.default_rng(100 * nx1 + nv)
    J, Minv_Ba = random_model(rng, nx1, nv)
    Phi_ref, Gamma_ref, _ = augmented_expm(J, Minv_Ba, dt)
    Phi, Gamma = discretize(J, Minv_Ba, dt, "zoh")
    assert Phi.shape == (nx1 + nv, nx1 + nv)
    assert Gamma.shape == (nx1 + nv, nv)
    err_Phi = np.max(np.abs(Phi - Phi_ref))
    err_Gamma = np.max(np.abs(Gamma - Gamma_ref))
    assert err_Phi <= 1e-12, f"|Phi_zoh - expm| = {err_Phi:.3e} > 1e-12"
    assert err_Gamma <= 1e-12, f"|Gamma_zoh - expm| = {err_Gamma:.3e} > 1e-12"


@pytest.mark.parametrize(("nx1", "nv"), SHAPES)
def test_euler_is_first_order_truncation_of_expm(nx1, nv):
    rng = np.random.default_rng(7 + nx1 * nv)
    J, Minv_Ba = random_model(rng, nx1, nv)
    dt = 0.05
    Phi_e, Gamma_e = discretize(J, Minv_Ba, dt)  # default method is the paper's Euler
    Phi_z, Gamma_z = discretize(J, Minv_Ba, dt, "zoh")
    _, _, Maug = augmented_expm(J, Minv_Ba, dt)
    nx = nx1 + nv
    first_order = np.eye(nx + nv) + Maug * dt
    assert np.array_equal(Phi_e, first_order[:nx, :nx])
    np.testing.assert_allclose(Gamma_e, first_order[:nx, nx:], rtol=0, atol=1e-15)
    # Phi is identical for both methods (A^2 = 0); only Gamma's upper block differs.
    assert np.array_equal(Phi_e, Phi_z), "Phi must not depend on the method"
    assert np.array_equal(Gamma_e[nx1:], Gamma_z[nx1:])
    assert np.all(Gamma_e[:nx1] == 0.0)
    np.testing.assert_allclose(Gamma_z[:nx1], J @ Minv_Ba * dt**2 / 2, rtol=1e-14, atol=1e-16)
    # the second-order term is the whole difference: expm = I + M dt + (M dt)^2 / 2
    assert np.max(np.abs(np.linalg.matrix_power(Maug, 3))) == 0.0


def test_continuous_model_is_nilpotent():
    rng = np.random.default_rng(1)
    J, Minv_Ba = random_model(rng, 3, 4)
    A, B = continuous_model(J, Minv_Ba)
    assert np.max(np.abs(A @ A)) == 0.0
    assert np.array_equal(A[:3, 3:], J)
    assert np.array_equal(B[3:], Minv_Ba)
    assert np.all(B[:3] == 0.0)


def test_discretize_validate_false_gives_same_result():
    rng = np.random.default_rng(2)
    J, Minv_Ba = random_model(rng, 2, 3)
    for method in ("euler", "zoh"):
        a = discretize(J, Minv_Ba, 1e-3, method)
        b = discretize(J, Minv_Ba, 1e-3, method, validate=False)
        assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_feedback_linearization_gives_linear_model():
    rng = np.random.default_rng(3)
    nv = 4
    L = rng.normal(size=(nv, nv))
    M = L @ L.T + nv * np.eye(nv)
    Ja = np.diag(rng.uniform(0.0, 0.5, nv))
    n_qv, g, v, u = (rng.normal(size=nv) for _ in range(4))
    V_plus_Ca = rng.uniform(0.0, 2.0, nv)
    Ba_diag = rng.uniform(0.5, 3.0, nv) * rng.choice([-1.0, 1.0], nv)
    u_a = feedback_linearization(n_qv, V_plus_Ca, v, g, Ba_diag, u)
    # arm (1) + actuators (2): (M + J_a) dv/dt = B_a u_a - n - (V + C_a) v - g
    accel = np.linalg.solve(M + Ja, Ba_diag * u_a - n_qv - V_plus_Ca * v - g)
    expected = np.linalg.solve(M + Ja, np.diag(Ba_diag)) @ u  # model (6): Minv_Ba u
    np.testing.assert_allclose(accel, expected, rtol=1e-12, atol=1e-12)


def test_measurement_and_weights_expand_the_tracking_cost():
    # redundant arm: 2 task coordinates + 2 extra coordinates, 4 joints
    rng = np.random.default_rng(4)
    nx1, p, nv = 4, 2, 4
    J = rng.normal(size=(nx1, nv))
    J_task = J[:p]
    D = measurement_matrix(nx1, J_task, nv)
    assert D.shape == (nx1 + p, nx1 + nv)
    assert np.array_equal(D[:nx1, :nx1], np.eye(nx1))
    assert np.array_equal(D[nx1:, nx1:], J_task)
    assert np.all(D[:nx1, nx1:] == 0.0)
    assert np.all(D[nx1:, :nx1] == 0.0)

    Q11 = np.array([1e8, 1e8, 1e4, 1e4])
    Q22 = np.array([1e4, 1e4])
    Q_diag = np.concatenate([Q11, Q22])
    Qbar = state_weight(D, Q_diag)
    np.testing.assert_allclose(Qbar, D.T @ np.diag(Q_diag) @ D, rtol=1e-14)
    assert np.array_equal(Qbar, Qbar.T)

    r2 = rng.normal(size=p)
    s = linear_weight(J_task, Q22, r2, nx1)
    assert s.shape == (nx1 + nv,)
    assert np.all(s[:nx1] == 0.0)
    for _ in range(5):
        z = rng.normal(size=nx1 + nv)
        e = D @ z - np.concatenate([np.zeros(nx1), r2])  # velocity error J x2 - r2
        lhs = 0.5 * e @ (Q_diag * e)
        rhs = 0.5 * z @ Qbar @ z + s @ z + 0.5 * r2 @ (Q22 * r2)
        assert abs(lhs - rhs) <= 1e-9 * abs(lhs), f"{lhs} != {rhs} (rtol 1e-9)"


# ---------------------------------------------------------------------- errors


def test_errors_are_value_errors():
    for error in (ShapeError, NonFiniteError, ParameterError, WeightError):
        assert issubclass(error, CartesianLQError)
        assert issubclass(error, ValueError)


def test_discretize_wrong_shapes_raise_shape_error():
    with pytest.raises(ShapeError, match="J must have shape"):
        discretize(np.ones(3), np.eye(3), 1e-3)
    with pytest.raises(ShapeError, match="Minv_Ba must have shape"):
        discretize(np.ones((2, 3)), np.eye(2), 1e-3)
    with pytest.raises(ShapeError):
        continuous_model(np.ones((2, 3)), np.eye(4))


def test_discretize_nan_raises_non_finite_error():
    J = np.ones((2, 2))
    J[0, 1] = np.nan
    with pytest.raises(NonFiniteError, match="J must be finite"):
        discretize(J, np.eye(2), 1e-3)
    with pytest.raises(NonFiniteError, match="Minv_Ba"):
        discretize(np.ones((2, 2)), np.full((2, 2), np.inf), 1e-3)


@pytest.mark.parametrize("dt", [0.0, -1e-3, np.nan, np.inf, "fast"])
def test_discretize_bad_dt_raises_parameter_error(dt):
    with pytest.raises(ParameterError, match="dt"):
        discretize(np.ones((2, 2)), np.eye(2), dt)


@pytest.mark.parametrize("validate", [True, False])
def test_discretize_unknown_method_raises_parameter_error(validate):
    with pytest.raises(ParameterError, match="'euler', 'zoh'"):
        discretize(np.ones((2, 2)), np.eye(2), 1e-3, "rk4", validate=validate)


def test_weight_and_actuator_errors():
    D = measurement_matrix(2, np.ones((1, 3)), 3)
    with pytest.raises(WeightError, match="Q_diag"):
        state_weight(D, [1.0, 1.0, -1.0])
    with pytest.raises(ShapeError, match="Q_diag"):
        state_weight(D, [1.0, 1.0])
    with pytest.raises(WeightError, match="Q22_diag"):
        linear_weight(np.ones((1, 3)), [-1.0], [0.1], 2)
    with pytest.raises(ShapeError, match="r2"):
        linear_weight(np.ones((1, 3)), [1.0], [0.1, 0.2], 2)
    with pytest.raises(ShapeError, match="more than"):
        measurement_matrix(1, np.ones((2, 3)), 3)
    with pytest.raises(ShapeError, match="J_task"):
        measurement_matrix(2, np.ones((1, 3)), 4)
    with pytest.raises(ParameterError, match="nx1"):
        measurement_matrix(-1, np.ones((1, 3)), 3)
    z = np.zeros(2)
    with pytest.raises(ParameterError, match="Ba_diag"):
        feedback_linearization(z, z, z, z, np.array([1.0, 0.0]), z)
    with pytest.raises(ShapeError, match="g must have shape"):
        feedback_linearization(z, z, z, np.zeros(3), np.ones(2), z)
    with pytest.raises(NonFiniteError, match="v must be finite"):
        feedback_linearization(z, z, np.array([np.nan, 0.0]), z, np.ones(2), z)


def test_descriptor_model_under_feedback_linearization_is_the_linear_model():
    """Eq. (4) with the command (5) gives dz/dt = A z + B u of (6) (1e-12)."""
    rng = np.random.default_rng(11)
    nx1, nv = 3, 3
    J = rng.normal(size=(nx1, nv))
    L = rng.normal(size=(nv, nv))
    M = L @ L.T + nv * np.eye(nv)
    n_qv, g, x2, u = (rng.normal(size=nv) for _ in range(4))
    V_plus_Ca = rng.uniform(0.0, 1.0, nv)
    Ja = rng.uniform(0.0, 0.5, nv)
    Ba = rng.uniform(0.5, 2.0, nv)
    u_a = state_space.feedback_linearization(n_qv, V_plus_Ca, x2, g, Ba, u)
    E, f = state_space.descriptor_model(J, M, n_qv, g, V_plus_Ca, Ja, Ba, x2, u_a)
    zdot = np.linalg.solve(E, f)
    Minv_Ba = np.linalg.solve(M + np.diag(Ja), np.diag(Ba))
    A, B = state_space.continuous_model(J, Minv_Ba)
    z = np.concatenate((rng.normal(size=nx1), x2))
    np.testing.assert_allclose(zdot, A @ z + B @ u, rtol=1e-12, atol=1e-12)


def test_descriptor_model_checks_shapes():
    with pytest.raises(ShapeError):
        state_space.descriptor_model(np.eye(2), np.eye(3), *(np.zeros(3) for _ in range(7)))


# ------------------------------------------------------------- friction in the model


def random_friction(rng: np.random.Generator, nv: int, ratio: float, dt: float):
    """(M, Ba, V): V diagonal with some zeros, V dt / M up to ``ratio``."""
    L = rng.normal(size=(nv, nv))
    M = L @ L.T + nv * np.eye(nv)
    Ba = np.diag(rng.uniform(0.5, 2.0, size=nv))
    V = np.diag(np.where(rng.uniform(size=nv) < 0.3, 0.0, ratio * np.diag(M) / dt))
    return M, Ba, V


def test_friction_integrals_of_a_scalar_rate_are_the_closed_forms():
    dt = 1e-3
    for rate in (1e-3, 1.0, 1e3, 1e6):
        Psi, Xi = state_space.friction_integrals(np.array([[rate]]), dt)
        psi = -np.expm1(-rate * dt) / rate  # int_0^dt e^{-f s} ds
        xi = (dt - psi) / rate  # int_0^dt psi(t) dt
        assert abs(Psi[0, 0] - psi) <= 1e-14 * psi, (rate, Psi, psi)
        assert abs(Xi[0, 0] - xi) <= 1e-9 * xi, (rate, Xi, xi)  # dt - psi cancels at small f


@pytest.mark.parametrize(("nx1", "nv"), [(2, 2), (6, 7), (3, 6)])
@pytest.mark.parametrize("ratio", [1e-3, 1.0, 1e3])
@pytest.mark.parametrize("method", ["euler", "zoh"])
def test_friction_model_is_the_exact_hold_of_the_model_that_keeps_friction(nx1, nv, ratio, method):
    """Independent: Van Loan on A = [[0, J], [0, -F]] (friction kept, (5) without it),
    whose input is u + Ba^-1 V x2; with that substitution it must be discretize's model."""
    dt = 1e-3
    rng = np.random.default_rng(nv + int(np.log10(ratio)) + 20)
    J = rng.normal(size=(nx1, nv))
    M, Ba, V = random_friction(rng, nv, ratio, dt)
    Minv_Ba, F = np.linalg.solve(M, Ba), np.linalg.solve(M, V)
    A = np.zeros((nx1 + nv, nx1 + nv))
    A[:nx1, nx1:] = J
    A[nx1:, nx1:] = -F
    B = np.zeros((nx1 + nv, nv))
    B[nx1:] = Minv_Ba
    block = np.zeros((nx1 + 2 * nv, nx1 + 2 * nv))
    block[: nx1 + nv, : nx1 + nv] = A * dt
    block[: nx1 + nv, nx1 + nv :] = B * dt
    E = scipy.linalg.expm(block)
    Phi_kept, Gamma_kept = E[: nx1 + nv, : nx1 + nv], E[: nx1 + nv, nx1 + nv :]
    # u_kept = u + Ba^-1 V x2: Phi = Phi_kept + Gamma_kept [0, Ba^-1 V]
    Phi_expected = Phi_kept.copy()
    Phi_expected[:, nx1:] += Gamma_kept @ np.linalg.solve(Ba, V)
    Phi, Gamma = discretize(J, Minv_Ba, dt, method, Minv_friction=F)
    scale = np.max(np.abs(Gamma_kept))
    np.testing.assert_allclose(Phi, Phi_expected, rtol=0, atol=1e-11)
    np.testing.assert_allclose(Gamma[nx1:], Gamma_kept[nx1:], rtol=0, atol=1e-12 * scale)
    if method == "zoh":
        np.testing.assert_allclose(Gamma[:nx1], Gamma_kept[:nx1], rtol=0, atol=1e-12 * scale)
    else:
        assert not np.any(Gamma[:nx1])


def test_friction_model_predicts_the_sample_of_the_nonlinear_ode():
    """solve_ivp (Radau, tight) of (M + J_a) dv/dt = Ba u + V v(0) - V v, dx1/dt = J v over one
    sample: the feedback (5) cancels the friction at the sample instant only."""
    dt, nx1, nv = 1e-3, 3, 4
    rng = np.random.default_rng(7)
    J = rng.normal(size=(nx1, nv))
    M, Ba, V = random_friction(rng, nv, 50.0, dt)
    x0, v0, u = rng.normal(size=nx1), rng.normal(size=nv), rng.normal(size=nv)

    def rhs(_, y):
        v = y[nx1:]
        return np.concatenate((J @ v, np.linalg.solve(M, Ba @ u + V @ v0 - V @ v)))

    from scipy.integrate import solve_ivp

    y = solve_ivp(
        rhs, (0.0, dt), np.concatenate((x0, v0)), method="Radau", rtol=1e-12, atol=1e-15
    ).y[:, -1]
    Phi, Gamma = discretize(
        J, np.linalg.solve(M, Ba), dt, "zoh", Minv_friction=np.linalg.solve(M, V)
    )
    predicted = Phi @ np.concatenate((x0, v0)) + Gamma @ u
    np.testing.assert_allclose(predicted, y, rtol=0, atol=1e-9 * np.max(np.abs(y)))


def test_zero_friction_is_the_frictionless_model():
    rng = np.random.default_rng(3)
    J, Minv_Ba = random_model(rng, 3, 4)
    for method in ("euler", "zoh"):
        a = discretize(J, Minv_Ba, 1e-3, method)
        b = discretize(J, Minv_Ba, 1e-3, method, Minv_friction=np.zeros((4, 4)))
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)


def test_friction_integrals_check_their_input():
    with pytest.raises(ShapeError):
        state_space.friction_integrals(np.zeros((2, 3)), 1e-3)
    with pytest.raises(ParameterError):
        state_space.friction_integrals(np.zeros((2, 2)), 0.0)
    with pytest.raises(NonFiniteError):
        state_space.friction_integrals(np.full((2, 2), np.nan), 1e-3)
