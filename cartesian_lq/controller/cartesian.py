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

Three reference models (``model=``, :mod:`~cartesian_lq.controller.models`):

* :class:`Paper` is (8)–(14) as printed: the model of Δx1 has no drift,
  Δx1(k+1) = Δx1(k) + dt J q̇ (r1 frozen), and r2 enters only through the linear
  cost term s = −[0; JᵀQ22 r2] that drives h. The stationary h of this model is
  h = [Q22 r2 / dt; 0] (:func:`cartesian_lq.lq.stationary_costate_paper_closed_form`),
  whose feedforward Γᵀh is exactly zero: the printed "optimal feedforward" vanishes
  once h has converged, and the reference's motion is followed through the
  position error alone, with a lag proportional to its speed.
* :class:`Moving` puts the reference's motion into the model:
  Δx1(k+1) = Δx1(k) + dt (J q̇ − r2), i.e. an affine drift c = [−dt r2; 0] in
  z(k+1) = Φz + Γu + c. Its stationary solution holds Δx1 = 0, J q̇ = r2 at
  equilibrium: a true velocity feedforward.
* :class:`Accelerating` adds what the moving model leaves out of the task's motion: the
  reference's acceleration ṙ2 and the drift J̇q̇ of the task velocity at constant joint
  velocity. Their difference a = ṙ2 − J̇q̇ is the task acceleration the joints must
  produce; the model lets it persist over its horizon, decaying by λ = exp(−dt/τ) per
  sample (τ = ``Accelerating.time``), so r2(j) = r2 + dt a (1 + λ + … + λ^(j−1)), and
  s(j), c(j) grow with it (:func:`cartesian_lq.lq.accelerating_passes`: two costates,
  no Jacobian inverted). A constant acceleration (τ = inf) is exact for a slow
  reference but, on an arm whose slowest closed-loop modes (a redundant arm's null
  space) outlast the reference's period, asks for a velocity ramp that never comes.
  Both accelerations are second-order backward differences of the samples the
  controller has seen, ṙ2 ≈ (3 r2(k) − 4 r2(k−1) + r2(k−2))/(2 dt) and J̇q̇ ≈
  (3 J(k) − 4 J(k−1) + J(k−2)) q̇(k)/(2 dt) (``Accelerating(estimate="second_order")``;
  ``"first_order"``: (x(k) − x(k−1))/dt, the derivative at k − 1/2, which amplifies
  noise in the samples less), so the controller takes the same (r1, r2) as the
  others; the first step and the step after a chart switch use a = 0, the next one
  the first-order difference. Where the next reference sample is known (a planned
  trajectory), ``estimate="next_sample"`` takes ṙ2 as the forward
  difference (r2(k+1) − r2(k))/dt instead, the mean of ṙ2 over the hold interval
  [t_k, t_k+1] that the command acts on: exact from the first sample and without the
  backward differences' lag; the step then takes a window of two samples (current and
  next, like a preview of horizon 1), and J̇q̇ is still the backward difference. With
  ``discretization="zoh"`` the drift of the sample is also exact to second order,
  c = [−dt r2 − dt²/2 a; 0].

The controller holds the configuration (:class:`~cartesian_lq.controller.state.ServoConfig`)
and the state (:class:`~cartesian_lq.controller.state.ServoState`: R, h, the chart) and
hands both to one of two implementations of the step behind one interface, the numpy
one (:mod:`~cartesian_lq.controller.numpy_step`, the oracle) and the compiled one
(:mod:`~cartesian_lq.controller.compiled_step`); each returns the command, the new state
and the diagnostics.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields, replace

import numpy as np

from .. import charts, redundancy
from .. import limits as limit_step
from .._checks import as_vector, choice, positive_float
from ..actuators import Actuators
from ..arm import Arm
from ..coordinates import CoordinateMap, ExtraCoordinate, TaskCoordinates
from ..errors import NoStationarySolutionError, ParameterError, ShapeError, WeightError
from ..limits import Limits, limits_of
from ..references import ReferenceSample, ReferenceWindow
from ..state_space import DISCRETIZATION_METHODS
from ..weights import Weights
from .compiled_step import CompiledStep, compile_config
from .diagnostics import StepDiagnostics
from .inputs import Arrays, reference_arrays, sample_inputs
from .models import Accelerating, ReferenceModel, checked_model
from .numpy_step import NumpyStep
from .schemes import SCHEMES, Exact, Preview, RiccatiScheme, Warm, scheme_record
from .state import ServoConfig, ServoState

IMPLEMENTATIONS = ("compiled", "numpy")
"""The implementations of the step: the compiled kernel, and the numpy oracle it is
checked against."""


@dataclass(frozen=True)
class ControllerOptions:
    """The settings of a :class:`CartesianLQController` as it was given them (all but the arm).

    :meth:`CartesianLQController.with_options` replaces some of them
    (:func:`dataclasses.replace`) and builds a new controller from the result, which
    validates them as the constructor does; an option left to its default (``model=None``)
    is derived again from the others there.

    Attributes:
        coordinates: task coordinates, a name or a :class:`TaskCoordinates`.
        dt: sample time [s].
        weights: the cost weights.
        extra: the extra coordinates of eq. (16).
        riccati: the Riccati scheme (or ``"warm"``, ``"exact"``).
        model: the reference model, None for the scheme's default.
        actuators: the actuator model, None for the arm's.
        discretization: ``"euler"`` or ``"zoh"``.
        chart_policy: the chart policy, None for the default.
        implementation: ``"compiled"`` or ``"numpy"``.
        limits: the limits (or a mode's name).
        servo_buffers: the allocation-free step.
    """

    coordinates: str | TaskCoordinates
    dt: float
    weights: Weights
    extra: tuple[ExtraCoordinate, ...]
    riccati: str | RiccatiScheme
    model: ReferenceModel | None
    actuators: Actuators | None
    discretization: str
    chart_policy: charts.ChartPolicy | None
    implementation: str
    limits: str | Limits
    servo_buffers: bool

    def keywords(self) -> dict[str, object]:
        """The options as :class:`CartesianLQController`'s keywords (not copied)."""
        return {field.name: getattr(self, field.name) for field in fields(self)}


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
        riccati: the Riccati scheme (:mod:`cartesian_lq.controller.schemes`):
            :class:`Warm` (the paper's passes from the previous sample, started from the
            exact solution), :class:`Exact` (stationary solution every sample) or
            :class:`Preview` (over a known reference window: the costate sweep with
            the stationary R, or the paper's finite-horizon Riccati sweep). The names
            ``"warm"`` and ``"exact"`` stand for ``Warm()`` and ``Exact()``.
        model: the reference model (:mod:`cartesian_lq.controller.models`):
            :class:`Accelerating` (the moving model with the task's acceleration),
            :class:`Moving` or :class:`Paper` (eq. 8-14 as printed); see the module
            docstring. With ``Accelerating(estimate="next_sample")`` :meth:`step` takes
            a window of the current and the next sample (:attr:`needs_window`,
            :attr:`horizon` 1). Default (None): :func:`~cartesian_lq.controller.models.
            default_model`, that is ``Accelerating()``, or ``Moving()`` with a
            :class:`Preview`.
        actuators: actuator model (eq. 2); default ideal torque sources with the
            URDF's effort limits.
        discretization: ``"euler"`` (eq. 7) or ``"zoh"`` (exact zero-order hold). With
            joint friction (the URDF's damping plus the actuators' C_a) the velocity's
            response to u is exact in both, for any friction time constant against dt
            (:func:`cartesian_lq.state_space.discretize`): the feedback (5) cancels the
            friction at the sample instant only, and the model accounts for the friction
            acting on the velocity change within the sample.
        chart_policy: when to switch between Z-Y-Z and roll-pitch-yaw.
        implementation: ``"compiled"`` (default) runs the per-step linear algebra of
            the warm and preview schemes in one compiled kernel
            (:mod:`cartesian_lq._compiled`, numba); ``"numpy"`` is the plain numpy
            implementation of :mod:`cartesian_lq.lq` and :mod:`cartesian_lq.state_space`
            that the tests compare the compiled one against, step by step.
            :class:`Exact`, the first step of a warm scheme (the stationary start) and
            every step the kernel reports as unusual (non-finite input, exact chart
            singularity, S not positive definite) run the numpy code in both. The
            compiled step calls no BLAS, so it is single-threaded whatever the BLAS
            thread pool; for the numpy step and :class:`Exact` in a servo loop, pin BLAS
            to one thread with :func:`servo_threads`.
        limits: how the limits are kept, a :class:`~cartesian_lq.limits.Limits` (with
            the range barrier of a redundant arm) or the name of its mode: ``"torque"``
            (default: the command clipped to ±u_max after the fact), ``"all"`` (the
            one-step problem solved under the torque, speed and range limits; a QP only
            in the steps where the unconstrained command breaks one,
            :attr:`StepDiagnostics.limited` says which), ``"off"`` (the raw command).
        servo_buffers: the allocation-free step for a servo loop (default False): the
            compiled step writes into two sets of buffers made at construction, used in
            turn, and :meth:`step`, :meth:`step_reference`, :attr:`state` and
            :attr:`diagnostics` return views of them instead of fresh objects. Needs the
            compiled step (``implementation="compiled"`` and a scheme it compiles).

    Ownership: the command :meth:`step` returns, its :attr:`diagnostics` and
    :attr:`state` are the caller's; no later step writes into them. With
    ``servo_buffers=True`` they are the controller's, valid until the next step (a
    later step rewrites them): copy what you keep (``np.copy(command)``). A compiled
    step then makes no Python object for :meth:`step_reference` with a
    :class:`~cartesian_lq.references.ReferenceSample` (``"pose"`` or ``"position"``
    coordinates), and for :meth:`step` with float64 arrays r1, r2 of shape (p,)
    (``"position"``, ``"planar"``) (``tests/test_servo_buffers.py``;
    ``benchmarks/step_allocations.py`` measures both modes).
    What still allocates: the first step after a reset (the stationary start, in the
    numpy code), a chart switch, a chart policy other than the default, a step in
    which a limit binds (``limits="all"``: its QP), a step the numpy code redoes
    (:attr:`StepDiagnostics.fallback`), reading ``saturated``, ``limited`` or the
    linear model of the diagnostics, and inputs the compiled step does not take
    directly (lists, an SE3, a (4, 4) pose, a window of samples). Without it the
    ordinary step makes a fresh output block every step.

    Raises:
        ParameterError: bad dt or option name, a scheme or model setting out of range,
            a range barrier without extra coordinates.
        SchemeError: contradictory scheme and model (:class:`Accelerating` with a
            :class:`Preview`).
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
        riccati: str | RiccatiScheme = "warm",
        model: ReferenceModel | None = None,
        actuators: Actuators | None = None,
        discretization: str = "euler",
        chart_policy: charts.ChartPolicy | None = None,
        implementation: str = "compiled",
        limits: str | Limits = "torque",
        servo_buffers: bool = False,
    ) -> None:
        extra = tuple(extra)
        self._options = ControllerOptions(
            coordinates=coordinates,
            dt=dt,
            weights=weights,
            extra=extra,
            riccati=riccati,
            model=model,
            actuators=actuators,
            discretization=discretization,
            chart_policy=chart_policy,
            implementation=implementation,
            limits=limits,
            servo_buffers=servo_buffers,
        )
        arm.require_dynamics(actuators)  # masses needed, M + J_a regular
        self.arm = arm
        self.dt = positive_float("dt", dt)
        self.scheme: RiccatiScheme = _scheme(riccati)
        self.model: ReferenceModel = checked_model(model, self.scheme)
        self.discretization = choice("discretization", discretization, DISCRETIZATION_METHODS)
        self.implementation = choice("implementation", implementation, IMPLEMENTATIONS)
        given_limits = limits_of(limits)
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
        m = p + m_extra
        _check_well_posed(m, p, nv, W)
        barrier = _limit_barrier(given_limits, m_extra)
        self.limits = Limits(given_limits.mode, barrier)
        """The limits kept, with the barrier width resolved (0: off)."""
        model = self.model
        self._config = ServoConfig(
            arm=arm,
            task=coordinates,
            coordinates=self.coordinates,
            dt=self.dt,
            scheme=self.scheme,
            model=model,
            acceleration_decay=model.decay(self.dt) if isinstance(model, Accelerating) else 1.0,
            discretization=self.discretization,
            actuators=self.actuators,
            chart_policy=self.chart_policy,
            m=m,
            p=p,
            nx=m + nv,
            x1_weight=_read_only(np.concatenate((Q11, Qe))),
            Q22=_read_only(Q22),
            W=_read_only(W),
            P=_read_only(np.diag(P)),
            friction=_read_only(arm.damping + self.actuators.damping),
            frame_id=arm.frame_id(coordinates.frame),
            angle_rows=_read_only(np.flatnonzero(self.coordinates.angle_mask)),
            limits=given_limits.mode,
            limit_table=limit_step.limit_table(arm, self.actuators, self.dt),
            barrier=redundancy.barrier_table(arm, barrier) if barrier else None,
        )
        if not isinstance(servo_buffers, bool):
            raise ParameterError(f"servo_buffers must be True or False, got {servo_buffers!r}")
        self.servo_buffers = servo_buffers
        self._numpy = NumpyStep(self._config)
        self._compiled: CompiledStep | None = None
        if self.implementation == "compiled":
            compiled = compile_config(self._config)
            if compiled is not None:
                self._compiled = CompiledStep(self._config, compiled, self._numpy, servo_buffers)
        if servo_buffers and self._compiled is None:
            raise ParameterError(
                "servo_buffers=True needs the compiled step: implementation="
                f"{self.implementation!r} with riccati={self.scheme!r}, model={self.model!r} "
                "runs the numpy step, which allocates its arrays every step"
            )
        self.reset()

    @property
    def options(self) -> ControllerOptions:
        """The settings as this controller was given them (frozen; all but the arm).

        An option left to its default reads as given (e.g. ``model=None``), so that
        :meth:`with_options` derives it again.
        """
        return self._options

    def with_options(self, **changes: object) -> CartesianLQController:
        """A fresh controller (no warm start): this one's arm and :attr:`options`, but ``changes``.

        The options not named are carried as given (one left to its default is derived
        again from the new ones: ``model=None`` with a new ``riccati=Preview(...)`` is
        ``Moving()``); the new controller is validated as the constructor validates, so a
        change that contradicts a carried option raises (e.g. ``riccati=Preview(5)`` on
        a controller given ``model=Accelerating()``: pass ``model=None`` too).

        Args:
            changes: fields of :class:`ControllerOptions` (the constructor's keywords
                but ``arm``) and their new values.

        Raises:
            ParameterError: a name that is not such a keyword; and what the constructor
                raises.
        """
        names = [field.name for field in fields(ControllerOptions)]
        unknown = sorted(set(changes) - set(names))
        if unknown:
            raise ParameterError(
                f"with_options takes {', '.join(names)}, got {', '.join(unknown)} "
                "(the arm stays the same; a scheme's settings go in riccati=Warm(...), "
                "Exact(...) or Preview(...), the model's in model=Accelerating(...))"
            )
        options = replace(self._options, **changes)  # type: ignore[arg-type]
        return CartesianLQController(self.arm, **options.keywords())  # type: ignore[arg-type]

    def with_weights(self, weights: Weights | None = None) -> CartesianLQController:
        """A fresh controller (no warm start) with this one's settings, and ``weights``.

        ``with_options(weights=weights)``.

        Args:
            weights: the new weights; default this controller's.
        """
        return self.with_options() if weights is None else self.with_options(weights=weights)

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget the warm start and the chart: the next step starts afresh."""
        self._state = ServoState(self.chart_policy.preferred)
        self._diagnostics: StepDiagnostics | None = None
        self._numpy.qp.reset()

    @property
    def config(self) -> ServoConfig:
        """The frozen configuration both implementations of the step read."""
        return self._config

    @property
    def state(self) -> ServoState:
        """The warm start (R, h) and the chart the next step starts from (read-only)."""
        return self._state

    @property
    def diagnostics(self) -> StepDiagnostics | None:
        """Diagnostics of the last step (None before the first)."""
        return self._diagnostics

    @property
    def chart(self) -> str:
        """The orientation chart in use."""
        return self._state.chart

    @property
    def needs_window(self) -> bool:
        """Whether :meth:`step` takes a reference window of :attr:`horizon` + 1 samples.

        True for a :class:`Preview` and for ``Accelerating(estimate="next_sample")``.
        """
        return self._config.window

    @property
    def horizon(self) -> int | None:
        """Future reference samples a step takes [samples], None if it takes none.

        The preview horizon N for a :class:`Preview`, 1 for
        ``Accelerating(estimate="next_sample")`` (the next sample).
        """
        return self._config.samples - 1 if self._config.window else None

    def settings_record(self) -> dict[str, object]:
        """The settings as flat values, for a run's record (JSON) and summary tables.

        :func:`~cartesian_lq.controller.schemes.scheme_record` of the scheme
        (``riccati``, ``iterations``, ``costate``, ``horizon``, ``preview_terminal``,
        ``preview_sweep``), then ``feedforward`` (the model's name), ``model`` (its
        repr), ``acceleration_estimate`` (None but for :class:`Accelerating`),
        ``discretization``, ``dt`` [s], ``limits`` (the mode), ``limit_barrier``
        [rad or m] (the width resolved, 0: off) and ``implementation``.
        """
        model = self.model
        return {
            **scheme_record(self.scheme),
            "horizon": self.horizon,
            "feedforward": model.name,
            "model": repr(model),
            "acceleration_estimate": model.estimate if isinstance(model, Accelerating) else None,
            "discretization": self.discretization,
            "dt": self.dt,
            "limits": self.limits.mode,
            "limit_barrier": self.limits.barrier,
            "implementation": self.implementation,
        }

    @property
    def compiled(self) -> bool:
        """Whether the compiled step is used (``"compiled"`` and a scheme it compiles)."""
        return self._compiled is not None

    # ------------------------------------------------------------------- step
    def step(self, q: object, v: object, r1: object, r2: object) -> np.ndarray:
        """Actuator command u_a for the measured state and the reference.

        Never raises on valid input: where the scheme's linear algebra fails the step
        falls back and :attr:`diagnostics` ``.fallback`` says how.

        Args:
            q: measured configuration, shape (nq,) [rad].
            v: measured joint velocity, shape (nv,) [rad/s].
            r1: reference position of the task: shape (p,) [m] for ``"planar"`` and
                ``"position"``; for ``"pose"`` a ``pinocchio.SE3``, a (4, 4) homogeneous
                matrix or a pair (position (3,), rotation (3, 3)). When
                :attr:`needs_window` (a preview, or the next-sample estimate), a window
                of the current and next N = :attr:`horizon` samples with a leading time
                axis ((N+1, p), (N+1, 4, 4), or a sequence of SE3).
            r2: reference velocity: shape (p,) [m/s]; for ``"pose"`` (6,) = [linear
                [m/s]; angular [rad/s]] in the base frame. For a window, (N+1, ·).

        Returns:
            u_a, shape (nv,) [N m for ideal torque sources], within ±u_max (unless
            ``limits="off"``): the caller's (a fresh array, or a view of one; never
            written again); with ``servo_buffers=True`` the controller's, rewritten by
            a later step (copy it to keep it).

        Raises:
            ShapeError, NonFiniteError: q, v, r1 or r2 malformed.
            PreviewWindowError: a controller that needs a window got none or a
                short one.
        """
        compiled = self._compiled
        if compiled is not None:
            command = self._compiled_step(compiled, q, v, compiled.parse(r1, r2))
            if command is not None:
                return command
        q = as_vector("q", q, self.arm.nq)
        v = as_vector("v", v, self.arm.nv)
        arrays = reference_arrays(self._config, r1, r2)
        state = self._state
        if compiled is not None and compiled.ready(state):
            command, self._state, self._diagnostics = compiled.step(
                state, q, v, *compiled.load(*arrays)
            )
        else:
            command, self._state, self._diagnostics = self._numpy.step(state, q, v, *arrays)
        return command

    def step_reference(
        self, q: object, v: object, reference: ReferenceSample | ReferenceWindow
    ) -> np.ndarray:
        """:meth:`step` with a :class:`ReferenceSample` (or, when :attr:`needs_window`, a window).

        The sample's 3-D position and velocity are reduced to the task coordinates
        (x, y for ``"planar"``); for ``"pose"`` its rotation and angular velocity are
        used (a sample without orientation raises ShapeError).

        Args:
            q: measured configuration, shape (nq,) [rad].
            v: measured joint velocity, shape (nv,) [rad/s].
            reference: the reference sample at this step's time, or the window of
                :attr:`horizon` + 1 samples from it.

        Returns:
            u_a, shape (nv,), as :meth:`step` returns it.
        """
        compiled = self._compiled
        if compiled is not None:
            command = self._compiled_step(compiled, q, v, compiled.parse_reference(reference))
            if command is not None:
                return command
        return self.step(q, v, *sample_inputs(self._config, reference))

    def _compiled_step(
        self, compiled: CompiledStep, q: object, v: object, parsed: Arrays | None
    ) -> np.ndarray | None:
        """The compiled step of :meth:`step` and :meth:`step_reference`, or None where it cannot go.

        It goes where the compiled step can start from the state (a warm start, or a
        scheme that keeps none), q and v are float64 vectors of the arm's sizes and the
        reference was parsed into the work array (``parsed``: its views).
        """
        state = self._state
        if parsed is None or not (state.warm or not compiled.keeps_warm_start):
            return None
        if not compiled.plain(q, v):
            return None
        # compiled.plain(q, v): both are float64 vectors (no typing.cast: a call per
        # step); parsed unpacked here, not as *parsed (that makes a tuple)
        positions, rotations, velocities = parsed
        command, self._state, self._diagnostics = compiled.step(
            state,
            q,  # type: ignore[arg-type]
            v,  # type: ignore[arg-type]
            positions,
            rotations,
            velocities,
        )
        return command


def _scheme(riccati: object) -> RiccatiScheme:
    """The typed scheme: ``riccati`` itself, or the scheme ``"warm"`` or ``"exact"`` names."""
    if isinstance(riccati, Warm | Exact | Preview):
        return riccati
    if riccati in ("warm", "exact"):
        return SCHEMES[riccati]()
    raise ParameterError(
        f"riccati must be a Warm, Exact or Preview (or 'warm', 'exact'), got {riccati!r}"
    )


def _limit_barrier(limits: Limits, extra_size: int) -> float:
    """The barrier width d0 [rad or m] (0: off), resolved; see :class:`Limits`."""
    if limits.barrier is None:
        return redundancy.RANGE_BARRIER if limits.mode == "all" and extra_size else 0.0
    if limits.barrier == 0.0:
        return 0.0
    if not extra_size:
        raise ParameterError(
            f"Limits(barrier={limits.barrier!r}) moves the extra coordinates' reference: "
            "the controller has no extra coordinates (extra=...)"
        )
    return limits.barrier


def _check_well_posed(m: int, p: int, nv: int, joint_velocity_weight: np.ndarray) -> None:
    if m > nv:
        raise NoStationarySolutionError(
            f"{m} coordinates ({p} task + {m - p} extra) for {nv} joints: the "
            "coordinates the joints cannot move are uncontrollable, so the Riccati "
            "equation has no stationary solution; track fewer coordinates"
        )
    if m < nv and not np.all(joint_velocity_weight > 0.0):
        raise NoStationarySolutionError(
            f"{m} coordinates ({p} task + {m - p} extra) for {nv} joints: "
            f"{nv - m} joint motion(s) leave every weighted coordinate unchanged, so the "
            "cost does not see them (undetectable) and there is no stationary solution. "
            "Add extra coordinates (eq. 16) up to dim(x1A) = nv, or give "
            "Weights(joint_velocity=...) a small positive value"
        )


def _read_only(array: np.ndarray) -> np.ndarray:
    array = np.array(array)
    array.flags.writeable = False
    return array
