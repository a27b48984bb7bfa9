r"""Compiled Riccati passes of the servo kernel (eqs. 12-14) in the input u' = B u.

Φ = [[I, Jd], [0, I]] is never formed and Γ' = Γ B⁻¹ = [[G1], [I]] (G1 = 0 for Euler,
J dt/2 or Jd g under friction for the zero-order hold); S' = P' + Γ'ᵀ R Γ' = C Cᵀ. Each
pass is R ← Qbar + ΦᵀRΦ − XᵀX with X = C⁻¹ Γ'ᵀRΦ, symmetrised (the same R as
Qbar + ΦᵀR(Φ − Γ'K)), and h ← (Φ − Γ'K)ᵀ(h + R c) + s. ``work`` is the tuple
(AV, L, S, C, X, Y, T) of scratch blocks and ``vectors`` (w, g, y, b, h2, zero)
(:mod:`cartesian_lq._compiled.layout`).
"""

from __future__ import annotations

from .dense import (
    backward,
    cholesky,
    compiled,
    forward_in_place,
    forward_vector,
    gemm,
    gemm_t,
    lu_solve_many,
    vecmat,
)
from .views import view


@compiled
def factor(R, Jd, G1, zoh, Pp, work):
    """Fill S' = P' + Γ'ᵀRΓ' and its Cholesky factor C (``work`` S, C, T); False if not PD.

    One compiled function (a call, not inlined: the pass and the control's final factor
    share one copy of its machine code).
    """
    S, C, T = work[2], work[3], work[6]
    m, nv = Jd.shape
    for i in range(nv):
        sr = S[i]
        pr = Pp[i]
        r2 = R[m + i, m:]
        for j in range(nv):
            sr[j] = pr[j] + r2[j]
    if zoh:
        # S += G1ᵀ (R12 + R11 G1) + R21 G1
        for k in range(m):
            for j in range(nv):
                T[k, j] = R[k, m + j]
        gemm(T, 0, R, 0, 0, G1, 0, m, m, nv, 1.0)
        gemm_t(S, G1, 0, 0, T, 0, nv, m, nv, 1.0, False)
        # R21 as the rows m.. of R (a view): every gemm call passes literal row
        # offsets, so gemm is compiled once (a row offset m made a second one)
        nx = m + nv
        gemm(S, 0, view(R, m * nx, (nv, nx)), 0, 0, G1, 0, nv, m, nv, 1.0)
    return cholesky(S, C)


@compiled
def gain_rows(R, Jd, G1, zoh, work):
    """Fill AV and X = C⁻¹Γ'ᵀRΦ (``work`` AV, X, Y; C from :func:`factor` of the same R).

    AV = (RΦ)[:, m:] = R[:, :m] Jd + R[:, m:] and L = Γ'ᵀRΦ = [R21 + G1ᵀR11, AV[m:] +
    G1ᵀAV[:m]] (Φ = [[I, Jd], [0, I]], Γ' = [[G1], [I]]), built in X and solved there
    (the L block of ``work`` is not used). Needs no more than R and C: S' does not use
    AV or L, so the order of the two calls does not change a bit of either.
    """
    AV, C, X, Y = work[0], work[3], work[4], work[5]
    m, nv = Jd.shape
    nx = m + nv
    for i in range(nx):
        av = AV[i]
        r2 = R[i, m:]
        for j in range(nv):
            av[j] = r2[j]
    gemm(AV, 0, R, 0, 0, Jd, 0, nx, m, nv, 1.0)
    # L is built in X, then solved in place
    for i in range(nv):
        x = X[i]
        x2 = X[i, m:]
        r = R[m + i]
        av = AV[m + i]
        for j in range(m):
            x[j] = r[j]
        for j in range(nv):
            x2[j] = av[j]
    if zoh:
        gemm_t(X, G1, 0, 0, R, 0, nv, m, m, 1.0, False)
        Y[:, :] = 0.0
        gemm_t(Y, G1, 0, 0, AV, 0, nv, m, nv, 1.0, False)
        for i in range(nv):
            for j in range(nv):
                X[i, m + j] += Y[i, j]
    forward_in_place(C, X)


@compiled(inline="always")  # numba IR inlining: no call, no copies
def costate_rhs(R, Jd, G1, zoh, h, c, has_c, s, X_or_K, solve_C, work, w, g, y, out):
    """Set out = Φᵀw − Kᵀ Γ'ᵀ w + s with w = h + R c (the right side of eq. 14).

    Kᵀv is Xᵀ C⁻¹ v (solve_C, X = C⁻¹ Γ'ᵀRΦ) or Kᵀ v (K given).
    """
    m, nv = Jd.shape
    nx = m + nv
    # x2 blocks as views from column 0: an offset index (out[m + j]) costs a
    # negative-index test per entry and stops LLVM vectorising the loop
    w2, s2, out2 = w[m:], s[m:], out[m:]
    for i in range(nx):
        w[i] = h[i]
    if has_c:
        vecmat(w, c, R, m, nx)  # w = h + R c: c = [c1, 0] (the linear terms), R symmetric
    for i in range(nv):
        g[i] = w2[i]
    if zoh:
        for k in range(m):
            a = w[k]
            gk = G1[k]
            for i in range(nv):
                g[i] += gk[i] * a
    if solve_C:
        forward_vector(work[3], g, y)
    else:
        for i in range(nv):
            y[i] = g[i]
    for i in range(m):
        out[i] = w[i] + s[i]
    for j in range(nv):
        out2[j] = w2[j] + s2[j]
    vecmat(out2, w, Jd, m, nv)  # += Jdᵀ w1
    for k in range(nv):
        y[k] = -y[k]
    vecmat(out, y, X_or_K, nv, nx)  # −= (X or K)ᵀ y


@compiled  # called: one copy for the warm passes and the sweep
def riccati_pass(R, h, Jd, Pp, Qd, Qv, G1, zoh, s, c, has_c, R_new, h_new, work, vectors):
    """One pass of eqs. (12)-(14) from (R, h) into (R_new, h_new); False if S' is not PD.

    R (13) = Qbar + ΦᵀRΦ − XᵀX, symmetrised, with ΦᵀRΦ = [[R11, AV[:m]], [AV[:m]ᵀ,
    Jdᵀ AV[:m] + AV[m:]]]; h (14) = (Φ − Γ'K)ᵀ(h' + R'c) + s.
    """
    m, nv = Jd.shape
    nx = m + nv
    AV, X, Y = work[0], work[4], work[5]
    if not factor(R, Jd, G1, zoh, Pp, work):
        return False
    gain_rows(R, Jd, G1, zoh, work)
    w, g, y = vectors[0], vectors[1], vectors[2]
    costate_rhs(R, Jd, G1, zoh, h, c, has_c, s, X, True, work, w, g, y, h_new)
    # Qbar + ΦᵀRΦ first, exactly symmetric (R11 is, the AV blocks are mirrored, the
    # R22 block is symmetrised; Qv was symmetrised by the caller), then −XᵀX into it.
    for i in range(m):
        rn = R_new[i]
        rn2 = R_new[i, m:]
        r = R[i]
        av = AV[i]
        for j in range(m):
            rn[j] = r[j]
        rn[i] += Qd[i]
        for j in range(nv):
            rn2[j] = av[j]
    for i in range(nv):
        yr = Y[i]
        av = AV[m + i]
        for j in range(nv):
            yr[j] = av[j]
    gemm_t(Y, Jd, 0, 0, AV, 0, nv, m, nv, 1.0, False)
    for i in range(nv):
        rn = R_new[m + i]
        rn2 = R_new[m + i, m:]
        yr = Y[i]
        q = Qv[i]
        for j in range(m):
            rn[j] = AV[j, i]
        for j in range(nv):
            rn2[j] = 0.5 * (yr[j] + Y[j, i]) + q[j]
    # each entry of −XᵀX and its mirror are the same products summed in the same
    # order, so the sum stays exactly symmetric (full rows vectorise better).
    gemm_t(R_new, X, 0, 0, X, 0, nx, nv, nx, -1.0, False)
    return True


@compiled
def stationary_costate(R, Jd, G1, zoh, s, c, has_c, h, work, vectors, K, A):
    """Solve (I − A_clᵀ) h = A_clᵀ R c + s (eq. 14 at its fixed point); False if singular.

    ``work`` must hold the factorisation of R and X (:func:`factor`, :func:`gain_rows`).
    """
    m, nv = Jd.shape
    nx = m + nv
    C, X = work[3], work[4]
    w, g, y, b, h2 = vectors[0], vectors[1], vectors[2], vectors[3], vectors[4]
    backward(C, X, K)  # K = S'⁻¹ Γ'ᵀ R Φ
    zero = vectors[5]
    for i in range(nx):
        zero[i] = 0.0
    costate_rhs(R, Jd, G1, zoh, zero, c, has_c, s, K, False, work, w, g, y, b)
    if not zoh and m == nv:
        # I − A_clᵀ = [[0, K1ᵀ], [−Jdᵀ, K2ᵀ]]: K1ᵀ h2 = b1, then Jdᵀ h1 = K2ᵀ h2 − b2
        A1 = work[5]
        for i in range(nv):
            for j in range(nv):
                A1[i, j] = K[j, i]
            h2[i] = b[i]
        if not lu_solve_many(A1, view(h2, 0, (nv, 1))):  # h2 = K1⁻ᵀ b1, in place
            return False
        for i in range(nv):
            t = -b[m + i]
            for k in range(nv):
                t += K[k, m + i] * h2[k]
            h[i] = t
            for j in range(m):
                A1[i, j] = Jd[j, i]
        if not lu_solve_many(A1, view(h, 0, (nv, 1))):  # h1 into h[:m], in place
            return False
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
    for r in range(nv):
        for i in range(nx):
            A[i, m + r] += K[r, i]
    if zoh:
        for r in range(m):
            for i in range(nx):
                t = 0.0
                for k in range(nv):
                    t += G1[r, k] * K[k, i]
                A[i, r] += t
    for i in range(nx):
        h[i] = b[i]
    return lu_solve_many(A, view(h, 0, (nx, 1)))


# ---------------------------------------------------------------------- the step
