"""The controller node against the simulated arm node, over DDS on localhost.

Each test has its own ROS context (:class:`cartesian_lq.ros.Session`) on a domain id of
its own, and discovery limited to localhost. The accuracy is asserted in lock-step (the
simulated arm advances one period per command, on a simulated clock), where the ROS run
is the closed loop of :func:`cartesian_lq.simulate` whatever the machine's speed: the
two are compared sample by sample. The real-time run is judged by counting messages
with generous bounds only (its timing is the machine's).
"""

from __future__ import annotations

import json
import os
import time

import numpy as np
from conftest import cached_arm, require_optional

require_optional("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import Vector3Stamped  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import QoSProfile  # noqa: E402

import cartesian_lq as cl  # noqa: E402
from cartesian_lq.references import Circle  # noqa: E402
from cartesian_lq.ros import CartesianLQNode, Session, SimulatedArmNode  # noqa: E402
from cartesian_lq.ros.messages import path_message, path_reference  # noqa: E402
from cartesian_lq.ros.parameters import parameter_overrides  # noqa: E402

DT = 0.004
"""The control and physics period of these runs [s] (250 Hz, the node's default)."""

DURATION = 2.0
"""The circle's run [s]."""

TRACKING_TOLERANCE = 0.2e-3
"""Largest tip error over the lock-step circle [m]: twice the 0.11 mm the same loop
tracks in :func:`cartesian_lq.simulate` (the moving reference model's residual lag at
dt = 4 ms with the default weights), so that only a broken loop fails it."""

SAME_RUN = 1e-9
"""Lock-step against simulate(): largest difference of q [rad] and u [N m], i.e. the
same arithmetic (measured: 7e-16 rad and 6e-12 N m)."""


def domain(offset: int) -> int:
    """A domain id of this process's own, 1..100 (ROS's default port mapping allows 101)."""
    return 1 + (os.getpid() * 3 + offset) % 100


def wait_for(condition, timeout: float, step: float = 0.01) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(step)
    return bool(condition())


def circle_on(arm):
    tip = arm.frame_placement(arm.q_nominal)
    circle = Circle(tip.translation - [0.05, 0.0, 0.0], radius=0.05, period=2.0, ramp_time=0.5)
    return circle.with_orientation(tip.rotation)


def test_the_node_tracks_a_5_cm_circle_against_the_simulated_arm_in_lock_step():
    arm = cached_arm("ur5")
    circle = circle_on(arm)
    # the path as a user would send it: 10 ms poses stamped on the simulated clock from 0
    path = path_message(circle, np.arange(0.0, DURATION + 0.2, 0.01), arm.base)
    steps = round(DURATION / DT)
    session = Session(domain_id=domain(0))
    try:
        controller = session.add(
            CartesianLQNode(
                context=session.context,
                parameter_overrides=parameter_overrides(
                    {"arm": "ur5", "dt": DT, "delay_periods": 0, "diagnostics_period": 0.2}
                ),
            )
        )
        simulated = session.add(
            SimulatedArmNode(
                context=session.context,
                record=True,
                parameter_overrides=parameter_overrides(
                    {"arm": "ur5", "mode": "lockstep", "period": DT, "max_steps": steps}
                ),
            )
        )
        listener = session.add(Node("listener", context=session.context))
        errors: list[Vector3Stamped] = []
        diagnostics: list[DiagnosticArray] = []
        listener.create_subscription(
            Vector3Stamped, "/cartesian_lq/tracking_error", errors.append, QoSProfile(depth=100)
        )
        listener.create_subscription(DiagnosticArray, "/diagnostics", diagnostics.append, 10)
        publisher = listener.create_publisher(Path, "/cartesian_lq/reference_path", 10)
        session.start()
        assert wait_for(lambda: publisher.get_subscription_count() > 0, 10.0)
        publisher.publish(path)
        assert wait_for(lambda: controller.reference is not None, 10.0), "no path received"
        assert controller.reference.source == "path"
        simulated.start()
        assert wait_for(lambda: not simulated.running, 50.0), "the lock-step run did not end"
        assert simulated.failure is None, simulated.failure
        wait_for(lambda: len(errors) >= steps and diagnostics, 2.0)
        record = simulated.record()
    finally:
        assert session.close(), "the spin thread did not end"
    # a clean shutdown: no callback raised, the context is down, the thread ended
    assert not session.errors, session.errors
    assert not session.context.ok() and not session.running

    # message counts: one state, one command per period, nothing refused or lost
    stats = controller.statistics
    assert simulated.steps == steps
    assert stats.steps == steps and simulated.commands_received == steps
    assert stats.states_rejected == stats.steps_failed == stats.references_rejected == 0
    assert simulated.commands_rejected == 0
    assert len(errors) >= 0.9 * steps, f"{len(errors)} tracking errors of {steps}"
    assert diagnostics, "no diagnostics received"
    values = {kv.key: kv.value for kv in diagnostics[-1].status[0].values}
    assert values["reference"] == "path" and values["steps failed"] == "0"

    # the same closed loop in-process, on the path the node received
    reference = path_reference(path, arm.base).reference
    model = controller.controller.with_weights()
    substeps = simulated.settings.integration_steps  # 8: 0.5 ms steps, as simulate at 1 kHz
    offline = cl.simulate(
        arm, model, reference, arm.q_nominal, duration=DURATION, substeps=substeps
    )
    np.testing.assert_allclose(record["t"], offline.t, atol=1e-12)
    assert np.abs(record["q"] - offline.q).max() <= SAME_RUN
    assert np.abs(record["command"] - offline.command).max() <= SAME_RUN

    # the tracking error of the ROS run itself, from its record
    tips = np.array([arm.frame_placement(q).translation for q in record["q"]])
    wanted = reference.evaluate(record["t"])[0]
    error = np.linalg.norm(tips - wanted, axis=1).max()
    assert error <= TRACKING_TOLERANCE, f"{error * 1e3:.3f} mm > {TRACKING_TOLERANCE * 1e3} mm"
    # the published error is the controller's Δx of the same run (the state's stamp order)
    published = np.array([[e.vector.x, e.vector.y, e.vector.z] for e in errors])
    assert np.linalg.norm(published, axis=1).max() <= TRACKING_TOLERANCE


def test_in_real_time_the_messages_flow_and_a_silent_controller_times_out_to_zero():
    period, run = 0.004, 1.5
    session = Session(domain_id=domain(1))
    try:
        controller = session.add(
            CartesianLQNode(
                context=session.context,
                parameter_overrides=parameter_overrides(
                    {"arm": "ur5", "dt": period, "delay_periods": 1}
                ),
            )
        )
        simulated = session.add(
            SimulatedArmNode(
                context=session.context,
                parameter_overrides=parameter_overrides(
                    {"arm": "ur5", "period": period, "command_timeout": 0.05}
                ),
            )
        )
        session.start()
        simulated.start()
        time.sleep(run)
        steps, commands = simulated.steps, simulated.commands_received
        # the controller goes silent: the arm's side must drop to zero effort
        session.executor.remove_node(controller)
        assert wait_for(lambda: simulated.timeouts > 0, 5.0), "no timeout to zero effort"
    finally:
        assert session.close()
    assert not session.errors, session.errors
    assert simulated.failure is None, simulated.failure
    # generous bounds: the rates are the machine's, and a busy machine serves a fraction
    # of the nominal periods and answers a fraction of the states
    nominal = run / period
    assert steps >= 0.1 * nominal, f"{steps} physics periods in {run} s of {nominal:.0f}"
    assert commands >= 10, f"{commands} commands for {steps} states"
    # at most one command per state, and every command received was sent
    assert commands <= controller.statistics.steps <= steps + 1
    assert controller.statistics.steps_failed == 0
    assert controller.reference is not None and controller.reference.source == "hold"


# ------------------------------------------------------------------- the command line
def test_cartesian_lq_ros_runs_both_nodes_in_lock_step_and_passes_ros_args(tmp_path):
    from cartesian_lq.apps.cli import main

    summary_file = tmp_path / "ros.json"
    options = ["--mode", "lockstep", "--duration", "1.5", "--quiet", "--domain-id", str(domain(2))]
    ros_args = ["--ros-args", "-p", "dt:=0.005", "-p", "period:=0.005"]
    code = main(["ros", "both", "ur5", *options, "--json", str(summary_file), *ros_args])
    assert code == 0
    summary = json.loads(summary_file.read_text())
    controller, simulated = summary["controller"], summary["sim"]
    assert controller["dt"] == 0.005 and simulated["period"] == 0.005  # from --ros-args
    assert controller["delay_periods"] == 0  # lock-step: no delay to predict over
    assert simulated["mode"] == "lockstep" and simulated["failure"] is None
    assert simulated["steps"] > 0 and controller["steps"] >= simulated["steps"]
    assert simulated["commands_received"] >= simulated["steps"]
    assert controller["steps_failed"] == controller["states_rejected"] == 0


def test_cartesian_lq_ros_without_an_arm_says_what_to_give(capsys):
    from cartesian_lq.apps.cli import main

    code = main(["ros", "controller", "--domain-id", str(domain(3)), "--duration", "0.5"])
    assert code == 2
    error = capsys.readouterr().err.strip()
    assert error.startswith("cartesian-lq: error:") and "\n" not in error
    assert "robot_description" in error and "arm" in error


def test_the_launch_file_uses_only_options_the_command_line_knows():
    import ast
    from importlib.resources import files

    from cartesian_lq.apps.cli import build_parser

    source = (files("cartesian_lq.ros") / "launch" / "cartesian_lq.launch.py").read_text()
    tree = ast.parse(source)
    functions = {node.name for node in tree.body if isinstance(node, ast.FunctionDef)}
    assert "generate_launch_description" in functions
    options = {
        node.value
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant) and isinstance(node.value, str)
        if node.value.startswith("--") and node.value != "--ros-args"
    }
    roles = {
        node.value
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant) and node.value in ("controller", "sim", "both")
    }
    parser = build_parser()
    ros = parser._subparsers._group_actions[0].choices["ros"]  # type: ignore[union-attr]
    known = {option for action in ros._actions for option in action.option_strings}
    assert options and options <= known | {"--params-file"}, options - known
    assert roles == {"controller", "sim"}


def test_the_servo_callback_refuses_bad_states_and_references_without_raising():
    """Also: the node's limits parameter reaches the controller (its limits='all')."""
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState

    arm = cached_arm("ur5")
    with Session(domain_id=domain(4)) as session:
        node = session.add(
            CartesianLQNode(
                context=session.context,
                parameter_overrides=parameter_overrides({"arm": "ur5", "limits": "all"}),
            )
        )
        assert node.controller.limits.mode == "all"
        state = JointState()
        state.name = list(arm.joint_names[:-1])  # the wrist's last joint missing
        state.position = [0.0] * 5
        state.velocity = [0.0] * 5
        node._on_state(state)
        state.name = list(arm.joint_names)
        state.position = [*arm.q_nominal[:-1].tolist(), float("nan")]
        state.velocity = [0.0] * 6
        node._on_state(state)
        pose = PoseStamped()
        pose.header.frame_id = "world"
        pose.pose.orientation.w = 1.0
        node._on_pose(pose)
        assert node.statistics.states_rejected == 2
        assert node.statistics.references_rejected == 1
        assert node.statistics.steps == 0 and node.reference is None
        state.position = arm.q_nominal.tolist()
        node._on_state(state)  # a good state: a step, holding the pose of this state
        assert node.statistics.steps == 1 and node.reference.source == "hold"
        status = node.diagnostic_status()
        values = {kv.key: kv.value for kv in status.values}
        assert values["states rejected"] == "2" and values["references rejected"] == "1"
        assert values["limited steps"] == "0"  # holding still: no speed or position limit
    assert not session.errors
