"""Old module paths kept for one release: each warns and hands out its new module."""

from __future__ import annotations

import importlib
import sys
import warnings
from types import ModuleType

from .errors import CartesianLQDeprecationWarning

__all__ = ["moved"]


def moved(old: str, new: str) -> ModuleType:
    """Alias the module ``old`` to ``new`` with a :class:`DeprecationWarning`.

    Called from the old module's body: afterwards ``sys.modules[old]`` is the new
    module itself, so ``import old``, ``from old import name`` and attribute patches
    all reach the one module. The warning is attributed to the code that imported
    ``old`` (the import machinery's frames are skipped).

    Args:
        old: the deprecated dotted module name.
        new: the dotted module name it moved to.

    Returns:
        The new module.
    """
    warnings.warn(
        f"{old} has moved to {new}; import from {new} ({old} goes in the next release)",
        CartesianLQDeprecationWarning,
        stacklevel=3,
    )
    module = importlib.import_module(new)
    sys.modules[old] = module
    return module
