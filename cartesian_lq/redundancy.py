r"""The redundancy moves a joint away from its range limit before the limit binds.

On a redundant arm the extra coordinates x̃1 of eq. (16) fix the self-motion: the joint
motion that leaves the task coordinates where they are. Their reference r̃1 is a
constant, so a task that the nominal self-motion reaches only with a joint past its
range drives that joint into the limit, where the constrained step
(:mod:`cartesian_lq.limits`) stops it and the task error grows. Here the reference of
the extra coordinates is moved, every sample, away from the limits: the LQ cost itself
then moves the null space, and the task coordinates are tracked as before.

The soft barrier. Per joint and side with a finite range limit, d is the distance to
the limit [rad or m] and d0 the barrier's width (:data:`RANGE_BARRIER`, at most a
quarter of the joint's range). The barrier height is w(d) = d0 (d0 / d − 1) for
0 < d < d0 (≈ d0 − d near the edge, → ∞ at the limit; 0 beyond d0), and the potential
is Φ(q) = Σ ½ w(d)² [rad²], C¹ at d = d0. Below d = d0 / 10 (and past the limit) w
continues along its tangent, so that the gradient stays finite.

The null space. With J_A = ∂x1A/∂q (m, nv; the task rows first), the joint motion that
changes the extra coordinates by one unit and leaves the task coordinates unchanged,
with the least norm, is the columns of N = J_A⁺ [0; I] = J_Aᵀ (J_A J_Aᵀ)⁻¹ [0; I]
(nv, m − p); for a square J_A, N = J_A⁻¹ [0; I]. N does not depend on how the task
rows are written (any invertible mix of them, e.g. the orientation chart's E⁻¹ J_ω).

The reference. r̃1 = r̃1,0 + Δ with Δ = −(NᵀN)⁻¹ Nᵀ ∇Φ(q): the stationary point, along
the self-motion, of ½ ‖q − q_nominal‖² + Φ(q) (the joint-space distance from the
nominal self-motion point, plus the barrier), taken at the measured q. Near the edge
it asks a joint that is d0 − d inside the barrier back by about that much, further
the closer it is; the joint motion it asks for, N Δ, is scaled down to at most the
widest d0 in any joint (a bounded step, however deep a joint is). Where no joint is
within its d0 of a limit, Δ = 0 and nothing is computed. A joint the null space does
not move (its row of N zero) gets no push: the step's hard limits remain its guard.

Both implementations of the servo step take Δ: the numpy reference from
:func:`extra_reference_shift` (here), the compiled step from
:func:`cartesian_lq._compiled.barrier.barrier_shift` before the kernel, which reads
the extra coordinates' reference from its work array.
"""

from __future__ import annotations

import numpy as np

from .arm import Arm
from .errors import ParameterError

__all__ = [
    "INNER_FRACTION",
    "RANGE_BARRIER",
    "barrier_table",
    "extra_reference_shift",
    "limit_gradient",
    "limit_potential",
    "null_space_directions",
]

RANGE_BARRIER = 0.3
"""Default barrier width d0 [rad or m]: the distance from a range limit at which the
null space starts to push a joint away (``Limits(barrier=...)``)."""

INNER_FRACTION = 0.1
"""Below d = INNER_FRACTION × d0 the potential continues along its tangent (finite push)."""

_RANGE_FRACTION = 0.25
"""A joint's barrier is at most this fraction of its range wide."""

_FINITE_RANGE = 1e10
"""Position limits beyond this [rad or m] are none (Pinocchio's "unlimited")."""

B_LOWER, B_UPPER, B_WIDTH = range(3)
"""Rows of :func:`barrier_table`: lower and upper limits (±inf: none), d0 per joint."""


def barrier_table(arm: Arm, distance: float = RANGE_BARRIER) -> np.ndarray:
    """The barrier's limits and widths, shape (3, nv), read-only.

    Rows :data:`B_LOWER`, :data:`B_UPPER` (the URDF's range, ±inf where there is none)
    and :data:`B_WIDTH` (d0 = min(``distance``, a quarter of the joint's range)).

    Args:
        arm: the arm (its position limits).
        distance: the barrier width d0 [rad or m], > 0 and finite.

    Raises:
        ParameterError: ``distance`` not a finite number > 0.
    """
    if isinstance(distance, bool) or not isinstance(distance, int | float):
        raise ParameterError(f"limit_barrier must be a number [rad or m], got {distance!r}")
    if not (np.isfinite(distance) and distance > 0.0):
        raise ParameterError(f"limit_barrier must be finite and > 0 [rad or m], got {distance}")
    lower = np.asarray(arm.lower_limits, dtype=float)
    upper = np.asarray(arm.upper_limits, dtype=float)
    table = np.empty((3, arm.nv))
    table[B_LOWER] = np.where(lower > -_FINITE_RANGE, lower, -np.inf)
    table[B_UPPER] = np.where(upper < _FINITE_RANGE, upper, np.inf)
    span = table[B_UPPER] - table[B_LOWER]
    table[B_WIDTH] = np.minimum(float(distance), _RANGE_FRACTION * np.where(span > 0, span, 0))
    table.flags.writeable = False
    return table


def _sides(q: np.ndarray, table: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distances to the lower and upper limits (nv,) each, and d0 (nv,)."""
    return q - table[B_LOWER], table[B_UPPER] - q, table[B_WIDTH]


def _height(d: np.ndarray, d0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """w(d) and dw/dd per side (0 beyond d0; the tangent below INNER_FRACTION d0)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        inner = INNER_FRACTION * d0
        at = np.maximum(d, inner)
        w = np.where(d < d0, d0 * (d0 / at - 1.0), 0.0)
        slope = np.where(d < d0, -d0 * d0 / (at * at), 0.0)
        w = np.where(d < inner, w + slope * (d - inner), w)  # the tangent of w below
    return np.nan_to_num(w), np.nan_to_num(slope)


def limit_potential(q: np.ndarray, table: np.ndarray) -> float:
    """Φ(q) = Σ ½ w(d)² over both sides of every joint [rad² or m²].

    Args:
        q: configuration, shape (nv,) [rad or m].
        table: :func:`barrier_table`.
    """
    lower, upper, d0 = _sides(np.asarray(q, dtype=float), table)
    w_lower, _ = _height(lower, d0)
    w_upper, _ = _height(upper, d0)
    return float(0.5 * (w_lower @ w_lower + w_upper @ w_upper))


def limit_gradient(q: np.ndarray, table: np.ndarray) -> np.ndarray:
    """∇Φ(q), shape (nv,) [rad or m]: negative where a lower limit is near.

    Args:
        q: configuration, shape (nv,) [rad or m].
        table: :func:`barrier_table`.
    """
    lower, upper, d0 = _sides(np.asarray(q, dtype=float), table)
    w_lower, slope_lower = _height(lower, d0)
    w_upper, slope_upper = _height(upper, d0)
    return w_lower * slope_lower - w_upper * slope_upper  # dd/dq = +1 below, −1 above


def null_space_directions(J_A: np.ndarray, p: int) -> np.ndarray:
    """N = J_Aᵀ (J_A J_Aᵀ)⁻¹ [0; I], shape (nv, m − p): the self-motion per extra unit.

    Column r is the least-norm joint motion that changes extra coordinate r by one
    unit and leaves the task coordinates and the other extra coordinates unchanged.

    Args:
        J_A: ∂x1A/∂q, shape (m, nv), full row rank; the p task rows first.
        p: number of task coordinates.

    Raises:
        numpy.linalg.LinAlgError: J_A J_Aᵀ not positive definite (a singular J_A).
    """
    m = J_A.shape[0]
    G = J_A @ J_A.T
    L = np.linalg.cholesky(0.5 * (G + G.T))
    unit = np.zeros((m, m - p))
    unit[p:] = np.eye(m - p)
    Y = np.linalg.solve(L.T, np.linalg.solve(L, unit))
    return J_A.T @ Y


def extra_reference_shift(q: np.ndarray, J_A: np.ndarray, p: int, table: np.ndarray) -> np.ndarray:
    """Δ, the shift of the extra coordinates' reference, shape (m − p,) [their units].

    Δ = −(NᵀN)⁻¹ Nᵀ ∇Φ(q) (:func:`null_space_directions`, :func:`limit_gradient`), its
    joint motion N Δ scaled to at most max(d0) in every joint; zero where no joint is
    within its d0 of a limit, and where J_A is singular.

    Args:
        q: configuration, shape (nv,) [rad or m].
        J_A: ∂x1A/∂q at q, shape (m, nv); the p task rows first.
        p: number of task coordinates.
        table: :func:`barrier_table`.
    """
    m = J_A.shape[0]
    gradient = limit_gradient(q, table)
    if not np.any(gradient):
        return np.zeros(m - p)
    try:
        N = null_space_directions(J_A, p)
        shift = -np.linalg.solve(N.T @ N, N.T @ gradient)
    except np.linalg.LinAlgError:
        return np.zeros(m - p)
    reach = float(np.max(np.abs(N @ shift)))
    widest = float(np.max(table[B_WIDTH]))
    if reach > widest:
        shift *= widest / reach
    return shift if np.all(np.isfinite(shift)) else np.zeros(m - p)
