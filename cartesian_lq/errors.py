"""Exceptions raised by cartesian_lq.

Every error derives from :class:`CartesianLQError` and from the built-in exception it
is a case of, so ``except ValueError`` keeps working for callers that do not know this
library. Messages say what was expected and what was given.
"""

from __future__ import annotations

from collections.abc import Iterable


class CartesianLQError(Exception):
    """Base class of every error raised by cartesian_lq."""


class URDFNotFoundError(CartesianLQError, FileNotFoundError):
    """A URDF file (or a mesh needed for control) does not exist."""


class URDFError(CartesianLQError, ValueError):
    """A URDF file cannot be parsed or describes no usable arm."""


class DescriptionFormatError(URDFError):
    """A file is none of the descriptions the library reads (URDF, xacro, MJCF)."""


class XacroError(URDFError):
    """A xacro file cannot be expanded (an unknown argument, a macro error, bad YAML...)."""


class PackageNotFoundError(URDFNotFoundError):
    """A ROS package named by ``$(find pkg)`` or ``package://pkg/...`` is nowhere found.

    Args:
        message: the one-line message.
        package: the package's name.

    Attributes:
        package: the package's name.
    """

    def __init__(self, message: str, package: str) -> None:
        self.package = package
        super().__init__(message)


class MJCFError(URDFError):
    """An MJCF (MuJoCo XML) file cannot be read or describes no usable arm."""


class UnknownRobotError(CartesianLQError, LookupError):
    """A catalog name is neither in the catalog nor a path to a file."""


class FrameNotFoundError(CartesianLQError, LookupError):
    """A frame or link name does not exist in the model.

    Attributes:
        name: The name that was asked for.
        available: The names that do exist.
    """

    def __init__(self, name: str, available: Iterable[str], what: str = "frame") -> None:
        self.name = name
        self.available = sorted(set(available))
        shown = ", ".join(self.available[:40])
        more = "" if len(self.available) <= 40 else f", ... ({len(self.available)} in all)"
        super().__init__(f"unknown {what} {name!r}; the {what}s that exist are: {shown}{more}")

    def __str__(self) -> str:  # LookupError would otherwise quote the message
        return str(self.args[0])


class AmbiguousTipError(CartesianLQError, ValueError):
    """The description holds several arms below the base and no tip was given.

    Args:
        message: the one-line message, listing the arms.
        candidates: each arm's tip and its number of arm joints.

    Attributes:
        candidates: each arm's tip and its number of arm joints, as (tip, count) pairs.
    """

    def __init__(self, message: str, candidates: Iterable[tuple[str, int]] = ()) -> None:
        self.candidates = tuple(candidates)
        super().__init__(message)


class ChainError(CartesianLQError, ValueError):
    """The base and tip do not form a serial chain (base not above tip, loops...)."""


class CoupledJointsError(ChainError):
    """Joints of the chain are coupled (an MJCF tendon or equality constraint).

    The chain's coordinates are then not independent, which eq. (1) assumes.
    """


class ShapeError(CartesianLQError, ValueError):
    """An array has the wrong shape."""


class NonFiniteError(CartesianLQError, ValueError):
    """An array contains NaN or infinity."""


class WeightError(CartesianLQError, ValueError):
    """A cost weight is negative, zero where it must be positive, or badly shaped."""


class ParameterError(CartesianLQError, ValueError):
    """A scalar parameter is out of its range (dt <= 0, iterations < 1, unknown option)."""


class ChartError(CartesianLQError, ValueError):
    """An unknown orientation chart was asked for."""


class NoStationarySolutionError(CartesianLQError, ValueError):
    """The LQ problem has no stationary (stabilising) solution as posed."""


class PreviewWindowError(CartesianLQError, ValueError):
    """A controller that takes a reference window got none, or one that is too short.

    A :class:`~cartesian_lq.controller.Preview` takes N + 1 samples, the next-sample
    estimate of the accelerating model (``Accelerating(estimate="next_sample")``) two.
    """


class MissingDynamicsError(CartesianLQError, ValueError):
    """The arm's description lacks what its dynamics need (a kinematic-only URDF).

    Raised by every use that needs M(q), n(q, q̇) and g(q) of eq. (1): the controller,
    the plants, the baselines, ``track`` and ``compare``. Loading, kinematics, charts
    and the viewer work without masses.

    Attributes:
        links: the links moved by the chain that have no mass and no inertia.
    """

    def __init__(self, message: str, links: Iterable[str] = ()) -> None:
        self.links = tuple(links)
        super().__init__(message)


class MasslessJointError(MissingDynamicsError):
    """A joint moves no inertia about its axis: M + J_a of eq. (1)-(2) is singular.

    Attributes:
        joints: the joints that span the null space of M + J_a.
        links: the links moved by the chain that have no mass and no inertia.
    """

    def __init__(self, message: str, joints: Iterable[str], links: Iterable[str] = ()) -> None:
        self.joints = tuple(joints)
        super().__init__(message, links)


class DivergedError(CartesianLQError, RuntimeError):
    """A simulated run became non-finite (the state diverged): it has no error to report."""


class MeshWarning(UserWarning):
    """Mesh files cannot be found: the arm is still controllable, only drawn without them."""


class UnknownEffortLimitWarning(UserWarning):
    """The URDF gives joints no effort limit (``effort="0"`` or none).

    Such joints are not saturated, and the default torque weights use a fallback scale
    (:func:`cartesian_lq.defaults.effort_scale`) instead of a limit.
    """
