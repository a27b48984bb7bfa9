r"""Hard limits inside the step: the one-step LQ problem under torque, speed and range limits.

The unconstrained law (eq. 11) minimises ½ uᵀ S u + uᵀ g with S = P + ΓᵀRΓ and
g = Γᵀ(RΦz + Rc + h), R and h those of the current step. Written in the velocity change
of the sample x = u' = Γ₂ u (Γ₂ = Γ's velocity block, invertible; the compiled step
works in these units) the same problem is ½ (x − x*)ᵀ S' (x − x*) with S' = Γ₂⁻ᵀ S Γ₂⁻¹
and x* the unconstrained velocity change. The limits are

* torque: −u_max <= u_a0 + Γ₂⁻¹ x <= u_max (u_a0 the command of eq. 5 with u = 0);
* speed and range: lo − q̇ <= x <= hi − q̇, the window of the next sample's speed
  (:func:`cartesian_lq._compiled.limits.velocity_window`: the URDF's velocity limit and
  the braking margin to its position limits).

:class:`LimitQP` solves that QP (daqp, a dual active-set solver for small dense
problems; the choice and its measured cost: the README, ``benchmarks/bench_limits.py``).
Where the unconstrained x* keeps every limit it *is* the solution (the problem is
convex) and no solver is called, so that the command equals the unconstrained one to
the last bit. When the limits cannot
all hold (a joint past its range faster than the torque can bring it back), the torque
limits, which are physical, stay hard and the window becomes soft: its violation is
penalised with a weight 10⁶ times S's scale (nearly lexicographic: least violation
first, then the tracking cost). If the solver fails even then, the unconstrained
command is clipped (the ``"torque"`` behaviour) and the result says so.

The mode of a controller (``limits=``, :class:`Limits`): ``"off"`` (the raw command, no clipping),
``"torque"`` (the command clipped to ±u_max after the fact, the library's default),
``"all"`` (this constrained step; on a redundant arm also the range barrier of
:mod:`cartesian_lq.redundancy`, which moves the null space off a limit before the
limit binds here).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import daqp
import numpy as np

from ._checks import choice
from ._compiled.limits import (
    T_FRICTION,
    T_GAIN,
    T_LIMIT,
    T_LOWER,
    T_ROTOR,
    T_SETTINGS,
    T_SPEED,
    T_UPPER,
    TABLE_ROWS,
    qp_bounds,
    qp_buffer_size,
    qp_finish,
    qp_views,
    velocity_window,
)
from .actuators import Actuators
from .arm import Arm
from .errors import ParameterError

__all__ = [
    "BRAKING",
    "LIMIT_MODES",
    "POSITION",
    "SPEED",
    "TORQUE",
    "LimitQP",
    "LimitSolution",
    "Limits",
    "describe",
    "limit_mode",
    "limit_table",
    "limits_of",
    "qp_bounds",
    "velocity_window",
]

LIMIT_MODES = ("off", "torque", "all")
"""The values of ``limits=``: no limits, torque clipping after the fact, the constrained step."""

TORQUE, SPEED, POSITION = 1, 2, 4
"""Bits of :attr:`StepDiagnostics.limited`: the command at ±u_max, the next speed at the
speed limit, the next speed at the braking margin of a position limit."""

BRAKING = 0.5
"""Fraction of the joint-alone deceleration the range margin counts on (see
:mod:`cartesian_lq._compiled.limits`)."""

_INFINITE = 1e30
"""daqp's infinity (DAQP_INF): bounds beyond it are not constraints."""

_SOFT_WEIGHT = 1e6
"""Weight of the window's violation against S''s scale when the limits conflict."""

_ACTIVE_TOLERANCE = 1e-7
"""Relative distance to a bound below which that bound counts as active."""

_FINITE_RANGE = 1e10
"""Position limits beyond this [rad or m] are none (Pinocchio's "unlimited")."""


def limit_mode(value: object) -> str:
    """``value`` checked against :data:`LIMIT_MODES`.

    Args:
        value: the ``limits`` option given.

    Raises:
        ParameterError: anything else.
    """
    if not isinstance(value, str):
        raise ParameterError(f"limits must be one of {', '.join(LIMIT_MODES)}, got {value!r}")
    return choice("limits", value, LIMIT_MODES)


@dataclass(frozen=True)
class Limits:
    """How the controller keeps the limits, and the range barrier that goes with them.

    ``CartesianLQController(limits="all")`` is ``limits=Limits("all")``.

    Attributes:
        mode: ``"torque"`` (the command clipped to ±u_max after the fact), ``"all"``
            (the one-step problem solved under the torque limits, the URDF's speed
            limits and its position ranges with a braking margin; a QP only in the steps
            where the unconstrained command breaks one) or ``"off"`` (the raw command).
        barrier: width d0 [rad or m] of the soft barrier that moves the extra
            coordinates' reference away from the range limits, so that the null space
            keeps a joint off its limit before the limit binds
            (:mod:`cartesian_lq.redundancy`); 0 turns it off; a width > 0 needs extra
            coordinates. None: :data:`~cartesian_lq.redundancy.RANGE_BARRIER` with
            ``mode="all"`` and extra coordinates, else off.
    """

    mode: Literal["off", "torque", "all"] = "torque"
    barrier: float | None = None

    def __post_init__(self) -> None:
        limit_mode(self.mode)
        barrier = self.barrier
        if barrier is None:
            return
        if isinstance(barrier, bool) or not isinstance(barrier, int | float) or not barrier >= 0:
            raise ParameterError(
                f"Limits: barrier must be a number >= 0 [rad or m], got {barrier!r}"
            )
        object.__setattr__(self, "barrier", float(barrier))


def limits_of(value: object) -> Limits:
    """``value`` as :class:`Limits`: a :class:`Limits`, or a mode's name.

    Args:
        value: a :class:`Limits` or one of :data:`LIMIT_MODES`.

    Raises:
        ParameterError: anything else.
    """
    if isinstance(value, Limits):
        return value
    return Limits(limit_mode(value))  # type: ignore[arg-type]


def limit_table(arm: Arm, actuators: Actuators, dt: float, braking: float = BRAKING) -> np.ndarray:
    """The table :func:`velocity_window` reads, shape (TABLE_ROWS, max(nv, 2)), read-only.

    Args:
        arm: its position limits (``inf`` beyond ±1e10) and velocity limits.
        actuators: gains, friction C_a, command limits and rotor inertia.
        dt: sample time [s].
        braking: fraction of the joint-alone deceleration counted on, in (0, 1].
    """
    if not 0.0 < braking <= 1.0:
        raise ParameterError(f"braking must be in (0, 1], got {braking}")
    nv = arm.nv
    table = np.zeros((TABLE_ROWS, max(nv, 2)))
    lower = np.asarray(arm.lower_limits, dtype=float)
    upper = np.asarray(arm.upper_limits, dtype=float)
    table[T_LOWER, :nv] = np.where(lower > -_FINITE_RANGE, lower, -np.inf)
    table[T_UPPER, :nv] = np.where(upper < _FINITE_RANGE, upper, np.inf)
    table[T_SPEED, :nv] = arm.velocity_limits
    table[T_GAIN, :nv] = actuators.gain
    table[T_FRICTION, :nv] = arm.damping + actuators.damping
    table[T_LIMIT, :nv] = actuators.command_limit
    table[T_ROTOR, :nv] = actuators.rotor_inertia
    table[T_SETTINGS, 0] = dt
    table[T_SETTINGS, 1] = braking
    table.flags.writeable = False
    return table


def describe(limited: np.ndarray, joint_names: tuple[str, ...] | None = None) -> str:
    """The active limits of a step in words, e.g. ``"torque: 3; position: 4"``.

    Args:
        limited: the limit bits of each joint (TORQUE | SPEED | POSITION), shape (nv,).
        joint_names: the joints' names; default their indices.
    """
    names = joint_names or tuple(str(i) for i in range(len(limited)))
    parts = []
    for bit, label in ((TORQUE, "torque"), (SPEED, "speed"), (POSITION, "position")):
        joints = [names[i] for i in np.flatnonzero(np.asarray(limited) & bit)]
        if joints:
            parts.append(f"{label}: {', '.join(joints)}")
    return "; ".join(parts) or "none"


@dataclass(frozen=True)
class LimitSolution:
    """What :meth:`LimitQP.solve_problem` found.

    Attributes:
        x: the velocity change u' of the sample, shape (nv,) [rad/s or m/s].
        u: the correction u = Γ₂⁻¹ x (clipped to ±u_max − u_a0), shape (nv,) [N m].
        command: u_a0 + u, shape (nv,).
        limited: per joint the bits of the active limits (:data:`TORQUE` ...), (nv,).
        fallback: None when every limit holds; else what was done instead.
    """

    x: np.ndarray
    u: np.ndarray
    command: np.ndarray
    limited: np.ndarray
    fallback: str | None


class LimitQP:
    """The constrained one-step problem of one controller (daqp, dense, small).

    The caller fills the problem's views (:attr:`S`, :attr:`B_inv`, :attr:`x_star`,
    :attr:`f`, :attr:`lower`, :attr:`upper`, :attr:`u_a0`; the compiled step in one call
    of :func:`~cartesian_lq._compiled.limits.qp_terms`) and calls :meth:`solve`,
    which leaves the command in :attr:`out`. Each solve starts cold: daqp warm-started
    from the previous step's active set (``dual_start``) was no faster on the step's own
    problems (``benchmarks/bench_limits.py``), so nothing is carried between steps.

    Args:
        nv: the arm's number of joints (and of the problem's variables).

    Attributes:
        out: rows u_a, u, the torque flag (1.0 at ±u_max), the limit bits, shape (4, nv).
    """

    def __init__(self, nv: int) -> None:
        self.nv = nv
        self.buffer = np.zeros(qp_buffer_size(nv))
        views = qp_views.py_func(self.buffer, nv)
        self.S, self.B_inv, self.x_star, self.f, self.lower, self.upper, self.u_a0 = views
        self.out = np.zeros((4, nv))
        self.x = np.zeros(nv)
        self._sense = np.zeros(2 * nv, dtype=np.int32)
        # the relaxed problem's fixed parts: variables (x, s), rows [I, −I] and [Γ₂⁻¹, 0]
        eye = np.eye(nv)
        self._H2 = np.zeros((2 * nv, 2 * nv))
        self._rows2 = np.zeros((2 * nv, 2 * nv))
        self._rows2[:nv, :nv] = eye
        self._rows2[:nv, nv:] = -eye
        self._f2 = np.zeros(2 * nv)
        self._diagonal = np.arange(nv, 2 * nv)

    def reset(self) -> None:
        """Nothing to forget: each solve starts cold (kept for the controller's reset)."""

    def solve(self, v: np.ndarray, window: np.ndarray, table: np.ndarray) -> str | None:
        """Solve the problem in the views; the command in :attr:`out`; the fallback or None.

        Never raises; :attr:`out` is finite whenever the views are.

        Args:
            v: the measured joint velocity, (nv,) [rad/s].
            window: rows (lo, hi) of the next sample's speed (:func:`velocity_window`).
            table: the controller's :func:`limit_table` (command and speed limits).
        """
        x = self._daqp()
        fallback = None
        if x is None:
            x = self._relaxed()
            fallback = (
                "limits in conflict: torque limits kept, speed and range limits relaxed "
                "(least violation)"
            )
        if x is None:
            x = self.x_star
            fallback = "limit QP failed: the unconstrained command clipped to the torque limits"
        self.x = x
        qp_finish(x, self.buffer, table, window, v, _ACTIVE_TOLERANCE, self.out)
        return fallback

    def solve_problem(
        self,
        S: np.ndarray,
        x_star: np.ndarray,
        B_inv: np.ndarray,
        u_a0: np.ndarray,
        command_limit: np.ndarray,
        v: np.ndarray,
        window: np.ndarray,
        speed_limit: np.ndarray,
    ) -> LimitSolution:
        """The velocity change closest to ``x_star`` in S' that keeps the limits.

        Args:
            S: S', the cost's Hessian in velocity-change units, (nv, nv), positive definite.
            x_star: the unconstrained velocity change, (nv,) [rad/s].
            B_inv: Γ₂⁻¹, the correction per velocity change, (nv, nv): u = B_inv x.
            u_a0: the command with u = 0 (eq. 5), (nv,).
            command_limit: u_max, (nv,) (inf allowed).
            v: the measured joint velocity, (nv,) [rad/s].
            window: rows (lo, hi) of the next sample's speed (:func:`velocity_window`).
            speed_limit: the URDF's velocity limits, (nv,) (tells speed from range bounds).
        """
        nv = self.nv
        table = np.zeros((TABLE_ROWS, max(nv, 2)))
        table[T_GAIN, :nv] = 1.0
        table[T_LIMIT, :nv] = command_limit
        table[T_SPEED, :nv] = speed_limit
        self.S[:] = S
        self.B_inv[:] = B_inv
        self.x_star[:] = x_star
        self.f[:] = -(S @ x_star)
        qp_bounds(u_a0, v, table, window, self.buffer)  # nle = u_a0 with gain 1, no friction
        fallback = self.solve(v, window, table)
        return LimitSolution(
            x=np.array(self.x),
            u=self.out[1].copy(),
            command=self.out[0].copy(),
            limited=self.out[3].astype(np.uint8),
            fallback=fallback,
        )

    # ------------------------------------------------------------- internals
    def _daqp(self):
        try:
            x, _, flag, _ = daqp.solve(
                self.S, self.f, self.B_inv, self.upper, self.lower, self._sense, primal_tol=1e-9
            )
        except Exception:  # a solver failure is a fallback, never an error
            return None
        if flag < 1:
            return None
        x = np.asarray(x, dtype=float)
        if not np.isfinite(x).all():
            return None
        return x

    def _relaxed(self):
        """The window soft: variables (x, s), x − s in the window, ½ ρ sᵀs added."""
        nv = self.nv
        H2, rows2 = self._H2, self._rows2
        H2[:nv, :nv] = self.S
        rho = _SOFT_WEIGHT * max(float(np.abs(self.S.diagonal()).max()), 1e-12)
        H2[self._diagonal, self._diagonal] = rho
        rows2[nv:, :nv] = self.B_inv
        self._f2[:nv] = self.f
        try:
            x, _, flag, _ = daqp.solve(
                H2, self._f2, rows2, self.upper, self.lower, self._sense, primal_tol=1e-9
            )
        except Exception:  # as above
            return None
        if flag < 1:
            return None
        x = np.asarray(x, dtype=float)[:nv]
        return x if np.isfinite(x).all() else None
