r"""The stages of one servo step, each inlined into the kernel (:mod:`.servo`).

In order (the numpy reference's modules in brackets):

1. :func:`coordinates`: x1A and J_A (eq. 15, 16; :class:`cartesian_lq.coordinates.
   CoordinateMap`), the error z = [x1A − r1, q̇];
2. :func:`linear_terms`: r2 in chart coordinates, s and c of every sample (eq. 17, 18);
3. :func:`model`: Jd = J_A dt, G1, P' and Qbar's velocity block, with the friction model
   (:mod:`cartesian_lq.state_space`);
4. :func:`riccati`: the warm passes (eq. 12-14) or the preview sweep, the factor of S'
   the control uses, the stationary costate (:mod:`cartesian_lq.lq`);
5. :func:`control`: u' (eq. 11), u = B⁻¹ u', the feedback linearisation (eq. 5) and the
   saturation.

Each stage takes the views it reads and writes (made once by ``servo_step`` from
:mod:`cartesian_lq._compiled.layout`) and is inlined at numba's IR level
(``inline="always"``: no call of twenty arguments); the big sub-kernels they call (a
Riccati pass, the factor of S', the friction model, the dense loops) are compiled once and called.
"""

from __future__ import annotations

from .dense import backward_vector, compiled, copy1, copy2, forward_vector, gemm, gemm_t, vecmat
from .friction import friction_model
from .layout import EXTRA_JOINT, I_COMPONENTS, I_EXTRA, I_KIND, I_P, KIND_POSE
from .orientation import angles, inverse_rate_map, rate_map, wrap
from .riccati import costate_rhs, factor, gain_rows, riccati_pass, stationary_costate


@compiled(inline="always")
def coordinates(
    H, J_frame, H_extra, J_extra, q, v, ref_position, ref_rotation, chart, cfg_i, frame, x1, J, z
):
    """x1A, J_A (eq. 15, 16) and z = [x1A − r1, q̇] of sample 0; False at a chart singularity.

    ``frame`` = (Rb, tb, extra_reference, Jlin, Jang, rotation, E, position, angles,
    reference_angles): the world -> base rotation and translation, the extra
    coordinates' references, and scratch. The tracked frame's pose and Jacobian are
    taken into the base frame; a pose task's angles and their rate map E (J_A's
    angular rows E⁻¹ J_ω) are those of ``chart``; extra rows are joint positions or
    relative positions of two frames along a base axis. Angle errors are wrapped.
    """
    Rb, tb, extra_reference, Jlin, Jang, rotation, E, position, angles_, reference_angles = frame
    m, nv = J.shape
    p = cfg_i[I_P]
    kind = cfg_i[I_KIND]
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
        angles(rotation, chart, angles_)
        if not inverse_rate_map(angles_, chart, E):
            return False
        for i in range(3):
            x1[i] = position[i]
            x1[3 + i] = angles_[i]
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
        angles(ref_rotation[0], chart, reference_angles)
        for i in range(3):
            z[i] = x1[i] - ref_position[0, i]
            z[3 + i] = wrap(x1[3 + i] - reference_angles[i])
    else:
        for i in range(p):
            z[i] = x1[i] - ref_position[0, i]
    for r in range(m - p):
        z[p + r] = x1[p + r] - extra_reference[r]
    for j in range(nv):
        z[m + j] = v[j]
    return True


@compiled(inline="always")
def linear_terms(ref_velocity, ref_rotation, chart, pose, moving, dt, Q22, J, E, angles_, r2, s, c):
    """r2 in chart coordinates, then s and c of every sample; False at a chart singularity.

    A pose task's angular reference velocity becomes angle rates E⁻¹ ω in the sample's
    own angles (:func:`~cartesian_lq._compiled.orientation.rate_map`: E⁻¹ from the
    rotation, without the angles). s = [0, −J_Aᵀ Q22 r2] (the cross term of eq. 17)
    and, with the moving model, c = [−dt r2, 0] (the reference's own motion over the
    sample, eq. 18); both (samples, nx), rows zeroed first.
    """
    samples, p = r2.shape
    m, nv = J.shape
    for k in range(samples):
        for i in range(p):
            r2[k, i] = ref_velocity[k, i]
        if pose:
            if not rate_map(ref_rotation[k], chart, angles_, E):
                return False
            for i in range(3):
                r2[k, 3 + i] = (
                    E[i, 0] * ref_velocity[k, 3]
                    + E[i, 1] * ref_velocity[k, 4]
                    + E[i, 2] * ref_velocity[k, 5]
                )
    s[:, :] = 0.0
    c[:, :] = 0.0
    for k in range(samples):
        for i in range(p):
            weighted = -r2[k, i] * Q22[i]
            for j in range(nv):
                s[k, m + j] += weighted * J[i, j]
            if moving:
                c[k, i] = -dt * r2[k, i]
    return True


@compiled(inline="always")
def acceleration_terms(flags, dt, Q22, J, v, r2, previous, zoh, ds, dc, c0, a):
    """The accelerating model's a = ṙ2 − J̇q̇, its growth terms ds, dc, and c0's dt²/2 a.

    ``flags`` = I_ACCELERATION's bits (2: the reference's acceleration, 4: the drift, 8:
    the second-order estimate, 16: ṙ2 from the next sample); ``r2`` = this sample's
    (and with bit 16 the next one's) r2 in chart coordinates, shape (samples, p);
    ``previous`` = (the samples of this chart before this one: 0, 1 or 2, the last
    one's r2 (p,) and J_A (m, nv), the one before's r2 (p,) and task rows of J_A (p,
    nv)). With x = r2 and J over the task rows, ẋ(k) ≈ (3 x(k) − 4 x(k−1) + x(k−2)) /
    (2 dt) (second order, with bit 8 and two samples), else (x(k) − x(k−1)) / dt; with
    bit 16 ṙ2 ≈ (r2(k+1) − r2(k)) / dt, also at the first sample; J̇q̇ ≈ J̇ q̇(k)
    (:func:`cartesian_lq.controller.numpy_step._task_acceleration`); the backward
    differences are 0 without a previous sample. ds = −[0; dt Jᵀ Q22 a], dc = −[dt² a;
    0]; with the zero-order hold c0 −= dt²/2 a
    (:func:`~cartesian_lq.controller.numpy_step._slope_terms`).
    """
    count, r2_1, J_1, r2_2, J_2 = previous
    m, nv = J.shape
    p = Q22.shape[0]
    second = count >= 2 and (flags & 8) != 0
    forward = (flags & 16) != 0 and (flags & 2) != 0
    for i in range(p):
        t = 0.0
        if forward:
            t += (r2[1, i] - r2[0, i]) / dt
        if count >= 1:
            if (flags & 2) and not forward:
                if second:
                    t += (1.5 * r2[0, i] - 2.0 * r2_1[i] + 0.5 * r2_2[i]) / dt
                else:
                    t += (r2[0, i] - r2_1[i]) / dt
            if flags & 4:
                d = 0.0
                if second:
                    for j in range(nv):
                        d += (1.5 * J[i, j] - 2.0 * J_1[i, j] + 0.5 * J_2[i, j]) * v[j]
                else:
                    for j in range(nv):
                        d += (J[i, j] - J_1[i, j]) * v[j]
                t -= d / dt
        a[i] = t
    for i in range(m + nv):
        ds[i] = 0.0
        dc[i] = 0.0
    for i in range(p):
        weighted = -(dt * a[i]) * Q22[i]
        for j in range(nv):
            ds[m + j] += weighted * J[i, j]
        dc[i] = -(dt * dt) * a[i]
        if zoh:
            c0[i] -= (0.5 * dt * dt) * a[i]


@compiled(inline="always")
def keep_samples(chart, count, r2, previous, out):
    """This sample's r2 and J_A, and the last one's, into the output block (the next step's).

    ``previous`` = (its r2 (p,), its J_A (m, nv)); ``out`` = (r2, r2_before, J_before,
    valid) of the output block: r2(k), r2(k−1), the task rows of J(k−1) (J(k) is the
    block's J_A) and valid = [1 + chart, 1 + chart if there is a sample k−1 in this
    chart, else 0] (``count`` >= 1; the sample k−1 zero without one).
    """
    r2_1, J_1 = previous
    r2_out, r2_before, J_before, valid = out
    p, nv = J_before.shape
    for i in range(p):
        if count >= 1:
            r2_before[i] = r2_1[i]
            for j in range(nv):
                J_before[i, j] = J_1[i, j]
        else:
            r2_before[i] = 0.0
            for j in range(nv):
                J_before[i, j] = 0.0
        r2_out[i] = r2[0, i]
    valid[0] = chart + 1.0
    valid[1] = chart + 1.0 if count >= 1 else 0.0


@compiled(inline="always")
def model(J, M, floats, zoh, has_friction, Jd, G1, Ma, N, Y, Pp, Qv, F):
    """Jd, G1, P' and Qbar's velocity block Qv; False if the friction model fails.

    ``floats`` = (dt, rotor, P, gain, friction, W, Q22). Jd = J_A dt, G1 = Jd / 2
    (Γ' = [[G1], [I]] of the zero-order hold), M_a = M + J_a (M's upper triangle read).
    Without friction P' = M_a diag(P / b²) M_a / dt²; with it
    (:func:`~cartesian_lq._compiled.friction.friction_model`, N and G1 = Jd g)
    P' = Nᵀ diag(P / b²) N. Qv = J_Aᵀ Q22 J_A + W (eq. 17). P' and Qv are made exactly
    symmetric. ``F`` holds the friction model's 7 work blocks.
    """
    dt, rotor, P, gain, friction, W, Q22 = floats
    m, nv = J.shape
    p = Q22.shape[0]
    for i in range(m):
        for j in range(nv):
            Jd[i, j] = J[i, j] * dt
            G1[i, j] = 0.5 * Jd[i, j]
    for i in range(nv):
        for j in range(i, nv):
            Ma[i, j] = M[i, j]
            Ma[j, i] = M[i, j]
        Ma[i, i] += rotor[i]
    Pp[:, :] = 0.0
    if has_friction:  # B⁻¹ = diag(1/b) N, P' = Nᵀ diag(P / b²) N
        if not friction_model(Ma, friction, dt, zoh, Jd, N, G1, F):
            return False
        for k in range(nv):
            y = Y[k]
            n = N[k]
            d = P[k] / (gain[k] * gain[k])
            for j in range(nv):
                y[j] = d * n[j]
        gemm_t(Pp, N, 0, 0, Y, 0, nv, nv, nv, 1.0, False)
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
        gemm(Pp, 0, Y, 0, 0, Ma, 0, nv, nv, nv, 1.0)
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
    return True


@compiled(inline="always")
def riccati(
    counts, flags, R0, h0, R_out, h_out, R_sweep, buffers, model_, s, c, work, vectors, K, slope
):
    """The Riccati passes of the step, then S' factored for the control: (status, R, h).

    ``counts`` = (warm passes, sweep passes, the sample the warm passes are at);
    ``flags`` = (zoh, moving, terminal, stationary); ``buffers`` = (R_b, h_b, A, h_c);
    ``model_`` = (Jd, Pp, x1_weight, Qv, G1). Warm passes (eq. 12-14) from (R0, h0) at
    that sample (warm mode: the current one, 0; with a preview's stationary terminal
    cost: the window's end, N), then the preview sweep
    j = N..1 from R(N) = 0 or from that terminal (R, h); one loop, so that the pass is
    compiled once. Then S' = C Cᵀ of the final R (and X, for the stationary costate
    (I − A_clᵀ) h = A_clᵀ R c + s of warm mode). The status is 0,
    ``NOT_POSITIVE_DEFINITE`` (4) or ``COSTATE_SINGULAR`` (8).

    Buffers: warm mode and the plain preview ping-pong between (R_out, h_out) and
    (R_b, h_b), the result copied into (R_out, h_out) after an odd count. With a
    terminal cost (``servo_step`` checks both counts >= 1) the warm passes ping-pong
    the same way and their result is put in (R_out, h_out) at n == warm count; from
    then on (R_out, h_out) is final (the carried warm state) and only read, by the
    first sweep pass, which writes (A, h_c); the sweep then ping-pongs between (A, h_c)
    and (R_b, h_b), and the R it ends with goes to ``R_sweep`` (the diagnostics').

    ``slope`` = (accelerating, g0, g_out, g_b, ds, dc, λ): the accelerating model's warm
    passes (warm mode only; :func:`cartesian_lq.lq.accelerating_passes`): before each
    pass h += g (the costate one sample along), after it g ← A_clᵀ(λ g + R dc) + ds with
    the pass's factor; g ping-pongs between g_out and g_b, and h_out ends as h + g.
    """
    warm_count, sweep_count, warm_sample = counts
    zoh, moving, terminal, stationary = flags
    R_b, h_b, A, h_c = buffers
    Jd, Pp, x1_weight, Qv, G1 = model_
    accelerating, g0, g_out, g_b, ds, dc, decay = slope
    samples = s.shape[0]
    nx = h_out.shape[0]
    if warm_count > 0:
        copy2(R0, R_out)
        copy1(h0, h_out)
        if accelerating:
            copy1(g0, g_out)
    else:
        R_out[:, :] = 0.0
        h_out[:] = 0.0
    R_cur, h_cur, R_nxt, h_nxt = R_out, h_out, R_b, h_b
    g_cur, g_nxt = g_out, g_b
    for n in range(warm_count + sweep_count):
        if terminal and n == warm_count:
            if warm_count % 2 == 1:
                copy2(R_b, R_out)
                copy1(h_b, h_out)
            R_cur, h_cur, R_nxt, h_nxt = R_out, h_out, A, h_c
        k = warm_sample if n < warm_count else samples - 1 - (n - warm_count)
        if accelerating:
            for i in range(nx):
                h_cur[i] += g_cur[i]
        if not riccati_pass(
            R_cur,
            h_cur,
            Jd,
            Pp,
            x1_weight,
            Qv,
            G1,
            zoh,
            s[k],
            c[k],
            moving,
            R_nxt,
            h_nxt,
            work,
            vectors,
        ):
            return 4, R_cur, h_cur
        if accelerating:  # the pass's factor of R_cur is still in work
            w, g, y = vectors[0], vectors[1], vectors[2]
            X = work[4]
            for i in range(nx):
                g_cur[i] *= decay  # read again only as this input
            costate_rhs(R_cur, Jd, G1, zoh, g_cur, dc, True, ds, X, True, work, w, g, y, g_nxt)
            g_cur, g_nxt = g_nxt, g_cur
        R_cur, h_cur, R_nxt, h_nxt = R_nxt, h_nxt, R_cur, h_cur
        if terminal and n == warm_count:  # never write the warm state again
            R_nxt, h_nxt = R_b, h_b
    if not terminal and (warm_count + sweep_count) % 2 == 1:
        copy2(R_b, R_out)
        copy1(h_b, h_out)
        R_cur, h_cur = R_out, h_out
        if accelerating:
            copy1(g_b, g_out)
    if accelerating:  # warm mode: h_cur is h_out
        for i in range(nx):
            h_out[i] += g_out[i]
    if terminal:
        copy2(R_cur, R_sweep)
    if not factor(R_cur, Jd, G1, zoh, Pp, work):
        return 4, R_cur, h_cur
    if stationary:
        gain_rows(R_cur, Jd, G1, zoh, work)
        if not stationary_costate(R_out, Jd, G1, zoh, s[0], c[0], moving, h_b, work, vectors, K, A):
            return 8, R_cur, h_cur
        copy1(h_b, h_out)
    return 0, R_cur, h_cur


@compiled(inline="always")
def control(z, c0, R, h, model_, C, inputs, limits, vectors, outputs):
    """The control (eq. 11) u' = −S'⁻¹ Γ'ᵀ (R (Φ z + c) + h), u = −B⁻¹ u', u_a (eq. 5).

    ``model_`` = (Jd, G1, zoh, has_friction, Ma, N); ``inputs`` = (nle, v);
    ``limits`` = (dt, gain, friction, limit); ``vectors`` = (w, g, y, Phiz);
    ``outputs`` = (u_a, u, error, saturated). B⁻¹ = diag(1/b) M_a / dt (with friction
    diag(1/b) N); u_a = (n + g + (V + C_a) q̇) / b + u, clipped to ±limit (flagged 1.0).
    The error output is z's x1 block.
    """
    Jd, G1, zoh, has_friction, Ma, N = model_
    nle, v = inputs
    dt, gain, friction, limit = limits
    w, g, y, Phiz = vectors
    u_a, u_out, error, saturated = outputs
    m, nv = Jd.shape
    nx = m + nv
    for i in range(m):
        t = z[i] + c0[i]
        for j in range(nv):
            t += Jd[i, j] * z[m + j]
        Phiz[i] = t
    for j in range(nv):
        Phiz[m + j] = z[m + j] + c0[m + j]
    for i in range(nx):
        w[i] = h[i]
    vecmat(w, Phiz, R, nx, nx)  # w = h + R Φz (R symmetric)
    for i in range(nv):
        g[i] = w[m + i]
    if zoh:
        for k in range(m):
            for i in range(nv):
                g[i] += G1[k, i] * w[k]
    forward_vector(C, g, y)
    backward_vector(C, y, g)  # g = S'⁻¹ Γ'ᵀ w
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
        u_a[i] = clipped
        u_out[i] = u
        saturated[i] = 1.0 if clipped != command else 0.0
    for i in range(m):
        error[i] = z[i]
