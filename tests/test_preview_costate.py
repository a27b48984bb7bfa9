"""The costate-only preview (lq.preview_costate) against independent computations.

The brute-force reference is the window's finite-horizon problem written as one
stacked least-squares problem in the inputs u(0..N) and solved by numpy: with the
exact stationary R (scipy's DARE) as the terminal weight, the Riccati sweep keeps R
fixed, so the costate sweep must give the optimum's first input exactly.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from cartesian_lq.errors import PreviewWindowError, ShapeError
from cartesian_lq.lq import control, preview_costate, preview_sweep, stationary_costate


def random_system(seed: int, nx: int = 5, nu: int = 2):
    """A stabilisable, detectable random (Phi, Gamma, Qbar, P) and the DARE's R (scipy)."""
    rng = np.random.default_rng(seed)
    Phi = np.eye(nx) + 0.1 * rng.normal(size=(nx, nx))
    Gamma = rng.normal(size=(nx, nu))
    L = rng.normal(size=(nx, nx))
    Qbar = L @ L.T / nx + 0.1 * np.eye(nx)
    P = np.diag(rng.uniform(0.5, 2.0, nu))
    R = scipy.linalg.solve_discrete_are(Phi, Gamma, Qbar, P)
    return rng, Phi, Gamma, Qbar, P, 0.5 * (R + R.T)


def stacked_first_input(Phi, Gamma, Qbar, P, R_T, h_T, z0, s_seq, c_seq):
    """u(0) minimising sum_j 1/2 u'Pu + sum_{j=1..N} (1/2 z'Qbar z + s(j)'z) + V_T(z(N+1)).

    z(j+1) = Phi z(j) + Gamma u(j) + c(j), j = 0..N; V_T(z) = 1/2 z'R_T z + h_T'z.
    Z = [z(1); ...; z(N+1)] = F z0 + G U + e; one dense solve of the normal equations.
    """
    nx, nu = Gamma.shape
    N = s_seq.shape[0] - 1
    F = np.zeros(((N + 1) * nx, nx))
    G = np.zeros(((N + 1) * nx, (N + 1) * nu))
    e = np.zeros((N + 1) * nx)
    power = np.eye(nx)
    for j in range(N + 1):  # z(j+1) rows
        power = Phi @ power
        F[j * nx : (j + 1) * nx] = power
        for i in range(j + 1):
            Phi_ji = np.linalg.matrix_power(Phi, j - i)
            G[j * nx : (j + 1) * nx, i * nu : (i + 1) * nu] = Phi_ji @ Gamma
            e[j * nx : (j + 1) * nx] += Phi_ji @ c_seq[i]
    Qbig = scipy.linalg.block_diag(*([Qbar] * N), R_T)
    q = np.concatenate([*s_seq[1:], h_T])
    Pbig = scipy.linalg.block_diag(*([P] * (N + 1)))
    U = np.linalg.solve(Pbig + G.T @ Qbig @ G, -G.T @ (Qbig @ (F @ z0 + e) + q))
    return U[:nu]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_costate_preview_is_the_window_optimum_with_the_stationary_terminal_weight(seed):
    rng, Phi, Gamma, Qbar, P, R = random_system(seed)
    nx = Phi.shape[0]
    N = 12
    s_seq, c_seq = rng.normal(size=(N + 1, nx)), 0.1 * rng.normal(size=(N + 1, nx))
    h_T, z0 = rng.normal(size=nx), rng.normal(size=nx)
    h1 = preview_costate(R, Phi, Gamma, P, s_seq, c_seq, terminal=h_T)
    u = control(z0, R, h1, Phi, Gamma, P, c_seq[0])
    expected = stacked_first_input(Phi, Gamma, Qbar, P, R, h_T, z0, s_seq, c_seq)
    np.testing.assert_allclose(u, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


def test_costate_preview_equals_the_riccati_sweep_from_the_stationary_terminal():
    """From (R_s, h_T) the R sweep stays at R_s: both previews give the same h(1)."""
    rng, Phi, Gamma, Qbar, P, R = random_system(3)
    nx = Phi.shape[0]
    s_seq, c_seq = rng.normal(size=(40, nx)), 0.1 * rng.normal(size=(40, nx))
    h_T = rng.normal(size=nx)
    h1 = preview_costate(R, Phi, Gamma, P, s_seq, c_seq, terminal=h_T)
    R1, h1_sweep = preview_sweep(Phi, Gamma, Qbar, P, s_seq, c_seq, terminal=(R, h_T))
    np.testing.assert_allclose(R1, R, rtol=0, atol=1e-10 * np.abs(R).max())
    np.testing.assert_allclose(h1, h1_sweep, rtol=0, atol=1e-9 * np.abs(h1).max())


def test_default_terminal_is_the_stationary_costate_of_the_last_sample():
    rng, Phi, Gamma, _Qbar, P, R = random_system(4)
    nx = Phi.shape[0]
    s, c = rng.normal(size=nx), 0.1 * rng.normal(size=nx)
    h_s = stationary_costate(R, Phi, Gamma, P, s, c)
    # a window constant in s, c is the stationary problem: h(1) is its fixed point
    constant = preview_costate(R, Phi, Gamma, P, np.tile(s, (30, 1)), np.tile(c, (30, 1)))
    np.testing.assert_allclose(constant, h_s, rtol=0, atol=1e-10 * np.abs(h_s).max())
    s_seq, c_seq = rng.normal(size=(20, nx)), 0.1 * rng.normal(size=(20, nx))
    h_N = stationary_costate(R, Phi, Gamma, P, s_seq[-1], c_seq[-1])
    default = preview_costate(R, Phi, Gamma, P, s_seq, c_seq)
    explicit = preview_costate(R, Phi, Gamma, P, s_seq, c_seq, terminal=h_N)
    np.testing.assert_allclose(default, explicit, rtol=0, atol=1e-10 * np.abs(explicit).max())
    # without drift (c = None) the same as c = 0
    np.testing.assert_array_equal(
        preview_costate(R, Phi, Gamma, P, s_seq, None, terminal=h_N),
        preview_costate(R, Phi, Gamma, P, s_seq, np.zeros_like(s_seq), terminal=h_N),
    )


def test_costate_preview_bad_windows():
    _rng, Phi, Gamma, _Qbar, P, R = random_system(5)
    with pytest.raises(PreviewWindowError, match="at least 2 samples"):
        preview_costate(R, Phi, Gamma, P, np.zeros((1, 5)))
    with pytest.raises(ShapeError, match="s_seq"):
        preview_costate(R, Phi, Gamma, P, np.zeros((4, 3)))
    with pytest.raises(ShapeError, match="c_seq"):
        preview_costate(R, Phi, Gamma, P, np.zeros((4, 5)), np.zeros((3, 5)))
    with pytest.raises(ShapeError, match="terminal"):
        preview_costate(R, Phi, Gamma, P, np.zeros((4, 5)), terminal=np.zeros(4))


# ------------------------------------------------------------------- the scheme


def test_preview_scheme_options():
    from cartesian_lq.controller import Preview, SchemeError, Warm, scheme_from_options
    from cartesian_lq.controller.schemes import new_spelling

    costate = Preview(10, sweep="costate")
    assert costate.terminal == Warm() and costate.costate_only
    assert Preview(10, "stationary", "costate") == costate
    assert Preview(10, Warm(1), "costate").terminal_passes == Warm(1)
    assert Preview(10, sweep="riccati").terminal_passes is None
    with pytest.raises(SchemeError, match=r"terminal='zero'.*Riccati sweep"):
        Preview(10, terminal="zero", sweep="costate")
    with pytest.raises(ValueError, match="sweep"):
        Preview(10, sweep="both")  # type: ignore[arg-type]
    for scheme in (costate, Preview(7, Warm(3), "costate"), Preview(4, sweep="riccati")):
        assert eval(new_spelling(scheme), {"Preview": Preview, "Warm": Warm}) == scheme
    assert scheme_from_options("preview", horizon=5, preview_sweep="costate") == costate.__class__(
        5, sweep="costate"
    )
    assert scheme_from_options(
        "preview", horizon=5, iterations=3, preview_sweep="costate"
    ) == Preview(5, Warm(3), "costate")
    assert scheme_from_options("preview", horizon=5, preview_sweep="riccati") == Preview(
        5, "zero", "riccati"
    )
    with pytest.raises(SchemeError, match="preview_sweep"):
        scheme_from_options("warm", preview_sweep="costate")
    with pytest.raises(SchemeError, match="iterations"):  # R(N) = 0 has no warm passes
        scheme_from_options("preview", horizon=5, iterations=3, preview_sweep="riccati")
    assert Preview(10) == costate  # the default preview


# --------------------------------------------------------------- in the controller


def test_first_step_equals_the_riccati_preview_from_the_stationary_terminal():
    """The first step starts from the exact stationary solution at the window's end;
    from it the Riccati sweep keeps R, so both previews give the same torque (a moving
    Panda circle, 30 samples ahead)."""
    import cartesian_lq as cl
    from cartesian_lq.apps.track import run_track
    from cartesian_lq.controller import Preview

    run = run_track("panda", duration=0.01, weights="bryson")
    c, horizon = run.controller, 30

    def make(sweep: str) -> cl.CartesianLQController:
        return cl.CartesianLQController(
            run.arm,
            coordinates=c.task,
            dt=c.dt,
            weights=c.weights,
            extra=c.coordinates.extra,
            implementation="reference",
            riccati=Preview(horizon, "stationary", sweep),  # type: ignore[arg-type]
        )

    costate, riccati = make("costate"), make("riccati")
    window = run.reference.window(0.0, c.dt, horizon)
    q, v = run.result.q[3], run.result.v[3]
    u_costate = costate.step_reference(q, v, window)
    u_riccati = riccati.step_reference(q, v, window)
    correction = riccati.diagnostics.correction
    assert np.max(np.abs(correction)) > 1e-3, "the step must correct something"
    np.testing.assert_allclose(
        costate.diagnostics.correction, correction, rtol=0, atol=1e-8 * np.abs(correction).max()
    )
    np.testing.assert_allclose(u_costate, u_riccati, rtol=0, atol=1e-8 * np.abs(u_riccati).max())
    assert costate.diagnostics.passes == riccati.diagnostics.passes == horizon
    assert costate.diagnostics.fallback is None


def test_the_paper_study_keeps_the_paper_sweep_and_track_the_costate_default():
    from cartesian_lq.controller import Preview
    from cartesian_lq.studies import paper

    arm = paper.paper_arm()
    printed = paper.paper_controller(arm, riccati="preview", horizon=5)
    assert printed.scheme == Preview(5, "zero", "riccati")
    costate = paper.paper_controller(arm, riccati="preview", horizon=5, preview_sweep="costate")
    assert costate.scheme == Preview(5) and costate.preview_sweep == "costate"
    assert paper.paper_controller(arm).preview_sweep is None


def test_a_failed_or_diverging_costate_sweep_falls_back_to_the_terminal_costate(monkeypatch):
    """The servo path never raises: S not positive definite, or an h that is not finite,
    gives h(N+1) (the warm passes' costate) and says so."""
    import cartesian_lq as cl
    from cartesian_lq import lq
    from cartesian_lq.apps.track import run_track
    from cartesian_lq.controller import Preview

    run = run_track("four_link_planar", duration=0.01, weights="bryson")
    c = run.controller
    controller = cl.CartesianLQController(
        run.arm,
        coordinates=c.task,
        dt=c.dt,
        weights=c.weights,
        extra=c.coordinates.extra,
        implementation="reference",
        riccati=Preview(5),
    )
    q, v = run.result.q, run.result.v
    controller.step_reference(q[0], v[0], run.reference.window(0.0, c.dt, 5))
    assert controller.diagnostics.fallback is None

    def singular(*args, **kwargs):
        raise np.linalg.LinAlgError("not positive definite")

    for fake, message in (
        (singular, "costate sweep failed"),
        (lambda *a, **k: np.full(a[0].shape[0], np.nan), "costate sweep not finite"),
    ):
        monkeypatch.setattr(lq, "preview_costate", fake)
        command = controller.step_reference(q[1], v[1], run.reference.window(c.dt, c.dt, 5))
        assert np.all(np.isfinite(command))
        assert message in controller.diagnostics.fallback


def test_the_cli_forwards_the_preview_sweep(monkeypatch):
    from cartesian_lq.apps import cli, track
    from cartesian_lq.apps.commands import track as track_command

    parser = cli.build_parser()
    preview = ["track", "panda", "--riccati", "preview", "--preview-sweep"]
    assert parser.parse_args([*preview, "riccati"]).preview_sweep == "riccati"
    assert parser.parse_args(["paper"]).preview_sweep is None  # the paper study: its sweep
    seen = {}

    class Stop(Exception):
        pass

    def spy(*args, **kwargs):
        seen.update(kwargs)
        raise Stop

    monkeypatch.setattr(track, "run_track", spy)
    monkeypatch.setattr(track_command, "prepare_kernels", lambda *a, **k: None)
    with pytest.raises(Stop):
        cli.main([*preview, "costate", "--quiet"])
    assert seen["preview_sweep"] == "costate" and seen["riccati"] == "preview"
