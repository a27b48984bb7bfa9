r"""The range barrier's shift of the extra coordinates' reference, inside the kernel.

The compiled form of :func:`cartesian_lq.redundancy.extra_reference_shift` (the
formulas and their reasons are there): Δ = −(NᵀN)⁻¹ Nᵀ ∇Φ(q) with
N = J_Aᵀ (J_A J_Aᵀ)⁻¹ [0; I], its joint motion N Δ scaled to at most the widest d0.
The kernel calls it after the coordinates (J_A known) and before anything reads the
error z, whose extra rows x̃1 − r̃1 it lowers by Δ (the reference moved by Δ). Called
only for a configuration with the barrier on (``cfg_i[I_BARRIER]``); with no joint
within its d0 of a limit it returns after one loop over the joints.
"""

from __future__ import annotations

import math

from .dense import backward_vector, cholesky, compiled, forward_vector

INNER_FRACTION = 0.1
"""As :data:`cartesian_lq.redundancy.INNER_FRACTION` (a test holds them equal)."""

B_LOWER, B_UPPER, B_WIDTH = range(3)
"""Rows of the barrier table (:func:`cartesian_lq.redundancy.barrier_table`)."""


@compiled(inline="always")
def _side(d, d0):
    """(w, dw/dd) of one side at distance d (0 beyond d0, the tangent of w below)."""
    if not d < d0:
        return 0.0, 0.0
    inner = INNER_FRACTION * d0
    at = d if d > inner else inner
    w = d0 * (d0 / at - 1.0)
    slope = -d0 * d0 / (at * at)
    if d < inner:
        w += slope * (d - inner)
    return w, slope


@compiled
def barrier_shift(q, J, p, table, square, small, Nt, vectors, z):
    """z[p:m] −= Δ; False (z unchanged) if no joint is within its d0 of a limit.

    z is also unchanged where J_A J_Aᵀ or NᵀN is not positive definite (a singular
    J_A) or Δ is not finite.

    Args:
        q: configuration, (nv,) [rad or m].
        J: J_A, (m, nv), the p task rows first.
        p: number of task coordinates.
        table: the barrier table (3, nv): lower, upper limits (±inf: none), d0.
        square: scratch (2, m, m): J_A J_Aᵀ and its factor.
        small: scratch (2, m − p, m − p): NᵀN and its factor.
        Nt: scratch (m − p, nv): Nᵀ.
        vectors: scratch (4, nx): ∇Φ (nv), then three vectors of m.
        z: the step's error [x1A − r1, q̇], (nx,).
    """
    m, nv = J.shape
    extra = m - p
    gradient = vectors[0]
    inside = False
    widest = 0.0
    for j in range(nv):
        d0 = table[B_WIDTH, j]
        widest = max(widest, d0)
        w_lo, s_lo = _side(q[j] - table[B_LOWER, j], d0)
        w_hi, s_hi = _side(table[B_UPPER, j] - q[j], d0)
        gradient[j] = w_lo * s_lo - w_hi * s_hi
        if gradient[j] != 0.0:
            inside = True
    if not inside or extra == 0:
        return False
    G, L, B, LB = square[0], square[1], small[0], small[1]
    b, t, y = vectors[1, :m], vectors[2, :m], vectors[3, :m]
    # N = J_Aᵀ (J_A J_Aᵀ)⁻¹ [0; I], column r as row r of Nt
    for i in range(m):
        for k in range(i + 1):
            s = 0.0
            for j in range(nv):
                s += J[i, j] * J[k, j]
            G[i, k] = s
            G[k, i] = s
    if not cholesky(G, L):
        return False
    for r in range(extra):
        for i in range(m):
            b[i] = 0.0
        b[p + r] = 1.0
        forward_vector(L, b, t)
        backward_vector(L, t, y)
        for j in range(nv):
            s = 0.0
            for i in range(m):
                s += J[i, j] * y[i]
            Nt[r, j] = s
    # Δ = −(NᵀN)⁻¹ Nᵀ ∇Φ, into y[:extra]
    for r in range(extra):
        s = 0.0
        for j in range(nv):
            s += Nt[r, j] * gradient[j]
        b[r] = -s
        for c in range(r + 1):
            s = 0.0
            for j in range(nv):
                s += Nt[r, j] * Nt[c, j]
            B[r, c] = s
            B[c, r] = s
    if not cholesky(B, LB):
        return False
    forward_vector(LB, b[:extra], t[:extra])
    backward_vector(LB, t[:extra], y[:extra])
    # the joint motion N Δ at most the widest d0 in any joint
    reach = 0.0
    for j in range(nv):
        s = 0.0
        for r in range(extra):
            s += Nt[r, j] * y[r]
        reach = max(reach, abs(s))
    scale = widest / reach if reach > widest else 1.0
    for r in range(extra):
        if not math.isfinite(y[r] * scale):
            return False
    for r in range(extra):
        z[p + r] -= y[r] * scale
    return True
