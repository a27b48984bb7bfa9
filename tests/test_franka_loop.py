"""The 1 kHz loop on a robot double: the library's plant behind pylibfranka's interface.

``PlantRobot`` answers ``readOnce`` with the state of :class:`~cartesian_lq.Plant`
integrated over one cycle under the last torque written (zero-order hold, as the robot
holds a command for its 1 ms cycle), so a loop run must reproduce
:func:`~cartesian_lq.simulate` of the same controller on the same plant; errors,
exceptions, Ctrl-C, missed cycles and non-finite commands are injected at given cycles.
No pylibfranka, no server.
"""

from __future__ import annotations

import inspect
import os
import signal
from dataclasses import dataclass, field

import numpy as np
import pytest
from allocation_probe import AllocationProbe
from conftest import assert_one_line, cached_arm

from cartesian_lq import CartesianLQController, simulate
from cartesian_lq.errors import ParameterError
from cartesian_lq.franka import (
    COMPLETED,
    FRANKA_CYCLE,
    INTERRUPTED,
    RunLog,
    TorqueShaper,
    prepare,
    run_on_robot,
    run_torque_loop,
)
from cartesian_lq.franka.log import ROW_ARRAYS
from cartesian_lq.franka.runner import warm_up
from cartesian_lq.simulation import Plant

DURATION = 0.25
"""Length of the runs [s]: 250 cycles (each integrates the plant once)."""


class Command:
    """pylibfranka's ``Torques``: the loop assigns ``tau_J`` (a sequence), ``motion_finished``."""

    def __init__(self) -> None:
        self.tau_J: object = [0.0] * 7
        self.motion_finished = False


@dataclass
class Written:
    """A command as the robot received it."""

    values: list[float]
    finished: bool


class Clock:
    def __init__(self, seconds: float) -> None:
        self.seconds = seconds

    def to_sec(self) -> float:
        return self.seconds


class Errors:
    def __init__(self, names: tuple[str, ...] = ()) -> None:
        self.names = names

    def __bool__(self) -> bool:
        return bool(self.names)

    def __str__(self) -> str:
        return "[" + ", ".join(self.names) + "]"


@dataclass
class State:
    q: list[float]
    dq: list[float]
    time: Clock
    current_errors: Errors
    O_T_EE: list[float]
    control_command_success_rate: float = 1.0


@dataclass
class PlantRobot:
    """pylibfranka's Robot and ActiveControl over the library's plant, with faults on cue."""

    plant: Plant
    q: np.ndarray
    v: np.ndarray = field(default_factory=lambda: np.zeros(7))
    error_at: int | None = None
    raise_at: int | None = None
    interrupt_at: int | None = None
    late_at: frozenset[int] = frozenset()
    written: list[Written] = field(default_factory=list)
    reads: int = 0
    stopped: bool = False
    torque: np.ndarray = field(default_factory=lambda: np.zeros(7))
    cycles: int = 0

    def start_torque_control(self) -> PlantRobot:
        return self

    def stop(self) -> None:
        self.stopped = True

    def readOnce(self) -> tuple[State, Clock]:
        if self.reads:
            advance = 2 if self.reads in self.late_at else 1  # a late read: one cycle lost
            for _ in range(advance):
                self.q, self.v = self.plant.integrate(self.q, self.v, self.torque, FRANKA_CYCLE, 2)
                self.cycles += 1
        if self.interrupt_at is not None and self.reads == self.interrupt_at:
            os.kill(os.getpid(), signal.SIGINT)
        errors = (
            Errors(("joint_reflex",))
            if self.error_at is not None and self.reads >= self.error_at
            else Errors()
        )
        self.reads += 1
        pose = np.eye(4)
        pose[:3, 3] = [0.1, 0.2, 0.3 + self.cycles]
        state = State(
            self.q.tolist(), self.v.tolist(), Clock(10.0 + self.cycles * FRANKA_CYCLE), errors,
            pose.T.ravel().tolist(),
        )  # fmt: skip
        return state, Clock(FRANKA_CYCLE)

    def writeOnce(self, command: Command) -> None:
        if self.raise_at is not None and self.reads > self.raise_at:
            raise RuntimeError("libfranka: UDP receive: Timeout")
        values = [float(value) for value in command.tau_J]  # type: ignore[attr-defined]
        assert len(values) == 7 and all(np.isfinite(values)), "a bad torque reached the robot"
        self.written.append(Written(values, command.motion_finished))
        self.torque = np.array(values)


@pytest.fixture(scope="module")
def setup():
    arm = cached_arm("panda")
    q0 = np.array(arm.q_nominal)
    return prepare(arm, q0, trajectory="circle", size=0.05, period=1.0, duration=DURATION)


def robot_for(setup, **faults) -> PlantRobot:
    plant = Plant(setup.arm, actuators=setup.actuators)
    return PlantRobot(plant, setup.q0.copy(), **faults)


def fresh_loop(setup, robot, controller=None, rate_limit=1000.0):
    shaper = TorqueShaper(setup.arm.effort_limits, rate_limit)
    log = RunLog(len(setup.samples) + shaper.longest_ramp + 2, 7, 7, 7, FRANKA_CYCLE)
    controller = controller or setup.controller.with_weights()
    outcome = run_torque_loop(robot, controller, setup.samples, shaper, log, Command())
    return outcome, log


def rates(robot: PlantRobot) -> np.ndarray:
    sent = np.array([[0.0] * 7] + [c.values for c in robot.written])
    return np.abs(np.diff(sent, axis=0)) / FRANKA_CYCLE


def test_the_loop_on_the_plant_is_the_simulation(setup):
    robot = robot_for(setup)
    outcome, log = fresh_loop(setup, robot)
    assert outcome.reason == COMPLETED and outcome.ok and outcome.finished
    tracking = log.tracking()
    assert tracking.sum() == len(setup.samples)  # one cycle per sample, as simulate steps
    expected = simulate(
        setup.arm, setup.controller.with_weights(), setup.reference, setup.q0,
        duration=DURATION, plant=Plant(setup.arm, actuators=setup.actuators),
    )  # fmt: skip
    rows = np.flatnonzero(tracking)
    count = rows.size
    # identical inputs, identical arithmetic: the same trajectory to round-off
    np.testing.assert_allclose(log.q[rows], expected.q[:count], rtol=0, atol=1e-12)
    np.testing.assert_allclose(log.sent[rows], expected.command[:count], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(log.sample[rows], np.arange(count))
    assert not log.limited[rows].any(), "a 5 cm circle needs far less than 1000 N m/s"
    assert float(np.max(rates(robot)[:count])) < 1000.0


def test_the_run_on_the_plant_reports_the_simulations_errors(setup):
    robot = robot_for(setup)
    run = run_on_robot(robot, setup, Command())
    expected = simulate(
        setup.arm, setup.controller.with_weights(), setup.reference, setup.q0,
        duration=DURATION, plant=Plant(setup.arm, actuators=setup.actuators),
    ).metrics()  # fmt: skip
    assert run.ok and run.summary["ok"] and run.summary["stop_reason"] == COMPLETED
    assert run.summary["max_position_error_mm"] == pytest.approx(
        expected["max_position_error_mm"], rel=1e-6
    )
    assert run.result.t.size == len(setup.samples)
    np.testing.assert_allclose(run.result.t, np.arange(run.result.t.size) * FRANKA_CYCLE, atol=1e-9)
    np.testing.assert_allclose(run.result.reference_position, setup.samples.positions)
    assert run.timing.cycles == run.result.t.size
    assert run.timing.missed_cycles == 0 and run.timing.late_cycles == 0
    # the double's O_T_EE is (0.1, 0.2, 0.3 + cycles): the logged tool position is read from it
    np.testing.assert_allclose(run.log.tool_position[:3, :2], [[0.1, 0.2]] * 3)
    np.testing.assert_allclose(run.log.tool_position[:3, 2], [0.3, 1.3, 2.3])
    tip = setup.arm.frame_position(setup.q0, setup.controller.task.frame)
    np.testing.assert_allclose(run.tool_offset, np.array([0.1, 0.2, 0.3]) - tip, atol=1e-12)


def test_the_stop_ramps_to_zero_at_the_rate_limit_and_finishes_the_motion(setup):
    class Constant:
        dt, needs_window = FRANKA_CYCLE, False

        def reset(self):
            pass

        def step_reference(self, q, v, reference):
            return np.full(7, 30.0)

    robot = robot_for(setup)
    outcome, log = fresh_loop(setup, robot, Constant())
    assert outcome.ok and outcome.finished
    sent = np.array([c.values for c in robot.written])
    assert np.max(rates(robot)) <= 1000.0 + 1e-9  # ramp up, hold, ramp down: all limited
    np.testing.assert_allclose(sent[:30, 0], np.arange(1.0, 31.0), atol=1e-12)
    ramp = sent[log.tracking().sum() :]
    assert outcome.ramp_cycles == 30 and ramp.shape[0] == 31  # 30 steps, then the finish
    np.testing.assert_array_equal(ramp[-1], np.zeros(7))
    assert robot.written[-1].finished and not any(c.finished for c in robot.written[:-1])
    assert not robot.stopped
    assert log.ramping.sum() == 30


def test_a_robot_error_stops_the_run_cleanly(setup):
    robot = robot_for(setup, error_at=40)
    outcome, log = fresh_loop(setup, robot)
    assert outcome.reason == "robot error: joint_reflex"
    assert outcome.robot_errors == ("joint_reflex",) and not outcome.ok
    assert log.tracking().sum() == 40 and outcome.finished
    assert robot.written[-1].finished and np.all(np.array(robot.written[-1].values) == 0.0)


def test_a_failed_write_ends_the_run_without_another_command(setup):
    robot = robot_for(setup, raise_at=25)
    outcome, log = fresh_loop(setup, robot)
    reason = "RuntimeError: libfranka: UDP receive: Timeout"
    assert outcome.reason == reason and outcome.robot_errors == (reason,)
    assert not robot.stopped and not outcome.finished and not outcome.ok
    assert log.count == 25 and len(robot.written) == 25 and robot.reads == 26  # no more reads


def test_a_failed_write_during_the_ramp_calls_stop(setup):
    robot = robot_for(setup, error_at=40, raise_at=42)
    outcome, _log = fresh_loop(setup, robot)
    assert outcome.reason == "robot error: joint_reflex"
    assert robot.stopped and not outcome.finished
    assert any(error.startswith("stop ramp: RuntimeError") for error in outcome.robot_errors)
    # reads 41 and 42 were the ramp's: its first write went through, its second raised
    assert outcome.ramp_cycles == 1 and len(robot.written) == 40 + 1


def test_ctrl_c_stops_at_the_next_cycle_and_restores_the_handler(setup):
    before = signal.getsignal(signal.SIGINT)
    robot = robot_for(setup, interrupt_at=60)
    outcome, log = fresh_loop(setup, robot)
    assert outcome.reason == INTERRUPTED and outcome.finished and not outcome.ok
    assert log.tracking().sum() == 60
    assert robot.written[-1].finished
    assert signal.getsignal(signal.SIGINT) is before


def test_a_non_finite_command_is_never_sent(setup):
    class Failing:
        dt, needs_window = FRANKA_CYCLE, False

        def __init__(self):
            self.k = 0

        def reset(self):
            pass

        def step_reference(self, q, v, reference):
            self.k += 1
            return np.full(7, np.nan if self.k > 10 else 0.5)

    robot = robot_for(setup)
    outcome, log = fresh_loop(setup, robot, Failing())
    assert "non-finite" in outcome.reason and not outcome.ok and outcome.finished
    assert log.tracking().sum() == 11
    np.testing.assert_array_equal(log.sent[10], np.full(7, 0.5))  # held
    assert all(np.all(np.isfinite(c.values)) for c in robot.written)


def test_a_late_read_skips_its_reference_sample_and_is_counted(setup):
    robot = robot_for(setup, late_at=frozenset({10, 11, 50}))
    outcome, log = fresh_loop(setup, robot)
    assert outcome.ok
    rows = np.flatnonzero(log.tracking())
    samples = log.sample[rows]
    # reads 10 and 11 each came two cycles after the one before: samples 10 and 12 skipped
    np.testing.assert_array_equal(samples[8:13], [8, 9, 11, 13, 14])
    timing = log.timing()
    assert timing.missed_cycles == 3 and timing.late_cycles == 3
    np.testing.assert_allclose(log.robot_time[rows], samples * FRANKA_CYCLE, atol=1e-9)


def test_timing_statistics_of_a_known_log():
    log = RunLog(6, 7, 7, 0, FRANKA_CYCLE)
    log.count = 6
    log.robot_time[:] = [0.0, 0.001, 0.002, 0.004, 0.005, np.nan]
    log.period[:] = [np.nan, 0.001, 0.002, 0.001, 0.004, 0.001]
    log.step_time[:] = [1e-5, 2e-5, 3e-5, 2e-3, 1e-5, 1e-5]
    log.success_rate[:] = [1.0, 1.0, 0.99, 0.98, 1.0, 1.0]
    log.ramping[5] = True
    timing = log.timing()
    assert timing.cycles == 5
    assert timing.period_mean_ms == pytest.approx(2.0)
    assert timing.period_median_ms == pytest.approx(1.5)
    assert timing.period_max_ms == pytest.approx(4.0)
    assert timing.step_max_us == pytest.approx(2000.0)
    assert timing.overruns == 1
    assert timing.missed_cycles == 1 and timing.late_cycles == 1
    assert timing.robot_time_s == pytest.approx(0.005)
    assert timing.command_success_rate_min == pytest.approx(0.98)


def test_prepare_refuses_what_is_not_a_franka_or_not_where_the_robot_is(setup):
    with pytest.raises(ParameterError) as info:
        prepare(cached_arm("ur5"), np.zeros(6))
    assert_one_line(info.value, "6 joints", "7")
    q = np.array(setup.q0)
    q[3] = 0.5  # the Panda's joint 4 lies in [-3.07, -0.07]
    with pytest.raises(ParameterError) as info:
        prepare(cached_arm("panda"), q)
    assert_one_line(info.value, "panda_joint4", "joint limits")
    with pytest.raises(ParameterError) as info:
        prepare(cached_arm("panda"), setup.q0, joint_damping=-1.0)
    assert_one_line(info.value, "joint_damping")


def test_prepare_builds_the_model_without_gravity_and_the_shaper_from_the_limits(setup):
    np.testing.assert_array_equal(setup.arm.gravity(setup.q0), np.zeros(7))
    np.testing.assert_array_equal(setup.shaper.torque_limit, cached_arm("panda").effort_limits)
    assert setup.controller.dt == FRANKA_CYCLE and len(setup.samples) == 250
    # the reference starts at rest at the tool's pose at q0
    tip = setup.arm.frame_position(setup.q0, setup.controller.task.frame)
    np.testing.assert_allclose(setup.samples.positions[0], tip, atol=1e-12)
    np.testing.assert_allclose(setup.samples.velocities[0], 0.0, atol=1e-12)
    damped = prepare(cached_arm("panda"), setup.q0, rotor_inertia=0.1, joint_damping=1.0)
    np.testing.assert_allclose(damped.actuators.rotor_inertia, 0.1)
    np.testing.assert_allclose(damped.actuators.damping + damped.arm.damping, 1.0)


def test_the_record_is_saved_row_for_row(setup, tmp_path):
    run = run_on_robot(robot_for(setup), setup, Command())
    path = run.log.save(tmp_path / "log" / "run.npz")
    saved = np.load(path)
    assert float(saved["dt"]) == FRANKA_CYCLE
    for name in ROW_ARRAYS:
        np.testing.assert_array_equal(saved[name], getattr(run.log, name)[: run.log.count])
    assert (
        saved["q"].shape == (run.log.count, 7) and saved["ramping"].sum() == run.outcome.ramp_cycles
    )


def test_the_controllers_limits_option_is_used_where_it_exists(setup):
    has_limits = "limits" in inspect.signature(CartesianLQController).parameters
    if has_limits:
        assert setup.limits == "all"
    else:
        assert setup.limits is None  # the shaper's torque clip is the only limit
        with pytest.raises(ParameterError) as info:
            prepare(cached_arm("panda"), setup.q0, limits="position")
        assert_one_line(info.value, "limits", "no limits option")
    unlimited = prepare(cached_arm("panda"), setup.q0, limits=None)
    assert unlimited.limits is None


def test_the_gravity_free_command_is_the_full_command_minus_gravity(setup):
    """Eq. (5) on the model without gravity is eq. (5) minus g(q): what the robot expects."""
    arm = cached_arm("panda")
    free = setup.arm
    rng = np.random.default_rng(16)
    for _ in range(5):
        q = setup.q0 + rng.normal(0.0, 2e-4, 7)  # near the reference: unsaturated
        v = rng.normal(0.0, 0.02, 7)
        sample = setup.samples[0]
        full = setup.controller.with_weights()
        full_command = CartesianLQController(
            arm, coordinates=full.task, dt=full.dt, weights=full.weights,
            extra=full.coordinates.extra, actuators=setup.actuators,
        ).step_reference(q, v, sample)  # fmt: skip
        free_command = full.step_reference(q, v, sample)
        assert np.all(np.abs(full_command) < arm.effort_limits), "a saturated case proves nothing"
        np.testing.assert_allclose(free_command, full_command - arm.gravity(q), atol=1e-9)
    assert np.linalg.norm(arm.gravity(q)) > 1.0 and free.gravity(q).tolist() == [0.0] * 7


def test_an_exception_in_the_controller_stops_the_run_with_a_ramp(setup):
    class Raising:
        dt, needs_window = FRANKA_CYCLE, False

        def __init__(self):
            self.k = 0

        def reset(self):
            pass

        def step_reference(self, q, v, reference):
            self.k += 1
            if self.k > 20:
                raise ValueError("the controller's own bug")
            return np.full(7, 5.0)

    robot = robot_for(setup)
    outcome, log = fresh_loop(setup, robot, Raising())
    assert outcome.reason == "ValueError: the controller's own bug" and not outcome.ok
    assert outcome.finished and robot.written[-1].finished  # our side failed: ramp, finish
    assert outcome.ramp_cycles == 5 and log.tracking().sum() == 20
    assert float(np.max(rates(robot))) <= 1000.0 + 1e-9


# ---------------------------------------------------------------- allocations per cycle
READ, STEP, COMMAND, WRITE = 1, 2, 3, 4
"""Marks of the allocation probe: the stretch that ends at readOnce, the controller's
step, the command's tau_J assignment, writeOnce (each double marks on entry)."""
WARM_CYCLES = 8
"""Cycles of each loop (tracking, stop ramp) not checked: the first passes through code
allocate, once (48 B in a stretch in the first 6 cycles, measured)."""
STRETCH = {READ: "write to read", STEP: "read to step", COMMAND: "step to command",
           WRITE: "command to write"}  # fmt: skip


class QuietClock:
    """pylibfranka's Duration: the robot's clock, advanced by the double (no new float)."""

    def __init__(self) -> None:
        self.seconds = 0.0

    def to_sec(self) -> float:
        return self.seconds


class QuietCommand:
    """A Torques double that marks when the loop assigns ``tau_J`` and keeps the values."""

    def __init__(self, probe: AllocationProbe) -> None:
        self.probe = probe
        self.received: object = np.zeros(7)
        self.motion_finished = False

    @property
    def tau_J(self) -> np.ndarray:
        return np.asarray(self.received)

    @tau_J.setter
    def tau_J(self, values: object) -> None:
        self.probe.mark(COMMAND)
        self.received = values  # kept, not copied: no allocation


class QuietRobot:
    """Robot and active control that allocate nothing per cycle: every state is made before.

    The state object is one, rewritten in place; its clock advances by a prebuilt float
    per read (1 ms); the measured state (q, q̇) stays at q0.
    """

    def __init__(self, probe: AllocationProbe, q0: np.ndarray, reads: int) -> None:
        self.probe = probe
        self.clock = QuietClock()
        pose = np.eye(4)
        self.state = State(q0.tolist(), [0.0] * 7, self.clock, Errors(), pose.T.ravel().tolist())
        self.reply = (self.state, Clock(FRANKA_CYCLE))
        self.times = iter([k * FRANKA_CYCLE for k in range(reads)])
        self.writes = 0
        self.finished = False

    def start_torque_control(self) -> QuietRobot:
        return self

    def stop(self) -> None:
        raise AssertionError("the loop called stop() on a robot that never failed")

    def readOnce(self) -> tuple[State, Clock]:
        self.probe.mark(READ)
        self.clock.seconds = next(self.times)
        return self.reply

    def writeOnce(self, command: QuietCommand) -> None:
        self.probe.mark(WRITE)
        self.finished = command.motion_finished


class QuietDiagnostics:
    def __init__(self) -> None:
        self.error = np.full(7, 1e-4)


class QuietController:
    """A constant torque, made once; marks at each step; ``allocate`` makes a list per step."""

    dt, needs_window = FRANKA_CYCLE, False

    def __init__(self, probe: AllocationProbe, allocate: bool = False) -> None:
        self.probe = probe
        self.command = np.full(7, 30.0)
        self.diagnostics = QuietDiagnostics()
        self.allocate = allocate

    def reset(self) -> None:
        pass

    def step_reference(self, q, v, reference) -> np.ndarray:
        self.probe.mark(STEP)
        if self.allocate:
            list()  # noqa: B018 - what the test must see: one list object, 56 B, freed at once
        return self.command


class MarkedController:
    """The runner's own controller (``servo_buffers=True``), marked on entry to its step."""

    dt, needs_window = FRANKA_CYCLE, False

    def __init__(self, probe: AllocationProbe, controller: CartesianLQController) -> None:
        self.probe = probe
        self.controller = controller

    @property
    def diagnostics(self):
        return self.controller.diagnostics

    def reset(self) -> None:
        self.controller.reset()

    def step_reference(self, q, v, reference) -> np.ndarray:
        self.probe.mark(STEP)
        return self.controller.step_reference(q, v, reference)


def quiet_run(setup, allocate: bool = False, real_controller: bool = False):
    steps = len(setup.samples)
    shaper = TorqueShaper(setup.arm.effort_limits, 1000.0)
    log = RunLog(steps + shaper.longest_ramp + 2, 7, 7, 7, FRANKA_CYCLE)
    probe = AllocationProbe(8 * steps)
    robot = QuietRobot(probe, setup.q0, 2 * steps)
    controller: QuietController | MarkedController = (
        MarkedController(probe, setup.controller)
        if real_controller
        else QuietController(probe, allocate)
    )
    with probe:
        outcome = run_torque_loop(
            robot, controller, setup.samples, shaper, log, QuietCommand(probe)
        )
    return outcome, log, probe, robot


def test_the_loops_own_code_allocates_nothing_per_cycle(setup):
    """Every stretch of every cycle, tracking and stop ramp, allocates 0 B (tracemalloc).

    The doubles allocate nothing, so what the probe sees is the loop's own code and the
    shaper's and the log's compiled calls. Excluded: the first :data:`WARM_CYCLES` cycles
    of the tracking and of the ramp (the first passes through new code allocate, once:
    48 B in a stretch here, gone from the 7th cycle), and the stretch from the read that
    finds the reference over to the ramp's first read (it builds the ramp's rows and the
    outcome, once per run).
    """
    outcome, log, probe, robot = quiet_run(setup)
    assert outcome.ok and outcome.finished and robot.finished
    labels, peak, growth = probe.rows()
    tracking = int(log.tracking().sum())
    assert tracking == len(setup.samples) and outcome.ramp_cycles == 30  # 30 N m at 1 N m/cycle
    # the stretches: 4 per tracking cycle (the first read starts the probe), the ending
    # read's, 3 per ramp cycle (no step), the finish's 3
    assert labels.size == 4 * tracking + 3 * outcome.ramp_cycles + 3
    ramp_start = 4 * tracking  # the stretch ending at the ramp's first read
    assert labels[ramp_start - 1] == READ and labels[ramp_start] == READ
    assert peak[ramp_start] > 0  # it builds the ramp's rows: the probe sees that
    steady = np.ones(labels.size, dtype=bool)
    steady[: 4 * WARM_CYCLES] = False
    steady[ramp_start : ramp_start + 1 + 3 * WARM_CYCLES] = False
    for label, name in STRETCH.items():
        chosen = steady & (labels == label)
        expected = tracking - WARM_CYCLES if label == STEP else outcome.ramp_cycles - WARM_CYCLES
        assert chosen.sum() >= expected  # (the others: tracking and ramp cycles)
        allocating = np.flatnonzero(chosen & (peak != 0.0))
        assert allocating.size == 0, f"{name}: {peak[allocating]} B in stretches {allocating}"
        assert float(growth[chosen].max()) <= 0.0, f"{name}: memory kept"  # the end frees
    sent = log.sent[: log.count, 0]
    np.testing.assert_array_equal(sent[:31], np.minimum(np.arange(1.0, 32.0), 30.0))
    np.testing.assert_array_equal(sent[tracking:], np.arange(29.0, -1.0, -1.0))  # the ramp
    np.testing.assert_array_equal(log.error[: log.count][log.tracking()], 1e-4)


def test_the_runners_controller_allocates_nothing_per_cycle():
    """The same loop with the runner's controller (``servo_buffers=True``, ``limits="all"``,
    the accelerating model): every stretch after the first 8 cycles 0 B, the
    controller's step included (stretch ``step to command``: its step and the shaper).

    The quiet robot does not move, so the tracking error grows with the reference: on a
    5 cm circle the torque limit binds from cycle 112 (the constrained step's QP, which
    allocates, runs: measured), on the 5 mm circle here in no cycle.
    """
    arm = cached_arm("panda")
    setup = prepare(arm, np.array(arm.q_nominal), trajectory="circle", size=0.005,
                    period=1.0, duration=DURATION)  # fmt: skip
    assert setup.controller.servo_buffers and setup.controller.limits.mode == "all"
    outcome, log, probe, _robot = quiet_run(setup, real_controller=True)
    assert outcome.ok and outcome.finished
    labels, peak, growth = probe.rows()
    tracking = int(log.tracking().sum())
    assert tracking == len(setup.samples)
    steady = np.zeros(labels.size, dtype=bool)
    steady[4 * WARM_CYCLES : 4 * tracking] = True  # the tracking cycles after the first 8
    for label, name in STRETCH.items():
        chosen = steady & (labels == label)
        assert chosen.sum() == tracking - WARM_CYCLES
        allocating = np.flatnonzero(chosen & ((peak != 0.0) | (growth > 0.0)))  # (< 0: freed)
        assert allocating.size == 0, f"{name}: {peak[allocating]} B in stretches {allocating}"
    assert type(setup.controller.diagnostics).__name__ == "ServoDiagnostics"  # compiled
    errors = log.error[: log.count][log.tracking()]
    assert np.all(np.isfinite(errors[1:])) and np.any(errors[1:] != 0.0)  # read each cycle


def test_the_allocation_probe_sees_one_list_per_cycle(setup):
    """The same run with a controller that makes ``list()`` per step: 56 B in every step."""
    _outcome, log, probe, _robot = quiet_run(setup, allocate=True)
    labels, peak, _growth = probe.rows()
    steps = peak[labels == COMMAND][: int(log.tracking().sum())]
    np.testing.assert_array_equal(steps, 56.0)  # a list object: 40 B and the collector's 16


def test_a_controller_that_does_not_command_every_joint_is_refused_before_the_loop(setup):
    """warm_up checks the command's shape: the loop's buffer copy would broadcast a scalar."""

    class Scalar:
        def step_reference(self, q, v, sample):
            return 1.0

        def reset(self):
            pass

    class NotFinite(Scalar):
        def step_reference(self, q, v, sample):
            return np.full(7, np.nan)

    for controller, shape in ((Scalar(), r"shape \(\)"), (NotFinite(), r"shape \(7,\)")):
        with pytest.raises(ParameterError, match=shape):
            warm_up(controller, setup)
    warm_up(setup.controller, setup)  # the runner's own controller passes
