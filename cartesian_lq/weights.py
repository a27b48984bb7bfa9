"""Cost weights of eq. (8), (15) and (17), in SI units."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import WeightError

WeightLike = float | np.ndarray | list[float] | tuple[float, ...]


@dataclass(frozen=True)
class Weights:
    """Diagonal weights of the LQ cost, each a scalar (broadcast) or a diagonal.

    The cost per sample is ½[Δx1ᵀ Q11 Δx1 + (J q̇ − r2)ᵀ Q22 (J q̇ − r2)
    + ẽᵀ Q̃ ẽ + q̇ᵀ W q̇ + uᵀ P u] (eq. 8, 15, 17; W is an optional addition).

    Attributes:
        task: Q11 on the task coordinates' error, shape () or (p,)
            [cost/m^2 for positions, cost/rad^2 for angles]; > 0.
        velocity: Q22 on the task velocity error J q̇ − r2, shape () or (p,)
            [cost/(m/s)^2, cost/(rad/s)^2]; >= 0.
        torque: P on the correction torque u, shape () or (nv,) [cost/(N m)^2]; > 0.
        extra: Q̃ on the extra coordinates' error, shape () or (m_extra,)
            [cost/m^2 or cost/rad^2]; > 0 where extra coordinates exist.
        joint_velocity: W on q̇ itself, shape () or (nv,) [cost/(rad/s)^2]; >= 0. Not
            in the paper: a small W makes a problem with fewer weighted coordinates
            than joints well posed (it damps the unweighted self-motion).
    """

    task: WeightLike
    velocity: WeightLike
    torque: WeightLike
    extra: WeightLike = 0.0
    joint_velocity: WeightLike = 0.0

    @classmethod
    def paper(cls) -> Weights:
        """The weights of section 4.

        Q = diag(1e8, 1e8, 1e4, 1e4, 1e4, 1e4): 1e8 on the hand's x, y error, 1e4 on
        its velocity error and 1e4 on the small manipulator's position error (Q̃);
        P = diag(0.01, 0.01, 1, 1).
        """
        return cls(task=1e8, velocity=1e4, extra=1e4, torque=(0.01, 0.01, 1.0, 1.0))

    def resolve(
        self, task_size: int, extra_size: int, nv: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The diagonals (Q11, Q22, P, Q̃, W) with shapes (p,), (p,), (nv,), (m_extra,), (nv,).

        Args:
            task_size: p, the number of task coordinates (the size of Q11 and Q22).
            extra_size: m_extra, the number of extra coordinates (the size of Q̃; 0:
                none, and Q̃ may then be zero).
            nv: the number of joint velocities (the size of P and W).

        Raises:
            WeightError: a weight of the wrong shape, non-finite, negative, or zero
                where it must be positive (Q11, P, Q̃).
        """
        Q11 = _diagonal("task weight Q11", self.task, task_size, positive=True)
        Q22 = _diagonal("velocity weight Q22", self.velocity, task_size, positive=False)
        P = _diagonal("torque weight P", self.torque, nv, positive=True)
        Qe = _diagonal("extra weight Q~", self.extra, extra_size, positive=extra_size > 0)
        W = _diagonal("joint velocity weight", self.joint_velocity, nv, positive=False)
        return Q11, Q22, P, Qe, W


def _diagonal(name: str, value: WeightLike, size: int, *, positive: bool) -> np.ndarray:
    try:
        raw = np.asarray(value)
        if raw.dtype.kind not in "iuf":  # reject strings, booleans, None, complex
            raise TypeError(f"dtype {raw.dtype}")
        array = raw.astype(float)
    except (TypeError, ValueError) as error:
        raise WeightError(f"{name} must be a number or {size} numbers, got {value!r}") from error
    if array.ndim == 0:
        array = np.full(size, float(array))
    elif array.shape != (size,):
        raise WeightError(
            f"{name} must be a scalar or have shape ({size},), got shape {array.shape}"
        )
    if not np.all(np.isfinite(array)):
        raise WeightError(f"{name} must be finite, got {array}")
    if positive and np.any(array <= 0.0):
        raise WeightError(f"{name} must be > 0 in every entry, got {array}")
    if np.any(array < 0.0):
        raise WeightError(f"{name} must be >= 0 in every entry, got {array}")
    return array
