"""The state at the time the command will act: prediction over the commands in flight.

Over topics, a command computed from the joint state stamped t_k does not act at t_k.
A ros2_control hardware loop reads the state, runs its controllers and writes the
commands once per cycle; a command that arrives during cycle k is written at the next
cycle's write and held over it (zero-order hold). With the round trip shorter than one
period (measured: ``benchmarks/bench_ros.py``), the command computed from the state of
t_k acts over [t_{k+1}, t_{k+2}], while the command computed from t_{k-1} acts over
[t_k, t_{k+1}]: a delay of d = 1 period.

The controller therefore steps with the state predicted at t_{k+d}: the controller's
own model (:class:`~cartesian_lq.simulation.Plant` on the model arm, the same
integrator and actuator limits) integrated from the measured (q, q̇) over the d
commands already sent and not yet acting, oldest first, and the reference is sampled at
t_{k+d}. On the model the prediction is exact (``tests/test_ros_messages.py``); on a
real arm its error is the model error over d periods. d = 0 is the plain controller
(a lock-step simulation, or a hardware interface that writes the command as soon as it
arrives).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from ..actuators import Actuators
from ..arm import Arm
from ..simulation import Plant

__all__ = ["PREDICTION_SUBSTEPS", "StatePredictor"]

PREDICTION_SUBSTEPS = 2
"""RK4 steps per period of the prediction (as :func:`~cartesian_lq.simulation.simulate`)."""


class StatePredictor:
    """(q, q̇) at t + d dt from (q, q̇) at t and the d commands in flight.

    Args:
        arm: the controller's model arm.
        dt: the control period [s].
        delay_periods: d, the periods a command takes to act, >= 0.
        actuators: the actuator model (default the arm's).
    """

    def __init__(
        self, arm: Arm, dt: float, delay_periods: int, actuators: Actuators | None = None
    ) -> None:
        self.dt = float(dt)
        self.delay_periods = int(delay_periods)
        self._plant = Plant(arm, actuators) if self.delay_periods else None
        self._in_flight: deque[np.ndarray] = deque(maxlen=max(self.delay_periods, 1))
        self._zero = np.zeros(arm.nv)

    @property
    def horizon(self) -> float:
        """The prediction time d dt [s]."""
        return self.delay_periods * self.dt

    def reset(self) -> None:
        """Forget the commands in flight (taken as zero until d new ones are sent)."""
        self._in_flight.clear()

    def sent(self, command: np.ndarray) -> None:
        """Record a command just published (it acts d periods from now).

        Args:
            command: the command published, shape (nv,) [N m].
        """
        if self.delay_periods:
            self._in_flight.append(np.array(command, dtype=float))

    def predict(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, q̇) predicted d periods ahead (the inputs themselves for d = 0).

        Args:
            q: measured configuration, shape (nq,) [rad].
            v: measured joint velocity, shape (nv,) [rad/s].

        Returns:
            Arrays (nq,), (nv,); non-finite if the model's motion diverged.
        """
        if self._plant is None:
            return q, v
        missing = self.delay_periods - len(self._in_flight)
        commands = [self._zero] * missing + list(self._in_flight)
        for command in commands:
            q, v = self._plant.integrate(q, v, command, self.dt, PREDICTION_SUBSTEPS)
        return q, v
