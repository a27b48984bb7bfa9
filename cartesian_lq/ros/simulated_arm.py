"""A simulated arm behind the topics of ros2_control's effort interface.

It publishes the arm's ``sensor_msgs/JointState`` (what ``joint_state_broadcaster``
publishes) and takes ``std_msgs/Float64MultiArray`` efforts on
``/<controller>/commands`` (what ``forward_command_controller`` with the effort
interface takes), so the controller node runs against it exactly as against a
ros2_control hardware interface. The physics is the project's plant
(:class:`~cartesian_lq.simulation.Plant`, eq. 1-2 with RK4 or exponential RK4 and the
actuator limits), one period at a time with the command held over it.

Two clocks (parameter ``mode``):

* ``realtime``: a thread runs the hardware loop of ros2_control, once per ``period``
  of wall time: publish the state of t_k (stamped with the ROS clock: read), take the
  latest command received (write; zero effort if none arrived for
  ``command_timeout``), integrate over the period. A command computed from the state
  of t_k arrives during period k and acts over period k+1: one period of delay when the
  round trip is shorter than the period.
* ``lockstep``: a period per command: once the controller is connected the state of
  t_0 is published, and each command received (in the executor's callback: no thread
  hand-over) is held over one period, integrated, and answered with the next state.
  The stamps are a simulated clock k · period from 0. The run is then the closed loop
  of :func:`~cartesian_lq.simulation.simulate` (same plant, same zero-order hold, no
  delay), whatever the machine's speed: what the tests assert.
"""

from __future__ import annotations

import threading
import time
from collections import deque

import numpy as np
from rclpy.node import Node
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from ..simulation import Plant
from .messages import JointOrder, MessageError
from .parameters import declare_settings
from .settings import SimulatedArmSettings, load_robot

__all__ = ["SimulatedArmNode"]

MATCH_POLL = 0.01
"""Lockstep: how often the loop checks that the controller is connected [s]."""


class SimulatedArmNode(Node):
    """The simulated arm (parameters: :class:`~cartesian_lq.ros.settings.SimulatedArmSettings`).

    Args:
        name: the node's name.
        record: keep every period's (t, q, q̇, command) for :meth:`record`.
        **node_options: passed to :class:`rclpy.node.Node` (``context``,
            ``parameter_overrides``, ``cli_args``, ``namespace``).

    Attributes:
        settings: the parameters read.
        arm: the simulated arm.
        steps: periods integrated so far.
        commands_received: command messages accepted.
        commands_rejected: command messages of the wrong size or not finite.
        timeouts: periods integrated with zero effort because the command was too old.
        round_trips: real time: for each command, the wall time since the latest state
            was published [s] (the round trip when it is shorter than the period, else
            a lower bound of it: a command carries no stamp to match it to its state).
        failure: why the loop stopped early (lockstep timeout, divergence), else None.
    """

    def __init__(self, name: str = "simulated_arm", *, record: bool = False, **node_options):
        super().__init__(name, **node_options)
        self.settings = declare_settings(self, SimulatedArmSettings)
        s = self.settings
        self.arm = load_robot(s.robot_description, s.arm, s.base, s.tip)
        self.joints = JointOrder(self.arm.joint_names, s.joints or None)
        self.plant = Plant(self.arm)
        self._q = self.arm.check_configuration(s.q0 or self.arm.q_nominal, "q0").copy()
        self._v = np.zeros(self.arm.nv)
        self._command = np.zeros(self.arm.nv)
        self._command_time = -np.inf  # perf_counter of the last command
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.steps = 0
        self.commands_received = 0
        self.commands_rejected = 0
        self.timeouts = 0
        self.round_trips: deque[float] = deque(maxlen=100_000)
        self._published_at = 0.0
        self.failure: str | None = None
        self._record: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] | None = (
            [] if record else None
        )
        qos = QoSProfile(depth=1)
        self._publisher = self.create_publisher(JointState, s.joint_states_topic, qos)
        self._subscription = self.create_subscription(
            Float64MultiArray, s.command_topic, self._on_command, qos
        )
        self.plant.integrate(self._q, self._v, self._command, s.period, 1)  # warm up
        self._thread = threading.Thread(target=self._loop, name=f"{name}-physics", daemon=True)
        self._started = False
        self._done = threading.Event()
        self._waiting_since = 0.0
        self._timers: list = []
        self.get_logger().info(
            f"simulating {self.arm.name} ({self.arm.nv} joints), {s.mode} at "
            f"{1.0 / s.period:g} Hz: state on {s.joint_states_topic}, efforts on "
            f"{s.command_topic}"
        )

    # ------------------------------------------------------------------ control
    def start(self) -> None:
        """Start the physics (the node's executor must spin for commands)."""
        if self._started or self._stop.is_set():
            return
        self._started = True
        if self.settings.mode == "lockstep":
            self._timers.append(self.create_timer(MATCH_POLL, self._lockstep_begin))
        else:
            self._thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        """Stop the physics and wait for it (called by ``Session.close``).

        Args:
            timeout: how long to wait for the physics thread [s].
        """
        self._stop.set()
        self._done.set()
        for timer in self._timers:
            timer.cancel()
        if self._thread.is_alive():
            self._thread.join(timeout)

    @property
    def running(self) -> bool:
        """Whether the physics runs (started, not stopped, not finished)."""
        if self.settings.mode == "lockstep":
            return self._started and not self._done.is_set()
        return self._thread.is_alive()

    @property
    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """The current (q, q̇), copies, shapes (nq,), (nv,)."""
        with self._lock:
            return self._q.copy(), self._v.copy()

    def record(self) -> dict[str, np.ndarray]:
        """Every period so far (with ``record=True``), as arrays.

        Returns:
            ``t`` (K,) [s], ``q`` (K, nq), ``v`` (K, nv), ``command`` (K, nv) [N m]: the
            effort held over the period after t, in the arm's order.
        """
        rows = list(self._record or [])
        if not rows:
            empty = np.zeros((0, self.arm.nv))
            return {"t": np.zeros(0), "q": empty, "v": empty, "command": empty}
        return {
            "t": np.array([row[0] for row in rows]),
            "q": np.array([row[1] for row in rows]),
            "v": np.array([row[2] for row in rows]),
            "command": np.array([row[3] for row in rows]),
        }

    # ---------------------------------------------------------------- callbacks
    def _on_command(self, message: Float64MultiArray) -> None:
        try:
            command = self.joints.from_command_order(message.data)
        except MessageError as error:
            self.commands_rejected += 1
            self.get_logger().error(f"command refused: {error}", throttle_duration_sec=1.0)
            return
        with self._lock:
            self._command = command
            self._command_time = time.perf_counter()
            self.commands_received += 1
            if self.settings.mode == "realtime":
                self.round_trips.append(self._command_time - self._published_at)
        if self.settings.mode == "lockstep" and self.running:
            self._lockstep_step(command)

    # -------------------------------------------------------------------- loop
    def _loop(self) -> None:
        try:
            self._realtime()
        except Exception as error:  # the loop must end cleanly, and say why
            if self._stop.is_set() or not self.context.ok():
                return  # shut down while publishing (Ctrl-C, the context closed): no failure
            self.failure = f"{type(error).__name__}: {error}"

    def _publish(self, stamp: float, effort: np.ndarray) -> None:
        q, v = self.state
        message = self.joints.state_message(q, v, effort, stamp)
        self._published_at = time.perf_counter()
        self._publisher.publish(message)

    def _advance(self, stamp: float, command: np.ndarray) -> bool:
        s = self.settings
        applied, _ = self.plant.actuators.saturate(command)
        q, v = self.plant.integrate(self._q, self._v, applied, s.period, s.integration_steps)
        if self._record is not None:
            self._record.append((stamp, self._q.copy(), self._v.copy(), applied.copy()))
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            self.failure = f"the simulated motion diverged at t = {stamp:.4f} s"
            return False
        with self._lock:
            self._q, self._v = q, v
        self.steps += 1
        return not (s.max_steps and self.steps >= s.max_steps)

    def _realtime(self) -> None:
        s = self.settings
        clock = self.get_clock()
        deadline = time.perf_counter()
        effort = np.zeros(self.arm.nv)
        while not self._stop.is_set():
            stamp = clock.now().nanoseconds * 1e-9
            self._publish(stamp, effort)  # read
            with self._lock:  # write: the latest command, or zero if it is too old
                fresh = time.perf_counter() - self._command_time <= s.command_timeout
                effort = self._command.copy() if fresh else np.zeros(self.arm.nv)
            if not fresh and self.commands_received:
                self.timeouts += 1
            if not self._advance(stamp, effort):
                return
            deadline += s.period
            pause = deadline - time.perf_counter()
            if pause > 0.0:
                self._stop.wait(pause)
            else:  # late: do not try to catch up with a burst of periods
                deadline = time.perf_counter()

    def _lockstep_begin(self) -> None:
        """Timer: once the controller is connected both ways, publish the state of t_0."""
        if not (
            self._publisher.get_subscription_count() and self._subscription.get_publisher_count()
        ):
            return
        self._timers[0].cancel()
        self._waiting_since = time.perf_counter()
        self._publish(0.0, np.zeros(self.arm.nv))
        self._timers.append(self.create_timer(0.1, self._lockstep_watchdog))

    def _lockstep_step(self, command: np.ndarray) -> None:
        """A command: hold it over one period, integrate, publish the next state."""
        stamp = self.steps * self.settings.period
        try:
            going = self._advance(stamp, command)
        except Exception as error:  # a callback never raises: the run ends, saying why
            self.failure, going = f"{type(error).__name__}: {error}", False
        if not going:
            self._done.set()
            return
        self._waiting_since = time.perf_counter()
        applied, _ = self.plant.actuators.saturate(command)
        self._publish(self.steps * self.settings.period, applied)

    def _lockstep_watchdog(self) -> None:
        """Timer: a lock-step run whose controller stopped answering ends, saying so."""
        if self._done.is_set():
            return
        waited = time.perf_counter() - self._waiting_since
        if waited > self.settings.lockstep_timeout:
            self.failure = (
                f"lockstep: no command within {self.settings.lockstep_timeout:g} s of the "
                f"state at t = {self.steps * self.settings.period:.4f} s"
            )
            self._done.set()
