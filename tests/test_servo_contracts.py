"""The servo path's contracts: it never raises on valid input, and what it returns is the caller's.

* A linear-algebra failure of the scheme (warm passes whose S is not positive definite,
  a mass matrix that cannot be factorised) does not escape :meth:`step`: the step falls
  back and its diagnostics say how, in both implementations.
* A reference sample exactly on the chart singularity (a preview window passing through
  it, or a single sample) does not raise: the sample takes the angle rates of its
  nearest regular neighbour and the diagnostics say so; both implementations agree.
* Ownership: every command, diagnostics object and state a step returns stays as it was
  while the controller goes on stepping (no reference counting decides it).
* numba's private ``_nrt`` option is checked at import, with a named warning.
"""

from __future__ import annotations

import functools
import itertools
import os
import subprocess
import sys
import textwrap

import numpy as np
import pinocchio as pin
import pytest
from conftest import typed_options

import cartesian_lq as cl
from cartesian_lq import lq
from cartesian_lq._compiled import dense, servo
from cartesian_lq.apps.track import run_track
from cartesian_lq.controller import Preview, SlowKernelWarning, Warm

DT = 1e-3


@functools.cache
def tracked(name: str = "panda"):
    run = run_track(name, duration=0.05, weights="bryson")
    assert run.summary["all_finite"]
    return run


def panda_run():
    return tracked("panda")


def panda_controller(
    implementation: str, name: str = "panda", **options
) -> cl.CartesianLQController:
    """The track run's controller with ``options`` (``limits="torque"`` unless given)."""
    return tracked(name).controller.with_options(
        **typed_options({"implementation": implementation, "limits": "torque", **options})
    )


def panda_window(k: int, horizon: int, name: str = "panda"):
    run = tracked(name)
    window = run.reference.window(k * DT, DT, horizon)
    r1 = np.array(
        [pin.SE3(R, p).homogeneous for R, p in zip(window.rotations, window.positions, strict=True)]
    )
    r2 = np.hstack((window.velocities, window.angular_velocities))
    return r1, r2


SINGULAR_ZYZ = np.eye(3)
"""A rotation exactly on the Z-Y-Z singularity, sin θ = 0 (θ = atan2(0, 1) = 0 exactly; the
roll-pitch-yaw chart has no exact one in floating point: cos(±π/2) != 0)."""


# ---------------------------------------------------------------- never raises


def fail(*args, **kwargs):
    raise np.linalg.LinAlgError("S is not positive definite (injected)")


@pytest.mark.parametrize("implementation", ["compiled", "numpy"])
def test_a_warm_pass_failure_falls_back_to_the_previous_warm_start(monkeypatch, implementation):
    run = panda_run()
    controller = panda_controller(implementation)
    q, v = run.result.q, run.result.v
    controller.step_reference(q[0], v[0], run.reference.sample(0.0))
    controller.step_reference(q[1], v[1], run.reference.sample(DT))
    R_before = np.array(controller.state.R)
    monkeypatch.setattr(lq, "warm_passes", fail)  # the moving and paper models' passes
    monkeypatch.setattr(lq, "accelerating_passes", fail)  # the default model's
    if implementation == "compiled":  # the kernel meets the same failure: S not positive definite
        monkeypatch.setattr(servo, "servo_step", lambda *a: servo.NOT_POSITIVE_DEFINITE)
    command = controller.step_reference(q[2], v[2], run.reference.sample(2 * DT))
    d = controller.diagnostics
    assert np.all(np.isfinite(command))
    assert d.fallback is not None and "warm passes failed" in d.fallback, d.fallback
    assert "previous R, h kept" in d.fallback and d.passes == 0
    np.testing.assert_array_equal(controller.state.R, R_before)
    monkeypatch.undo()
    controller.step_reference(q[3], v[3], run.reference.sample(3 * DT))
    assert controller.diagnostics.fallback is None, "the next step is warm again"


def test_a_control_failure_commands_the_feedback_linearisation_alone(monkeypatch):
    run = panda_run()
    controller = panda_controller("numpy")
    q, v = run.result.q, run.result.v
    controller.step_reference(q[0], v[0], run.reference.sample(0.0))
    monkeypatch.setattr(lq, "warm_passes", fail)
    monkeypatch.setattr(lq, "control", fail)
    command = controller.step_reference(q[1], v[1], run.reference.sample(DT))
    d = controller.diagnostics
    assert "control failed" in d.fallback and "u = 0" in d.fallback, d.fallback
    np.testing.assert_array_equal(d.correction, 0.0)
    arm = run.arm
    u_a0 = pin.nonLinearEffects(arm.model, arm.create_data(), q[1], v[1]) + arm.damping * v[1]
    np.testing.assert_allclose(
        command, np.clip(u_a0, -run.arm.effort_limits, run.arm.effort_limits)
    )


def test_a_mass_matrix_that_cannot_be_factorised_does_not_escape(monkeypatch):
    """With rotor inertia the reference factorises M + J_a (scipy's cho_factor)."""
    run = panda_run()
    nv = run.arm.nv
    actuators = cl.Actuators(
        rotor_inertia=np.full(nv, 0.1),
        damping=np.zeros(nv),
        gain=np.ones(nv),
        command_limit=np.asarray(run.arm.effort_limits, dtype=float),
    )
    controller = panda_controller("numpy", actuators=actuators)
    q, v = run.result.q, run.result.v
    controller.step_reference(q[0], v[0], run.reference.sample(0.0))
    import scipy.linalg

    monkeypatch.setattr(scipy.linalg, "cho_factor", fail)
    command = controller.step_reference(q[1], v[1], run.reference.sample(DT))
    assert np.all(np.isfinite(command))
    assert "no linear model" in controller.diagnostics.fallback


@pytest.mark.parametrize("sample", [0, 2, 5])
def test_a_preview_sample_on_the_chart_singularity_does_not_raise(sample):
    """The UR5 tracks in Z-Y-Z; a window sample with θ = 0 exactly (the identity)."""
    horizon = 5
    fast = panda_controller("compiled", "ur5", riccati=Preview(horizon))
    reference = panda_controller("numpy", "ur5", riccati=Preview(horizon))
    run = tracked("ur5")
    q, v = run.result.q, run.result.v
    for k in range(4):
        r1, r2 = panda_window(k, horizon, "ur5")
        assert fast.chart == "zyz"
        if k >= 2:
            r1[sample, :3, :3] = SINGULAR_ZYZ
        u_fast = fast.step(q[k], v[k], r1, r2)
        u_reference = reference.step(q[k], v[k], r1, r2)
        scale = float(np.max(np.abs(u_reference)))
        assert np.max(np.abs(u_fast - u_reference)) <= 1e-9 * scale
        assert fast.diagnostics.fallback == reference.diagnostics.fallback
        if k >= 2:
            message = reference.diagnostics.fallback
            assert message is not None and f"[{sample}]" in message, message
            assert "singularity" in message
            assert np.all(np.isfinite(u_fast))


def test_a_single_sample_on_the_chart_singularity_does_not_raise():
    run = tracked("ur5")
    controller = panda_controller("compiled", "ur5", riccati=Warm())
    q, v = run.result.q, run.result.v
    controller.step_reference(q[0], v[0], run.reference.sample(0.0))
    assert controller.chart == "zyz"
    sample = run.reference.sample(DT)
    pose = pin.SE3(SINGULAR_ZYZ, sample.position)
    r2 = np.concatenate((sample.velocity, sample.angular_velocity))
    command = controller.step(q[1], v[1], pose, r2)
    assert np.all(np.isfinite(command))
    assert "singularity" in controller.diagnostics.fallback


# ------------------------------------------------------------------- ownership


@pytest.mark.parametrize(
    "options", [dict(), dict(riccati=Preview(5, terminal="stationary"))], ids=str
)
def test_everything_a_step_returns_is_the_callers(options):
    """Commands, diagnostics (arrays and the linear model) and states are never written
    again, whether the caller keeps them or drops them."""
    run = panda_run()
    controller = panda_controller("compiled", **options)
    horizon = options["riccati"].horizon if options else None
    q, v = run.result.q, run.result.v
    kept = []
    for k in range(30):
        if horizon is None:
            command = controller.step_reference(q[k], v[k], run.reference.sample(k * DT))
        else:
            command = controller.step(q[k], v[k], *panda_window(k, horizon))
        d, state = controller.diagnostics, controller.state
        held = (command, d.correction, d.error, d.saturated, state.R, state.h)
        if k % 5 == 4:
            held = (*held, d.linear_model()[4])
        kept.append((held, tuple(np.array(a) for a in held)))
        if k % 3 == 0:
            del command, d, state, held  # dropped ones must not hurt the kept ones
    for held, copies in kept:
        for a, b in zip(held, copies, strict=True):
            np.testing.assert_array_equal(a, b)
    commands = [held[0] for held, _ in kept]
    for a, b in itertools.pairwise(commands):
        assert not np.shares_memory(a, b), "each step's command is a fresh array"


def test_the_state_is_read_only():
    run = panda_run()
    controller = panda_controller("compiled")
    for k in range(3):
        controller.step_reference(run.result.q[k], run.result.v[k], run.reference.sample(k * DT))
    state = controller.state
    assert state.block is not None, "the compiled path's state"
    with pytest.raises(ValueError):
        state.R[0, 0] = 1.0
    with pytest.raises(ValueError):
        state.h[0] = 1.0
    controller.reset()
    assert not controller.state.warm and state.R is not None, "a reset makes a new state"


# ------------------------------------------------------------------ numba option


def test_the_kernel_is_compiled_without_numbas_runtime_here():
    assert dense._runtime_switch() == {"_nrt": False}


def test_a_numba_without_the_runtime_switch_warns_at_import():
    script = textwrap.dedent(
        """
        import warnings
        from numba.core.cpu import CPUTargetOptions
        owner = next(k for k in CPUTargetOptions.__mro__ if "_nrt" in vars(k))
        delattr(owner, "_nrt")  # a numba without the private switch
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            import cartesian_lq._compiled.dense as kernels
        names = [type(w.message).__name__ for w in caught if "_nrt" in str(w.message)]
        print(names, kernels._WITHOUT_RUNTIME)
        """
    )
    output = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=dict(os.environ)
    )
    assert output.returncode == 0, output.stderr
    assert output.stdout.split() == ["['SlowKernelWarning']", "{}"], output.stdout
    assert issubclass(SlowKernelWarning, UserWarning)
