"""Compiled orientation charts: the angles, the inverse rate map and the chart policy.

Scalar versions of :mod:`cartesian_lq.charts` for the servo kernel. The singularity
tolerance is :data:`cartesian_lq.charts.SINGULAR_TOLERANCE` and the chart policy is
:func:`cartesian_lq.charts.policy_switches` on :func:`cartesian_lq.charts.measure_of_entry`,
compiled from charts.py itself (numba freezes module globals at compile time; the
kernel's cache key follows charts.py, see :mod:`cartesian_lq._compiled.servo`).
"""

from __future__ import annotations

import math

from .. import charts
from .dense import compiled

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_SINGULAR_TOLERANCE = charts.SINGULAR_TOLERANCE

_measure = compiled(inline="always")(charts.measure_of_entry)
_policy_switches = compiled(inline="always")(charts.policy_switches)


@compiled
def wrap(angle):
    """charts.wrap_angle for one finite angle."""
    if angle > -_PI and angle <= _PI:
        return angle
    shifted = _PI - ((_PI - angle) % _TWO_PI)
    if shifted <= -_PI:
        shifted += _TWO_PI
    return shifted


@compiled
def angles(R, chart, out):
    """charts.angles_from_rotation: chart 0 Z-Y-Z [phi, theta, psi], 1 [roll, pitch, yaw]."""
    if chart == 0:
        sin_theta = math.hypot(R[0, 2], R[1, 2])
        theta = math.atan2(sin_theta, R[2, 2])
        ct, st = math.cos(theta), math.sin(theta)
        if sin_theta < _SINGULAR_TOLERANCE:
            # residual = R Ry(theta)^T = Rz(phi)
            r10 = R[1, 0] * ct + R[1, 2] * st
            r00 = R[0, 0] * ct + R[0, 2] * st
            out[0] = wrap(math.atan2(r10, r00))
            out[1] = theta
            out[2] = 0.0
            return
        phi = math.atan2(R[1, 2], R[0, 2])
        cf, sf = math.cos(phi), math.sin(phi)
        # residual = (Rz(phi) Ry(theta))^T R = Rz(psi); A = Rz Ry columns 0 and 1
        r10 = -sf * R[0, 0] + cf * R[1, 0]
        r00 = cf * ct * R[0, 0] + sf * ct * R[1, 0] - st * R[2, 0]
        out[0] = wrap(phi)
        out[1] = theta
        out[2] = wrap(math.atan2(r10, r00))
        return
    cos_pitch = math.hypot(R[0, 0], R[1, 0])
    pitch = math.atan2(-R[2, 0], cos_pitch)
    cp, sp = math.cos(pitch), math.sin(pitch)
    if cos_pitch < _SINGULAR_TOLERANCE:
        r10 = R[1, 0] * cp + R[1, 2] * sp
        r00 = R[0, 0] * cp + R[0, 2] * sp
        out[0] = 0.0
        out[1] = pitch
        out[2] = wrap(math.atan2(r10, r00))
        return
    yaw = math.atan2(R[1, 0], R[0, 0])
    cy, sy = math.cos(yaw), math.sin(yaw)
    # residual = (Rz(yaw) Ry(pitch))^T R = Rx(roll); entries (2, 1) and (1, 1)
    r21 = cy * sp * R[0, 1] + sy * sp * R[1, 1] + cp * R[2, 1]
    r11 = -sy * R[0, 1] + cy * R[1, 1]
    out[0] = wrap(math.atan2(r21, r11))
    out[1] = pitch
    out[2] = wrap(yaw)


@compiled(inline="always")
def _zyz_rate_map(cf, sf, ct, st, E):
    """E (3, 3) of the Z-Y-Z chart from cos, sin of phi and theta (st ≠ 0)."""
    E[0, 0] = -cf * ct / st
    E[0, 1] = -sf * ct / st
    E[0, 2] = 1.0
    E[1, 0] = -sf
    E[1, 1] = cf
    E[1, 2] = 0.0
    E[2, 0] = cf / st
    E[2, 1] = sf / st
    E[2, 2] = 0.0


@compiled(inline="always")
def _rpy_rate_map(cp, sp, cy, sy, E):
    """E (3, 3) of the roll-pitch-yaw chart from cos, sin of pitch and yaw (cp ≠ 0)."""
    E[0, 0] = cy / cp
    E[0, 1] = sy / cp
    E[0, 2] = 0.0
    E[1, 0] = -sy
    E[1, 1] = cy
    E[1, 2] = 0.0
    E[2, 0] = cy * sp / cp
    E[2, 1] = sy * sp / cp
    E[2, 2] = 1.0


@compiled
def inverse_rate_map(angles, chart, E):
    """charts.inverse_angular_velocity_matrix into E (3, 3); False at the singularity."""
    if chart == 0:
        ct, st = math.cos(angles[1]), math.sin(angles[1])
        if st == 0.0:
            return False
        _zyz_rate_map(math.cos(angles[0]), math.sin(angles[0]), ct, st, E)
        return True
    cp, sp = math.cos(angles[1]), math.sin(angles[1])
    if cp == 0.0:
        return False
    _rpy_rate_map(cp, sp, math.cos(angles[2]), math.sin(angles[2]), E)
    return True


@compiled
def rate_map(R, chart, angles_, E):
    """inverse_rate_map(angles(R)) into E (3, 3) without the angles; False at the singularity.

    Away from the chart's singularity E needs only the cosines and sines of phi and theta
    (Z-Y-Z) or of pitch and yaw (roll-pitch-yaw), and those are R's entries over
    hypotenuses: theta = atan2(s, R22) with s = hypot(R02, R12) has cos, sin = (R22, s) /
    hypot(s, R22), and phi = atan2(R12, R02) has cos, sin = (R02, R12) / s; likewise pitch
    = atan2(−R20, c) with c = hypot(R00, R10), yaw = atan2(R10, R00). The same matrix to
    rounding, with two square roots in place of four arctangents and eight sines and
    cosines (a preview converts every sample of its window). Below SINGULAR_TOLERANCE,
    where :func:`angles` takes its other branch, through the angles (``angles_`` is
    scratch).
    """
    if chart == 0:
        sin_theta = math.hypot(R[0, 2], R[1, 2])
        if sin_theta < _SINGULAR_TOLERANCE:
            angles(R, chart, angles_)
            return inverse_rate_map(angles_, chart, E)
        rho = math.hypot(sin_theta, R[2, 2])
        cf, sf = R[0, 2] / sin_theta, R[1, 2] / sin_theta
        _zyz_rate_map(cf, sf, R[2, 2] / rho, sin_theta / rho, E)
        return True
    cos_pitch = math.hypot(R[0, 0], R[1, 0])
    if cos_pitch < _SINGULAR_TOLERANCE:
        angles(R, chart, angles_)
        return inverse_rate_map(angles_, chart, E)
    rho = math.hypot(R[2, 0], cos_pitch)
    cy, sy = R[0, 0] / cos_pitch, R[1, 0] / cos_pitch
    _rpy_rate_map(cos_pitch / rho, -R[2, 0] / rho, cy, sy, E)
    return True


# ------------------------------------------------------------------- dense helpers
# Plain loops over C-contiguous arrays. Inner loops run over whole rows taken as 1-D
# views (C[i], B[k]) from column 0, so that numba can drop its negative-index checks and
# LLVM vectorises them (offsets in the inner index cost a factor 5). The sums run four
# terms at a time in a fixed order: IEEE arithmetic, no reassociation by the compiler.
# The helpers stay calls (inlining _gemm, _gemm_t and _cholesky gains little per pass
# and multiplies the cold compile of servo_step). Loops of 7 or 14 are too short for LLVM's
# 8-wide vectorised bodies, so they run as scalar code.


@compiled(inline="always")  # numba IR inlining: no call, no copies
def switch_chart(H, current, preferred, row, thresholds):
    """:meth:`cartesian_lq.charts.ChartPolicy.select` from the world placement H: True to switch.

    ``row`` is row 2 of the world -> base rotation (the rotation in the base frame's
    entries R[2, 0] and R[2, 2] are ``row`` against H's columns 0 and 2);
    ``thresholds`` = [switch_below, return_above]. No switch for a non-finite H (the
    step then fails on its input and is redone by the reference).
    """
    if not (math.isfinite(H[2, 0]) and math.isfinite(H[2, 2])):
        return False
    r20 = row[0] * H[0, 0] + row[1] * H[1, 0] + row[2] * H[2, 0]
    r22 = row[0] * H[0, 2] + row[1] * H[1, 2] + row[2] * H[2, 2]
    zyz, rpy = _measure(r22), _measure(r20)
    return _policy_switches(
        current == preferred,
        zyz if preferred == 0 else rpy,
        zyz if current == 0 else rpy,
        thresholds[0],
        thresholds[1],
    )
