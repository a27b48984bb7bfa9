"""The actuator model of eq. (2): J_a q̈ + C_a q̇ + τ = B_a u_a, |u_a,i| <= u_a,i^max."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import as_vector
from .errors import ParameterError, ShapeError


@dataclass(frozen=True)
class Actuators:
    """Diagonal actuator model (eq. 2), one entry per joint.

    Attributes:
        rotor_inertia: diagonal of J_a, shape (nv,) [kg m^2] (or [kg] for prismatic).
        damping: diagonal of C_a, shape (nv,) [N m s/rad].
        gain: diagonal of B_a, shape (nv,) [N m per unit of command]; non-zero.
        command_limit: u_a^max, shape (nv,) [units of u_a]; positive, may be inf.
    """

    rotor_inertia: np.ndarray
    damping: np.ndarray
    gain: np.ndarray
    command_limit: np.ndarray

    def __post_init__(self) -> None:
        size = np.asarray(self.gain).size
        for name in ("rotor_inertia", "damping", "gain"):
            # Copies: setflags below must not make the caller's arrays read-only.
            object.__setattr__(self, name, as_vector(name, getattr(self, name), size).copy())
        limit = np.array(self.command_limit, dtype=float)
        if limit.shape != (size,) or np.any(np.isnan(limit)) or np.any(limit <= 0.0):
            raise ParameterError(
                f"command_limit must be {size} positive values (inf allowed), got {limit}"
            )
        object.__setattr__(self, "command_limit", limit)
        if np.any(self.rotor_inertia < 0.0) or np.any(self.damping < 0.0):
            raise ParameterError("rotor_inertia and damping must be >= 0")
        if np.any(self.gain == 0.0):
            raise ParameterError(f"every actuator gain must be non-zero, got {self.gain}")
        for name in ("rotor_inertia", "damping", "gain", "command_limit"):
            getattr(self, name).setflags(write=False)
        object.__setattr__(self, "_negative_limit", -self.command_limit)

    @property
    def size(self) -> int:
        """Number of actuated joints."""
        return int(self.gain.size)

    @classmethod
    def ideal(cls, effort_limit: np.ndarray) -> Actuators:
        """Ideal torque sources: J_a = 0, C_a = 0, B_a = I, u_max = effort limits [N m].

        Args:
            effort_limit: the joints' effort limits u_max, shape (nv,) [N m].
        """
        limit = np.asarray(effort_limit, dtype=float)
        limit = np.where(limit > 0.0, limit, np.inf)
        zeros = np.zeros(limit.size)
        return cls(zeros, zeros.copy(), np.ones(limit.size), limit)

    def saturate(self, command: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Clip a command to ±u_max; return (clipped, saturated flags), shapes (nv,).

        Args:
            command: the actuator command u_a, shape (nv,) [N m].

        Raises:
            ShapeError: ``command`` does not have shape (nv,).
        """
        command = np.asarray(command, dtype=float)
        if command.shape != (self.size,):
            raise ShapeError(f"command must have shape ({self.size},), got shape {command.shape}")
        negative_limit: np.ndarray = self._negative_limit  # type: ignore[attr-defined]
        clipped = np.minimum(np.maximum(command, negative_limit), self.command_limit)
        return clipped, clipped != command  # NaN stays NaN (and is flagged)
