"""A run on a simulated FR3 through libfranka: franka-sim as a separate process on localhost.

The server (:mod:`franka_sim`, in its own venv: see ``tests/protocol_simulator.py``) speaks the
robot's network protocol, so pylibfranka connects to it as to a real arm (with
``RealtimeConfig.kIgnore``: no real-time kernel here). Its plant is MuJoCo on the FR3
description franka-sim ships, with armature 0.1 kg m², damping 1 N m s/rad and the
URDF's 0.2 N m of Coulomb friction per joint; gravity compensated, as the robot does.
Its physics steps at the wall clock's 1 ms, independently of our loop: on a loaded
machine a late cycle holds the last torque for several physics steps.

What this shows: the interface (connect, torque loop, rate-limited commands the server's
motion-limit checks accept, the clean stop) works against the protocol; the controller
tracks a 5 cm circle on a plant that is not its model (Coulomb friction, asynchronous
physics). What it does not: anything about a real arm's friction, elasticity, latency
or safety reflexes.
"""

from __future__ import annotations

import json
import os
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from conftest import assert_one_line, in_ci, require_optional
from protocol_simulator import (
    Server,
    SimulatorSkipped,
    SimulatorUnavailable,
    build_models,
    port_in_use,
    simulator_python,
    start_server,
)

from cartesian_lq.apps.cli import main
from cartesian_lq.franka import (
    COMPLETED,
    FrankaConnectionError,
    connect,
    prepare,
    rehearse,
    run_on_robot,
)

pylibfranka = require_optional("pylibfranka")

DURATION = 4.0
"""Length of the tracked run [s] (two turns of the circle)."""
TORQUE_SCALE = 100.0
"""Factor on the default torque weight: a softer controller than the Bryson default, whose
0.1 mm tolerance makes gains that a late cycle of the asynchronous simulator destabilises."""
MAX_ERROR_MM = 15.0
RMS_ERROR_MM = 6.0
"""Tracking tolerance [mm] on the simulator, whose cycles a busy machine makes late. The
library's own plant with the same model tracks within :data:`REHEARSED_MAX_ERROR_MM`
(:func:`~cartesian_lq.franka.rehearse`, measured 1.32 mm with the accelerating reference
model, 2.25 mm with the moving one); the rest is the timing: the simulator's physics steps
at the wall clock's 1 ms and holds our torque over a late cycle of ours (its Coulomb
friction, which the model does not know, is a small part: without it, 6.1 and 7.0 mm)."""
REHEARSED_MAX_ERROR_MM = 3.0
PERIOD_RATIO = 1.5
"""The loop's mean period over a bare zero-torque loop's on the same server in the same
test (the simulator's own rate): "a mean period under 1.5 ms at the simulator's rate" (the
issue), 1.5 ms where the server runs at 1 kHz. Both means are over every period of their
window, first read to last: the run's tracking cycles (the stop ramp's are not tracking),
the bare loop's :data:`BARE_CYCLES`."""
BARE_CYCLES = 1000
"""Cycles of each bare loop, one before the run and one after it (1 s each)."""
WATCHDOG_SECONDS = 180.0
"""The simulator tests' time budget, after which the server is killed."""
MISSED_FRACTION = 0.02
"""Robot cycles that got no command from us, over all cycles."""


@dataclass
class Simulator:
    server: Server
    urdf: Path
    models: dict
    venv_seconds: float


@pytest.fixture(scope="module")
def simulator(tmp_path_factory: pytest.TempPathFactory):
    try:
        python, venv_seconds = simulator_python()
    except SimulatorSkipped as reason:
        pytest.skip(f"the protocol simulator tests are switched off: {reason}")
    except SimulatorUnavailable as error:
        if in_ci():
            pytest.fail(f"franka-sim is not available in CI: {error}", pytrace=False)
        pytest.skip(f"franka-sim (the protocol simulator) is not available: {error}")
    folder = tmp_path_factory.mktemp("franka_sim")
    models = build_models(python, folder)
    # --enforce-motion-limits: a torque step above 1000 N m/s aborts the motion, as on the robot
    server = start_server(
        python, folder / "fr3.xml", folder / "server.log", "--enforce-motion-limits"
    )
    # a test that waits for ever on the server fails instead: killed, the server stops
    # streaming and libfranka raises on its receive timeout
    watchdog = threading.Timer(WATCHDOG_SECONDS, server.kill)
    watchdog.start()
    try:
        yield Simulator(server, folder / "fr3.urdf", models, venv_seconds)
    finally:
        watchdog.cancel()
        server.stop()


def test_no_robot_is_a_one_line_error_and_exit_code_2(capsys):
    if port_in_use():
        pytest.skip("port 1337 is served here: nothing to refuse the connection")
    with pytest.raises(FrankaConnectionError) as info:
        connect("127.0.0.1", realtime="ignore")
    assert_one_line(info.value, "127.0.0.1", "cannot connect")
    assert main(["franka", "127.0.0.1", "--realtime", "ignore", "--arm", "panda"]) == 2
    error = capsys.readouterr().err
    assert error.startswith("cartesian-lq: error: cannot connect") and error.count("\n") == 1


def bare_loop_periods(robot, cycles: int = BARE_CYCLES) -> np.ndarray:
    """Wall-clock periods [s] between the reads of a zero-torque loop (the server's rate).

    Stamped as the runner stamps its cycles: right after ``readOnce`` returns.
    """
    control = robot.start_torque_control()
    zero = pylibfranka.Torques([0.0] * 7)
    stamps = np.empty(cycles)
    for k in range(cycles):
        control.readOnce()
        stamps[k] = time.perf_counter()
        control.writeOnce(zero)
    control.readOnce()
    finish = pylibfranka.Torques([0.0] * 7)
    finish.motion_finished = True
    control.writeOnce(finish)
    return np.diff(stamps)


def load() -> str:
    """The machine's load average over 1, 5 and 15 min (printed beside every timing)."""
    return " ".join(f"{value:.2f}" for value in os.getloadavg())


def stats_ms(periods: np.ndarray) -> str:
    """Mean / median / p99 / max of periods [s], in ms."""
    values = [np.mean(periods), np.median(periods), np.percentile(periods, 99), np.max(periods)]
    return " / ".join(f"{value * 1e3:.3f}" for value in values)


def test_a_5cm_circle_on_the_simulated_fr3(simulator: Simulator) -> None:
    simulator.server.ready_for_a_client()
    robot = connect("127.0.0.1", realtime="ignore")
    q0 = np.array(robot.read_once().q)
    setup = prepare(
        simulator.urdf,
        q0,
        trajectory="circle",
        size=0.05,
        period=2.0,
        duration=DURATION,
        rotor_inertia=simulator.models["armature"],
        joint_damping=simulator.models["damping"],
        torque_scale=TORQUE_SCALE,
    )
    before = bare_loop_periods(robot)
    run = run_on_robot(robot, setup)
    after = bare_loop_periods(robot)
    # the server's rate: the slower of the two bare loops (the load may change meanwhile)
    baseline = max(float(np.mean(before)), float(np.mean(after)))
    summary = run.summary
    timing = run.timing
    shown = {k: v for k, v in summary.items() if k not in ("q0", "peak_torque_Nm")}
    startup = simulator.server.startup_seconds
    print(f"venv {simulator.venv_seconds:.1f} s, server start {startup:.1f} s, load {load()};")
    print(
        f"period mean / median / p99 / max [ms]: run {timing.period_mean_ms:.3f} / "
        f"{timing.period_median_ms:.3f} / {timing.period_p99_ms:.3f} / {timing.period_max_ms:.3f}"
        f" over {timing.cycles - 1} periods; bare loop before {stats_ms(before)}, after "
        f"{stats_ms(after)} over {BARE_CYCLES - 1} periods each; missed cycles "
        f"{timing.missed_cycles} of {timing.cycles}; "
        + "; ".join(f"{k}={v}" for k, v in shown.items())
    )

    # the clean stop, no communication or motion-limit error
    assert run.outcome.reason == COMPLETED, shown
    assert not run.outcome.robot_errors, shown
    assert run.outcome.finished, shown
    state = robot.read_once()
    assert not state.current_errors and not state.last_motion_errors, str(state.last_motion_errors)
    assert state.robot_mode == pylibfranka.RobotMode.Idle, state.robot_mode
    del robot  # the session ends here (pylibfranka closes on destruction)
    log_text = simulator.server.log_text()
    assert "violation" not in log_text.lower(), log_text[-3000:]
    sent = run.log.sent[: run.log.count]
    rate = np.abs(np.diff(np.vstack((np.zeros(7), sent)), axis=0)) / 1e-3
    assert rate.max() <= 1000.0 + 1e-6, "the shaper let a torque step above 1000 N m/s through"

    # the loop's rate, against the server's own in the same test; nothing left out of the
    # mean but the first cycle's period (no read before it) and the stop ramp (not tracking)
    rows = np.flatnonzero(run.log.tracking())
    assert rows.size == timing.cycles and run.log.ramping.sum() == run.outcome.ramp_cycles
    periods = run.log.period[rows]
    assert np.isnan(periods[0]) and np.all(np.isfinite(periods[1:]))
    assert timing.period_mean_ms == pytest.approx(np.mean(periods[1:]) * 1e3, rel=1e-12)
    assert timing.cycles >= 0.98 * len(setup.samples) - 1
    assert timing.period_mean_ms * 1e-3 <= PERIOD_RATIO * baseline, (timing, baseline)
    assert timing.missed_cycles <= MISSED_FRACTION * timing.cycles, timing
    # no communication error: libfranka raised nothing (no UDP timeout) and the robot
    # reported no error (communication_constraints_violation among them), asserted above;
    # the lowest success rate it reported (commands received of its last 100) is printed

    # tracking, against the tolerance the module states, and the model's own prediction
    predicted = rehearse(setup).metrics()
    assert predicted["max_position_error_mm"] < REHEARSED_MAX_ERROR_MM, predicted
    assert summary["max_position_error_mm"] <= MAX_ERROR_MM, shown
    assert summary["rms_position_error_mm"] <= RMS_ERROR_MM, shown

    # the logged q is the state the robot reported: its O_T_EE (the simulator's link7)
    # is the model's forward kinematics of that q, to 1 um at rest and within the distance
    # link7 moves in two cycles while moving (the simulator's pose and joint state are up
    # to a physics step apart)
    rows = np.flatnonzero(run.log.tracking())
    link7_id = setup.arm.frame_id("link7")
    link7 = setup.arm.world_trajectories(run.log.q[rows], (link7_id,))[0][link7_id]
    offset = np.linalg.norm(run.log.tool_position[rows] - link7, axis=1)
    travel = np.linalg.norm(np.diff(link7, axis=0, prepend=link7[:1]), axis=1)
    assert offset[0] < 1e-6, offset[0]
    assert np.all(offset <= 2.0 * np.maximum.accumulate(travel) + 1e-6), offset.max()


def test_the_command_line_dry_run_sends_nothing_and_the_run_completes(simulator, tmp_path, capsys):
    common = ["franka", "127.0.0.1", "--realtime", "ignore", "--arm", str(simulator.urdf)]
    common += ["--rotor-inertia", "0.1", "--joint-damping", "1", "--duration", "1"]
    dry = tmp_path / "dry.json"
    simulator.server.ready_for_a_client()
    motions = simulator.server.log_text().count("Received Move command")
    assert main([*common, "--dry-run", "--json", str(dry)]) == 0
    simulator.server.ready_for_a_client()
    assert simulator.server.log_text().count("Received Move command") == motions  # none sent
    printed = capsys.readouterr().out
    assert "nothing was sent" in printed and "step_median_us" in printed
    values = json.loads(dry.read_text())
    assert values["dry_run"] and values["all_finite"]
    assert 0 < values["step_median_us"] <= values["step_p99_us"] <= values["step_max_us"]
    assert values["predicted_max_position_error_mm"] < REHEARSED_MAX_ERROR_MM
    ran = tmp_path / "run.json"
    cycles = tmp_path / "run.npz"
    assert main([*common, "--quiet", "--json", str(ran), "--log", str(cycles)]) == 0
    summary = json.loads(ran.read_text())
    assert simulator.server.log_text().count("Received Move command") == motions + 1
    assert summary["ok"] and summary["stop_reason"] == COMPLETED and summary["motion_finished"]
    timing = ["period_mean_ms", "period_median_ms", "period_p99_ms", "period_max_ms"]
    timing += ["step_median_us", "step_p99_us", "step_max_us", "missed_cycles", "overruns"]
    assert all(summary[key] >= 0 for key in timing), summary  # the loop's timing is reported
    # the accuracy is the test above's; here: the arm followed the circle (1 s, on the ramp)
    # for the robot's 1 s of 1 ms cycles: those we answered and those we missed (how many
    # we miss depends on the machine's load, which a test may not)
    covered = summary["cycles"] + summary["missed_cycles"]
    assert covered >= 980 and summary["max_position_error_mm"] < 50.0, summary
    record = np.load(cycles)
    assert (~record["ramping"]).sum() == summary["cycles"] and record["sent"].shape[1] == 7
    assert capsys.readouterr().out == ""
