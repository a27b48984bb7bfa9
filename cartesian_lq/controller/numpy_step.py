"""The plain numpy implementation of one servo step: the oracle of the compiled one.

It runs with ``implementation="numpy"``, for the exact scheme, and for every step the
kernel hands back.

One step, in :meth:`NumpyStep.step`: Pinocchio's kinematics and dynamics at (q, q̇),
the chart (:func:`~cartesian_lq.controller.state.select_chart`), z = [Δx1A; q̇], Φ, Γ
(:func:`cartesian_lq.state_space.discretize`), Qbar, s, c, R and h by the scheme
(:mod:`cartesian_lq.lq`), then u (eq. 11) and u_a (eq. 5), saturated.

It never raises on valid input: a linear-algebra failure of the scheme (warm passes
whose S is not positive definite, an exact solve with no stabilising solution, a costate
system that is singular) falls back to what is still defined, down to u = 0 (the
feedback linearisation alone), and :attr:`StepDiagnostics.fallback` says which.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import scipy.linalg

from .. import charts, limits, lq, redundancy
from ..errors import NoStationarySolutionError, ParameterError
from ..state_space import discretize
from .diagnostics import LinearModel, StepDiagnostics, StepResult
from .models import Paper
from .schemes import Preview, Warm
from .state import ServoConfig, ServoState, select_chart

_START_DISCOUNT = 1.0 - 1e-3
"""Discount γ of the one-off start solution when the first step is at a singularity."""

_LinAlgError = np.linalg.LinAlgError  # scipy.linalg.LinAlgError is the same class


class NumpyStep:
    """The numpy step for one controller's configuration.

    Args:
        config: the controller's configuration.
    """

    def __init__(self, config: ServoConfig) -> None:
        self.config = config
        self._data = config.arm.create_data()
        self.qp = limits.LimitQP(config.arm.nv)
        self._window = np.empty((2, config.arm.nv))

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
        """One step from validated arrays (:func:`.inputs.reference_arrays`).

        Args:
            state: the state before the step.
            q: configuration, shape (nq,) [rad].
            v: joint velocity, shape (nv,) [rad/s].
            positions: reference positions, shape (K, p_lin) [m].
            rotations: reference rotations, shape (K, 3, 3), or None without orientation.
            velocities: reference velocities, shape (K, p) [m/s, rad/s].

        Returns:
            (u_a, shape (nv,), the state after the step, its diagnostics).
        """
        config = self.config
        arm, dt = config.arm, config.dt
        model, data = arm.model, self._data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        switched = False
        if config.task.has_orientation:
            rotation = arm.placement_from_data(data, config.frame_id).rotation
            state, switched = select_chart(config, state, rotation)
        chart = state.chart
        values = config.coordinates.evaluate(data, q, chart)
        r1_task, r2_task, fallback = _reference_in_chart(chart, positions, rotations, velocities)
        error = values.x1 - np.concatenate((r1_task, config.coordinates.extra_reference))
        if config.barrier is not None:  # the extra reference moved off the range limits
            error[config.p :] -= redundancy.extra_reference_shift(
                q, values.jacobian, config.p, config.barrier
            )
        if config.angle_rows.size:
            error[config.angle_rows] = charts.wrap_angle(error[config.angle_rows])
        z = np.concatenate((error, v))
        nle = pin.nonLinearEffects(model, data, q, v)
        u_a0 = (nle + config.friction * v) / config.gain  # eq. (5) with u = 0
        m, p, nv = config.m, config.p, arm.nv
        try:
            Phi, Gamma = self._model(q, values.jacobian)
        except _LinAlgError as failure:  # M + J_a not positive definite: no model
            return self._uncorrected(state, chart, switched, error, u_a0, fallback, failure)
        Qbar = _qbar(config, values.jacobian)
        J_task = values.jacobian[:p]
        s_all = np.zeros((r2_task.shape[0], config.nx))
        s_all[:, m:] = -(r2_task * config.Q22) @ J_task  # eq. (14): −[0; JᵀQ22 r2]
        c_all = None
        if not isinstance(config.model, Paper):
            c_all = np.zeros_like(s_all)
            c_all[:, :p] = -dt * r2_task
        slope = None
        if config.accelerating:
            r2_next = r2_task[1] if config.next_sample else None
            a = _task_acceleration(config, state, switched, r2_task[0], J_task, v, r2_next)
            slope = _slope_terms(config, a, J_task)
            if config.discretization == "zoh":  # the sample's drift to second order
                c_all[0, :p] -= (0.5 * dt * dt) * a  # type: ignore[index]
        P = config.P
        R, h, passes, new_state, scheme_fallback = self._riccati(
            state, Phi, Gamma, Qbar, s_all, c_all, slope
        )
        if slope is not None:  # this sample, and the last one if it is of this chart
            new_state.previous = (r2_task[0].copy(), J_task.copy())
            last = None if switched else state.previous
            new_state.before = None if last is None else (last[0].copy(), last[1].copy())
        fallback = _join(fallback, scheme_fallback)
        c0 = None if c_all is None else c_all[0]
        try:
            u = lq.control(z, R, h, Phi, Gamma, P, c0, validate=False)  # eq. (11)
        except _LinAlgError as failure:  # S = P + ΓᵀRΓ not positive definite
            u = np.zeros(nv)
            fallback = _join(fallback, f"control failed ({failure}): u = 0")
        command, saturated, limited, u, limit_fallback = self._limit(q, v, nle, u_a0, u, Gamma, R)
        fallback = _join(fallback, limit_fallback)
        diagnostics = StepDiagnostics(
            passes=passes,
            saturated=saturated,
            chart=chart,
            chart_switched=switched,
            fallback=fallback,
            error=error,
            correction=u,
            limited=limited,
            _model=(Phi, Gamma, Qbar, P, R),
        )
        return command, new_state, diagnostics

    def _limit(
        self,
        q: np.ndarray,
        v: np.ndarray,
        nle: np.ndarray,
        u_a0: np.ndarray,
        u: np.ndarray,
        Gamma: np.ndarray,
        R: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, str | None]:
        """The command under the controller's limits: (u_a, saturated, limited, u, fallback).

        ``"all"``: where the unconstrained u keeps every limit it is kept (the solution
        of the constrained problem), else the QP of :mod:`cartesian_lq.limits` in the
        velocity change x = Γ₂ u with S' = Γ₂⁻ᵀ (P + ΓᵀRΓ) Γ₂⁻¹.
        """
        config = self.config
        actuators = config.actuators
        if config.limits == "off":
            zeros = np.zeros(u.shape[0], dtype=bool)
            return u_a0 + u, zeros, zeros.astype(np.uint8), u, None
        command, saturated = actuators.saturate(u_a0 + u)
        if config.limits == "torque":
            return command, saturated, saturated.astype(np.uint8), u, None
        m = config.m
        Gamma_v = Gamma[m:]
        x_star = Gamma_v @ u
        M = pin.crba(config.arm.model, self._data, q)
        window = self._window
        limits.velocity_window.py_func(q, v, M, nle, config.limit_table, window)
        v_next = v + x_star
        if not saturated.any() and np.all((window[0] <= v_next) & (v_next <= window[1])):
            return command, saturated, saturated.astype(np.uint8), u, None
        qp = self.qp
        try:
            B_inv = np.linalg.inv(Gamma_v)
        except _LinAlgError:
            return (
                command,
                saturated,
                saturated.astype(np.uint8),
                u,
                ("limit QP skipped (Γ's velocity block singular): the command clipped"),
            )
        S = B_inv.T @ (config.P + Gamma.T @ R @ Gamma) @ B_inv
        qp.S[:] = 0.5 * (S + S.T)
        qp.B_inv[:] = B_inv
        qp.x_star[:] = x_star
        qp.f[:] = -(qp.S @ x_star)
        limits.qp_bounds(nle, v, config.limit_table, window, qp.buffer)
        fallback = qp.solve(v, window, config.limit_table)
        out = qp.out
        return out[0].copy(), out[2] != 0.0, out[3].astype(np.uint8), out[1].copy(), fallback

    def linear_model(self, J: np.ndarray, M: np.ndarray, R: np.ndarray) -> LinearModel:
        """(Φ, Γ, Qbar, P, R) from J_A (m, nv) and the mass matrix M (nv, nv) (diagnostics).

        Args:
            J: the coordinates' Jacobian J_A of the step, shape (m, nv).
            M: the arm's mass matrix M(q) of the step, shape (nv, nv) [kg m^2] (its
                upper triangle is read; the rotor inertia J_a is added here).
            R: the Riccati matrix the step's control used, shape (nx, nx) (returned as
                is).
        """
        config = self.config
        Minv_Ba, Minv_friction = _inverse_terms(config, M)
        Phi, Gamma = discretize(
            J,
            Minv_Ba,
            config.dt,
            config.discretization,
            Minv_friction=Minv_friction,
            validate=False,
        )
        return Phi, Gamma, _qbar(config, J), config.P, R

    # ------------------------------------------------------------- internals
    def _model(self, q: np.ndarray, J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Φ, Γ (eq. 7): (M + J_a)⁻¹ B_a without inverting a Jacobian."""
        config, model, data = self.config, self.config.arm.model, self._data
        Minv_friction = None
        if config.ideal_inertia:
            Minv = pin.computeMinverse(model, data, q)
            Minv = np.triu(Minv) + np.triu(Minv, 1).T
            Minv_Ba = Minv * config.gain
            if config.has_friction:
                Minv_friction = Minv * config.friction
        else:
            Minv_Ba, Minv_friction = _inverse_terms(config, pin.crba(model, data, q))
        return discretize(
            J,
            Minv_Ba,
            config.dt,
            config.discretization,
            Minv_friction=Minv_friction,
            validate=False,
        )

    def _riccati(
        self,
        state: ServoState,
        Phi: np.ndarray,
        Gamma: np.ndarray,
        Qbar: np.ndarray,
        s_all: np.ndarray,
        c_all: np.ndarray | None,
        slope: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> tuple[np.ndarray, np.ndarray, int, ServoState, str | None]:
        """(R, h) for the control, passes, the state after the step, the fallback reason.

        ``slope`` = (ds, dc), the growth per sample of s and c (the accelerating model).
        """
        config, P = self.config, self.config.P
        scheme = config.scheme
        if isinstance(scheme, Preview):
            terminal, passes, fallback, new_state = None, 0, None, state
            if scheme.terminal_passes is not None:
                c_last = None if c_all is None else c_all[-1]
                R_T, h_T, _g, passes, fallback = self._stationary(
                    state, scheme.terminal_passes, Phi, Gamma, Qbar, s_all[-1], c_last
                )
                new_state = ServoState(state.chart, R_T, h_T)
                terminal = (R_T, h_T)
            if scheme.costate_only:
                assert terminal is not None, "the costate sweep has a stationary terminal"
                h, failed = _costate_sweep(terminal, Phi, Gamma, P, s_all, c_all)
                return R_T, h, passes + scheme.horizon, new_state, _join(fallback, failed)
            try:
                R, h = lq.preview_sweep(
                    Phi, Gamma, Qbar, P, s_all, c_all, terminal=terminal, validate=False
                )
            except _LinAlgError as failure:  # S not positive definite in the sweep
                if terminal is None:
                    raise  # P > 0 and R(N) = 0: S >= P, cannot happen; u = 0 by the caller
                R, h = terminal
                fallback = _join(fallback, f"preview sweep failed ({failure}): terminal R, h")
            return R, h, passes + scheme.horizon, new_state, fallback
        c = None if c_all is None else c_all[0]
        warm = scheme if isinstance(scheme, Warm) else None
        R, h, g, passes, fallback = self._stationary(
            state, warm, Phi, Gamma, Qbar, s_all[0], c, slope
        )
        return R, h, passes, ServoState(state.chart, R, h, slope=g), fallback

    def _stationary(
        self,
        state: ServoState,
        warm: Warm | None,
        Phi: np.ndarray,
        Gamma: np.ndarray,
        Qbar: np.ndarray,
        s: np.ndarray,
        c: np.ndarray | None,
        slope: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, int, str | None]:
        """R, h (and g) of the warm and exact (``warm`` None) schemes.

        Returns:
            (R, h, the costate's slope g (None without ``slope``), passes, fallback).
        """
        P = self.config.P
        if not state.warm or warm is None:
            try:
                R = lq.stationary_riccati(Phi, Gamma, Qbar, P)
                h, g = self._stationary_costate(R, Phi, Gamma, s, c, slope)
                return R, h, g, 0, None
            except (NoStationarySolutionError, _LinAlgError) as error:
                if state.warm:  # exact mode at a singular point: keep going
                    iterations = self.config.scheme.fallback_iterations  # type: ignore[union-attr]
                    reason = f"exact solve failed ({error}); warm passes"
                    return self._passes(state, iterations, Phi, Gamma, Qbar, s, c, slope, reason)
                R, h = self._regularised_start(Phi, Gamma, Qbar, s, c, error)
                g = None if slope is None else np.zeros_like(h)
                return R, h, g, 0, "singular start: discounted stationary solution"
        R, h, g, passes, fallback = self._passes(
            state, warm.iterations, Phi, Gamma, Qbar, s, c, slope
        )
        if warm.costate == "stationary" and fallback is None:
            try:
                h, g = self._stationary_costate(R, Phi, Gamma, s, c, slope)
            except _LinAlgError:  # exactly singular J_A: keep the passes' h
                return R, h, g, passes, "singular: costate from passes"
        return R, h, g, passes, fallback

    def _stationary_costate(
        self,
        R: np.ndarray,
        Phi: np.ndarray,
        Gamma: np.ndarray,
        s: np.ndarray,
        c: np.ndarray | None,
        slope: tuple[np.ndarray, np.ndarray] | None,
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """(h, g) of (14)'s stationary equation; g is None without ``slope``."""
        P = self.config.P
        if slope is None:
            return lq.stationary_costate(R, Phi, Gamma, P, s, c, validate=False), None
        assert c is not None, "the accelerating model has a drift"
        ds, dc = slope
        decay = self.config.acceleration_decay
        return lq.stationary_accelerating_costate(
            R, Phi, Gamma, P, s, c, ds, dc, decay=decay, validate=False
        )

    def _passes(
        self,
        state: ServoState,
        iterations: int,
        Phi: np.ndarray,
        Gamma: np.ndarray,
        Qbar: np.ndarray,
        s: np.ndarray,
        c: np.ndarray | None,
        slope: tuple[np.ndarray, np.ndarray] | None = None,
        reason: str | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, int, str | None]:
        """Warm passes from the state; if they fail, the state's R, h (and g) unchanged."""
        R0, h0 = state.R, state.h
        assert R0 is not None and h0 is not None, "warm passes start from a warm state"
        g0 = None
        if slope is not None:
            g0 = state.slope if state.slope is not None else np.zeros_like(h0)
        try:
            if slope is None:
                R, h = lq.warm_passes(
                    R0, h0, Phi, Gamma, Qbar, self.config.P, s, c, iterations, validate=False
                )
                g = None
            else:
                assert c is not None and g0 is not None, "the accelerating model has a drift"
                ds, dc = slope
                R, h, g = lq.accelerating_passes(
                    R0,
                    h0,
                    g0,
                    Phi,
                    Gamma,
                    Qbar,
                    self.config.P,
                    s,
                    c,
                    ds,
                    dc,
                    iterations,
                    decay=self.config.acceleration_decay,
                    validate=False,
                )
        except _LinAlgError as failure:  # S not positive definite in a pass
            kept = f"warm passes failed ({failure}): previous R, h kept"
            g = None if g0 is None else np.array(g0)
            return np.array(state.R), np.array(state.h), g, 0, _join(reason, kept)
        return R, h, g, iterations, reason

    def _regularised_start(
        self,
        Phi: np.ndarray,
        Gamma: np.ndarray,
        Qbar: np.ndarray,
        s: np.ndarray,
        c: np.ndarray | None,
        error: Exception,
    ) -> tuple[np.ndarray, np.ndarray]:
        """First-step fallback at a singular start: the slightly discounted problem.

        At an exactly singular J_A a coordinate cannot be moved, (Φ, Γ) has an
        uncontrollable eigenvalue 1 and (13) has no stabilising solution. The
        discounted problem (Φ, Γ scaled by √γ, γ = 1 − 1e-3, i.e. a 1 s horizon at
        1 kHz) always has one; warm passes take over from it at the next sample.
        The one case left, where even that fails, raises ``error``: a start the
        problem has no solution for is not valid input.
        """
        P = self.config.P
        root = np.sqrt(_START_DISCOUNT)
        try:
            R = lq.stationary_riccati(root * Phi, root * Gamma, Qbar, P)
            h = lq.stationary_costate(R, root * Phi, root * Gamma, P, s, c, validate=False)
        except (NoStationarySolutionError, _LinAlgError):
            raise error from None
        return R, h

    def _uncorrected(
        self,
        state: ServoState,
        chart: str,
        switched: bool,
        error: np.ndarray,
        u_a0: np.ndarray,
        fallback: str | None,
        failure: Exception,
    ) -> StepResult:
        """The step without a model: u = 0, the state kept (M + J_a not positive definite)."""
        config = self.config
        nv = config.arm.nv
        command, saturated = config.actuators.saturate(u_a0)
        if config.limits == "off":
            command, saturated = u_a0, np.zeros(nv, dtype=bool)
        nan = np.full((config.nx, config.nx), np.nan)
        diagnostics = StepDiagnostics(
            passes=0,
            saturated=saturated,
            chart=chart,
            chart_switched=switched,
            fallback=_join(fallback, f"no linear model ({failure}): u = 0"),
            error=error,
            correction=np.zeros(nv),
            limited=saturated.astype(np.uint8),
            _model=(nan, np.full((config.nx, nv), np.nan), nan, config.P, nan),
        )
        return command, state, diagnostics


def _costate_sweep(
    terminal: tuple[np.ndarray, np.ndarray],
    Phi: np.ndarray,
    Gamma: np.ndarray,
    P: np.ndarray,
    s_all: np.ndarray,
    c_all: np.ndarray | None,
) -> tuple[np.ndarray, str | None]:
    """h(1) of the costate-only preview from the warm (R, h(N)); the fallback reason.

    If S is not positive definite or the sweep does not stay finite (a closed loop
    that is not stable, e.g. after warm passes that failed), the terminal h instead.
    """
    R, h_T = terminal
    try:
        h = lq.preview_costate(R, Phi, Gamma, P, s_all, c_all, terminal=h_T, validate=False)
    except _LinAlgError as failure:  # S = P + ΓᵀRΓ not positive definite
        return h_T, f"costate sweep failed ({failure}): terminal h"
    if not np.all(np.isfinite(h)):
        return h_T, "costate sweep not finite: terminal h"
    return h, None


def _inverse_terms(config: ServoConfig, M: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """(M + J_a)⁻¹ B_a and (M + J_a)⁻¹ (V + C_a) (None without friction) by Cholesky."""
    M = np.triu(M) + np.triu(M, 1).T + np.diag(config.actuators.rotor_inertia)
    factor = scipy.linalg.cho_factor(M)
    Minv_Ba = scipy.linalg.cho_solve(factor, np.diag(config.gain))
    Minv_friction = (
        scipy.linalg.cho_solve(factor, np.diag(config.friction)) if config.has_friction else None
    )
    return Minv_Ba, Minv_friction


def _qbar(config: ServoConfig, J: np.ndarray) -> np.ndarray:
    """Qbar = diag(Q11, Q̃) ⊕ (J_taskᵀ Q22 J_task + W) (eq. 15, 17; DᵀQD)."""
    m, p = config.m, config.p
    J_task = J[:p]
    Qbar = np.zeros((config.nx, config.nx))
    Qbar[np.arange(m), np.arange(m)] = config.x1_weight  # Q11 and Q̃ (eq. 15, 17)
    Qbar[m:, m:] = J_task.T @ (config.Q22[:, None] * J_task) + np.diag(config.W)  # DᵀQD
    return Qbar


def _reference_in_chart(
    chart: str, positions: np.ndarray, rotations: np.ndarray | None, velocities: np.ndarray
) -> tuple[np.ndarray, np.ndarray, str | None]:
    """Task reference of sample 0 (p,), all velocities in chart coordinates (K, p), fallback.

    A sample whose rotation lies exactly on the chart's singularity has no angle rates
    (the inverse of J_ωE does not exist there): it takes those of the nearest sample
    before it that has them, else after it, else zero, and the fallback says so.
    """
    if rotations is None:
        return positions[0], velocities, None
    r2 = velocities.copy()
    angles0 = charts.angles_from_rotation(rotations[0], chart)
    singular = []
    for k in range(rotations.shape[0]):
        angles = angles0 if k == 0 else charts.angles_from_rotation(rotations[k], chart)
        try:
            E_inv = charts.inverse_angular_velocity_matrix(angles, chart)
        except ParameterError:  # exactly on the singularity
            singular.append(k)
            continue
        r2[k, 3:] = E_inv @ velocities[k, 3:]
    fallback = None
    if singular:
        regular = [k for k in range(rotations.shape[0]) if k not in set(singular)]
        for k in singular:
            before = [j for j in regular if j < k]
            after = [j for j in regular if j > k]
            source = before[-1] if before else after[0] if after else None
            r2[k, 3:] = 0.0 if source is None else r2[source, 3:]
        fallback = (
            f"reference sample(s) {singular} exactly on the {chart} chart singularity: "
            "angle rates from the nearest regular sample (zero if none)"
        )
    return np.concatenate((positions[0], angles0)), r2, fallback


def _task_acceleration(
    config: ServoConfig,
    state: ServoState,
    switched: bool,
    r2: np.ndarray,
    J_task: np.ndarray,
    v: np.ndarray,
    r2_next: np.ndarray | None = None,
) -> np.ndarray:
    """The task acceleration a = ṙ2 − J̇q̇ in the chart's coordinates, shape (p,).

    ``r2``: this sample's r2 in the chart's coordinates, shape (p,); ``r2_next``: the
    next sample's (the next-sample estimate), or None. By backward differences of x = r2
    and x = J over the last samples of this chart (``state.previous``, ``state.before``): ẋ(k) ≈
    (3 x(k) − 4 x(k−1) + x(k−2)) / (2 dt), second order, with two samples before this
    one and ``config.acceleration_estimate`` ``"second_order"`` or ``"next_sample"``;
    else (x(k) − x(k−1)) / dt, the derivative at k − 1/2. J̇q̇ ≈ J̇ q̇(k). With
    ``"next_sample"``, ṙ2 ≈ (r2(k+1) − r2(k)) / dt instead, from the first sample on.
    Each term only if it is in ``config.acceleration_terms``; the backward differences are
    zero at the first sample and right after a chart switch (no previous sample in
    this chart).
    """
    a = np.zeros(config.p)
    dt = config.dt
    forward = r2_next is not None and "reference" in config.acceleration_terms
    if forward:
        a += (r2_next - r2) / dt
    previous = state.previous
    if previous is None or switched:
        return a
    before = state.before if config.acceleration_estimate != "first_order" else None
    if "reference" in config.acceleration_terms and not forward:
        a += _backward_rate(r2, previous[0], None if before is None else before[0], dt)
    if "drift" in config.acceleration_terms:
        a -= _backward_rate(J_task, previous[1], None if before is None else before[1], dt) @ v
    return a


def _backward_rate(x: np.ndarray, x_1: np.ndarray, x_2: np.ndarray | None, dt: float) -> np.ndarray:
    """ẋ(k) from x(k), x(k−1) and x(k−2): second order, or first without x(k−2)."""
    return (x - x_1) / dt if x_2 is None else (1.5 * x - 2.0 * x_1 + 0.5 * x_2) / dt


def _slope_terms(
    config: ServoConfig, a: np.ndarray, J_task: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(ds, dc): growth per sample of s and c for r2(j) = r2 + j dt a, shapes (nx,).

    s(j) = −[0; J_taskᵀ Q22 r2(j)] (eq. 14) grows by ds = −[0; dt J_taskᵀ Q22 a];
    c(j) = −[dt r2(j); 0] grows by dc = −[dt² a; 0].
    """
    dt, m, p = config.dt, config.m, config.p
    ds = np.zeros(config.nx)
    ds[m:] = -(dt * a * config.Q22) @ J_task
    dc = np.zeros(config.nx)
    dc[:p] = -(dt * dt) * a
    return ds, dc


def _join(first: str | None, second: str | None) -> str | None:
    if first is None:
        return second
    if second is None:
        return first
    return f"{first}; {second}"
