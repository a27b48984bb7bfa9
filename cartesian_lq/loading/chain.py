"""The serial chain a description reduces to: :class:`ChainModel` and the reduction itself."""

from __future__ import annotations

import sys
import types
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import ChainError, MeshWarning

_PACKAGE = Path(__file__).resolve().parent.parent


def caller_stacklevel() -> int:
    """The ``stacklevel`` of a warning that points at the first caller outside the library.

    Loading is reached through several entry points (``load_arm``, ``load_description``,
    ``load_chain``), so a fixed level would point into the library on some of them.
    """
    frame: types.FrameType | None = sys._getframe(1)
    level = 1
    while frame is not None and Path(frame.f_code.co_filename).resolve().is_relative_to(_PACKAGE):
        frame = frame.f_back
        level += 1
    return level


def warn_missing_meshes(what: str, missing: Sequence[str], hint: str) -> None:
    """One :class:`MeshWarning` listing mesh files that cannot be found (eight shown).

    Args:
        what: the description, e.g. ``"URDF arm.urdf"``.
        missing: the file names.
        hint: how to give the files' folders, in a few words.
    """
    shown = ", ".join(missing[:8]) + (f", ... ({len(missing)} in all)" if len(missing) > 8 else "")
    warnings.warn(
        f"{what}: {len(missing)} mesh file(s) not found ({shown}); the dynamics need "
        f"none, a viewer draws those links without them ({hint})",
        MeshWarning,
        stacklevel=caller_stacklevel(),
    )


DESCRIPTION_FORMATS = ("urdf", "xacro", "mjcf")
"""The formats :func:`cartesian_lq.loading.load_description` reads."""


@dataclass(frozen=True)
class ChainModel:
    """The result of reducing a description to one serial chain.

    Attributes:
        model: Pinocchio model of the chain (locked joints removed, their masses kept
            on the links they are fixed to).
        urdf_xml: the URDF text that Pinocchio built (continuous joints made revolute);
            empty for an MJCF description.
        urdf_path: the file that was read (a URDF, xacro or MJCF file).
        base: name of the base link.
        tip: name of the tip link (or MJCF site).
        joint_names: movable joints of the chain, base to tip.
        locked_joints: every other movable joint with the value it is locked at
            [rad or m].
        package_dirs: folders used to resolve ``package://`` URIs.
        tip_reason: why this tip (``"given"``, or the tip rule's reason).
        tool_joints: the joints of a tool beyond the arm's last link that the tip
            rule locked (a subset of ``locked_joints``).
        description_format: one of :data:`DESCRIPTION_FORMATS`.
        mjcf_xml: the MJCF text as read (empty for URDF and xacro).
        rotor_inertia: the drives' rotor inertia J_a of eq. (2) the description gives
            (MJCF ``armature``), shape (nv,) [kg m^2]; None where it gives none.
        effort_limit_sources: where each joint's effort limit comes from, shape (nv,)
            (e.g. ``"limit effort"``, ``"actuatorfrcrange"``, ``"none"``).
        not_read: what the description says that the model does not carry, one
            phrase each (MJCF ``frictionloss``, springs...).
    """

    model: pin.Model
    urdf_xml: str
    urdf_path: Path
    base: str
    tip: str
    joint_names: tuple[str, ...]
    locked_joints: Mapping[str, float]
    package_dirs: tuple[str, ...]
    tip_reason: str = "given"
    tool_joints: tuple[str, ...] = ()
    description_format: str = "urdf"
    mjcf_xml: str = ""
    rotor_inertia: tuple[float, ...] | None = None
    effort_limit_sources: tuple[str, ...] = ()
    not_read: tuple[str, ...] = ()


def reduce_to_chain(
    full_model: pin.Model,
    chain_names: Sequence[str],
    locked_values: Mapping[str, float],
    original_names: Mapping[str, str] | None = None,
) -> tuple[pin.Model, dict[str, float]]:
    """Lock every joint of ``full_model`` that is not in ``chain_names``.

    A joint of one coordinate is locked at ``locked_values[name]``, else at zero
    clipped into its limits; a joint of several coordinates (floating, planar, ball)
    at its neutral configuration.

    Args:
        full_model: the description's full model.
        chain_names: the chain's joints.
        locked_values: values [rad or m] of joints to lock, by the description's name.
        original_names: the description's name of joints Pinocchio knows by another.

    Returns:
        (the reduced model, the locked joints of one coordinate with their values).

    Raises:
        ChainError: a joint of several coordinates is given a value, or the reduced
            model's joints are not the chain's.
    """
    renamed = dict(original_names or {})
    q_lock = pin.neutral(full_model)
    locked_ids: list[int] = []
    locked: dict[str, float] = {}
    for joint_id in range(1, full_model.njoints):
        name = full_model.names[joint_id]
        if name in chain_names:
            continue
        name = renamed.get(name, name)
        joint = full_model.joints[joint_id]
        if joint.nq != 1 or joint.nv != 1:
            # A floating, planar or ball joint off the chain (above the base, or
            # elsewhere in the tree) is locked at its neutral configuration.
            if name in locked_values:
                raise ChainError(
                    f"joint {name!r} has {joint.nq} coordinates and cannot be locked at one "
                    "value; it is locked at its neutral configuration"
                )
            locked_ids.append(joint_id)
            continue
        index = joint.idx_q
        lower = full_model.lowerPositionLimit[index]
        upper = full_model.upperPositionLimit[index]
        value = float(locked_values.get(name, np.clip(0.0, lower, upper)))
        q_lock[index] = value
        locked[name] = value
        locked_ids.append(joint_id)
    model = pin.buildReducedModel(full_model, locked_ids, q_lock) if locked_ids else full_model
    ordered = tuple(model.names[i] for i in range(1, model.njoints))
    if set(ordered) != set(chain_names):
        raise ChainError(
            f"reduced model joints {ordered} differ from the chain {tuple(chain_names)}"
        )
    return model, locked
