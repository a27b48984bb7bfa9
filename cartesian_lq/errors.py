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
    """The URDF has several leaf links and no tip was given."""


class ChainError(CartesianLQError, ValueError):
    """The base and tip do not form a serial chain (base not above tip, loops...)."""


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
    """A preview controller got no reference window, or one that is too short."""


class MeshWarning(UserWarning):
    """A visual mesh is missing: the arm is still controllable, only drawn without it."""
