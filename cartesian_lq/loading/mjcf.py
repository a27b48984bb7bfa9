"""MJCF (MuJoCo XML) descriptions reduced to the serial chain."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from ..errors import MJCFError
from .chain import ChainModel


def load_mjcf_chain(
    path: str | Path,
    *,
    tip: str | None = None,
    base: str | None = None,
    package_dirs: Sequence[str | Path] | None = None,
    locked_joints: Mapping[str, float] | None = None,
) -> ChainModel:
    """Read an MJCF file into its chain (being written).

    Args:
        path: the MJCF file.
        tip: tip body or site.
        base: base body.
        package_dirs: unused by MJCF.
        locked_joints: values [rad or m] of joints to lock.

    Raises:
        MJCFError: always, for now.
    """
    raise MJCFError(f"MJCF {path}: reading MJCF is not available yet")
