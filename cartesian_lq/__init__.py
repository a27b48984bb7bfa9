"""cartesian_lq: Cartesian trajectory tracking for URDF serial arms with stationary LQ control."""

from .errors import (
    AmbiguousTipError,
    CartesianLQError,
    ChainError,
    ChartError,
    FrameNotFoundError,
    MeshWarning,
    NonFiniteError,
    NoStationarySolutionError,
    ParameterError,
    PreviewWindowError,
    ShapeError,
    UnknownRobotError,
    URDFError,
    URDFNotFoundError,
    WeightError,
)

__version__ = "0.1.0"

__all__ = [
    "AmbiguousTipError",
    "CartesianLQError",
    "ChainError",
    "ChartError",
    "FrameNotFoundError",
    "MeshWarning",
    "NoStationarySolutionError",
    "NonFiniteError",
    "ParameterError",
    "PreviewWindowError",
    "ShapeError",
    "URDFError",
    "URDFNotFoundError",
    "UnknownRobotError",
    "WeightError",
    "__version__",
]
