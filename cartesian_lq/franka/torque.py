r"""What the robot may be sent: torques clipped to their range and rate-limited, never NaN.

Franka's torque interface aborts a motion whose commanded torque τ_d jumps faster than
its limit (``controller_torque_discontinuity``): the documented limit on
dτ_d/dt is 1000 N m/s per joint, i.e. 1 N m per 1 ms cycle (this module sends at most
:data:`FRANKA_MAX_TORQUE_RATE`, a hair inside it). libfranka's own helper
(``franka::limitRate`` for torques, applied by ``Robot::control`` when ``limit_rate`` is
set) is not reachable from pylibfranka's ``writeOnce`` loop, so :class:`TorqueShaper`
does the same here, per joint and per cycle of length Δt:

    τ_k = τ_{k-1} + clip(clip(τ_k^desired, -τ_max, τ_max) - τ_{k-1}, -ρ Δt, ρ Δt)

with τ_max the torque range [N m] and ρ the rate limit [N m/s]. A non-finite desired
torque holds the previous one (the servo path never sends NaN). Every call writes
into arrays the shaper owns, in one compiled loop: no allocation per cycle.
"""

from __future__ import annotations

import math

import numpy as np

from .._checks import as_vector, positive_float
from .._compiled.dense import compiled
from ..errors import ParameterError

__all__ = ["FRANKA_CYCLE", "FRANKA_MAX_TORQUE_RATE", "TorqueShaper", "per_joint"]

FRANKA_CYCLE = 1e-3
"""The robot's control cycle [s] (1 kHz)."""

FRANKA_MAX_TORQUE_RATE = 1000.0 - 1e-3
"""Largest rate of change of the commanded torque sent [N m/s], every joint: libfranka's
``kMaxTorqueRate``, Franka's documented 1000 N m/s one ``kLimitEps`` (1e-3) inside it, so
that a step at the limit is not judged a discontinuity (the robot, and franka-sim with
``--enforce-motion-limits``, abort a motion whose τ_d changes at 1000 N m/s or more)."""


def per_joint(value: object, size: int) -> np.ndarray:
    """A scalar repeated for every joint, or a vector (size,) as it is (shape checked later).

    Args:
        value: a scalar or a vector of shape (size,).
        size: the number of joints.
    """
    array = np.asarray(value, dtype=float)
    return np.full(size, float(array)) if array.ndim == 0 else array


class TorqueShaper:
    """Clip and rate-limit a stream of joint torques, one call per control cycle.

    Args:
        torque_limit: τ_max per joint, shape (nv,) [N m], > 0.
        rate_limit: ρ, largest |dτ/dt| per joint [N m/s], a scalar or shape (nv,), > 0.
        dt: the control cycle Δt [s], > 0.
        initial: the torque last sent before the first call, shape (nv,) [N m]
            (default zero: the robot starts a torque motion from zero).

    Raises:
        ParameterError: a limit or dt not positive and finite.
        ShapeError: limits of the wrong shape.
    """

    def __init__(
        self,
        torque_limit: object,
        rate_limit: object = FRANKA_MAX_TORQUE_RATE,
        dt: float = FRANKA_CYCLE,
        initial: object | None = None,
    ) -> None:
        limit = np.asarray(torque_limit, dtype=float)
        if limit.ndim != 1 or limit.size == 0:
            raise ParameterError(f"torque_limit must be a vector (nv,) [N m], got {limit!r}")
        size = limit.size
        limit = as_vector("torque_limit", limit, size)
        rate = as_vector("rate_limit", per_joint(rate_limit, size), size)
        if np.any(limit <= 0.0) or np.any(rate <= 0.0):
            raise ParameterError(
                f"torque_limit and rate_limit must be positive, got {limit} and {rate}"
            )
        self.dt = positive_float("dt", dt)
        self.torque_limit = limit
        self.rate_limit = rate
        self._step = rate * self.dt
        self._last = np.zeros(size) if initial is None else as_vector("initial", initial, size)
        self._last = np.array(self._last, dtype=float)
        self.limited = np.zeros(size, dtype=bool)
        """Per joint, whether the last call changed the desired torque (clip, rate or NaN)."""
        self.nonfinite = False
        """Whether the last call's desired torque had a non-finite entry (held instead)."""

    @property
    def size(self) -> int:
        """Number of joints."""
        return int(self.torque_limit.size)

    @property
    def last(self) -> np.ndarray:
        """The torque of the last call (sent last), shape (nv,) [N m] (the shaper's: copy it)."""
        return self._last

    @property
    def longest_ramp(self) -> int:
        """Cycles a ramp to zero takes at most (from a torque at the limit)."""
        return math.ceil(float(np.max(self.torque_limit / self._step)) - 1e-12)

    def cycles_to_zero(self) -> int:
        """Cycles :meth:`shape` needs, fed zeros, to bring the last torque to zero."""
        ratio = np.abs(self._last) / self._step
        return math.ceil(float(np.max(ratio)) - 1e-12) if ratio.size else 0

    def shape(self, desired: np.ndarray) -> np.ndarray:
        """The torque to send this cycle for ``desired`` (nv,) [N m]; see the module docstring.

        Returns the shaper's own array (valid until the next call), always finite.
        :attr:`limited` and :attr:`nonfinite` describe this call.

        Args:
            desired: the controller's torque, shape (nv,) [N m].
        """
        self.nonfinite = _shape(desired, self._last, self.torque_limit, self._step, self.limited)
        return self._last

    def warm_up(self) -> None:
        """Compile the shaping kernel (or load it from numba's cache); the state is unchanged."""
        last = self._last.copy()
        _shape(np.zeros(self.size), last, self.torque_limit, self._step, self.limited.copy())


@compiled
def _shape(desired, last, limit, step, limited):  # pragma: no cover - compiled
    """τ_last ← τ_last + clip(clip(τ_desired, ±τ_max) − τ_last, ±ρΔt), in place; any NaN."""
    nonfinite = False
    for i in range(last.size):
        target = desired[i]
        if not math.isfinite(target):
            nonfinite = True
            target = last[i]
        target = min(max(target, -limit[i]), limit[i])
        change = target - last[i]
        if change > step[i]:
            value = last[i] + step[i]
        elif change < -step[i]:
            value = last[i] - step[i]
        else:
            value = target  # exactly, not last + (target - last) with its round-off
        limited[i] = value != desired[i]
        last[i] = value
    return nonfinite
