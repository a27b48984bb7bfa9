r"""The Cartesian LQ tracking controller of the paper (section 3), for any arm.

At every sample k the controller

1. runs the arm's kinematics and dynamics at the measured (q, q̇);
2. picks the orientation chart (Z-Y-Z Euler angles, or roll-pitch-yaw near θ = 0);
3. forms the state z = [Δx1A; q̇] with Δx1A = x1A − r1A (task coordinates and the
   extra coordinates of eq. 16, angle differences wrapped);
4. builds the discrete linear model (7) Φ = [[I, J dt], [0, I]], Γ = [[0], [(M+J_a)⁻¹B_a dt]]
   that the feedback linearisation (5) leaves;
5. obtains the Riccati matrix R and costate h (eq. 13, 14) in one of three ways:
   ``"warm"`` passes from the previous sample (the paper), ``"exact"`` stationary
   solution, or a finite-horizon ``"preview"`` over a known reference window;
6. applies u = −(P + ΓᵀRΓ)⁻¹Γᵀ(RΦz + Rc + h) (eq. 11, standard form) and the
   total command u_a = B_a⁻¹[n + (V + C_a)q̇ + g] + u (eq. 5), saturated.

Two reference models (``feedforward``):

* ``"paper"`` is (8)–(14) as printed: the model of Δx1 has no drift,
  Δx1(k+1) = Δx1(k) + dt J q̇ (r1 frozen), and r2 enters only through the linear
  cost term s = −[0; JᵀQ22 r2] that drives h. The stationary h of this model is
  h = [Q22 r2 / dt; 0] (:func:`cartesian_lq.lq.stationary_costate_paper_closed_form`),
  whose feedforward Γᵀh is exactly zero: the printed "optimal feedforward" vanishes
  once h has converged, and the reference's motion is followed through the
  position error alone, with a lag proportional to its speed.
* ``"moving"`` puts the reference's motion into the model:
  Δx1(k+1) = Δx1(k) + dt (J q̇ − r2), i.e. an affine drift c = [−dt r2; 0] in
  z(k+1) = Φz + Γu + c. Its stationary solution holds Δx1 = 0, J q̇ = r2 at
  equilibrium: a true velocity feedforward.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
import scipy.linalg

from . import _kernels, charts, lq
from ._checks import as_array, as_vector, choice, positive_float
from .actuators import Actuators
from .arm import Arm
from .coordinates import (
    TASK_KINDS,
    CoordinateMap,
    ExtraCoordinate,
    TaskCoordinates,
    _BoundJointPositions,
    _BoundRelativePosition,
)
from .errors import (
    NoStationarySolutionError,
    ParameterError,
    PreviewWindowError,
    ShapeError,
    WeightError,
)
from .references import ReferenceSample, ReferenceWindow
from .state_space import DISCRETIZATION_METHODS, discretize
from .weights import Weights

RICCATI_MODES = ("warm", "exact", "preview")
FEEDFORWARD_MODES = ("paper", "moving")
COSTATE_MODES = ("passes", "stationary")
PREVIEW_TERMINALS = ("zero", "stationary")
IMPLEMENTATIONS = ("fast", "reference")

_START_DISCOUNT = 1.0 - 1e-3
"""Discount γ of the one-off start solution when the first step is at a singularity."""


@dataclass
class StepDiagnostics:
    """What the last :meth:`CartesianLQController.step` did.

    Attributes:
        passes: Riccati passes done in this step (warm: ``iterations``; exact: 0 or
            the fallback passes; preview: the horizon).
        saturated: per joint, whether the command was clipped, shape (nv,).
        chart: orientation chart in use (``"zyz"`` or ``"rpy"``; ``"zyz"`` without
            orientation).
        chart_switched: whether the chart changed in this step.
        fallback: why the step did something other than asked (e.g. the exact solve
            failed at a singular configuration and warm passes were used), else None.
        error: Δx1A, the coordinate error, shape (m,) [m, rad].
        correction: u of eq. (5), shape (nv,) [N m].
    """

    passes: int
    saturated: np.ndarray
    chart: str
    chart_switched: bool
    fallback: str | None
    error: np.ndarray
    correction: np.ndarray
    _model: Callable[[], tuple[np.ndarray, ...]] | tuple[np.ndarray, ...] = field(repr=False)

    def linear_model(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(Φ, Γ, Qbar, P, R) of this step, built on access (the fast path never forms Φ, Γ).

        Shapes (nx, nx), (nx, nv), (nx, nx), (nv, nv), (nx, nx).
        """
        if not isinstance(self._model, tuple):
            self._model = self._model()  # type: ignore[assignment]
        return self._model  # type: ignore[return-value]

    # The matrices one by one (for tests and debugging).
    _Phi = property(lambda self: self.linear_model()[0])
    _Gamma = property(lambda self: self.linear_model()[1])
    _Qbar = property(lambda self: self.linear_model()[2])
    _P = property(lambda self: self.linear_model()[3])
    _R = property(lambda self: self.linear_model()[4])

    @property
    def riccati_residual(self) -> float:
        """‖R − pass(R)‖_F / ‖R‖_F of the R used in this step (computed on access)."""
        Phi, Gamma, Qbar, P, R = self.linear_model()
        return lq.riccati_residual(R, Phi, Gamma, Qbar, P, validate=False)

    @property
    def spectral_radius(self) -> float:
        """Spectral radius of Φ − ΓK of this step's linear model (computed on access)."""
        Phi, Gamma, _Qbar, P, R = self.linear_model()
        K = lq.lq_gain(R, Phi, Gamma, P, validate=False)
        return lq.closed_loop_spectral_radius(Phi, Gamma, K, validate=False)


class CartesianLQController:
    """Cartesian LQ tracking controller (paper section 3) for an :class:`Arm`.

    Args:
        arm: the arm (its model is used for the feedback linearisation).
        coordinates: task coordinates of the tip: ``"pose"``, ``"position"``,
            ``"planar"`` or a :class:`TaskCoordinates`.
        dt: sample time [s], > 0.
        weights: cost weights (:class:`Weights`).
        extra: extra coordinates of eq. (16) for a redundant arm; with them
            dim(x1A) must equal nv (or ``weights.joint_velocity`` must be > 0).
        riccati: ``"warm"`` (the paper's passes from the previous sample, started from
            the exact solution), ``"exact"`` (stationary solution every sample) or
            ``"preview"`` (finite horizon over a known reference window).
        iterations: warm passes per sample (the paper: 1-3), >= 1.
        feedforward: reference model, ``"moving"`` (default, tracks best) or
            ``"paper"`` (eq. 8-14 as printed); see the module docstring.
        horizon: preview horizon N in samples (``riccati="preview"`` only), >= 1.
        preview_terminal: boundary of the preview sweep: ``"zero"`` (R(N) = 0,
            h(N) = 0, as the paper states) or ``"stationary"`` (R(N), h(N) the
            stationary solution for the window's last sample, kept up by warm passes
            from sample to sample). Measured: with ``"zero"`` a 50-sample horizon does
            not stabilise the redundant arms (the small manipulator's slow modes lie
            beyond the horizon and drift); ``"stationary"`` is the usual receding-
            horizon remedy (compiled like the others, except with
            ``costate="stationary"``).
        actuators: actuator model (eq. 2); default ideal torque sources with the
            URDF's effort limits.
        costate: for ``"warm"``: ``"passes"`` (default) iterates (14) like R, as the
            paper does, or ``"stationary"`` solves (14)'s stationary equation directly
            (one linear solve per sample). Measured at 1 ms on the paper's experiment,
            the passes leave h up to 50 % (2 passes, paper model) or 40 % (moving model)
            from its stationary value while r2 changes, yet they are the better default:
            with the moving model the stationary h asks for J q̇ = r2 exactly, which near
            a singular J_A demands huge speeds (2000 N m, saturated, just past the
            four-link arm's stretched inner arm, against 15 N m with passes; twice the
            peak torque on the paper's experiment for 0.14 instead of 0.15 mm error).
        discretization: ``"euler"`` (eq. 7) or ``"zoh"`` (exact zero-order hold). With
            joint friction (the URDF's damping plus the actuators' C_a) the velocity's
            response to u is exact in both, for any friction time constant against dt
            (:func:`cartesian_lq.state_space.discretize`): the feedback (5) cancels the
            friction at the sample instant only, and the model accounts for the friction
            acting on the velocity change within the sample.
        chart_policy: when to switch between Z-Y-Z and roll-pitch-yaw.
        implementation: ``"fast"`` (default) runs the per-step linear algebra of the
            ``"warm"`` and ``"preview"`` modes in one compiled kernel
            (:mod:`cartesian_lq._kernels`, numba); ``"reference"`` is the plain numpy
            implementation of :mod:`cartesian_lq.lq` and :mod:`cartesian_lq.state_space`
            that the tests compare the fast one against, step by step. ``"exact"``, the
            first step of ``"warm"`` (the stationary start) and every step the kernel
            reports as unusual (non-finite input, exact chart singularity, S not
            positive definite) run the reference code in both. The fast path calls no
            BLAS, so it is single-threaded whatever the BLAS thread pool; for the
            reference and ``"exact"`` in a servo loop, pin BLAS to one thread with
            :func:`servo_threads`.

    Raises:
        ParameterError: bad dt, iterations, horizon or option name.
        WeightError: weights of the wrong shape or sign.
        NoStationarySolutionError: the coordinates cannot make a well-posed problem
            (more coordinates than joints; fewer, without a joint-velocity weight).
        FrameNotFoundError: a coordinate names an unknown frame or joint.
    """

    def __init__(
        self,
        arm: Arm,
        *,
        coordinates: str | TaskCoordinates = "pose",
        dt: float,
        weights: Weights,
        extra: Sequence[ExtraCoordinate] = (),
        riccati: str = "warm",
        iterations: int = 2,
        feedforward: str = "moving",
        horizon: int | None = None,
        preview_terminal: str = "zero",
        actuators: Actuators | None = None,
        costate: str = "passes",
        discretization: str = "euler",
        chart_policy: charts.ChartPolicy | None = None,
        implementation: str = "fast",
    ) -> None:
        arm.require_dynamics(actuators)  # issue 11: masses needed, M + J_a regular
        self.arm = arm
        self.dt = positive_float("dt", dt)
        self.riccati = choice("riccati", riccati, RICCATI_MODES)
        self.feedforward = choice("feedforward", feedforward, FEEDFORWARD_MODES)
        self.costate = choice("costate", costate, COSTATE_MODES)
        self.discretization = choice("discretization", discretization, DISCRETIZATION_METHODS)
        self.implementation = choice("implementation", implementation, IMPLEMENTATIONS)
        if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)):
            raise ParameterError(f"iterations must be an integer >= 1, got {iterations!r}")
        if iterations < 1:
            raise ParameterError(f"iterations must be >= 1, got {iterations}")
        self.iterations = int(iterations)
        if self.riccati == "preview":
            if (
                isinstance(horizon, bool)
                or not isinstance(horizon, (int, np.integer))
                or horizon < 1
            ):
                raise ParameterError(
                    f"riccati='preview' needs an integer horizon >= 1, got {horizon!r}"
                )
            self.horizon: int | None = int(horizon)
        elif horizon is not None:
            raise ParameterError(f"horizon is only used with riccati='preview' (got {horizon})")
        else:
            self.horizon = None
        self.preview_terminal = choice("preview_terminal", preview_terminal, PREVIEW_TERMINALS)
        if isinstance(coordinates, str):
            coordinates = TaskCoordinates(coordinates)
        self.task = coordinates
        self.coordinates = CoordinateMap(arm, coordinates, extra)
        self.actuators = actuators if actuators is not None else arm.actuators
        if self.actuators.size != arm.nv:
            raise ShapeError(
                f"actuators describe {self.actuators.size} joints, the arm has {arm.nv}"
            )
        self.chart_policy = chart_policy or charts.ChartPolicy()
        if not isinstance(weights, Weights):
            raise WeightError(
                f"weights must be a cartesian_lq.Weights, got {type(weights).__name__}"
            )
        self.weights = weights
        p, m_extra, nv = self.coordinates.task_size, self.coordinates.extra_size, arm.nv
        Q11, Q22, P, Qe, W = weights.resolve(p, m_extra, nv)
        self._m = p + m_extra
        self._p = p
        self._nx = self._m + nv
        self._check_well_posed(W)
        self._x1_weight = np.concatenate((Q11, Qe))
        self._Q22 = Q22
        self._W = W
        self._P = np.diag(P)
        self._friction = arm.damping + self.actuators.damping
        self._has_friction = bool(np.any(self._friction))
        self._gain = self.actuators.gain
        self._ideal_inertia = not np.any(self.actuators.rotor_inertia)
        self._data = arm.create_data()
        self._frame_id = arm.frame_id(coordinates.frame)
        self._angle_rows = np.flatnonzero(self.coordinates.angle_mask)
        self._fast: _FastPath | None = None
        if self.implementation == "fast" and self.riccati != "exact":
            self._fast = _FastPath.build(self)
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget the warm start and the chart: the next step starts afresh."""
        self._R: np.ndarray | None = None
        self._h: np.ndarray | None = None
        self._chart = self.chart_policy.preferred
        self._diagnostics: StepDiagnostics | None = None

    @property
    def diagnostics(self) -> StepDiagnostics | None:
        """Diagnostics of the last step (None before the first)."""
        return self._diagnostics

    @property
    def chart(self) -> str:
        """The orientation chart in use."""
        return self._chart

    @property
    def needs_window(self) -> bool:
        """Whether :meth:`step` takes a reference window (``riccati="preview"``)."""
        return self.riccati == "preview"

    def _check_well_posed(self, joint_velocity_weight: np.ndarray) -> None:
        m, nv = self._m, self.arm.nv
        if m > nv:
            raise NoStationarySolutionError(
                f"{m} coordinates ({self._p} task + {m - self._p} extra) for {nv} joints: the "
                "coordinates the joints cannot move are uncontrollable, so the Riccati "
                "equation has no stationary solution; track fewer coordinates"
            )
        if m < nv and not np.all(joint_velocity_weight > 0.0):
            raise NoStationarySolutionError(
                f"{m} coordinates ({self._p} task + {m - self._p} extra) for {nv} joints: "
                f"{nv - m} joint motion(s) leave every weighted coordinate unchanged, so the "
                "cost does not see them (undetectable) and there is no stationary solution. "
                "Add extra coordinates (eq. 16) up to dim(x1A) = nv, or give "
                "Weights(joint_velocity=...) a small positive value"
            )

    # -------------------------------------------------------------- reference
    def _reference_arrays(
        self, r1: object, r2: object
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        """Validate r1, r2 into (positions (K, p_lin), rotations (K,3,3)|None, r2 (K, p))."""
        window = self.riccati == "preview"
        pose = self.task.has_orientation
        p_lin = 3 if pose else self._p
        if isinstance(r1, ReferenceSample | ReferenceWindow):
            raise ParameterError("pass a ReferenceSample/Window to step_reference, not step")
        if pose:
            positions, rotations = _poses(r1, window)
        else:
            positions = _numbers("r1", r1)
            rotations = None
            if not window:
                positions = _single_sample("r1", positions, p_lin)
        velocities = _numbers("r2", r2)
        if not window:
            velocities = _single_sample("r2", velocities, self._p)
        count = positions.shape[0] if positions.ndim >= 1 else 0
        if window:
            needed = self.horizon + 1  # type: ignore[operator]
            if positions.ndim != 2 or velocities.ndim != 2:
                raise PreviewWindowError(
                    f"riccati='preview' needs a window of {needed} reference samples with a "
                    f"leading time axis, got r1 of shape {positions.shape} and r2 of shape "
                    f"{velocities.shape}"
                )
            if min(count, velocities.shape[0]) < needed:
                raise PreviewWindowError(
                    f"the preview horizon {self.horizon} needs {needed} reference samples, got "
                    f"{count} (r1) and {velocities.shape[0]} (r2)"
                )
            count = needed
        else:
            count = 1
        positions = as_array("r1 (position)", positions[:count], (count, p_lin))
        velocities = as_array("r2", velocities[:count], (count, self._p))
        if rotations is not None:
            rotations = as_array("r1 (rotation)", rotations[:count], (count, 3, 3))
        return positions, rotations, velocities

    def _reference_in_chart(
        self, positions: np.ndarray, rotations: np.ndarray | None, velocities: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Task reference of sample 0, shape (p,), and all velocities in chart coords (K, p)."""
        if rotations is None:
            return positions[0], velocities
        chart = self._chart
        r2 = velocities.copy()
        angles0 = None
        for k in range(rotations.shape[0]):
            angles = charts.angles_from_rotation(rotations[k], chart)
            if k == 0:
                angles0 = angles
            r2[k, 3:] = charts.inverse_angular_velocity_matrix(angles, chart) @ velocities[k, 3:]
        return np.concatenate((positions[0], angles0)), r2

    # ------------------------------------------------------------------- step
    def step(self, q: object, v: object, r1: object, r2: object) -> np.ndarray:
        """Actuator command u_a for the measured state and the reference.

        Args:
            q: measured configuration, shape (nq,) [rad].
            v: measured joint velocity, shape (nv,) [rad/s].
            r1: reference position of the task: shape (p,) [m] for ``"planar"`` and
                ``"position"``; for ``"pose"`` a ``pinocchio.SE3``, a (4, 4) homogeneous
                matrix or a pair (position (3,), rotation (3, 3)). For ``"preview"``, a
                window of the current and next N samples with a leading time axis
                ((N+1, p), (N+1, 4, 4), or a sequence of SE3).
            r2: reference velocity: shape (p,) [m/s]; for ``"pose"`` (6,) = [linear
                [m/s]; angular [rad/s]] in the base frame. For ``"preview"``, (N+1, ·).

        Returns:
            u_a, shape (nv,) [N m for ideal torque sources], saturated to ±u_max.

        Raises:
            ShapeError, NonFiniteError: q, v, r1 or r2 malformed.
            PreviewWindowError: a preview controller got no window or a short one.
        """
        fast = self._fast
        if (
            fast is not None
            and (self._R is not None or not fast.keeps_warm_start)
            and fast.plain(q, v)
        ):
            parsed = fast.parse(self, r1, r2)
            if parsed is not None:
                command = fast.command(self, q, v, *parsed)
                if command is not None:
                    return command
        q = as_vector("q", q, self.arm.nq)
        v = as_vector("v", v, self.arm.nv)
        positions, rotations, velocities = self._reference_arrays(r1, r2)
        return self._command(q, v, positions, rotations, velocities)

    def step_reference(
        self, q: object, v: object, reference: ReferenceSample | ReferenceWindow
    ) -> np.ndarray:
        """:meth:`step` with a :class:`ReferenceSample` (or, for preview, a window).

        The sample's 3-D position and velocity are reduced to the task coordinates
        (x, y for ``"planar"``); for ``"pose"`` its rotation and angular velocity are
        used (a sample without orientation raises ShapeError).
        """
        fast = self._fast
        if (
            fast is not None
            and (self._R is not None or not fast.keeps_warm_start)
            and fast.plain(q, v)
        ):
            parsed = fast.parse_reference(self, reference)
            if parsed is not None:
                command = fast.command(self, q, v, *parsed)
                if command is not None:
                    return command
        if isinstance(reference, ReferenceSample):
            sample = reference
            positions = sample.position[None]
            velocity = sample.velocity[None]
            rotation = None if sample.rotation is None else sample.rotation[None]
            omega = None if sample.angular_velocity is None else sample.angular_velocity[None]
        else:
            positions = reference.positions
            velocity = reference.velocities
            rotation = reference.rotations
            omega = reference.angular_velocities
        if self.task.has_orientation:
            if rotation is None or omega is None:
                raise ShapeError(
                    "pose coordinates need a reference with orientation (rotation and "
                    "angular velocity); use Reference.with_orientation(rotation)"
                )
            r1: object = list(zip(positions, rotation, strict=True))
            r2 = np.hstack((velocity, omega))
        else:
            rows = list(self.coordinates._components)
            r1, r2 = positions[:, rows], velocity[:, rows]
        if self.riccati != "preview":
            r1 = r1[0]
            r2 = r2[0]
        return self.step(q, v, r1, r2)

    def _select_chart(self, rotation: np.ndarray) -> bool:
        new_chart = self.chart_policy.select(rotation, self._chart)
        if new_chart == self._chart:
            return False
        if self._R is not None:
            self._carry_warm_start(rotation, self._chart, new_chart)
        self._chart = new_chart
        return True

    def _carry_warm_start(self, rotation: np.ndarray, old: str, new: str) -> None:
        """Express R and h in the new chart: z_old = T z_new near the current pose."""
        old_angles = charts.angles_from_rotation(rotation, old)
        new_angles = charts.angles_from_rotation(rotation, new)
        # d(old angles) = E_old⁻¹ E_new d(new angles), E = J_ωE of each chart.
        block = charts.inverse_angular_velocity_matrix(
            old_angles, old
        ) @ charts.angular_velocity_matrix(new_angles, new)
        T = np.eye(self._nx)  # position, extra and velocity blocks unchanged
        T[3:6, 3:6] = block
        self._R = T.T @ self._R @ T
        self._R = 0.5 * (self._R + self._R.T)
        self._h = T.T @ self._h

    def _command(
        self,
        q: np.ndarray,
        v: np.ndarray,
        positions: np.ndarray,
        rotations: np.ndarray | None,
        velocities: np.ndarray,
    ) -> np.ndarray:
        """The command for validated arrays: the fast kernel where it applies."""
        fast = self._fast
        if fast is not None and (self._R is not None or not fast.keeps_warm_start):
            positions, rotations, velocities = fast.load(positions, rotations, velocities)
            command = fast.command(self, q, v, positions, rotations, velocities)
            if command is not None:
                return command
        return self._command_reference(q, v, positions, rotations, velocities)

    def _command_reference(
        self,
        q: np.ndarray,
        v: np.ndarray,
        positions: np.ndarray,
        rotations: np.ndarray | None,
        velocities: np.ndarray,
    ) -> np.ndarray:
        """The plain numpy implementation of one step (the reference of the fast path)."""
        model, data, arm, dt = self.arm.model, self._data, self.arm, self.dt
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        switched = False
        if self.task.has_orientation:
            rotation = arm.placement_from_data(data, self._frame_id).rotation
            switched = self._select_chart(rotation)
        values = self.coordinates.evaluate(data, q, self._chart)
        r1_task, r2_task = self._reference_in_chart(positions, rotations, velocities)
        error = values.x1 - np.concatenate((r1_task, self.coordinates.extra_reference))
        if self._angle_rows.size:
            error[self._angle_rows] = charts.wrap_angle(error[self._angle_rows])
        z = np.concatenate((error, v))

        # Dynamics: n + g in one call, (M + J_a)⁻¹ B_a without inverting a Jacobian.
        nle = pin.nonLinearEffects(model, data, q, v)
        Minv_friction = None
        if self._ideal_inertia:
            Minv = pin.computeMinverse(model, data, q)
            Minv = np.triu(Minv) + np.triu(Minv, 1).T
            Minv_Ba = Minv * self._gain
            if self._has_friction:
                Minv_friction = Minv * self._friction
        else:
            M = pin.crba(model, data, q)
            M = np.triu(M) + np.triu(M, 1).T + np.diag(self.actuators.rotor_inertia)
            factor = scipy.linalg.cho_factor(M)
            Minv_Ba = scipy.linalg.cho_solve(factor, np.diag(self._gain))
            if self._has_friction:
                Minv_friction = scipy.linalg.cho_solve(factor, np.diag(self._friction))
        J = values.jacobian
        Phi, Gamma = discretize(
            J, Minv_Ba, dt, self.discretization, Minv_friction=Minv_friction, validate=False
        )

        m, p = self._m, self._p
        J_task = J[:p]
        Qbar = np.zeros((self._nx, self._nx))
        Qbar[np.arange(m), np.arange(m)] = self._x1_weight  # Q11 and Q̃ (eq. 15, 17)
        Qbar[m:, m:] = J_task.T @ (self._Q22[:, None] * J_task) + np.diag(self._W)  # DᵀQD
        s_all = np.zeros((r2_task.shape[0], self._nx))
        s_all[:, m:] = -(r2_task * self._Q22) @ J_task  # eq. (14): −[0; JᵀQ22 r2]
        c_all = None
        if self.feedforward == "moving":
            c_all = np.zeros_like(s_all)
            c_all[:, :p] = -dt * r2_task

        fallback = None
        passes = 0
        P = self._P
        if self.riccati == "preview":
            terminal = None
            if self.preview_terminal == "stationary":
                c_last = None if c_all is None else c_all[-1]
                R_T, h_T, passes, fallback = self._stationary(Phi, Gamma, Qbar, s_all[-1], c_last)
                self._R, self._h = R_T, h_T
                terminal = (R_T, h_T)
            R, h = lq.preview_sweep(
                Phi, Gamma, Qbar, P, s_all, c_all, terminal=terminal, validate=False
            )
            passes += self.horizon  # type: ignore[operator]
        else:
            s = s_all[0]
            c = None if c_all is None else c_all[0]
            R, h, passes, fallback = self._stationary(Phi, Gamma, Qbar, s, c)
            self._R, self._h = R, h
        c0 = None if c_all is None else c_all[0]
        u = lq.control(z, R, h, Phi, Gamma, P, c0, validate=False)  # eq. (11)
        u_a = (nle + self._friction * v) / self._gain + u  # eq. (5)
        command, saturated = self.actuators.saturate(u_a)
        self._diagnostics = StepDiagnostics(
            passes=passes,
            saturated=saturated,
            chart=self._chart,
            chart_switched=switched,
            fallback=fallback,
            error=error,
            correction=u,
            _model=(Phi, Gamma, Qbar, P, R),
        )
        return command

    def _fast_matrices(
        self, J: np.ndarray, M: np.ndarray, R: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(Φ, Γ, Qbar, P, R) of a fast step, from its J_A and mass matrix (diagnostics)."""
        M = np.triu(M) + np.triu(M, 1).T + np.diag(self.actuators.rotor_inertia)
        factor = scipy.linalg.cho_factor(M)
        Minv_Ba = scipy.linalg.cho_solve(factor, np.diag(self._gain))
        Minv_friction = (
            scipy.linalg.cho_solve(factor, np.diag(self._friction)) if self._has_friction else None
        )
        Phi, Gamma = discretize(
            J, Minv_Ba, self.dt, self.discretization, Minv_friction=Minv_friction, validate=False
        )
        m, p = self._m, self._p
        J_task = J[:p]
        Qbar = np.zeros((self._nx, self._nx))
        Qbar[np.arange(m), np.arange(m)] = self._x1_weight
        Qbar[m:, m:] = J_task.T @ (self._Q22[:, None] * J_task) + np.diag(self._W)
        return Phi, Gamma, Qbar, self._P, R

    def _stationary(
        self,
        Phi: np.ndarray,
        Gamma: np.ndarray,
        Qbar: np.ndarray,
        s: np.ndarray,
        c: np.ndarray | None,
    ) -> tuple[np.ndarray, np.ndarray, int, str | None]:
        """R and h for the warm and exact modes: (R, h, passes, fallback reason)."""
        P = self._P
        if self._R is None or self.riccati == "exact":
            try:
                R = lq.stationary_riccati(Phi, Gamma, Qbar, P)
            except NoStationarySolutionError as error:
                if self._R is not None:  # exact mode at a singular point: keep going
                    R, h = lq.warm_passes(
                        self._R,
                        self._h,
                        Phi,
                        Gamma,
                        Qbar,
                        P,
                        s,
                        c,
                        self.iterations,
                        validate=False,
                    )
                    return R, h, self.iterations, f"exact solve failed ({error}); warm passes"
                R, h = self._regularised_start(Phi, Gamma, Qbar, s, c, error)
                return R, h, 0, "singular start: discounted stationary solution"
            h = lq.stationary_costate(R, Phi, Gamma, P, s, c, validate=False)
            return R, h, 0, None
        R, h = lq.warm_passes(
            self._R, self._h, Phi, Gamma, Qbar, P, s, c, self.iterations, validate=False
        )
        if self.costate == "stationary":
            try:
                h = lq.stationary_costate(R, Phi, Gamma, P, s, c, validate=False)
            except np.linalg.LinAlgError:  # exactly singular J_A: keep the passes' h
                return R, h, self.iterations, "singular: costate from passes"
        return R, h, self.iterations, None

    def _regularised_start(
        self,
        Phi: np.ndarray,
        Gamma: np.ndarray,
        Qbar: np.ndarray,
        s: np.ndarray,
        c: np.ndarray | None,
        error: NoStationarySolutionError,
    ) -> tuple[np.ndarray, np.ndarray]:
        """First-step fallback at a singular start: the slightly discounted problem.

        At an exactly singular J_A a coordinate cannot be moved, (Φ, Γ) has an
        uncontrollable eigenvalue 1 and (13) has no stabilising solution. The
        discounted problem (Φ, Γ scaled by √γ, γ = 1 − 1e-3, i.e. a 1 s horizon at
        1 kHz) always has one; warm passes take over from it at the next sample.
        """
        root = np.sqrt(_START_DISCOUNT)
        try:
            R = lq.stationary_riccati(root * Phi, root * Gamma, Qbar, self._P)
            h = lq.stationary_costate(R, root * Phi, root * Gamma, self._P, s, c, validate=False)
        except (NoStationarySolutionError, np.linalg.LinAlgError):
            raise error from None
        return R, h


def servo_threads(threads: int = 1):
    """Context manager that limits the BLAS thread pool (threadpoolctl), e.g. ``1``.

    The fast path calls no BLAS; the reference implementation and ``"exact"`` do, and
    on a loaded machine a multi-threaded BLAS call on a small matrix can stall for
    milliseconds. Use ``with servo_threads(): ...`` around a servo loop or simulation.
    """
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=threads, user_api="blas")


_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_refcount = sys.getrefcount
_NDARRAY = np.ndarray
_FLOAT64 = np.dtype(np.float64)
_UNIT_STRIDE = (8,)
_REDO = _kernels.NON_FINITE | _kernels.CHART_SINGULAR | _kernels.NOT_POSITIVE_DEFINITE


class _FastPath:
    """Configuration, buffers and per-step glue of the compiled kernel (one controller).

    Everything that can be decided once is decided here: the kernel's integer and
    float configuration, the frames whose placements the extra coordinates need, and
    the buffers a single reference sample is copied into.
    """

    def __init__(self) -> None:
        self.cfg_i = np.zeros(0, dtype=np.int64)
        self.cfg_f = np.zeros(0)
        self.extra_frames: list[int] = []
        self.H_extra = np.zeros((0, 4, 4))
        self.J_extra = np.zeros((0, 6, 1))
        self.ws = np.zeros(0)

    @classmethod
    def build(cls, controller: CartesianLQController) -> _FastPath | None:
        """The fast path of ``controller``, or None if its coordinates cannot be compiled."""
        arm, cmap = controller.arm, controller.coordinates
        m, p, nv = controller._m, controller._p, arm.nv
        self = cls()
        K = _kernels
        cfg_i = np.zeros(K.I_EXTRA + 4 * (m - p), dtype=np.int64)
        cfg_i[K.I_M], cfg_i[K.I_P], cfg_i[K.I_NV] = m, p, nv
        kind = controller.task.kind
        cfg_i[K.I_KIND] = {"pose": K.KIND_POSE, "position": K.KIND_POSITION}.get(
            kind, K.KIND_PLANAR
        )
        for i, component in enumerate(TASK_KINDS[kind][:3]):
            cfg_i[K.I_COMPONENTS + i] = component
        cfg_i[K.I_ZOH] = controller.discretization == "zoh"
        cfg_i[K.I_MOVING] = controller.feedforward == "moving"
        cfg_i[K.I_STATIONARY] = controller.costate == "stationary"
        cfg_i[K.I_ITERATIONS] = controller.iterations
        cfg_i[K.I_PREVIEW] = controller.riccati == "preview"
        terminal = controller.riccati == "preview" and controller.preview_terminal == "stationary"
        if terminal and controller.costate == "stationary":
            return None  # the stationary costate of the terminal sample: reference only
        cfg_i[K.I_TERMINAL] = terminal
        cfg_i[K.I_FRICTION] = controller._has_friction
        tip = controller._frame_id

        def slot(frame_id: int) -> int:
            if frame_id == tip:
                return -1
            if frame_id not in self.extra_frames:
                self.extra_frames.append(frame_id)
            return self.extra_frames.index(frame_id)

        row = K.I_EXTRA
        for bound in cmap._bound:
            if type(bound) is _BoundJointPositions:
                for index in bound.indices:
                    cfg_i[row : row + 4] = (K.EXTRA_JOINT, index, 0, 0)
                    row += 4
            elif type(bound) is _BoundRelativePosition:
                a, b = slot(bound.frame_id), slot(bound.origin_id)
                for axis in bound.rows:
                    cfg_i[row : row + 4] = (K.EXTRA_RELATIVE, a, b, axis)
                    row += 4
            else:  # a user-defined extra coordinate: only the reference can evaluate it
                return None
        layout = K.float_layout(m, p, nv)
        cfg_f = np.zeros(layout["chart_policy"][1])
        actuators = controller.actuators
        policy = controller.chart_policy
        cfg_i[K.I_PREFERRED] = 0 if policy.preferred == "zyz" else 1
        values = {
            "dt": controller.dt,
            "x1_weight": controller._x1_weight,
            "Q22": controller._Q22,
            "W": controller._W,
            "P": np.diag(controller._P),
            "gain": actuators.gain,
            "friction": controller._friction,
            "limit": actuators.command_limit,
            "rotor": actuators.rotor_inertia,
            "extra_reference": cmap.extra_reference,
            "rotation_world_to_base": arm._rotation_world_to_base.ravel(),
            "base_translation": arm.base_in_world.translation,
            "chart_row": (0.0, 0.0, 1.0) if arm._base_is_world else arm._rotation_world_to_base[2],
            "chart_policy": (policy.switch_below, policy.return_above),
        }
        for name, (start, stop) in layout.items():
            cfg_f[start:stop] = values[name]
        self.cfg_f = cfg_f
        self.pose = controller.task.has_orientation
        self.p = p
        self.p_lin = 3 if self.pose else p
        self.window = controller.riccati == "preview"
        self.samples = (controller.horizon or 0) + 1
        frames = len(self.extra_frames)
        cfg_i[K.I_FRAMES] = frames
        cfg_i[K.I_SAMPLES] = self.samples
        cfg_i[K.I_FLOATS] = cfg_f.size
        self.cfg_i = cfg_i
        # One work array: configuration, extra frames, reference samples, scratch; the
        # views below are made once and written in place every step.
        packed = K.packed_layout(m, p, nv, frames, self.samples, self.pose)
        self.ws = np.zeros(K.packed_size(m, p, nv, frames, self.samples, self.pose))

        def view(name: str) -> np.ndarray:
            start, *shape = packed[name]
            return self.ws[start : start + math.prod(shape)].reshape(shape)

        view("cfg_f")[:] = cfg_f
        self.H_extra = view("H_extra")
        self.J_extra = view("J_extra")
        self.position = view("ref_position")
        self.rotation = view("ref_rotation")
        self.velocity = view("ref_velocity")
        # sample 0's views: linear and angular velocity, rotation, position
        self.sample_views = (
            self.velocity[0, :3],
            self.velocity[0, 3:],
            self.rotation[0],
            self.position[0],
        )
        self.q_shape = (arm.nq,)
        self.v_shape = (nv,)
        self.model = arm.model
        self.frame = controller._frame_id
        self.n_out = 3 * nv + m
        self.terminal = terminal
        # J_A, and with a terminal cost the sweep's R, after the other outputs
        self.n_tail = m * nv + ((m + nv) ** 2 if terminal else 0)
        # warm mode and the terminal cost carry (R, h) from step to step
        self.keeps_warm_start = terminal or not self.window
        self.passes = (controller.horizon if self.window else 0) + (
            controller.iterations if self.keeps_warm_start else 0
        )
        self.base_is_world = arm._base_is_world
        self.rotation_world_to_base = arm._rotation_world_to_base
        self.plain_policy = type(controller.chart_policy) is charts.ChartPolicy
        self.chart_fixed = 0 if self.plain_policy else _kernels.CHART_FIXED
        policy = controller.chart_policy
        self.policy = (policy.preferred, policy.switch_below, policy.return_above)
        self.sizes = (m, nv, m + nv)
        self.nx = m + nv
        self.nv = nv
        self.last = (
            np.empty((m + nv, m + nv)),
            np.empty(m + nv),
            np.empty(self.n_out + self.n_tail),
        )
        self.spare = (
            np.empty((m + nv, m + nv)),
            np.empty(m + nv),
            np.empty(self.n_out + self.n_tail),
        )
        return self

    # ---------------------------------------------------------------- inputs
    def plain(self, q: object, v: object) -> bool:
        """Whether q and v are contiguous float64 vectors of the arm's sizes."""
        return (
            type(q) is _NDARRAY
            and type(v) is _NDARRAY
            and q.dtype is _FLOAT64  # type: ignore[attr-defined]
            and v.dtype is _FLOAT64  # type: ignore[attr-defined]
            and q.shape == self.q_shape  # type: ignore[attr-defined]
            and v.shape == self.v_shape  # type: ignore[attr-defined]
            and q.strides == _UNIT_STRIDE  # type: ignore[attr-defined]
            and v.strides == _UNIT_STRIDE  # type: ignore[attr-defined]
        )

    def load(
        self, positions: np.ndarray, rotations: np.ndarray | None, velocities: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        """Copy validated reference arrays (K = samples rows) into the work array's views."""
        self.position[:] = positions
        self.velocity[:] = velocities
        if rotations is None:
            return self.position, None, self.velocity
        self.rotation[:] = rotations
        return self.position, self.rotation, self.velocity

    def parse(self, controller: CartesianLQController, r1: object, r2: object):
        """(positions, rotations, velocities) for the common input types, else None.

        Values are not checked here: the kernel reports non-finite input, and the
        reference parsing then raises its error.
        """
        if type(r2) is not np.ndarray or r2.dtype != np.float64:
            return None
        if self.window:
            count = self.samples
            if r2.ndim != 2 or r2.shape[0] < count or r2.shape[1] != self.p:
                return None
            if type(r1) is not np.ndarray or r1.dtype != np.float64 or r1.shape[0] < count:
                return None
            if self.pose:
                if r1.shape[1:] != (4, 4):
                    return None
                self.position[:] = r1[:count, :3, 3]
                self.rotation[:] = r1[:count, :3, :3]
                self.velocity[:] = r2[:count]
                return self.position, self.rotation, self.velocity
            if r1.shape[1:] != (self.p,):
                return None
            self.position[:] = r1[:count]
            self.velocity[:] = r2[:count]
            return self.position, None, self.velocity
        if r2.shape != (self.p,):
            return None
        if self.pose:
            if type(r1) is pin.SE3:
                self.position[0] = r1.translation
                self.rotation[0] = r1.rotation
            elif type(r1) is np.ndarray and r1.shape == (4, 4) and r1.dtype == np.float64:
                self.position[0] = r1[:3, 3]
                self.rotation[0] = r1[:3, :3]
            else:
                return None
            self.velocity[0] = r2
            return self.position, self.rotation, self.velocity
        if type(r1) is not np.ndarray or r1.shape != (self.p,) or r1.dtype != np.float64:
            return None
        self.position[0] = r1
        self.velocity[0] = r2
        return self.position, None, self.velocity

    def parse_reference(
        self, controller: CartesianLQController, reference: ReferenceSample | ReferenceWindow
    ):
        """(positions, rotations, velocities) from a reference sample or window, or None."""
        p = self.p
        if isinstance(reference, ReferenceSample):
            if self.window:
                return None
            if self.pose:
                rotation, omega = reference.rotation, reference.angular_velocity
                if rotation is None or omega is None:
                    return None
                lin, ang, rot, pos = self.sample_views
                pos[:] = reference.position
                rot[:] = rotation
                lin[:] = reference.velocity
                ang[:] = omega
                return self.position, self.rotation, self.velocity
            self.position[0] = reference.position[:p]
            self.velocity[0] = reference.velocity[:p]
            return self.position, None, self.velocity
        if not self.window:
            return None
        count = self.samples
        positions = reference.positions
        if positions.shape[0] < count:
            return None
        if self.pose:
            if reference.rotations is None or reference.angular_velocities is None:
                return None
            self.position[:] = positions[:count]
            self.rotation[:] = reference.rotations[:count]
            self.velocity[:, :3] = reference.velocities[:count]
            self.velocity[:, 3:] = reference.angular_velocities[:count]
            return self.position, self.rotation, self.velocity
        self.position[:] = positions[:count, :p]
        self.velocity[:] = reference.velocities[:count, :p]
        return self.position, None, self.velocity

    # ----------------------------------------------------------------- chart
    def select_chart(self, controller: CartesianLQController, H: np.ndarray) -> bool:
        """:meth:`CartesianLQController._select_chart` from the world placement H."""
        if not (math.isfinite(H[2, 0]) and math.isfinite(H[2, 2])):
            return False  # a non-finite q: the kernel reports it, the reference raises
        if not self.plain_policy:
            return controller._select_chart(self.base_rotation(H))
        if self.base_is_world:
            r20, r22 = H[2, 0], H[2, 2]
        else:
            row = self.rotation_world_to_base[2] @ H[:3, :3]
            r20, r22 = row[0], row[2]
        # charts.singularity_measure of both charts, then ChartPolicy.select
        zyz = min(1.0, max(-1.0, float(r22)))
        rpy = min(1.0, max(-1.0, float(r20)))
        zyz, rpy = math.sqrt(1.0 - zyz * zyz), math.sqrt(1.0 - rpy * rpy)
        preferred, switch_below, return_above = self.policy
        current = controller._chart
        measure_preferred = zyz if preferred == "zyz" else rpy
        new = current
        if current == preferred:
            if measure_preferred < switch_below:
                new = controller.chart_policy.fallback
        elif measure_preferred > return_above or (zyz if current == "zyz" else rpy) < switch_below:
            new = preferred
        if new == current:
            return False
        if controller._R is not None:
            controller._carry_warm_start(self.base_rotation(H), current, new)
        controller._chart = new
        return True

    def chart_code(self, controller: CartesianLQController) -> int:
        """The kernel's chart argument: 0 Z-Y-Z, 1 roll-pitch-yaw, + CHART_FIXED to keep it."""
        return (0 if controller._chart == "zyz" else 1) + self.chart_fixed

    def base_rotation(self, H: np.ndarray) -> np.ndarray:
        """The tracked frame's rotation in the base frame, (3, 3)."""
        if self.base_is_world:
            return np.array(H[:3, :3])
        return self.rotation_world_to_base @ H[:3, :3]

    # ------------------------------------------------------------------ step
    def command(
        self,
        controller: CartesianLQController,
        q: np.ndarray,
        v: np.ndarray,
        positions: np.ndarray,
        rotations: np.ndarray | None,
        velocities: np.ndarray,
    ) -> np.ndarray | None:
        """One step through the kernel; None if the reference must redo it.

        The reference samples are already in the work array's views (:meth:`parse`,
        :meth:`parse_reference`, :meth:`load`); ``positions`` etc. are those views.
        """
        model, data, frame = self.model, controller._data, self.frame
        pin.computeJointJacobians(model, data, q)
        H = pin.updateFramePlacement(model, data, frame).homogeneous
        J_frame = pin.getFrameJacobian(model, data, frame, _LWA)
        if self.extra_frames:
            for slot, extra_frame in enumerate(self.extra_frames):
                self.H_extra[slot] = pin.updateFramePlacement(model, data, extra_frame).homogeneous
                self.J_extra[slot] = pin.getFrameJacobian(model, data, extra_frame, _LWA)
        # the default chart policy runs in the kernel (status CHART_SWITCH), others here
        switched = not self.plain_policy and self.pose and self.select_chart(controller, H)
        M = pin.crba(model, data, q)
        nle = pin.nonLinearEffects(model, data, q, v)
        # The outputs of two steps ago are reused when nothing else refers to them (no
        # diagnostics, command, R or view of them is alive: only the tuple holds them).
        spare = self.spare
        if _refcount(spare[0]) == 2 and _refcount(spare[1]) == 2 and _refcount(spare[2]) == 2:
            R_new, h_new, out = spare
        else:
            nx = self.nx
            R_new = np.empty((nx, nx))
            h_new = np.empty(nx)
            out = np.empty(self.n_out + self.n_tail)
        self.spare = self.last
        self.last = (R_new, h_new, out)
        R0 = controller._R
        if R0 is None:  # preview from R(N) = 0: no warm start
            R0, h0 = R_new, h_new
        else:
            h0 = controller._h
            # the last fast step's R (now self.spare[0]) is contiguous; others may not be
            if R0 is not self.spare[0] and not R0.flags.c_contiguous:
                R0 = np.ascontiguousarray(R0)
        chart = (0 if controller._chart == "zyz" else 1) + self.chart_fixed  # chart_code()
        status = _kernels.servo_step(
            H, J_frame, q, v, M, nle, R0, h0, R_new, h_new, out, chart, self.cfg_i, self.ws
        )
        if status & _kernels.CHART_SWITCH:  # call again in the other chart, fixed
            current = controller._chart
            new = "rpy" if current == "zyz" else "zyz"
            if controller._R is not None:
                controller._carry_warm_start(self.base_rotation(H), current, new)
                R0, h0 = controller._R, controller._h
                if not R0.flags.c_contiguous:
                    R0 = np.ascontiguousarray(R0)
            controller._chart = new
            switched = True
            chart = self.chart_code(controller) + _kernels.CHART_FIXED
            status = _kernels.servo_step(
                H, J_frame, q, v, M, nle, R0, h0, R_new, h_new, out, chart, self.cfg_i, self.ws
            )
        if status & _kernels.WRONG_SIZES:
            raise RuntimeError("cartesian_lq internal error: the fast path's buffers do not fit")
        if status & _REDO:
            if status & _kernels.NON_FINITE:
                _raise_non_finite(controller, q, v, positions, rotations, velocities)
            command = controller._command_reference(q, v, positions, rotations, velocities)
            if switched:
                controller._diagnostics.chart_switched = True  # type: ignore[union-attr]
            return command
        R_used = R_new
        if self.keeps_warm_start:
            controller._R, controller._h = R_new, h_new
            if self.terminal:  # the control's R is the sweep's, after J_A in ``out``
                start = self.n_out + self.n_tail - self.nx * self.nx
                R_used = out[start:].reshape(self.nx, self.nx)
        diagnostics = _FastDiagnostics(self, controller._chart, out, (controller, M, R_used))
        if switched:
            diagnostics.chart_switched = True
        if status & _kernels.COSTATE_SINGULAR:
            diagnostics.fallback = "singular: costate from passes"
        controller._diagnostics = diagnostics
        return out[: self.nv]


class _FastDiagnostics(StepDiagnostics):
    """:class:`StepDiagnostics` of a fast step: arrays sliced from the kernel's output on access."""

    chart_switched = False  # type: ignore[assignment]
    fallback = None  # type: ignore[assignment]

    def __init__(self, fast: _FastPath, chart: str, out: np.ndarray, model: tuple) -> None:
        self._fast = fast
        self.chart = chart
        self._out = out
        self._model = model  # (controller, M, R): built by linear_model()

    @property
    def passes(self) -> int:  # type: ignore[override]
        """Riccati passes done in this step."""
        return self._fast.passes

    @property
    def saturated(self) -> np.ndarray:  # type: ignore[override]
        """Per joint, whether the command was clipped, shape (nv,)."""
        m, nv, _ = self._fast.sizes
        return self._out[2 * nv + m : 3 * nv + m] != 0.0

    @property
    def error(self) -> np.ndarray:  # type: ignore[override]
        """Δx1A, shape (m,) [m, rad]."""
        m, nv, _ = self._fast.sizes
        return self._out[2 * nv : 2 * nv + m]

    @property
    def correction(self) -> np.ndarray:  # type: ignore[override]
        """U of eq. (5), shape (nv,) [N m]."""
        nv = self._fast.sizes[1]
        return self._out[nv : 2 * nv]

    def linear_model(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(Φ, Γ, Qbar, P, R) of this step (see :meth:`StepDiagnostics.linear_model`)."""
        if len(self._model) == 3:
            controller, M, R = self._model
            m, nv, _ = self._fast.sizes
            J_A = self._out[3 * nv + m : 3 * nv + m + m * nv].reshape(m, nv)
            self._model = controller._fast_matrices(J_A, M, R)
        return self._model  # type: ignore[return-value]


def _raise_non_finite(controller, q, v, positions, rotations, velocities) -> None:
    """Raise the reference's NonFiniteError for inputs the kernel found non-finite."""
    as_vector("q", q, controller.arm.nq)
    as_vector("v", v, controller.arm.nv)
    as_array("r1 (position)", positions, positions.shape)
    if controller.task.has_orientation:
        as_array("r1 (rotation)", rotations, rotations.shape)
    as_array("r2", velocities, velocities.shape)


def _poses(r1: object, window: bool) -> tuple[np.ndarray, np.ndarray]:
    """Positions (K, 3) and rotations (K, 3, 3) from SE3, (4, 4), pairs, or sequences."""
    items = [r1] if not window else _as_sequence(r1)
    positions, rotations = [], []
    for item in items:
        if isinstance(item, pin.SE3):
            positions.append(item.translation)
            rotations.append(item.rotation)
            continue
        if isinstance(item, tuple | list) and len(item) == 2:
            positions.append(np.asarray(item[0], dtype=float))
            rotations.append(np.asarray(item[1], dtype=float))
            continue
        matrix = np.asarray(item, dtype=float)
        if matrix.shape != (4, 4):
            raise ShapeError(
                "a pose reference must be a pinocchio.SE3, a (4, 4) homogeneous matrix or a "
                f"pair (position (3,), rotation (3, 3)); got an array of shape {matrix.shape}"
            )
        positions.append(matrix[:3, 3])
        rotations.append(matrix[:3, :3])
    if not positions:
        raise PreviewWindowError("the pose reference window is empty")
    try:
        return np.array(positions, dtype=float), np.array(rotations, dtype=float)
    except ValueError as error:
        raise ShapeError(f"pose reference has inconsistent shapes: {error}") from error


def _numbers(name: str, value: object) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ShapeError(f"{name} must be an array of numbers, got {value!r}") from error


def _single_sample(name: str, array: np.ndarray, size: int) -> np.ndarray:
    """One reference sample of shape (size,) as a window of one, shape (1, size)."""
    if array.shape != (size,):
        raise ShapeError(
            f"{name} must have shape ({size},) (one sample; only riccati='preview' takes a "
            f"window), got shape {array.shape}"
        )
    return array[None]


def _is_pose_pair(item: object) -> bool:
    """Whether ``item`` is one (position (3,), rotation (3, 3)) pair, not a window of two."""
    if not isinstance(item, tuple | list) or len(item) != 2:
        return False
    try:
        position = np.asarray(item[0], dtype=float)
        rotation = np.asarray(item[1], dtype=float)
    except (TypeError, ValueError):  # e.g. a window of two (position, rotation) pairs
        return False
    return position.shape == (3,) and rotation.shape == (3, 3)


def _as_sequence(r1: object) -> list[object]:
    if isinstance(r1, pin.SE3) or _is_pose_pair(r1):
        raise PreviewWindowError(
            "riccati='preview' needs a window of poses (a sequence or an (N+1, 4, 4) array), "
            "got a single pose"
        )
    if isinstance(r1, np.ndarray):
        if r1.ndim != 3:
            raise PreviewWindowError(
                f"a preview pose window must have shape (N+1, 4, 4), got {r1.shape}"
            )
        return list(r1)
    if isinstance(r1, Sequence):
        return list(r1)
    raise PreviewWindowError(f"riccati='preview' needs a window of poses, got {type(r1).__name__}")
