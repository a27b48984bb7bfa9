"""Linear state-space model of a feedback-linearised arm (paper section 3, eqs. 5-10).

The state is ``z = [x1; x2]``: ``x1`` of size ``nx1`` holds the task coordinates and
any extra coordinates of a redundant arm (eq. 16), normally as their deviation
``x1 - r1`` from the reference; ``x2`` of size ``nv`` is the joint velocity. So
``nx = nx1 + nv`` and the number of inputs is ``nu = nv``.

After the feedback linearisation (5) the model is (6)::

    dz/dt = A z + B u,   A = [[0, J], [0, 0]],   B = [[0], [Minv_Ba]]

with ``J`` of shape (nx1, nv) and ``Minv_Ba = (M + J_a)^-1 B_a`` of shape (nv, nv).
:func:`discretize` gives ``Phi`` and ``Gamma`` of (7). The cost (8) weights the
measurement (9) ``y = D z`` with ``D = blockdiag(I, J_task)``; expanding
``e^T Q e`` with ``e = y - [r1; r2]`` gives the quadratic weight ``D^T Q D``
(:func:`state_weight`) and the linear term ``s`` (:func:`linear_weight`).

Every public function has a keyword ``validate``. With the default ``True`` it checks
shapes, finiteness and ranges and raises the errors of :mod:`cartesian_lq.errors`;
a servo loop that already knows its arrays are well formed passes ``validate=False``.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ._checks import as_array, as_vector, choice, positive_float, shape_of
from .errors import ParameterError, ShapeError, WeightError

__all__ = [
    "DISCRETIZATION_METHODS",
    "continuous_model",
    "descriptor_model",
    "discretize",
    "feedback_linearization",
    "friction_integrals",
    "linear_weight",
    "measurement_matrix",
    "state_weight",
]

DISCRETIZATION_METHODS: tuple[str, ...] = ("euler", "zoh")
"""Names accepted by :func:`discretize`."""


def _matrix(name: str, value: object, rows: int | None = None, cols: int | None = None):
    """Return ``value`` as a finite 2-D float array, checking the sizes that are given."""
    shape = shape_of(value)
    if len(shape) != 2 or (rows is not None and shape[0] != rows):
        expected = f"({'rows' if rows is None else rows}, {'cols' if cols is None else cols})"
        raise ShapeError(f"{name} must have shape {expected}, got shape {shape}")
    if cols is not None and shape[1] != cols:
        raise ShapeError(f"{name} must have shape ({shape[0]}, {cols}), got shape {shape}")
    return as_array(name, value, shape)


def _dimension(name: str, value: object, minimum: int = 0) -> int:
    """Return ``value`` as an int >= ``minimum``, or raise :class:`ParameterError`."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ParameterError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _nonnegative(name: str, value: np.ndarray) -> np.ndarray:
    if np.any(value < 0.0):
        raise WeightError(f"{name} must be >= 0 everywhere, got {value}")
    return value


def continuous_model(
    J: np.ndarray, Minv_Ba: np.ndarray, *, validate: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Return the continuous-time model matrices ``A`` and ``B`` of eq. (6).

    Args:
        J: Jacobian of the coordinates x1 with respect to the velocity x2, shape
            (nx1, nv), [x1 unit]/[x2 unit].
        Minv_Ba: ``(M + J_a)^-1 B_a``, shape (nv, nv), [x2 unit]/[s]/[u unit].
        validate: Check shapes and finiteness.

    Returns:
        ``A`` of shape (nx, nx) and ``B`` of shape (nx, nv), ``nx = nx1 + nv``.

    Raises:
        ShapeError: A matrix has the wrong shape.
        NonFiniteError: A matrix contains NaN or infinity.
    """
    if validate:
        J = _matrix("J", J)
        Minv_Ba = _matrix("Minv_Ba", Minv_Ba, J.shape[1], J.shape[1])
    nx1, nv = J.shape
    A = np.zeros((nx1 + nv, nx1 + nv))
    A[:nx1, nx1:] = J  # eq. (6)
    B = np.zeros((nx1 + nv, nv))
    B[nx1:] = Minv_Ba  # eq. (6)
    return A, B


def friction_integrals(
    Minv_friction: np.ndarray, dt: float, *, validate: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """The sample's response integrals under viscous friction: ``Psi`` and ``Xi``.

    With ``F = (M + J_a)^-1 (V + C_a)`` (the friction rate, q frozen over the sample)::

        Psi = int_0^dt exp(-F s) ds          = dt   phi1(-F dt)
        Xi  = int_0^dt int_0^t exp(-F s) ds dt = dt^2 phi2(-F dt)

    both from one matrix exponential of a block matrix (Van Loan's method,
    :func:`scipy.linalg.expm`). Without friction (``F = 0``) ``Psi = dt I`` and
    ``Xi = dt^2/2 I``.

    Args:
        Minv_friction: ``F``, shape (nv, nv) [1/s].
        dt: Sample time [s], > 0.
        validate: Check the shape, finiteness and ``dt``.

    Returns:
        ``Psi`` [s] and ``Xi`` [s^2], each of shape (nv, nv).
    """
    if validate:
        Minv_friction = _matrix("Minv_friction", Minv_friction)
        if Minv_friction.shape[0] != Minv_friction.shape[1]:
            raise ShapeError(f"Minv_friction must be square, got shape {Minv_friction.shape}")
        dt = positive_float("dt", dt)
    nv = Minv_friction.shape[0]
    block = np.zeros((3 * nv, 3 * nv))
    block[:nv, :nv] = -Minv_friction * dt
    block[:nv, nv : 2 * nv] = np.eye(nv)
    block[nv : 2 * nv, 2 * nv :] = np.eye(nv)
    exponential = scipy.linalg.expm(block)  # [[e^X, phi1(X), phi2(X)], [0, I, I], [0, 0, I]]
    return dt * exponential[:nv, nv : 2 * nv], dt * dt * exponential[:nv, 2 * nv :]


def discretize(
    J: np.ndarray,
    Minv_Ba: np.ndarray,
    dt: float,
    method: str = "euler",
    *,
    Minv_friction: np.ndarray | None = None,
    validate: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Discretise the model (6) with sample time ``dt``: ``z(k+1) = Phi z(k) + Gamma u(k)``.

    ``A`` is nilpotent (``A^2 = 0``), so ``exp(A dt) = I + A dt`` and the two methods
    give the *same* ``Phi``; they differ only in the upper block of ``Gamma``::

        Phi            = [[I, J dt], [0, I]]                        (7), both methods
        Gamma (euler)  = B dt = [[0], [Minv_Ba dt]]                 (7)
        Gamma (zoh)    = (I dt + A dt^2/2) B
                       = [[J Minv_Ba dt^2/2], [Minv_Ba dt]]         exact zero-order hold

    The Euler model (the paper's) ignores that a constant input held over one sample
    already moves x1 by ``J Minv_Ba u dt^2/2``; the zero-order-hold model is exact
    for a piecewise-constant ``u`` and frozen ``J``, ``Minv_Ba``.

    **Friction faster than the sample.** The feedback (5) cancels ``(V + C_a) q̇`` with
    the velocity of the sample instant, held for ``dt``; within the sample the friction
    acts on the velocity as it changes. Exactly (q frozen over the sample), the
    velocity change ``w = x2 - x2(k)`` obeys ``(M + J_a) dw/dt = B_a u - (V + C_a) w``,
    so with ``F = Minv_friction`` and ``Psi``, ``Xi`` of :func:`friction_integrals`::

        Phi  unchanged (the cancellation at the sample instant is exact for w = 0)
        Gamma (lower)        = Psi Minv_Ba                      (dt Minv_Ba without F)
        Gamma (upper, zoh)   = J Xi Minv_Ba                     (J Minv_Ba dt^2/2)
        Gamma (upper, euler) = 0

    This is the exact zero-order hold of the model whose q̇ block of ``A`` is ``-F``
    (friction kept in the model, (5) without the friction term), written for the
    input ``u`` that (5) leaves after cancelling the friction at the sample instant:
    the two models are the same under ``u_kept = u + B_a^-1 (V + C_a) x2``. It is
    right for any ``F dt``; the paper's model is its limit ``F dt -> 0``.

    Args:
        J: Jacobian of x1 with respect to x2, shape (nx1, nv), [x1 unit]/[x2 unit].
        Minv_Ba: ``(M + J_a)^-1 B_a``, shape (nv, nv), [x2 unit]/[s]/[u unit].
        dt: Sample time [s], > 0.
        method: ``"euler"`` (eq. 7, the paper) or ``"zoh"`` (exact zero-order hold).
        Minv_friction: ``(M + J_a)^-1 (V + C_a)``, shape (nv, nv) [1/s]; None (or all
            zero) for the frictionless model above.
        validate: Check shapes, finiteness and ``dt``. The method is always checked.

    Returns:
        ``Phi`` of shape (nx, nx) and ``Gamma`` of shape (nx, nv), ``nx = nx1 + nv``.

    Raises:
        ShapeError: ``J`` is not 2-D or ``Minv_Ba`` (or ``Minv_friction``) is not (nv, nv).
        NonFiniteError: An input contains NaN or infinity.
        ParameterError: ``dt <= 0`` or an unknown ``method``.
    """
    if validate:
        J = _matrix("J", J)
        Minv_Ba = _matrix("Minv_Ba", Minv_Ba, J.shape[1], J.shape[1])
        dt = positive_float("dt", dt)
        choice("method", method, DISCRETIZATION_METHODS)
        if Minv_friction is not None:
            Minv_friction = _matrix("Minv_friction", Minv_friction, J.shape[1], J.shape[1])
    nx1, nv = J.shape
    Phi = np.eye(nx1 + nv)
    Phi[:nx1, nx1:] = J * dt  # eq. (7): Phi = I + A dt
    Gamma = np.zeros((nx1 + nv, nv))
    if Minv_friction is not None and np.any(Minv_friction):
        Psi, Xi = friction_integrals(Minv_friction, dt, validate=False)
        Gamma[nx1:] = Psi @ Minv_Ba
        if method == "zoh":
            Gamma[:nx1] = J @ (Xi @ Minv_Ba)
    else:
        Gamma[nx1:] = Minv_Ba * dt  # eq. (7): Gamma = B dt
        if method == "zoh":
            Gamma[:nx1] = (0.5 * dt * dt) * (J @ Minv_Ba)  # A dt^2/2 B
    if method not in DISCRETIZATION_METHODS:
        choice("method", method, DISCRETIZATION_METHODS)
    return Phi, Gamma


def descriptor_model(
    J: np.ndarray,
    M: np.ndarray,
    n_qv: np.ndarray,
    g: np.ndarray,
    V_plus_Ca: np.ndarray,
    Ja_diag: np.ndarray,
    Ba_diag: np.ndarray,
    x2: np.ndarray,
    u_a: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The nonlinear state-space model (4), ``E(q) dx/dt = f(x, u_a)``, at one state.

    ``E = blockdiag(I, M + J_a)`` and
    ``f = [J x2; -n(q, x2) - (V + C_a) x2 - g(q) + B_a u_a]``, from (1)-(3). Inputs are
    evaluated at the current q (this function does no kinematics); shapes are checked.

    Args:
        J: Jacobian of x1, shape (nx1, nv).
        M: Mass matrix M(q), shape (nv, nv) [kg m^2].
        n_qv: Coriolis and centrifugal torques n(q, x2), shape (nv,) [N m].
        g: Gravity torques g(q), shape (nv,) [N m].
        V_plus_Ca: Diagonal of V + C_a, shape (nv,) [N m s/rad].
        Ja_diag: Diagonal of J_a (rotor inertia), shape (nv,) [kg m^2].
        Ba_diag: Diagonal of B_a, shape (nv,) [N m per unit of u_a].
        x2: Joint velocity, shape (nv,) [rad/s].
        u_a: Actuator command, shape (nv,).

    Returns:
        ``E`` of shape (nx, nx) and ``f`` of shape (nx,), nx = nx1 + nv.
    """
    J = _matrix("J", J)
    nx1, nv = J.shape
    M = _matrix("M", M, nv, nv)
    vectors = [
        as_vector(name, value, nv)
        for name, value in (
            ("n_qv", n_qv),
            ("g", g),
            ("V_plus_Ca", V_plus_Ca),
            ("Ja_diag", Ja_diag),
            ("Ba_diag", Ba_diag),
            ("x2", x2),
            ("u_a", u_a),
        )
    ]
    n_qv, g, V_plus_Ca, Ja_diag, Ba_diag, x2, u_a = vectors
    E = np.eye(nx1 + nv)
    E[nx1:, nx1:] = M + np.diag(Ja_diag)  # eq. (4)
    f = np.concatenate((J @ x2, -n_qv - V_plus_Ca * x2 - g + Ba_diag * u_a))  # eq. (4)
    return E, f


def feedback_linearization(
    n_qv: np.ndarray,
    V_plus_Ca: np.ndarray,
    v: np.ndarray,
    g: np.ndarray,
    Ba_diag: np.ndarray,
    u: np.ndarray,
    *,
    validate: bool = True,
) -> np.ndarray:
    """Actuator command of eq. (5) that turns the arm (1)-(2) into the model (6).

    ``u_a = Ba^-1 [n(q, v) + (V + C_a) v + g(q)] + u``, after which
    ``(M + J_a) dv/dt = B_a u``. The actuator matrices are diagonal and given as
    vectors of their diagonals.

    Args:
        n_qv: Coriolis and centrifugal vector ``n(q, v)``, shape (nv,), [N m].
        V_plus_Ca: Diagonal of ``V + C_a`` (viscous friction), shape (nv,),
            [N m s/rad].
        v: Joint velocity ``x2``, shape (nv,), [rad/s].
        g: Gravity vector ``g(q)``, shape (nv,), [N m].
        Ba_diag: Diagonal of ``B_a``, shape (nv,), [N m]/[u_a unit], no zeros.
        u: Input of the linear model (6), shape (nv,), [u_a unit].
        validate: Check shapes, finiteness and that ``Ba_diag`` has no zero.

    Returns:
        The actuator command ``u_a``, shape (nv,), [u_a unit].

    Raises:
        ShapeError: A vector does not have shape (nv,).
        NonFiniteError: A vector contains NaN or infinity.
        ParameterError: ``Ba_diag`` has a zero entry.
    """
    if validate:
        nv = np.shape(u)[0] if np.ndim(u) == 1 else -1
        if nv < 0:
            raise ShapeError(f"u must be a vector, got shape {np.shape(u)}")
        u = as_vector("u", u, nv)
        n_qv = as_vector("n_qv", n_qv, nv)
        V_plus_Ca = as_vector("V_plus_Ca", V_plus_Ca, nv)
        v = as_vector("v", v, nv)
        g = as_vector("g", g, nv)
        Ba_diag = as_vector("Ba_diag", Ba_diag, nv)
        if np.any(Ba_diag == 0.0):
            raise ParameterError(f"Ba_diag must have no zero entry, got {Ba_diag}")
    return (n_qv + V_plus_Ca * v + g) / Ba_diag + u  # eq. (5)


def measurement_matrix(
    nx1: int, J_task: np.ndarray, nv: int, *, validate: bool = True
) -> np.ndarray:
    """Measurement matrix ``D`` of eq. (9), ``y = D z``.

    ``D = [[I_nx1, 0], [0, J_task]]``: all of x1 is measured as a position, and only
    the first ``p`` (task) coordinates, whose Jacobian is ``J_task``, get a velocity
    measurement ``J_task x2``. Extra coordinates of a redundant arm (eq. 16) are
    weighted in position only (``Q~`` in eq. 17).

    Args:
        nx1: Number of coordinates in x1 (task plus extra coordinates).
        J_task: Jacobian of the first p <= nx1 coordinates, shape (p, nv).
        nv: Number of joint velocities, must equal ``J_task.shape[1]``.
        validate: Check shapes and finiteness.

    Returns:
        ``D`` of shape (nx1 + p, nx1 + nv).

    Raises:
        ShapeError: ``J_task`` is not (p, nv) with p <= nx1.
        NonFiniteError: ``J_task`` contains NaN or infinity.
        ParameterError: ``nx1`` or ``nv`` is not a non-negative integer.
    """
    if validate:
        nx1 = _dimension("nx1", nx1)
        nv = _dimension("nv", nv, 1)
        J_task = _matrix("J_task", J_task, cols=nv)
        if J_task.shape[0] > nx1:
            raise ShapeError(
                f"J_task has {J_task.shape[0]} rows, more than the nx1 = {nx1} coordinates"
            )
    p = J_task.shape[0]
    D = np.zeros((nx1 + p, nx1 + nv))
    D[:nx1, :nx1] = np.eye(nx1)  # eq. (9)
    D[nx1:, nx1:] = J_task
    return D


def state_weight(D: np.ndarray, Q_diag: np.ndarray, *, validate: bool = True) -> np.ndarray:
    """Quadratic state weight ``Qbar = D^T Q D`` of eq. (13).

    Args:
        D: Measurement matrix of eq. (9), shape (ny, nx).
        Q_diag: Diagonal of ``Q = blockdiag(Q11, Q22)`` (eq. 15), shape (ny,):
            ``Q11`` (nx1 entries, including the extra-coordinate weights ``Q~`` of
            eq. 17) in [cost]/[x1 unit]^2, then ``Q22`` (p entries) in
            [cost]/[x1 unit/s]^2. All >= 0.
        validate: Check shapes, finiteness and signs.

    Returns:
        ``Qbar``, exactly symmetric, positive semi-definite, shape (nx, nx).

    Raises:
        ShapeError: ``D`` is not 2-D or ``Q_diag`` is not (ny,).
        NonFiniteError: An input contains NaN or infinity.
        WeightError: ``Q_diag`` has a negative entry.
    """
    if validate:
        D = _matrix("D", D)
        Q_diag = _nonnegative("Q_diag", as_vector("Q_diag", Q_diag, D.shape[0]))
    Qbar = (D.T * Q_diag) @ D  # eq. (13): D^T Q D
    return 0.5 * (Qbar + Qbar.T)  # exactly symmetric


def linear_weight(
    J_task: np.ndarray,
    Q22_diag: np.ndarray,
    r2: np.ndarray,
    nx1: int,
    *,
    validate: bool = True,
) -> np.ndarray:
    """Linear state weight ``s = -[0_nx1; J_task^T Q22 r2]`` that drives ``h`` (eq. 14).

    With ``e = D z - [0; r2]`` (x1 already a deviation from ``r1``, velocity error
    ``J_task x2 - r2`` as corrected in the reading notes for eq. 10),
    ``1/2 e^T Q e = 1/2 z^T (D^T Q D) z + s^T z + 1/2 r2^T Q22 r2``.

    Args:
        J_task: Jacobian of the p task coordinates, shape (p, nv).
        Q22_diag: Velocity weights, shape (p,), [cost]/[x1 unit/s]^2, >= 0.
        r2: Velocity reference of the task coordinates, shape (p,), [x1 unit/s].
        nx1: Number of coordinates in x1.
        validate: Check shapes, finiteness and signs.

    Returns:
        ``s``, shape (nx1 + nv,), [cost]/[state unit].

    Raises:
        ShapeError: A shape is inconsistent.
        NonFiniteError: An input contains NaN or infinity.
        WeightError: ``Q22_diag`` has a negative entry.
        ParameterError: ``nx1`` is not a non-negative integer.
    """
    if validate:
        nx1 = _dimension("nx1", nx1)
        J_task = _matrix("J_task", J_task)
        Q22_diag = _nonnegative("Q22_diag", as_vector("Q22_diag", Q22_diag, J_task.shape[0]))
        r2 = as_vector("r2", r2, J_task.shape[0])
    s = np.zeros(nx1 + J_task.shape[1])
    s[nx1:] = -(J_task.T @ (Q22_diag * r2))  # eq. (14), linear term of e^T Q e
    return s
