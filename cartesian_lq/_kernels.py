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
machine code from ``__pycache__``), ``fastmath=False`` (IEEE arithmetic, no
reassociation) and without numba's runtime (:data:`compiled`: nothing is allocated),
and calls no BLAS: the servo path is single-threaded whatever the process's BLAS
thread pool is.

The status bits returned by :func:`servo_step` are the constants below; for any of
the first three the caller redoes the step with the reference implementation, so that
errors and fallbacks are exactly the reference's.
"""

from __future__ import annotations

import math
import warnings
from fractions import Fraction
from functools import partial

import numba
from numba import njit


class SlowKernelWarning(UserWarning):
    """numba lacks the private option that compiles the kernels without its runtime.

    The kernels then run with numba's reference counting of every array view, markedly
    slower (the measured cost is in ``benchmarks/README.md``); the results are the same.
    """


def _runtime_switch() -> dict[str, bool]:
    """``{"_nrt": False}`` where numba has its private switch for code without its runtime."""
    try:
        from numba.core.cpu import CPUTargetOptions
    except ImportError:
        return {}
    return {"_nrt": False} if hasattr(CPUTargetOptions, "_nrt") else {}


_WITHOUT_RUNTIME = _runtime_switch()
if not _WITHOUT_RUNTIME:  # checked once, at import: say so rather than run slower silently
    warnings.warn(
        f"numba {numba.__version__} has no '_nrt' target option (numba.core.cpu."
        "CPUTargetOptions): cartesian_lq's servo kernel is compiled with numba's runtime "
        "and runs markedly slower (see benchmarks/README.md), with the same results. "
        "A numba with the option (0.68 has it) restores the speed.",
        SlowKernelWarning,
        stacklevel=2,
    )

compiled = partial(njit, cache=True, **_WITHOUT_RUNTIME)
"""numba's ``njit`` as the kernels use it: cached machine code, and no runtime.

The kernels allocate nothing (every array comes from the caller), so they need none of
numba's runtime; without it numba emits no reference counting of the array views
(atomic increments and decrements, ~40 per Riccati pass; the measured gain is in
``benchmarks/README.md``). The switch is private to numba: on a numba without it the
import warns (:class:`SlowKernelWarning`) and uses plain ``njit``.
"""

NON_FINITE = 1
"""An input (q, v, reference) holds NaN or infinity."""
CHART_SINGULAR = 2
"""An Euler-angle map is exactly singular (its inverse does not exist)."""
NOT_POSITIVE_DEFINITE = 4
"""A Cholesky factorisation of S met a non-positive pivot."""
COSTATE_SINGULAR = 8
"""The stationary costate system is exactly singular; h is the passes' h."""
CHART_SWITCH = 16
"""The chart policy asks for the other chart: nothing else was done. The caller carries
the warm start over, switches and calls again with ``chart + CHART_FIXED``."""
WRONG_SIZES = 32
"""An array argument does not have the sizes of the configuration, or the configuration
indexes what does not exist (an internal error: nothing was written; the kernel does
not check its indices)."""
CHART_FIXED = 2
"""Added to ``chart``: use that chart, do not select (non-default policy, or the call
after a switch)."""

# Integer configuration (cfg_i) layout.
I_M, I_P, I_NV, I_KIND, I_ZOH, I_MOVING, I_STATIONARY, I_ITERATIONS, I_PREVIEW = range(9)
I_COMPONENTS = 9  # 3 slots: task components for "position"/"planar"
I_FRAMES = 12  # number of extra frames (relative-position extras)
I_SAMPLES = 13  # reference samples per step (1, or N + 1 for preview)
I_FLOATS = 14  # length of the float configuration at the head of the work array
I_PREFERRED = 15  # the chart policy's preferred chart (0 Z-Y-Z, 1 roll-pitch-yaw)
I_TERMINAL = 16  # preview with the stationary terminal cost (warm passes at the window's end)
I_FRICTION = 17  # joint friction V + C_a: the velocity response of the sample is exact
I_EXTRA = 18  # 4 ints per extra row: kind (0 relative position, 1 joint), a, b, axis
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
        ("chart_row", 3),  # row 2 of the world -> base rotation (e_z if the base is world)
        ("chart_policy", 2),  # switch_below, return_above
    )
    layout, start = {}, 0
    for name, size in sizes:
        layout[name] = (start, start + size)
        start += size
    return layout


# --------------------------------------------------------------------------- charts


@compiled
def _wrap(angle):
    """charts.wrap_angle for one finite angle."""
    if angle > -_PI and angle <= _PI:
        return angle
    shifted = _PI - ((_PI - angle) % _TWO_PI)
    if shifted <= -_PI:
        shifted += _TWO_PI
    return shifted


@compiled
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


@compiled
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
# Plain loops over C-contiguous arrays. Inner loops run over whole rows taken as 1-D
# views (C[i], B[k]) from column 0, so that numba can drop its negative-index checks and
# LLVM vectorises them (offsets in the inner index cost a factor 5). The sums run four
# terms at a time in a fixed order: IEEE arithmetic, no reassociation by the compiler.
# The helpers stay calls (inlining _gemm, _gemm_t and _cholesky saved ~3 % of a pass
# and tripled the cold compile of servo_step). Loops of 7 or 14 are too short for LLVM's
# 8-wide vectorised bodies, so they run as scalar code.


@compiled
def _gemm(C, c_row, A, a_row, a_col, B, b_row, n, K, r, alpha):
    """C[c_row+i, j] += alpha Σ_k A[a_row+i, a_col+k] B[b_row+k, j], i < n, k < K, j < r."""
    for i in range(n):
        c = C[c_row + i]
        a = A[a_row + i]
        k = 0
        while k + 4 <= K:
            a0 = alpha * a[a_col + k]
            a1 = alpha * a[a_col + k + 1]
            a2 = alpha * a[a_col + k + 2]
            a3 = alpha * a[a_col + k + 3]
            b0 = B[b_row + k]
            b1 = B[b_row + k + 1]
            b2 = B[b_row + k + 2]
            b3 = B[b_row + k + 3]
            for j in range(r):
                c[j] += a0 * b0[j] + a1 * b1[j] + a2 * b2[j] + a3 * b3[j]
            k += 4
        while k < K:
            a0 = alpha * a[a_col + k]
            b0 = B[b_row + k]
            for j in range(r):
                c[j] += a0 * b0[j]
            k += 1


@compiled
def _gemm_t(C, A, a_row, a_col, B, b_row, n, K, r, alpha, upper):
    """C[i, j] += alpha Σ_k A[a_row+k, a_col+i] B[b_row+k, j] (j >= i only if upper)."""
    k = 0
    while k + 4 <= K:
        x0 = A[a_row + k]
        x1 = A[a_row + k + 1]
        x2 = A[a_row + k + 2]
        x3 = A[a_row + k + 3]
        b0 = B[b_row + k]
        b1 = B[b_row + k + 1]
        b2 = B[b_row + k + 2]
        b3 = B[b_row + k + 3]
        for i in range(n):
            a0 = alpha * x0[a_col + i]
            a1 = alpha * x1[a_col + i]
            a2 = alpha * x2[a_col + i]
            a3 = alpha * x3[a_col + i]
            # rows from column j0 taken as views: the inner index starts at 0 (no
            # negative-index test, vectorised), a start of i if upper else 0 does not
            j0 = i if upper else 0
            c = C[i, j0:r]
            d0, d1, d2, d3 = b0[j0:r], b1[j0:r], b2[j0:r], b3[j0:r]
            for j in range(r - j0):
                c[j] += a0 * d0[j] + a1 * d1[j] + a2 * d2[j] + a3 * d3[j]
        k += 4
    while k < K:
        x0 = A[a_row + k]
        b0 = B[b_row + k]
        for i in range(n):
            a0 = alpha * x0[a_col + i]
            j0 = i if upper else 0
            c = C[i, j0:r]
            d0 = b0[j0:r]
            for j in range(r - j0):
                c[j] += a0 * d0[j]
        k += 1


@compiled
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


@compiled(inline="always")  # numba IR inlining: no call of 20 arguments per row
def _forward_in_place(C, X):
    """X ← C⁻¹ X for lower triangular C (n, n) and X (n, r), column by column of C.

    Each row, once final, is subtracted from the rows below it: whole-row updates from
    column 0 and no call of :func:`_gemm` per row (the row-by-row form did that).
    """
    n, r = X.shape
    for i in range(n):
        x = X[i]
        d = 1.0 / C[i, i]
        for j in range(r):
            x[j] *= d
        for below in range(i + 1, n):
            a = -C[below, i]
            y = X[below]
            for j in range(r):
                y[j] += a * x[j]


@compiled
def _backward(C, B, X):
    """X = C⁻ᵀ B for lower triangular C (n, n) and B (n, r)."""
    n, r = B.shape
    for step in range(n):
        i = n - 1 - step
        x = X[i]
        b = B[i]
        for j in range(r):
            x[j] = b[j]
        for k in range(i + 1, n):
            c = C[k, i]
            xk = X[k]
            for j in range(r):
                x[j] -= c * xk[j]
        d = 1.0 / C[i, i]
        for j in range(r):
            x[j] *= d


@compiled
def _forward_vector(C, b, x):
    n = b.shape[0]
    for i in range(n):
        t = b[i]
        for k in range(i):
            t -= C[i, k] * x[k]
        x[i] = t / C[i, i]


@compiled
def _backward_vector(C, b, x):
    n = b.shape[0]
    for i in range(n - 1, -1, -1):
        t = b[i]
        for k in range(i + 1, n):
            t -= C[k, i] * x[k]
        x[i] = t / C[i, i]


@compiled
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


@compiled
def _vecmat(y, x, B, K, r):
    """y[j] += Σ_k x[k] B[k, j], k < K, j < r: B x for a symmetric B, as row updates.

    A dot product per entry (y[i] = Σ_k B[i, k] x[k]) is a chain of dependent additions;
    here each step updates all of y (vectorised) and the entries' chains are independent.
    """
    k = 0
    while k + 4 <= K:
        a0, a1, a2, a3 = x[k], x[k + 1], x[k + 2], x[k + 3]
        b0, b1, b2, b3 = B[k], B[k + 1], B[k + 2], B[k + 3]
        for j in range(r):
            y[j] += a0 * b0[j] + a1 * b1[j] + a2 * b2[j] + a3 * b3[j]
        k += 4
    while k < K:
        a0 = x[k]
        b0 = B[k]
        for j in range(r):
            y[j] += a0 * b0[j]
        k += 1


# ------------------------------------------------------------------------ workspace


def _scratch_rows(m, p, nv, samples):
    """Rows of the nx-column and nv-column blocks of the scratch space."""
    nx = m + nv
    # nx columns: R ping-pong buffer, dense costate matrix (nx rows each; with a terminal
    # cost the second sweep buffer); K, L (spare: L is built in X), X (nv rows each);
    # 8 vectors (h buffer, w, b, z, Phiz, ...); s and c of every sample
    rows_x = 2 * nx + 3 * nv + 8 + 2 * samples
    # nv columns: AV (nx rows); S, C, Y, Ma, Pp, Qv (nv rows each); Jd, G1, T (m rows
    # each); Jlin, Jang (3 rows each); 8 vectors (g, y, rhs, h2, ...); the friction
    # model's N, Cholesky factor, Y, g (phi2), phi1, exp, two products (nv rows each)
    rows_v = nx + 6 * nv + 3 * m + 6 + 8 + 8 * nv
    return rows_x, rows_v


_scratch_rows_compiled = compiled(_scratch_rows)


def workspace_size(m: int, p: int, nv: int, samples: int) -> int:
    """Number of floats of the scratch space :func:`servo_step` needs."""
    rows_x, rows_v = _scratch_rows_compiled(m, p, nv, samples)
    # r2 (samples, p); rotation and E (2, 3, 3); x1, position, angles, reference angles
    return rows_x * (m + nv) + rows_v * nv + samples * p + 18 + m + 9


_workspace_size_compiled = compiled(workspace_size)


@compiled(inline="always")  # numba IR inlining: no call, no copies
def _scratch(ws, m, p, nv, samples):
    """The scratch blocks: (rows_x, nx), (rows_v, nv), r2 (samples, p), (2, 3, 3), vectors."""
    rows_x, rows_v = _scratch_rows_compiled(m, p, nv, samples)
    nx = m + nv
    o = 0
    WX = ws[o : o + rows_x * nx].reshape((rows_x, nx))
    o += rows_x * nx
    WV = ws[o : o + rows_v * nv].reshape((rows_v, nv))
    o += rows_v * nv
    r2 = ws[o : o + samples * p].reshape((samples, p))
    o += samples * p
    W3 = ws[o : o + 18].reshape((2, 3, 3))
    o += 18
    return WX, WV, r2, W3, ws[o : o + m + 9]


# ----------------------------------------------------------------------- friction


@compiled
def _lu_solve_many(A, B):
    """B ← A⁻¹ B by LU with partial pivoting, A (n, n) overwritten, B (n, r).

    Returns False (B partly overwritten) if A is exactly singular.
    """
    n, r = B.shape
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
            for k in range(r):
                t = B[j, k]
                B[j, k] = B[pivot, k]
                B[pivot, k] = t
        d = 1.0 / A[j, j]
        bj = B[j]
        for i in range(j + 1, n):
            f = A[i, j] * d
            if f != 0.0:
                for k in range(j + 1, n):
                    A[i, k] -= f * A[j, k]
                bi = B[i]
                for k in range(r):
                    bi[k] -= f * bj[k]
    for i in range(n - 1, -1, -1):
        bi = B[i]
        for k in range(i + 1, n):
            a = A[i, k]
            bk = B[k]
            for c in range(r):
                bi[c] -= a * bk[c]
        d = 1.0 / A[i, i]
        for c in range(r):
            bi[c] *= d
    return True


@compiled
def _product(C, A, B):
    """C = A B for square (n, n) arrays, C distinct from A and B."""
    n = A.shape[0]
    for i in range(n):
        c = C[i]
        for j in range(n):
            c[j] = 0.0
    _gemm(C, 0, A, 0, 0, B, 0, n, n, n, 1.0)


def _bernoulli_series(terms: int) -> tuple[float, ...]:
    """B_2k / (2k)! for k = 1..terms (exact rationals, then floats): 1/12, −1/720, ..."""
    numbers = [Fraction(1)]
    for n in range(1, 2 * terms + 1):
        numbers.append(-sum(math.comb(n + 1, k) * numbers[k] for k in range(n)) / (n + 1))
    return tuple(float(numbers[2 * k] / math.factorial(2 * k)) for k in range(1, terms + 1))


_BERNOULLI = _bernoulli_series(14)
"""Coefficients of g(X) = X⁻¹ − (e^X − I)⁻¹ = I/2 − Σ_k B_2k X^(2k−1) / (2k)!, |X| < 2π."""


@compiled
def _friction_model(Ma, friction, dt, zoh, Jd, N, G1, F):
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
    if not _cholesky(Ma, Cm):
        return False
    for i in range(nv):
        t = T[i]
        for j in range(nv):
            t[j] = 0.0
        t[i] = dt * friction[i]
    _forward_in_place(Cm, T)
    _backward(Cm, T, Y)  # Y = M_a⁻¹ D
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
        _product(E, Y, Y)  # Y²
        for i in range(nv):  # Horner in Y²: P1 = c_1 I + c_2 Y² + ... + c_K Y^(2K−2)
            p = P1[i]
            for j in range(nv):
                p[j] = 0.0
            p[i] = _BERNOULLI[terms - 1]
        for k in range(terms - 2, -1, -1):
            _product(U, E, P1)
            for i in range(nv):
                u, p = U[i], P1[i]
                for j in range(nv):
                    p[j] = u[j]
                p[i] += _BERNOULLI[k]
        _product(g, Y, P1)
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
            _product(U, X, P2)
            for i in range(nv):
                u, p = U[i], P2[i]
                for j in range(nv):
                    p[j] = u[j]
                p[i] += coefficient
        _product(P1, X, P2)  # φ1 = I + X φ2
        for i in range(nv):
            P1[i, i] += 1.0
        _product(E, X, P1)  # e^X = I + X φ1
        for i in range(nv):
            E[i, i] += 1.0
        for _ in range(squarings):
            _product(U, E, P2)
            for i in range(nv):
                u, p2, p1 = U[i], P2[i], P1[i]
                for j in range(nv):
                    p2[j] = 0.25 * (u[j] + p2[j] + p1[j])
            _product(U, E, P1)
            for i in range(nv):
                u, p1 = U[i], P1[i]
                for j in range(nv):
                    p1[j] = 0.5 * (u[j] + p1[j])
            _product(U, E, E)
            for i in range(nv):
                u, e = U[i], E[i]
                for j in range(nv):
                    e[j] = u[j]
        if not _lu_solve_many(P1, g):  # g = φ1⁻¹ φ2 (functions of X commute)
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
        _gemm(G1, 0, Jd, 0, 0, g, 0, m, nv, nv, 1.0)
    return True


# ----------------------------------------------------------------------- Riccati


@compiled(inline="always")  # numba IR inlining: no call, no copies
def _factor(R, Jd, G1, zoh, Pp, work, full):
    """Fill S' = P' + Γ'ᵀRΓ', its Cholesky factor C, AV and X = C⁻¹Γ'ᵀRΦ; False if not PD.

    AV = (RΦ)[:, m:] = R[:, :m] Jd + R[:, m:] and L = Γ'ᵀRΦ = [R21 + G1ᵀR11, AV[m:] +
    G1ᵀAV[:m]] (Φ = [[I, Jd], [0, I]], Γ' = [[G1], [I]]), built in X and solved there
    (the L block of ``work`` is not used). Without ``full`` only S' and C (the control
    needs no more); S' is the same either way (it does not use AV, L).
    """
    AV, S, C, X, Y, T = work[0], work[2], work[3], work[4], work[5], work[6]
    m, nv = Jd.shape
    nx = m + nv
    if full:
        for i in range(nx):
            av = AV[i]
            r2 = R[i, m:]
            for j in range(nv):
                av[j] = r2[j]
        _gemm(AV, 0, R, 0, 0, Jd, 0, nx, m, nv, 1.0)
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
    for i in range(nv):
        sr = S[i]
        pr = Pp[i]
        r2 = R[m + i, m:]
        for j in range(nv):
            sr[j] = pr[j] + r2[j]
    if zoh:
        if full:
            _gemm_t(X, G1, 0, 0, R, 0, nv, m, m, 1.0, False)
            Y[:, :] = 0.0
            _gemm_t(Y, G1, 0, 0, AV, 0, nv, m, nv, 1.0, False)
            for i in range(nv):
                for j in range(nv):
                    X[i, m + j] += Y[i, j]
        # S += G1ᵀ (R12 + R11 G1) + R21 G1
        for k in range(m):
            for j in range(nv):
                T[k, j] = R[k, m + j]
        _gemm(T, 0, R, 0, 0, G1, 0, m, m, nv, 1.0)
        _gemm_t(S, G1, 0, 0, T, 0, nv, m, nv, 1.0, False)
        _gemm(S, 0, R, m, 0, G1, 0, nv, m, nv, 1.0)
    if not _cholesky(S, C):
        return False
    if full:
        _forward_in_place(C, X)
    return True


@compiled(inline="always")  # numba IR inlining: no call, no copies
def _costate_rhs(R, Jd, G1, zoh, h, c, has_c, s, X_or_K, solve_C, work, w, g, y, out):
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
        _vecmat(w, c, R, m, nx)  # w = h + R c: c = [c1, 0] (:func:`_step`), R symmetric
    for i in range(nv):
        g[i] = w2[i]
    if zoh:
        for k in range(m):
            a = w[k]
            gk = G1[k]
            for i in range(nv):
                g[i] += gk[i] * a
    if solve_C:
        _forward_vector(work[3], g, y)
    else:
        for i in range(nv):
            y[i] = g[i]
    for i in range(m):
        out[i] = w[i] + s[i]
    for j in range(nv):
        out2[j] = w2[j] + s2[j]
    _vecmat(out2, w, Jd, m, nv)  # += Jdᵀ w1
    for k in range(nv):
        y[k] = -y[k]
    _vecmat(out, y, X_or_K, nv, nx)  # −= (X or K)ᵀ y


@compiled(inline="always")  # numba IR inlining: no call, no copies
def _riccati_pass(R, h, Jd, Pp, Qd, Qv, G1, zoh, s, c, has_c, R_new, h_new, work, vectors):
    """One pass of eqs. (12)-(14) from (R, h) into (R_new, h_new); False if S' is not PD.

    R (13) = Qbar + ΦᵀRΦ − XᵀX, symmetrised, with ΦᵀRΦ = [[R11, AV[:m]], [AV[:m]ᵀ,
    Jdᵀ AV[:m] + AV[m:]]]; h (14) = (Φ − Γ'K)ᵀ(h' + R'c) + s.
    """
    m, nv = Jd.shape
    nx = m + nv
    AV, X, Y = work[0], work[4], work[5]
    if not _factor(R, Jd, G1, zoh, Pp, work, True):
        return False
    w, g, y = vectors[0], vectors[1], vectors[2]
    _costate_rhs(R, Jd, G1, zoh, h, c, has_c, s, X, True, work, w, g, y, h_new)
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
    _gemm_t(Y, Jd, 0, 0, AV, 0, nv, m, nv, 1.0, False)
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
    _gemm_t(R_new, X, 0, 0, X, 0, nx, nv, nx, -1.0, False)
    return True


@compiled
def _stationary_costate(R, Jd, G1, zoh, s, c, has_c, h, work, vectors, K, A):
    """Solve (I − A_clᵀ) h = A_clᵀ R c + s (eq. 14 at its fixed point); False if singular.

    ``work`` must hold the factorisation of R (:func:`_factor`).
    """
    m, nv = Jd.shape
    nx = m + nv
    C, X = work[3], work[4]
    w, g, y, b, rhs, h2 = vectors[0], vectors[1], vectors[2], vectors[3], vectors[4], vectors[5]
    _backward(C, X, K)  # K = S'⁻¹ Γ'ᵀ R Φ
    zero = vectors[6]
    for i in range(nx):
        zero[i] = 0.0
    _costate_rhs(R, Jd, G1, zoh, zero, c, has_c, s, K, False, work, w, g, y, b)
    if not zoh and m == nv:
        # I − A_clᵀ = [[0, K1ᵀ], [−Jdᵀ, K2ᵀ]]: K1ᵀ h2 = b1, then Jdᵀ h1 = K2ᵀ h2 − b2
        A1 = work[5]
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
        if not _lu_solve(A1, rhs, h):  # h1 into h[:m]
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
    return _lu_solve(A, b, h)


# ---------------------------------------------------------------------- the step


@compiled(inline="always")
def _copy1(a, b):
    """b[:] = a for vectors, as a loop (a slice assignment may ask the runtime for a copy)."""
    for i in range(a.shape[0]):
        b[i] = a[i]


@compiled(inline="always")
def _copy2(a, b):
    """b[:, :] = a for matrices, as a loop."""
    for i in range(a.shape[0]):
        x, y = a[i], b[i]
        for j in range(a.shape[1]):
            y[j] = x[j]


@compiled(inline="always")  # numba IR inlining: no call, no copies
def _all_finite(a):
    """Whether every entry of the 1-D array a is finite."""
    for i in range(a.shape[0]):
        if not math.isfinite(a[i]):
            return False
    return True


def packed_layout(
    m: int, p: int, nv: int, frames: int, samples: int, pose: bool
) -> dict[str, tuple[int, ...]]:
    """Offsets and shapes of the blocks at the head of :func:`servo_step`'s work array.

    Each entry is (start, *shape): the float configuration (:func:`float_layout`), the
    extra frames' placements and Jacobians (written by the caller every step), the
    reference samples (positions, rotations, velocities), then the kernel's scratch.
    """
    p_lin = 3 if pose else p
    floats = float_layout(m, p, nv)["chart_policy"][1]
    blocks = (
        ("cfg_f", (floats,)),
        ("H_extra", (frames, 4, 4)),
        ("J_extra", (frames, 6, nv)),
        ("ref_position", (samples, p_lin)),
        ("ref_rotation", (samples, 3, 3)),
        ("ref_velocity", (samples, p)),
    )
    layout, start = {}, 0
    for name, shape in blocks:
        size = 1
        for n in shape:
            size *= n
        layout[name] = (start, *shape)
        start += size
    layout["scratch"] = (start, workspace_size(m, p, nv, samples))
    return layout


def block_size(m: int, nv: int, terminal: bool) -> int:
    """Number of floats of :func:`servo_step`'s output block (R and h last)."""
    nx = m + nv
    return 3 * nv + m + m * nv + (nx * nx if terminal else 0) + nx * nx + nx


def packed_size(m: int, p: int, nv: int, frames: int, samples: int, pose: bool) -> int:
    """Number of floats of :func:`servo_step`'s work array."""
    start, size = packed_layout(m, p, nv, frames, samples, pose)["scratch"]
    return start + size


@compiled(inline="always")  # numba IR inlining: no call, no copies
def _switch_chart(H, current, preferred, policy):
    """ChartPolicy.select (default policy) from the world placement H: True to switch.

    ``policy`` = [chart row (3), switch_below, return_above]; as
    the Python policy of :mod:`cartesian_lq.controller.fast_step`, no switch for a
    non-finite H.
    """
    if not (math.isfinite(H[2, 0]) and math.isfinite(H[2, 2])):
        return False
    r20 = policy[0] * H[0, 0] + policy[1] * H[1, 0] + policy[2] * H[2, 0]
    r22 = policy[0] * H[0, 2] + policy[1] * H[1, 2] + policy[2] * H[2, 2]
    switch_below, return_above = policy[3], policy[4]
    zyz = min(1.0, max(-1.0, r22))
    rpy = min(1.0, max(-1.0, r20))
    zyz, rpy = math.sqrt(1.0 - zyz * zyz), math.sqrt(1.0 - rpy * rpy)
    measure_preferred = zyz if preferred == 0 else rpy
    if current == preferred:
        return measure_preferred < switch_below
    return measure_preferred > return_above or (zyz if current == 0 else rpy) < switch_below


@compiled(inline="always")
def _configuration_fits(cfg_i, m, p, nv, frames, samples, terminal):
    """Whether the integer configuration is consistent.

    Its extra rows index joints (< nv), frame slots (< frames, or −1 for the tip) and
    axes (< 3) that exist; a terminal cost has at least one warm pass and one sweep pass.
    """
    if m < p or p < 1 or nv < 1 or samples < 1 or frames < 0:
        return False
    if cfg_i.shape[0] < I_EXTRA + 4 * (m - p):
        return False
    if terminal and (samples < 2 or cfg_i[I_ITERATIONS] < 1):
        return False
    for r in range(m - p):
        base = I_EXTRA + 4 * r
        if cfg_i[base] == EXTRA_JOINT:
            if not 0 <= cfg_i[base + 1] < nv:
                return False
        elif not (
            -1 <= cfg_i[base + 1] < frames
            and -1 <= cfg_i[base + 2] < frames
            and 0 <= cfg_i[base + 3] < 3
        ):
            return False
    return True


@compiled
def servo_step(H, J_frame, q, v, M, nle, prev, out, chart, cfg_i, ws):
    """One control step after Pinocchio, packed arguments; returns the status bits.

    As :func:`_step`, with the configuration, the extra frames, the reference samples
    and the scratch space in the one work array ``ws`` (:func:`packed_layout`), and every
    output in one block ``out`` = [u_a (nv), u (nv), error (m), saturated flags (nv), J_A
    (m, nv) row by row, with a terminal cost the sweep's R (nx, nx), then the new R
    (nx, nx) and h (nx)] (:func:`block_size`). The warm start R0, h0 is read from the
    same place in the previous step's block ``prev`` (``prev`` may be ``out`` when no
    warm start is read: the plain preview). Fewer arguments: numba's dispatch costs
    per argument.
    """
    if cfg_i.shape[0] < I_EXTRA:
        return WRONG_SIZES
    m, p, nv = cfg_i[I_M], cfg_i[I_P], cfg_i[I_NV]
    frames, samples, floats = cfg_i[I_FRAMES], cfg_i[I_SAMPLES], cfg_i[I_FLOATS]
    nx = m + nv
    terminal = cfg_i[I_TERMINAL] != 0
    p_lin = 3 if cfg_i[I_KIND] == KIND_POSE else p
    if not _configuration_fits(cfg_i, m, p, nv, frames, samples, terminal):
        return WRONG_SIZES
    packed = floats + frames * (16 + 6 * nv) + samples * (p_lin + 9 + p)
    if not (
        ws.shape[0] >= packed + _workspace_size_compiled(m, p, nv, samples)
        and q.shape[0] == nv
        and v.shape[0] == nv
        and nle.shape[0] == nv
        and M.shape[0] == nv
        and M.shape[1] == nv
        and J_frame.shape[0] == 6
        and J_frame.shape[1] == nv
        and prev.shape[0] >= 3 * nv + m + m * nv + (nx * nx if terminal else 0) + nx * nx + nx
        and out.shape[0] >= 3 * nv + m + m * nv + (nx * nx if terminal else 0) + nx * nx + nx
    ):
        return WRONG_SIZES
    at = 3 * nv + m + m * nv + (nx * nx if terminal else 0)  # the new R, then h
    R0 = prev[at : at + nx * nx].reshape((nx, nx))
    h0 = prev[at + nx * nx : at + nx * nx + nx]
    R_out = out[at : at + nx * nx].reshape((nx, nx))
    h_out = out[at + nx * nx : at + nx * nx + nx]
    pose = cfg_i[I_KIND] == KIND_POSE
    p_lin = 3 if pose else p
    if chart >= CHART_FIXED:
        chart -= CHART_FIXED
    elif pose and _switch_chart(H, chart, cfg_i[I_PREFERRED], ws[floats - 5 : floats]):
        return CHART_SWITCH
    # the reference block (positions, rotations, velocities) is contiguous; rotations
    # are zero (never written) without orientation
    start = floats + frames * (16 + 6 * nv)
    stop = start + samples * (p_lin + 9 + p)
    if not (_all_finite(q) and _all_finite(v) and _all_finite(ws[start:stop])):
        return NON_FINITE
    o = 0
    cfg_f = ws[o : o + floats]
    o += floats
    H_extra = ws[o : o + frames * 16].reshape((frames, 4, 4))
    o += frames * 16
    J_extra = ws[o : o + frames * 6 * nv].reshape((frames, 6, nv))
    o += frames * 6 * nv
    ref_position = ws[o : o + samples * p_lin].reshape((samples, p_lin))
    o += samples * p_lin
    ref_rotation = ws[o : o + samples * 9].reshape((samples, 3, 3))
    o += samples * 9
    ref_velocity = ws[o : o + samples * p].reshape((samples, p))
    o += samples * p
    n_out = 3 * nv + m
    J_out = out[n_out : n_out + m * nv].reshape((m, nv))
    return _step(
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
        ws[o:],
    )


@compiled(inline="always")  # into servo_step: no call of 21 arguments
def _step(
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
    ws,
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
        R0: warm start of R, (nx, nx) (warm mode, preview with a terminal cost).
        h0: warm start of h, (nx,).
        R_out: the new R, (nx, nx): warm mode the step's R; preview the sweep's R,
            with a terminal cost the new warm state (the window's last sample).
        h_out: the new h, (nx,), as R_out.
        J_out: J_A, (m, nv).
        out: [u_a saturated (nv), u (nv), error (m), saturated flags (nv)], then J_A
            (m nv) and, with a terminal cost, the sweep's R (nx nx) row by row.
        cfg_i: integer configuration (the ``I_*`` offsets).
        cfg_f: float configuration (see :func:`float_layout`).
        ws: work array of :func:`workspace_size` floats.
    """
    m, p, nv = cfg_i[I_M], cfg_i[I_P], cfg_i[I_NV]
    kind = cfg_i[I_KIND]
    zoh = cfg_i[I_ZOH] != 0
    moving = cfg_i[I_MOVING] != 0
    preview = cfg_i[I_PREVIEW] != 0
    nx = m + nv
    status = 0
    samples = ref_velocity.shape[0]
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

    # ---- work arrays
    # Matrices with the same number of columns are row blocks of one 2-D view (a
    # reshape costs ~45 ns in numba, a row slice of a C-contiguous array ~1 ns).
    WX, WV, r2, W3, small = _scratch(ws, m, p, nv, samples)
    R_b, A, K = WX[0:nx], WX[nx : 2 * nx], WX[2 * nx : 2 * nx + nv]
    o = 2 * nx + nv
    L, X = WX[o : o + nv], WX[o + nv : o + 2 * nv]
    o += 2 * nv
    nxv = WX[o : o + 8]
    o += 8
    s_all, c_all = WX[o : o + samples], WX[o + samples : o + 2 * samples]
    AV = WV[0:nx]
    o = nx
    S, C, Y = WV[o : o + nv], WV[o + nv : o + 2 * nv], WV[o + 2 * nv : o + 3 * nv]
    o += 3 * nv
    Ma, Pp, Qv = WV[o : o + nv], WV[o + nv : o + 2 * nv], WV[o + 2 * nv : o + 3 * nv]
    o += 3 * nv
    Jd, G1, T = WV[o : o + m], WV[o + m : o + 2 * m], WV[o + 2 * m : o + 3 * m]
    o += 3 * m
    Jlin, Jang = WV[o : o + 3], WV[o + 3 : o + 6]
    o += 6
    nvv = WV[o : o + 8]
    o += 8
    N = WV[o : o + nv]
    o += nv
    friction_work = (
        WV[o : o + nv],
        WV[o + nv : o + 2 * nv],
        WV[o + 2 * nv : o + 3 * nv],
        WV[o + 3 * nv : o + 4 * nv],
        WV[o + 4 * nv : o + 5 * nv],
        WV[o + 5 * nv : o + 6 * nv],
        WV[o + 6 * nv : o + 7 * nv],
    )
    rotation, E = W3[0], W3[1]
    x1 = small[0:m]
    position = small[m : m + 3]
    angles = small[m + 3 : m + 6]
    reference_angles = small[m + 6 : m + 9]
    h_b, z, Phiz = nxv[0], nxv[1], nxv[2]
    vectors = (nxv[3], nvv[0], nvv[1], nxv[4], nvv[2], nvv[3], nxv[5])
    work = (AV, L, S, C, X, Y, T)

    # ---- coordinates x1A and J_A (CoordinateMap.evaluate), error z
    J = J_out
    Jlin[:, :] = 0.0
    Jang[:, :] = 0.0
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
    if kind == KIND_POSE:
        _angles(rotation, chart, angles)
        if not _inverse_rate_map(angles, chart, E):
            return CHART_SINGULAR
        for i in range(3):
            x1[i] = position[i]
            x1[3 + i] = angles[i]
            for j in range(nv):
                J[i, j] = Jlin[i, j]
                J[3 + i, j] = E[i, 0] * Jang[0, j] + E[i, 1] * Jang[1, j] + E[i, 2] * Jang[2, j]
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
    for k in range(samples):
        for i in range(p):
            r2[k, i] = ref_velocity[k, i]
        if kind == KIND_POSE:
            _angles(ref_rotation[k], chart, reference_angles)
            if not _inverse_rate_map(reference_angles, chart, E):
                return CHART_SINGULAR
            for i in range(3):
                r2[k, 3 + i] = (
                    E[i, 0] * ref_velocity[k, 3]
                    + E[i, 1] * ref_velocity[k, 4]
                    + E[i, 2] * ref_velocity[k, 5]
                )
    s_all[:, :] = 0.0
    c_all[:, :] = 0.0
    for k in range(samples):
        for i in range(p):
            weighted = -r2[k, i] * Q22[i]
            for j in range(nv):
                s_all[k, m + j] += weighted * J[i, j]
            if moving:
                c_all[k, i] = -dt * r2[k, i]

    # ---- model: Jd, G1, P' = M_a diag(P / b^2) M_a / dt^2, Qbar = diag(Qd) (+) Qv
    for i in range(m):
        for j in range(nv):
            Jd[i, j] = J[i, j] * dt
            G1[i, j] = 0.5 * Jd[i, j]
    for i in range(nv):
        for j in range(i, nv):
            Ma[i, j] = M[i, j]
            Ma[j, i] = M[i, j]
        Ma[i, i] += rotor[i]
    has_friction = cfg_i[I_FRICTION] != 0
    Pp[:, :] = 0.0
    if has_friction:  # B⁻¹ = diag(1/b) N, P' = Nᵀ diag(P / b²) N
        if not _friction_model(Ma, friction, dt, zoh, Jd, N, G1, friction_work):
            return NOT_POSITIVE_DEFINITE
        for k in range(nv):
            y = Y[k]
            n = N[k]
            d = P[k] / (gain[k] * gain[k])
            for j in range(nv):
                y[j] = d * n[j]
        _gemm_t(Pp, N, 0, 0, Y, 0, nv, nv, nv, 1.0, False)
        for i in range(nv):  # exactly symmetric
            for j in range(i + 1, nv):
                t = 0.5 * (Pp[i, j] + Pp[j, i])
                Pp[i, j] = t
                Pp[j, i] = t
    else:
        scale = 1.0 / (dt * dt)
        for i in range(nv):  # T-free: Y = M_a diag(d)
            for k in range(nv):
                Y[i, k] = Ma[i, k] * (P[k] / (gain[k] * gain[k]) * scale)
        _gemm(Pp, 0, Y, 0, 0, Ma, 0, nv, nv, nv, 1.0)
        for i in range(nv):  # exactly symmetric
            for j in range(i + 1, nv):
                Pp[j, i] = Pp[i, j]
    Qv[:, :] = 0.0
    for k in range(p):
        for i in range(nv):
            a = J[k, i] * Q22[k]
            if a != 0.0:
                for j in range(nv):
                    Qv[i, j] += a * J[k, j]
    for i in range(nv):
        Qv[i, i] += W[i]
    for i in range(nv):  # exactly symmetric, once here rather than in every pass
        for j in range(i + 1, nv):
            t = 0.5 * (Qv[i, j] + Qv[j, i])
            Qv[i, j] = t
            Qv[j, i] = t

    # ---- Riccati: warm passes from (R0, h0) (warm mode; with the stationary terminal
    # cost, at the window's last sample), then the preview sweep j = N..1 from 0 or
    # from that terminal (R, h). One loop: the pass is inlined once.
    terminal = preview and cfg_i[I_TERMINAL] != 0
    warm_count = cfg_i[I_ITERATIONS] if (terminal or not preview) else 0
    sweep_count = samples - 1 if preview else 0
    if warm_count > 0:
        _copy2(R0, R_out)
        _copy1(h0, h_out)
    else:
        R_out[:, :] = 0.0
        h_out[:] = 0.0
    # Buffers. Warm mode and the plain preview ping-pong between (R_out, h_out) and
    # (R_b, h_b), the result copied into (R_out, h_out) after an odd count. With a
    # terminal cost (servo_step checks warm_count >= 1 and sweep_count >= 1): the warm
    # passes ping-pong the same way and their result is put in (R_out, h_out) at
    # n == warm_count; from then on (R_out, h_out) is final (the carried warm state)
    # and only read, by the first sweep pass, which writes (A, h_c); the sweep then
    # ping-pongs between (A, h_c) and (R_b, h_b). After the loop (R_cur, h_cur) is
    # what the control uses in every mode.
    h_c = nxv[6]
    R_cur, h_cur, R_nxt, h_nxt = R_out, h_out, R_b, h_b
    for n in range(warm_count + sweep_count):
        if terminal and n == warm_count:
            if warm_count % 2 == 1:
                _copy2(R_b, R_out)
                _copy1(h_b, h_out)
            R_cur, h_cur, R_nxt, h_nxt = R_out, h_out, A, h_c
        k = samples - 1 if n < warm_count else samples - 1 - (n - warm_count)
        if not _riccati_pass(
            R_cur,
            h_cur,
            Jd,
            Pp,
            x1_weight,
            Qv,
            G1,
            zoh,
            s_all[k],
            c_all[k],
            moving,
            R_nxt,
            h_nxt,
            work,
            vectors,
        ):
            return NOT_POSITIVE_DEFINITE
        R_cur, h_cur, R_nxt, h_nxt = R_nxt, h_nxt, R_cur, h_cur
        if terminal and n == warm_count:  # never write the warm state again
            R_nxt, h_nxt = R_b, h_b
    if not terminal and (warm_count + sweep_count) % 2 == 1:
        _copy2(R_b, R_out)
        _copy1(h_b, h_out)
        R_cur, h_cur = R_out, h_out
    if terminal:  # the sweep's R for the diagnostics, after J_A in ``out``
        tail = 3 * nv + m + m * nv
        for i in range(nx):
            for j in range(nx):
                out[tail + i * nx + j] = R_cur[i, j]
    # the stationary costate is a warm-mode option (the fast path is not built for a
    # terminal cost with it; the plain preview has no stationary problem)
    stationary = not preview and cfg_i[I_STATIONARY] != 0
    if not _factor(R_cur, Jd, G1, zoh, Pp, work, stationary):
        return NOT_POSITIVE_DEFINITE
    if stationary:
        if _stationary_costate(
            R_out, Jd, G1, zoh, s_all[0], c_all[0], moving, h_b, work, vectors, K, A
        ):
            _copy1(h_b, h_out)
        else:
            status |= COSTATE_SINGULAR

    # ---- control (11): u' = −S'⁻¹ Γ'ᵀ (R (Φ z + c) + h), u = B⁻¹ u'
    w, g, y = vectors[0], vectors[1], vectors[2]
    for i in range(m):
        t = z[i] + c_all[0, i]
        for j in range(nv):
            t += Jd[i, j] * z[m + j]
        Phiz[i] = t
    for j in range(nv):
        Phiz[m + j] = z[m + j] + c_all[0, m + j]
    for i in range(nx):
        w[i] = h_cur[i]
    _vecmat(w, Phiz, R_cur, nx, nx)  # w = h + R Φz (R symmetric)
    for i in range(nv):
        g[i] = w[m + i]
    if zoh:
        for k in range(m):
            for i in range(nv):
                g[i] += G1[k, i] * w[k]
    _forward_vector(C, g, y)
    _backward_vector(C, y, g)  # g = S'⁻¹ Γ'ᵀ w
    # u = −B⁻¹ g, B⁻¹ = diag(1/b) M_a / dt (with friction diag(1/b) N);
    # u_a = (n + g + (V + C_a) v) / b + u (eq. 5)
    for i in range(nv):
        t = 0.0
        if has_friction:
            for j in range(nv):
                t += N[i, j] * g[j]
            u = -t / gain[i]
        else:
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
