r"""Classical Cartesian tracking controllers, to compare the LQ controller against.

Both run on the same :class:`~cartesian_lq.Arm`, take the same references
(:class:`~cartesian_lq.references.ReferenceSample`) and the same actuator limits as
:class:`~cartesian_lq.CartesianLQController`, and expose the interface that
:func:`~cartesian_lq.simulation.simulate` uses (``dt``, ``needs_window``, ``horizon``,
``reset()``, ``step_reference(q, v, sample)``, ``diagnostics``, ``coordinates``,
``task``).

* :class:`ResolvedRateController` is the "conventional" scheme of the paper's
  introduction: the Cartesian reference is first transformed into a joint reference
  (q_d, q̇_d, q̈_d) by resolved-rate inverse kinematics with damped least squares,
  integrated on its own, and that joint reference is then tracked by computed-torque
  joint PD control.
* :class:`OperationalSpaceController` is task-space inverse dynamics (Khatib 1987):
  the task acceleration is commanded directly through the operational-space inertia
  Λ, and a posture PD acts in the dynamically consistent null space.

Task errors
-----------
For every task kind the error is e = x(q) − x_ref in base axes: position rows
[m] (x, y for ``"planar"``; x, y, z for ``"position"`` and ``"pose"``) and, for
``"pose"``, the rotation-vector error e_R = log(R Rᵣᵀ) [rad] (the log map of SO(3),
expressed in the base frame), never Euler angles. With R = exp([e_R]ₓ) Rᵣ,
ė_R ≈ ω − ωᵣ for small errors, so the Jacobian of e is the frame Jacobian J (rows
[linear; angular], base axes) and no chart singularity exists. The diagnostics'
``chart`` only names the Euler chart in which the simulator records the pose
(chosen by a :class:`~cartesian_lq.ChartPolicy` so that recording never hits θ = 0).

Reference acceleration
----------------------
References give position and velocity only. Both controllers use the backward
difference a_ref(k) = (ṙ(k) − ṙ(k−1)) / dt of the reference velocity (zero at the
first step after :meth:`reset`), exact for references whose velocity is linear in time
over a sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .. import charts
from .._checks import as_vector, positive_float
from ..actuators import Actuators
from ..arm import Arm
from ..coordinates import TASK_KINDS, CoordinateMap, TaskCoordinates
from ..errors import ParameterError, ShapeError
from ..references import ReferenceSample, ReferenceWindow

__all__ = [
    "BaselineDiagnostics",
    "OperationalSpaceController",
    "ResolvedRateController",
    "damped_pseudoinverse",
    "damped_task_inertia",
    "task_error",
]


@dataclass
class BaselineDiagnostics:
    """What the last ``step_reference`` of a baseline controller did.

    Attributes:
        chart: Euler chart the simulator records the pose in (``"zyz"`` or ``"rpy"``;
            not used by the control law).
        error: task error e = x(q) − x_ref at the measured q, shape (p,) [m, rad]
            (rotation-vector error for ``"pose"``, see the module docstring).
        saturated: per joint, whether the command was clipped, shape (nv,).
        command: u_a before clipping, shape (nv,) [N m].
        damping: damping used in the last inversion (λ of the DLS for the
            resolved-rate scheme [m], μ of :func:`damped_task_inertia` for the OSC,
            dimensionless); 0 far from singularities.
        min_singular_value: resolved rate: smallest singular value of the task
            Jacobian at q_d [m]; OSC: smallest eigenvalue s_min of the scaled
            J M⁻¹ Jᵀ (dimensionless, <= 1).
        ik_error: resolved rate only: task error of the joint reference q_d,
            shape (p,) [m, rad]; None for the OSC.
        speed_scale: resolved rate only: factor (<= 1) applied to q̇_d to respect the
            joint velocity limits; 1.0 for the OSC.
    """

    chart: str
    error: np.ndarray
    saturated: np.ndarray
    command: np.ndarray
    damping: float
    min_singular_value: float
    ik_error: np.ndarray | None = None
    speed_scale: float = 1.0


def task_error(
    task: TaskCoordinates,
    position: np.ndarray,
    rotation: np.ndarray,
    reference_position: np.ndarray,
    reference_rotation: np.ndarray | None,
) -> np.ndarray:
    """Task error e = x − x_ref in base axes, shape (p,) [m, rad].

    Args:
        task: the task coordinates (kind ``"pose"``, ``"position"`` or ``"planar"``).
        position: frame origin, shape (3,) [m].
        rotation: frame rotation, shape (3, 3).
        reference_position: shape (3,) [m].
        reference_rotation: shape (3, 3); needed for ``"pose"`` only.

    Returns:
        For ``"pose"``: [p − p_ref; log(R R_refᵀ)] (6,); otherwise the selected
        position components of p − p_ref.
    """
    linear = position - reference_position
    if not task.has_orientation:
        return linear[list(TASK_KINDS[task.kind])]
    angular = pin.log3(rotation @ np.asarray(reference_rotation).T)
    return np.concatenate((linear, angular))


def damped_pseudoinverse(
    J: np.ndarray, damping: float, singular_region: float
) -> tuple[np.ndarray, float, float, np.ndarray]:
    r"""Damped least-squares inverse J⁺_λ = Jᵀ(JJᵀ + λ²I)⁻¹ with adaptive damping.

    The damping is zero away from singularities and grows smoothly inside the
    singular region (Nakamura & Hanafusa 1986, Chiaverini 1997):

    λ² = λ_max² (1 − (σ_min / ε)²) if σ_min < ε, else 0,

    with σ_min the smallest singular value of J, λ_max = ``damping`` and
    ε = ``singular_region``. With λ > 0 the inverse is bounded by 1/(2λ).

    Args:
        J: task Jacobian, shape (p, nv).
        damping: λ_max [units of J], >= 0.
        singular_region: ε [units of J], > 0.

    Returns:
        (J⁺_λ of shape (nv, p), λ, σ_min, N) with N = I − V_r V_rᵀ of shape
        (nv, nv) the orthogonal projector onto the null space of J (V_r: right
        singular vectors with σ > 1e-9 σ_max).
    """
    U, s, Vt = np.linalg.svd(J, full_matrices=True)
    rank_count = min(J.shape)
    sigma = s[:rank_count]
    sigma_min = float(sigma.min()) if sigma.size else 0.0
    if sigma_min < singular_region:
        lam2 = damping**2 * (1.0 - (sigma_min / singular_region) ** 2)
    else:
        lam2 = 0.0
    factors = sigma / (sigma**2 + lam2) if lam2 > 0.0 else 1.0 / sigma
    V = Vt.T
    pinv = (V[:, :rank_count] * factors) @ U[:, :rank_count].T
    tol = 1e-9 * (float(sigma.max()) if sigma.size else 1.0)
    Vr = V[:, :rank_count][:, sigma > tol]
    N = np.eye(J.shape[1]) - Vr @ Vr.T
    return pinv, float(np.sqrt(lam2)), sigma_min, N


def damped_task_inertia(
    Lambda_inv: np.ndarray, damping: float, singular_region: float
) -> tuple[np.ndarray, float, float]:
    r"""Operational-space inertia Λ = (J M⁻¹ Jᵀ)⁻¹, damped near singularities.

    J M⁻¹ Jᵀ mixes units (1/kg on position rows, 1/(kg m²) on rotation rows), so
    it is first scaled to a unit diagonal, S = D⁻¹ (J M⁻¹ Jᵀ) D⁻¹ with
    D = diag(J M⁻¹ Jᵀ)^½; S is dimensionless and loses rank exactly where J does.
    With S = V diag(s) Vᵀ and the adaptive damping of :func:`damped_pseudoinverse`,
    μ² = μ_max² (1 − (s_min / ε)²) if s_min < ε, else 0,

    Λ = D⁻¹ V diag(s / (s² + μ²)) Vᵀ D⁻¹.

    Away from singularities (s_min >= ε) this is the exact inverse; at a
    singularity the lost direction gets a bounded inertia (at most 1/(2μ_max) in
    the scaled coordinates) instead of an infinite one.

    Args:
        Lambda_inv: J M⁻¹ Jᵀ, shape (p, p), symmetric positive semi-definite.
        damping: μ_max (dimensionless), >= 0.
        singular_region: ε (dimensionless), > 0.

    Returns:
        (Λ of shape (p, p), μ, s_min).
    """
    diagonal = np.diag(Lambda_inv)
    floor = 1e-12 * max(float(diagonal.max()), 1e-300)
    d = np.sqrt(np.maximum(diagonal, floor))
    S = Lambda_inv / d[:, None] / d[None, :]
    s, V = np.linalg.eigh(0.5 * (S + S.T))
    s = np.maximum(s, 0.0)
    s_min = float(s.min())
    mu2 = damping**2 * (1.0 - (s_min / singular_region) ** 2) if s_min < singular_region else 0.0
    if mu2 > 0.0:
        factors = s / (s**2 + mu2)
    else:
        factors = 1.0 / s
    Lambda = (V * factors) @ V.T / d[:, None] / d[None, :]
    return Lambda, float(np.sqrt(mu2)), s_min


class _Baseline:
    """Shared plumbing: task, coordinate map, validation, reference handling."""

    def __init__(
        self,
        arm: Arm,
        *,
        coordinates: str | TaskCoordinates,
        dt: float,
        actuators: Actuators | None,
        posture: object | None,
        chart_policy: charts.ChartPolicy | None,
    ) -> None:
        arm.require_dynamics(actuators)  # masses needed, M + J_a regular
        self.arm = arm
        self.dt = positive_float("dt", dt)
        if isinstance(coordinates, str):
            coordinates = TaskCoordinates(coordinates)
        if not isinstance(coordinates, TaskCoordinates):
            raise ParameterError(
                "coordinates must be 'pose', 'position', 'planar' or a TaskCoordinates, "
                f"got {coordinates!r}"
            )
        self.task = coordinates
        self.coordinates = CoordinateMap(arm, coordinates)
        self.actuators = actuators if actuators is not None else arm.actuators
        if self.actuators.size != arm.nv:
            raise ShapeError(
                f"actuators describe {self.actuators.size} joints, the arm has {arm.nv}"
            )
        self.posture = (
            np.array(arm.q_nominal, dtype=float)
            if posture is None
            else as_vector("posture", posture, arm.nq)
        )
        self.chart_policy = chart_policy or charts.ChartPolicy()
        self._frame_id = arm.frame_id(coordinates.frame)
        self._rows = list(TASK_KINDS[coordinates.kind])
        self._jacobian_rows = list(range(6)) if coordinates.has_orientation else self._rows
        self._friction = arm.damping + self.actuators.damping
        self._gain = self.actuators.gain
        self._rotor = np.asarray(self.actuators.rotor_inertia)
        self._data = arm.create_data()
        self._world_to_base = arm.base_in_world.rotation.T.copy()

    @property
    def needs_window(self) -> bool:
        """Always False: the baselines use the current reference sample only."""
        return False

    @property
    def horizon(self) -> None:
        """No preview: None."""
        return None

    @property
    def diagnostics(self) -> BaselineDiagnostics | None:
        """Diagnostics of the last step (None before the first)."""
        return self._diagnostics

    def reset(self) -> None:
        """Forget the internal state (joint reference, previous reference velocity)."""
        self._diagnostics: BaselineDiagnostics | None = None
        self._previous_velocity: np.ndarray | None = None
        self._chart = self.chart_policy.preferred

    # ------------------------------------------------------------- reference
    def _unpack(
        self, reference: ReferenceSample | ReferenceWindow
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
        """(position (3,), rotation|None, task velocity (p,), task acceleration (p,))."""
        if isinstance(reference, ReferenceWindow):
            reference = reference[0]
        if not isinstance(reference, ReferenceSample):
            raise ParameterError(
                "step_reference needs a ReferenceSample (or a ReferenceWindow, whose first "
                f"sample is used), got {type(reference).__name__}"
            )
        if self.task.has_orientation:
            if reference.rotation is None or reference.angular_velocity is None:
                raise ShapeError(
                    "pose coordinates need a reference with orientation (rotation and "
                    "angular velocity); use Reference.with_orientation(rotation)"
                )
            velocity = np.concatenate((reference.velocity, reference.angular_velocity))
        else:
            velocity = np.asarray(reference.velocity)[self._rows]
        if self._previous_velocity is None:
            acceleration = np.zeros_like(velocity)
        else:
            acceleration = (velocity - self._previous_velocity) / self.dt
        self._previous_velocity = velocity.copy()
        return np.asarray(reference.position), reference.rotation, velocity, acceleration

    # ------------------------------------------------------------ kinematics
    def _kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(position (3,), rotation (3, 3), task Jacobian (p, nv)) at q (into self._data)."""
        model, data = self.arm.model, self._data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        placement = self.arm.placement_from_data(data, self._frame_id)
        J = self.arm.frame_jacobian_from_data(data, self._frame_id)[self._jacobian_rows]
        return placement.translation.copy(), placement.rotation.copy(), J

    def _record_chart(self, rotation: np.ndarray) -> str:
        if self.task.has_orientation:
            self._chart = self.chart_policy.select(rotation, self._chart)
        return self._chart

    def _inertia(self, q: np.ndarray) -> np.ndarray:
        M = pin.crba(self.arm.model, self._data, q)
        M = np.triu(M) + np.triu(M, 1).T
        if np.any(self._rotor):
            M = M + np.diag(self._rotor)
        return M

    def _inverse_inertia(self, q: np.ndarray, M: np.ndarray) -> np.ndarray:
        """(M + J_a)⁻¹, symmetric, shape (nv, nv); M from :meth:`_inertia` at q."""
        if np.any(self._rotor):
            return np.linalg.inv(M)
        Minv = pin.computeMinverse(self.arm.model, self._data, q)
        return np.triu(Minv) + np.triu(Minv, 1).T

    def _finish(self, tau: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(u_a, clipped u_a, flags) from a rigid-body τ: u_a = B_a⁻¹[τ + (V + C_a) q̇]."""
        u_a = (tau + self._friction * v) / self._gain
        command, saturated = self.actuators.saturate(u_a)
        return u_a, command, saturated


class ResolvedRateController(_Baseline):
    r"""Resolved-rate inverse kinematics + computed-torque joint PD (the conventional scheme).

    Inverse kinematics (run on the joint reference q_d, independent of the measured
    state, i.e. the Cartesian trajectory is transformed to joint space first):

    q̇_d = J⁺_λ(q_d) (ṙ − K_ik e(q_d)) + N(q_d) k_null (q_posture − q_d),
    q_d ← q_d + dt q̇_d,

    with e(q_d) the task error of the joint reference (see the module docstring),
    K_ik = ``ik_gain`` [1/s] the position-error feedback that stops the integrated
    joint reference from drifting, J⁺_λ the damped least-squares inverse of
    :func:`damped_pseudoinverse` (λ_max = ``damping``, ε = ``singular_region``), and
    N the null-space projector of J with gain k_null = ``null_space_gain`` [1/s]
    pulling a redundant arm towards ``posture`` (default: the arm's nominal
    configuration). If any |q̇_d,i| exceeds the joint's velocity limit, q̇_d is scaled
    down as a whole (``limit_joint_speed``); with ``limit_joint_range`` the integrated
    q_d is clipped to the joint ranges. q̈_d is the backward difference of q̇_d.

    Joint tracking (computed torque, eq. 1 inverted):

    τ = M(q) [q̈_d + K_p (q_d − q) + K_d (q̇_d − q̇)] + n(q, q̇) + g(q),

    K_p = ω_n², K_d = 2 ζ ω_n (each joint's error is then a critically damped
    second-order system for ζ = 1), ω_n = ``natural_frequency`` [rad/s],
    ζ = ``damping_ratio``; u_a = B_a⁻¹[τ + (V + C_a) q̇] saturated to ±u_max
    (with J_a added to M).

    Args:
        arm: the arm (its model is used for IK and the computed torque).
        coordinates: ``"pose"``, ``"position"``, ``"planar"`` or a TaskCoordinates.
        dt: sample time [s], > 0.
        ik_gain: K_ik [1/s], > 0; K_ik dt must be < 2 for the discrete IK to converge.
        damping: λ_max of the DLS [m], >= 0.
        singular_region: ε of the DLS [m], > 0.
        null_space_gain: k_null [1/s], >= 0.
        natural_frequency: ω_n of the joint PD [rad/s], > 0.
        damping_ratio: ζ of the joint PD, > 0.
        posture: posture target, shape (nq,) [rad]; default ``arm.q_nominal``.
        limit_joint_speed: scale q̇_d down to the URDF velocity limits.
        limit_joint_range: clip q_d to the URDF position limits (the usual joint-limit
            handling of a resolved-rate scheme; default off).
        actuators: actuator model; default the arm's (ideal torque sources).
        chart_policy: chart for recording the pose (not used by the control law).

    Raises:
        ParameterError: a gain or dt out of range, or an unknown task kind.
        FrameNotFoundError: the task names an unknown frame.
    """

    def __init__(
        self,
        arm: Arm,
        *,
        coordinates: str | TaskCoordinates = "pose",
        dt: float,
        ik_gain: float = 50.0,
        damping: float = 0.05,
        singular_region: float = 0.05,
        null_space_gain: float = 5.0,
        natural_frequency: float = 50.0,
        damping_ratio: float = 1.0,
        posture: object | None = None,
        limit_joint_speed: bool = True,
        actuators: Actuators | None = None,
        chart_policy: charts.ChartPolicy | None = None,
        limit_joint_range: bool = False,
    ) -> None:
        super().__init__(
            arm,
            coordinates=coordinates,
            dt=dt,
            actuators=actuators,
            posture=posture,
            chart_policy=chart_policy,
        )
        self.ik_gain = positive_float("ik_gain", ik_gain)
        if self.ik_gain * self.dt >= 2.0:
            raise ParameterError(
                f"ik_gain * dt must be < 2 for the discrete IK to converge, got "
                f"{self.ik_gain} * {self.dt} = {self.ik_gain * self.dt}"
            )
        self.damping = _nonnegative("damping", damping)
        self.singular_region = positive_float("singular_region", singular_region)
        self.null_space_gain = _nonnegative("null_space_gain", null_space_gain)
        self.natural_frequency = positive_float("natural_frequency", natural_frequency)
        self.damping_ratio = positive_float("damping_ratio", damping_ratio)
        self.limit_joint_speed = bool(limit_joint_speed)
        self._Kp = self.natural_frequency**2
        self._Kd = 2.0 * self.damping_ratio * self.natural_frequency
        self._speed_limit = np.asarray(arm.velocity_limits, dtype=float)
        self.limit_joint_range = bool(limit_joint_range)
        self.reset()

    def reset(self) -> None:
        """Forget the joint reference: the next step starts it at the measured q."""
        super().reset()
        self._q_d: np.ndarray | None = None
        self._v_d: np.ndarray | None = None

    @property
    def joint_reference(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The current joint reference (q_d (nq,) [rad], q̇_d (nv,) [rad/s]), or None."""
        if self._q_d is None or self._v_d is None:
            return None
        return self._q_d.copy(), self._v_d.copy()

    def step_reference(
        self, q: object, v: object, reference: ReferenceSample | ReferenceWindow
    ) -> np.ndarray:
        """Actuator command u_a for the measured state and the reference sample.

        Args:
            q: measured configuration, shape (nq,) [rad].
            v: measured joint velocity, shape (nv,) [rad/s].
            reference: the reference at this sample (a window's first sample is used).

        Returns:
            u_a, shape (nv,) [N m for ideal torque sources], saturated to ±u_max.

        Raises:
            ShapeError, NonFiniteError: q or v malformed; a pose task given a
                reference without orientation.
        """
        q = as_vector("q", q, self.arm.nq)
        v = as_vector("v", v, self.arm.nv)
        position_ref, rotation_ref, velocity_ref, _ = self._unpack(reference)
        if self._q_d is None:
            self._q_d = q.copy()
        q_d = self._q_d

        # Inverse kinematics at the joint reference q_d.
        position_d, rotation_d, J_d = self._kinematics(q_d)
        ik_error = task_error(self.task, position_d, rotation_d, position_ref, rotation_ref)
        J_pinv, lam, sigma_min, N = damped_pseudoinverse(J_d, self.damping, self.singular_region)
        v_d = J_pinv @ (velocity_ref - self.ik_gain * ik_error)
        if self.null_space_gain > 0.0:
            v_d = v_d + N @ (self.null_space_gain * (self.posture - q_d))
        scale = 1.0
        if self.limit_joint_speed:
            ratio = float(np.max(np.abs(v_d) / self._speed_limit))
            if ratio > 1.0:
                scale = 1.0 / ratio
                v_d = v_d * scale
        a_d = np.zeros_like(v_d) if self._v_d is None else (v_d - self._v_d) / self.dt

        # Computed-torque joint PD at the measured state.
        position, rotation, _ = self._kinematics(q)
        chart = self._record_chart(rotation)
        error = task_error(self.task, position, rotation, position_ref, rotation_ref)
        M = self._inertia(q)
        nle = pin.nonLinearEffects(self.arm.model, self._data, q, v)
        joint_acceleration = a_d + self._Kp * (q_d - q) + self._Kd * (v_d - v)
        tau = M @ joint_acceleration + nle
        u_a, command, saturated = self._finish(tau, v)

        self._v_d = v_d
        self._q_d = q_d + self.dt * v_d
        if self.limit_joint_range:
            self._q_d = np.clip(self._q_d, self.arm.lower_limits, self.arm.upper_limits)
        self._diagnostics = BaselineDiagnostics(
            chart=chart,
            error=error,
            saturated=saturated,
            command=u_a,
            damping=lam,
            min_singular_value=sigma_min,
            ik_error=ik_error,
            speed_scale=scale,
        )
        return command


class OperationalSpaceController(_Baseline):
    r"""Operational-space control: task-space inverse dynamics with a null-space posture.

    At the measured (q, q̇), with J the task Jacobian (base axes, rows [linear;
    angular]), e the task error (module docstring) and ė = J q̇ − ṙ:

    ẍ* = r̈ − K_p e − K_d ė,                       K_p = ω_n², K_d = 2 ζ ω_n,
    Λ = (J M⁻¹ Jᵀ)⁻¹ (damped near singularities, see below),
    F = Λ (ẍ* − J̇ q̇),
    J̄ = M⁻¹ Jᵀ Λ,  Nᵀ = I − Jᵀ J̄ᵀ (dynamically consistent null space),
    τ = Jᵀ F + Nᵀ M [k_p (q_posture − q) − k_d q̇] + n(q, q̇) + g(q),

    u_a = B_a⁻¹[τ + (V + C_a) q̇] saturated to ±u_max (J_a added to M).
    J̇ q̇ is Pinocchio's classical acceleration of the frame at zero joint
    acceleration (``forwardKinematics(q, q̇, 0)``, ``getFrameClassicalAcceleration``).

    Damping near singularities: see :func:`damped_task_inertia` (unit-free, zero away
    from singularities, Λ bounded at them); the direction the task loses there is
    handed to the posture term through Nᵀ.

    Args:
        arm: the arm.
        coordinates: ``"pose"``, ``"position"``, ``"planar"`` or a TaskCoordinates.
        dt: sample time [s], > 0.
        natural_frequency: ω_n of the task error dynamics [rad/s], > 0.
        damping_ratio: ζ of the task error dynamics, > 0.
        damping: μ_max of :func:`damped_task_inertia` (dimensionless), >= 0.
        singular_region: ε of :func:`damped_task_inertia` (dimensionless), > 0.
        posture_frequency: ω of the posture PD [rad/s] (k_p = ω², k_d = 2ω), >= 0.
        posture: posture target, shape (nq,) [rad]; default ``arm.q_nominal``.
        actuators: actuator model; default the arm's (ideal torque sources).
        chart_policy: chart for recording the pose (not used by the control law).

    Raises:
        ParameterError: a gain or dt out of range, or an unknown task kind.
        FrameNotFoundError: the task names an unknown frame.
    """

    def __init__(
        self,
        arm: Arm,
        *,
        coordinates: str | TaskCoordinates = "pose",
        dt: float,
        natural_frequency: float = 50.0,
        damping_ratio: float = 1.0,
        damping: float = 0.02,
        singular_region: float = 0.02,
        posture_frequency: float = 5.0,
        posture: object | None = None,
        actuators: Actuators | None = None,
        chart_policy: charts.ChartPolicy | None = None,
    ) -> None:
        super().__init__(
            arm,
            coordinates=coordinates,
            dt=dt,
            actuators=actuators,
            posture=posture,
            chart_policy=chart_policy,
        )
        self.natural_frequency = positive_float("natural_frequency", natural_frequency)
        self.damping_ratio = positive_float("damping_ratio", damping_ratio)
        self.damping = _nonnegative("damping", damping)
        self.singular_region = positive_float("singular_region", singular_region)
        self.posture_frequency = _nonnegative("posture_frequency", posture_frequency)
        self._Kp = self.natural_frequency**2
        self._Kd = 2.0 * self.damping_ratio * self.natural_frequency
        self._kp_null = self.posture_frequency**2
        self._kd_null = 2.0 * self.posture_frequency
        self._zero = np.zeros(arm.nv)
        self.reset()

    def _drift(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """J̇ q̇ of the task rows in base axes, shape (p,) (after :meth:`_kinematics`)."""
        model, data = self.arm.model, self._data
        pin.forwardKinematics(model, data, q, v, self._zero)
        pin.updateFramePlacements(model, data)
        acceleration = pin.getFrameClassicalAcceleration(
            model, data, self._frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        R = self._world_to_base
        drift = np.concatenate((R @ acceleration.linear, R @ acceleration.angular))
        return drift[self._jacobian_rows]

    def step_reference(
        self, q: object, v: object, reference: ReferenceSample | ReferenceWindow
    ) -> np.ndarray:
        """Actuator command u_a for the measured state and the reference sample.

        Args:
            q: measured configuration, shape (nq,) [rad].
            v: measured joint velocity, shape (nv,) [rad/s].
            reference: the reference at this sample (a window's first sample is used).

        Returns:
            u_a, shape (nv,) [N m for ideal torque sources], saturated to ±u_max.

        Raises:
            ShapeError, NonFiniteError: q or v malformed; a pose task given a
                reference without orientation.
        """
        q = as_vector("q", q, self.arm.nq)
        v = as_vector("v", v, self.arm.nv)
        position_ref, rotation_ref, velocity_ref, acceleration_ref = self._unpack(reference)
        model, data = self.arm.model, self._data

        position, rotation, J = self._kinematics(q)
        chart = self._record_chart(rotation)
        error = task_error(self.task, position, rotation, position_ref, rotation_ref)
        error_rate = J @ v - velocity_ref
        drift = self._drift(q, v)

        M = self._inertia(q)
        nle = pin.nonLinearEffects(model, data, q, v)
        Minv_JT = self._inverse_inertia(q, M) @ J.T
        Lambda_inv = J @ Minv_JT
        Lambda_inv = 0.5 * (Lambda_inv + Lambda_inv.T)
        Lambda, mu, s_min = damped_task_inertia(Lambda_inv, self.damping, self.singular_region)
        acceleration_task = acceleration_ref - self._Kp * error - self._Kd * error_rate
        F = Lambda @ (acceleration_task - drift)
        tau = J.T @ F + nle
        if self.posture_frequency > 0.0:
            posture_acceleration = self._kp_null * (self.posture - q) - self._kd_null * v
            J_bar = Minv_JT @ Lambda  # M⁻¹ Jᵀ Λ, (nv, p)
            N_T = np.eye(self.arm.nv) - J.T @ J_bar.T
            tau = tau + N_T @ (M @ posture_acceleration)
        u_a, command, saturated = self._finish(tau, v)
        self._diagnostics = BaselineDiagnostics(
            chart=chart,
            error=error,
            saturated=saturated,
            command=u_a,
            damping=mu,
            min_singular_value=s_min,
        )
        return command


def _nonnegative(name: str, value: object) -> float:
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as error:
        raise ParameterError(f"{name} must be a number >= 0, got {value!r}") from error
    if not np.isfinite(number) or number < 0.0:
        raise ParameterError(f"{name} must be a finite number >= 0, got {value!r}")
    return number
