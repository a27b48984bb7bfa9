r"""Compiled costate-only preview (:func:`cartesian_lq.lq.preview_costate`) in the input u'.

After the warm passes at the window's last sample (R and the terminal h(N+1), the
carried warm state) and the factor S' = P' + Γ'ᵀRΓ' = C Cᵀ of that R (both by
:func:`~cartesian_lq._compiled.stages.riccati`), :func:`costate_sweep` forms

    K' = S'⁻¹ Γ'ᵀ R Φ                                      (12), R' = R
    A_cl = Φ − Γ'K' = [[I − G1 K'₁, Jd − G1 K'₂], [−K'₁, I − K'₂]]

once, then sweeps (14) with R and A_cl fixed, for j = N, ..., 1:

    h(j) = A_clᵀ (h(j+1) + R c(j)) + s(j)

O(nx²) per sample (c = [c1; 0]: R c is m rows of R), O(nx³) once. Φ = [[I, Jd], [0, I]]
and Γ' = [[G1], [I]] (G1 = 0 for Euler) are never formed. The closed loop is the same in
u' = B u as in u, so h is the reference's.
"""

from __future__ import annotations

import math

from .dense import backward, compiled, forward_in_place, vecmat


@compiled
def costate_sweep(R, Jd, G1, zoh, C, s, c, moving, h_T, L, K, A_cl, h_a, h_b, w):
    """h(1) of the costate-only preview into ``h_a`` or ``h_b``; returns (finite, which).

    Args:
        R: the stationary Riccati matrix (the warm passes'), (nx, nx).
        Jd: J_A dt, (m, nv).
        G1: the upper block of Γ' (zoh), (m, nv).
        zoh: whether G1 is used (else 0, Euler).
        C: the Cholesky factor of S' of R, (nv, nv).
        s: the window's linear terms, (N + 1, nx); row 0 not used.
        c: the window's drifts, (N + 1, nx); row 0 not used.
        moving: whether c ≠ 0 (its rows are [c1; 0], c1 of size m).
        h_T: h(N+1), the warm passes' costate at the window's last sample, (nx,).
        L: (nv, nx) scratch: Γ'ᵀRΦ, solved in place.
        K: (nv, nx) scratch: K'.
        A_cl: (nx, nx) scratch: the closed loop.
        h_a: (nx,) ping-pong buffer of h.
        h_b: (nx,) the other one.
        w: (nx,) scratch.

    Returns:
        (whether h(1) is finite, 0 if it is in ``h_a`` else 1).
    """
    m, nv = Jd.shape
    nx = m + nv
    # L = Γ'ᵀ R Φ: rows R[m + i] + Σ_k G1[k, i] R[k], then the columns m: += (·)[:, :m] Jd
    for i in range(nv):
        li = L[i]
        ri = R[m + i]
        for j in range(nx):
            li[j] = ri[j]
    if zoh:
        for k in range(m):
            rk = R[k]
            for i in range(nv):
                g = G1[k, i]
                if g != 0.0:
                    li = L[i]
                    for j in range(nx):
                        li[j] += g * rk[j]
    for i in range(nv):
        li = L[i]
        l2 = L[i, m:]
        for k in range(m):
            a = li[k]
            if a != 0.0:
                jk = Jd[k]
                for j in range(nv):
                    l2[j] += a * jk[j]
    forward_in_place(C, L)
    backward(C, L, K)  # K' = C⁻ᵀ C⁻¹ Γ'ᵀRΦ (12)
    # A_cl = Φ − Γ'K'
    for i in range(m):
        a = A_cl[i]
        a2 = A_cl[i, m:]
        for j in range(m):
            a[j] = 0.0
        a[i] = 1.0
        jd = Jd[i]
        for j in range(nv):
            a2[j] = jd[j]
        if zoh:
            for k in range(nv):
                g = G1[i, k]
                if g != 0.0:
                    kk = K[k]
                    for j in range(nx):
                        a[j] -= g * kk[j]
    for i in range(nv):
        a = A_cl[m + i]
        ki = K[i]
        for j in range(nx):
            a[j] = -ki[j]
        a[m + i] += 1.0
    # the sweep (14), h(N+1) = h_T
    h_cur, h_new = h_a, h_b
    for i in range(nx):
        h_cur[i] = h_T[i]
    which = 0
    for j in range(s.shape[0] - 1, 0, -1):
        for i in range(nx):
            w[i] = h_cur[i]
        if moving:
            vecmat(w, c[j], R, m, nx)  # w = h + R c (R symmetric, c = [c1; 0])
        sj = s[j]
        for i in range(nx):
            h_new[i] = sj[i]
        vecmat(h_new, w, A_cl, nx, nx)  # += A_clᵀ w
        h_cur, h_new = h_new, h_cur
        which = 1 - which
    for i in range(nx):
        if not math.isfinite(h_cur[i]):
            return False, which
    return True, which
