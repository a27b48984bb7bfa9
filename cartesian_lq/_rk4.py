r"""Compiled (numba) stage arithmetic of the plant's two integrators.

:class:`cartesian_lq.simulation.Plant` evaluates the accelerations with Pinocchio; the
vector arithmetic between those calls is done here, in place, in work arrays given by
the caller (nothing is allocated), so that each stage costs one call of few arguments,
and each stage also writes the joint torque of the next ABA evaluation (the drive less
the friction at the next stage point), so that ABA is called directly on it.

**The drive rows.** Both work arrays end with three rows of the drive (see
:data:`DRIVE_ROWS`): ``W[-3]`` the torque τ_s = d − D q̇_s at the next stage point
(q_s, q̇_s), ``W[-2]`` the drive d = B_a u_a + τ_d, held over the period, ``W[-1]`` the
viscous friction D = V + C_a (zero without friction: τ_s = d). :func:`start_period`
clips the command, sets the drive and the first stage's torque, and copies the state
into the arrays the period integrates in place.

**Classical RK4** (arms without friction). One work array W of shape (10, nv), rows

* 0, 1: the next stage point (q_s, q̇_s) at which the acceleration is evaluated,
* 2, 3: the stage velocities q̇_2, q̇_3,
* 4, 5, 6: the stage accelerations a_1, a_2, a_3,
* 7, 8, 9: the drive rows (τ_s, d, D).

The arithmetic, in the order of the textbook scheme (IEEE, no reassociation):

q_{s+1} = q + c_s q̇_s,  q̇_{s+1} = q̇ + c_s a_s,  c = (h/2, h/2, h),
q ← q + h/6 (q̇ + 2 (q̇_2 + q̇_3) + q̇_4),  q̇ ← q̇ + h/6 (a_1 + 2 (a_2 + a_3) + a_4).

**Exponential RK4** (arms with viscous friction D = V + C_a). The ODE q̇ = v,
v̇ = a(q, v) is split as y' = A y + F(y) with the linear part
A = [[0, I], [0, −L]], L = M₀⁻¹ D (M₀ = M(q₀) + J_a frozen at the start of the control
period) and F = [0; a + L v], and integrated by the exponential RK4 scheme of Cox and
Matthews (ETDRK4, J. Comput. Phys. 176, 2002). With τ = h/2 and the φ-functions
φ_k(z) = Σ_j z^j / (j + k)! of −τL (half step) and −hL (full step), the stages written
with the *effective accelerations* ã_s = a(q_s, v_s) + L (v_s − v):

q_a = q + τ v + τ² φ₂ ã_y,             v_a = v + τ φ₁ ã_y            (ã_y = a(q, v))
q_b = q + τ v + τ² φ₂ ã_a,             v_b = v + τ φ₁ ã_a
w = 2 ã_b − ã_y − L (v_a − v),
q_c = q_a + τ v_a + τ² φ₂ w,           v_c = v_a + τ φ₁ w
q ← q + h v + h² [g₁ ã_y + 2 g₂ (ã_a + ã_b) + g₃ ã_c],
v ← v + h [f₁ ã_y + 2 f₂ (ã_a + ã_b) + f₃ ã_c],

f₁ = φ₁ − 3φ₂ + 4φ₃, f₂ = φ₂ − 2φ₃, f₃ = 4φ₃ − φ₂ and g_k the same with φ_{k+1}
(the q rows of φ_k(hA) are h φ_{k+1}(−hL)). This is ETDRK4 itself, rearranged so that
only increments are formed (no cancellation of the large L v against a). It is exact
when a + L v is constant (a constant torque on a constant inertia), whatever h L.

The matrices are L's functions X diag(f(λ)) X⁻¹ from the generalised eigenproblem
D x = λ M₀ x (symmetric-definite: λ real and >= 0, X M₀-orthonormal), solved by a
Cholesky factor and cyclic Jacobi rotations: :func:`friction_operators` writes them
into ops (9, nv, nv), rows L, τφ₁, τ²φ₂ (half step), h f₁, h f₂, h f₃, h² g₁, h² g₂,
h² g₃. Its stage work array E has shape (11, nv), rows

* 0, 1: the next stage point (q_s, q̇_s),
* 2, 3, 4: ã_y, ã_a, ã_b,
* 5, 6: q_a, v_a,
* 7: scratch,
* 8, 9, 10: the drive rows (τ_s, d, D).
"""

from __future__ import annotations

import math

from ._compiled.dense import all_finite as _all_finite
from ._compiled.dense import compiled

DRIVE_ROWS = 3
"""The last rows of both work arrays: τ_s, the drive d and the friction D (module docstring)."""

WORK_ROWS = 7 + DRIVE_ROWS
"""Rows of the RK4 work array W (see the module docstring)."""

ETD_WORK_ROWS = 8 + DRIVE_ROWS
"""Rows of the exponential scheme's work array E (see the module docstring)."""

LIMIT_ROWS = 4
"""Rows of the actuator array A of :func:`start_period`: −u_max, u_max, B_a, τ_d."""

OPERATORS = 9
"""Matrices written by :func:`friction_operators` (see the module docstring)."""

OPERATOR_SCRATCH = 4
"""Matrices of the scratch array T of :func:`friction_operators`, each (nv, nv)."""

_SERIES_BELOW = 1.0
"""|z| below which the φ-functions are summed as their series (else the recurrence)."""
_SERIES_TERMS = 20  # |z|^20 / 20! < 5e-19 for |z| < 1
_OPERATOR_SERIES_BELOW = 1.0 / 16.0
"""‖h L‖_∞ below which the operators are summed as power series of L (else eigenvectors)."""
_OPERATOR_TERMS = 10  # ‖hL‖^10 / 10! < 3e-19 for ‖hL‖ < 1/16
_OPERATOR_SERIES_TOLERANCE = 1e-18  # the series stops at ‖hL‖^J / J! below this times ‖hL‖
_JACOBI_SWEEPS = 50
_JACOBI_TOLERANCE = 1e-32  # stop at an off-diagonal norm 1e-16 of the Frobenius norm


@compiled
def start_period(command, A, applied, saturated, q, v, q_next, v_next, W, unit_drive):
    """Clip the command, set the drive rows of W, copy (q, q̇) into (q_next, v_next).

    The clipping is ``numpy.minimum(numpy.maximum(u, −u_max), u_max)`` entry by entry
    (NaN stays NaN and counts as clipped), the drive ``B_a u + τ_d`` (``u`` itself when
    ``unit_drive``: unit gains, no disturbance), and τ_s of the first stage d − D q̇.

    Args:
        command: u_a as commanded, shape (nv,) [N m].
        A: rows −u_max, u_max, B_a, τ_d, shape (4, nv).
        applied: output, the clipped command, shape (nv,) [N m].
        saturated: output, whether each entry was clipped, shape (nv,) bool.
        q: joint positions at the period's start, shape (nv,) [rad].
        v: joint velocities at the period's start, shape (nv,) [rad/s].
        q_next: output, a copy of q (the period integrates it in place).
        v_next: output, a copy of v (the period integrates it in place).
        W: a work array (RK4's or the exponential scheme's), its drive rows written.
        unit_drive: whether the drive is the clipped command itself.
    """
    rows = W.shape[0]
    torque, drive, friction = W[rows - 3], W[rows - 2], W[rows - 1]
    for i in range(q.size):
        u = command[i]
        clipped = A[0, i] if A[0, i] > u else u
        clipped = A[1, i] if A[1, i] < clipped else clipped
        applied[i] = clipped
        saturated[i] = clipped != u
        d = clipped if unit_drive else A[2, i] * clipped + A[3, i]
        drive[i] = d
        torque[i] = d - friction[i] * v[i]
        q_next[i] = q[i]
        v_next[i] = v[i]


@compiled
def _stage_torque(v, W):
    """τ_s = d − D q̇_s into W's torque row for the next ABA evaluation at velocity v."""
    rows = W.shape[0]
    torque, drive, friction = W[rows - 3], W[rows - 2], W[rows - 1]
    for i in range(v.size):
        torque[i] = drive[i] - friction[i] * v[i]


@compiled
def rk4_stage(q, v, a, c, stage, W):
    """Keep stage ``stage`` (0, 1, 2) with acceleration a, and set W[0:2] to the next point.

    The stage's velocity is v for stage 0, else the current point's W[1]. The next
    point's torque τ_s goes into the torque row.
    """
    for i in range(q.size):
        velocity = v[i] if stage == 0 else W[1, i]
        if stage > 0:
            W[1 + stage, i] = velocity
        W[4 + stage, i] = a[i]
        W[0, i] = q[i] + c * velocity
        W[1, i] = v[i] + c * a[i]
    _stage_torque(W[1], W)


@compiled
def rk4_finish(q, v, a, sixth, W):
    """The RK4 update of (q, v) in place, a being the last stage's acceleration.

    Sets the torque row to τ_s at the new (q, v) (the next step's first stage).

    Returns:
        Whether every entry of the new q and v is finite.
    """
    for i in range(q.size):
        q[i] += sixth * (v[i] + 2.0 * (W[2, i] + W[3, i]) + W[1, i])
        v[i] += sixth * (W[4, i] + 2.0 * (W[5, i] + W[6, i]) + a[i])
    _stage_torque(v, W)
    return _all_finite(q) and _all_finite(v)


@compiled
def finite_state(q, v):
    """Whether every entry of q and v is finite (the divergence test of the servo loop)."""
    return _all_finite(q) and _all_finite(v)


# ------------------------------------------------------------- exponential RK4
@compiled
def phi_functions(z, out):
    """φ₀(z) .. φ₄(z) into out[0:5] for a real z <= 0 (φ₀ = e^z, φ_k(0) = 1/k!).

    The series below |z| = 1 (20 terms, truncation < 5e-19), else φ₁ = expm1(z)/z and
    the recurrence φ_{k+1} = (φ_k − 1/k!) / z (stable there: |1/z| <= 1).
    """
    out[0] = math.exp(z)
    if abs(z) < _SERIES_BELOW:
        for k in range(1, 5):
            term = 1.0
            for j in range(1, k + 1):
                term /= j
            total = 0.0
            for j in range(_SERIES_TERMS):
                total += term
                term *= z / (j + k + 1)
            out[k] = total
    else:
        out[1] = math.expm1(z) / z
        factorial = 1.0
        for k in range(1, 4):
            out[k + 1] = (out[k] - 1.0 / factorial) / z
            factorial *= k + 1


@compiled
def _jacobi_eigen(S, U, nv):
    """Diagonalise the symmetric S in place by cyclic Jacobi rotations; U ← eigenvectors.

    On return S's diagonal holds the eigenvalues and S = Uᵀ S₀ U (U orthogonal).
    """
    for i in range(nv):
        for j in range(nv):
            U[i, j] = 1.0 if i == j else 0.0
    for _ in range(_JACOBI_SWEEPS):
        off = 0.0
        scale = 0.0
        for i in range(nv):
            scale += S[i, i] * S[i, i]
            for j in range(i + 1, nv):
                off += S[i, j] * S[i, j]
        if off <= _JACOBI_TOLERANCE * scale:
            return
        for p in range(nv - 1):
            for r in range(p + 1, nv):
                apr = S[p, r]
                if apr == 0.0:
                    continue
                theta = (S[r, r] - S[p, p]) / (2.0 * apr)
                t = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
                if theta < 0.0:
                    t = -t
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for k in range(nv):  # S ← S G (columns p, r)
                    skp, skr = S[k, p], S[k, r]
                    S[k, p] = c * skp - s * skr
                    S[k, r] = s * skp + c * skr
                for k in range(nv):  # S ← Gᵀ S (rows p, r)
                    spk, srk = S[p, k], S[r, k]
                    S[p, k] = c * spk - s * srk
                    S[r, k] = s * spk + c * srk
                S[p, r] = 0.0
                S[r, p] = 0.0
                for k in range(nv):  # U ← U G
                    ukp, ukr = U[k, p], U[k, r]
                    U[k, p] = c * ukp - s * ukr
                    U[k, r] = s * ukp + c * ukr


@compiled
def friction_operators(M, rotor, D, h, ops, T, lam, phi):
    """The matrices of the exponential scheme for M₀ = M + diag(rotor), friction D, step h.

    Args:
        M: joint-space inertia, shape (nv, nv) [kg m^2]; only its upper triangle is read
            (Pinocchio's ``crba`` fills that one).
        rotor: rotor inertia J_a, shape (nv,) [kg m^2].
        D: viscous friction V + C_a, shape (nv,) [N m s/rad], >= 0.
        h: the step [s].
        ops: output, shape (9, nv, nv) (rows in the module docstring).
        T: scratch, shape (4, nv, nv).
        lam: scratch, shape (nv,): the eigenvalues λ of M₀⁻¹ D [1/s] where they are
            computed (see below).
        phi: scratch, shape (2, 5).

    Where friction is slow against the step (‖h L‖_∞ < 1/16, L = M₀⁻¹ D), each
    operator is its power series in L, at most :data:`_OPERATOR_TERMS` terms (to the
    first J with ‖h L‖^J / J! < 1e-18 ‖h L‖: the rest is below the rounding), with the
    φ-combinations' coefficients in closed form (f₁: (j+1)²/(j+3)!, f₂: (j+1)/(j+3)!,
    f₃: (1−j)/(j+3)!, g₁: (j+2)²/(j+4)!, g₂: (j+2)/(j+4)!, g₃: −j/(j+4)!, times
    (−h)^j; no cancellation); else from the eigen-decomposition below.

    Returns:
        False if M₀ is not positive definite (nothing written to ops), else True.
    """
    nv = D.size
    C, Ci, S, U = T[0], T[1], T[2], T[3]
    for j in range(nv):  # Cholesky M₀ = C Cᵀ, C lower
        for i in range(j, nv):
            s = (M[j, i] if j <= i else M[i, j]) + (rotor[i] if i == j else 0.0)
            for k in range(j):
                s -= C[i, k] * C[j, k]
            if i == j:
                if not s > 0.0:
                    return False
                C[j, j] = math.sqrt(s)
            else:
                C[i, j] = s / C[j, j]
        for i in range(j):
            C[i, j] = 0.0
    for j in range(nv):  # Ci = C⁻¹ (lower), column by column
        for i in range(nv):
            if i < j:
                Ci[i, j] = 0.0
                continue
            s = 1.0 if i == j else 0.0
            for k in range(j, i):
                s -= C[i, k] * Ci[k, j]
            Ci[i, j] = s / C[i, i]
    if _series_operators(C, Ci, D, h, ops, S, U):
        return True
    for i in range(nv):  # S = C⁻¹ D C⁻ᵀ, symmetric positive semi-definite
        for j in range(i, nv):
            s = 0.0
            for k in range(j + 1):
                s += Ci[i, k] * D[k] * Ci[j, k]
            S[i, j] = s
            S[j, i] = s
    _jacobi_eigen(S, U, nv)
    for i in range(nv):
        lam[i] = max(S[i, i], 0.0)
    # X = C⁻ᵀ U into S, X⁻¹ = Uᵀ Cᵀ into Ci's place (C and U no longer needed after)
    for i in range(nv):
        for j in range(nv):
            s = 0.0
            for k in range(i, nv):
                s += Ci[k, i] * U[k, j]
            S[i, j] = s
    for i in range(nv):
        for j in range(nv):
            s = 0.0
            for k in range(j + 1):
                s += U[k, i] * C[j, k]
            Ci[i, j] = s
    tau = 0.5 * h
    for m in range(OPERATORS):
        for i in range(nv):
            for j in range(nv):
                ops[m, i, j] = 0.0
    for k in range(nv):
        phi_functions(-tau * lam[k], phi[0])
        phi_functions(-h * lam[k], phi[1])
        half, full = phi[0], phi[1]
        f1 = full[1] - 3.0 * full[2] + 4.0 * full[3]
        f2 = full[2] - 2.0 * full[3]
        f3 = 4.0 * full[3] - full[2]
        g1 = full[2] - 3.0 * full[3] + 4.0 * full[4]
        g2 = full[3] - 2.0 * full[4]
        g3 = 4.0 * full[4] - full[3]
        h2 = h * h
        weights = (
            lam[k],
            tau * half[1],
            tau * tau * half[2],
            h * f1,
            h * f2,
            h * f3,
            h2 * g1,
            h2 * g2,
            h2 * g3,
        )
        for m in range(OPERATORS):
            w = weights[m]
            for i in range(nv):
                xw = S[i, k] * w
                for j in range(nv):
                    ops[m, i, j] += xw * Ci[k, j]
    return True


@compiled
def _series_operators(C, Ci, D, h, ops, L, P):
    """The operators as power series of L = M₀⁻¹ D, if ‖h L‖_∞ < 1/16 (else False).

    Ci = C⁻¹ is read; C, L and P are overwritten (scratch).
    """
    nv = D.size
    norm = 0.0
    for i in range(nv):  # L = C⁻ᵀ C⁻¹ D
        row = 0.0
        for j in range(nv):
            s = 0.0
            for k in range(max(i, j), nv):
                s += Ci[k, i] * Ci[k, j]
            L[i, j] = s * D[j]
            row += abs(L[i, j])
        norm = max(norm, row)
    if not h * norm < _OPERATOR_SERIES_BELOW:
        return False
    tau = 0.5 * h
    for i in range(nv):
        for j in range(nv):
            ops[0, i, j] = L[i, j]
            P[i, j] = 1.0 if i == j else 0.0  # L⁰
            for m in range(1, OPERATORS):
                ops[m, i, j] = 0.0
    # the terms that matter: ‖hL‖^J / J! below 1e-18 ‖hL‖ (h² g₃ starts at ‖hL‖)
    terms, bound, stop = 1, h * norm, _OPERATOR_SERIES_TOLERANCE * h * norm
    while terms < _OPERATOR_TERMS and bound >= stop:
        terms += 1
        bound *= h * norm / terms
    factorial = 1.0  # j!
    for j in range(terms):
        half, full = (-tau) ** j, (-h) ** j
        f3, f4 = (
            factorial * (j + 1) * (j + 2) * (j + 3),
            factorial * (j + 1) * (j + 2) * (j + 3) * (j + 4),
        )
        weights = (
            0.0,
            tau * half / (factorial * (j + 1)),
            tau * tau * half / (factorial * (j + 1) * (j + 2)),
            h * full * (j + 1) * (j + 1) / f3,
            h * full * (j + 1) / f3,
            h * full * (1 - j) / f3,
            h * h * full * (j + 2) * (j + 2) / f4,
            h * h * full * (j + 2) / f4,
            h * h * full * -j / f4,
        )
        for m in range(1, OPERATORS):
            w = weights[m]
            for i in range(nv):
                for k in range(nv):
                    ops[m, i, k] += w * P[i, k]
        if j + 1 < terms:  # P ← P L, through C
            for i in range(nv):
                for k in range(nv):
                    s = 0.0
                    for r in range(nv):
                        s += P[i, r] * L[r, k]
                    C[i, k] = s
            for i in range(nv):
                for k in range(nv):
                    P[i, k] = C[i, k]
        factorial *= j + 1
    return True


@compiled
def _times(A, x, i):
    """Row i of A x."""
    s = 0.0
    for j in range(x.size):
        s += A[i, j] * x[j]
    return s


@compiled
def etd_stage(q, v, a, stage, tau, ops, E):
    """Keep stage ``stage`` (0, 1, 2) of the exponential scheme and set E[0:2] to the next point.

    a is the acceleration at the current stage point E[0:2] (at (q, v) for stage 0).
    The next point's torque τ_s goes into the torque row.
    """
    nv = q.size
    d = E[7]
    if stage == 0:
        for i in range(nv):
            E[2, i] = a[i]
    else:
        for i in range(nv):
            d[i] = E[1, i] - v[i]
        for i in range(nv):
            E[2 + stage, i] = a[i] + _times(ops[0], d, i)
    if stage < 2:
        g = E[2 + stage]
        for i in range(nv):
            E[0, i] = q[i] + tau * v[i] + _times(ops[2], g, i)
            E[1, i] = v[i] + _times(ops[1], g, i)
        if stage == 0:
            for i in range(nv):
                E[5, i] = E[0, i]
                E[6, i] = E[1, i]
        _stage_torque(E[1], E)
        return
    for i in range(nv):  # stage c from (q_a, v_a): w = 2 ã_b − ã_y − L (v_a − v)
        d[i] = E[6, i] - v[i]
    for i in range(nv):
        E[0, i] = 2.0 * E[4, i] - E[2, i] - _times(ops[0], d, i)  # w, kept in E[0]
    for i in range(nv):
        E[1, i] = E[6, i] + _times(ops[1], E[0], i)
    for i in range(nv):
        d[i] = E[5, i] + tau * E[6, i] + _times(ops[2], E[0], i)
    for i in range(nv):
        E[0, i] = d[i]
    _stage_torque(E[1], E)


@compiled
def etd_finish(q, v, a, h, ops, E):
    """The exponential RK4 update of (q, v) in place, a being the last stage's acceleration.

    Sets the torque row to τ_s at the new (q, v) (the next step's first stage).

    Returns:
        Whether every entry of the new q and v is finite.
    """
    nv = q.size
    d = E[7]
    for i in range(nv):
        d[i] = E[1, i] - v[i]
    for i in range(nv):  # ã_c into E[0]; the point (q_c, v_c) is no longer needed
        E[0, i] = a[i] + _times(ops[0], d, i)
    for i in range(nv):  # ã_a + ã_b into E[3]
        E[3, i] += E[4, i]
    for i in range(nv):
        dq = _times(ops[6], E[2], i) + 2.0 * _times(ops[7], E[3], i) + _times(ops[8], E[0], i)
        dv = _times(ops[3], E[2], i) + 2.0 * _times(ops[4], E[3], i) + _times(ops[5], E[0], i)
        q[i] += h * v[i] + dq
        d[i] = dv
    for i in range(nv):
        v[i] += d[i]
    _stage_torque(v, E)
    return _all_finite(q) and _all_finite(v)
