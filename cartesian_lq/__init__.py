"""cartesian_lq: Cartesian trajectory tracking for URDF serial arms with stationary LQ control.

The public names below import their module on first use (:pep:`562`), so that
``import cartesian_lq`` (and the ``cartesian-lq`` command's ``--help``) loads neither
numba nor Pinocchio until a name that needs them is used. The errors import at once:
they need nothing. A submodule (``cartesian_lq.view``, ``cartesian_lq.controller``...)
is also imported on first attribute access.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from .errors import (
    AmbiguousTipError,
    CartesianLQError,
    ChainError,
    ChartError,
    CoupledJointsError,
    DescriptionFormatError,
    DivergedError,
    FrameNotFoundError,
    MasslessJointError,
    MeshWarning,
    MissingDynamicsError,
    MJCFError,
    NonFiniteError,
    NoStationarySolutionError,
    PackageNotFoundError,
    ParameterError,
    PreviewWindowError,
    ShapeError,
    UnknownEffortLimitWarning,
    UnknownRobotError,
    URDFError,
    URDFNotFoundError,
    WeightError,
    XacroError,
)

if TYPE_CHECKING:
    from .actuators import Actuators
    from .arm import Arm
    from .catalog import CATALOG, catalog_names, inspect_description, load_arm
    from .charts import ChartPolicy
    from .controller import (
        Accelerating,
        CartesianLQController,
        Exact,
        Moving,
        Paper,
        Preview,
        StepDiagnostics,
        Warm,
    )
    from .coordinates import JointPositions, RelativePosition, TaskCoordinates
    from .limits import Limits
    from .simulation import Plant, SensorNoise, SimulationResult, simulate
    from .weights import Weights

__version__ = "0.1.0"

_LAZY = {
    "Actuators": "actuators",
    "Arm": "arm",
    "CATALOG": "catalog",
    "catalog_names": "catalog",
    "load_arm": "catalog",
    "inspect_description": "catalog",
    "ChartPolicy": "charts",
    "CartesianLQController": "controller",
    "StepDiagnostics": "controller",
    "Paper": "controller",
    "Moving": "controller",
    "Accelerating": "controller",
    "Warm": "controller",
    "Exact": "controller",
    "Preview": "controller",
    "Limits": "limits",
    "JointPositions": "coordinates",
    "RelativePosition": "coordinates",
    "TaskCoordinates": "coordinates",
    "Plant": "simulation",
    "SensorNoise": "simulation",
    "SimulationResult": "simulation",
    "simulate": "simulation",
    "Weights": "weights",
}
"""The public names imported on first use, by the submodule that defines them (the same
names the ``TYPE_CHECKING`` block imports, for the type checkers)."""


def __getattr__(name: str) -> object:
    """Import a public name's module, or a submodule, on first use.

    Args:
        name: the attribute asked for.

    Returns:
        The public object, or the submodule ``cartesian_lq.<name>``.

    Raises:
        AttributeError: ``name`` is neither a public name nor a submodule.
    """
    module = _LAZY.get(name)
    if module is not None:
        value = getattr(importlib.import_module(f".{module}", __name__), name)
        globals()[name] = value  # the next access finds it without calling this
        return value
    if not name.startswith("_"):
        try:
            return importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as error:
            if error.name != f"{__name__}.{name}":
                raise  # the submodule exists and needs something missing
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    """The module's names, the lazy ones included."""
    return sorted({*globals(), *__all__})


__all__ = [
    "CATALOG",
    "Accelerating",
    "Actuators",
    "AmbiguousTipError",
    "Arm",
    "CartesianLQController",
    "CartesianLQError",
    "ChainError",
    "ChartError",
    "ChartPolicy",
    "CoupledJointsError",
    "DescriptionFormatError",
    "DivergedError",
    "Exact",
    "FrameNotFoundError",
    "JointPositions",
    "Limits",
    "MJCFError",
    "MasslessJointError",
    "MeshWarning",
    "MissingDynamicsError",
    "Moving",
    "NoStationarySolutionError",
    "NonFiniteError",
    "PackageNotFoundError",
    "Paper",
    "ParameterError",
    "Plant",
    "Preview",
    "PreviewWindowError",
    "RelativePosition",
    "SensorNoise",
    "ShapeError",
    "SimulationResult",
    "StepDiagnostics",
    "TaskCoordinates",
    "URDFError",
    "URDFNotFoundError",
    "UnknownEffortLimitWarning",
    "UnknownRobotError",
    "Warm",
    "WeightError",
    "Weights",
    "XacroError",
    "__version__",
    "catalog_names",
    "inspect_description",
    "load_arm",
    "simulate",
]
