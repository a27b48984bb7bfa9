"""Deprecated: split into :mod:`cartesian_lq.defaults` and :mod:`cartesian_lq.apps.track`.

The run defaults (weights, start configuration, effort scales, trajectories) are in
:mod:`cartesian_lq.defaults`, :func:`run_track` and :class:`TrackRun` in
:mod:`cartesian_lq.apps.track`. This module re-exports both and goes in the next release.
"""

import warnings

from . import defaults as _defaults
from .apps import track as _track
from .apps.track import *  # noqa: F403
from .defaults import *  # noqa: F403
from .errors import CartesianLQDeprecationWarning

warnings.warn(
    "cartesian_lq.tracking has moved: the run defaults to cartesian_lq.defaults, run_track "
    "and TrackRun to cartesian_lq.apps.track; import from there (cartesian_lq.tracking goes "
    "in the next release)",
    CartesianLQDeprecationWarning,
    stacklevel=2,
)

__all__ = [*_defaults.__all__, *_track.__all__]


def __getattr__(name: str) -> object:
    """The old module's other names (constants, private helpers), from their new homes."""
    for module in (_defaults, _track):
        if hasattr(module, name):
            return getattr(module, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
