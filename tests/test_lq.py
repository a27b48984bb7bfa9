"""Tests of cartesian_lq.lq: Riccati and costate passes, stationary solutions, controls."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
import scipy.linalg

from cartesian_lq.errors import (
    NonFiniteError,
    NoStationarySolutionError,
    ParameterError,
    PreviewWindowError,
    ShapeError,
    WeightError,
)
from cartesian_lq.lq import (
    closed_loop_spectral_radius,
    control,
    control_paper_form,
    lq_gain,
    lq_pass,
    preview_sweep,
    riccati_residual,
    stationary_costate,
    stationary_costate_paper_closed_form,
    stationary_riccati,
    warm_passes,
)
from cartesian_lq.state_space import discretize, linear_weight, measurement_matrix, state_weight


def rel(a, b) -> float:
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b))


def dare_residual(R, Phi, Gamma, Qbar, P) -> float:
    """DARE residual written independently of the library (explicit inverse, other form)."""
    RG = R @ Gamma
    rhs = Qbar + Phi.T @ R @ Phi - Phi.T @ RG @ np.linalg.inv(P + Gamma.T @ RG) @ RG.T @ Phi
    return rel(rhs, R)


@dataclass
class Problem:
    """A well-posed tracking problem: J square, well conditioned; M SPD."""

    J: np.ndarray
    Minv_Ba: np.ndarray
    dt: float
    Phi: np.ndarray
    Gamma: np.ndarray
    Qbar: np.ndarray
    P: np.ndarray
    Q22: np.ndarray
    r2: np.ndarray
    s: np.ndarray

    @property
    def nv(self) -> int:
        return self.J.shape[1]


def make_problem(seed: int, nv: int, dt: float, method: str = "euler") -> Problem:
    rng = np.random.default_rng(seed)
    U, _ = np.linalg.qr(rng.normal(size=(nv, nv)))
    V, _ = np.linalg.qr(rng.normal(size=(nv, nv)))
    J = U @ np.diag(rng.uniform(0.5, 2.0, nv)) @ V.T
    L = rng.normal(size=(nv, nv))
    M = L @ L.T + nv * np.eye(nv)
    Minv_Ba = np.linalg.solve(M, np.diag(rng.uniform(0.5, 2.0, nv)))
    Phi, Gamma = discretize(J, Minv_Ba, dt, method)
    Q11 = rng.uniform(50.0, 200.0, nv)
    Q22 = rng.uniform(0.5, 2.0, nv)
    Qbar = state_weight(measurement_matrix(nv, J, nv), np.concatenate([Q11, Q22]))
    P = np.diag(rng.uniform(0.005, 0.02, nv))
    r2 = rng.normal(size=nv)
    s = linear_weight(J, Q22, r2, nv)
    return Problem(J, Minv_Ba, dt, Phi, Gamma, Qbar, P, Q22, r2, s)


PROBLEMS = [(seed, nv) for seed, nv in [(0, 1), (1, 2), (2, 3), (3, 4), (4, 6)]]


# ----------------------------------------------------------- stationary Riccati


@pytest.mark.parametrize(
    ("a", "b", "q", "p"),
    [(1.0, 1.0, 1.0, 1.0), (1.0, 0.01, 100.0, 0.01), (0.9, 2.0, 3.0, 0.5), (1.2, 0.3, 1e4, 1.0)],
)
def test_scalar_riccati_matches_closed_form(a, b, q, p):
    # z(k+1) = a z + b u: R = q + a^2 R - a^2 b^2 R^2 / (p + b^2 R), i.e.
    # b^2 R^2 + (p - q b^2 - a^2 p) R - q p = 0, positive root.
    beta = p - q * b * b - a * a * p
    R_closed = (-beta + np.sqrt(beta * beta + 4.0 * b * b * q * p)) / (2.0 * b * b)
    R = stationary_riccati([[a]], [[b]], [[q]], [[p]])
    assert rel(R[0, 0], R_closed) <= 1e-12, f"R = {R[0, 0]!r}, closed form {R_closed!r} (1e-12)"


def test_double_integrator_riccati_matches_iterated_passes():
    # x(k+1) = x + dt v, v(k+1) = v + dt u  (m = n = 1, J = 1, Minv_Ba = 1)
    dt = 0.1
    Phi, Gamma = discretize([[1.0]], [[1.0]], dt)
    Qbar = np.diag([10.0, 1.0])
    P = np.array([[0.1]])
    R = stationary_riccati(Phi, Gamma, Qbar, P)
    residual = dare_residual(R, Phi, Gamma, Qbar, P)
    assert residual <= 1e-12, f"DARE residual {residual:.3e} > 1e-12"
    R_iter, _ = warm_passes(np.zeros((2, 2)), np.zeros(2), Phi, Gamma, Qbar, P, np.zeros(2),
                            iterations=10_000, validate=False)  # fmt: skip
    assert rel(R_iter, R) <= 1e-12, f"iterated R differs by {rel(R_iter, R):.3e} (1e-12)"
    assert riccati_residual(R, Phi, Gamma, Qbar, P) <= 1e-13


@pytest.mark.parametrize(("seed", "nv"), PROBLEMS)
@pytest.mark.parametrize("method", ["euler", "zoh"])
def test_cold_warm_passes_converge_to_solve_discrete_are(seed, nv, method):
    pb = make_problem(seed, nv, dt=0.05, method=method)
    R_are = scipy.linalg.solve_discrete_are(pb.Phi, pb.Gamma, pb.Qbar, pb.P)
    R = stationary_riccati(pb.Phi, pb.Gamma, pb.Qbar, pb.P)
    assert rel(R, R_are) <= 1e-12
    assert dare_residual(R, pb.Phi, pb.Gamma, pb.Qbar, pb.P) <= 1e-10
    nx = 2 * nv
    R_iter, _ = warm_passes(np.zeros((nx, nx)), np.zeros(nx), pb.Phi, pb.Gamma, pb.Qbar, pb.P,
                            pb.s, iterations=600)  # fmt: skip
    err = rel(R_iter, R_are)
    assert err <= 1e-6, f"600 passes from R = 0: relative error {err:.3e} > 1e-6"
    assert np.array_equal(R_iter, R_iter.T), "R must stay exactly symmetric"


def test_warm_start_tracks_a_slowly_changing_model():
    # the paper: "converges in 1-3 iterations if Phi and Gamma are slowly changing"
    pb = make_problem(5, 3, dt=1e-3)
    R_old = stationary_riccati(pb.Phi, pb.Gamma, pb.Qbar, pb.P)
    rng = np.random.default_rng(5)
    J_new = pb.J + 1e-4 * rng.normal(size=pb.J.shape)  # one servo step of arm motion
    Phi, Gamma = discretize(J_new, pb.Minv_Ba, pb.dt)
    Qbar = state_weight(measurement_matrix(3, J_new, 3), np.r_[np.full(3, 100.0), pb.Q22])
    R_new = stationary_riccati(Phi, Gamma, Qbar, pb.P)
    before = rel(R_old, R_new)
    R, _ = warm_passes(R_old, np.zeros(6), Phi, Gamma, Qbar, pb.P, np.zeros(6), iterations=3)
    after = rel(R, R_new)
    assert after < before, f"3 warm passes did not help: {before:.3e} -> {after:.3e}"
    residual_old = riccati_residual(R_old, Phi, Gamma, Qbar, pb.P)
    residual_new = riccati_residual(R, Phi, Gamma, Qbar, pb.P)
    assert residual_new < residual_old


def test_riccati_error_contracts_with_the_square_of_the_spectral_radius():
    pb = make_problem(6, 3, dt=0.05)
    R_s = stationary_riccati(pb.Phi, pb.Gamma, pb.Qbar, pb.P)
    rho = closed_loop_spectral_radius(pb.Phi, pb.Gamma, lq_gain(R_s, pb.Phi, pb.Gamma, pb.P))
    R, h = 1.01 * R_s, np.zeros(6)
    errors = []
    for _ in range(80):
        R, h, _K = lq_pass(R, h, pb.Phi, pb.Gamma, pb.Qbar, pb.P, pb.s, validate=False)
        errors.append(np.linalg.norm(R - R_s))
    rate = (errors[79] / errors[19]) ** (1 / 60)
    assert abs(rate - rho**2) <= 0.02, f"R contraction {rate:.5f}, rho^2 = {rho**2:.5f} (0.02)"


# ------------------------------------------------------------------- costate


@pytest.mark.parametrize(("seed", "nv"), PROBLEMS)
@pytest.mark.parametrize("dt", [1e-3, 1e-2])
def test_stationary_costate_equals_closed_form(seed, nv, dt):
    pb = make_problem(seed, nv, dt)
    R = stationary_riccati(pb.Phi, pb.Gamma, pb.Qbar, pb.P)
    h = stationary_costate(R, pb.Phi, pb.Gamma, pb.P, pb.s)
    h_closed = stationary_costate_paper_closed_form(pb.Q22, pb.r2, dt, nv)
    assert rel(h, h_closed) <= 1e-10, f"h differs from [Q22 r2/dt; 0] by {rel(h, h_closed):.3e}"
    # consequence: the paper's stationary feedforward is exactly zero
    feedforward = control(np.zeros(2 * nv), R, h, pb.Phi, pb.Gamma, pb.P)
    assert np.max(np.abs(feedforward)) <= 1e-9 * np.max(np.abs(h_closed)) * dt
    assert np.max(np.abs(pb.Gamma.T @ h_closed)) == 0.0


def test_stationary_costate_zoh_closed_form():
    # ZOH: h = [Q22 r2 / dt; -J^T Q22 r2 / 2], still Gamma^T h = 0
    pb = make_problem(7, 3, 1e-2, method="zoh")
    R = stationary_riccati(pb.Phi, pb.Gamma, pb.Qbar, pb.P)
    h = stationary_costate(R, pb.Phi, pb.Gamma, pb.P, pb.s)
    h_closed = np.concatenate([pb.Q22 * pb.r2 / pb.dt, -pb.J.T @ (pb.Q22 * pb.r2) / 2])
    assert rel(h, h_closed) <= 1e-10
    gh = np.max(np.abs(pb.Gamma.T @ h))
    assert gh <= 1e-12 * np.max(np.abs(h)), f"|Gamma^T h| = {gh:.3e}"


@pytest.mark.parametrize(("seed", "nv"), PROBLEMS)
def test_costate_passes_stay_at_the_closed_form(seed, nv):
    pb = make_problem(seed, nv, dt=1e-3)
    R = stationary_riccati(pb.Phi, pb.Gamma, pb.Qbar, pb.P)
    h_closed = stationary_costate_paper_closed_form(pb.Q22, pb.r2, pb.dt, nv)
    R_it, h_it = warm_passes(R, h_closed, pb.Phi, pb.Gamma, pb.Qbar, pb.P, pb.s, iterations=1000)
    assert rel(h_it, h_closed) <= 1e-10, f"h drifted by {rel(h_it, h_closed):.3e} (1e-10)"
    assert rel(R_it, R) <= 1e-10, f"R drifted by {rel(R_it, R):.3e} (1e-10)"


def test_costate_passes_from_zero_contract_with_the_spectral_radius():
    pb = make_problem(8, 3, dt=0.05)
    R = stationary_riccati(pb.Phi, pb.Gamma, pb.Qbar, pb.P)
    rho = closed_loop_spectral_radius(pb.Phi, pb.Gamma, lq_gain(R, pb.Phi, pb.Gamma, pb.P))
    h_closed = stationary_costate_paper_closed_form(pb.Q22, pb.r2, pb.dt, 3)
    h = np.zeros(6)
    errors = []
    for _ in range(200):
        _R, h, _K = lq_pass(R, h, pb.Phi, pb.Gamma, pb.Qbar, pb.P, pb.s, validate=False)
        errors.append(rel(h, h_closed))
    assert errors[-1] <= 1e-8, f"200 passes left h at relative error {errors[-1]:.3e}"
    # h(k+1) - h_s = A_cl^T (h(k) - h_s): the asymptotic rate is rho (its geometric mean
    # over a finite window wobbles by the complex dominant pair, here by < 0.01)
    rate = (errors[190] / errors[40]) ** (1 / 150)
    assert rate < 1.0
    assert abs(rate - rho) <= 0.01, f"h contraction {rate:.5f}, rho = {rho:.5f} (0.01)"


def test_costate_with_drift_is_a_fixed_point_of_the_pass():
    pb = make_problem(9, 4, dt=1e-2)
    R = stationary_riccati(pb.Phi, pb.Gamma, pb.Qbar, pb.P)
    c = np.concatenate([-pb.dt * pb.r2, np.zeros(4)])
    h = stationary_costate(R, pb.Phi, pb.Gamma, pb.P, pb.s, c)
    _R, h_next, _K = lq_pass(R, h, pb.Phi, pb.Gamma, pb.Qbar, pb.P, pb.s, c)
    assert rel(h_next, h) <= 1e-10


def test_pass_is_one_step_of_dynamic_programming():
    # V(z) = min_u 1/2 z'Qz + s'z + 1/2 u'Pu + V'(Phi z + Gamma u + c), V' = 1/2 w'R'w + h'w
    rng = np.random.default_rng(10)
    pb = make_problem(10, 3, dt=0.05, method="zoh")
    nx = 6
    L = rng.normal(size=(nx, nx))
    R_next, h_next, c = L @ L.T, rng.normal(size=nx), rng.normal(size=nx)
    R, h, K = lq_pass(R_next, h_next, pb.Phi, pb.Gamma, pb.Qbar, pb.P, pb.s, c)

    def value(z):
        # minimise the quadratic in u by its normal equations (explicit, independent)
        H = pb.P + pb.Gamma.T @ R_next @ pb.Gamma
        g = pb.Gamma.T @ (R_next @ (pb.Phi @ z + c) + h_next)
        u = -np.linalg.solve(H, g)
        w = pb.Phi @ z + pb.Gamma @ u + c
        cost = 0.5 * z @ pb.Qbar @ z + pb.s @ z + 0.5 * u @ pb.P @ u
        return cost + 0.5 * w @ R_next @ w + h_next @ w, u

    V0, _ = value(np.zeros(nx))
    for _ in range(5):
        z = rng.normal(size=nx)
        V, u = value(z)
        predicted = 0.5 * z @ R @ z + h @ z
        assert abs((V - V0) - predicted) <= 1e-9 * abs(V), f"{V - V0} vs {predicted}"
        u_lib = control(z, R_next, h_next, pb.Phi, pb.Gamma, pb.P, c)
        assert rel(u_lib, u) <= 1e-10
        assert rel(-K @ z + control(np.zeros(nx), R_next, h_next, pb.Phi, pb.Gamma, pb.P, c),
                   u) <= 1e-10  # fmt: skip


# ------------------------------------------------------------------- control


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("method", ["euler", "zoh"])
def test_paper_form_of_control_equals_standard_form(seed, method):
    rng = np.random.default_rng(100 + seed)
    nv = int(rng.integers(1, 7))
    pb = make_problem(seed, nv, dt=float(rng.choice([1e-3, 1e-2, 0.1])), method=method)
    nx = 2 * nv
    L = rng.normal(size=(nx, nx))
    for R_next in (stationary_riccati(pb.Phi, pb.Gamma, pb.Qbar, pb.P), L @ L.T):
        z, h_next = rng.normal(size=nx), 1e3 * rng.normal(size=nx)
        u = control(z, R_next, h_next, pb.Phi, pb.Gamma, pb.P)
        u_paper = control_paper_form(z, R_next, h_next, pb.Phi, pb.Gamma, pb.P)
        err = rel(u_paper, u)
        assert err <= 1e-10, f"paper form differs from the standard form by {err:.3e} (1e-10)"


def test_validate_false_gives_identical_results():
    pb = make_problem(11, 3, dt=1e-2)
    R = stationary_riccati(pb.Phi, pb.Gamma, pb.Qbar, pb.P)
    h = stationary_costate(R, pb.Phi, pb.Gamma, pb.P, pb.s)
    z = np.arange(6.0)
    args = (pb.Phi, pb.Gamma, pb.Qbar, pb.P, pb.s)
    for fast, slow in [
        (lq_pass(R, h, *args, validate=False), lq_pass(R, h, *args)),
        (warm_passes(R, h, *args, None, 3, validate=False), warm_passes(R, h, *args, None, 3)),
        ((control(z, R, h, pb.Phi, pb.Gamma, pb.P, validate=False),),
         (control(z, R, h, pb.Phi, pb.Gamma, pb.P),)),
    ]:  # fmt: skip
        assert all(np.array_equal(a, b) for a, b in zip(fast, slow, strict=True))


# ------------------------------------------------------------ preview sweep


def test_long_preview_sweep_approaches_stationary_solution():
    pb = make_problem(12, 2, dt=1e-2)
    N, nx = 4000, 4
    R_s = stationary_riccati(pb.Phi, pb.Gamma, pb.Qbar, pb.P)
    h_s = stationary_costate(R_s, pb.Phi, pb.Gamma, pb.P, pb.s)
    s_seq = np.tile(pb.s, (N + 1, 1))
    s_seq[0] = np.nan  # row 0 is not used ...
    R1, h1 = preview_sweep(pb.Phi, pb.Gamma, pb.Qbar, pb.P, s_seq, validate=False)
    assert rel(R1, R_s) <= 1e-6, f"R(1) vs stationary: {rel(R1, R_s):.3e} (1e-6)"
    assert rel(h1, h_s) <= 1e-6, f"h(1) vs stationary: {rel(h1, h_s):.3e} (1e-6)"
    # ... and with the moving-model drift the sweep approaches the drift's stationary h
    c = np.concatenate([-pb.dt * pb.r2, np.zeros(2)])
    s_seq[0] = pb.s
    R1, h1 = preview_sweep(pb.Phi, pb.Gamma, pb.Qbar, pb.P, s_seq, np.tile(c, (N + 1, 1)))
    h_sc = stationary_costate(R_s, pb.Phi, pb.Gamma, pb.P, pb.s, c)
    assert rel(h1, h_sc) <= 1e-6, f"h(1) with drift vs stationary: {rel(h1, h_sc):.3e}"
    assert nx == R1.shape[0]


def test_short_preview_sweep_is_the_finite_horizon_recursion():
    pb = make_problem(13, 2, dt=1e-2)
    rng = np.random.default_rng(13)
    s_seq, c_seq = rng.normal(size=(4, 4)), rng.normal(size=(4, 4))
    R, h = np.zeros((4, 4)), np.zeros(4)
    for j in (3, 2, 1):
        R, h, _K = lq_pass(R, h, pb.Phi, pb.Gamma, pb.Qbar, pb.P, s_seq[j], c_seq[j])
    R1, h1 = preview_sweep(pb.Phi, pb.Gamma, pb.Qbar, pb.P, s_seq, c_seq)
    assert np.array_equal(R1, R) and np.array_equal(h1, h)
    R1, _ = preview_sweep(pb.Phi, pb.Gamma, pb.Qbar, pb.P, s_seq[:2])
    assert np.array_equal(R1, pb.Qbar)  # one pass from R = 0 gives Qbar


# ------------------------------------------------- moving reference vs paper


def equilibrium(A_cl, offset):
    """Fixed point of z(k+1) = A_cl z + offset."""
    return np.linalg.solve(np.eye(A_cl.shape[0]) - A_cl, offset)


@pytest.mark.parametrize(("seed", "nv"), PROBLEMS[1:])
def test_moving_model_tracks_without_lag_and_paper_model_lags(seed, nv):
    # x1 is the deviation from r1; a reference moving at r2 drifts it by c = -dt [r2; 0].
    pb = make_problem(seed, nv, dt=1e-2)
    nx = 2 * nv
    R = stationary_riccati(pb.Phi, pb.Gamma, pb.Qbar, pb.P)
    K = lq_gain(R, pb.Phi, pb.Gamma, pb.P)
    A_cl = pb.Phi - pb.Gamma @ K
    c = np.concatenate([-pb.dt * pb.r2, np.zeros(nv)])

    # moving model: the controller knows the drift
    h_moving = stationary_costate(R, pb.Phi, pb.Gamma, pb.P, pb.s, c)
    feedforward = control(np.zeros(nx), R, h_moving, pb.Phi, pb.Gamma, pb.P, c)
    z = equilibrium(A_cl, pb.Gamma @ feedforward + c)
    scale = np.linalg.norm(pb.r2)
    assert np.max(np.abs(z[:nv])) <= 1e-9 * scale, f"tracking lag {z[:nv]} (1e-9)"
    assert np.max(np.abs(pb.J @ z[nv:] - pb.r2)) <= 1e-9 * scale, "J x2 != r2"
    # the same from a simulation of the closed loop
    z_sim = np.zeros(nx)
    for _ in range(3000):
        u = control(z_sim, R, h_moving, pb.Phi, pb.Gamma, pb.P, c, validate=False)
        z_sim = pb.Phi @ z_sim + pb.Gamma @ u + c
    assert np.max(np.abs(z_sim - z)) <= 1e-9 * scale

    # paper model: the controller assumes c = 0 and uses its stationary h (feedforward 0)
    h_paper = stationary_costate(R, pb.Phi, pb.Gamma, pb.P, pb.s)
    feedforward = control(np.zeros(nx), R, h_paper, pb.Phi, pb.Gamma, pb.P)
    z = equilibrium(A_cl, pb.Gamma @ feedforward + c)
    assert np.max(np.abs(pb.J @ z[nv:] - pb.r2)) <= 1e-9 * scale
    K1, K2 = K[:, :nv], K[:, nv:]
    lag_expected = -np.linalg.solve(K1, K2 @ np.linalg.solve(pb.J, pb.r2))
    assert rel(z[:nv], lag_expected) <= 1e-8
    lag_time = np.linalg.norm(z[:nv]) / scale
    assert lag_time >= 10 * pb.dt, f"paper model lag {lag_time:.3e} s is not > 10 dt"


# -------------------------------------------------------------------- errors


def undetectable_problem():
    # one weighted coordinate, two joints: velocity along the null space of J is free
    J = np.array([[1.0, 1.0]])
    Phi, Gamma = discretize(J, np.eye(2), 1e-2)
    Qbar = state_weight(measurement_matrix(1, J, 2), [100.0, 1.0])
    return Phi, Gamma, Qbar, 0.01 * np.eye(2)


def test_undetectable_problem_raises_no_stationary_solution():
    Phi, Gamma, Qbar, P = undetectable_problem()
    with pytest.raises(NoStationarySolutionError, match="undetectable") as info:
        stationary_riccati(Phi, Gamma, Qbar, P)
    message = str(info.value)
    assert "spectral radius" in message
    assert "weight |Qbar z| / |Qbar| = " in message


def test_undetectable_problem_is_fixed_by_a_null_space_weight():
    Phi, Gamma, Qbar, P = undetectable_problem()
    Qbar = Qbar + np.diag([0.0, 1.0, 1.0])  # weight the joint velocities too
    R = stationary_riccati(Phi, Gamma, Qbar, P)
    assert closed_loop_spectral_radius(Phi, Gamma, lq_gain(R, Phi, Gamma, P)) < 1.0


def test_singular_jacobian_raises_no_stationary_solution():
    J = np.array([[1.0, 1.0], [1.0, 1.0]])
    Phi, Gamma = discretize(J, np.eye(2), 1e-2)
    Qbar = state_weight(measurement_matrix(2, J, 2), [100.0, 100.0, 1.0, 1.0])
    with pytest.raises(NoStationarySolutionError, match="singular"):
        stationary_riccati(Phi, Gamma, Qbar, 0.01 * np.eye(2))


def test_shape_errors():
    pb = make_problem(14, 2, dt=1e-2)
    R = np.eye(4)
    with pytest.raises(ShapeError, match="Phi must be square"):
        stationary_riccati(pb.Phi[:3], pb.Gamma, pb.Qbar, pb.P)
    with pytest.raises(ShapeError, match="Gamma"):
        lq_pass(R, np.zeros(4), pb.Phi, pb.Gamma[:3], pb.Qbar, pb.P, pb.s)
    with pytest.raises(ShapeError, match="P must have shape"):
        control(np.zeros(4), R, np.zeros(4), pb.Phi, pb.Gamma, np.eye(3))
    with pytest.raises(ShapeError, match="s must have shape"):
        warm_passes(R, np.zeros(4), pb.Phi, pb.Gamma, pb.Qbar, pb.P, np.zeros(3))
    with pytest.raises(ShapeError, match="c must have shape"):
        stationary_costate(R, pb.Phi, pb.Gamma, pb.P, pb.s, np.zeros(5))
    with pytest.raises(ShapeError, match="s_seq"):
        preview_sweep(pb.Phi, pb.Gamma, pb.Qbar, pb.P, np.zeros((10, 3)))
    with pytest.raises(ShapeError, match="c_seq"):
        preview_sweep(pb.Phi, pb.Gamma, pb.Qbar, pb.P, np.zeros((10, 4)), np.zeros((9, 4)))
    with pytest.raises(ShapeError, match="K"):
        closed_loop_spectral_radius(pb.Phi, pb.Gamma, np.zeros((4, 2)))
    with pytest.raises(PreviewWindowError, match="at least 2"):
        preview_sweep(pb.Phi, pb.Gamma, pb.Qbar, pb.P, np.zeros((1, 4)))


def test_non_finite_errors():
    pb = make_problem(15, 2, dt=1e-2)
    bad = pb.Phi.copy()
    bad[0, 0] = np.nan
    with pytest.raises(NonFiniteError, match="Phi"):
        stationary_riccati(bad, pb.Gamma, pb.Qbar, pb.P)
    with pytest.raises(NonFiniteError, match="h_next"):
        control(np.zeros(4), np.eye(4), [0, np.inf, 0, 0], pb.Phi, pb.Gamma, pb.P)
    with pytest.raises(NonFiniteError, match="z"):
        control([np.nan] * 4, np.eye(4), np.zeros(4), pb.Phi, pb.Gamma, pb.P)


def test_weight_and_parameter_errors():
    pb = make_problem(16, 2, dt=1e-2)
    with pytest.raises(WeightError, match="positive definite"):
        stationary_riccati(pb.Phi, pb.Gamma, pb.Qbar, np.diag([1.0, 0.0]))
    with pytest.raises(WeightError, match="symmetric"):
        stationary_riccati(pb.Phi, pb.Gamma, pb.Qbar, np.array([[1.0, 0.5], [0.0, 1.0]]))
    with pytest.raises(WeightError, match="semi-definite"):
        stationary_riccati(pb.Phi, pb.Gamma, -pb.Qbar, pb.P)
    for iterations in (0, -1, 1.5, True):
        with pytest.raises(ParameterError, match="iterations"):
            warm_passes(np.eye(4), np.zeros(4), pb.Phi, pb.Gamma, pb.Qbar, pb.P, pb.s,
                        iterations=iterations)  # fmt: skip
    with pytest.raises(ParameterError, match="dt"):
        stationary_costate_paper_closed_form(pb.Q22, pb.r2, 0.0, 2)


def test_preview_sweep_from_the_stationary_terminal_stays_stationary():
    """Sweeping back from (R_s, h_s) with a constant linear term leaves them unchanged."""
    rng = np.random.default_rng(5)
    nv = 2
    J = rng.normal(size=(nv, nv)) + 2 * np.eye(nv)
    Phi, Gamma = discretize(J, np.eye(nv), 0.01)
    Qbar = np.diag([10.0, 10.0, 0.1, 0.1])
    P = 0.01 * np.eye(nv)
    s = rng.normal(size=2 * nv)
    R = stationary_riccati(Phi, Gamma, Qbar, P)
    h = stationary_costate(R, Phi, Gamma, P, s)
    R1, h1 = preview_sweep(Phi, Gamma, Qbar, P, np.tile(s, (30, 1)), terminal=(R, h))
    np.testing.assert_allclose(R1, R, rtol=1e-9, atol=1e-9 * np.abs(R).max())
    np.testing.assert_allclose(h1, h, rtol=1e-9, atol=1e-9 * np.abs(h).max())
