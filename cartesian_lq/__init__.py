"""cartesian_lq: Cartesian trajectory tracking for URDF serial arms with stationary LQ control."""

from .actuators import Actuators
from .arm import Arm
from .catalog import CATALOG, catalog_names, load_arm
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
from .errors import (
    AmbiguousTipError,
    CartesianLQDeprecationWarning,
    CartesianLQError,
    ChainError,
    ChartError,
    DivergedError,
    FrameNotFoundError,
    MasslessJointError,
    MeshWarning,
    MissingDynamicsError,
    NonFiniteError,
    NoStationarySolutionError,
    ParameterError,
    PreviewWindowError,
    ShapeError,
    UnknownEffortLimitWarning,
    UnknownRobotError,
    URDFError,
    URDFNotFoundError,
    WeightError,
)
from .limits import Limits
from .simulation import Plant, SensorNoise, SimulationResult, simulate
from .weights import Weights

__version__ = "0.1.0"


def __getattr__(name: str) -> object:
    """Import :mod:`cartesian_lq.view` on first use, so the core runs without meshcat."""
    if name == "view":
        import importlib

        return importlib.import_module(".view", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "CATALOG",
    "Accelerating",
    "Actuators",
    "AmbiguousTipError",
    "Arm",
    "CartesianLQController",
    "CartesianLQDeprecationWarning",
    "CartesianLQError",
    "ChainError",
    "ChartError",
    "ChartPolicy",
    "DivergedError",
    "Exact",
    "FrameNotFoundError",
    "JointPositions",
    "Limits",
    "MasslessJointError",
    "MeshWarning",
    "MissingDynamicsError",
    "Moving",
    "NoStationarySolutionError",
    "NonFiniteError",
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
    "__version__",
    "catalog_names",
    "load_arm",
    "simulate",
]
