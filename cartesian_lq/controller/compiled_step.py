"""The compiled implementation of one servo step (the warm and preview schemes).

Pinocchio (:class:`~cartesian_lq.controller.kinematics.KinematicTerms`: two calls that
return nothing, the results read through views of its data), then one call of the
kernel (:func:`cartesian_lq._compiled.servo.servo_step`, called through its module so
that a test can replace it in one place).

:func:`compile_config` decides once what can be decided once (the kernel's integer and
float configuration, the frames the extra coordinates need, the output block's layout)
into a frozen :class:`CompiledConfig`, or finds that the configuration cannot be compiled.
:class:`CompiledStep` holds that and its buffers (the work array and its views, Pinocchio's
data); every step the kernel reports as unusual (non-finite input, an exact chart
singularity, S not positive definite) is redone by the numpy implementation, so
that errors and fallbacks are exactly the numpy step's.

Buffer ownership: every step writes a fresh output block [u_a (nv), u (nv), error (m),
saturated flags (nv), J_A (m nv), with a stationary terminal the sweep's R (nx²), then
the new R (nx²) and h (nx)] and a fresh mass matrix. The command returned is a view of
the block, the diagnostics and the next state read them, and nothing writes into them
again: whatever a caller keeps stays as it was. With ``servo_buffers`` the step writes
instead into one of two banks made once (:mod:`~cartesian_lq.controller.servo_buffers`),
the one that does not hold the state it starts from, and returns that bank's command,
state and diagnostics: a compiled step then makes no Python object (what still does is
listed in :meth:`CompiledStep.step`). The work array (the reference samples and the
kernel's scratch), H, J and n + g are the step's own and nothing returned refers to them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from .. import charts
from .._compiled import layout, servo
from .._compiled import limits as compiled_limits
from ..errors import ParameterError
from ..references import ReferenceSample
from .diagnostics import CompiledDiagnostics, StepResult
from .inputs import Arrays, raise_non_finite
from .kinematics import KinematicTerms
from .models import Paper
from .numpy_step import NumpyStep
from .schemes import Warm
from .servo_buffers import ServoBank
from .state import ServoConfig, ServoState, carry_warm_start, select_chart

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_NDARRAY = np.ndarray
_FLOAT64 = np.dtype(np.float64)
_UNIT_STRIDE = (8,)
_REDO = servo.NON_FINITE | servo.CHART_SINGULAR | servo.NOT_POSITIVE_DEFINITE
_REDO_OR_WRONG = _REDO | servo.WRONG_SIZES
_KINDS = {
    "pose": layout.KIND_POSE,
    "position": layout.KIND_POSITION,
    "planar": layout.KIND_PLANAR,
}
_EXTRA_KINDS = {"joint": layout.EXTRA_JOINT, "relative": layout.EXTRA_RELATIVE}
_SAMPLE_BLOCKS = ("g", "r2", "r2_before", "J_A", "J_before", "valid")
"""The output blocks of the accelerating model's state: the costate's slope, then the
last two samples (r2, J_A) and their valid flags (:data:`~cartesian_lq._compiled.layout.
OUTPUT`)."""


@dataclass(frozen=True, eq=False)
class CompiledConfig:
    """What the compiled step decides once (read-only by rule).

    Attributes:
        cfg_i: the kernel's integer configuration.
        cfg_f: the kernel's float configuration (copied to the head of the work array).
        sizes: the layout's sizes ``(1, *layout.SIZES)`` of this configuration.
        extra_frames: frames whose placements and Jacobians the extra coordinates need.
        samples: reference samples per step (1, or N + 1 for preview).
        keeps_warm_start: whether R, h are carried from step to step (warm, terminal,
            the costate-only preview).
        terminal: the Riccati sweep from the stationary terminal cost.
        passes: Riccati passes of a step (the diagnostics').
        block_size: floats of a step's output block.
        at: where the new R starts in the block (then h).
        r_used_at: where the R the control used starts in the block.
        plain_policy: the default chart policy (selected in the kernel).
    """

    cfg_i: np.ndarray
    cfg_f: np.ndarray
    sizes: tuple[int, ...]
    extra_frames: tuple[int, ...]
    samples: int
    keeps_warm_start: bool
    terminal: bool
    passes: int
    block_size: int
    at: int
    r_used_at: int
    plain_policy: bool


def compile_config(config: ServoConfig) -> CompiledConfig | None:
    """The kernel's configuration for ``config``, or None if it cannot be compiled.

    Not compiled: the exact scheme, the ``"accelerating"`` reference model with the
    stationary costate, a user-defined extra coordinate, and the stationary terminal
    cost with the stationary costate (all run the numpy step).

    Args:
        config: the controller's configuration.

    Raises:
        ParameterError: a task kind the kernel does not know (never compiled as another).
    """
    K = layout
    scheme, arm, cmap = config.scheme, config.arm, config.coordinates
    if config.exact:
        return None
    preview = config.preview
    warm = config.warm
    accelerating = config.accelerating
    if accelerating and (preview or warm is None or warm.costate == "stationary"):
        return None  # the accelerating model compiles for Warm(costate="passes") only
    costate_only = preview and scheme.costate_only  # type: ignore[union-attr]
    if preview and warm is not None and warm.costate == "stationary":
        return None  # the stationary costate of the terminal sample: numpy step only
    terminal = preview and warm is not None and not costate_only  # the Riccati sweep's
    rows = cmap.extra_rows()
    if rows is None:  # a user-defined extra coordinate: only the numpy step evaluates it
        return None
    kind = config.task.kind
    if kind not in _KINDS:
        raise ParameterError(
            f"the compiled step knows the task kinds {', '.join(_KINDS)}, got {kind!r}"
        )
    m, p, nv = config.m, config.p, arm.nv
    cfg_i = np.zeros(K.I_EXTRA + 4 * (m - p), dtype=np.int64)
    cfg_i[K.I_M], cfg_i[K.I_P], cfg_i[K.I_NV] = m, p, nv
    cfg_i[K.I_KIND] = _KINDS[kind]
    for i, component in enumerate(cmap.components[:3]):
        cfg_i[K.I_COMPONENTS + i] = component
    cfg_i[K.I_ZOH] = config.discretization == "zoh"
    cfg_i[K.I_MOVING] = not isinstance(config.model, Paper)
    if accelerating:
        terms = config.acceleration_terms
        second_order = config.acceleration_estimate != "first_order"
        cfg_i[K.I_ACCELERATION] = (
            1
            + 2 * ("reference" in terms)
            + 4 * ("drift" in terms)
            + 8 * second_order
            + 16 * config.next_sample
        )
    cfg_i[K.I_STATIONARY] = isinstance(scheme, Warm) and scheme.costate == "stationary"
    cfg_i[K.I_ITERATIONS] = warm.iterations if warm is not None else 2
    cfg_i[K.I_PREVIEW] = preview
    cfg_i[K.I_TERMINAL] = terminal
    cfg_i[K.I_SWEEP_COSTATE] = costate_only
    cfg_i[K.I_FRICTION] = config.has_friction
    cfg_i[K.I_BARRIER] = config.barrier is not None
    frames: list[int] = []

    def slot(frame_id: int) -> int:
        if frame_id == config.frame_id:
            return -1
        if frame_id not in frames:
            frames.append(frame_id)
        return frames.index(frame_id)

    for r, (extra_kind, a, b, axis) in enumerate(rows):
        if extra_kind == "relative":
            a, b = slot(a), slot(b)
        cfg_i[K.I_EXTRA + 4 * r : K.I_EXTRA + 4 * r + 4] = (_EXTRA_KINDS[extra_kind], a, b, axis)
    actuators, policy = config.actuators, config.chart_policy
    base = arm.base_in_world
    rotation_world_to_base = base.rotation.T
    cfg_i[K.I_PREFERRED] = 0 if policy.preferred == "zyz" else 1
    samples = config.samples
    cfg_i[K.I_FRAMES] = len(frames)
    cfg_i[K.I_SAMPLES] = samples
    cfg_i.flags.writeable = False
    sizes = layout.sizes_of(cfg_i)
    cfg_f = np.zeros(layout.total(layout.FLOATS, sizes))
    values = {
        "dt": config.dt,
        "x1_weight": config.x1_weight,
        "Q22": config.Q22,
        "W": config.W,
        "P": np.diag(config.P),
        "gain": actuators.gain,
        "friction": config.friction,
        "limit": actuators.command_limit if config.limits != "off" else np.inf,
        "rotor": actuators.rotor_inertia,
        "extra_reference": cmap.extra_reference,
        "rotation_world_to_base": rotation_world_to_base,
        "base_translation": base.translation,
        "chart_row": (0.0, 0.0, 1.0) if _base_is_world(arm) else rotation_world_to_base[2],
        "chart_policy": (policy.switch_below, policy.return_above),
        "decay": config.acceleration_decay,
        "barrier": config.barrier if config.barrier is not None else 0.0,
    }
    for name, view in layout.views(cfg_f, layout.FLOATS, sizes).items():
        view[...] = values[name]
    cfg_f.flags.writeable = False
    output = layout.blocks(layout.OUTPUT, sizes)
    keeps_warm_start = terminal or costate_only or not preview
    horizon = samples - 1 if preview else 0
    return CompiledConfig(
        cfg_i=cfg_i,
        cfg_f=cfg_f,
        sizes=sizes,
        extra_frames=tuple(frames),
        samples=samples,
        keeps_warm_start=keeps_warm_start,
        terminal=terminal,
        passes=horizon + (warm.iterations if keeps_warm_start else 0),  # type: ignore[union-attr]
        block_size=layout.total(layout.OUTPUT, sizes),
        at=output["R"][0],
        r_used_at=output["R_sweep" if terminal else "R"][0],
        plain_policy=type(policy) is charts.ChartPolicy,
    )


def _base_is_world(arm) -> bool:
    return bool(arm.base_in_world.isIdentity(1e-14))


class CompiledStep:
    """The compiled step of one controller: its frozen configuration and its buffers.

    Args:
        config: the controller's configuration.
        compiled: :func:`compile_config` of it.
        numpy_step: the numpy implementation that redoes the unusual steps.
        servo_buffers: write every step into two banks of buffers made once, in turn
            (the step returns views of them), instead of fresh arrays.
    """

    __slots__ = (
        "B_rows",
        "C",
        "H_extra",
        "J_extra",
        "M_shape",
        "at",
        "banks",
        "base_is_world",
        "block_size",
        "build_model",
        "cfg_i",
        "chart_fixed",
        "compiled_config",
        "config",
        "data",
        "extra_frames",
        "frame",
        "keeps_warm_start",
        "kinematics",
        "limit_all",
        "limit_window",
        "minus_x",
        "model",
        "numpy_step",
        "nx",
        "p",
        "pose",
        "position",
        "q_shape",
        "rotation",
        "rotation_world_to_base",
        "row_scale",
        "sample_heads",
        "sample_views",
        "samples",
        "saturated_at",
        "sizes",
        "slope_blocks",
        "slope_state",
        "v_shape",
        "velocity",
        "window",
        "ws",
    )

    def __init__(
        self,
        config: ServoConfig,
        compiled: CompiledConfig,
        numpy_step: NumpyStep,
        servo_buffers: bool = False,
    ) -> None:
        arm = config.arm
        self.config, self.compiled_config, self.numpy_step = config, compiled, numpy_step
        m, p, nv = config.m, config.p, arm.nv
        self.pose = config.task.has_orientation
        self.p, self.nx = p, m + nv
        self.window, self.samples = config.window, compiled.samples
        self.cfg_i = compiled.cfg_i
        self.extra_frames = compiled.extra_frames
        self.keeps_warm_start = compiled.keeps_warm_start
        self.block_size, self.at = compiled.block_size, compiled.at
        self.slope_blocks: tuple[tuple[int, int, tuple[int, ...]], ...] | None = None
        self.slope_state: tuple[int, int, tuple[int, ...]] = (0, 0, ())
        blocks = layout.blocks(layout.OUTPUT, compiled.sizes)
        start, (count,) = blocks["saturated"]
        self.saturated_at = (start, start + count)  # the clipped flags in the output block
        if config.accelerating:  # g, the samples, valid of the block
            self.slope_blocks = tuple(
                (start, start + math.prod(shape), shape)
                for start, shape in (blocks[name] for name in _SAMPLE_BLOCKS)
            )
            # what the next state reads: g (start, stop) and the samples' offsets in
            # the block (ServoState's history: r2, r2 before, J_A, J before, valid, p, nv)
            g = blocks["g"][0]
            offsets = tuple(blocks[name][0] for name in _SAMPLE_BLOCKS[1:])
            self.slope_state = (g, g + self.nx, (*offsets, p, nv))
        self.sizes = (m, nv, compiled.passes)
        self.build_model = self._linear_model  # bound once (the diagnostics' builder)
        self.chart_fixed = 0 if compiled.plain_policy else servo.CHART_FIXED
        self.q_shape, self.v_shape = (arm.nq,), (nv,)
        self.model, self.frame = arm.model, config.frame_id
        self.data = arm.create_data()
        self.base_is_world = _base_is_world(arm)
        self.rotation_world_to_base = arm.base_in_world.rotation.T.copy()
        # One work array (layout.PACKED): configuration, extra frames, reference samples,
        # scratch; the views below are made once and written in place every step.
        self.ws = np.zeros(layout.total(layout.PACKED, compiled.sizes))
        packed = layout.views(self.ws, layout.PACKED, compiled.sizes)
        packed["cfg_f"][:] = compiled.cfg_f
        self.H_extra = packed["H_extra"]
        self.J_extra = packed["J_extra"]
        self.position = packed["ref_position"]
        self.rotation = packed["ref_rotation"]
        self.velocity = packed["ref_velocity"]
        # what the limits read after the kernel: C (S' = C Cᵀ), the rows of B⁻¹ (M_a, or
        # N under friction) and g = −u' (the control's last vector), rows of WV
        rows = layout.blocks(layout.ROWS_V, compiled.sizes)
        WV = packed["WV"]

        def row_block(name: str) -> np.ndarray:
            start, (count,) = rows[name]
            return WV[start] if count == 1 else WV[start : start + count]

        self.C = row_block("C")
        self.B_rows = row_block("N" if config.has_friction else "Ma")
        self.row_scale = 1.0 if config.has_friction else config.dt
        self.minus_x = row_block("g")
        self.limit_all = config.limits == "all"
        self.limit_window = np.empty((2, nv))
        # sample 0's views: linear and angular velocity, rotation, position
        self.sample_views = (
            self.velocity[0, :3],
            self.velocity[0, 3:],
            self.rotation[0],
            self.position[0],
        )
        self.sample_heads = (self.position[0], self.velocity[0])  # (p,) each
        for slot in range(len(compiled.extra_frames)):
            self.H_extra[slot, 3] = (0.0, 0.0, 0.0, 1.0)  # frame_terms writes the top rows
        self.kinematics = KinematicTerms(
            self.model,
            self.data,
            self.frame,
            tuple(
                (frame, self.H_extra[slot], self.J_extra[slot])
                for slot, frame in enumerate(compiled.extra_frames)
            ),
        )
        self.M_shape = (nv, nv)
        # with servo_buffers, the two banks as (written, other) pairs: ((0, 1), (1, 0))
        self.banks: tuple[tuple[ServoBank, ServoBank], tuple[ServoBank, ServoBank]] | None
        self.banks = None
        if servo_buffers:
            slope_state = self.slope_state if self.slope_blocks is not None else None
            first, second = (
                ServoBank(self.block_size, nv, self.at, self.nx, slope_state, self.sizes,
                          self.build_model, self.saturated_at)
                for _ in range(2)
            )  # fmt: skip
            self.banks = ((first, second), (second, first))

    # ---------------------------------------------------------------- inputs
    def ready(self, state: ServoState) -> bool:
        """Whether the kernel can take this state (warm schemes need a warm start).

        Args:
            state: the state the step would start from.
        """
        return state.warm or not self.keeps_warm_start

    def plain(self, q: object, v: object) -> bool:
        """Whether q and v are contiguous float64 vectors of the arm's sizes.

        The dtype is compared by identity first (numpy's own float64 instance, the
        common case, costs nothing) and by equality after: an unpickled array carries an
        equal dtype that is another object.

        Args:
            q: the measured joint positions as given, expected shape (nq,) [rad].
            v: the measured joint velocities as given, expected shape (nv,) [rad/s].
        """
        return (
            type(q) is _NDARRAY
            and type(v) is _NDARRAY
            and (q.dtype is _FLOAT64 or q.dtype == _FLOAT64)
            and (v.dtype is _FLOAT64 or v.dtype == _FLOAT64)
            and q.shape == self.q_shape
            and v.shape == self.v_shape
            and q.strides == _UNIT_STRIDE
            and v.strides == _UNIT_STRIDE
        )

    def load(
        self, positions: np.ndarray, rotations: np.ndarray | None, velocities: np.ndarray
    ) -> Arrays:
        """Copy validated reference arrays (K = samples rows) into the work array's views.

        Args:
            positions: the reference positions, shape (K, p_lin) [m].
            rotations: the reference rotations in the base frame, shape (K, 3, 3), or
                None without orientation.
            velocities: the reference task velocities r2, shape (K, p) [m/s, rad/s].
        """
        self.position[:] = positions
        self.velocity[:] = velocities
        if rotations is None:
            return self.position, None, self.velocity
        self.rotation[:] = rotations
        return self.position, self.rotation, self.velocity

    def parse(self, r1: object, r2: object) -> Arrays | None:
        """(positions, rotations, velocities) for the common input types, else None.

        Values are not checked here: the kernel reports non-finite input, and the
        reference parsing then raises its error.

        Args:
            r1: the position reference as :meth:`CartesianLQController.step` takes it:
                shape (p,) [m], or for ``"pose"`` a ``pinocchio.SE3`` or a (4, 4)
                float64 matrix; with a window, shape (K, p) or (K, 4, 4).
            r2: the task velocity reference, float64 of shape (p,), or (K, p) with a
                window [m/s, rad/s].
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
                pose: Any = r1
                self.position[0] = pose.translation
                self.rotation[0] = pose.rotation
            elif type(r1) is np.ndarray and r1.shape == (4, 4) and r1.dtype == np.float64:
                self.position[0] = r1[:3, 3]
                self.rotation[0] = r1[:3, :3]
            else:
                return None
            self.velocity[0] = r2
            return self.position, self.rotation, self.velocity
        if type(r1) is not np.ndarray or r1.shape != (self.p,) or r1.dtype != np.float64:
            return None
        position, velocity = self.sample_heads  # ([...] =: no view made per step)
        position[...] = r1
        velocity[...] = r2
        return self.position, None, self.velocity

    def parse_reference(self, reference: object) -> Arrays | None:
        """(positions, rotations, velocities) from a reference sample or window, or None.

        Args:
            reference: a :class:`ReferenceSample` (without a window) or a
                :class:`ReferenceWindow` of at least K samples (with one).
        """
        p = self.p
        if isinstance(reference, ReferenceSample):
            if self.window:
                return None
            if self.pose:
                rotation, omega = reference.rotation, reference.angular_velocity
                if rotation is None or omega is None:
                    return None
                lin, ang, rot, pos = self.sample_views  # ([...] =: no view made per step)
                pos[...] = reference.position
                rot[...] = rotation
                lin[...] = reference.velocity
                ang[...] = omega
                return self.position, self.rotation, self.velocity
            position, velocity = self.sample_heads
            if p == 3:  # ("position": the whole sample, no slice made)
                position[...] = reference.position
                velocity[...] = reference.velocity
            else:
                position[...] = reference.position[:p]
                velocity[...] = reference.velocity[:p]
            return self.position, None, self.velocity
        if not self.window:
            return None
        count = self.samples
        positions = reference.positions  # type: ignore[attr-defined]
        if positions.shape[0] < count:
            return None
        if self.pose:
            rotations = reference.rotations  # type: ignore[attr-defined]
            omegas = reference.angular_velocities  # type: ignore[attr-defined]
            if rotations is None or omegas is None:
                return None
            self.position[:] = positions[:count]
            self.rotation[:] = rotations[:count]
            self.velocity[:, :3] = reference.velocities[:count]  # type: ignore[attr-defined]
            self.velocity[:, 3:] = omegas[:count]
            return self.position, self.rotation, self.velocity
        self.position[:] = positions[:count, :p]
        self.velocity[:] = reference.velocities[:count, :p]  # type: ignore[attr-defined]
        return self.position, None, self.velocity

    # ------------------------------------------------------------------ step
    def step(
        self,
        state: ServoState,
        q: np.ndarray,
        v: np.ndarray,
        positions: np.ndarray,
        rotations: np.ndarray | None,
        velocities: np.ndarray,
    ) -> StepResult:
        """One step through the kernel (:meth:`ready` holds for ``state``).

        The reference samples are already in the work array's views (:meth:`parse`,
        :meth:`parse_reference`, :meth:`load`); ``positions`` etc. are those views.

        Args:
            state: the state the step starts from (never written).
            q: the measured joint positions, shape (nq,) [rad].
            v: the measured joint velocities q̇, shape (nv,) [rad/s].
            positions: the reference positions, shape (K, p_lin) [m] (the work array's
                view).
            rotations: the reference rotations, shape (K, 3, 3) (the work array's
                view), or None without orientation.
            velocities: the reference task velocities r2, shape (K, p) [m/s, rad/s] (the
                work array's view).

        With ``servo_buffers`` a compiled step makes no Python object, except where it
        does something unusual: a chart switch (the warm start carried into the new
        chart), a chart policy other than the default (its rotation), a step in which a
        limit binds (``limits="all"``: the QP and its flags), a step the reference
        redoes, and the first step of a warm scheme (the reference's stationary start).

        Returns:
            (u_a, shape (nv,), the state after the step, its diagnostics): the
            caller's, never written again; with ``servo_buffers``, a bank's, rewritten
            by the step after the next one.
        """
        banks = self.banks
        bank, spare = None, None
        if banks is None:
            M = np.empty(self.M_shape)
            block = np.empty(self.block_size)
        else:  # write the bank that does not hold the state the step starts from
            bank, other = banks[1] if state.block is banks[0][0].block else banks[0]
            M, block, spare = bank.M, bank.block, other.block
        kinematics = self.kinematics
        kinematics.update(q, v, M)
        H, J_frame, nle = kinematics.H, kinematics.J, kinematics.nle
        # the default chart policy runs in the kernel (status CHART_SWITCH), others here
        switched = False
        if self.chart_fixed and self.pose and math.isfinite(H[2, 0]) and math.isfinite(H[2, 2]):
            state, switched = select_chart(self.config, state, self._base_rotation(H))
        prev = state.block
        if prev is None:  # a state from the reference (or none: the plain preview)
            prev = self._packed(state, block, spare)
        chart = (0 if state.chart == "zyz" else 1) + self.chart_fixed
        status = servo.servo_step(H, J_frame, q, v, M, nle, prev, block, chart, self.cfg_i, self.ws)
        if status and status & servo.CHART_SWITCH:  # call again in the other chart, fixed
            new = "rpy" if state.chart == "zyz" else "zyz"
            state = carry_warm_start(self.config, state, self._base_rotation(H), new)
            switched = True
            prev = self._packed(state, block, spare)
            chart = (0 if new == "zyz" else 1) + servo.CHART_FIXED
            status = servo.servo_step(
                H, J_frame, q, v, M, nle, prev, block, chart, self.cfg_i, self.ws
            )
        if status and status & _REDO_OR_WRONG:  # (status 0: nothing unusual, no test)
            if status & servo.WRONG_SIZES:
                raise RuntimeError(
                    "cartesian_lq internal error: the compiled step's buffers do not fit"
                )
            if status & servo.NON_FINITE:
                raise_non_finite(self.config, q, v, positions, rotations, velocities)
            command, new_state, diagnostics = self.numpy_step.step(
                state, q, v, positions, rotations, velocities
            )
            if switched:
                diagnostics.chart_switched = True
            return command, new_state, diagnostics
        if bank is not None:
            if self.keeps_warm_start:
                state = bank.state_after(state.chart)  # R, h, slope: views of its block
        elif self.slope_blocks is not None:
            state = self._accelerating_state(state.chart, block)
        elif self.keeps_warm_start:
            state = ServoState.of_block(state.chart, block, self.at, self.nx)
        limited, limit_fallback = None, None
        if self.limit_all:
            if bank is None:
                start, stop = self.saturated_at
                flags = block[start:stop]
            else:
                flags = bank.flags
            if not compiled_limits.admissible(
                q,
                v,
                M,
                nle,
                self.minus_x,
                -1.0,
                flags,
                self.config.limit_table,
                self.limit_window,
            ):
                limited, limit_fallback = self._constrain(q, v, nle, block)
        if bank is None:
            diagnostics = CompiledDiagnostics(
                self.sizes, state.chart, block, (self.build_model, M, block), limited
            )
            command = block[: self.sizes[1]]
        else:
            diagnostics = bank.diagnostics.refill(state.chart, limited)
            command = bank.command
        if switched:
            diagnostics.chart_switched = True
        if status and status & servo.COSTATE_SINGULAR:
            diagnostics.fallback = "singular: costate from passes"
        if limit_fallback is not None:
            before = diagnostics.fallback
            joined = limit_fallback if before is None else f"{before}; {limit_fallback}"
            diagnostics.fallback = joined
        return command, state, diagnostics

    # ------------------------------------------------------------- internals
    def _constrain(
        self, q: np.ndarray, v: np.ndarray, nle: np.ndarray, block: np.ndarray
    ) -> tuple[np.ndarray, str | None]:
        """The constrained command into ``block`` (u_a, u, flags): (limited, fallback).

        The QP from what the kernel left (:func:`~cartesian_lq._compiled.limits.
        qp_terms`: S' = C Cᵀ, Γ₂⁻¹ from M_a or N, x* = −g).
        """
        config = self.config
        qp = self.numpy_step.qp
        compiled_limits.qp_terms(
            self.C,
            self.B_rows,
            self.row_scale,
            self.minus_x,
            nle,
            v,
            config.limit_table,
            self.limit_window,
            qp.buffer,
        )
        fallback = qp.solve(v, self.limit_window, config.limit_table)
        out = qp.out
        nv = v.shape[0]
        block[:nv] = out[0]
        block[nv : 2 * nv] = out[1]
        start, stop = self.saturated_at
        block[start:stop] = out[2]
        return out[3].astype(np.uint8), fallback

    def _packed(self, state: ServoState, block: np.ndarray, spare: np.ndarray | None) -> np.ndarray:
        """A block holding the state's R, h where the kernel reads them (``block`` if none).

        ``spare``: the other bank's block, written instead of a new one (``servo_buffers``).
        """
        if not state.warm:
            return block  # the plain preview starts from R(N) = 0 and reads no R
        if state.block is not None:
            return state.block
        nx, at = self.nx, self.at
        prev = np.empty(self.block_size) if spare is None else spare
        prev[at : at + nx * nx] = np.asarray(state.R).ravel()
        prev[at + nx * nx : at + nx * nx + nx] = state.h
        if self.slope_blocks is not None:
            g, r2_view, r2_before, J_view, J_before, valid = self._slope_views(prev)
            g[:] = 0.0 if state.slope is None else state.slope
            valid[:] = 0.0
            if state.previous is not None:
                r2, J = state.previous
                r2_view[:] = r2
                J_view[: self.p] = J
                valid[0] = 1.0 + (0 if state.chart == "zyz" else 1)
                if state.before is not None:
                    r2_before[:], J_before[:] = state.before
                    valid[1] = valid[0]
        return prev

    def _slope_views(self, block: np.ndarray) -> list[np.ndarray]:
        """The accelerating model's views of an output block (:data:`_SAMPLE_BLOCKS`)."""
        blocks = self.slope_blocks
        assert blocks is not None, "an accelerating configuration"
        return [block[start:stop].reshape(shape) for start, stop, shape in blocks]

    def _accelerating_state(self, chart: str, block: np.ndarray) -> ServoState:
        """The state after a compiled step of the accelerating model (of ``block``).

        One view (g); the samples are read from the block only if the state's
        ``previous`` is (``history``): the accelerating model is the default, so this
        runs every step.
        """
        g, g_end, history = self.slope_state
        return ServoState.of_block(chart, block, self.at, self.nx, block[g:g_end], history)

    def _base_rotation(self, H: np.ndarray) -> np.ndarray:
        """The tracked frame's rotation in the base frame, (3, 3)."""
        if self.base_is_world:
            return np.array(H[:3, :3])
        return self.rotation_world_to_base @ H[:3, :3]

    def _linear_model(self, J: np.ndarray, M: np.ndarray, block: np.ndarray):
        """(Φ, Γ, Qbar, P, R) of a compiled step from its block (for the diagnostics)."""
        nx, start = self.nx, self.compiled_config.r_used_at
        R = block[start : start + nx * nx].reshape(nx, nx)
        return self.numpy_step.linear_model(J, M, R)
