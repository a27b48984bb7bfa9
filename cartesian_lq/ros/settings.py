"""The controller node's settings (its ROS parameters) and what they build.

Kept apart from the node so that the arm and the controller a parameter set gives can be
built and checked without a ROS context. The parameters, by name (all optional but one
of ``robot_description`` and ``arm``):

=====================  ================  ==============================================
parameter              type              meaning
=====================  ================  ==============================================
robot_description      string            the URDF text, as ROS users pass it
arm                    string            or: a catalog name or a URDF path
base, tip              string            chain's base and tip links (default the
                                         URDF's root and the loader's tip)
joints                 string array      the command's joint order (the forward
                                         command controller's ``joints``)
controller_name        string            publishes ``/<controller_name>/commands``
joint_states_topic     string            the arm's ``JointState`` topic
dt                     double [s]        control period of the model, = the period of
                                         the arm's joint states
riccati                string            ``warm``, ``exact`` or ``preview``
iterations             integer           warm passes per sample
horizon                integer           preview horizon [samples]
feedforward            string            ``accelerating``, ``moving`` or ``paper``
                                         (default the controller's for the scheme)
coordinates            string            ``pose``, ``position``, ``planar`` (default
                                         from the arm)
weights                string            ``bryson`` (the tolerances of
                                         ``defaults.default_weights``) or ``tuned``
                                         (``tuning.tune_weights`` on the default
                                         circle at the nominal configuration)
task_weight, ...       double array      explicit Q11, Q22, P (``task_weight``,
                                         ``velocity_weight``, ``torque_weight``):
                                         replace the rule's where given
target_error           double [m]        the tuning's target
limits                 string            the controller's ``limits=`` (``off``,
                                         ``torque``, ``all``; default the
                                         controller's), where the library has it
delay_periods          integer           control periods a command takes to act
                                         (predicted over, see :mod:`.prediction`)
extrapolation          double [s]        a pose stream's extrapolation
diagnostics_period     double [s]        period of ``/diagnostics``
=====================  ================  ==============================================
"""

from __future__ import annotations

import inspect
import math
import tempfile
import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .._checks import choice, positive_float
from ..apps.settings import FEEDFORWARDS, model_from_options, scheme_from_options
from ..arm import Arm
from ..catalog import load_arm
from ..controller import CartesianLQController
from ..defaults import (
    DEFAULT_PERIOD,
    SIZE_FRACTION,
    arm_reach,
    default_extra,
    default_weights,
    make_trajectory,
    task_coordinates,
)
from ..errors import ParameterError
from ..tuning import TARGET_ERROR, tune_weights
from ..weights import Weights
from .messages import JointOrder
from .stream import DEFAULT_EXTRAPOLATION

__all__ = [
    "DEFAULT_PERIOD_TOPICS",
    "SIMULATION_STEP",
    "WEIGHT_RULES",
    "Built",
    "ControllerSettings",
    "SimulatedArmSettings",
    "load_description",
    "load_robot",
    "weights_summary",
]

DEFAULT_PERIOD_TOPICS = 0.004
"""The default control period over topics [s] (250 Hz): the rate this machine's topic loop
sustained (``benchmarks/bench_ros.py``, README "ROS 2"); 1 kHz is the libfranka runner's."""

SIMULATION_STEP = 5e-4
"""Largest integration step of the simulated arm [s] (``simulate``'s at 1 kHz, 2 substeps)."""

WEIGHT_RULES = ("bryson", "tuned")
"""The ``weights`` parameter: ``default_weights`` as they are, or tuned to a rehearsal."""


def load_description(
    robot_description: str, *, base: str | None = None, tip: str | None = None
) -> Arm:
    """An :class:`Arm` from URDF text (the ``robot_description`` parameter).

    The text is written to a temporary file for the loader and the file removed; mesh
    files the description names need not exist (the dynamics use none).

    Args:
        robot_description: the URDF text.
        base: the chain's base link; default the URDF's root.
        tip: the chain's tip; default the loader's choice.

    Raises:
        URDFError, FrameNotFoundError, ChainError...: see :func:`load_arm`.
    """
    with tempfile.TemporaryDirectory(prefix="cartesian_lq_ros_") as folder:
        path = Path(folder) / "robot_description.urdf"
        path.write_text(robot_description)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", category=UserWarning)  # meshes: not needed
            return load_arm(path, base=base, tip=tip)


def load_robot(robot_description: str, arm: str, base: str, tip: str) -> Arm:
    """The arm of URDF text, else of a catalog name or URDF path ("" for a default).

    Args:
        robot_description: URDF text, or "".
        arm: a catalog name or a URDF path, or "" (used without URDF text).
        base: the chain's base link, or "".
        tip: the chain's tip, or "".

    Raises:
        ParameterError: neither given.
        MissingDynamicsError: the arm has no masses (:meth:`Arm.require_dynamics`).
    """
    if not robot_description and not arm:
        raise ParameterError(
            "give the arm: the robot_description parameter (URDF text) or arm "
            "(a catalog name or a URDF path)"
        )
    if robot_description:
        loaded = load_description(robot_description, base=base or None, tip=tip or None)
    else:
        loaded = load_arm(arm, base=base or None, tip=tip or None)
    loaded.require_dynamics()
    return loaded


@dataclass(frozen=True)
class Built:
    """What a :class:`ControllerSettings` builds.

    Attributes:
        arm: the arm model.
        controller: the controller.
        joints: the joint order of states and commands.
        tuning: the tuning's summary (``Tuning.as_dict``) when ``weights = "tuned"``.
    """

    arm: Arm
    controller: CartesianLQController
    joints: JointOrder
    tuning: dict[str, object] | None


@dataclass(frozen=True)
class ControllerSettings:
    """The controller node's parameters, checked.

    Attributes:
        robot_description: the URDF text, as ROS users pass it.
        arm: or: a catalog name or a URDF path.
        base: the chain's base link (default the URDF's root).
        tip: the chain's tip link (default the loader's choice).
        joints: the command's joint order (the forward command controller's ``joints``).
        controller_name: publishes ``/<controller_name>/commands``.
        joint_states_topic: the arm's ``JointState`` topic.
        dt: control period of the model [s], the period of the arm's joint states.
        riccati: ``warm``, ``exact`` or ``preview``.
        iterations: warm passes per sample.
        horizon: preview horizon [samples].
        feedforward: ``accelerating``, ``moving`` or ``paper`` (default the controller's).
        coordinates: ``pose``, ``position``, ``planar`` (default from the arm).
        weights: ``bryson`` or ``tuned`` (see the module docstring).
        task_weight: explicit Q11, replacing the rule's where given.
        velocity_weight: explicit Q22, replacing the rule's where given.
        torque_weight: explicit P, replacing the rule's where given.
        target_error: the tuning's target [m].
        limits: the controller's ``limits=`` (``off``, ``torque``, ``all``).
        delay_periods: control periods a command takes to act (predicted over).
        extrapolation: a pose stream's extrapolation [s].
        diagnostics_period: period of the diagnostics messages [s].

    Raises:
        ParameterError: neither ``robot_description`` nor ``arm``, an unknown option,
            a non-positive dt, negative delay, iterations or horizon.
    """

    robot_description: str = ""
    arm: str = ""
    base: str = ""
    tip: str = ""
    joints: tuple[str, ...] = ()
    controller_name: str = "effort_controller"
    joint_states_topic: str = "/joint_states"
    dt: float = DEFAULT_PERIOD_TOPICS
    riccati: str = "warm"
    iterations: int = 2
    horizon: int = 0
    feedforward: str = ""
    coordinates: str = ""
    weights: str = "bryson"
    task_weight: tuple[float, ...] = ()
    velocity_weight: tuple[float, ...] = ()
    torque_weight: tuple[float, ...] = ()
    target_error: float = TARGET_ERROR
    limits: str = ""
    delay_periods: int = 1
    extrapolation: float = DEFAULT_EXTRAPOLATION
    diagnostics_period: float = 0.1

    def __post_init__(self) -> None:
        if not self.robot_description and not self.arm:
            raise ParameterError(
                "give the arm: the robot_description parameter (URDF text) or arm "
                "(a catalog name or a URDF path)"
            )
        positive_float("dt", self.dt)
        positive_float("target_error", self.target_error)
        positive_float("extrapolation", self.extrapolation)
        positive_float("diagnostics_period", self.diagnostics_period)
        choice("riccati", self.riccati, ("warm", "exact", "preview"))
        if self.feedforward:
            choice("feedforward", self.feedforward, FEEDFORWARDS)
        choice("weights", self.weights, WEIGHT_RULES)
        if self.coordinates:
            choice("coordinates", self.coordinates, ("pose", "position", "planar"))
        for name in ("iterations", "horizon", "delay_periods"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ParameterError(f"{name} must be an integer >= 0, got {value!r}")
        if self.riccati == "preview" and self.horizon < 1:
            raise ParameterError(f"riccati 'preview' needs a horizon >= 1, got {self.horizon}")
        if not self.controller_name or "/" in self.controller_name.strip("/"):
            raise ParameterError(
                f"controller_name must be one name (the ros2_control controller's), got "
                f"{self.controller_name!r}"
            )

    @property
    def command_topic(self) -> str:
        """``/<controller_name>/commands``: the forward command controller's input."""
        return f"/{self.controller_name.strip('/')}/commands"

    def load_arm(self) -> Arm:
        """The arm of ``robot_description`` (or of ``arm``), with ``base`` and ``tip``."""
        return load_robot(self.robot_description, self.arm, self.base, self.tip)

    def build(self, arm: Arm | None = None) -> Built:
        """The arm (loaded unless given), its controller and the joint order.

        Args:
            arm: the arm; default loaded from the settings.
        """
        arm = self.load_arm() if arm is None else arm
        joints = JointOrder(arm.joint_names, self.joints or None)
        task = task_coordinates(arm, self.coordinates or None)
        extra = default_extra(arm, task, q0=arm.q_nominal)
        scheme = scheme_from_options(
            self.riccati,
            iterations=self.iterations if self.riccati != "preview" else None,
            horizon=self.horizon if self.riccati == "preview" else None,
        )
        model = model_from_options(self.feedforward or None, scheme)
        weights = default_weights(arm, task, extra)
        tuning = None
        if self.weights == "tuned":
            reference = make_trajectory(
                "circle", arm, arm.q_nominal, task, SIZE_FRACTION * arm_reach(arm), DEFAULT_PERIOD
            )
            tuned = tune_weights(
                arm,
                reference,
                arm.q_nominal,
                dt=self.dt,
                duration=DEFAULT_PERIOD,
                coordinates=task,
                extra=extra,
                weights=weights,
                target_error=self.target_error,
                riccati=scheme,
                model=model,
            )
            weights, tuning = tuned.controller.weights, tuned.as_dict()
        explicit = {
            name: np.array(values, dtype=float)
            for name, values in (
                ("task", self.task_weight),
                ("velocity", self.velocity_weight),
                ("torque", self.torque_weight),
            )
            if len(values)
        }
        if explicit:
            weights = replace(weights, **explicit)
        options: dict[str, object] = {}
        if self.limits:
            if "limits" not in inspect.signature(CartesianLQController).parameters:
                raise ParameterError(
                    f"limits={self.limits!r}: this cartesian_lq's controller has no limits option"
                )
            options["limits"] = self.limits
        controller = CartesianLQController(
            arm,
            coordinates=task,
            dt=self.dt,
            weights=weights,
            extra=extra,
            riccati=scheme,
            model=model,
            **options,  # type: ignore[arg-type]
        )
        return Built(arm, controller, joints, tuning)


def weights_summary(weights: Weights) -> dict[str, list[float]]:
    """The weights as lists (for the diagnostics and logs).

    Args:
        weights: the controller's weights.
    """
    return {
        name: np.atleast_1d(np.asarray(getattr(weights, name), dtype=float)).tolist()
        for name in ("task", "velocity", "torque", "extra", "joint_velocity")
    }


SIMULATION_MODES = ("realtime", "lockstep")
"""The simulated arm's clock: wall-clock periods, or one period per command received."""


@dataclass(frozen=True)
class SimulatedArmSettings:
    """The simulated arm node's parameters, checked.

    Attributes:
        robot_description, arm, base, tip: the arm, as for the controller.
        joints: the command's joint order (default the arm's).
        controller_name: subscribes ``/<controller_name>/commands``.
        joint_states_topic: publishes the ``JointState`` there.
        period: physics and publication period [s] (the hardware loop's).
        substeps: RK4 (or exponential RK4) steps per period; 0: the fewest that make
            each step at most :data:`SIMULATION_STEP` (that of ``simulate`` at 1 kHz).
        mode: ``realtime`` (a period per ``period`` of wall time) or ``lockstep``
            (a period per command received, stamps on a simulated clock from 0).
        command_timeout: realtime: a command older than this [s] is replaced by zero
            effort (the arm then falls under gravity, as a real one whose drives are
            released; a real one brakes).
        q0: start configuration, shape (nq,) [rad] (default the arm's nominal).
        max_steps: stop after this many periods (0: run until stopped).
        lockstep_timeout: lockstep: longest wait for a command [s] before the run stops.
    """

    robot_description: str = ""
    arm: str = ""
    base: str = ""
    tip: str = ""
    joints: tuple[str, ...] = ()
    controller_name: str = "effort_controller"
    joint_states_topic: str = "/joint_states"
    period: float = DEFAULT_PERIOD_TOPICS
    substeps: int = 0
    mode: str = "realtime"
    command_timeout: float = 0.05
    q0: tuple[float, ...] = ()
    max_steps: int = 0
    lockstep_timeout: float = 5.0

    def __post_init__(self) -> None:
        positive_float("period", self.period)
        positive_float("command_timeout", self.command_timeout)
        positive_float("lockstep_timeout", self.lockstep_timeout)
        choice("mode", self.mode, SIMULATION_MODES)
        for name, least in (("substeps", 0), ("max_steps", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise ParameterError(f"{name} must be an integer >= {least}, got {value!r}")

    @property
    def command_topic(self) -> str:
        """``/<controller_name>/commands``."""
        return f"/{self.controller_name.strip('/')}/commands"

    @property
    def integration_steps(self) -> int:
        """The substeps per period (``substeps``, or the default's choice for 0)."""
        return self.substeps or max(1, math.ceil(self.period / SIMULATION_STEP - 1e-9))
