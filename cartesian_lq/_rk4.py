r"""Compiled (numba) stage arithmetic of the plant's classical RK4 step.

:class:`cartesian_lq.simulation.Plant` evaluates the accelerations with Pinocchio; the
vector arithmetic between those calls is done here, in place, in one work array W of
shape (7, nv), rows

* 0, 1: the next stage point (q_s, q̇_s) at which the acceleration is evaluated,
* 2, 3: the stage velocities q̇_2, q̇_3,
* 4, 5, 6: the stage accelerations a_1, a_2, a_3,

so that each stage costs one call of few arguments. The arithmetic, in the order of the
textbook scheme (IEEE, no reassociation):

q_{s+1} = q + c_s q̇_s,  q̇_{s+1} = q̇ + c_s a_s,  c = (h/2, h/2, h),
q ← q + h/6 (q̇ + 2 (q̇_2 + q̇_3) + q̇_4),  q̇ ← q̇ + h/6 (a_1 + 2 (a_2 + a_3) + a_4).
"""

from __future__ import annotations

from ._kernels import _all_finite, compiled

WORK_ROWS = 7
"""Rows of the work array W (see the module docstring)."""


@compiled
def rk4_stage(q, v, a, c, stage, W):
    """Keep stage ``stage`` (0, 1, 2) with acceleration a, and set W[0:2] to the next point.

    The stage's velocity is v for stage 0, else the current point's W[1].
    """
    for i in range(q.size):
        velocity = v[i] if stage == 0 else W[1, i]
        if stage > 0:
            W[1 + stage, i] = velocity
        W[4 + stage, i] = a[i]
        W[0, i] = q[i] + c * velocity
        W[1, i] = v[i] + c * a[i]


@compiled
def rk4_finish(q, v, a, sixth, W):
    """The RK4 update of (q, v) in place, a being the last stage's acceleration."""
    for i in range(q.size):
        q[i] += sixth * (v[i] + 2.0 * (W[2, i] + W[3, i]) + W[1, i])
        v[i] += sixth * (W[4, i] + 2.0 * (W[5, i] + W[6, i]) + a[i])


@compiled
def finite_state(q, v):
    """Whether every entry of q and v is finite (the divergence test of the servo loop)."""
    return _all_finite(q) and _all_finite(v)
