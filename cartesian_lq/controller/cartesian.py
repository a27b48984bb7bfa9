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
* ``"accelerating"`` adds what the moving model leaves out of the task's motion: the
  reference's acceleration ṙ2 and the drift J̇q̇ of the task velocity at constant joint
  velocity. Their difference a = ṙ2 − J̇q̇ is the task acceleration the joints must
  produce; the model lets it persist over its horizon, decaying by λ = exp(−dt/τ) per
  sample (τ = ``acceleration_time``), so r2(j) = r2 + dt a (1 + λ + … + λ^(j−1)), and
  s(j), c(j) grow with it (:func:`cartesian_lq.lq.accelerating_passes`: two costates,
  no Jacobian inverted). A constant acceleration (τ = inf) is exact for a slow
  reference but, on an arm whose slowest closed-loop modes (a redundant arm's null
  space) outlast the reference's period, asks for a velocity ramp that never comes.
  Both accelerations are second-order backward differences of the samples the
  controller has seen, ṙ2 ≈ (3 r2(k) − 4 r2(k−1) + r2(k−2))/(2 dt) and J̇q̇ ≈
  (3 J(k) − 4 J(k−1) + J(k−2)) q̇(k)/(2 dt) (``acceleration_estimate="second_order"``;
  ``"first_order"``: (x(k) − x(k−1))/dt, the derivative at k − 1/2, which amplifies
  noise in the samples less), so the controller takes the same (r1, r2) as the
  others; the first step and the step after a chart switch use a = 0, the next one
  the first-order difference. Where the next reference sample is known (a planned
  trajectory), ``acceleration_estimate="next_sample"`` takes ṙ2 as the forward
  difference (r2(k+1) − r2(k))/dt instead, the mean of ṙ2 over the hold interval
  [t_k, t_k+1] that the command acts on: exact from the first sample and without the
  backward differences' lag; the step then takes a window of two samples (current and
  next, like a preview of horizon 1), and J̇q̇ is still the backward difference. With
  ``discretization="zoh"`` the drift of the sample is also exact to second order,
  c = [−dt r2 − dt²/2 a; 0].

The controller holds the configuration (:class:`~cartesian_lq.controller.state.ServoConfig`)
and the state (:class:`~cartesian_lq.controller.state.ServoState`: R, h, the chart) and
hands both to one of two implementations of the step behind one interface, the numpy
reference (:mod:`~cartesian_lq.controller.reference_step`) and the compiled one
(:mod:`~cartesian_lq.controller.fast_step`); each returns the command, the new state
and the diagnostics.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Literal

import numpy as np

from .. import charts, redundancy
from .. import limits as limit_step
from .._checks import as_vector, choice, positive_float
from ..actuators import Actuators
from ..arm import Arm
from ..coordinates import CoordinateMap, ExtraCoordinate, TaskCoordinates
from ..errors import (
    CartesianLQDeprecationWarning,
    NoStationarySolutionError,
    ParameterError,
    ShapeError,
    WeightError,
)
from ..references import ReferenceSample, ReferenceWindow
from ..state_space import DISCRETIZATION_METHODS
from ..weights import Weights
from .diagnostics import StepDiagnostics
from .fast_step import FastStep, compile_config
from .inputs import reference_arrays, sample_inputs
from .reference_step import ReferenceStep
from .schemes import (
    Exact,
    Preview,
    RiccatiScheme,
    SchemeError,
    Warm,
    new_spelling,
    scheme_from_options,
)
from .state import ServoConfig, ServoState

RICCATI_MODES = ("warm", "exact", "preview")
FEEDFORWARD_MODES = ("paper", "moving", "accelerating")
DEFAULT_FEEDFORWARD = "accelerating"
"""The reference model when none is given, except with a :class:`Preview` (see
:func:`default_feedforward`)."""
ACCELERATION_TERMS = ("reference", "drift")
ACCELERATION_TIME = 0.02
"""How long the accelerating model expects the task acceleration to persist [s]."""
AccelerationEstimate = Literal["second_order", "first_order", "next_sample"]
"""The difference the accelerating model estimates the task acceleration by: backward over
the samples seen, or forward to the next sample (a window of two samples per step)."""
ACCELERATION_ESTIMATES: tuple[AccelerationEstimate, ...] = (
    "second_order",
    "first_order",
    "next_sample",
)
DEFAULT_ACCELERATION_ESTIMATE: AccelerationEstimate = "second_order"
COSTATE_MODES = ("passes", "stationary")
PREVIEW_TERMINALS = ("zero", "stationary")
IMPLEMENTATIONS = ("fast", "reference")
_DEPRECATED_OPTIONS = ("iterations", "horizon", "preview_terminal", "costate")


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
        iterations: deprecated, use ``Warm(iterations=...)`` (``Exact(fallback_iterations
            =...)``, ``Preview(..., terminal=Warm(iterations=...))``).
        feedforward: reference model, ``"accelerating"`` (the moving model with the
            task's acceleration), ``"moving"`` or ``"paper"`` (eq. 8-14 as printed); see
            the module docstring. Default (None): :func:`default_feedforward`, that is
            ``"accelerating"``, or ``"moving"`` with a :class:`Preview`.
        acceleration: the accelerations the ``"accelerating"`` model includes, a
            subset of ``("reference", "drift")`` (default both; one alone measures its
            share of the error). Only with ``feedforward="accelerating"``.
        acceleration_time: τ [s], > 0 (``math.inf``: constant), how long the
            accelerating model expects the task acceleration to persist; default
            :data:`ACCELERATION_TIME`. Only with ``feedforward="accelerating"``.
        acceleration_estimate: how the ``"accelerating"`` model estimates the task
            acceleration from the samples: ``"second_order"`` (default: the backward
            difference (3 x(k) − 4 x(k−1) + x(k−2)) / (2 dt), exact to O(dt²) at the
            sample) or ``"first_order"`` ((x(k) − x(k−1)) / dt, the derivative at
            k − 1/2, for noisy samples: its gain on white noise is √2 / dt against
            √26 / (2 dt) ≈ 2.5 / dt); or, where the next sample is known,
            ``"next_sample"``: ṙ2 ≈ (r2(k+1) − r2(k)) / dt, the mean over the hold
            interval, from the first sample on (J̇q̇ by the second-order backward
            difference); :meth:`step` then takes a window of the current and the next
            sample (:attr:`needs_window`, :attr:`horizon` 1). Only with
            ``feedforward="accelerating"``.
        horizon: deprecated, use ``riccati=Preview(horizon)``.
        preview_terminal: deprecated, use ``Preview(horizon, terminal=...)``.
        actuators: actuator model (eq. 2); default ideal torque sources with the
            URDF's effort limits.
        costate: deprecated, use ``Warm(costate=...)``.
        discretization: ``"euler"`` (eq. 7) or ``"zoh"`` (exact zero-order hold). With
            joint friction (the URDF's damping plus the actuators' C_a) the velocity's
            response to u is exact in both, for any friction time constant against dt
            (:func:`cartesian_lq.state_space.discretize`): the feedback (5) cancels the
            friction at the sample instant only, and the model accounts for the friction
            acting on the velocity change within the sample.
        chart_policy: when to switch between Z-Y-Z and roll-pitch-yaw.
        implementation: ``"fast"`` (default) runs the per-step linear algebra of the
            warm and preview schemes in one compiled kernel (:mod:`cartesian_lq._kernels`,
            numba); ``"reference"`` is the plain numpy implementation of
            :mod:`cartesian_lq.lq` and :mod:`cartesian_lq.state_space` that the tests
            compare the fast one against, step by step. :class:`Exact`, the first step
            of a warm scheme (the stationary start) and every step the kernel reports as
            unusual (non-finite input, exact chart singularity, S not positive definite)
            run the reference code in both. The fast path calls no BLAS, so it is
            single-threaded whatever the BLAS thread pool; for the reference and
            :class:`Exact` in a servo loop, pin BLAS to one thread with
            :func:`servo_threads`.
        limits: how the limits are kept (:mod:`cartesian_lq.limits`): ``"torque"``
            (default: the command clipped to ±u_max after the fact), ``"all"`` (the
            one-step problem solved under the torque limits, the URDF's speed limits and
            its position ranges with a braking margin; a QP only in the steps where the
            unconstrained command breaks one, :attr:`StepDiagnostics.limited` says
            which), ``"off"`` (the raw command).
        limit_barrier: width d0 [rad or m] of the soft barrier that moves the extra
            coordinates' reference away from the range limits, so that the null space
            keeps a joint off its limit before the limit binds
            (:mod:`cartesian_lq.redundancy`); 0 turns it off. Default: ``None``,
            :data:`~cartesian_lq.redundancy.RANGE_BARRIER` with ``limits="all"`` and
            extra coordinates, else off. Needs extra coordinates.
        servo_buffers: the allocation-free step for a servo loop (default False): the
            compiled step writes into two sets of buffers made at construction, used in
            turn, and :meth:`step`, :meth:`step_reference`, :attr:`state` and
            :attr:`diagnostics` return views of them instead of fresh objects. Needs the
            compiled step (``implementation="fast"`` and a scheme it compiles).

    The deprecated keywords (this release only) are read by
    :func:`~cartesian_lq.controller.schemes.scheme_from_options` with a
    ``DeprecationWarning`` that names the new spelling; one the scheme does not use
    raises :class:`SchemeError`, as does a scheme object together with any of them.

    Ownership: the command :meth:`step` returns, its :attr:`diagnostics` and
    :attr:`state` are the caller's; no later step writes into them. With
    ``servo_buffers=True`` they are the controller's, valid until the next step (a
    later step rewrites them): copy what you keep (``np.copy(command)``). A compiled
    step then makes no Python object: 0 B (tracemalloc) per step for
    :meth:`step_reference` with a :class:`~cartesian_lq.references.ReferenceSample`
    (``"pose"`` or ``"position"`` coordinates), and for :meth:`step` with float64
    arrays r1, r2 of shape (p,) (``"position"``, ``"planar"``)
    (``tests/test_servo_buffers.py``; ``benchmarks/step_allocations.py`` measures both
    modes).
    What still allocates: the first step after a reset (the stationary start, in the
    reference code), a chart switch, a chart policy other than the default, a step in
    which a limit binds (``limits="all"``: its QP), a step the reference code redoes
    (:attr:`StepDiagnostics.fallback`), reading ``saturated``, ``limited`` or the
    linear model of the diagnostics, and inputs the compiled step does not take
    directly (lists, an SE3, a (4, 4) pose, a window of samples). Without it the
    ordinary step makes about 3.9 kB a step on the Panda (mostly its output block).

    Raises:
        ParameterError: bad dt or option name, a scheme setting out of range, a
            ``limit_barrier`` that is not a number >= 0 or without extra coordinates.
        SchemeError: a Riccati option the scheme does not use, or contradictory ones.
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
        iterations: int | None = None,
        feedforward: str | None = None,
        acceleration: Sequence[str] | None = None,
        acceleration_time: float | None = None,
        acceleration_estimate: AccelerationEstimate | None = None,
        horizon: int | None = None,
        preview_terminal: str | None = None,
        actuators: Actuators | None = None,
        costate: str | None = None,
        discretization: str = "euler",
        chart_policy: charts.ChartPolicy | None = None,
        implementation: str = "fast",
        limits: str = "torque",
        limit_barrier: float | None = None,
        servo_buffers: bool = False,
    ) -> None:
        extra = tuple(extra)
        # the keywords as given, for with_options (every one of the signature's, but the
        # arm and the deprecated ones, which the typed scheme replaces)
        given = dict(locals())
        for name in ("self", "arm", *_DEPRECATED_OPTIONS):
            del given[name]
        arm.require_dynamics(actuators)  # issue 11: masses needed, M + J_a regular
        self.arm = arm
        self.dt = positive_float("dt", dt)
        self.scheme: RiccatiScheme = _scheme(
            riccati,
            iterations=iterations,
            costate=costate,
            horizon=horizon,
            preview_terminal=preview_terminal,
        )
        given["riccati"] = self.scheme
        self._options = given
        if feedforward is None:
            feedforward = default_feedforward(self.scheme)
        self.feedforward = choice("feedforward", feedforward, FEEDFORWARD_MODES)
        self.acceleration = _acceleration_terms(self.feedforward, acceleration, self.scheme)
        self.acceleration_time = _acceleration_time(self.feedforward, acceleration_time)
        self.acceleration_estimate = _acceleration_estimate(self.feedforward, acceleration_estimate)
        self.discretization = choice("discretization", discretization, DISCRETIZATION_METHODS)
        self.implementation = choice("implementation", implementation, IMPLEMENTATIONS)
        self.limits = limit_step.limit_mode(limits)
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
        self.limit_barrier = _limit_barrier(limit_barrier, self.limits, m_extra)
        self._config = ServoConfig(
            arm=arm,
            task=coordinates,
            coordinates=self.coordinates,
            dt=self.dt,
            scheme=self.scheme,
            feedforward=self.feedforward,
            acceleration=self.acceleration,
            acceleration_decay=math.exp(-self.dt / self.acceleration_time),
            acceleration_estimate=self.acceleration_estimate,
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
            limits=self.limits,
            limit_table=limit_step.limit_table(arm, self.actuators, self.dt),
            barrier=(
                redundancy.barrier_table(arm, self.limit_barrier) if self.limit_barrier else None
            ),
        )
        if not isinstance(servo_buffers, bool):
            raise ParameterError(f"servo_buffers must be True or False, got {servo_buffers!r}")
        self.servo_buffers = servo_buffers
        self._reference = ReferenceStep(self._config)
        self._fast: FastStep | None = None
        if self.implementation == "fast":
            fast = compile_config(self._config)
            if fast is not None:
                self._fast = FastStep(self._config, fast, self._reference, servo_buffers)
        if servo_buffers and self._fast is None:
            raise ParameterError(
                "servo_buffers=True needs the compiled step: implementation="
                f"{self.implementation!r} with riccati={new_spelling(self.scheme)}, "
                f"feedforward={self.feedforward!r} runs the reference step, which "
                "allocates its arrays every step"
            )
        self.reset()

    @property
    def options(self) -> dict[str, object]:
        """The constructor's keywords as this controller was given them (a copy).

        Every keyword but ``arm`` and the deprecated ones (``riccati`` holds the typed
        scheme they made); an option left to its default reads as given (e.g.
        ``feedforward=None``), so :meth:`with_options` derives it again.
        """
        return dict(self._options)

    def with_options(self, **changes: object) -> CartesianLQController:
        """A fresh controller (no warm start): this one's arm and :attr:`options`, but ``changes``.

        The options not named are carried as given (one left to its default is derived
        again from the new ones: ``feedforward=None`` with a new ``riccati=Preview(...)``
        is ``"moving"``); the new controller is validated as the constructor validates,
        so a change that contradicts a carried option raises (e.g. ``feedforward=
        "moving"`` on a controller given ``acceleration=...``: pass ``acceleration=None``
        too).

        Args:
            changes: keywords of :class:`CartesianLQController` but ``arm`` and the
                deprecated ones (the scheme's settings go in ``riccati=``).

        Raises:
            ParameterError: a name that is not such a keyword; and what the constructor
                raises.
        """
        unknown = sorted(set(changes) - set(self._options))
        if unknown:
            raise ParameterError(
                f"with_options takes {', '.join(self._options)}, got {', '.join(unknown)} "
                "(the arm stays the same; a scheme's settings go in riccati=Warm(...), "
                "Exact(...) or Preview(...))"
            )
        return CartesianLQController(self.arm, **{**self._options, **changes})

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
        self._reference.qp.reset()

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

        True for a :class:`Preview` and for ``acceleration_estimate="next_sample"``.
        """
        return self._config.window

    @property
    def compiled(self) -> bool:
        """Whether the compiled step is used (``"fast"`` and a scheme it compiles)."""
        return self._fast is not None

    # The scheme in the spelling of earlier releases (read-only; the CLI and the run
    # summaries record these). An option the scheme does not use reads as its old default.
    @property
    def riccati(self) -> str:
        """The scheme's name: ``"warm"``, ``"exact"`` or ``"preview"``."""
        return self.scheme.name

    @property
    def iterations(self) -> int:
        """Warm passes per sample (Exact: of its fallback; the plain preview: 2, unused)."""
        scheme = self.scheme
        if isinstance(scheme, Exact):
            return scheme.fallback_iterations
        warm = scheme if isinstance(scheme, Warm) else scheme.terminal_passes
        return 2 if warm is None else warm.iterations

    @property
    def costate(self) -> str:
        """How h is obtained: ``"passes"`` or ``"stationary"`` (always, for Exact)."""
        scheme = self.scheme
        if isinstance(scheme, Exact):
            return "stationary"
        warm = scheme if isinstance(scheme, Warm) else scheme.terminal_passes
        return "passes" if warm is None else warm.costate

    @property
    def horizon(self) -> int | None:
        """Future reference samples a step takes [samples], None if it takes none.

        The preview horizon N for a :class:`Preview`, 1 for
        ``acceleration_estimate="next_sample"`` (the next sample).
        """
        return self._config.samples - 1 if self._config.window else None

    @property
    def preview_terminal(self) -> str | None:
        """``"zero"`` or ``"stationary"`` for a preview, None without."""
        if not isinstance(self.scheme, Preview):
            return None
        return "zero" if self.scheme.terminal_passes is None else "stationary"

    @property
    def preview_sweep(self) -> str | None:
        """``"costate"`` or ``"riccati"`` for a preview (:class:`Preview`), None without."""
        return self.scheme.sweep if isinstance(self.scheme, Preview) else None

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
        fast, state = self._fast, self._state
        if fast is not None and (state.warm or not fast.keeps_warm_start) and fast.plain(q, v):
            parsed = fast.parse(r1, r2)
            if parsed is not None:
                # fast.plain(q, v): both are float64 vectors (no typing.cast: a call per
                # step); parsed unpacked here, not as *parsed (that makes a tuple)
                positions, rotations, velocities = parsed
                command, self._state, self._diagnostics = fast.step(
                    state,
                    q,  # type: ignore[arg-type]
                    v,  # type: ignore[arg-type]
                    positions,
                    rotations,
                    velocities,
                )
                return command
        q = as_vector("q", q, self.arm.nq)
        v = as_vector("v", v, self.arm.nv)
        arrays = reference_arrays(self._config, r1, r2)
        if fast is not None and fast.ready(state):
            command, self._state, self._diagnostics = fast.step(state, q, v, *fast.load(*arrays))
        else:
            command, self._state, self._diagnostics = self._reference.step(state, q, v, *arrays)
        return command

    def step_reference(
        self, q: object, v: object, reference: ReferenceSample | ReferenceWindow
    ) -> np.ndarray:
        """:meth:`step` with a :class:`ReferenceSample` (or, when :attr:`needs_window`, a window).

        The sample's 3-D position and velocity are reduced to the task coordinates
        (x, y for ``"planar"``); for ``"pose"`` its rotation and angular velocity are
        used (a sample without orientation raises ShapeError).
        """
        fast, state = self._fast, self._state
        if fast is not None and (state.warm or not fast.keeps_warm_start) and fast.plain(q, v):
            parsed = fast.parse_reference(reference)
            if parsed is not None:
                # fast.plain(q, v): both are float64 vectors (no typing.cast: a call per
                # step); parsed unpacked here, not as *parsed (that makes a tuple)
                positions, rotations, velocities = parsed
                command, self._state, self._diagnostics = fast.step(
                    state,
                    q,  # type: ignore[arg-type]
                    v,  # type: ignore[arg-type]
                    positions,
                    rotations,
                    velocities,
                )
                return command
        return self.step(q, v, *sample_inputs(self._config, reference))


def _scheme(
    riccati: object,
    *,
    iterations: int | None,
    costate: str | None,
    horizon: int | None,
    preview_terminal: str | None,
) -> RiccatiScheme:
    """The typed scheme from ``riccati`` and the deprecated keywords (which warn)."""
    legacy = {
        name: value
        for name, value in (
            ("iterations", iterations),
            ("costate", costate),
            ("horizon", horizon),
            ("preview_terminal", preview_terminal),
        )
        if value is not None
    }
    if isinstance(riccati, Warm | Exact | Preview):
        if legacy:
            given = ", ".join(f"{name}={value!r}" for name, value in legacy.items())
            raise SchemeError(
                f"{given} with riccati={riccati!r}: the scheme carries its settings, pass "
                "them inside it (e.g. Warm(iterations=3), Preview(50, terminal='stationary'))"
            )
        return riccati
    if not isinstance(riccati, str):
        raise ParameterError(
            f"riccati must be a Warm, Exact or Preview (or 'warm', 'exact'), got {riccati!r}"
        )
    scheme = scheme_from_options(riccati, **legacy)  # type: ignore[arg-type]
    if legacy:
        given = ", ".join(f"{name}={value!r}" for name, value in legacy.items())
        warnings.warn(
            f"CartesianLQController(riccati={riccati!r}, {given}) is deprecated and will be "
            f"removed in the next release: pass riccati={new_spelling(scheme)} "
            "(from cartesian_lq.controller import Warm, Exact, Preview)",
            CartesianLQDeprecationWarning,
            stacklevel=3,
        )
    return scheme


def default_feedforward(riccati: str | RiccatiScheme = "warm") -> str:
    """The reference model a controller gets when none is given, for its Riccati scheme.

    :data:`DEFAULT_FEEDFORWARD` (``"accelerating"``: the reference's motion and the task's
    acceleration in the model, the most accurate in ``cartesian-lq compare``), except with
    a preview (``riccati="preview"`` or a :class:`Preview`), whose window already carries
    the reference's acceleration: there ``"moving"``.

    Args:
        riccati: the scheme, as :class:`CartesianLQController` takes it.
    """
    preview = riccati == "preview" or isinstance(riccati, Preview)
    return "moving" if preview else DEFAULT_FEEDFORWARD


def _acceleration_terms(
    feedforward: str, acceleration: Sequence[str] | None, scheme: RiccatiScheme
) -> tuple[str, ...]:
    """The accelerating model's terms (empty for the other models), checked."""
    if feedforward != "accelerating":
        if acceleration is not None:
            raise ParameterError(
                f"acceleration={tuple(acceleration)!r} needs feedforward='accelerating', "
                f"got feedforward={feedforward!r}"
            )
        return ()
    if isinstance(scheme, Preview):
        raise SchemeError(
            "feedforward='accelerating' with a Preview: the window already carries the "
            "reference's acceleration; use feedforward='moving'"
        )
    if acceleration is None:
        return ACCELERATION_TERMS
    if isinstance(acceleration, str):
        raise ParameterError(
            f"acceleration must be a sequence of {ACCELERATION_TERMS}, got {acceleration!r}"
        )
    terms = tuple(acceleration)
    unknown = [term for term in terms if term not in ACCELERATION_TERMS]
    if unknown or len(set(terms)) != len(terms):
        raise ParameterError(
            f"acceleration must be distinct names of {ACCELERATION_TERMS}, got {terms!r}"
        )
    return tuple(term for term in ACCELERATION_TERMS if term in terms)


def _acceleration_time(feedforward: str, value: float | None) -> float:
    """τ of the accelerating model [s] (inf for the other models), checked."""
    if feedforward != "accelerating":
        if value is not None:
            raise ParameterError(
                f"acceleration_time={value!r} needs feedforward='accelerating', "
                f"got feedforward={feedforward!r}"
            )
        return math.inf
    if value is None:
        return ACCELERATION_TIME
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0.0:
        raise ParameterError(f"acceleration_time must be a number > 0 [s], got {value!r}")
    return float(value)


def _acceleration_estimate(feedforward: str, value: object) -> AccelerationEstimate:
    """The accelerating model's estimate (the default for the other models), checked."""
    if feedforward != "accelerating":
        if value is not None:
            raise ParameterError(
                f"acceleration_estimate={value!r} needs feedforward='accelerating', "
                f"got feedforward={feedforward!r}"
            )
        return DEFAULT_ACCELERATION_ESTIMATE
    if value is None:
        return DEFAULT_ACCELERATION_ESTIMATE
    if not isinstance(value, str) or value not in ACCELERATION_ESTIMATES:
        allowed = ", ".join(map(repr, ACCELERATION_ESTIMATES))
        raise ParameterError(f"acceleration_estimate must be one of {allowed}, got {value!r}")
    return value


def _limit_barrier(value: object, limits: str, extra_size: int) -> float:
    """The barrier width d0 [rad or m] (0: off), checked; see ``limit_barrier``."""
    if value is None:
        return redundancy.RANGE_BARRIER if limits == "all" and extra_size else 0.0
    if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0.0:
        raise ParameterError(f"limit_barrier must be a number >= 0 [rad or m], got {value!r}")
    if value == 0.0:
        return 0.0
    if not extra_size:
        raise ParameterError(
            f"limit_barrier={value!r} moves the extra coordinates' reference: the "
            "controller has no extra coordinates (extra=...)"
        )
    return float(value)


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
