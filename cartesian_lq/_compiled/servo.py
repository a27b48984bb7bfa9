r"""The compiled servo step: :func:`servo_step`, its status bits and its entry checks.

:class:`cartesian_lq.CartesianLQController` with ``implementation="compiled"`` (the default)
runs Pinocchio, then one call of :func:`servo_step`, which does everything the plain
numpy oracle (``implementation="numpy"``) does in :mod:`cartesian_lq.lq`,
:mod:`cartesian_lq.state_space` and :mod:`cartesian_lq.coordinates`, in the stages of
:mod:`cartesian_lq._compiled.stages`. The tests check that both give the same torques
step by step (``tests/test_fast_path.py``).

Structure exploited (the numpy step builds the dense matrices):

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

The work array and the output block are cut as :mod:`cartesian_lq._compiled.layout`
declares. For any of the first three status bits the caller redoes the step with the
numpy implementation, so that errors and fallbacks are exactly the numpy step's.
"""

from __future__ import annotations

from . import layout as L
from .barrier import barrier_shift
from .dense import all_finite, compiled
from .layout import (
    EXTRA_JOINT,
    I_ACCELERATION,
    I_BARRIER,
    I_EXTRA,
    I_FRAMES,
    I_FRICTION,
    I_ITERATIONS,
    I_KIND,
    I_M,
    I_MOVING,
    I_NV,
    I_P,
    I_PREFERRED,
    I_PREVIEW,
    I_SAMPLES,
    I_STATIONARY,
    I_SWEEP_COSTATE,
    I_TERMINAL,
    I_ZOH,
    KIND_POSE,
    float_views,
    output_extents,
    output_views,
    packed_extents,
    packed_views,
    rows_v_views,
    rows_x_views,
    size_vector,
)
from .orientation import switch_chart
from .preview import costate_sweep
from .stages import (
    acceleration_terms,
    control,
    coordinates,
    keep_samples,
    linear_terms,
    model,
    riccati,
)
from .views import view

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


@compiled(inline="always")
def _configuration_fits(cfg_i):
    """Whether the integer configuration is consistent.

    It has its extra rows; they index joints (< nv), frame slots (< frames, or −1 for
    the tip) and axes (< 3) that exist; a terminal cost has at least one warm pass and
    one sweep pass.
    """
    if cfg_i.shape[0] < I_EXTRA:
        return False
    m, p, nv = cfg_i[I_M], cfg_i[I_P], cfg_i[I_NV]
    frames, samples = cfg_i[I_FRAMES], cfg_i[I_SAMPLES]
    if m < p or p < 1 or nv < 1 or samples < 1 or frames < 0:
        return False
    if cfg_i.shape[0] < I_EXTRA + 4 * (m - p):
        return False
    if (cfg_i[I_TERMINAL] != 0 or cfg_i[I_SWEEP_COSTATE] != 0) and (
        samples < 2 or cfg_i[I_ITERATIONS] < 1
    ):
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
    """One control step after Pinocchio; returns the status bits (0: all as asked).

    Args:
        H: world placement of the tracked frame, (4, 4).
        J_frame: its LOCAL_WORLD_ALIGNED Jacobian, (6, nv).
        q: configuration, (nv,) [rad].
        v: joint velocity, (nv,) [rad/s].
        M: mass matrix (upper triangle read), (nv, nv).
        nle: n + g, (nv,) [N m].
        prev: the previous step's output block, whose R and h are the warm start
            (``out`` itself when no warm start is read: the plain preview).
        out: this step's output block (:data:`~cartesian_lq._compiled.layout.OUTPUT`).
        chart: 0 Z-Y-Z, 1 roll-pitch-yaw, plus ``CHART_FIXED`` to keep it.
        cfg_i: integer configuration (the ``I_*`` offsets of the layout).
        ws: the work array (:data:`~cartesian_lq._compiled.layout.PACKED`): the float
            configuration, the extra frames' placements and Jacobians, the reference
            samples, the scratch space.

    Few arguments: numba's dispatch costs per argument. The sizes and the
    configuration's indices are checked here, once; the stages check none.
    """
    if not _configuration_fits(cfg_i):
        return WRONG_SIZES
    sizes = size_vector(cfg_i)
    nv = sizes[3]
    block = output_extents(sizes)[1]
    if not (
        ws.shape[0] >= packed_extents(sizes)[1]
        and q.shape[0] == nv
        and v.shape[0] == nv
        and nle.shape[0] == nv
        and M.shape[0] == nv
        and M.shape[1] == nv
        and J_frame.shape[0] == 6
        and J_frame.shape[1] == nv
        and prev.shape[0] >= block
        and out.shape[0] >= block
    ):
        return WRONG_SIZES
    pose = cfg_i[I_KIND] == KIND_POSE
    preview = cfg_i[I_PREVIEW] != 0
    P = packed_views(ws, sizes)
    cfg_f = P[L.P_cfg_f]
    Fv = float_views(cfg_f, sizes)
    if chart >= CHART_FIXED:
        chart -= CHART_FIXED
    elif pose and switch_chart(
        H,
        chart,
        cfg_i[I_PREFERRED],
        Fv[L.F_chart_row],
        Fv[L.F_chart_policy],
    ):
        return CHART_SWITCH
    # the reference block (positions, rotations, velocities) is contiguous; rotations
    # are zero (never written) without orientation
    extents = packed_extents(sizes)[0]
    start, last = extents[L.P_ref_position][0], extents[L.P_ref_velocity]
    if not (
        all_finite(q) and all_finite(v) and all_finite(ws[start : last[0] + last[1] * last[2]])
    ):
        return NON_FINITE

    # ---- the views (the layout's blocks; row slices of WX, WV, cheaper than reshapes)
    H_extra = P[L.P_H_extra]
    J_extra = P[L.P_J_extra]
    ref_position = P[L.P_ref_position]
    ref_rotation = P[L.P_ref_rotation]
    ref_velocity = P[L.P_ref_velocity]
    Xv = rows_x_views(P[L.P_WX], sizes)
    Vv = rows_v_views(P[L.P_WV], sizes)
    Ov = output_views(out, sizes)
    # of the previous block only what the step reads: the warm start (R, h), and for the
    # accelerating model g, the last two samples and their valid flags (the extents as declared)
    Oe = output_extents(sizes)[0]
    prev_R = view(prev, Oe[L.O_R][0], (Oe[L.O_R][1], Oe[L.O_R][2]))
    prev_h = view(prev, Oe[L.O_h][0], (Oe[L.O_h][1],))
    W3 = P[L.P_W3]
    x1 = P[L.P_x1]
    s_all, c_all = Xv[L.X_s], Xv[L.X_c]
    J = Ov[L.O_J_A]
    R_out, h_out = Ov[L.O_R], Ov[L.O_h]
    E = W3[1]
    reference_angles = P[L.P_reference_angles]
    Jd, G1 = Vv[L.V_Jd], Vv[L.V_G1]
    Ma, N = Vv[L.V_Ma], Vv[L.V_N]
    Pp, Qv = Vv[L.V_Pp], Vv[L.V_Qv]
    dt = Fv[L.F_dt][0]
    Q22 = Fv[L.F_Q22]
    gain = Fv[L.F_gain]
    friction = Fv[L.F_friction]
    zoh = cfg_i[I_ZOH] != 0
    moving = cfg_i[I_MOVING] != 0
    has_friction = cfg_i[I_FRICTION] != 0
    z = Xv[L.X_z]
    work = (
        Vv[L.V_AV],
        Xv[L.X_L],
        Vv[L.V_S],
        Vv[L.V_C],
        Xv[L.X_X],
        Vv[L.V_Y],
        Vv[L.V_T],
    )
    vectors = (
        Xv[L.X_w],
        Vv[L.V_g],
        Vv[L.V_y],
        Xv[L.X_b],
        Vv[L.V_h2],
        Xv[L.X_zero],
    )

    # ---- 1. coordinates x1A and J_A, the error z
    frame = (
        Fv[L.F_rotation_world_to_base],
        Fv[L.F_base_translation],
        Fv[L.F_extra_reference],
        Vv[L.V_Jlin],
        Vv[L.V_Jang],
        W3[0],
        E,
        P[L.P_position],
        P[L.P_angles],
        reference_angles,
    )
    if not coordinates(
        H,
        J_frame,
        H_extra,
        J_extra,
        q,
        v,
        ref_position,
        ref_rotation,
        chart,
        cfg_i,
        frame,
        x1,
        J,
        z,
    ):
        return CHART_SINGULAR
    if cfg_i[I_BARRIER] != 0:  # the extra reference moved off the range limits
        barrier_shift(
            q,
            J,
            cfg_i[I_P],
            Fv[L.F_barrier],
            P[L.P_barrier_square],
            P[L.P_barrier_extra],
            P[L.P_barrier_Nt],
            P[L.P_barrier_vectors],
            z,
        )

    # ---- 2. reference velocities in chart coordinates, s and c of every sample
    r2 = P[L.P_r2]
    if not linear_terms(
        ref_velocity,
        ref_rotation,
        chart,
        pose,
        moving,
        dt,
        Q22,
        J,
        E,
        reference_angles,
        r2,
        s_all,
        c_all,
    ):
        return CHART_SINGULAR
    acceleration = cfg_i[I_ACCELERATION]
    if acceleration != 0:  # the accelerating model (warm mode): a, ds, dc; r2, J kept
        # the samples of this chart before this one: the previous block's (r2, J_A) if
        # it was written in this chart, and its own previous sample if that was too
        valid = Oe[L.O_valid][0]
        count = 0
        if prev[valid] == chart + 1:
            count = 2 if prev[valid + 1] == chart + 1 else 1
        r2_1 = view(prev, Oe[L.O_r2][0], (Oe[L.O_r2][1],))
        J_1 = view(prev, Oe[L.O_J_A][0], (Oe[L.O_J_A][1], Oe[L.O_J_A][2]))
        J_2 = view(prev, Oe[L.O_J_before][0], (Oe[L.O_J_before][1], Oe[L.O_J_before][2]))
        acceleration_terms(
            acceleration,
            dt,
            Q22,
            J,
            v,
            r2,
            (count, r2_1, J_1, view(prev, Oe[L.O_r2_before][0], (Oe[L.O_r2_before][1],)), J_2),
            zoh,
            Xv[L.X_ds],
            Xv[L.X_dc],
            c_all[0],
            Xv[L.X_spare],
        )
        keep_samples(
            chart,
            count,
            r2,
            (r2_1, J_1),
            (Ov[L.O_r2], Ov[L.O_r2_before], Ov[L.O_J_before], Ov[L.O_valid]),
        )

    # ---- 3. model: Jd, G1, P', Qbar (the friction model)
    floats = (
        dt,
        Fv[L.F_rotor],
        Fv[L.F_P],
        gain,
        friction,
        Fv[L.F_W],
        Q22,
    )
    F = (
        Vv[L.V_F_cholesky],
        Vv[L.V_F_Y],
        Vv[L.V_F_phi2],
        Vv[L.V_F_phi1],
        Vv[L.V_F_exp],
        Vv[L.V_F_T],
        Vv[L.V_F_U],
    )
    if not model(J, M, floats, zoh, has_friction, Jd, G1, Ma, N, work[5], Pp, Qv, F):
        return NOT_POSITIVE_DEFINITE

    # ---- 4. Riccati: warm passes and/or the preview sweep, S' factored
    terminal = preview and cfg_i[I_TERMINAL] != 0
    # the costate-only preview: warm passes at the window's end, then only h is swept
    costate_only = preview and cfg_i[I_SWEEP_COSTATE] != 0
    warm_count = cfg_i[I_ITERATIONS] if (terminal or costate_only or not preview) else 0
    sweep_count = sizes[6] - 1 if preview and not costate_only else 0
    # the stationary costate is a warm-mode option (the compiled step is not built for a
    # terminal cost with it; the plain preview has no stationary problem)
    stationary = not preview and cfg_i[I_STATIONARY] != 0
    A = Xv[L.X_A]
    status, R_cur, h_cur = riccati(
        (warm_count, sweep_count, sizes[6] - 1 if preview else 0),
        (zoh, moving, terminal, stationary),
        prev_R,
        prev_h,
        R_out,
        h_out,
        Ov[L.O_R_sweep],
        (
            Xv[L.X_R_b],
            Xv[L.X_h_b],
            A,
            Xv[L.X_h_c],
        ),
        (Jd, Pp, Fv[L.F_x1_weight], Qv, G1),
        s_all,
        c_all,
        work,
        vectors,
        Xv[L.X_K],
        (
            acceleration != 0,
            view(prev, Oe[L.O_g][0], (Oe[L.O_g][1],)),
            Ov[L.O_g],
            Xv[L.X_g_b],
            Xv[L.X_ds],
            Xv[L.X_dc],
            Fv[L.F_decay][0],
        ),
    )
    if status == NOT_POSITIVE_DEFINITE:
        return status
    if costate_only:
        h_a, h_b = Xv[L.X_h_b], Xv[L.X_h_c]
        finite, which = costate_sweep(
            R_cur,
            Jd,
            G1,
            zoh,
            work[3],
            s_all,
            c_all,
            moving,
            h_cur,
            Xv[L.X_L],
            Xv[L.X_K],
            A,
            h_a,
            h_b,
            vectors[0],
        )
        if not finite:  # the numpy step redoes it (and falls back to h(N+1))
            return NOT_POSITIVE_DEFINITE
        h_cur = h_a if which == 0 else h_b

    # ---- 5. control (11), feedback linearisation (5), saturation
    control(
        z,
        c_all[0],
        R_cur,
        h_cur,
        (Jd, G1, zoh, has_friction, Ma, N),
        work[3],
        (nle, v),
        (dt, gain, friction, Fv[L.F_limit]),
        (vectors[0], vectors[1], vectors[2], Xv[L.X_Phiz]),
        (
            Ov[L.O_u_a],
            Ov[L.O_u],
            Ov[L.O_error],
            Ov[L.O_saturated],
        ),
    )
    return status
