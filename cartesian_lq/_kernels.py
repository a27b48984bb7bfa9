r"""Compiled (numba) kernels of the controller's per-step linear algebra: the fast path.

:class:`cartesian_lq.CartesianLQController` with ``implementation="fast"`` (the default)
runs Pinocchio, then one call of :func:`servo_step`, which does everything the plain
numpy reference (``implementation="reference"``) does in :mod:`cartesian_lq.lq`,
:mod:`cartesian_lq.state_space` and :mod:`cartesian_lq.coordinates`: coordinates and
J_A, the error, Φ, Γ, Qbar, s, c, the warm passes or the preview sweep, the stationary
costate, the control, the feedback linearisation and the saturation. The tests check
that both give the same torques step by step (``tests/test_fast_path.py``).

Structure exploited (the reference builds the dense matrices):

* Φ = [[I, J dt], [0, I]] is never formed.
* Input change u' = B u with B = (M + J_a)⁻¹ B_a dt, invertible: the LQ problem in u'
  has Γ' = Γ B⁻¹ = [[G1], [I]] (G1 = 0 for Euler, J dt/2 for the zero-order hold) and
  P' = B⁻ᵀ P B⁻¹ = (M + J_a) diag(P / b²) (M + J_a) / dt². The Riccati matrix R, the
  costate h and the optimal input are unchanged (u = B⁻¹ u'), so no inverse of M is
  needed and S' = P' + Γ'ᵀ R Γ' costs a matrix addition (Euler).
* Each pass (eq. 12-14) is written as R ← Qbar + ΦᵀRΦ − XᵀX with X = C⁻¹ Γ'ᵀRΦ,
  S' = C Cᵀ (Cholesky), symmetrised: the same R as Qbar + ΦᵀR(Φ − Γ'K).
* The stationary costate (I − A_clᵀ) h = A_clᵀ R c + s is solved blockwise for the
  Euler model with dim(x1A) = nv (two LU solves of size nv), densely otherwise.

Everything is plain loops, compiled with ``cache=True`` (later processes load the
machine code from ``__pycache__``) and ``fastmath=False`` (IEEE arithmetic, no
reassociation), and calls no BLAS: the servo path is single-threaded whatever the
process's BLAS thread pool is.

The status bits returned by :func:`servo_step` are the constants below; for any of
the first three the caller redoes the step with the reference implementation, so that
errors and fallbacks are exactly the reference's.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

NON_FINITE = 1
"""An input (q, v, reference) holds NaN or infinity."""
CHART_SINGULAR = 2
"""An Euler-angle map is exactly singular (its inverse does not exist)."""
NOT_POSITIVE_DEFINITE = 4
"""A Cholesky factorisation of S met a non-positive pivot."""
COSTATE_SINGULAR = 8
"""The stationary costate system is exactly singular; h is the passes' h."""

# Integer configuration (cfg_i) layout.
I_M, I_P, I_NV, I_KIND, I_ZOH, I_MOVING, I_STATIONARY, I_ITERATIONS, I_PREVIEW = range(9)
I_COMPONENTS = 9  # 3 slots: task components for "position"/"planar"
I_EXTRA = 12  # 4 ints per extra row: kind (0 relative position, 1 joint), a, b, axis
KIND_POSE, KIND_POSITION, KIND_PLANAR = 0, 1, 2
EXTRA_RELATIVE, EXTRA_JOINT = 0, 1

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_SINGULAR_TOLERANCE = 1e-12  # charts._SINGULAR_TOLERANCE


def float_layout(m: int, p: int, nv: int) -> dict[str, tuple[int, int]]:
    """Offsets (start, stop) of the named blocks of the float configuration cfg_f."""
    sizes = (
        ("dt", 1),
        ("x1_weight", m),
        ("Q22", p),
        ("W", nv),
        ("P", nv),
        ("gain", nv),
        ("friction", nv),
        ("limit", nv),
        ("rotor", nv),
        ("extra_reference", m - p),
        ("rotation_world_to_base", 9),
        ("base_translation", 3),
    )
    layout, start = {}, 0
    for name, size in sizes:
        layout[name] = (start, start + size)
        start += size
    return layout


# --------------------------------------------------------------------------- charts


@njit(cache=True)
def _wrap(angle):
    """charts.wrap_angle for one finite angle."""
    if angle > -_PI and angle <= _PI:
        return angle
    shifted = _PI - ((_PI - angle) % _TWO_PI)
    if shifted <= -_PI:
        shifted += _TWO_PI
    return shifted


@njit(cache=True)
def _angles(R, chart, out):
    """charts.angles_from_rotation: chart 0 Z-Y-Z [phi, theta, psi], 1 [roll, pitch, yaw]."""
    if chart == 0:
        sin_theta = math.hypot(R[0, 2], R[1, 2])
        theta = math.atan2(sin_theta, R[2, 2])
        ct, st = math.cos(theta), math.sin(theta)
        if sin_theta < _SINGULAR_TOLERANCE:
            # residual = R Ry(theta)^T = Rz(phi)
            r10 = R[1, 0] * ct + R[1, 2] * st
            r00 = R[0, 0] * ct + R[0, 2] * st
            out[0] = _wrap(math.atan2(r10, r00))
            out[1] = theta
            out[2] = 0.0
            return
        phi = math.atan2(R[1, 2], R[0, 2])
        cf, sf = math.cos(phi), math.sin(phi)
        # residual = (Rz(phi) Ry(theta))^T R = Rz(psi); A = Rz Ry columns 0 and 1
        r10 = -sf * R[0, 0] + cf * R[1, 0]
        r00 = cf * ct * R[0, 0] + sf * ct * R[1, 0] - st * R[2, 0]
        out[0] = _wrap(phi)
        out[1] = theta
        out[2] = _wrap(math.atan2(r10, r00))
        return
    cos_pitch = math.hypot(R[0, 0], R[1, 0])
    pitch = math.atan2(-R[2, 0], cos_pitch)
    cp, sp = math.cos(pitch), math.sin(pitch)
    if cos_pitch < _SINGULAR_TOLERANCE:
        r10 = R[1, 0] * cp + R[1, 2] * sp
        r00 = R[0, 0] * cp + R[0, 2] * sp
        out[0] = 0.0
        out[1] = pitch
        out[2] = _wrap(math.atan2(r10, r00))
        return
    yaw = math.atan2(R[1, 0], R[0, 0])
    cy, sy = math.cos(yaw), math.sin(yaw)
    # residual = (Rz(yaw) Ry(pitch))^T R = Rx(roll); entries (2, 1) and (1, 1)
    r21 = cy * sp * R[0, 1] + sy * sp * R[1, 1] + cp * R[2, 1]
    r11 = -sy * R[0, 1] + cy * R[1, 1]
    out[0] = _wrap(math.atan2(r21, r11))
    out[1] = pitch
    out[2] = _wrap(yaw)


@njit(cache=True)
def _inverse_rate_map(angles, chart, E):
    """charts.inverse_angular_velocity_matrix into E (3, 3); False at the singularity."""
    if chart == 0:
        cf, sf = math.cos(angles[0]), math.sin(angles[0])
        ct, st = math.cos(angles[1]), math.sin(angles[1])
        if st == 0.0:
            return False
        E[0, 0] = -cf * ct / st
        E[0, 1] = -sf * ct / st
        E[0, 2] = 1.0
        E[1, 0] = -sf
        E[1, 1] = cf
        E[1, 2] = 0.0
        E[2, 0] = cf / st
        E[2, 1] = sf / st
        E[2, 2] = 0.0
        return True
    cp, sp = math.cos(angles[1]), math.sin(angles[1])
    cy, sy = math.cos(angles[2]), math.sin(angles[2])
    if cp == 0.0:
        return False
    E[0, 0] = cy / cp
    E[0, 1] = sy / cp
    E[0, 2] = 0.0
    E[1, 0] = -sy
    E[1, 1] = cy
    E[1, 2] = 0.0
    E[2, 0] = cy * sp / cp
    E[2, 1] = sy * sp / cp
    E[2, 2] = 1.0
    return True


# ------------------------------------------------------------------- dense helpers


@njit(cache=True)
def _cholesky(S, C):
    """Lower Cholesky factor C of S (only the lower triangle of S is read); False if not PD."""
    n = S.shape[0]
    for j in range(n):
        d = S[j, j]
        for k in range(j):
            d -= C[j, k] * C[j, k]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        C[j, j] = d
        for i in range(j + 1, n):
            t = S[i, j]
            for k in range(j):
                t -= C[i, k] * C[j, k]
            C[i, j] = t / d
        for i in range(j):
            C[i, j] = 0.0
    return True


@njit(cache=True)
def _forward(C, B, X):
    """X = C⁻¹ B for lower triangular C (n, n) and B (n, r), row by row."""
    n, r = B.shape
    for i in range(n):
        for j in range(r):
            X[i, j] = B[i, j]
        for k in range(i):
            c = C[i, k]
            for j in range(r):
                X[i, j] -= c * X[k, j]
        d = 1.0 / C[i, i]
        for j in range(r):
            X[i, j] *= d
    return X


@njit(cache=True)
def _backward(C, B, X):
    """X = C⁻ᵀ B for lower triangular C (n, n) and B (n, r)."""
    n, r = B.shape
    for i in range(n - 1, -1, -1):
        for j in range(r):
            X[i, j] = B[i, j]
        for k in range(i + 1, n):
            c = C[k, i]
            for j in range(r):
                X[i, j] -= c * X[k, j]
        d = 1.0 / C[i, i]
        for j in range(r):
            X[i, j] *= d
    return X


@njit(cache=True)
def _forward_vector(C, b, x):
    n = b.shape[0]
    for i in range(n):
        t = b[i]
        for k in range(i):
            t -= C[i, k] * x[k]
        x[i] = t / C[i, i]


@njit(cache=True)
def _backward_vector(C, b, x):
    n = b.shape[0]
    for i in range(n - 1, -1, -1):
        t = b[i]
        for k in range(i + 1, n):
            t -= C[k, i] * x[k]
        x[i] = t / C[i, i]


@njit(cache=True)
def _lu_solve(A, b, x):
    """Solve A x = b by LU with partial pivoting (A, b overwritten); False if exactly singular."""
    n = A.shape[0]
    for j in range(n):
        pivot = j
        big = abs(A[j, j])
        for i in range(j + 1, n):
            if abs(A[i, j]) > big:
                big = abs(A[i, j])
                pivot = i
        if big == 0.0:
            return False
        if pivot != j:
            for k in range(n):
                t = A[j, k]
                A[j, k] = A[pivot, k]
                A[pivot, k] = t
            t = b[j]
            b[j] = b[pivot]
            b[pivot] = t
        d = 1.0 / A[j, j]
        for i in range(j + 1, n):
            f = A[i, j] * d
            if f != 0.0:
                for k in range(j + 1, n):
                    A[i, k] -= f * A[j, k]
                b[i] -= f * b[j]
    for i in range(n - 1, -1, -1):
        t = b[i]
        for k in range(i + 1, n):
            t -= A[i, k] * x[k]
        x[i] = t / A[i, i]
    return True


# ----------------------------------------------------------------------- Riccati


@njit(cache=True)
def _factor(R, Jd, G1, zoh, Pp, AV, L, S, C, X):
    """S' = P' + Γ'ᵀRΓ', its Cholesky factor C, AV = R[:, m:] + R[:, :m] Jd and X = C⁻¹Γ'ᵀRΦ.

    Γ'ᵀRΦ = L = [R21 + G1ᵀR11, AV[m:] + G1ᵀ AV[:m]] (Φ = [[I, Jd], [0, I]]).
    """
    m, nv = Jd.shape
    nx = m + nv
    # AV = (R Φ)[:, m:] = R[:, :m] Jd + R[:, m:]
    for i in range(nx):
        for j in range(nv):
            AV[i, j] = R[i, m + j]
        for k in range(m):
            r = R[i, k]
            if r != 0.0:
                for j in range(nv):
                    AV[i, j] += r * Jd[k, j]
    for i in range(nv):
        for j in range(m):
            L[i, j] = R[m + i, j]
        for j in range(nv):
            L[i, m + j] = AV[m + i, j]
        for j in range(nv):
            S[i, j] = Pp[i, j] + R[m + i, m + j]
    if zoh:
        # L += G1ᵀ [R11, AV[:m]];  S += G1ᵀ R12 + R21 G1 + G1ᵀ R11 G1
        for k in range(m):
            for i in range(nv):
                g = G1[k, i]
                for j in range(m):
                    L[i, j] += g * R[k, j]
                for j in range(nv):
                    L[i, m + j] += g * AV[k, j]
        # RG = R[:, m:] + R[:, :m] G1 (top m rows): T[k, j] = R[k, m+j] + sum_l R[k, l] G1[l, j]
        for k in range(m):
            for j in range(nv):
                t = R[k, m + j]
                for ll in range(m):
                    t += R[k, ll] * G1[ll, j]
                # S[i, j] += G1[k, i] * T[k, j]  and  (R21 G1)[i, j] = sum_k R[m+i, k] G1[k, j]
                for i in range(nv):
                    S[i, j] += G1[k, i] * t + R[m + i, k] * G1[k, j]
    if not _cholesky(S, C):
        return False
    _forward(C, L, X)
    return True


@njit(cache=True)
def _riccati_pass(R, h, Jd, G1, zoh, Pp, Qd, Qv, s, c, has_c, R_new, h_new, work):
    """One pass of eqs. (12)-(14) from (R, h) into (R_new, h_new); False if S' is not PD."""
    AV, L, S, C, X, w, g, y = work
    m, nv = Jd.shape
    nx = m + nv
    if not _factor(R, Jd, G1, zoh, Pp, AV, L, S, C, X):
        return False
    # costate (14): w = h' + R' c;  h = Φᵀw − Kᵀ Γ'ᵀ w + s with Kᵀ v = Xᵀ C⁻¹ v
    for i in range(nx):
        w[i] = h[i]
    if has_c:
        for i in range(nx):
            t = 0.0
            for k in range(nx):
                t += R[i, k] * c[k]
            w[i] += t
    for i in range(nv):
        t = w[m + i]
        if zoh:
            for k in range(m):
                t += G1[k, i] * w[k]
        g[i] = t
    _forward_vector(C, g, y)
    for i in range(m):
        h_new[i] = w[i] + s[i]
    for j in range(nv):
        t = w[m + j] + s[m + j]
        for k in range(m):
            t += Jd[k, j] * w[k]
        h_new[m + j] = t
    for k in range(nv):
        yk = y[k]
        for i in range(nx):
            h_new[i] -= X[k, i] * yk
    # R (13) = Qbar + ΦᵀRΦ − XᵀX; ΦᵀRΦ = [[R11, AV[:m]], [AV[:m]ᵀ, Jdᵀ AV[:m] + AV[m:]]]
    for i in range(nx):
        for j in range(i, nx):
            R_new[i, j] = 0.0
    for k in range(nv):
        for i in range(nx):
            xi = X[k, i]
            if xi != 0.0:
                for j in range(i, nx):
                    R_new[i, j] -= xi * X[k, j]
    for i in range(m):
        for j in range(i, m):
            R_new[i, j] += R[i, j]
        R_new[i, i] += Qd[i]
        for j in range(nv):
            R_new[i, m + j] += AV[i, j]
    # Y22 = Jdᵀ AV[:m] + AV[m:], symmetrised with Qv into the upper triangle
    for i in range(nv):
        for j in range(nv):
            S[i, j] = AV[m + i, j]
    for k in range(m):
        for i in range(nv):
            a = Jd[k, i]
            if a != 0.0:
                for j in range(nv):
                    S[i, j] += a * AV[k, j]
    for i in range(nv):
        for j in range(i, nv):
            R_new[m + i, m + j] += 0.5 * (S[i, j] + S[j, i]) + Qv[i, j]
    for i in range(nx):
        for j in range(i + 1, nx):
            R_new[j, i] = R_new[i, j]
    return True


@njit(cache=True)
def _stationary_costate(R, Jd, G1, zoh, Pp, s, c, has_c, h, work, K, A):
    """Solve (I − A_clᵀ) h = A_clᵀ R c + s (eq. 14 at its fixed point); False if singular."""
    AV, L, S, C, X, w, g, _y = work
    m, nv = Jd.shape
    nx = m + nv
    if not _factor(R, Jd, G1, zoh, Pp, AV, L, S, C, X):
        return False
    _backward(C, X, K)  # K = S'⁻¹ Γ'ᵀ R Φ
    # b = A_clᵀ (R c) + s = Φᵀw − Kᵀ Γ'ᵀ w + s with w = R c
    b = np.empty(nx)
    for i in range(nx):
        w[i] = 0.0
    if has_c:
        for i in range(nx):
            t = 0.0
            for k in range(nx):
                t += R[i, k] * c[k]
            w[i] = t
    for i in range(nv):
        t = w[m + i]
        if zoh:
            for k in range(m):
                t += G1[k, i] * w[k]
        g[i] = t
    for i in range(m):
        b[i] = w[i] + s[i]
    for j in range(nv):
        t = w[m + j] + s[m + j]
        for k in range(m):
            t += Jd[k, j] * w[k]
        b[m + j] = t
    for k in range(nv):
        for i in range(nx):
            b[i] -= K[k, i] * g[k]
    if not zoh and m == nv:
        # I − A_clᵀ = [[0, K1ᵀ], [−Jdᵀ, K2ᵀ]]: K1ᵀ h2 = b1, then Jdᵀ h1 = K2ᵀ h2 − b2
        A1 = np.empty((nv, nv))
        rhs = np.empty(nv)
        h2 = np.empty(nv)
        for i in range(nv):
            for j in range(nv):
                A1[i, j] = K[j, i]
            rhs[i] = b[i]
        if not _lu_solve(A1, rhs, h2):
            return False
        for i in range(nv):
            t = -b[m + i]
            for k in range(nv):
                t += K[k, m + i] * h2[k]
            rhs[i] = t
            for j in range(m):
                A1[i, j] = Jd[j, i]
        h1 = np.empty(m)
        if not _lu_solve(A1, rhs, h1):
            return False
        for i in range(m):
            h[i] = h1[i]
        for i in range(nv):
            h[m + i] = h2[i]
        return True
    # dense: A = I − A_clᵀ with A_cl = Φ − Γ'K, Γ'K = [G1 K; K]
    for i in range(nx):
        for j in range(nx):
            A[i, j] = 0.0
    for j in range(m):  # (I − Φ)ᵀ = [[0, 0], [−Jdᵀ, 0]]
        for i in range(nv):
            A[m + i, j] = -Jd[j, i]
    for r in range(nv):  # (Γ'K)ᵀ[i, r-th velocity row] = K[r, i]
        for i in range(nx):
            A[i, m + r] += K[r, i]
    if zoh:
        for r in range(m):
            for i in range(nx):
                t = 0.0
                for k in range(nv):
                    t += G1[r, k] * K[k, i]
                A[i, r] += t
    return _lu_solve(A, b, h)


# ---------------------------------------------------------------------- the step


@njit(cache=True)
def _all_finite(a):
    for x in a.ravel():
        if not math.isfinite(x):
            return False
    return True


@njit(cache=True)
def servo_step(
    H,
    J_frame,
    H_extra,
    J_extra,
    q,
    v,
    M,
    nle,
    ref_position,
    ref_rotation,
    ref_velocity,
    chart,
    R0,
    h0,
    R_out,
    h_out,
    J_out,
    out,
    cfg_i,
    cfg_f,
):
    """One control step after Pinocchio; returns the status bits (0: all as asked).

    Args:
        H: world placement of the tracked frame, (4, 4).
        J_frame: its LOCAL_WORLD_ALIGNED Jacobian, (6, nv).
        H_extra: world placements of the frames of relative-position extras, (k, 4, 4).
        J_extra: their Jacobians, (k, 6, nv).
        q: configuration, (nv,) [rad].
        v: joint velocity, (nv,) [rad/s].
        M: mass matrix (upper triangle read), (nv, nv).
        nle: n + g, (nv,) [N m].
        ref_position: reference positions, (K, p_lin); K = 1 (warm) or N + 1 (preview).
        ref_rotation: reference rotations, (K, 3, 3) (pose tasks; else unused).
        ref_velocity: reference velocities, (K, p).
        chart: 0 Z-Y-Z, 1 roll-pitch-yaw.
        R0: warm start of R, (nx, nx) (warm mode).
        h0: warm start of h, (nx,).
        R_out: the new R, (nx, nx).
        h_out: the new h, (nx,).
        J_out: J_A, (m, nv).
        out: [u_a saturated (nv), u (nv), error (m), saturated flags (nv)].
        cfg_i: integer configuration (the ``I_*`` offsets).
        cfg_f: float configuration (see :func:`float_layout`).
    """
    m, p, nv = cfg_i[I_M], cfg_i[I_P], cfg_i[I_NV]
    kind = cfg_i[I_KIND]
    zoh = cfg_i[I_ZOH] != 0
    moving = cfg_i[I_MOVING] != 0
    preview = cfg_i[I_PREVIEW] != 0
    nx = m + nv
    status = 0
    if not (
        _all_finite(q)
        and _all_finite(v)
        and _all_finite(ref_position)
        and _all_finite(ref_velocity)
        and (kind != KIND_POSE or _all_finite(ref_rotation))
    ):
        return NON_FINITE
    # ---- configuration
    o = 0
    dt = cfg_f[o]
    o += 1
    x1_weight = cfg_f[o : o + m]
    o += m
    Q22 = cfg_f[o : o + p]
    o += p
    W = cfg_f[o : o + nv]
    o += nv
    P = cfg_f[o : o + nv]
    o += nv
    gain = cfg_f[o : o + nv]
    o += nv
    friction = cfg_f[o : o + nv]
    o += nv
    limit = cfg_f[o : o + nv]
    o += nv
    rotor = cfg_f[o : o + nv]
    o += nv
    extra_reference = cfg_f[o : o + m - p]
    o += m - p
    Rb = cfg_f[o : o + 9].reshape((3, 3))  # world -> base rotation
    o += 9
    tb = cfg_f[o : o + 3]

    # ---- coordinates x1A and J_A (CoordinateMap.evaluate), error z
    J = J_out
    x1 = np.empty(m)
    position = np.empty(3)
    rotation = np.empty((3, 3))
    Jlin = np.zeros((3, nv))
    Jang = np.zeros((3, nv))
    for i in range(3):
        t = 0.0
        for k in range(3):
            t += Rb[i, k] * (H[k, 3] - tb[k])
        position[i] = t
        for j in range(3):
            t = 0.0
            for k in range(3):
                t += Rb[i, k] * H[k, j]
            rotation[i, j] = t
        for k in range(3):
            r = Rb[i, k]
            for j in range(nv):
                Jlin[i, j] += r * J_frame[k, j]
                Jang[i, j] += r * J_frame[3 + k, j]
    angles = np.empty(3)
    E = np.empty((3, 3))
    reference_angles = np.empty(3)
    if kind == KIND_POSE:
        _angles(rotation, chart, angles)
        if not _inverse_rate_map(angles, chart, E):
            return CHART_SINGULAR
        for i in range(3):
            x1[i] = position[i]
            x1[3 + i] = angles[i]
            for j in range(nv):
                J[i, j] = Jlin[i, j]
                t = 0.0
                for k in range(3):
                    t += E[i, k] * Jang[k, j]
                J[3 + i, j] = t
    else:
        for i in range(p):
            axis = cfg_i[I_COMPONENTS + i]
            x1[i] = position[axis]
            for j in range(nv):
                J[i, j] = Jlin[axis, j]
    for r in range(m - p):
        row = p + r
        base = I_EXTRA + 4 * r
        if cfg_i[base] == EXTRA_JOINT:
            index = cfg_i[base + 1]
            x1[row] = q[index]
            for j in range(nv):
                J[row, j] = 0.0
            J[row, index] = 1.0
        else:
            a, b, axis = cfg_i[base + 1], cfg_i[base + 2], cfg_i[base + 3]
            Ha = H if a < 0 else H_extra[a]
            Hb = H if b < 0 else H_extra[b]
            Ja = J_frame if a < 0 else J_extra[a]
            Jb = J_frame if b < 0 else J_extra[b]
            t = 0.0
            for k in range(3):
                t += Rb[axis, k] * (Ha[k, 3] - Hb[k, 3])
            x1[row] = t
            for j in range(nv):
                ta = 0.0
                tb_ = 0.0
                for k in range(3):
                    ta += Rb[axis, k] * Ja[k, j]
                    tb_ += Rb[axis, k] * Jb[k, j]
                J[row, j] = ta - tb_
    z = np.empty(nx)
    if kind == KIND_POSE:
        _angles(ref_rotation[0], chart, reference_angles)
        for i in range(3):
            z[i] = x1[i] - ref_position[0, i]
            z[3 + i] = _wrap(x1[3 + i] - reference_angles[i])
    else:
        for i in range(p):
            z[i] = x1[i] - ref_position[0, i]
    for r in range(m - p):
        z[p + r] = x1[p + r] - extra_reference[r]
    for j in range(nv):
        z[m + j] = v[j]

    # ---- reference velocities in chart coordinates, s and c of every sample
    samples = ref_velocity.shape[0]
    r2 = np.empty((samples, p))
    for k in range(samples):
        for i in range(p):
            r2[k, i] = ref_velocity[k, i]
        if kind == KIND_POSE:
            _angles(ref_rotation[k], chart, reference_angles)
            if not _inverse_rate_map(reference_angles, chart, E):
                return CHART_SINGULAR
            for i in range(3):
                t = 0.0
                for j in range(3):
                    t += E[i, j] * ref_velocity[k, 3 + j]
                r2[k, 3 + i] = t
    s_all = np.zeros((samples, nx))
    c_all = np.zeros((samples, nx))
    for k in range(samples):
        for i in range(p):
            weighted = -r2[k, i] * Q22[i]
            for j in range(nv):
                s_all[k, m + j] += weighted * J[i, j]
            if moving:
                c_all[k, i] = -dt * r2[k, i]

    # ---- model: Jd, G1, P' = M_a diag(P / b^2) M_a / dt^2, Qbar = diag(Qd) (+) Qv
    Jd = np.empty((m, nv))
    for i in range(m):
        for j in range(nv):
            Jd[i, j] = J[i, j] * dt
    G1 = np.empty((m, nv))
    if zoh:
        for i in range(m):
            for j in range(nv):
                G1[i, j] = 0.5 * Jd[i, j]
    Ma = np.empty((nv, nv))
    for i in range(nv):
        for j in range(i, nv):
            Ma[i, j] = M[i, j]
            Ma[j, i] = M[i, j]
        Ma[i, i] += rotor[i]
    Pp = np.zeros((nv, nv))
    scale = 1.0 / (dt * dt)
    for k in range(nv):
        d = P[k] / (gain[k] * gain[k]) * scale
        for i in range(nv):
            a = Ma[i, k] * d
            for j in range(nv):
                Pp[i, j] += a * Ma[k, j]
    for i in range(nv):  # exactly symmetric
        for j in range(i + 1, nv):
            Pp[j, i] = Pp[i, j]
    Qv = np.zeros((nv, nv))
    for k in range(p):
        for i in range(nv):
            a = J[k, i] * Q22[k]
            if a != 0.0:
                for j in range(nv):
                    Qv[i, j] += a * J[k, j]
    for i in range(nv):
        Qv[i, i] += W[i]

    # ---- Riccati: warm passes from (R0, h0), or the preview sweep from 0
    work = (
        np.empty((nx, nv)),
        np.empty((nv, nx)),
        np.empty((nv, nv)),
        np.empty((nv, nv)),
        np.empty((nv, nx)),
        np.empty(nx),
        np.empty(nv),
        np.empty(nv),
    )
    R_a = np.empty((nx, nx))
    h_a = np.empty(nx)
    if preview:
        for i in range(nx):
            h_out[i] = 0.0
            for j in range(nx):
                R_out[i, j] = 0.0
        passes = samples - 1
        first = samples - 1
    else:
        for i in range(nx):
            h_out[i] = h0[i]
            for j in range(nx):
                R_out[i, j] = R0[i, j]
        passes = cfg_i[I_ITERATIONS]
        first = 0
    for n in range(passes):
        k = first - n if preview else 0
        if not _riccati_pass(
            R_out, h_out, Jd, G1, zoh, Pp, x1_weight, Qv, s_all[k], c_all[k], moving, R_a, h_a, work
        ):
            return NOT_POSITIVE_DEFINITE
        R_out[:, :] = R_a
        h_out[:] = h_a
    if not preview and cfg_i[I_STATIONARY] != 0:
        K = np.empty((nv, nx))
        if not _stationary_costate(
            R_out, Jd, G1, zoh, Pp, s_all[0], c_all[0], moving, h_a, work, K, R_a
        ):
            status |= COSTATE_SINGULAR
        else:
            h_out[:] = h_a

    # ---- control (11): u' = −S'⁻¹ Γ'ᵀ (R (Φ z + c) + h), u = B⁻¹ u'
    AV, L, S, C, X, w, g, y = work
    if not _factor(R_out, Jd, G1, zoh, Pp, AV, L, S, C, X):
        return NOT_POSITIVE_DEFINITE
    Phiz = np.empty(nx)
    for i in range(m):
        t = z[i] + c_all[0, i]
        for j in range(nv):
            t += Jd[i, j] * z[m + j]
        Phiz[i] = t
    for j in range(nv):
        Phiz[m + j] = z[m + j] + c_all[0, m + j]
    for i in range(nx):
        t = h_out[i]
        for k in range(nx):
            t += R_out[i, k] * Phiz[k]
        w[i] = t
    for i in range(nv):
        t = w[m + i]
        if zoh:
            for k in range(m):
                t += G1[k, i] * w[k]
        g[i] = t
    _forward_vector(C, g, y)
    _backward_vector(C, y, g)  # g = S'⁻¹ Γ'ᵀ w
    # u = −B⁻¹ g, B⁻¹ = diag(1/b) M_a / dt; u_a = (n + g + (V + C_a) v) / b + u (eq. 5)
    for i in range(nv):
        t = 0.0
        for j in range(nv):
            t += Ma[i, j] * g[j]
        u = -t / (dt * gain[i])
        command = (nle[i] + friction[i] * v[i]) / gain[i] + u
        clipped = min(max(command, -limit[i]), limit[i])
        out[i] = clipped
        out[nv + i] = u
        out[2 * nv + m + i] = 1.0 if clipped != command else 0.0
    for i in range(m):
        out[2 * nv + i] = z[i]
    return status
