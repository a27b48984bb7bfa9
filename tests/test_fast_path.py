"""The compiled step (implementation="compiled") against the numpy one, step by step.

Each case replays the states of a short closed-loop run (``run_track``) through two
controllers with the same settings, one per implementation, each keeping its own warm
start, and requires at every step:

* torques equal within 1e-9 relative to the largest torque of the step;
* the same chart, chart switch, fallback and saturation flags;
* the coordinate error equal within 1e-12 (1e-9 of 1 mm or 1 mrad, or of the error) and
  the correction u within 1e-9 of the step's largest torque;
* the Riccati residual of the step equal within 1e-6 relative (it is a small
  difference of two nearly equal matrices, so rounding shows more in it);
* where the step compiles, a third controller with ``servo_buffers=True`` (the
  allocation-free step, :mod:`cartesian_lq.controller.servo_buffers`) bitwise equal to
  the fast one: command, diagnostics and the warm start it carries.

The kernels are compiled once per machine (numba ``cache=True``), later processes load
them from the cache.
"""

from __future__ import annotations

import functools
import pickle

import numpy as np
import pinocchio as pin
import pytest
from conftest import typed_options

import cartesian_lq as cl
from cartesian_lq._compiled import layout as kernel_layout
from cartesian_lq._compiled import servo
from cartesian_lq.actuators import Actuators
from cartesian_lq.apps.track import run_track
from cartesian_lq.controller import Exact, Preview, Warm
from cartesian_lq.controller.compiled_step import CompiledStep, compile_config
from cartesian_lq.controller.numpy_step import NumpyStep
from cartesian_lq.errors import NonFiniteError, ShapeError

ARMS = cl.catalog_names()
STEPS = 40
TORQUE_RTOL = 1e-9
RESIDUAL_RTOL = 1e-6


@functools.cache
def tracked(name: str, coordinates: str | None = None, duration: float = 0.05):
    """A short default tracking run of a catalog arm (states and reference to replay)."""
    run = run_track(name, coordinates=coordinates, duration=duration, weights="bryson")
    assert run.summary["all_finite"]
    return run


def controller(run, implementation: str, **options) -> cl.CartesianLQController:
    """The run's controller with ``options`` (and ``limits="torque"`` unless given: the
    track run's ``"all"`` is not carried; its other options are the defaults)."""
    return run.controller.with_options(
        **typed_options({"implementation": implementation, "limits": "torque", **options})
    )


def close(a: np.ndarray, b: np.ndarray, rtol: float, what: str, scale: float = 0.0) -> None:
    """|a - b| <= rtol * max(|b|, scale) elementwise-max."""
    scale = max(float(np.max(np.abs(b))) if b.size else 0.0, scale, 1e-300)
    difference = float(np.max(np.abs(a - b))) if b.size else 0.0
    assert difference <= rtol * scale, (
        f"{what}: fast {a} vs reference {b}: max difference {difference:.3e} > "
        f"{rtol:g} x {scale:.3e}"
    )


def _outcome(diagnostics) -> tuple:
    """What a step's diagnostics say happened: (chart, chart_switched, fallback, passes)."""
    d = diagnostics
    return d.chart, d.chart_switched, d.fallback, d.passes


def compare_step(fast, reference, u_fast, u_reference, where: str) -> None:
    close(u_fast, u_reference, TORQUE_RTOL, f"torque at {where}")
    d, e = fast.diagnostics, reference.diagnostics
    assert _outcome(d) == _outcome(e), f"diagnostics at {where}: fast {d} vs reference {e}"
    np.testing.assert_array_equal(d.saturated, e.saturated, err_msg=f"saturated at {where}")
    # the error relative to 1 mm / 1 mrad, the correction relative to the step's torques
    close(d.error, e.error, TORQUE_RTOL, f"error at {where}", scale=1e-3)
    torque = float(np.max(np.abs(u_reference)))
    close(d.correction, e.correction, TORQUE_RTOL, f"correction at {where}", scale=torque)


def same_step(servo, fast, u_servo, u_fast, where: str) -> None:
    """The servo-buffer step and the ordinary fast step: the same floats, bit for bit."""
    np.testing.assert_array_equal(u_servo, u_fast, err_msg=f"servo command at {where}")
    d, e = servo.diagnostics, fast.diagnostics
    assert _outcome(d) == _outcome(e), f"servo diagnostics at {where}: {d} vs {e}"
    for name in ("error", "correction", "saturated", "limited"):
        np.testing.assert_array_equal(
            getattr(d, name), getattr(e, name), err_msg=f"servo {name} at {where}"
        )
    a, b = servo.state, fast.state
    assert (a.chart, a.warm) == (b.chart, b.warm), f"servo state at {where}"
    if b.warm:
        np.testing.assert_array_equal(a.R, b.R, err_msg=f"servo R at {where}")
        np.testing.assert_array_equal(a.h, b.h, err_msg=f"servo h at {where}")
        assert (a.slope is None) == (b.slope is None), f"servo slope at {where}"
        if b.slope is not None:
            np.testing.assert_array_equal(a.slope, b.slope, err_msg=f"servo slope at {where}")
        for name in ("previous", "before"):
            x, y = getattr(a, name, None), getattr(b, name, None)
            assert (x is None) == (y is None), f"servo {name} at {where}"
            for xi, yi in zip(x or (), y or (), strict=True):
                np.testing.assert_array_equal(xi, yi, err_msg=f"servo {name} at {where}")


def replay(
    run,
    steps: int = STEPS,
    states=None,
    residual_every: int = 10,
    restart_at: int | None = None,
    **options,
) -> list:
    """Step both implementations along the run's states; returns the reference diagnostics.

    ``restart_at``: both controllers are reset before that step (a fresh start mid-run).

    Where the step compiles, a third controller with ``servo_buffers=True`` takes the
    same steps and must equal the fast one bit for bit (:func:`same_step`).
    """
    fast = controller(run, "compiled", **options)
    reference = controller(run, "numpy", **options)
    assert fast.compiled == (not isinstance(options.get("riccati"), Exact))
    servo = controller(run, "compiled", servo_buffers=True, **options) if fast.compiled else None
    result = run.result
    q, v = (result.q, result.v) if states is None else states
    horizon = fast.horizon  # a preview's N, 1 for the next-sample estimate
    seen = []
    for k in range(min(steps, q.shape[0])):
        t = k * run.controller.dt
        target = (
            run.reference.sample(t)
            if horizon is None
            else run.reference.window(t, run.controller.dt, horizon)
        )
        if k == restart_at:
            fast.reset()
            reference.reset()
        u_fast = fast.step_reference(q[k], v[k], target)
        u_reference = reference.step_reference(q[k], v[k], target)
        where = f"{run.arm.name} step {k} {options}"
        if servo is not None:
            if k == restart_at:
                servo.reset()
            same_step(servo, fast, servo.step_reference(q[k], v[k], target), u_fast, where)
        if fast.compiled and k not in (0, restart_at):  # a start is the exact solution
            assert type(fast.diagnostics).__name__ == "CompiledDiagnostics", (
                f"not compiled: {where}"
            )
        compare_step(fast, reference, u_fast, u_reference, where)
        if k % residual_every == residual_every - 1:
            a, b = fast.diagnostics.riccati_residual, reference.diagnostics.riccati_residual
            assert abs(a - b) <= RESIDUAL_RTOL * b + 1e-14, f"residual at {where}: {a} vs {b}"
        seen.append(reference.diagnostics)
    return seen


# ------------------------------------------------------------------------- cases


@pytest.mark.parametrize("name", ARMS)
def test_every_catalog_arm_default_warm_step(name):
    replay(tracked(name))


WARM_VARIANTS = [
    dict(riccati=Warm(iterations=1)),
    dict(riccati=Warm(iterations=3)),
    dict(riccati=Warm(iterations=2, costate="passes")),
    dict(riccati=Warm(iterations=1, costate="passes"), feedforward="paper"),
    dict(riccati=Warm(iterations=2), feedforward="paper"),
    dict(riccati=Warm(iterations=2), discretization="zoh"),
    dict(riccati=Warm(3, costate="passes"), discretization="zoh", feedforward="paper"),
    dict(riccati=Warm(iterations=2), feedforward="accelerating"),
    dict(riccati=Warm(iterations=1), feedforward="accelerating", acceleration=("reference",)),
    dict(riccati=Warm(iterations=3), feedforward="accelerating", discretization="zoh"),
    dict(riccati=Warm(iterations=2), acceleration_estimate="first_order"),
    dict(riccati=Warm(iterations=2), acceleration_estimate="next_sample"),
    dict(riccati=Warm(1), acceleration_estimate="next_sample", discretization="zoh"),
]


@pytest.mark.parametrize("options", WARM_VARIANTS, ids=lambda o: "-".join(map(str, o.values())))
@pytest.mark.parametrize("name", ["four_link_planar", "panda", "macro_mini_spatial"])
def test_warm_variants(name, options):
    replay(tracked(name), **options)


@pytest.mark.parametrize("name", ["four_link_planar", "panda", "ur5"])
@pytest.mark.parametrize(
    "options",
    [
        dict(riccati=Preview(5, sweep="riccati")),
        dict(riccati=Preview(12, sweep="riccati"), feedforward="paper"),
        dict(riccati=Preview(8, sweep="riccati"), discretization="zoh"),
    ],
    ids=str,
)
def test_preview(name, options):
    replay(tracked(name), steps=15, residual_every=5, **options)


TERMINAL_VARIANTS = [
    dict(riccati=Preview(6, "stationary", "riccati")),
    dict(riccati=Preview(9, Warm(iterations=1), "riccati"), feedforward="paper"),
    dict(riccati=Preview(5, Warm(iterations=3), "riccati"), discretization="zoh"),
]


@pytest.mark.parametrize("options", TERMINAL_VARIANTS, ids=str)
@pytest.mark.parametrize("name", ["four_link_planar", "panda", "macro_mini_spatial"])
def test_preview_with_the_stationary_terminal_cost(name, options):
    """Warm passes at the window's last sample, then the sweep from them: both carried."""
    seen = replay(tracked(name), steps=15, residual_every=5, **options)
    scheme = options["riccati"]
    assert seen[-1].passes == scheme.horizon + scheme.terminal.iterations


def test_terminal_cost_with_the_stationary_costate_runs_the_reference():
    run = tracked("four_link_planar")
    assert controller(run, "compiled", riccati=Preview(5, terminal="stationary")).compiled
    for sweep in ("costate", "riccati"):
        stationary = Preview(5, terminal=Warm(costate="stationary"), sweep=sweep)
        assert not controller(run, "compiled", riccati=stationary).compiled


@pytest.mark.parametrize("name", ["four_link_planar", "panda"])
def test_exact_is_the_reference_in_both(name):
    replay(tracked(name), steps=10, riccati=Exact())


def test_chart_switches_on_a_pose_task():
    """Panda states that tilt the tool from vertical (Z-Y-Z singular) to 60 deg and back."""
    run = tracked("panda", duration=0.2)
    q0 = np.asarray(run.result.q[0])
    tilt = np.radians(60.0) * np.sin(np.linspace(0.0, np.pi, 120)) ** 2
    q = np.repeat(q0[None], tilt.size, axis=0)
    q[:, 5] += tilt  # joint 6 tilts the hand
    v = np.gradient(q, 1e-3, axis=0)
    seen = replay(run, steps=tilt.size, states=(q, v), riccati=Warm(iterations=2))
    assert sum(d.chart_switched for d in seen) >= 2, "the path must switch charts both ways"


@pytest.mark.parametrize("estimate", ["second_order", "next_sample"])
def test_accelerating_model_across_chart_switches(estimate):
    """The previous sample is dropped at a switch (a = 0 there) in both implementations;
    the next sample is read in the chart the step switched to."""
    run = tracked("panda", duration=0.2)
    q0 = np.asarray(run.result.q[0])
    tilt = np.radians(60.0) * np.sin(np.linspace(0.0, np.pi, 120)) ** 2
    q = np.repeat(q0[None], tilt.size, axis=0)
    q[:, 5] += tilt
    v = np.gradient(q, 1e-3, axis=0)
    seen = replay(
        run,
        steps=tilt.size,
        states=(q, v),
        feedforward="accelerating",
        acceleration_estimate=estimate,
    )
    assert sum(d.chart_switched for d in seen) >= 2, "the path must switch charts both ways"


@pytest.mark.parametrize("estimate", ["second_order", "next_sample"])
@pytest.mark.parametrize("name", ["panda", "macro_mini_spatial"])
def test_accelerating_model_across_a_restart(name, estimate):
    """reset() drops both samples: a = 0, then first order, then second order again."""
    replay(tracked(name), restart_at=STEPS // 2, acceleration_estimate=estimate)


def test_a_reference_state_with_two_samples_enters_the_kernel():
    """A state the numpy step made (previous and before as arrays) packed for the kernel.

    The fast path's first step is the reference's; here three reference steps make a
    state with both samples, which the compiled step then takes at the fourth sample.
    """
    run = tracked("panda")
    config = controller(run, "compiled").config
    reference = NumpyStep(config)
    path = CompiledStep(config, compile_config(config), NumpyStep(config))
    result = run.result
    state = cl.controller.ServoState(config.chart_policy.preferred)
    arrays = None
    for k in range(4):
        arrays = path.parse_reference(run.reference.sample(result.t[k]))
        assert arrays is not None
        if k < 3:
            state = reference.step(state, result.q[k], result.v[k], *arrays)[1]
    assert state.before is not None and state.block is None
    u_fast, fast_state, diagnostics = path.step(state, result.q[3], result.v[3], *arrays)
    u_reference, reference_state, _ = reference.step(state, result.q[3], result.v[3], *arrays)
    assert type(diagnostics).__name__ == "CompiledDiagnostics", "the kernel took the step"
    close(u_fast, u_reference, TORQUE_RTOL, "torque after a packed reference state")
    for x, y in zip(fast_state.before, reference_state.before, strict=True):
        close(x, y, 1e-15, "the sample before, carried")


def test_accelerating_model_with_the_stationary_costate_runs_the_reference():
    run = tracked("four_link_planar")
    assert controller(run, "compiled", feedforward="accelerating").compiled
    stationary = Warm(costate="stationary")
    assert not controller(run, "compiled", feedforward="accelerating", riccati=stationary).compiled


def test_saturation_and_non_ideal_actuators():
    """Rotor inertia, gains and low command limits: M + J_a, B_a and the clipping."""
    run = tracked("ur5")
    nv = run.arm.nv
    actuators = Actuators(
        rotor_inertia=np.linspace(0.05, 0.2, nv),
        damping=np.full(nv, 0.3),
        gain=np.linspace(2.0, 0.5, nv),
        command_limit=np.full(nv, 3.0),
    )
    seen = replay(run, actuators=actuators, riccati=Warm(iterations=2))
    assert any(np.any(d.saturated) for d in seen), "the low limits must clip some commands"


def stiff_friction(run, ratio: float) -> Actuators:
    """Actuator damping C_a with (V + C_a) dt / M_ii = ratio at the run's start."""
    arm, dt = run.arm, run.controller.dt
    M = np.diag(arm.mass_matrix(run.result.q[0]))
    return Actuators(
        rotor_inertia=np.zeros(arm.nv),
        damping=ratio * M / dt,
        gain=np.ones(arm.nv),
        command_limit=np.asarray(arm.effort_limits, dtype=float),
    )


@pytest.mark.parametrize("ratio", [1e-2, 1.0, 1e3])
@pytest.mark.parametrize(
    "options",
    [dict(), dict(discretization="zoh"), dict(riccati=Preview(6))],
    ids=str,
)
@pytest.mark.parametrize("name", ["ur5", "macro_mini_spatial"])
def test_friction_faster_than_the_sample(name, options, ratio):
    """The exact velocity response under friction (φ1, φ2 by scaling and squaring in the
    kernel, scipy's expm in the reference), up to (V + C_a) dt / M = 1e3."""
    run = tracked(name)
    steps = 15 if "riccati" in options else STEPS
    replay(run, steps=steps, residual_every=5, actuators=stiff_friction(run, ratio), **options)


BARRIER_CASES = [("panda", 0, "upper"), ("panda", 4, "lower"), ("four_link_planar", 2, "lower")]


@pytest.mark.parametrize(("name", "joint", "side"), BARRIER_CASES)
def test_range_barrier_moves_the_extra_reference_alike(name, joint, side):
    """A joint swept into its range barrier (cartesian_lq.redundancy) and 0.02 past it:
    the extra coordinates' reference moved the same in both implementations."""
    run = tracked(name)
    arm = run.arm
    q, v = np.array(run.result.q), np.array(run.result.v)
    depth = np.linspace(0.29, -0.02, q.shape[0])
    q[:, joint] = (
        arm.lower_limits[joint] + depth if side == "lower" else arm.upper_limits[joint] - depth
    )
    seen = replay(run, states=(q, v), limit_barrier=0.3)
    cmap, p = run.controller.coordinates, run.controller.config.p
    moved = 0
    for k, diagnostics in enumerate(seen):
        unshifted = cmap.compute(q[k], diagnostics.chart).x1[p:] - cmap.extra_reference
        moved += bool(np.max(np.abs(unshifted - diagnostics.error[p:])) > 1e-6)
    assert moved >= len(seen) // 2, f"the barrier must move the reference: {moved} steps"


def test_step_input_forms_agree():
    """SE3, (4, 4) and (position, rotation) pair inputs, and lists, give the same torques."""
    run = tracked("panda")
    fast = controller(run, "compiled")
    reference = controller(run, "numpy")
    q, v = run.result.q, run.result.v
    for k in range(5):
        sample = run.reference.sample(k * 1e-3)
        pose = pin.SE3(sample.rotation, sample.position)
        r2 = np.concatenate((sample.velocity, sample.angular_velocity))
        forms = [pose, pose.homogeneous, (sample.position, sample.rotation)]
        r1 = forms[k % 3]
        u_fast = fast.step(q[k].tolist(), v[k], r1, list(r2))
        u_reference = reference.step(q[k], v[k], forms[(k + 1) % 3], r2)
        compare_step(fast, reference, u_fast, u_reference, f"input form {k}")


def test_bad_input_raises_the_reference_errors_on_the_fast_path():
    run = tracked("panda")
    fast = controller(run, "compiled")
    q, v = run.result.q[0], run.result.v[0]
    sample = run.reference.sample(0.0)
    fast.step_reference(q, v, sample)  # the first step (exact start) is the reference's
    bad = q.copy()
    bad[2] = np.nan
    with pytest.raises(NonFiniteError, match="q"):
        fast.step_reference(bad, v, sample)
    r1 = pin.SE3(sample.rotation, sample.position).homogeneous
    with pytest.raises(NonFiniteError, match="r2"):
        fast.step(q, v, r1, np.array([0.0, np.inf, 0.0, 0.0, 0.0, 0.0]))
    with pytest.raises(ShapeError):
        fast.step(q, v, r1, np.zeros(5))
    # the warm start survived the rejected steps
    fast.step_reference(q, v, sample)
    assert fast.diagnostics.fallback is None


def test_status_bits_are_distinct_powers_of_two():
    bits = [
        servo.NON_FINITE,
        servo.CHART_SINGULAR,
        servo.NOT_POSITIVE_DEFINITE,
        servo.COSTATE_SINGULAR,
        servo.CHART_SWITCH,
        servo.WRONG_SIZES,
    ]
    assert sorted(bits) == [1, 2, 4, 8, 16, 32]


def test_the_kernel_refuses_buffers_and_configurations_that_do_not_fit():
    """No index is checked inside the kernel: sizes and indices are, once, at its entry."""
    run = tracked("panda")
    fast = controller(run, "compiled")
    for k in range(2):  # the second step goes through the kernel
        fast.step_reference(run.result.q[k], run.result.v[k], run.reference.sample(k * 1e-3))
    q, v = run.result.q[1], run.result.v[1]
    config = fast.config
    layout = compile_config(config)
    path = CompiledStep(config, layout, NumpyStep(config))
    path.parse_reference(run.reference.sample(1e-3))  # ws holds a sample
    model, data, frame = run.arm.model, run.arm.create_data(), config.frame_id
    pin.computeJointJacobians(model, data, q)
    H = pin.updateFramePlacement(model, data, frame).homogeneous
    J = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
    M, nle = pin.crba(model, data, q).copy(), pin.nonLinearEffects(model, data, q, v).copy()
    assert fast.state.block is not None, "a compiled step leaves its block as the state"
    good = dict(
        prev=fast.state.block.copy(),
        out=np.empty(layout.block_size),
        cfg_i=layout.cfg_i,
        ws=path.ws.copy(),
    )

    def call(**changes):
        a = {**good, **changes}
        chart = 0 + servo.CHART_FIXED
        return servo.servo_step(H, J, q, v, M, nle, a["prev"], a["out"], chart, a["cfg_i"], a["ws"])

    assert call() == 0, "a step that fits runs"

    def read_only(cfg_i: np.ndarray) -> np.ndarray:
        """Read-only as the controller's cfg_i is: the kernel's compiled signature (a
        writeable array would compile the whole kernel a second time)."""
        cfg_i.flags.writeable = False
        return cfg_i

    extra_joint = layout.cfg_i.copy()
    extra_joint[kernel_layout.I_EXTRA + 1] = run.arm.nv  # the Panda's extra is a joint position
    terminal_without_sweep = layout.cfg_i.copy()
    terminal_without_sweep[kernel_layout.I_TERMINAL] = 1
    for what, change in {
        "out one short": dict(out=np.empty(layout.block_size - 1)),
        "prev one short": dict(prev=good["prev"][:-1].copy()),
        "ws one short": dict(ws=path.ws[:-1].copy()),
        "cfg_i cut": dict(cfg_i=read_only(layout.cfg_i[: kernel_layout.I_EXTRA].copy())),
        "extra joint out of range": dict(cfg_i=read_only(extra_joint)),
        "terminal cost with one sample": dict(cfg_i=read_only(terminal_without_sweep)),
    }.items():
        assert call(**change) == servo.WRONG_SIZES, what
    m, nv, p = config.m, run.arm.nv, config.p
    nx = m + nv
    # u_a, u, saturated; error; J_A; R; h; the accelerating model's g, the last two
    # samples' r2, the task rows of J_A before and the two valid flags
    assert layout.block_size == 3 * nv + m + m * nv + nx * nx + nx + nx + 2 * p + p * nv + 2
    assert layout.block_size == kernel_layout.total(kernel_layout.OUTPUT, layout.sizes)


def test_reference_implementation_is_selectable_and_validated():
    run = tracked("four_link_planar")
    assert not controller(run, "numpy").compiled
    with pytest.raises(cl.ParameterError, match="implementation"):
        controller(run, "turbo")


def test_kept_commands_and_diagnostics_are_never_overwritten_by_later_steps():
    """The fast path reuses its buffers only when nothing refers to them.

    Every command, diagnostics object and view the caller keeps must keep its values
    while the controller goes on stepping (checked against copies taken at once).
    """
    run = tracked("panda")
    fast = controller(run, "compiled")
    result = run.result
    kept, copies = [], []
    for k in range(40):
        sample = run.reference.sample(result.t[k])
        command = fast.step_reference(result.q[k], result.v[k], sample)
        diagnostics = fast.diagnostics
        view = command[:3]
        kept.append((command, view, diagnostics.correction, diagnostics.error))
        copies.append(tuple(np.array(a) for a in kept[-1]))
        if k % 3 == 0:  # drop some references so that buffers do get reused
            kept[-1] = (None, None, None, None)
    for held, copy in zip(kept, copies, strict=True):
        for a, b in zip(held, copy, strict=True):
            if a is not None:
                np.testing.assert_array_equal(a, b)


COSTATE_VARIANTS = [
    dict(riccati=Preview(6)),
    dict(riccati=Preview(9, Warm(iterations=1), "costate"), feedforward="paper"),
    dict(riccati=Preview(5, Warm(iterations=3), "costate"), discretization="zoh"),
]


@pytest.mark.parametrize("options", COSTATE_VARIANTS, ids=str)
@pytest.mark.parametrize("name", ["four_link_planar", "panda", "macro_mini_spatial"])
def test_costate_preview(name, options):
    """Warm passes at the window's last sample (carried), then only h swept back."""
    seen = replay(tracked(name), steps=15, residual_every=5, **options)
    scheme = options["riccati"]
    assert seen[-1].passes == scheme.horizon + scheme.terminal.iterations


def test_an_unpickled_state_takes_the_compiled_input_path():
    """Arrays that crossed a pickle (a process pool, a saved run) carry an equal float64
    dtype that is another object: still plain inputs, as numpy's own are."""
    run = tracked("panda")
    fast = controller(run, "compiled")
    q, v = pickle.loads(pickle.dumps((run.result.q[3], run.result.v[3])))
    assert q.dtype is not np.dtype(np.float64)  # what makes this case
    assert fast._compiled.plain(q, v) and fast._compiled.plain(run.result.q[3], run.result.v[3])
    assert not fast._compiled.plain(q.astype(">f8"), v)  # byte-swapped: not the kernel's
