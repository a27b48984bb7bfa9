"""Compiled friction model of the servo kernel: the sample's exact velocity response.

Under viscous friction V + C_a faster than the sample, the held correction's velocity
and position responses are φ1, φ2 of −dt M_a⁻¹ (V + C_a) (:mod:`cartesian_lq.state_space`,
``Minv_friction``); the kernel needs them only through g(X) = φ1⁻¹ φ2
(:func:`friction_model`).
"""

from __future__ import annotations

import math
from fractions import Fraction

from .dense import backward, cholesky, compiled, forward_in_place, gemm, lu_solve_many, product


def _bernoulli_series(terms: int) -> tuple[float, ...]:
    """B_2k / (2k)! for k = 1..terms (exact rationals, then floats): 1/12, −1/720, ..."""
    numbers = [Fraction(1)]
    for n in range(1, 2 * terms + 1):
        total = sum((math.comb(n + 1, k) * numbers[k] for k in range(n)), Fraction(0))
        numbers.append(-total / (n + 1))
    return tuple(float(numbers[2 * k] / math.factorial(2 * k)) for k in range(1, terms + 1))


_BERNOULLI = _bernoulli_series(14)
"""Coefficients of g(X) = X⁻¹ − (e^X − I)⁻¹ = I/2 − Σ_k B_2k X^(2k−1) / (2k)!, |X| < 2π."""


@compiled
def friction_model(Ma, friction, dt, zoh, Jd, N, G1, F):
    """The sample's exact response under friction (state_space.discretize, Minv_friction).

    With D = dt (V + C_a) (diagonal), Y = M_a⁻¹ D and X = −Y, the exact velocity and
    position responses (Ψ = dt φ1(X), Ξ = dt² φ2(X)) enter the kernel's input change
    only through g(X) = φ1(X)⁻¹ φ2(X) = X⁻¹ − (e^X − I)⁻¹:

        N  = M_a φ1⁻¹ / dt = (M_a + D g) / dt    (B⁻¹ = diag(1/b) N), symmetric
        G1 = Jd φ2 φ1⁻¹    = Jd g                 (zoh only)

    (M_a φ1⁻¹ = M_a X (e^X − I)⁻¹ = M_a (I − X g) and M_a X = −D.) Without friction
    g = I/2: N = M_a / dt and G1 = Jd / 2. g is summed as its Bernoulli series
    I/2 + Y/12 − Y³/720 + ... (to 2⁻⁵³ relative) while |Y|₁ ≤ 1, else from φ1, φ2 by
    scaling and squaring (X / 2^s of 1-norm ≤ 1/2, Taylor series of φ2, then
    φ2(2X) = (e^X φ2 + φ2 + φ1)/4, φ1(2X) = (e^X φ1 + φ1)/2, e^{2X} = (e^X)²) and one
    LU solve φ1 g = φ2. ``F`` holds 7 (nv, nv) work blocks. False if M_a is not
    positive definite or φ1 is singular.
    """
    nv = Ma.shape[0]
    m = Jd.shape[0]
    Cm, Y, P2, P1, E, T, U = F[0], F[1], F[2], F[3], F[4], F[5], F[6]
    if not cholesky(Ma, Cm):
        return False
    for i in range(nv):
        t = T[i]
        for j in range(nv):
            t[j] = 0.0
        t[i] = dt * friction[i]
    forward_in_place(Cm, T)
    backward(Cm, T, Y)  # Y = M_a⁻¹ D
    norm = 0.0
    for j in range(nv):
        t = 0.0
        for i in range(nv):
            t += abs(Y[i, j])
        norm = max(norm, t)
    g = P2  # g(X) is built in P2
    if norm <= 1.0:
        # terms k = 1..K of Σ B_2k Y^(2k−1) / (2k)!, the first omitted below 2^-53 / 2
        terms = 1
        while (
            terms < len(_BERNOULLI) and abs(_BERNOULLI[terms]) * norm ** (2 * terms + 1) > 5.6e-17
        ):
            terms += 1
        product(E, Y, Y)  # Y²
        for i in range(nv):  # Horner in Y²: P1 = c_1 I + c_2 Y² + ... + c_K Y^(2K−2)
            p = P1[i]
            for j in range(nv):
                p[j] = 0.0
            p[i] = _BERNOULLI[terms - 1]
        for k in range(terms - 2, -1, -1):
            product(U, E, P1)
            for i in range(nv):
                u, p = U[i], P1[i]
                for j in range(nv):
                    p[j] = u[j]
                p[i] += _BERNOULLI[k]
        product(g, Y, P1)
        for i in range(nv):
            g[i, i] += 0.5
    else:
        squarings = 0
        while norm > 0.5:
            norm *= 0.5
            squarings += 1
        scale = -math.ldexp(1.0, -squarings)  # X / 2^s = −Y / 2^s, in Y
        for i in range(nv):
            x = Y[i]
            for j in range(nv):
                x[j] *= scale
        X = Y
        # degree K: norm^(K+1)/(K+2)! (the first omitted term of φ2) below 2^-53
        degree = 0
        term = 0.5 * norm
        while term > 1.1e-16 and degree < 30:
            degree += 1
            term *= norm / (degree + 2)
        coefficient = 1.0  # 1/(degree + 2)!
        for k in range(2, degree + 3):
            coefficient /= k
        for i in range(nv):  # Horner: φ2 = Σ_{k ≤ K} X^k / (k + 2)!
            p = P2[i]
            for j in range(nv):
                p[j] = 0.0
            p[i] = coefficient
        for k in range(degree - 1, -1, -1):
            coefficient *= k + 3  # 1/(k + 2)!
            product(U, X, P2)
            for i in range(nv):
                u, p = U[i], P2[i]
                for j in range(nv):
                    p[j] = u[j]
                p[i] += coefficient
        product(P1, X, P2)  # φ1 = I + X φ2
        for i in range(nv):
            P1[i, i] += 1.0
        product(E, X, P1)  # e^X = I + X φ1
        for i in range(nv):
            E[i, i] += 1.0
        for _ in range(squarings):
            product(U, E, P2)
            for i in range(nv):
                u, p2, p1 = U[i], P2[i], P1[i]
                for j in range(nv):
                    p2[j] = 0.25 * (u[j] + p2[j] + p1[j])
            product(U, E, P1)
            for i in range(nv):
                u, p1 = U[i], P1[i]
                for j in range(nv):
                    p1[j] = 0.5 * (u[j] + p1[j])
            product(U, E, E)
            for i in range(nv):
                u, e = U[i], E[i]
                for j in range(nv):
                    e[j] = u[j]
        if not lu_solve_many(P1, g):  # g = φ1⁻¹ φ2 (functions of X commute)
            return False
    inverse_dt = 1.0 / dt
    for i in range(nv):  # N = (M_a + D g) / dt, exactly symmetric
        d = dt * friction[i]
        for j in range(i, nv):
            t = 0.5 * (Ma[i, j] + Ma[j, i] + d * g[i, j] + dt * friction[j] * g[j, i])
            N[i, j] = t * inverse_dt
            N[j, i] = t * inverse_dt
    if zoh:
        for k in range(m):
            G1[k, :] = 0.0
        gemm(G1, 0, Jd, 0, 0, g, 0, m, nv, nv, 1.0)
    return True
