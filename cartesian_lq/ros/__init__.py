"""The controller as a ROS 2 node, and a simulated arm behind the same topics (extra ``ros2``).

An interface package: it imports the library, nothing in the library imports it.

* :mod:`.controller_node`: :class:`CartesianLQNode`, ``JointState`` in, the reference as
  a pose stream, a stamped path or a multi-DOF trajectory in, efforts out on
  ``/<controller>/commands`` (ros2_control's forward command controller), diagnostics.
* :mod:`.simulated_arm`: :class:`SimulatedArmNode`, the project's plant behind those
  topics, in real time or in lock-step with the controller.
* :mod:`.messages`, :mod:`.stream`: messages to arrays and references.
* :mod:`.prediction`: the state over the delay of the command.
* :mod:`.settings`, :mod:`.parameters`: the nodes' parameters.
* :mod:`.session`: a context of its own, its executor and their shutdown order.
* ``launch/cartesian_lq.launch.py``: a launch description for ``ros2 launch``.
"""

from .controller_node import CartesianLQNode, ServoStatistics
from .messages import JointOrder, MessageError, TimedReference
from .session import Session
from .settings import ControllerSettings, SimulatedArmSettings
from .simulated_arm import SimulatedArmNode

__all__ = [
    "CartesianLQNode",
    "ControllerSettings",
    "JointOrder",
    "MessageError",
    "ServoStatistics",
    "Session",
    "SimulatedArmNode",
    "SimulatedArmSettings",
    "TimedReference",
]
