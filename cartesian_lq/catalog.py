"""The catalog of arms the project knows by name, and :func:`load_arm`."""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from .arm import Arm
from .errors import (
    CartesianLQError,
    UnknownEffortLimitWarning,
    UnknownRobotError,
    URDFNotFoundError,
)
from .loading import example_robot_data_dir, load_chain, load_description
from .loading.chain import caller_stacklevel
from .loading.report import DescriptionReport, report_chain, report_refusal

PROJECT_URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"
"""The project's own URDFs (the paper's four-link arm, the spatial macro-mini arm)."""


def _project_urdf(name: str) -> Callable[[], Path]:
    return lambda: PROJECT_URDF_DIR / name


def _robot_data_urdf(relative: str) -> Callable[[], Path]:
    return lambda: example_robot_data_dir() / "robots" / relative


def _deg(*angles: float) -> tuple[float, ...]:
    return tuple(math.radians(a) for a in angles)


@dataclass(frozen=True)
class CatalogEntry:
    """One named arm.

    Attributes:
        name: catalog name.
        description: one line for ``cartesian-lq robots``.
        urdf: returns the URDF path (resolved lazily, the file may live in a wheel).
        base, tip: links of the chain.
        locked_joints: joints locked off the chain, with values [rad or m].
        q_nominal: nominal configuration, shape (nq,) [rad].
        coordinates: default task coordinates (``"pose"``, ``"position"``, ``"planar"``).
        extra: default extra coordinates for a redundant arm, as plain specs
            (``{"kind": "relative_position", "frame": ..., "origin": ..., "axes": ...}``
            or ``{"kind": "joint_positions", "joints": [...]}``, with an optional
            ``"reference"``).
    """

    name: str
    description: str
    urdf: Callable[[], Path]
    base: str | None
    tip: str
    q_nominal: tuple[float, ...]
    coordinates: str
    locked_joints: Mapping[str, float] = field(default_factory=dict)
    extra: tuple[Mapping[str, object], ...] = ()


CATALOG: dict[str, CatalogEntry] = {
    entry.name: entry
    for entry in (
        CatalogEntry(
            name="four_link_planar",
            description="the paper's four-link planar arm (section 4): 2 large + 2 small links",
            urdf=_project_urdf("four_link_planar.urdf"),
            base="base_link",
            tip="hand",
            q_nominal=_deg(30.0, -60.0, 75.0, -90.0),
            coordinates="planar",
            extra=(
                {
                    "kind": "relative_position",
                    "frame": "hand",
                    "origin": "link2_end",
                    "axes": "xy",
                    "reference": (0.1414, 0.0),
                },
            ),
        ),
        CatalogEntry(
            name="macro_mini_spatial",
            description="a large slow 3-DoF arm carrying a small fast 3-DoF positioner",
            urdf=_project_urdf("macro_mini_spatial.urdf"),
            base="base_link",
            tip="tip",
            q_nominal=(0.0, -math.pi / 4, math.pi / 2, 0.0, -math.pi / 3, 2 * math.pi / 3),
            coordinates="position",
            extra=(
                {
                    "kind": "relative_position",
                    "frame": "tip",
                    "origin": "mini_base",
                    "axes": "xyz",
                },
            ),
        ),
        CatalogEntry(
            name="panda",
            description="Franka Emika Panda, 7 DoF (example-robot-data), fingers locked",
            urdf=_robot_data_urdf("panda_description/urdf/panda.urdf"),
            base="panda_link0",
            tip="panda_hand_tcp",
            locked_joints={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0},
            q_nominal=(0.0, -0.785398, 0.0, -2.35619, 0.0, 1.5707, 0.785398),
            coordinates="pose",
        ),
        CatalogEntry(
            name="ur3",
            description="Universal Robots UR3, 6 DoF (example-robot-data)",
            urdf=_robot_data_urdf("ur_description/urdf/ur3_robot.urdf"),
            base="base_link",
            tip="tool0",
            q_nominal=(0.3, -1.2, 1.5, -1.9, -1.3, 0.2),
            coordinates="pose",
        ),
        CatalogEntry(
            name="ur5",
            description="Universal Robots UR5, 6 DoF (example-robot-data)",
            urdf=_robot_data_urdf("ur_description/urdf/ur5_robot.urdf"),
            base="base_link",
            tip="tool0",
            q_nominal=(0.3, -1.2, 1.5, -1.9, -1.3, 0.2),
            coordinates="pose",
        ),
        CatalogEntry(
            name="ur10",
            description="Universal Robots UR10, 6 DoF (example-robot-data)",
            urdf=_robot_data_urdf("ur_description/urdf/ur10_robot.urdf"),
            base="base_link",
            tip="tool0",
            q_nominal=(0.3, -1.2, 1.5, -1.9, -1.3, 0.2),
            coordinates="pose",
        ),
        CatalogEntry(
            name="kinova",
            description="Kinova Jaco j2s6s200, 6 DoF (example-robot-data), fingers locked",
            urdf=_robot_data_urdf("kinova_description/robots/kinova.urdf"),
            base="base",
            tip="j2s6s200_end_effector",
            q_nominal=(1.5707, 2.9, 1.3, 4.2, 1.4, 0.0),
            coordinates="pose",
        ),
    )
}


def catalog_names() -> tuple[str, ...]:
    """Names of the catalog's arms."""
    return tuple(CATALOG)


def load_arm(
    source: str | Path,
    *,
    tip: str | None = None,
    base: str | None = None,
    package_dirs: Sequence[str | Path] | None = None,
    locked_joints: Mapping[str, float] | None = None,
    q_nominal: Sequence[float] | None = None,
    xacro_args: Mapping[str, object] | None = None,
) -> Arm:
    """Load an arm from the catalog or from a URDF, xacro or MJCF file.

    The file's format is told by its content (``<mujoco>`` is MJCF; a ``<robot>`` that
    uses xacro is expanded by the xacro package first). Without ``tip``, the tip rule
    of :mod:`cartesian_lq.loading.tip` chooses it: a frame named like a tool or flange
    on the arm's last link, else the deepest link common to every leaf, with a
    gripper's joints locked; it asks (AmbiguousTipError) only where the description
    holds several arms. What was chosen, and why, is ``arm.chain`` (``tip_reason``,
    ``tool_joints``, ``locked_joints``). From an MJCF file the drive is read too: its
    ``armature`` is ``arm.actuators.rotor_inertia``, its ``damping`` ``arm.damping``,
    its actuators' force ranges ``arm.effort_limits`` (``arm.chain.not_read`` says
    what is not modelled).

    Args:
        source: a catalog name (see :data:`CATALOG`) or a path to a URDF (``.urdf``),
            xacro (``.urdf.xacro``) or MJCF (``.xml``) file.
        tip: tip link (an MJCF body or site); default: the catalog's tip, or the tip
            rule's.
        base: base link; default: the catalog's base, or the description's root link
            (MJCF: the last body fixed to the world above the first joint).
        package_dirs: extra folders for ``package://`` URIs and xacro's
            ``$(find pkg)``, searched first; then ``ROS_PACKAGE_PATH``, the ``share``
            folders of ``AMENT_PREFIX_PATH`` and example-robot-data's share folder.
        locked_joints: values [rad or m] of joints to lock (added to the catalog's).
        q_nominal: nominal configuration, shape (nq,) [rad]; default: the catalog's, or
            the middle of the joint ranges (±π for unbounded joints).
        xacro_args: values of a xacro file's ``xacro:arg`` arguments by name, as the
            xacro tool's ``name:=value`` (e.g. ``{"ur_type": "ur5e"}``).

    Warns:
        UnknownEffortLimitWarning: joints of the chain have no effort limit
            (``effort="0"`` or none; MJCF: no force range); they are treated as
            unlimited.
        MeshWarning: mesh files that cannot be found, all in one warning.

    Raises:
        UnknownRobotError: ``source`` is neither a catalog name nor a file.
        URDFNotFoundError, URDFError, FrameNotFoundError, AmbiguousTipError, ChainError:
            see :func:`cartesian_lq.loading.load_chain`.
        DescriptionFormatError, XacroError, PackageNotFoundError, MJCFError,
        CoupledJointsError: see :func:`cartesian_lq.loading.load_description`.
    """
    name = str(source)
    entry = CATALOG.get(name) if isinstance(source, str) else None
    if entry is not None:
        locked = {**entry.locked_joints, **(locked_joints or {})}
        same_chain = tip in (None, entry.tip) and base in (None, entry.base)
        chain = load_chain(
            entry.urdf(),
            tip=tip or entry.tip,
            base=base or entry.base,
            package_dirs=package_dirs,
            locked_joints=locked,
        )
        nominal = q_nominal
        if nominal is None and same_chain and not locked_joints:
            nominal = entry.q_nominal
        metadata: dict[str, object] = {"catalog": entry.name, "coordinates": entry.coordinates}
        if same_chain:
            metadata["extra"] = entry.extra
        return _warn_unknown_effort(
            Arm(chain, name=entry.name, q_nominal=nominal, metadata=metadata)
        )
    path = Path(name).expanduser()
    if not path.exists():
        if path.suffix or "/" in name or "\\" in name:
            kind = {".urdf": "URDF", ".xacro": "xacro", ".xml": "MJCF"}.get(
                path.suffix, "description"
            )
            raise URDFNotFoundError(f"no {kind} file at {path}")
        raise UnknownRobotError(
            f"{name!r} is neither a catalog arm ({', '.join(CATALOG)}) nor a description file"
        )
    chain = load_description(
        path,
        tip=tip,
        base=base,
        package_dirs=package_dirs,
        locked_joints=locked_joints,
        xacro_args=xacro_args,
    )
    return _warn_unknown_effort(Arm(chain, name=_stem(path), q_nominal=q_nominal))


def _stem(path: Path) -> str:
    """The arm's name from its file: ``ur5e.urdf.xacro`` is ``ur5e``."""
    stem = path.stem
    for suffix in (".urdf", ".xacro"):
        stem = stem.removesuffix(suffix)
    return stem


_FORMAT_NAMES = {"urdf": "URDF", "xacro": "xacro", "mjcf": "MJCF"}
_NO_EFFORT = {
    "urdf": 'effort="0" or none',
    "xacro": 'effort="0" or none',
    "mjcf": "no actuatorfrcrange, actuator forcerange or motor ctrlrange",
}


def _warn_unknown_effort(arm: Arm) -> Arm:
    """Warn once (UnknownEffortLimitWarning) about joints without an effort limit."""
    unknown = arm.unknown_effort_joints
    if unknown:
        warnings.warn(
            f"{arm.name}: the {_FORMAT_NAMES[arm.chain.description_format]} gives no effort "
            f"limit ({_NO_EFFORT[arm.chain.description_format]}) for {', '.join(unknown)}; "
            "they are not saturated, and the default torque "
            "weights use the fallback scale of cartesian_lq.defaults.effort_scale",
            UnknownEffortLimitWarning,
            stacklevel=caller_stacklevel(),
        )
    return arm


def inspect_description(
    source: str | Path,
    *,
    tip: str | None = None,
    base: str | None = None,
    package_dirs: Sequence[str | Path] | None = None,
    xacro_args: Mapping[str, object] | None = None,
) -> DescriptionReport:
    """Load a description as :func:`load_arm` does and report what the library would use.

    Args:
        source: a catalog name or a URDF, xacro or MJCF file.
        tip: tip link; default the tip rule's.
        base: base link; default the root.
        package_dirs: extra folders for ``package://`` URIs and ``$(find pkg)``.
        xacro_args: values of a xacro file's arguments, by name.

    Returns:
        The report (:class:`cartesian_lq.loading.report.DescriptionReport`); ``usable``
        False with the one-line reason where the description cannot be loaded or its
        dynamics are not usable. Loading's warnings become its ``missing`` lines.
    """
    name = str(source)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            arm = load_arm(
                source, tip=tip, base=base, package_dirs=package_dirs, xacro_args=xacro_args
            )
    except CartesianLQError as error:
        return report_refusal(name, error)
    problem = ""
    try:
        arm.require_dynamics()
    except CartesianLQError as error:
        problem = str(error)
    return report_chain(
        name,
        arm.chain,
        arm.velocity_limits,
        arm.effort_limits,
        arm.actuators.rotor_inertia,
        [str(w.message) for w in caught],
        problem,
    )
