"""The allocation-free step (``servo_buffers=True``) and the Pinocchio terms it reads.

Its commands equal the ordinary fast step's bit for bit on every replay of
``tests/test_fast_path.py`` (``same_step`` there); here: what it allocates (tracemalloc,
0 B per step after the warm-up, and the probe sees one added object), the frame terms
against Pinocchio's own functions, the option's validation and a closed-loop run.
"""

from __future__ import annotations

import functools
import gc
import sys

import numpy as np
import pinocchio as pin
import pytest
from allocation_probe import AllocationProbe
from conftest import assert_one_line, cached_arm

import cartesian_lq as cl
from cartesian_lq.apps.track import run_track
from cartesian_lq.controller import Exact
from cartesian_lq.controller.kinematics import KinematicTerms
from cartesian_lq.errors import ParameterError

WARMUP = 20
"""Steps before the measured stretch: the first (the stationary start) runs the
reference code, the first passes through the compiled path allocate once."""
MEASURED = 300


@functools.cache
def tracked(name: str, coordinates: str):
    run = run_track(name, coordinates=coordinates, duration=0.1, dt=1e-3)
    assert run.summary["all_finite"]
    return run


def controller_like(run, **options) -> cl.CartesianLQController:
    c = run.controller
    return cl.CartesianLQController(
        run.arm, coordinates=c.task, dt=c.dt, weights=c.weights, extra=c.coordinates.extra,
        **options,
    )  # fmt: skip


def measured_steps(controller, run, *, samples: bool = True):
    """Peak and growth [B] and allocated blocks of each of :data:`MEASURED` steps.

    The inputs of every step are made before the stretch (views of the recorded run,
    one per step); the garbage collector is off.
    """
    result = run.result
    count = result.q.shape[0]
    indices = [(WARMUP + k) % count for k in range(MEASURED)]
    q = [np.ascontiguousarray(result.q[i]) for i in indices]
    v = [np.ascontiguousarray(result.v[i]) for i in indices]
    if samples:
        r = [(run.reference.sample(result.t[i]), None) for i in indices]
        step = lambda qk, vk, rk: controller.step_reference(qk, vk, rk[0])  # noqa: E731
    else:  # step(q, v, r1, r2) with (p,) arrays
        p = controller.config.p
        r = [
            (np.array(s.position[:p]), np.array(s.velocity[:p]))
            for s in (run.reference.sample(result.t[i]) for i in indices)
        ]
        step = lambda qk, vk, rk: controller.step(qk, vk, rk[0], rk[1])  # noqa: E731
    controller.reset()
    for k in range(WARMUP):
        step(q[k], v[k], r[k])
    blocks = np.zeros(MEASURED, dtype=np.int64)
    probe = AllocationProbe(2 * MEASURED)
    gc.disable()
    try:
        with probe:
            for k in range(MEASURED):
                qk, vk, rk = q[k], v[k], r[k]
                before = sys.getallocatedblocks()
                probe.mark(0)
                step(qk, vk, rk)
                probe.mark(1)
                blocks[k] = sys.getallocatedblocks() - before
    finally:
        gc.enable()
    labels, peak, growth = probe.rows()
    return peak[labels == 1], growth[labels == 1], blocks


CASES = [
    ("panda", "pose", dict(limits="all"), True),
    ("ur5", "pose", dict(limits="off"), True),
    ("macro_mini_spatial", "position", dict(model=cl.Moving()), False),
]


@pytest.mark.parametrize(("name", "coordinates", "options", "samples"), CASES, ids=str)
def test_a_compiled_step_allocates_nothing(name, coordinates, options, samples):
    """0 B of peak and of growth in every one of 300 steps after the warm-up (tracemalloc),
    every step compiled; the ordinary step of the same controller allocates kilobytes."""
    run = tracked(name, coordinates)
    servo = controller_like(run, servo_buffers=True, **options)
    peak, growth, blocks = measured_steps(servo, run, samples=samples)
    assert type(servo.diagnostics).__name__ == "ServoDiagnostics", "a compiled step"
    assert servo.diagnostics.fallback is None
    steps = np.flatnonzero((peak != 0.0) | (growth != 0.0))
    assert steps.size == 0, f"{peak[steps]} B peak, {growth[steps]} B kept in steps {steps}"
    # objects kept (sys.getallocatedblocks; the first step may free the warm-up's)
    assert int(blocks.max()) <= 0 and int(np.count_nonzero(blocks)) <= 1, f"blocks {blocks}"
    ordinary_peak, _, _ = measured_steps(controller_like(run, **options), run, samples=samples)
    assert float(ordinary_peak.min()) > 1000.0  # the output block alone is > 1 kB


def test_the_probe_sees_one_object_added_to_the_step():
    """The same measurement, one list made per step inside the compiled path: 56 B each."""
    run = tracked("panda", "pose")
    servo = controller_like(run, servo_buffers=True, limits="all")
    fast = servo._compiled
    assert fast is not None

    class Allocating(KinematicTerms):
        __slots__ = ()

        def update(self, q, v, M):
            list()  # noqa: B018 - the one object the probe must see
            KinematicTerms.update(self, q, v, M)  # (super() would make an object too)

    terms = fast.kinematics
    fast.kinematics = Allocating(terms.model, terms.data, fast.frame)
    peak, _growth, _blocks = measured_steps(servo, run)
    np.testing.assert_array_equal(peak, 56.0)  # a list: 40 B and the collector's 16


@pytest.mark.parametrize("name", cl.catalog_names())
def test_frame_terms_equal_pinocchios_functions(name):
    """H and the LOCAL_WORLD_ALIGNED J of every frame bit for bit equal to
    ``updateFramePlacement`` and ``getFrameJacobian``; M, n + g equal to ``crba`` and
    ``nonLinearEffects`` within 1e-14 of their largest entry (another summation order),
    M exactly symmetric; at 5 random states."""
    arm = cached_arm(name)
    model = arm.model
    rng = np.random.default_rng(7)
    states = [(pin.randomConfiguration(model), rng.normal(0.0, 1.0, model.nv)) for _ in range(5)]
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    M = np.empty((model.nv, model.nv))
    for frame in range(1, model.nframes):
        terms = KinematicTerms(model, model.createData(), frame)
        data = model.createData()
        for q, v in states:
            terms.update(q, v, M)
            pin.computeJointJacobians(model, data, q)
            H = pin.updateFramePlacement(model, data, frame).homogeneous
            J = pin.getFrameJacobian(model, data, frame, lwa)
            np.testing.assert_array_equal(terms.H, H, err_msg=f"H of frame {frame}")
            np.testing.assert_array_equal(terms.J, J, err_msg=f"J of frame {frame}")
    for q, v in states:
        terms.update(q, v, M)
        M_pin = pin.crba(model, data, q)
        nle = pin.nonLinearEffects(model, data, q, v)
        np.testing.assert_array_equal(M, M.T)
        assert np.max(np.abs(M - M_pin)) <= 1e-14 * np.max(np.abs(M_pin))
        assert np.max(np.abs(terms.nle - nle)) <= 1e-14 * max(np.max(np.abs(nle)), 1.0)


def test_a_closed_loop_run_is_the_ordinary_controllers():
    """simulate() with servo_buffers: the same trajectory, bit for bit."""
    run = tracked("panda", "pose")
    runs = [
        cl.simulate(run.arm, controller_like(run, servo_buffers=servo), run.reference,
                    run.result.q[0], duration=0.1)
        for servo in (False, True)
    ]  # fmt: skip
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    np.testing.assert_array_equal(runs[0].command, runs[1].command)


def test_the_option_is_checked_and_carried():
    run = tracked("panda", "pose")
    with pytest.raises(ParameterError, match="servo_buffers must be True or False") as error:
        controller_like(run, servo_buffers=1)
    assert_one_line(error)
    for options in (dict(riccati=Exact()), dict(implementation="numpy")):
        with pytest.raises(ParameterError, match="needs the compiled step") as error:
            controller_like(run, servo_buffers=True, **options)
        assert_one_line(error)
    servo = controller_like(run, servo_buffers=True)
    assert servo.with_weights().servo_buffers
    assert not controller_like(run).servo_buffers
