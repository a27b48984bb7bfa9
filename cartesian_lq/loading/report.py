"""What ``cartesian-lq inspect`` reports of a description: :class:`DescriptionReport`."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import AmbiguousTipError, CartesianLQError
from .chain import ChainModel


@dataclass(frozen=True)
class DescriptionReport:
    """A description as the library would use it, or why it cannot.

    Attributes:
        source: the file or catalog name inspected.
        usable: whether an arm was loaded and its dynamics are usable for torque control.
        reason: why not, one line (empty when usable).
        description_format: ``"urdf"``, ``"xacro"``, ``"mjcf"`` (empty if unread).
        base, tip, tip_reason: the chain's ends and why this tip.
        joints: per arm joint: name, lower/upper [rad or m], velocity [rad/s or m/s],
            effort [N m or N] (None where unlimited), effort source, rotor inertia
            [kg m^2], damping [N m s/rad].
        locked_joints: joints locked off the chain with their values [rad or m].
        tool_joints: the tool's joints the tip rule locked.
        missing: what the description lacks and what follows from it, one line each.
        not_read: what the description says that the model does not carry.
        candidates: the arms to choose from where the tip is open, as (tip, arm joints).
    """

    source: str
    usable: bool
    reason: str = ""
    description_format: str = ""
    base: str = ""
    tip: str = ""
    tip_reason: str = ""
    joints: tuple[Mapping[str, Any], ...] = ()
    locked_joints: Mapping[str, float] = field(default_factory=dict)
    tool_joints: tuple[str, ...] = ()
    missing: tuple[str, ...] = ()
    not_read: tuple[str, ...] = ()
    candidates: tuple[tuple[str, int], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """The report as plain JSON-ready values."""
        return {
            "source": self.source,
            "usable": self.usable,
            "reason": self.reason,
            "format": self.description_format,
            "base": self.base,
            "tip": self.tip,
            "tip_reason": self.tip_reason,
            "joints": [dict(joint) for joint in self.joints],
            "locked_joints": dict(self.locked_joints),
            "tool_joints": list(self.tool_joints),
            "missing": list(self.missing),
            "not_read": list(self.not_read),
            "candidates": [list(c) for c in self.candidates],
        }

    def lines(self) -> list[str]:
        """The report as text, one fact a line."""
        if not self.base:
            out = [f"{self.source}: not usable: {self.reason}"]
            out += [
                f"  candidate tip: {tip} ({count} arm joints)" for tip, count in self.candidates
            ]
            return out
        out = [
            f"{self.source} ({self.description_format}): base {self.base}, tip {self.tip} "
            f"({self.tip_reason})",
        ]
        header = ("joint", "lower", "upper", "velocity", "effort (source)", "rotor inertia")
        rows = [(*header, "damping")]
        for joint in self.joints:
            effort = "-" if joint["effort"] is None else f"{joint['effort']:g}"
            velocity = "-" if joint["velocity"] is None else f"{joint['velocity']:g}"
            rows.append(
                (
                    joint["name"],
                    f"{joint['lower']:.4g}",
                    f"{joint['upper']:.4g}",
                    velocity,
                    f"{effort} ({joint['effort_source']})",
                    f"{joint['rotor_inertia']:g}",
                    f"{joint['damping']:g}",
                )
            )
        widths = [max(len(row[column]) for row in rows) for column in range(len(rows[0]))]
        for row in rows:
            cells = (cell.ljust(width) for cell, width in zip(row, widths, strict=True))
            out.append(("  " + "  ".join(cells)).rstrip())
        if self.locked_joints:
            locked = ", ".join(f"{k}={v:g}" for k, v in self.locked_joints.items())
            out.append(f"  locked: {locked}")
        out += [f"  missing: {line}" for line in self.missing]
        out += [f"  not read: {line}" for line in self.not_read]
        out.append("  usable" if self.usable else f"  not usable: {self.reason}")
        return out


def _finite(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


def report_chain(
    source: str,
    chain: ChainModel,
    velocity_limits: np.ndarray,
    effort_limits: np.ndarray,
    rotor_inertia: np.ndarray,
    warnings_issued: Sequence[str] = (),
    dynamics_problem: str = "",
) -> DescriptionReport:
    """The report of a loaded chain.

    Args:
        source: the file or catalog name, as the user gave it.
        chain: what loading found.
        velocity_limits: the arm's velocity limits, shape (nv,) [rad/s or m/s]; inf
            where none.
        effort_limits: the arm's effort limits, shape (nv,) [N m or N]; inf where none.
        rotor_inertia: the arm's default actuators' J_a, shape (nv,) [kg m^2].
        warnings_issued: the one-line warnings loading gave (missing meshes, unknown
            effort limits), each a ``missing`` line.
        dynamics_problem: why the dynamics are not usable, one line; empty if they are.
    """
    model = chain.model
    sources = chain.effort_limit_sources or ("",) * model.nv
    joints = tuple(
        {
            "name": joint,
            "lower": float(model.lowerPositionLimit[i]),
            "upper": float(model.upperPositionLimit[i]),
            "velocity": _finite(velocity_limits[i]),
            "effort": _finite(effort_limits[i]),
            "effort_source": sources[i],
            "rotor_inertia": float(rotor_inertia[i]),
            "damping": float(model.damping[i]),
        }
        for i, joint in enumerate(chain.joint_names)
    )
    missing = [" ".join(text.split()) for text in warnings_issued]
    if dynamics_problem:
        missing.append("no usable inertias: no torque control (kinematics and the viewer work)")
    return DescriptionReport(
        source=source,
        usable=not dynamics_problem,
        reason=dynamics_problem,
        description_format=chain.description_format,
        base=chain.base,
        tip=chain.tip,
        tip_reason=chain.tip_reason,
        joints=joints,
        locked_joints=dict(chain.locked_joints),
        tool_joints=chain.tool_joints,
        missing=tuple(missing),
        not_read=chain.not_read,
    )


def report_refusal(source: str, error: CartesianLQError) -> DescriptionReport:
    """The report of a description that cannot be loaded: the error's one line.

    Args:
        source: the file or catalog name, as the user gave it.
        error: what loading raised; an AmbiguousTipError's arms become ``candidates``.
    """
    candidates = error.candidates if isinstance(error, AmbiguousTipError) else ()
    return DescriptionReport(source, False, str(error), candidates=candidates)
