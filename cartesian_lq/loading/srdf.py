"""The arm's SRDF, where one lies next to its URDF: a named rest configuration of the chain."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

SRDF_PREFERRED_STATES = ("default", "home", "ready", "neutral", "initial", "zero")
"""Names of an SRDF ``group_state`` that :func:`read_srdf_state` prefers, in this order."""


def srdf_files(urdf_path: str | Path) -> list[Path]:
    """The SRDF files that may belong to a URDF, most likely first.

    ``*.srdf`` in ``../srdf`` relative to the URDF (example-robot-data's layout), then
    next to it; in each folder the one named like the URDF first, the others by name.

    Args:
        urdf_path: the URDF file.
    """
    urdf_path = Path(urdf_path)
    found: list[Path] = []
    for folder in (urdf_path.parent.parent / "srdf", urdf_path.parent):
        if folder.is_dir():
            files = sorted(folder.glob("*.srdf"), key=lambda p: (p.stem != urdf_path.stem, p.name))
            found += [f for f in files if f not in found]
    return found


def _state_rank(state: ET.Element) -> int:
    name = (state.get("name") or "").lower()
    if name in SRDF_PREFERRED_STATES:
        return SRDF_PREFERRED_STATES.index(name)
    return len(SRDF_PREFERRED_STATES)


def _state_positions(
    state: ET.Element, joints: Mapping[str, tuple[float, float]]
) -> dict[str, float] | None:
    """The state's values for ``joints`` (shifted by ±2π into the limits), None if unusable."""
    positions: dict[str, float] = {}
    for joint in state.findall("joint"):
        name = joint.get("name")
        if name is None or name not in joints:
            continue
        try:
            value = float(joint.get("value", "nan").split()[0])
        except (ValueError, IndexError):
            return None
        lower, upper = joints[name]
        for shift in (0.0, 2 * math.pi, -2 * math.pi):
            if lower <= value + shift <= upper:
                positions[name] = value + shift
                break
        else:
            return None
    return positions or None


def read_srdf_state(
    urdf_path: str | Path,
    joint_names: Sequence[str],
    lower_limits: Sequence[float] | np.ndarray,
    upper_limits: Sequence[float] | np.ndarray,
) -> tuple[dict[str, float], str] | None:
    """A named rest configuration of a chain from the SRDF next to its URDF, if usable.

    Reads the files of :func:`srdf_files` in turn and in each the ``group_state``
    elements, the one named ``default``, ``home``, ``ready``, ``neutral``, ``initial``
    or ``zero`` first (:data:`SRDF_PREFERRED_STATES`, in that order), else in file
    order. A value outside a joint's limits is shifted by ±2π if that brings it inside
    (the same angle of a revolute joint). A state is usable if it names at least one
    of ``joint_names`` and every value it gives them is then inside the limits; the
    first usable state is returned. Unreadable files are skipped.

    Args:
        urdf_path: the URDF file.
        joint_names: the chain's joints, shape (nv,).
        lower_limits: their lower position limits, shape (nv,) [rad or m].
        upper_limits: their upper position limits, shape (nv,) [rad or m].

    Returns:
        (positions by joint name [rad or m] for the joints the state names,
        ``"file.srdf:state"``), or None.
    """
    joints = {
        name: (float(lower), float(upper))
        for name, lower, upper in zip(joint_names, lower_limits, upper_limits, strict=True)
    }
    for path in srdf_files(urdf_path):
        try:
            root = ET.parse(path).getroot()
        except (ET.ParseError, OSError):
            continue
        for state in sorted(root.findall("group_state"), key=_state_rank):
            positions = _state_positions(state, joints)
            if positions is not None:
                return positions, f"{path.name}:{state.get('name')}"
    return None
