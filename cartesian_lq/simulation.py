"""The nonlinear plant and the closed-loop simulation of an arm under a controller.

The plant integrates eq. (1)-(2),
(M + J_a) q̈ = B_a u_a − n(q, q̇) − (V + C_a) q̇ − g(q) + τ_d,
with Pinocchio's forward dynamics (ABA), several fixed substeps per control period, the
command held constant over the period (zero-order hold) and clipped to the actuator
limits: classical RK4 for an arm without viscous friction, an exponential RK4 scheme
that is stable for any friction otherwise (:class:`Plant`). The plant may be a
different :class:`Arm` from the controller's model (e.g. masses scaled), with sensor
noise and a constant disturbance torque τ_d.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np
import pinocchio as pin

from ._checks import as_vector, choice, positive_float
from ._rk4 import (
    ETD_WORK_ROWS,
    LIMIT_ROWS,
    OPERATOR_SCRATCH,
    OPERATORS,
    WORK_ROWS,
    etd_finish,
    etd_stage,
    finite_state,
    friction_operators,
    rk4_finish,
    rk4_stage,
    start_period,
)
from .actuators import Actuators
from .arm import Arm
from .coordinates import CoordinateMap, TaskCoordinates
from .errors import ParameterError, ShapeError
from .references import Reference, ReferenceSample, ReferenceWindow


@runtime_checkable
class Controller(Protocol):
    """What :func:`simulate` needs of a controller: these four members and nothing else.

    :class:`CartesianLQController` and the baselines satisfy it, and so does any object
    with these members. A controller may also offer the optional capabilities
    :class:`PreviewCapable`, :class:`TaskSpaceCapable` and :class:`DiagnosticsCapable`;
    :func:`simulate` checks once, before the first step, which of them it has.

    Attributes:
        dt: control period [s], > 0.
    """

    dt: float

    @property
    def needs_window(self) -> bool:
        """Whether :meth:`step_reference` takes a window of future reference samples."""
        ...

    def step_reference(
        self, q: np.ndarray, v: np.ndarray, reference: ReferenceSample | ReferenceWindow
    ) -> np.ndarray:
        """Actuator command u_a, shape (nv,) [N m], for the measured q (nq,) and q̇ (nv,).

        Args:
            q: measured joint positions, shape (nq,) [rad].
            v: measured joint velocities q̇, shape (nv,) [rad/s].
            reference: a :class:`ReferenceSample` when :attr:`needs_window` is False,
                else a :class:`ReferenceWindow` of ``horizon + 1`` samples (see
                :class:`PreviewCapable`).
        """
        ...

    def reset(self) -> None:
        """Forget internal state (called once, before the first step)."""
        ...


@runtime_checkable
class PreviewCapable(Protocol):
    """Optional: the length of the reference window a previewing controller takes.

    A controller whose :attr:`Controller.needs_window` is True and that has no
    ``horizon`` gets windows of one sample (horizon 0).

    Attributes:
        horizon: future samples after the current one [samples], or None (no preview).
    """

    @property
    def horizon(self) -> int | None:
        """Future samples after the current one, or None."""
        ...


@runtime_checkable
class TaskSpaceCapable(Protocol):
    """Optional: the task and coordinates, for the recorded tip pose and coordinates.

    Without them the recorded tip is the arm's default tip frame and
    :attr:`SimulationResult.coordinates` is None.

    Attributes:
        task: the task (its ``frame`` is the recorded tip frame; None: the arm's tip).
        coordinates: the coordinate map x1A is recorded in, or None.
    """

    @property
    def task(self) -> TaskCoordinates | None:
        """The task whose frame is recorded."""
        ...

    @property
    def coordinates(self) -> CoordinateMap | None:
        """The coordinate map whose values are recorded."""
        ...


class StepReport(Protocol):
    """What :func:`simulate` reads of a step's diagnostics (any member may be absent).

    Attributes:
        saturated: per joint, whether the controller clipped its command, shape (nv,).
        chart: orientation chart in use, ``"zyz"`` or ``"rpy"`` (default ``"zyz"``).
        error: the coordinate error Δx1A, shape (m,) [m, rad].
    """

    saturated: np.ndarray | None
    chart: str
    error: np.ndarray | None


@runtime_checkable
class DiagnosticsCapable(Protocol):
    """Optional: the diagnostics of the last step, read after every step.

    Attributes:
        diagnostics: a :class:`StepReport` of the last step, or None.
    """

    @property
    def diagnostics(self) -> StepReport | None:
        """Diagnostics of the last step, None before the first."""
        ...


@dataclass(frozen=True)
class SensorNoise:
    """Gaussian noise added to the measured q and q̇ before the controller sees them.

    Attributes:
        position_std: standard deviation on q, scalar or (nv,) [rad].
        velocity_std: standard deviation on q̇, scalar or (nv,) [rad/s].
        seed: seed of the noise generator (runs are reproducible).
    """

    position_std: float | np.ndarray = 0.0
    velocity_std: float | np.ndarray = 0.0
    seed: int = 0


INTEGRATORS = ("auto", "rk4", "exponential")
"""The plant's integration schemes (:class:`Plant`)."""

AT_LIMIT_RANGE = 1e-3
"""A joint this close to a range limit [rad or m], or past it, counts as at the limit."""
AT_LIMIT_SPEED = 0.999
"""A joint at this fraction of its speed limit or more counts as at the limit."""
LIMIT_RANGE = 1e10
"""Range limits beyond this [rad or m] are none (Pinocchio's "unlimited")."""


class Plant:
    """The arm's rigid-body dynamics with actuators (eq. 1-2), integrated per control period.

    Two fixed-step schemes, each with the :func:`simulate` ``substeps`` steps of
    h = dt / substeps per period and 4 ABA evaluations per step:

    * ``"rk4"``, classical RK4. Exact to round-off as it was before the exponential
      scheme existed. Stable while h λ_max <= 2.78 (its real-axis limit), λ_max the
      largest eigenvalue of (M + J_a)⁻¹ (V + C_a), the friction rate: a light wrist
      with damping (λ_max ≈ 15 000 1/s) diverges at the default h = 0.5 ms.
    * ``"exponential"``, the exponential RK4 scheme of Cox and Matthews (ETDRK4,
      :mod:`cartesian_lq._rk4`): the friction term −(M + J_a)⁻¹ (V + C_a) q̇ and q̇ = v
      are integrated exactly (matrix φ-functions of the friction matrix, frozen at the
      period's start configuration), the rest by the 4 RK4-type stages. Stable and
      accurate for any friction: it is exact for a constant torque on a constant
      inertia whatever h λ_max (``tests/test_stiff_plant.py``), and has the
      quasi-steady velocity (V + C_a)⁻¹ (τ − n − g) right when friction acts faster
      than h. Extra cost per period: one ``crba``, a Cholesky factor and the
      matrices' power series in (M + J_a)⁻¹ (V + C_a) where friction is slow against
      the step, a Jacobi eigen-decomposition of nv x nv where it is not (compiled, no
      BLAS; see :func:`cartesian_lq._rk4.friction_operators`). Its accuracy against
      substeps and scipy's Radau, and its cost per period against RK4 at the substeps
      its stability needs: ``benchmarks/README.md`` (``bench_simulation.py --plants``).

    ``"auto"`` (the default) takes ``"rk4"`` when the arm has no viscous friction
    (V + C_a = 0, e.g. the paper's arm: the results are bitwise those of RK4, at its
    speed) and ``"exponential"`` otherwise.

    Args:
        arm: the arm simulated (may differ from the controller's model).
        actuators: actuator model; default the arm's (ideal torque sources).
        disturbance: constant joint torque τ_d added to the dynamics, shape (nv,) [N m].
        integrator: one of :data:`INTEGRATORS`.

    Attributes:
        scheme: the scheme in use, ``"rk4"`` or ``"exponential"``.

    The actuators, the disturbance and the scheme are fixed at construction (read-only
    attributes): the stage arithmetic is chosen from them once.

    Raises:
        ParameterError: an unknown integrator.
    """

    def __init__(
        self,
        arm: Arm,
        actuators: Actuators | None = None,
        disturbance: object | None = None,
        integrator: str = "auto",
    ) -> None:
        arm.require_dynamics(actuators)  # masses needed, M + J_a regular
        self.arm = arm
        self._actuators = actuators if actuators is not None else arm.actuators
        self._disturbance = (
            np.zeros(arm.nv)
            if disturbance is None
            else as_vector("disturbance", disturbance, arm.nv).copy()
        )
        self._disturbance.setflags(write=False)
        self._model = arm.model
        self._data = arm.create_data()
        self._friction = arm.damping + self.actuators.damping
        self._has_friction = bool(np.any(self._friction))
        self._ideal = not np.any(self.actuators.rotor_inertia)
        integrator = choice("integrator", integrator, INTEGRATORS)
        if integrator == "auto":
            integrator = "exponential" if self._has_friction else "rk4"
        self.scheme = integrator
        self._exponential = integrator == "exponential"
        # B_a u_a + τ_d is u_a itself for unit gains and no disturbance
        self._drive_is_command = bool(
            np.all(self.actuators.gain == 1.0) and not np.any(self._disturbance)
        )
        rows = ETD_WORK_ROWS if self._exponential else WORK_ROWS
        work = np.zeros((rows, arm.nv))  # the scheme's stages and drive rows (see _rk4)
        work[-1] = self._friction  # D = V + C_a, the friction row
        self._work = work
        self._point = (work[0], work[1])
        self._torque_row, self._drive_row = work[-3], work[-2]
        limits = np.empty((LIMIT_ROWS, arm.nv))  # −u_max, u_max, B_a, τ_d
        limits[0] = self.actuators.command_limit
        np.negative(limits[0], out=limits[0])
        limits[1], limits[2], limits[3] = (
            self.actuators.command_limit,
            self.actuators.gain,
            self._disturbance,
        )
        self._limits = limits
        self._applied = np.empty(arm.nv)  # the clipped command of integrate()
        self._saturated = np.empty(arm.nv, dtype=bool)
        if self._exponential:  # the exponential scheme's matrices (see _rk4)
            self._rotor = np.array(self.actuators.rotor_inertia, dtype=float)
            self._friction_vector = np.array(self._friction, dtype=float)
            self._operators = np.empty((OPERATORS, arm.nv, arm.nv))
            self._operator_scratch = np.empty((OPERATOR_SCRATCH, arm.nv, arm.nv))
            self._rates = np.empty(arm.nv)
            self._phi = np.empty((2, 5))
        # q̈ of a stage: ABA called directly on the torque row τ_s = d − D q̇_s (the
        # stages write it) for ideal actuators and no subclass changing _acceleration,
        # else _acceleration on the drive row d
        direct = self._ideal and type(self)._acceleration is Plant._acceleration
        self._stage_acceleration = (
            partial(pin.aba, self._model, self._data) if direct else self._acceleration
        )
        self._stage_input = self._torque_row if direct else self._drive_row

    @property
    def actuators(self) -> Actuators:
        """The actuator model (eq. 2), fixed at construction."""
        return self._actuators

    @property
    def disturbance(self) -> np.ndarray:
        """The constant joint torque τ_d, shape (nv,) [N m] (read-only)."""
        return self._disturbance

    def acceleration(self, q: np.ndarray, v: np.ndarray, command: np.ndarray) -> np.ndarray:
        """q̈ [rad/s^2] for an actuator command u_a (not clipped here) at this instant.

        Args:
            q: joint positions, shape (nq,) [rad].
            v: joint velocities q̇, shape (nv,) [rad/s].
            command: actuator command u_a, shape (nv,) [N m], applied as is.

        Returns:
            The joint accelerations q̈, shape (nv,) [rad/s^2].
        """
        return self._acceleration(q, v, self.actuators.gain * command + self._disturbance)

    def _acceleration(self, q: np.ndarray, v: np.ndarray, drive: np.ndarray) -> np.ndarray:
        """q̈ for the drive torque B_a u_a + τ_d, friction and rotor inertia included."""
        tau = drive - self._friction * v if self._has_friction else drive
        if self._ideal:
            return pin.aba(self._model, self._data, q, v, tau)
        M = pin.crba(self._model, self._data, q)
        M = np.triu(M) + np.triu(M, 1).T + np.diag(self.actuators.rotor_inertia)
        return np.linalg.solve(M, tau - pin.nonLinearEffects(self._model, self._data, q, v))

    def friction_rates(self, q: np.ndarray) -> np.ndarray:
        """Eigenvalues λ of (M(q) + J_a)⁻¹ (V + C_a), ascending, shape (nv,) [1/s].

        The rates at which the viscous friction damps the joint velocities: λ dt >> 1
        is friction faster than the control period dt (h λ_max > 2.78 makes ``"rk4"``
        unstable at the step h).

        Args:
            q: the configuration the inertia M(q) is taken at, shape (nq,) [rad].
        """
        q = self.arm.check_configuration(q)
        M = self.arm.mass_matrix(q) + np.diag(self.actuators.rotor_inertia)
        D = np.sqrt(np.asarray(self._friction, dtype=float))
        factor = np.linalg.cholesky(M)
        scaled = np.linalg.solve(factor, np.diag(D))  # C⁻¹ D^½: λ of its Gram matrix
        return np.clip(np.linalg.eigvalsh(scaled @ scaled.T), 0.0, None)

    def integrate(
        self, q: np.ndarray, v: np.ndarray, command: np.ndarray, dt: float, substeps: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Advance (q, q̇) by dt with ``substeps`` steps, the command held (ZOH) and clipped.

        Classical RK4 or exponential RK4 steps (:attr:`scheme`).

        Args:
            q: joint positions at the start of the period, shape (nq,) [rad]
                (not modified).
            v: joint velocities q̇ at the start of the period, shape (nv,)
                [rad/s] (not modified).
            command: actuator command u_a held over the period, shape (nv,) [N m];
                clipped to the actuator limits.
            dt: the period integrated over [s].
            substeps: the number of fixed steps of dt / substeps.

        Returns:
            New arrays (q, q̇), shapes (nq,), (nv,); non-finite if the motion diverged.
        """
        command, _ = self.actuators.saturate(command)  # checked here; clipped again below
        q, v = np.array(q, dtype=float), np.array(v, dtype=float)
        start_period(
            command,
            self._limits,
            self._applied,
            self._saturated,
            q,
            v,
            q,
            v,
            self._work,
            self._drive_is_command,
        )
        self._advance(q, v, dt, substeps)
        return q, v

    def _advance(self, q: np.ndarray, v: np.ndarray, dt: float, substeps: int) -> bool:
        """Integrate (q, q̇) over dt in place, the drive rows set (:func:`_rk4.start_period`).

        The trusted path of :func:`simulate` and :meth:`integrate`: nothing is checked.

        Returns:
            Whether the new state is finite.
        """
        if self._exponential:
            return self._advance_exponential(q, v, dt, substeps)
        acceleration, torque = self._stage_acceleration, self._stage_input
        h = dt / substeps
        half, sixth = 0.5 * h, h / 6.0
        W = self._work
        q_s, v_s = self._point
        finite = True
        for _ in range(substeps):  # classical RK4; stage arithmetic compiled
            rk4_stage(q, v, acceleration(q, v, torque), half, 0, W)
            rk4_stage(q, v, acceleration(q_s, v_s, torque), half, 1, W)
            rk4_stage(q, v, acceleration(q_s, v_s, torque), h, 2, W)
            finite = rk4_finish(q, v, acceleration(q_s, v_s, torque), sixth, W)
        return finite

    def _advance_exponential(self, q: np.ndarray, v: np.ndarray, dt: float, substeps: int) -> bool:
        """Exponential RK4 steps in place, the friction matrix frozen at the period's start."""
        acceleration, torque = self._stage_acceleration, self._stage_input
        h = dt / substeps
        ops, E = self._operators, self._work
        if not (
            finite_state(q, v)
            and friction_operators(
                pin.crba(self._model, self._data, q),
                self._rotor,
                self._friction_vector,
                h,
                ops,
                self._operator_scratch,
                self._rates,
                self._phi,
            )
        ):  # a diverged state or no positive definite M + J_a: nothing to integrate
            q.fill(np.nan)
            v.fill(np.nan)
            return False
        tau = 0.5 * h
        q_s, v_s = self._point
        finite = True
        for _ in range(substeps):  # stage arithmetic compiled (see _rk4)
            etd_stage(q, v, acceleration(q, v, torque), 0, tau, ops, E)
            etd_stage(q, v, acceleration(q_s, v_s, torque), 1, tau, ops, E)
            etd_stage(q, v, acceleration(q_s, v_s, torque), 2, tau, ops, E)
            finite = etd_finish(q, v, acceleration(q_s, v_s, torque), h, ops, E)
        return finite

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic plus potential energy [J] (rotor inertia included).

        Args:
            q: joint positions, shape (nq,) [rad].
            v: joint velocities q̇, shape (nv,) [rad/s].
        """
        kinetic = pin.computeKineticEnergy(self._model, self._data, q, v)
        kinetic += 0.5 * float(v @ (self.actuators.rotor_inertia * v))
        return float(kinetic + pin.computePotentialEnergy(self._model, self._data, q))


@dataclass
class SimulationResult:
    """Time-stamped record of a closed-loop run, with its metrics.

    Arrays have a leading time axis of K samples at t = k dt (the state at the
    beginning of each control period and the command applied over it).

    Attributes:
        t: shape (K,) [s].
        q, v: joint positions (K, nq) [rad] and velocities (K, nv) [rad/s] (true).
        command: u_a applied (after clipping), shape (K, nv) [N m].
        saturated: whether each joint's command was clipped, by the controller
            (its diagnostics) or by the plant's limits, shape (K, nv).
        tip_position: tip origin in the base frame, shape (K, 3) [m].
        tip_rotation: tip rotation, shape (K, 3, 3).
        reference_position, reference_velocity: shape (K, 3) [m], [m/s].
        reference_rotation: shape (K, 3, 3), or None without orientation.
        coordinates: x1A (task then extra coordinates) at the true q in the chart in
            use, shape (K, m) [m, rad]; None if the controller has no coordinates.
        coordinate_error: Δx1A the controller saw, shape (K, m), or None.
        chart: orientation chart in use per sample, shape (K,).
        step_time: wall time of each controller step, shape (K,) [s].
        dt: control period [s].
        meta: free-form description (arm, controller settings).
        diverged: True if the state became non-finite (the run stops there).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    command: np.ndarray
    saturated: np.ndarray
    tip_position: np.ndarray
    tip_rotation: np.ndarray
    reference_position: np.ndarray
    reference_velocity: np.ndarray
    reference_rotation: np.ndarray | None
    coordinates: np.ndarray | None
    coordinate_error: np.ndarray | None
    chart: np.ndarray
    step_time: np.ndarray
    dt: float
    meta: dict = field(default_factory=dict)
    diverged: bool = False

    # ----------------------------------------------------------------- metrics
    @property
    def position_error(self) -> np.ndarray:
        """Tip position minus reference, shape (K, 3) [m]."""
        return self.tip_position - self.reference_position

    @property
    def orientation_error(self) -> np.ndarray | None:
        """Angle of R_refᵀ R_tip per sample, shape (K,) [rad], or None."""
        if self.reference_rotation is None:
            return None
        relative = np.einsum("kji,kjl->kil", self.reference_rotation, self.tip_rotation)
        cosine = np.clip(0.5 * (np.trace(relative, axis1=1, axis2=2) - 1.0), -1.0, 1.0)
        return np.arccos(cosine)

    def after(self, t_start: float) -> np.ndarray:
        """Boolean mask of the samples with t >= t_start, shape (K,).

        Args:
            t_start: the first time kept [s] (a sample within 1e-12 s before it counts).
        """
        return self.t >= t_start - 1e-12

    def metrics(self, t_start: float = 0.0, axes: str = "xyz") -> dict[str, Any]:
        """Summary numbers over t >= t_start (SI units; errors of the chosen axes).

        Keys: ``max_position_error_mm``, ``rms_position_error_mm``,
        ``max_orientation_error_rad`` (None without orientation), ``peak_torque_Nm``
        (per joint), ``rms_torque_Nm`` (per joint), ``integral_u2`` (∫ Σ u_a² dt
        [N² m² s]), ``peak_joint_speed_rad_s``, ``saturated_fraction`` (of samples
        with any joint clipped), ``all_finite``, ``step_time_us_median``,
        ``step_time_us_p99``, ``diverged``, and :meth:`limit_metrics`'
        ``range_margin``, ``peak_speed_ratio``, ``time_at_limit_s``.

        Args:
            t_start: the samples before this time are left out [s] (e.g. a transient).
            axes: the base-frame axes whose position error counts, a subset of
                ``"xyz"`` (e.g. ``"xz"`` for an arm moving in that plane).
        """
        mask = self.after(t_start)
        rows = ["xyz".index(a) for a in axes]
        error = self.position_error[mask][:, rows]
        distance = np.linalg.norm(error, axis=1)
        command = self.command[mask]
        orientation = self.orientation_error
        arrays = [self.q, self.v, self.command, self.tip_position]
        return {
            "max_position_error_mm": float(distance.max() * 1e3) if distance.size else None,
            "rms_position_error_mm": float(np.sqrt(np.mean(distance**2)) * 1e3)
            if distance.size
            else None,
            "max_orientation_error_rad": None
            if orientation is None
            else float(orientation[mask].max()),
            "peak_torque_Nm": np.abs(command).max(axis=0).tolist(),
            "rms_torque_Nm": np.sqrt(np.mean(command**2, axis=0)).tolist(),
            "integral_u2": float(np.sum(command**2) * self.dt),
            "peak_joint_speed_rad_s": float(np.abs(self.v[mask]).max()),
            "saturated_fraction": float(np.mean(np.any(self.saturated[mask], axis=1))),
            "all_finite": bool(all(np.all(np.isfinite(a)) for a in arrays)) and not self.diverged,
            "step_time_us_median": float(np.median(self.step_time) * 1e6),
            "step_time_us_p99": float(np.percentile(self.step_time, 99) * 1e6),
            "diverged": self.diverged,
            **self.limit_metrics(t_start),
        }

    def limit_metrics(self, t_start: float = 0.0) -> dict[str, Any]:
        """How near the joints came to their limits (over t >= t_start), from ``meta``.

        Keys (None where the run records no limits, e.g. a result saved before them):
        ``range_margin`` per joint the smallest distance to the nearer range limit
        [rad or m], negative past it (None for a joint without limits);
        ``peak_speed_ratio`` the largest |q̇| / q̇_max of any joint (None if none has a
        limit); ``time_at_limit_s`` how long some joint was within
        :data:`AT_LIMIT_RANGE` of a range limit or past it, or at more than
        :data:`AT_LIMIT_SPEED` of its speed limit [s].

        Args:
            t_start: the samples before this time are left out [s].
        """
        limits = self.meta.get("joint_limits")
        empty = {"range_margin": None, "peak_speed_ratio": None, "time_at_limit_s": None}
        if not limits:
            return empty
        mask = self.after(t_start)
        q, v = self.q[mask], self.v[mask]
        nan = float("nan")
        lower = np.array([nan if x is None else x for x in limits["lower"]], dtype=float)
        upper = np.array([nan if x is None else x for x in limits["upper"]], dtype=float)
        speed = np.array([nan if x is None else x for x in limits["velocity"]], dtype=float)
        margin = np.fmin(q - lower, upper - q)  # NaN only where a joint has neither limit
        at = np.zeros(q.shape[0], dtype=bool)
        if margin.size:
            at |= np.any(margin <= AT_LIMIT_RANGE, axis=1)
        ratio = np.abs(v) / speed
        if ratio.size:
            at |= np.any(ratio >= AT_LIMIT_SPEED, axis=1)
        closest = [
            None if column.size == 0 or np.all(np.isnan(column)) else float(np.nanmin(column))
            for column in margin.T
        ]
        finite_ratio = ratio[:, np.isfinite(speed)]
        return {
            "range_margin": closest,
            "peak_speed_ratio": float(np.max(finite_ratio)) if finite_ratio.size else None,
            "time_at_limit_s": float(np.count_nonzero(at) * self.dt),
        }

    # ---------------------------------------------------------------- storage
    def save(self, path: str | Path) -> Path:
        """Write the result to a ``.npz`` file; returns the path.

        Args:
            path: the file written; ``.npz`` is appended unless it ends in it.
        """
        path = Path(path)
        arrays = {
            name: getattr(self, name) for name in _ARRAY_FIELDS if getattr(self, name) is not None
        }
        header = {"dt": self.dt, "meta": self.meta, "diverged": self.diverged}
        np.savez_compressed(path, header=np.array(json.dumps(header)), **arrays)
        return path if path.suffix == ".npz" else path.with_suffix(path.suffix + ".npz")

    @classmethod
    def load(cls, path: str | Path) -> SimulationResult:
        """Read a result written by :meth:`save`.

        Args:
            path: the ``.npz`` file :meth:`save` wrote.
        """
        with np.load(Path(path), allow_pickle=False) as archive:
            header = json.loads(str(archive["header"]))
            arrays: dict[str, Any] = {
                name: archive[name] if name in archive else None for name in _ARRAY_FIELDS
            }
        return cls(**arrays, dt=header["dt"], meta=header["meta"], diverged=header["diverged"])


_ARRAY_FIELDS = (
    "t",
    "q",
    "v",
    "command",
    "saturated",
    "tip_position",
    "tip_rotation",
    "reference_position",
    "reference_velocity",
    "reference_rotation",
    "coordinates",
    "coordinate_error",
    "chart",
    "step_time",
)


def simulate(
    arm: Arm,
    controller: Controller,
    reference: Reference,
    q0: object,
    *,
    v0: object | None = None,
    duration: float,
    plant: Arm | Plant | None = None,
    substeps: int = 2,
    noise: SensorNoise | None = None,
    disturbance: object | None = None,
    progress: bool | Callable[[int, int], None] = False,
) -> SimulationResult:
    """Run ``controller`` on the plant for ``duration`` seconds tracking ``reference``.

    Args:
        arm: the controller's arm (used for the recorded tip pose).
        controller: any :class:`Controller` (:class:`CartesianLQController`, the
            baselines, a user's object with ``dt``, ``needs_window``,
            ``step_reference`` and ``reset``); its optional capabilities
            (:class:`PreviewCapable`, :class:`TaskSpaceCapable`,
            :class:`DiagnosticsCapable`) are checked once, before the first step.
        reference: the reference (physical, base frame).
        q0: initial configuration, shape (nq,) [rad].
        v0: initial joint velocity, shape (nv,) [rad/s]; default at rest.
        duration: simulated time [s], > 0.
        plant: the simulated arm (an :class:`Arm` or a :class:`Plant`); default the
            controller's own model.
        substeps: integration steps per control period, >= 1 (RK4 or exponential RK4,
            see :class:`Plant`; the default's accuracy: ``benchmarks/README.md``).
        noise: sensor noise on the measured q, q̇.
        disturbance: constant joint torque added to the plant, shape (nv,) [N m]
            (only when ``plant`` is not already a :class:`Plant`).
        progress: show a progress bar (tqdm), or a callback ``(k, K)``.

    Returns:
        The :class:`SimulationResult`.

    Raises:
        ParameterError: duration <= 0, substeps < 1.
        ShapeError, NonFiniteError: bad q0, v0 or disturbance.
    """
    duration = positive_float("duration", duration)
    if isinstance(substeps, bool) or not isinstance(substeps, int | np.integer) or substeps < 1:
        raise ParameterError(f"substeps must be an integer >= 1, got {substeps!r}")
    q = arm.check_configuration(q0, "q0")
    v = np.zeros(arm.nv) if v0 is None else arm.check_velocity(v0, "v0")
    if isinstance(plant, Plant):
        if disturbance is not None:
            raise ParameterError("give the disturbance to the Plant, not to simulate()")
        sim_plant = plant
    else:
        sim_plant = Plant(plant or arm, disturbance=None if disturbance is None else disturbance)
    if sim_plant.arm.nv != arm.nv:
        raise ParameterError(f"the plant has {sim_plant.arm.nv} joints, the arm {arm.nv}")
    dt = controller.dt
    steps = max(1, round(duration / dt))
    # the optional capabilities, checked once (see Controller)
    window = controller.needs_window
    horizon = (controller.horizon or 0) if isinstance(controller, PreviewCapable) else 0
    task_space = controller if isinstance(controller, TaskSpaceCapable) else None
    coordinate_map = task_space.coordinates if task_space is not None else None
    frame_id = arm.frame_id(None if task_space is None else getattr(task_space.task, "frame", None))
    reporter = controller if isinstance(controller, DiagnosticsCapable) else None

    record = _Recorder(steps, arm, coordinate_map, reference.has_orientation)
    record.q[0], record.v[0] = q, v
    controller.reset()
    bar = _progress_bar(progress, steps)
    # The whole reference at once (vectorised); each step sees views of it.
    samples = reference.window(0.0, dt, steps - 1 + (horizon if window else 0))
    advance = _period_advance(sim_plant, record, dt, substeps)
    noise_rows = _NoiseRows(noise, arm.nq, arm.nv) if noise is not None else None
    step, clock, command_shape = controller.step_reference, time.perf_counter, (arm.nv,)
    q_rows, v_rows, times = record.q, record.v, record.step_time
    controller_flags = record.controller_saturated
    errors, chart_names = record.coordinate_error, record.charts
    count, diverged = steps, False
    for k in range(steps):
        target = samples.segment(k, horizon) if window else samples._sample_view(k)
        q, v = q_rows[k], v_rows[k]
        q_measured, v_measured = (q, v) if noise_rows is None else noise_rows.add(k, q, v)
        start = clock()
        command = step(q_measured, v_measured, target)
        times[k] = clock() - start
        if not (
            type(command) is np.ndarray
            and command.shape == command_shape
            and command.dtype == np.float64
            and command.flags.c_contiguous
        ):
            command = _command_array(command, command_shape)
        finite = advance(k, command)  # clips into the record, then integrates into row k + 1
        if reporter is not None:
            diagnostics = reporter.diagnostics
            flags = getattr(diagnostics, "saturated", None)
            if flags is not None:  # the controller clipped its own command already
                controller_flags[k] = flags
            chart_names.append(getattr(diagnostics, "chart", "zyz"))
            if errors is not None:
                error = getattr(diagnostics, "error", None)
                if error is not None:
                    errors[k] = error
        else:
            chart_names.append("zyz")
        if bar is not None:
            bar(k, steps)
        if not finite:
            diverged, count = True, k + 1
            break
    record.truncate(count)
    record.finish(frame_id, samples, dt)
    meta = {
        "arm": arm.name,
        "controller": type(controller).__name__,
        "settings": _settings(controller),
        "duration": duration,
        "substeps": substeps,
        "integrator": getattr(sim_plant, "scheme", "rk4"),
        "plant": sim_plant.arm.name,
        "joint_limits": _joint_limits(sim_plant.arm),
    }
    return record.result(dt, meta, diverged)


def _joint_limits(arm: Arm) -> dict[str, list[float | None]]:
    """The plant's range and speed limits for :meth:`SimulationResult.metrics` (None: none)."""

    def finite(values: np.ndarray) -> list[float | None]:
        return [float(x) if np.isfinite(x) and abs(x) < LIMIT_RANGE else None for x in values]

    return {
        "lower": finite(arm.lower_limits),
        "upper": finite(arm.upper_limits),
        "velocity": finite(arm.velocity_limits),
    }


def _command_array(command: object, shape: tuple[int]) -> np.ndarray:
    """A controller's command as a C-contiguous float array of ``shape``, checked."""
    array = np.ascontiguousarray(command, dtype=float)
    if array.shape != shape:
        raise ShapeError(f"command must have shape {shape}, got shape {array.shape}")
    return array


def _period_advance(plant: Plant, record: _Recorder, dt: float, substeps: int):
    """``advance(k, command)``: clip into the record's row k, integrate into row k + 1.

    Returns whether the state of row k + 1 is finite. A :class:`Plant` whose
    :meth:`Plant.integrate` is its own integrates in place in the record (no copies, no
    checks: the command is the loop's, checked); a subclass with its own ``integrate``
    (another plant's dynamics, or a varying period) is called through it.
    """
    q_rows, v_rows = record.q, record.v
    applied_rows, flag_rows = record.command, record.saturated
    if type(plant).integrate is Plant.integrate:
        limits, work, unit = plant._limits, plant._work, plant._drive_is_command
        integrate = plant._advance

        def advance(k: int, command: np.ndarray) -> bool:
            q, v = q_rows[k + 1], v_rows[k + 1]
            start_period(
                command,
                limits,
                applied_rows[k],
                flag_rows[k],
                q_rows[k],
                v_rows[k],
                q,
                v,
                work,
                unit,
            )
            return integrate(q, v, dt, substeps)

        return advance
    saturate, integrate_general = plant.actuators.saturate, plant.integrate

    def advance_general(k: int, command: np.ndarray) -> bool:
        applied, saturated = saturate(command)
        applied_rows[k], flag_rows[k] = applied, saturated
        q, v = integrate_general(q_rows[k], v_rows[k], applied, dt, substeps)
        q_rows[k + 1], v_rows[k + 1] = q, v
        return finite_state(q_rows[k + 1], v_rows[k + 1])

    return advance_general


class _NoiseRows:
    """The sensor noise of every step, drawn a block of steps at a time.

    A block's draws are the per-step draws (q's then q̇'s, step after step) in one call,
    so the numbers are those of one ``normal(0, 1, nq)`` and one ``normal(0, 1, nv)``
    per step.
    """

    BLOCK = 1024
    """Steps drawn at once."""

    def __init__(self, noise: SensorNoise, nq: int, nv: int) -> None:
        self._rng = np.random.default_rng(noise.seed)
        self._noise, self._nq, self._nv = noise, nq, nv
        self._start = -self.BLOCK
        self._q = self._v = np.empty((0, nq))

    def add(self, k: int, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The measured (q, q̇) of step k: the true ones plus the step's noise."""
        j = k - self._start
        if j >= self.BLOCK:
            self._start, j = k, 0
            draws = self._rng.normal(0.0, 1.0, (self.BLOCK, self._nq + self._nv))
            self._q = draws[:, : self._nq] * self._noise.position_std
            self._v = draws[:, self._nq :] * self._noise.velocity_std
        return q + self._q[j], v + self._v[j]


class _Recorder:
    """The run's arrays, written row by row by the loop, the rest derived by :meth:`finish`.

    q and q̇ have one row more than the steps: the loop integrates each period into the
    next row; :meth:`truncate` keeps the recorded ones.
    """

    def __init__(self, steps: int, arm: Arm, coordinate_map, has_orientation: bool) -> None:
        self.arm, self.map = arm, coordinate_map
        m = coordinate_map.size if coordinate_map is not None else 0
        self.q = np.zeros((steps + 1, arm.nq))
        self.v = np.zeros((steps + 1, arm.nv))
        self.command = np.zeros((steps, arm.nv))
        self.saturated = np.zeros((steps, arm.nv), dtype=bool)  # by the plant's limits
        self.controller_saturated = np.zeros((steps, arm.nv), dtype=bool)  # its diagnostics
        self.step_time = np.zeros(steps)
        self.coordinate_error = np.full((steps, m), np.nan) if m else None
        self.charts: list[str] = []
        self.arrays: dict[str, Any] = {
            "t": np.zeros(steps),
            "q": self.q,
            "v": self.v,
            "command": self.command,
            "saturated": self.saturated,
            "tip_position": np.zeros((steps, 3)),
            "tip_rotation": np.zeros((steps, 3, 3)),
            "reference_position": np.zeros((steps, 3)),
            "reference_velocity": np.zeros((steps, 3)),
            "reference_rotation": np.zeros((steps, 3, 3)) if has_orientation else None,
            "coordinates": np.zeros((steps, m)) if m else None,
            "coordinate_error": self.coordinate_error,
            "chart": np.full(steps, "zyz", dtype="<U3"),
            "step_time": self.step_time,
        }

    def finish(self, frame_id: int, samples: ReferenceWindow, dt: float) -> None:
        """Saturation flags, reference, tip placements and coordinates of the recorded states."""
        a, model = self.arrays, self.arm.model
        count = a["t"].size
        np.logical_or(a["saturated"], self.controller_saturated[:count], out=a["saturated"])
        a["t"][:] = np.arange(count) * dt  # k dt, as the loop's clock
        a["chart"][:] = self.charts[:count]
        a["reference_position"][:] = samples.positions[:count]
        a["reference_velocity"][:] = samples.velocities[:count]
        if a["reference_rotation"] is not None and samples.rotations is not None:
            a["reference_rotation"][:] = samples.rotations[:count]
        data = self.arm.create_data()
        batch = None if self.map is None else self.map.batch_frames()
        if a["coordinates"] is not None and batch is None:  # a custom extra coordinate
            for k, q in enumerate(a["q"]):
                pin.framesForwardKinematics(model, data, q)
                placement = self.arm.placement_from_data(data, frame_id)
                a["tip_position"][k] = placement.translation
                a["tip_rotation"][k] = placement.rotation
                a["coordinates"][k] = self.map.values(data, q, str(a["chart"][k]))
            return
        world, rotation = self.arm.world_trajectories(a["q"], batch or (), frame_id)
        a["tip_position"][:], a["tip_rotation"][:] = self.arm.base_from_world(
            world[frame_id], rotation
        )
        if a["coordinates"] is not None:
            a["coordinates"][:] = self.map.values_batch(
                a["q"], world, a["tip_position"], a["tip_rotation"], a["chart"]
            )

    def truncate(self, count: int) -> None:
        for name, array in self.arrays.items():
            if array is not None:
                self.arrays[name] = array[:count]

    def result(self, dt: float, meta: dict, diverged: bool) -> SimulationResult:
        return SimulationResult(**self.arrays, dt=dt, meta=meta, diverged=diverged)


def _settings(controller: object) -> dict[str, object]:
    """The controller's settings as flat values for the run's record.

    Its ``settings_record()`` where it has one (:meth:`CartesianLQController.
    settings_record <cartesian_lq.controller.CartesianLQController.settings_record>`),
    and its ``dt``.
    """
    record = getattr(controller, "settings_record", None)
    settings: dict[str, object] = dict(record()) if callable(record) else {}
    if "dt" not in settings and hasattr(controller, "dt"):
        settings["dt"] = controller.dt
    return settings


def _progress_bar(progress, steps: int):
    if callable(progress):
        return progress
    if not progress:
        return None
    from tqdm.auto import tqdm

    bar = tqdm(total=steps, unit="step", leave=False)

    def update(k: int, total: int) -> None:
        bar.update(1)
        if k + 1 == total:
            bar.close()

    return update
