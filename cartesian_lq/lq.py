r"""Discrete LQ tracker of the paper (section 3, eqs. 11-14), in standard form.

Problem, with the code's symbols (``z`` state of size nx, ``u`` input of size nu)::

    minimise   sum_k  1/2 z(k)^T Qbar z(k) + s(k)^T z(k) + 1/2 u(k)^T P u(k)
    subject to z(k+1) = Phi z(k) + Gamma u(k) + c(k)

``c`` is an optional affine drift: ``c = 0`` is the paper's model; a term such as
``c = -dt [r2; 0]`` models a reference that moves, when x1 is the deviation from it.
The value function is ``1/2 z^T R z + h^T z``. With ``S = P + Gamma^T R' Gamma``
(a prime marks the value at k+1)::

    K = S^-1 Gamma^T R' Phi                               (12)
    R = Qbar + Phi^T R' (Phi - Gamma K)                   (13)
    h = (Phi - Gamma K)^T (h' + R' c) + s                 (14)
    u = -S^-1 Gamma^T (R' Phi z + R' c + h')              (11)

Sign convention: the paper writes ``u = +G x`` and prints ``G`` as the positive gain
``K`` of (12). The consistent reading (see the reading notes) is ``G = -K``, so
``u = -K z + feedforward``; :func:`control_paper_form` implements the paper's form of
(11) with ``G = -K`` and the tests show it equals :func:`control`.

The classical LQ preview keeps the stationary ``R`` and ``K`` and sweeps only (14) over
a known window, ``h(j) = A_cl^T (h(j+1) + R c(j)) + s(j)`` with ``A_cl = Phi - Gamma K``
fixed (:func:`preview_costate`): O(N nx^2) per sample against O(N nx^3) for the
finite-horizon sweep of R (:func:`preview_sweep`).

``S`` is factorised by Cholesky and never inverted; ``R`` is symmetrised after each
pass. Every public function has a keyword ``validate``: ``True`` (default) checks
shapes, finiteness and weights; the per-step code of a servo loop passes ``False``.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ._checks import as_array, as_vector, positive_float, shape_of
from .errors import (
    NoStationarySolutionError,
    ParameterError,
    PreviewWindowError,
    ShapeError,
    WeightError,
)

__all__ = [
    "accelerating_passes",
    "closed_loop_spectral_radius",
    "control",
    "control_paper_form",
    "lq_gain",
    "lq_pass",
    "preview_costate",
    "preview_sweep",
    "riccati_residual",
    "stationary_accelerating_costate",
    "stationary_costate",
    "stationary_costate_paper_closed_form",
    "stationary_riccati",
    "warm_passes",
]

_STABILITY_MARGIN = 1e-6
"""A closed loop with spectral radius above ``1 - _STABILITY_MARGIN`` counts as unstable.

An unweighted mode leaves an eigenvalue at 1 that the solver returns only to about
sqrt(machine epsilon); a genuine tracking loop is far faster
(1 - 1e-6 per step is a time constant of 1000 s at 1 kHz)."""

_NO_SOLUTION_HINT = (
    "The usual cause is a mode the cost does not weight (undetectable), e.g. more joints "
    "than weighted coordinates so that joint motion in the null space of J costs nothing: "
    "add extra coordinates x~1 with a weight Q~ (eq. 16-17) or weight that velocity. "
    "The other cause is a mode the input cannot move (unstabilisable), e.g. a singular "
    "Jacobian at which a weighted coordinate cannot be moved."
)


# --------------------------------------------------------------------------- checks


def _check_model(Phi: object, Gamma: object, P: object) -> tuple[np.ndarray, ...]:
    shape = shape_of(Phi)
    if len(shape) != 2 or shape[0] != shape[1]:
        raise ShapeError(f"Phi must be square, of shape (nx, nx), got shape {shape}")
    nx = shape[0]
    Phi = as_array("Phi", Phi, (nx, nx))
    shape = shape_of(Gamma)
    if len(shape) != 2 or shape[0] != nx:
        raise ShapeError(f"Gamma must have shape ({nx}, nu), got shape {shape}")
    Gamma = as_array("Gamma", Gamma, shape)
    nu = shape[1]
    P = as_array("P", P, (nu, nu))
    if not np.allclose(P, P.T, rtol=1e-10, atol=0.0):
        raise WeightError("P must be symmetric")
    try:
        np.linalg.cholesky(P)
    except np.linalg.LinAlgError as error:
        raise WeightError(
            f"P must be positive definite, got eigenvalues {np.linalg.eigvalsh(P)}"
        ) from error
    return Phi, Gamma, P


def _check_psd(name: str, value: object, nx: int) -> np.ndarray:
    M = as_array(name, value, (nx, nx))
    scale = max(float(np.max(np.abs(M))), np.finfo(float).tiny)
    if not np.allclose(M, M.T, rtol=0.0, atol=1e-12 * scale):
        raise WeightError(f"{name} must be symmetric")
    smallest = float(np.linalg.eigvalsh(M)[0]) if nx else 0.0
    if smallest < -1e-10 * scale:
        raise WeightError(f"{name} must be positive semi-definite, smallest eigenvalue {smallest}")
    return M


def _check_optional_vector(name: str, value: object, nx: int) -> np.ndarray | None:
    return None if value is None else as_vector(name, value, nx)


def _check_iterations(iterations: object) -> int:
    if (
        isinstance(iterations, bool)
        or not isinstance(iterations, (int, np.integer))
        or iterations < 1
    ):
        raise ParameterError(f"iterations must be an integer >= 1, got {iterations!r}")
    return int(iterations)


# ----------------------------------------------------------------------- kernels


def _factor_S(R_next: np.ndarray, Gamma: np.ndarray, P: np.ndarray):
    """Return ``R' Gamma`` and the Cholesky factor of ``S = P + Gamma^T R' Gamma``."""
    RGamma = R_next @ Gamma
    S = P + Gamma.T @ RGamma
    return RGamma, scipy.linalg.cho_factor(S, check_finite=False)


def _pass(R_next, h_next, Phi, Gamma, Qbar, P, s, c):
    RGamma, S_cho = _factor_S(R_next, Gamma, P)
    K = scipy.linalg.cho_solve(S_cho, RGamma.T @ Phi, check_finite=False)  # eq. (12)
    A_cl = Phi - Gamma @ K
    R = Qbar + Phi.T @ (R_next @ A_cl)  # eq. (13)
    R = 0.5 * (R + R.T)
    w = h_next if c is None else h_next + R_next @ c
    h = A_cl.T @ w + s  # eq. (14)
    return R, h, K


def _gain(R, Phi, Gamma, P):
    RGamma, S_cho = _factor_S(R, Gamma, P)
    return scipy.linalg.cho_solve(S_cho, RGamma.T @ Phi, check_finite=False)  # eq. (12)


# -------------------------------------------------------------------- public API


def lq_gain(
    R_next: np.ndarray,
    Phi: np.ndarray,
    Gamma: np.ndarray,
    P: np.ndarray,
    *,
    validate: bool = True,
) -> np.ndarray:
    """Feedback gain ``K = (P + Gamma^T R' Gamma)^-1 Gamma^T R' Phi`` of eq. (12).

    The optimal feedback is ``u = -K z`` (the paper's ``G`` is ``-K``).

    Args:
        R_next: Riccati matrix at k+1, symmetric PSD, shape (nx, nx),
            [cost]/[state unit]^2.
        Phi: State transition matrix, shape (nx, nx).
        Gamma: Input matrix, shape (nx, nu), [state unit]/[u unit].
        P: Input weight, symmetric positive definite, shape (nu, nu),
            [cost]/[u unit]^2.
        validate: Check shapes, finiteness and weights.

    Returns:
        ``K``, shape (nu, nx), [u unit]/[state unit].

    Raises:
        ShapeError, NonFiniteError, WeightError: With ``validate``, on bad input.
    """
    if validate:
        Phi, Gamma, P = _check_model(Phi, Gamma, P)
        R_next = _check_psd("R_next", R_next, Phi.shape[0])
    return _gain(R_next, Phi, Gamma, P)


def lq_pass(
    R_next: np.ndarray,
    h_next: np.ndarray,
    Phi: np.ndarray,
    Gamma: np.ndarray,
    Qbar: np.ndarray,
    P: np.ndarray,
    s: np.ndarray,
    c: np.ndarray | None = None,
    *,
    validate: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One backward pass of eqs. (12)-(14): from ``(R', h')`` at k+1 to ``(R, h, K)`` at k.

    ::

        K = S^-1 Gamma^T R' Phi,  S = P + Gamma^T R' Gamma    (12)
        R = Qbar + Phi^T R' (Phi - Gamma K), symmetrised       (13)
        h = (Phi - Gamma K)^T (h' + R' c) + s                  (14)

    Args:
        R_next: Riccati matrix at k+1, shape (nx, nx), [cost]/[state unit]^2.
        h_next: Costate offset at k+1, shape (nx,), [cost]/[state unit].
        Phi: State transition matrix, shape (nx, nx).
        Gamma: Input matrix, shape (nx, nu), [state unit]/[u unit].
        Qbar: State weight ``D^T Q D``, symmetric PSD, shape (nx, nx),
            [cost]/[state unit]^2.
        P: Input weight, symmetric positive definite, shape (nu, nu),
            [cost]/[u unit]^2.
        s: Linear state weight, shape (nx,), [cost]/[state unit].
        c: Affine drift of the model, shape (nx,), [state unit]; ``None`` means 0.
        validate: Check shapes, finiteness and weights.

    Returns:
        ``R`` (nx, nx), ``h`` (nx,) and the gain ``K`` (nu, nx) that used ``R'``.

    Raises:
        ShapeError, NonFiniteError, WeightError: With ``validate``, on bad input.
        numpy.linalg.LinAlgError: ``S`` is not positive definite (only possible if
            ``R_next`` is not PSD).
    """
    if validate:
        Phi, Gamma, P = _check_model(Phi, Gamma, P)
        nx = Phi.shape[0]
        R_next = _check_psd("R_next", R_next, nx)
        h_next = as_vector("h_next", h_next, nx)
        Qbar = _check_psd("Qbar", Qbar, nx)
        s = as_vector("s", s, nx)
        c = _check_optional_vector("c", c, nx)
    return _pass(R_next, h_next, Phi, Gamma, Qbar, P, s, c)


def warm_passes(
    R: np.ndarray,
    h: np.ndarray,
    Phi: np.ndarray,
    Gamma: np.ndarray,
    Qbar: np.ndarray,
    P: np.ndarray,
    s: np.ndarray,
    c: np.ndarray | None = None,
    iterations: int = 1,
    *,
    validate: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Iterate :func:`lq_pass` with frozen ``Phi, Gamma, s, c`` from a warm start.

    This is the paper's stationary scheme: ``R_s(k)`` and ``h_s(k)`` are found by
    iterating (13) and (14) from ``R_s(k-1)``, ``h_s(k-1)``. The error of ``R``
    contracts roughly by the square of the closed-loop spectral radius per pass, that
    of ``h`` by the spectral radius itself, so a cold start needs many passes.

    Args:
        R: Starting Riccati matrix, shape (nx, nx), [cost]/[state unit]^2.
        h: Starting costate offset, shape (nx,), [cost]/[state unit].
        Phi: State transition matrix, shape (nx, nx).
        Gamma: Input matrix, shape (nx, nu).
        Qbar: State weight, symmetric PSD, shape (nx, nx).
        P: Input weight, symmetric positive definite, shape (nu, nu).
        s: Linear state weight, shape (nx,).
        c: Affine drift, shape (nx,), or ``None`` for 0.
        iterations: Number of passes, >= 1.
        validate: Check shapes, finiteness, weights and ``iterations``.

    Returns:
        ``R`` (nx, nx) and ``h`` (nx,) after the passes.

    Raises:
        ShapeError, NonFiniteError, WeightError: With ``validate``, on bad input.
        ParameterError: ``iterations < 1``.
    """
    if validate:
        iterations = _check_iterations(iterations)
        Phi, Gamma, P = _check_model(Phi, Gamma, P)
        nx = Phi.shape[0]
        R = _check_psd("R", R, nx)
        h = as_vector("h", h, nx)
        Qbar = _check_psd("Qbar", Qbar, nx)
        s = as_vector("s", s, nx)
        c = _check_optional_vector("c", c, nx)
    for _ in range(iterations):
        R, h, _K = _pass(R, h, Phi, Gamma, Qbar, P, s, c)
    return R, h


def riccati_residual(
    R: np.ndarray,
    Phi: np.ndarray,
    Gamma: np.ndarray,
    Qbar: np.ndarray,
    P: np.ndarray,
    *,
    validate: bool = True,
) -> float:
    """Relative residual ``||R - pass(R)||_F / ||R||_F`` of the Riccati equation (13).

    Args:
        R: Candidate stationary Riccati matrix, shape (nx, nx).
        Phi: State transition matrix, shape (nx, nx).
        Gamma: Input matrix, shape (nx, nu).
        Qbar: State weight, symmetric PSD, shape (nx, nx).
        P: Input weight, symmetric positive definite, shape (nu, nu).
        validate: Check shapes, finiteness and weights.

    Returns:
        The relative residual (dimensionless); ``inf`` if ``R`` is zero and
        ``pass(R)`` is not.
    """
    if validate:
        Phi, Gamma, P = _check_model(Phi, Gamma, P)
        R = _check_psd("R", R, Phi.shape[0])
        Qbar = _check_psd("Qbar", Qbar, Phi.shape[0])
    nx = Phi.shape[0]
    R_new, _h, _K = _pass(R, np.zeros(nx), Phi, Gamma, Qbar, P, np.zeros(nx), None)
    difference = float(np.linalg.norm(R - R_new))
    size = float(np.linalg.norm(R))
    if size == 0.0:
        return 0.0 if difference == 0.0 else float("inf")
    return difference / size


def control(
    z: np.ndarray,
    R_next: np.ndarray,
    h_next: np.ndarray,
    Phi: np.ndarray,
    Gamma: np.ndarray,
    P: np.ndarray,
    c: np.ndarray | None = None,
    *,
    validate: bool = True,
) -> np.ndarray:
    """Optimal input of eq. (11) in standard form.

    ``u = -S^-1 Gamma^T (R' Phi z + R' c + h') = -K z - S^-1 Gamma^T (R' c + h')``
    with ``S = P + Gamma^T R' Gamma``. For the stationary controller pass the
    stationary ``R`` and ``h`` as ``R_next`` and ``h_next``.

    Args:
        z: State (x1 as deviation from the reference), shape (nx,), [state unit].
        R_next: Riccati matrix at k+1, shape (nx, nx).
        h_next: Costate offset at k+1, shape (nx,).
        Phi: State transition matrix, shape (nx, nx).
        Gamma: Input matrix, shape (nx, nu).
        P: Input weight, symmetric positive definite, shape (nu, nu).
        c: Affine drift of the model at k, shape (nx,), or ``None`` for 0.
        validate: Check shapes, finiteness and weights.

    Returns:
        ``u``, shape (nu,), [u unit].
    """
    if validate:
        Phi, Gamma, P = _check_model(Phi, Gamma, P)
        nx = Phi.shape[0]
        z = as_vector("z", z, nx)
        R_next = _check_psd("R_next", R_next, nx)
        h_next = as_vector("h_next", h_next, nx)
        c = _check_optional_vector("c", c, nx)
    RGamma, S_cho = _factor_S(R_next, Gamma, P)
    w = Phi @ z if c is None else Phi @ z + c
    return -scipy.linalg.cho_solve(S_cho, RGamma.T @ w + Gamma.T @ h_next, check_finite=False)


def control_paper_form(
    z: np.ndarray,
    R_next: np.ndarray,
    h_next: np.ndarray,
    Phi: np.ndarray,
    Gamma: np.ndarray,
    P: np.ndarray,
    *,
    validate: bool = True,
) -> np.ndarray:
    """Optimal input in the paper's form of eq. (11), for the paper's model (c = 0).

    ``u = G z - P^-1 Gamma^T [I + Gamma G Phi^-1]^T h'`` with ``G = -K`` of (12).
    It equals :func:`control` because ``Phi^-T K^T = R' Gamma S^-1`` and
    ``Gamma^T [I - R' Gamma S^-1 Gamma^T] = P S^-1 Gamma^T``. ``Phi^-T`` is applied
    by a linear solve (``Phi`` of (7) is unit upper triangular, always invertible).
    A reference implementation for tests; :func:`control` is cheaper.

    Args:
        z: State, shape (nx,).
        R_next: Riccati matrix at k+1, shape (nx, nx).
        h_next: Costate offset at k+1, shape (nx,).
        Phi: State transition matrix, invertible, shape (nx, nx).
        Gamma: Input matrix, shape (nx, nu).
        P: Input weight, symmetric positive definite, shape (nu, nu).
        validate: Check shapes, finiteness and weights.

    Returns:
        ``u``, shape (nu,).
    """
    if validate:
        Phi, Gamma, P = _check_model(Phi, Gamma, P)
        nx = Phi.shape[0]
        z = as_vector("z", z, nx)
        R_next = _check_psd("R_next", R_next, nx)
        h_next = as_vector("h_next", h_next, nx)
    G = -_gain(R_next, Phi, Gamma, P)  # eq. (12) with the paper's sign, G = -K
    # [I + Gamma G Phi^-1]^T h' = h' + Phi^-T G^T Gamma^T h'
    v = h_next + np.linalg.solve(Phi.T, G.T @ (Gamma.T @ h_next))
    P_cho = scipy.linalg.cho_factor(P, check_finite=False)
    return G @ z - scipy.linalg.cho_solve(P_cho, Gamma.T @ v, check_finite=False)  # eq. (11)


def closed_loop_spectral_radius(
    Phi: np.ndarray, Gamma: np.ndarray, K: np.ndarray, *, validate: bool = True
) -> float:
    """Spectral radius of ``Phi - Gamma K``; the closed loop is stable if it is < 1.

    Args:
        Phi: State transition matrix, shape (nx, nx).
        Gamma: Input matrix, shape (nx, nu).
        K: Gain of (12), shape (nu, nx).
        validate: Check shapes and finiteness.

    Returns:
        ``max |eig(Phi - Gamma K)|`` (dimensionless).
    """
    if validate:
        shape = np.shape(Gamma)
        if len(shape) != 2:
            raise ShapeError(f"Gamma must be 2-D, got shape {shape}")
        Phi = as_array("Phi", Phi, (shape[0], shape[0]))
        Gamma = as_array("Gamma", Gamma, shape)
        K = as_array("K", K, (shape[1], shape[0]))
    return float(np.max(np.abs(np.linalg.eigvals(Phi - Gamma @ K))))


def stationary_riccati(
    Phi: np.ndarray, Gamma: np.ndarray, Qbar: np.ndarray, P: np.ndarray
) -> np.ndarray:
    """Stabilising solution ``R`` of the stationary Riccati equation (13).

    Solves ``R = Qbar + Phi^T R (Phi - Gamma K)`` with ``K`` of (12) by
    :func:`scipy.linalg.solve_discrete_are`, then checks that ``R`` is finite and
    that ``Phi - Gamma K`` is stable. Always validates its input (it is off-line).

    Args:
        Phi: State transition matrix, shape (nx, nx).
        Gamma: Input matrix, shape (nx, nu).
        Qbar: State weight, symmetric PSD, shape (nx, nx), [cost]/[state unit]^2.
        P: Input weight, symmetric positive definite, shape (nu, nu).

    Returns:
        ``R``, symmetric PSD, shape (nx, nx), [cost]/[state unit]^2.

    Raises:
        ShapeError, NonFiniteError, WeightError: On bad input.
        NoStationarySolutionError: The solver fails, or its result is not finite or
            does not stabilise the closed loop (a mode that is not weighted, or one
            that the input cannot move).
    """
    Phi, Gamma, P = _check_model(Phi, Gamma, P)
    Qbar = _check_psd("Qbar", Qbar, Phi.shape[0])
    try:
        R = scipy.linalg.solve_discrete_are(Phi, Gamma, Qbar, P)
    except (np.linalg.LinAlgError, ValueError) as error:
        raise NoStationarySolutionError(
            f"no stationary solution of the Riccati equation (13): {error}. {_NO_SOLUTION_HINT}"
        ) from error
    if not np.all(np.isfinite(R)):
        raise NoStationarySolutionError(
            f"the Riccati solver returned a non-finite R. {_NO_SOLUTION_HINT}"
        )
    R = 0.5 * (R + R.T)
    A_cl = Phi - Gamma @ _gain(R, Phi, Gamma, P)
    eigenvalues, eigenvectors = np.linalg.eig(A_cl)
    slowest = int(np.argmax(np.abs(eigenvalues)))
    rho = float(np.abs(eigenvalues[slowest]))
    if not rho < 1.0 - _STABILITY_MARGIN:
        v = eigenvectors[:, slowest]
        weight = np.linalg.norm(Qbar @ v) / max(np.linalg.norm(Qbar), np.finfo(float).tiny)
        raise NoStationarySolutionError(
            f"the Riccati solution does not stabilise the closed loop: spectral radius of "
            f"Phi - Gamma K is {rho:.15g}, must be < 1 - {_STABILITY_MARGIN:g}. Its slowest "
            f"mode is z = {np.real_if_close(v).round(6)} with relative weight "
            f"|Qbar z| / |Qbar| = {weight:.1e}. {_NO_SOLUTION_HINT}"
        )
    return R


def stationary_costate(
    R: np.ndarray,
    Phi: np.ndarray,
    Gamma: np.ndarray,
    P: np.ndarray,
    s: np.ndarray,
    c: np.ndarray | None = None,
    *,
    validate: bool = True,
) -> np.ndarray:
    """Stationary costate offset ``h`` of eq. (14), by one linear solve of size nx.

    Solves ``(I - A_cl^T) h = A_cl^T R c + s`` with ``A_cl = Phi - Gamma K``, ``K`` of
    (12) from ``R``. This is the fixed point that iterating (14) approaches only at
    the rate of the closed-loop spectral radius.

    Args:
        R: Stationary Riccati matrix, shape (nx, nx).
        Phi: State transition matrix, shape (nx, nx).
        Gamma: Input matrix, shape (nx, nu).
        P: Input weight, symmetric positive definite, shape (nu, nu).
        s: Linear state weight, shape (nx,), [cost]/[state unit].
        c: Affine drift, shape (nx,), or ``None`` for 0.
        validate: Check shapes, finiteness and weights.

    Returns:
        ``h``, shape (nx,), [cost]/[state unit].

    Raises:
        ShapeError, NonFiniteError, WeightError: With ``validate``, on bad input.
        numpy.linalg.LinAlgError: ``A_cl`` has an eigenvalue 1 (``R`` not stabilising).
    """
    if validate:
        Phi, Gamma, P = _check_model(Phi, Gamma, P)
        nx = Phi.shape[0]
        R = _check_psd("R", R, nx)
        s = as_vector("s", s, nx)
        c = _check_optional_vector("c", c, nx)
    A_cl = Phi - Gamma @ _gain(R, Phi, Gamma, P)
    rhs = s if c is None else A_cl.T @ (R @ c) + s
    return np.linalg.solve(np.eye(Phi.shape[0]) - A_cl.T, rhs)  # eq. (14), h = h'


def _check_slope(nx: int, s, c, ds, dc):
    return (
        as_vector("s", s, nx),
        as_vector("c", c, nx),
        as_vector("ds", ds, nx),
        as_vector("dc", dc, nx),
    )


def accelerating_passes(
    R: np.ndarray,
    h: np.ndarray,
    g: np.ndarray,
    Phi: np.ndarray,
    Gamma: np.ndarray,
    Qbar: np.ndarray,
    P: np.ndarray,
    s: np.ndarray,
    c: np.ndarray,
    ds: np.ndarray,
    dc: np.ndarray,
    iterations: int = 1,
    *,
    decay: float = 1.0,
    validate: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Warm passes of (13)-(14) for linear terms that grow along the horizon.

    For a reference whose acceleration persists over the model's horizon, decaying by
    ``decay`` (lambda) per sample, the linear terms at j samples ahead are
    ``s(j) = s + sigma(j) ds`` and ``c(j) = c + sigma(j) dc`` with
    ``sigma(j) = 1 + lambda + ... + lambda^(j-1)`` (``sigma(j) = j`` for a constant
    acceleration, lambda = 1). With a frozen ``R`` the costate of (14) is then
    ``h(j) = alpha + sigma(j) beta``; since ``sigma(j+1) = 1 + lambda sigma(j)``, putting
    it into (14) splits the recursion into two with the same closed loop
    ``A_cl = Phi - Gamma K``::

        beta  = A_cl^T (lambda beta' + R' dc) + ds           (slope, the acceleration)
        alpha = A_cl^T (alpha' + beta' + R' c) + s           (value at j = 0)

    Each pass applies (12), (13) and both lines once. Control (11) at sample k needs the
    costate one sample ahead, ``h(1) = alpha + beta``; that is also where the next
    sample's ``alpha`` starts (the costate moved one sample along the horizon).

    Args:
        R: Starting Riccati matrix, shape (nx, nx).
        h: Starting ``alpha`` (the previous sample's ``h(1)``), shape (nx,).
        g: Starting ``beta``, shape (nx,), [cost]/[state unit] per sample.
        Phi: State transition matrix, shape (nx, nx).
        Gamma: Input matrix, shape (nx, nu).
        Qbar: State weight, symmetric PSD, shape (nx, nx).
        P: Input weight, symmetric positive definite, shape (nu, nu).
        s: Linear state weight at j = 0, shape (nx,).
        c: Affine drift at j = 0, shape (nx,).
        ds: Growth of ``s`` per sample along the horizon, shape (nx,).
        dc: Growth of ``c`` per sample along the horizon, shape (nx,).
        iterations: Number of passes, >= 1.
        decay: lambda in (0, 1], the acceleration's persistence per sample.
        validate: Check shapes, finiteness, weights and ``iterations``.

    Returns:
        ``R`` (nx, nx), ``h(1) = alpha + beta`` (nx,) and ``beta`` (nx,).
    """
    if validate:
        iterations = _check_iterations(iterations)
        Phi, Gamma, P = _check_model(Phi, Gamma, P)
        nx = Phi.shape[0]
        R = _check_psd("R", R, nx)
        h = as_vector("h", h, nx)
        g = as_vector("g", g, nx)
        Qbar = _check_psd("Qbar", Qbar, nx)
        s, c, ds, dc = _check_slope(nx, s, c, ds, dc)
    alpha, beta = h, g
    for _ in range(iterations):
        RGamma, S_cho = _factor_S(R, Gamma, P)
        K = scipy.linalg.cho_solve(S_cho, RGamma.T @ Phi, check_finite=False)  # eq. (12)
        A_cl = Phi - Gamma @ K
        Rc, Rdc = R @ c, R @ dc
        alpha = A_cl.T @ (alpha + beta + Rc) + s  # eq. (14) at j = 0
        beta = A_cl.T @ (decay * beta + Rdc) + ds  # eq. (14), the part growing with j
        R = Qbar + Phi.T @ (R @ A_cl)  # eq. (13)
        R = 0.5 * (R + R.T)
    return R, alpha + beta, beta


def stationary_accelerating_costate(
    R: np.ndarray,
    Phi: np.ndarray,
    Gamma: np.ndarray,
    P: np.ndarray,
    s: np.ndarray,
    c: np.ndarray,
    ds: np.ndarray,
    dc: np.ndarray,
    *,
    decay: float = 1.0,
    validate: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Fixed point of :func:`accelerating_passes` for a stationary ``R``: (h(1), beta).

    Solves ``(I - lambda A_cl^T) beta = A_cl^T R dc + ds`` and
    ``(I - A_cl^T) alpha = A_cl^T (beta + R c) + s`` (lambda = ``decay``) and returns
    ``alpha + beta``, the costate one sample ahead that control (11) takes, and
    ``beta``. With ``ds = dc = 0`` it is :func:`stationary_costate`.

    Args:
        R: Stationary Riccati matrix, shape (nx, nx).
        Phi: State transition matrix, shape (nx, nx).
        Gamma: Input matrix, shape (nx, nu).
        P: Input weight, symmetric positive definite, shape (nu, nu).
        s: Linear state weight at j = 0, shape (nx,).
        c: Affine drift at j = 0, shape (nx,).
        ds: Growth of ``s`` per sample, shape (nx,).
        dc: Growth of ``c`` per sample, shape (nx,).
        decay: lambda in (0, 1], as in :func:`accelerating_passes`.
        validate: Check shapes, finiteness and weights.

    Returns:
        ``h(1)`` and ``beta``, each of shape (nx,).

    Raises:
        numpy.linalg.LinAlgError: ``A_cl`` has an eigenvalue 1 (``R`` not stabilising).
    """
    if validate:
        Phi, Gamma, P = _check_model(Phi, Gamma, P)
        nx = Phi.shape[0]
        R = _check_psd("R", R, nx)
        s, c, ds, dc = _check_slope(nx, s, c, ds, dc)
    A_cl = Phi - Gamma @ _gain(R, Phi, Gamma, P)
    identity = np.eye(Phi.shape[0])
    beta = np.linalg.solve(identity - decay * A_cl.T, A_cl.T @ (R @ dc) + ds)
    alpha = np.linalg.solve(identity - A_cl.T, A_cl.T @ (beta + R @ c) + s)
    return alpha + beta, beta


def stationary_costate_paper_closed_form(
    Q22_diag: np.ndarray, r2: np.ndarray, dt: float, nv: int, *, validate: bool = True
) -> np.ndarray:
    """Closed-form stationary ``h`` of (14) for the paper's model: ``h = [Q22 r2 / dt; 0]``.

    Assumptions: Euler model (7) with ``c = 0``; ``J`` square and invertible
    (``nx1 = nv``, e.g. a redundant arm augmented by eq. 16); the velocity of every
    coordinate weighted by ``Q22``, so ``s = -[0; J^T Q22 r2]``; and the position
    block ``K1`` of the gain invertible (true whenever ``Q11 > 0``).

    Derivation: ``(I - A_cl)^T h = s`` with
    ``I - A_cl = [[0, -J dt], [Minv_Ba dt K1, Minv_Ba dt K2]]``. The first block row
    gives ``K1^T Minv_Ba^T dt h2 = 0``, so ``h2 = 0``; the second gives
    ``-J^T dt h1 = -J^T Q22 r2``, so ``h1 = Q22 r2 / dt``. The result does not depend
    on ``J``, ``M``, ``P`` or ``Q11``.

    Consequence: ``Gamma^T h = 0``, so the paper's stationary "optimal feedforward
    from the velocity reference" is exactly zero and ``u = -K z``. (The same holds for
    the zero-order-hold model, where ``h = [Q22 r2 / dt; -J^T Q22 r2 / 2]``.) With a
    frozen reference velocity and no drift in the model, the infinite-horizon optimum
    is not to move; the reference motion enters only through the deviation ``x1``,
    which is why the paper's controller tracks with a lag.

    Args:
        Q22_diag: Velocity weights, shape (nv,), [cost]/[x1 unit/s]^2.
        r2: Velocity reference, shape (nv,), [x1 unit/s].
        dt: Sample time [s], > 0.
        nv: Number of joint velocities (= nx1).
        validate: Check shapes, finiteness and ``dt``.

    Returns:
        ``h``, shape (2 nv,), [cost]/[state unit].
    """
    if validate:
        if isinstance(nv, bool) or not isinstance(nv, (int, np.integer)) or nv < 1:
            raise ParameterError(f"nv must be an integer >= 1, got {nv!r}")
        Q22_diag = as_vector("Q22_diag", Q22_diag, nv)
        r2 = as_vector("r2", r2, nv)
        dt = positive_float("dt", dt)
    h = np.zeros(2 * nv)
    h[:nv] = Q22_diag * r2 / dt
    return h


def preview_sweep(
    Phi: np.ndarray,
    Gamma: np.ndarray,
    Qbar: np.ndarray,
    P: np.ndarray,
    s_seq: np.ndarray,
    c_seq: np.ndarray | None = None,
    *,
    terminal: tuple[np.ndarray, np.ndarray] | None = None,
    validate: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Finite-horizon backward sweep of (12)-(14) over a known reference window.

    ``Phi`` and ``Gamma`` are frozen at their current values; the linear terms vary.
    Starting from ``R = 0, h = 0`` after the window, the pass is applied for
    ``j = N, ..., 1`` with ``s_seq[j]`` and ``c_seq[j]``. The result ``R(1), h(1)``
    is what :func:`control` needs at sample k, called with ``c = c_seq[0]``.

    Args:
        Phi: State transition matrix, shape (nx, nx).
        Gamma: Input matrix, shape (nx, nu).
        Qbar: State weight, symmetric PSD, shape (nx, nx).
        P: Input weight, symmetric positive definite, shape (nu, nu).
        s_seq: Linear weights for samples k, ..., k+N, shape (N + 1, nx), N >= 1.
            Row 0 is not used.
        c_seq: Affine drifts for samples k, ..., k+N, shape (N + 1, nx), or ``None``
            for 0. Row 0 is not used here (it goes to :func:`control`).
        terminal: ``(R, h)`` after the window instead of ``(0, 0)``, e.g. the
            stationary solution (a receding-horizon terminal cost).
        validate: Check shapes, finiteness and weights.

    Returns:
        ``R(1)`` (nx, nx) and ``h(1)`` (nx,).

    Raises:
        ShapeError, NonFiniteError, WeightError: With ``validate``, on bad input.
        PreviewWindowError: The window has fewer than 2 samples.
    """
    if validate:
        Phi, Gamma, P = _check_model(Phi, Gamma, P)
        nx = Phi.shape[0]
        Qbar = _check_psd("Qbar", Qbar, nx)
        s_seq, c_seq = _check_window(s_seq, c_seq, nx)
    nx = Phi.shape[0]
    if terminal is None:
        R, h = np.zeros((nx, nx)), np.zeros(nx)
    else:
        R, h = terminal
        if validate:
            R = _check_psd("terminal R", R, nx)
            h = as_vector("terminal h", h, nx)
    for j in range(s_seq.shape[0] - 1, 0, -1):
        R, h, _K = _pass(R, h, Phi, Gamma, Qbar, P, s_seq[j], None if c_seq is None else c_seq[j])
    return R, h


def preview_costate(
    R: np.ndarray,
    Phi: np.ndarray,
    Gamma: np.ndarray,
    P: np.ndarray,
    s_seq: np.ndarray,
    c_seq: np.ndarray | None = None,
    *,
    terminal: np.ndarray | None = None,
    validate: bool = True,
) -> np.ndarray:
    """Costate-only preview: eq. (14) swept over the window with R, K and A_cl fixed.

    With the stationary ``R`` (eq. 13 at its fixed point) and ``K`` of (12) from it,
    ``A_cl = Phi - Gamma K``; for ``j = N, ..., 1``::

        h(j) = A_cl^T (h(j+1) + R c(j)) + s(j)                  (14), R' = R

    from ``h(N+1) = terminal``. The result ``h(1)`` goes with ``R`` into :func:`control`
    at sample k (with ``c = c_seq[0]``). If ``R`` solves (13) exactly this is the exact
    finite-horizon optimum with terminal cost ``1/2 z^T R z + terminal^T z`` (the
    Riccati sweep from ``R`` stays at ``R``), at O(N nx^2) instead of O(N nx^3).

    The default terminal is the stationary costate of the window's last sample,
    ``(I - A_cl^T) h = A_cl^T R c(N) + s(N)`` (the reference continuing as at its last
    sample; with it a window whose s, c are constant returns exactly
    :func:`stationary_costate`).

    Args:
        R: Stationary Riccati matrix, symmetric PSD, shape (nx, nx),
            [cost]/[state unit]^2.
        Phi: State transition matrix, shape (nx, nx).
        Gamma: Input matrix, shape (nx, nu).
        P: Input weight, symmetric positive definite, shape (nu, nu).
        s_seq: Linear weights for samples k, ..., k+N, shape (N + 1, nx), N >= 1,
            [cost]/[state unit]. Row 0 is not used.
        c_seq: Affine drifts for samples k, ..., k+N, shape (N + 1, nx), or ``None``
            for 0, [state unit]. Row 0 is not used here (it goes to :func:`control`).
        terminal: ``h(N+1)``, shape (nx,), [cost]/[state unit]; ``None``: the
            stationary costate of sample N.
        validate: Check shapes, finiteness and weights.

    Returns:
        ``h(1)``, shape (nx,), [cost]/[state unit].

    Raises:
        ShapeError, NonFiniteError, WeightError: With ``validate``, on bad input.
        PreviewWindowError: The window has fewer than 2 samples.
        numpy.linalg.LinAlgError: ``S`` is not positive definite, or (default terminal)
            ``A_cl`` has an eigenvalue 1.
    """
    if validate:
        Phi, Gamma, P = _check_model(Phi, Gamma, P)
        nx = Phi.shape[0]
        R = _check_psd("R", R, nx)
        s_seq, c_seq = _check_window(s_seq, c_seq, nx)
        if terminal is not None:
            terminal = as_vector("terminal", terminal, nx)
    A_cl_T = (Phi - Gamma @ _gain(R, Phi, Gamma, P)).T  # eq. (12)
    last = s_seq.shape[0] - 1
    if terminal is None:
        rhs = s_seq[last] if c_seq is None else A_cl_T @ (R @ c_seq[last]) + s_seq[last]
        h = np.linalg.solve(np.eye(Phi.shape[0]) - A_cl_T, rhs)
    else:
        h = terminal
    for j in range(last, 0, -1):
        w = h if c_seq is None else h + R @ c_seq[j]
        h = A_cl_T @ w + s_seq[j]  # eq. (14) with R' = R
    return h


def _check_window(s_seq: object, c_seq: object, nx: int) -> tuple[np.ndarray, np.ndarray | None]:
    """``s_seq`` and ``c_seq`` of a preview window, shape (N + 1, nx) with N >= 1."""
    shape = shape_of(s_seq)
    if len(shape) != 2 or shape[1] != nx:
        raise ShapeError(f"s_seq must have shape (N + 1, {nx}), got shape {shape}")
    if shape[0] < 2:
        raise PreviewWindowError(
            f"the preview window needs at least 2 samples (N >= 1), got {shape[0]}"
        )
    s_arr = as_array("s_seq", s_seq, shape)
    c_arr = None if c_seq is None else as_array("c_seq", c_seq, shape)
    return s_arr, c_arr
