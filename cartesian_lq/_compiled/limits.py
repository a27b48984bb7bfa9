r"""The joint-speed window of the next sample, and whether a step's command keeps to it.

Both implementations of the servo step call :func:`velocity_window` (the compiled path
compiled, the numpy reference its ``py_func``): one formula in one place.

With the model of the step (eq. 7) the position of the next sample does not depend on
the command, q(k+1) = q + dt q̇, and the command sets the velocity of the next sample,
q̇(k+1) = q̇ + u' (u' = Γ₂ u, Γ's velocity block). The limits are therefore a window
lo <= q̇(k+1) <= hi per joint:

* speed: |q̇(k+1)| <= q̇_max (the URDF's velocity limit);
* position with a braking margin: from q(k+1) at speed q̇(k+1) the joint must still stop
  before its limit with the deceleration a it can count on. Braking from v by a per
  sample covers dt (v + (v − a dt) + ...) <= dt v + v² / (2a), so with the distance
  d = q_max − q(k+1) the speed towards the limit is bounded by
  dt v + v² / (2a) <= d, i.e. v <= √(a² dt² + 2 a d) − a dt (→ d / dt for a → ∞, 0 for
  a = 0). Past the limit (d < 0) the window asks to move back, v <= d / dt.

The deceleration counted on is a fraction ``braking`` of what the torque left over by
the feedback linearisation gives on the joint alone,
a = braking |b| (u_max − |u_a0|)⁺ / (M_ii + J_a,i), u_a0 = (n + g + (V + C_a) q̇) / b
(eq. 5 with u = 0): the coupling through M's off-diagonal terms is what the fraction is
for. A window that the speed limit and the position margin make empty (a joint past its
limit faster than it may move back) is put at the speed limit nearest the way back.
"""

from __future__ import annotations

import math

from .dense import compiled

# rows of the limit table (shape (TABLE_ROWS, nv)); row SETTINGS holds dt, braking
T_LOWER, T_UPPER, T_SPEED, T_GAIN, T_FRICTION, T_LIMIT, T_ROTOR, T_SETTINGS = range(8)
TABLE_ROWS = 8


@compiled
def velocity_window(q, v, M, nle, table, window):
    """The window lo <= q̇(k+1) <= hi of every joint into ``window`` (2, nv).

    Args:
        q: configuration, (nv,) [rad or m].
        v: joint velocity, (nv,) [rad/s or m/s].
        M: mass matrix (its diagonal read), (nv, nv).
        nle: n + g, (nv,) [N m].
        table: the limit table (:data:`TABLE_ROWS`, max(nv, 2)): position limits, speed limits,
            gain, friction V + C_a, command limits, rotor inertia; row ``T_SETTINGS``
            = (dt [s], braking fraction, ...). Infinite limits are allowed.
        window: output, rows (lo, hi) [rad/s or m/s].
    """
    nv = q.shape[0]
    dt = table[T_SETTINGS, 0]
    braking = table[T_SETTINGS, 1]
    for i in range(nv):
        gain = abs(table[T_GAIN, i])
        limit = table[T_LIMIT, i]
        speed = table[T_SPEED, i]
        bias = abs((nle[i] + table[T_FRICTION, i] * v[i]) / table[T_GAIN, i])
        inertia = M[i, i] + table[T_ROTOR, i]
        if math.isinf(limit):
            a = math.inf
        else:
            a = braking * gain * max(limit - bias, 0.0) / inertia
        q_next = q[i] + dt * v[i]
        hi = min(speed, _stopping_speed(table[T_UPPER, i] - q_next, a, dt))
        lo = max(-speed, -_stopping_speed(q_next - table[T_LOWER, i], a, dt))
        if hi < -speed:
            hi = -speed
        if lo > speed:
            lo = speed
        if lo > hi:  # both margins violated at once: the middle of the two
            lo = hi = 0.5 * (lo + hi)
        window[0, i] = lo
        window[1, i] = hi


@compiled(inline="always")
def _stopping_speed(distance, a, dt):
    """The highest speed towards a limit ``distance`` away that still stops before it."""
    if math.isinf(distance):
        return math.inf
    if distance < 0.0:
        return distance / dt
    if math.isinf(a):
        return distance / dt
    return math.sqrt(a * a * dt * dt + 2.0 * a * distance) - a * dt


@compiled
def admissible(q, v, M, nle, change, scale, saturated, table, window):
    """Whether the unconstrained command keeps every limit; fills ``window`` as above.

    ``scale * change`` is u' (nv,) [rad/s] (the compiled step holds −u'),
    ``saturated`` the step's clipping flags (nonzero where the command was clipped).
    True when no flag is set and every q̇ + u' lies in its window: the unconstrained
    command is then the solution of the constrained problem (convex, its minimiser
    admissible).
    """
    velocity_window(q, v, M, nle, table, window)
    for i in range(q.shape[0]):
        if saturated[i] != 0.0:
            return False
        v_next = v[i] + scale * change[i]
        if not (window[0, i] <= v_next <= window[1, i]):
            return False
    return True


# ------------------------------------------------------------------ the QP's terms
TORQUE_BIT, SPEED_BIT, POSITION_BIT = 1, 2, 4
INFINITE = 1e30
"""daqp's infinity: bounds are clamped to ±INFINITE."""


def qp_buffer_size(nv):
    """Floats of the QP buffer: S' and Γ₂⁻¹ (nv² each), x*, f (nv), bounds (2 nv each), u_a0."""
    return 2 * nv * nv + 7 * nv


@compiled(inline="always")
def qp_views(buffer, nv):
    """(S', Γ₂⁻¹, x*, f, lower, upper, u_a0): views of the QP buffer (:func:`qp_buffer_size`)."""
    n2 = nv * nv
    S = buffer[:n2].reshape((nv, nv))
    B_inv = buffer[n2 : 2 * n2].reshape((nv, nv))
    o = 2 * n2
    x_star = buffer[o : o + nv]
    f = buffer[o + nv : o + 2 * nv]
    lower = buffer[o + 2 * nv : o + 4 * nv]
    upper = buffer[o + 4 * nv : o + 6 * nv]
    u_a0 = buffer[o + 6 * nv : o + 7 * nv]
    return S, B_inv, x_star, f, lower, upper, u_a0


@compiled
def qp_bounds(nle, v, table, window, buffer):
    """u_a0 (eq. 5, u = 0) and the bounds: first the window on x = u', then the torque rows.

    lower/upper[:nv] = window − q̇ (simple bounds on x), [nv:] = ∓u_max − u_a0 (on
    Γ₂⁻¹ x), clamped to ±:data:`INFINITE`.
    """
    nv = v.shape[0]
    _, _, _, _, lower, upper, u_a0 = qp_views(buffer, nv)
    for i in range(nv):
        u_a0[i] = (nle[i] + table[T_FRICTION, i] * v[i]) / table[T_GAIN, i]
        limit = table[T_LIMIT, i]
        lower[i] = max(window[0, i] - v[i], -INFINITE)
        upper[i] = min(window[1, i] - v[i], INFINITE)
        lower[nv + i] = max(-limit - u_a0[i], -INFINITE)
        upper[nv + i] = min(limit - u_a0[i], INFINITE)


@compiled
def qp_terms(C, B_rows, row_scale, minus_x, nle, v, table, window, buffer):
    """The QP from the compiled step's work: S' = C Cᵀ, Γ₂⁻¹, x* = −g, f = −S' x*, bounds.

    C: the lower Cholesky factor of S' (only its lower triangle read); B_rows: M_a (or N
    under friction), Γ₂⁻¹ = diag(1 / (row_scale b)) B_rows with row_scale = dt (or 1).
    """
    nv = v.shape[0]
    qp_bounds(nle, v, table, window, buffer)
    S, B_inv, x_star, f, _, _, _ = qp_views(buffer, nv)
    for i in range(nv):
        x_star[i] = -minus_x[i]
        scale = 1.0 / (row_scale * table[T_GAIN, i])
        for j in range(nv):
            B_inv[i, j] = B_rows[i, j] * scale
        for j in range(i + 1):
            t = 0.0
            for k in range(j + 1):
                t += C[i, k] * C[j, k]
            S[i, j] = t
            S[j, i] = t
    for i in range(nv):
        t = 0.0
        for j in range(nv):
            t += S[i, j] * x_star[j]
        f[i] = -t


@compiled
def qp_finish(x, buffer, table, window, v, tolerance, out):
    """The command of the velocity change ``x`` and its active limits into ``out`` (4, nv).

    Rows: u_a = clip(u_a0 + Γ₂⁻¹ x) (the clip removes the solver's round-off), u =
    u_a − u_a0, the torque flag (1.0 at ±u_max), the limit bits (TORQUE, SPEED,
    POSITION as floats). A bound counts as active within ``tolerance`` × max(1, |bound|);
    a window bound at the speed limit is SPEED, any other POSITION.
    """
    nv = v.shape[0]
    _, B_inv, _, _, _, _, u_a0 = qp_views(buffer, nv)
    for i in range(nv):
        t = 0.0
        for j in range(nv):
            t += B_inv[i, j] * x[j]
        limit = table[T_LIMIT, i]
        command = u_a0[i] + t
        clipped = min(max(command, -limit), limit)
        out[0, i] = clipped
        out[1, i] = clipped - u_a0[i]
        bits = 0
        if abs(clipped) >= limit * (1.0 - tolerance):
            bits |= TORQUE_BIT
        v_next = v[i] + x[i]
        speed = table[T_SPEED, i]
        for side in range(2):
            bound = window[side, i]
            margin = tolerance * max(1.0, abs(bound))
            at = v_next <= bound + margin if side == 0 else v_next >= bound - margin
            if at:
                if abs(abs(bound) - speed) <= margin:
                    bits |= SPEED_BIT
                else:
                    bits |= POSITION_BIT
        out[2, i] = 1.0 if bits & TORQUE_BIT else 0.0
        out[3, i] = bits
