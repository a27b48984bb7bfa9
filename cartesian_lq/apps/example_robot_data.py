r"""Every serial arm that example-robot-data ships, tracked by the default :func:`run_track`.

:data:`ARMS` declares each arm of each robot of example-robot-data that has one: the
URDF (relative to the ``robots`` folder of :func:`cartesian_lq.loading.example_robot_data_dir`),
the base link (for a robot on a mobile, floating or humanoid base, the link the arm is
mounted on, so that the chain is the arm) and a natural tip (the flange or tool frame,
not a finger). Each is loaded by URDF path with the URDF's own damping, inertias and
effort limits; every joint off the chain (fingers, torso lift, head, legs, the floating
base) is locked where :func:`cartesian_lq.loading.load_chain` locks it (zero, clipped
into the joint's limits) unless the entry says otherwise.

:func:`run` is the default ``cartesian-lq track`` run (:func:`run_track`:
the circle of 5 % of the reach, 2 s period, from the default start, default weights)
at dt = 1 ms for 2 s, in the library's own plant or in MuJoCo
(:class:`cartesian_lq.mujoco_plant.MujocoPlant`, the same controller and reference).
:func:`table` prints the Markdown table of all of them::

    python -m cartesian_lq.apps.example_robot_data            # the table (a few minutes)
    python -m cartesian_lq.apps.example_robot_data --json out/example_robot_data.json

What is left out, and why (chains of at least 4 joints that are not arms, and
duplicates): the legs of the quadrupeds (a1, anymal, go1, go2, hyq, laikago, solo, b1:
3 joints each) and of the bipeds and humanoids (bolt, cassie, TALOS, iCub, Romeo, G1,
Alex, the simple humanoid, Alexander's lower body, the human model): a leg is a chain
but not an arm, its foot is no tool; the fingers of the hands (Allegro, TIAGo's hand,
the grippers); heads and necks (iCub, Romeo, TALOS, the human model); arms of fewer
than 4 joints (Borinot's two-joint flying arm, the finger_edu finger, the ASR
two-dof arm, the double pendulums); robots without joints (iris, hector). Variants
that hold the same arm chain are listed once: the UR ``ur*.urdf``, ``ur*_gripper`` and
``*_joint_limited_robot`` files, ``panda_collision``, TALOS's ``talos_left_arm``,
``talos_full_v2*`` and ``talos_reduced_*`` files, ``tiago_no_hand``, ``icub_reduced``,
Romeo's small models, Alex with the psyonic or sake hands, G1 with hands,
``simple_humanoid_classical``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._checks import choice, positive_float
from ..arm import Arm
from ..catalog import load_arm
from ..controller import CartesianLQController
from ..loading import example_robot_data_dir
from ..simulation import simulate
from .track import TrackRun, run_track

__all__ = [
    "ARMS",
    "PLANTS",
    "ArmEntry",
    "ArmRun",
    "entries",
    "entry",
    "friction_stiffness",
    "load",
    "main",
    "measure",
    "run",
    "table",
]

PLANTS = ("own", "mujoco")
"""The plants of :func:`run`: the library's :class:`cartesian_lq.simulation.Plant` or MuJoCo."""

AGREEMENT_RTOL = 0.10
"""MuJoCo's max position error agrees with the own plant's within this fraction..."""

AGREEMENT_ATOL_MM = 1e-3
"""...plus this much [mm] (1 µm)."""


@dataclass(frozen=True)
class ArmEntry:
    """One arm of an example-robot-data robot.

    Attributes:
        name: identifier, e.g. ``"baxter_left"``.
        robot: the robot, as it is called, e.g. ``"Baxter"``.
        urdf: the URDF path relative to example-robot-data's ``robots`` folder.
        base: the base link of the chain (the link the arm is mounted on).
        tip: the tip link (flange or tool frame).
        locked_joints: joints off the chain locked at a value other than the loader's
            default (zero clipped into the limits), as (name, value [rad or m]) pairs.
        note: why this base and tip, in a few words.
    """

    name: str
    robot: str
    urdf: str
    base: str
    tip: str
    locked_joints: tuple[tuple[str, float], ...] = ()
    note: str = ""

    def urdf_path(self) -> Path:
        """The URDF file (in the installed example-robot-data)."""
        return example_robot_data_dir() / "robots" / self.urdf


def _pair(
    robot: str, name: str, urdf: str, base: str, tip: str, note: str, numbers: str = "lr"
) -> tuple[ArmEntry, ArmEntry]:
    """The left and right arms of a robot.

    ``tip`` may hold ``{side}`` (``left``, ``right``), ``{s}`` (``l``, ``r``) and ``{n}``
    (the side's character of ``numbers``, for descriptions that number their arms).
    """
    left, right = (
        ArmEntry(
            name=f"{name}_{side}",
            robot=f"{robot} {side}",
            urdf=urdf,
            base=base,
            tip=tip.format(side=side, s=side[0], n=number),
            note=note,
        )
        for side, number in zip(("left", "right"), numbers, strict=True)
    )
    return left, right


ARMS: tuple[ArmEntry, ...] = (
    ArmEntry(
        "panda",
        "Franka Panda",
        "panda_description/urdf/panda.urdf",
        "panda_link0",
        "panda_hand_tcp",
        note="fingers locked",
    ),
    ArmEntry("ur3", "UR3", "ur_description/urdf/ur3_robot.urdf", "base_link", "tool0"),
    ArmEntry("ur5", "UR5", "ur_description/urdf/ur5_robot.urdf", "base_link", "tool0"),
    ArmEntry("ur10", "UR10", "ur_description/urdf/ur10_robot.urdf", "base_link", "tool0"),
    ArmEntry(
        "kinova",
        "Kinova Jaco j2s6s200",
        "kinova_description/robots/kinova.urdf",
        "base",
        "j2s6s200_end_effector",
        note="finger tips are fixed frames",
    ),
    ArmEntry("xarm7", "xArm7", "xarm_description/urdf/xarm7.urdf", "link_base", "link_eef"),
    ArmEntry(
        "z1",
        "Unitree Z1",
        "z1_description/urdf/z1.urdf",
        "link00",
        "link06",
        note="flange; the gripper jaw locked",
    ),
    ArmEntry(
        "so100",
        "SO-100",
        "so_arm_description/urdf/so100.urdf",
        "base",
        "gripper",
        note="5 joints: position task; the jaw locked",
    ),
    ArmEntry(
        "so101",
        "SO-101",
        "so_arm_description/urdf/so101.urdf",
        "base_link",
        "gripper_frame_link",
        note="5 joints: position task; the jaw locked",
    ),
    *_pair(
        "Baxter",
        "baxter",
        "baxter_description/urdf/baxter.urdf",
        "torso",
        "{side}_gripper",
        "from the torso; head and gripper fingers locked",
    ),
    *_pair(
        "TALOS",
        "talos",
        "talos_data/robots/talos_reduced.urdf",
        "torso_2_link",
        "gripper_{side}_base_link",
        "from the torso; torso, head, legs, gripper locked",
    ),
    ArmEntry(
        "tiago",
        "TIAGo",
        "tiago_description/robots/tiago.urdf",
        "torso_lift_link",
        "arm_tool_link",
        note="from the torso lift (locked at 0); the hand locked",
    ),
    *_pair(
        "TIAGo dual",
        "tiago_dual",
        "tiago_description/robots/tiago_dual.urdf",
        "torso_lift_link",
        "arm_{side}_tool_link",
        "from the torso lift (locked at 0); hands, suspension locked",
    ),
    *_pair(
        "TIAGo Pro",
        "tiago_pro",
        "tiago_pro_description/robots/tiago_pro.urdf",
        "torso_lift_link",
        "arm_{side}_tool_link",
        "from the torso lift (locked at 0)",
    ),
    *_pair(
        "PR2",
        "pr2",
        "pr2_description/urdf/pr2.urdf",
        "torso_lift_link",
        "{s}_gripper_tool_frame",
        "from the torso lift (locked at 0); gripper locked",
    ),
    *_pair(
        "iCub",
        "icub",
        "icub_description/robots/icub.urdf",
        "chest",
        "{s}_hand_dh_frame",
        "from the chest; torso, head, legs, fingers locked",
    ),
    *_pair(
        "Romeo",
        "romeo",
        "romeo_description/urdf/romeo.urdf",
        "torso",
        "{s}_gripper",
        "from the torso; trunk, head, legs, hand locked",
    ),
    *_pair(
        "Alex",
        "alex",
        "alex_description/urdf/alex_nub_hands.urdf",
        "Torso",
        "{side}Nub",
        "from the torso; spine and neck locked",
    ),
    *_pair(
        "G1",
        "g1",
        "g1_description/urdf/g1_29dof_rev_1_0.urdf",
        "torso_link",
        "{side}_rubber_hand",
        "from the torso; waist and legs locked",
    ),
    *_pair(
        "Centauro",
        "centauro",
        "centauro_description/urdf/centauro.urdf",
        "torso_2",
        "ball{n}_tip",
        "from the torso; the ball hand's tip",
        "12",
    ),
    ArmEntry(
        "anymal_kinova",
        "ANYmal + Kinova",
        "anymal_b_simple_description/robots/anymal-kinova.urdf",
        "jaco_mounting_block",
        "j2s6s200_end_effector",
        note="the Jaco on ANYmal B, from its mounting block; legs locked",
    ),
    ArmEntry(
        "b1_z1",
        "B1 + Z1",
        "b1_description/urdf/b1-z1.urdf",
        "link00",
        "link06",
        note="the Z1 on Unitree B1, from its base link; legs, jaw locked",
    ),
    ArmEntry(
        "hextilt_arm",
        "Hextilt flying arm",
        "hextilt_description/urdf/hextilt_flying_arm_5.urdf",
        "flying_arm_5__base_link",
        "flying_arm_5__gripper",
        note="5 joints under a hexacopter: position task",
    ),
    *_pair(
        "human model",
        "human",
        "human_description/robots/human.urdf",
        "middle_thorax",
        "{side}_hand",
        "from the thorax: clavicle, shoulder, elbow, wrist (8 joints); spine, neck, legs locked",
    ),
    *_pair(
        "simple humanoid",
        "simple_humanoid",
        "simple_humanoid_description/urdf/simple_humanoid.urdf",
        "torso",
        "{s}_wrist",
        "from the chest; waist and legs locked",
    ),
)
"""Every arm of example-robot-data, in the order of the table."""


def entries() -> tuple[ArmEntry, ...]:
    """The arms of :data:`ARMS`."""
    return ARMS


def entry(name: str) -> ArmEntry:
    """The arm called ``name``.

    Args:
        name: the arm's name (:attr:`ArmEntry.name`).

    Raises:
        LookupError: no arm of that name; the message lists the names.
    """
    for arm in ARMS:
        if arm.name == name:
            return arm
    raise LookupError(
        f"no example-robot-data arm {name!r}; the arms: {', '.join(a.name for a in ARMS)}"
    )


def load(arm: ArmEntry, *, tip: bool = True) -> Arm:
    """Load one example-robot-data arm by its URDF path (with the URDF's own damping).

    Args:
        arm: the entry.
        tip: give the entry's tip explicitly (default); False lets the loader choose.

    Raises:
        CartesianLQError: what :func:`cartesian_lq.load_arm` raises.
    """
    locked = dict(arm.locked_joints) or None
    return load_arm(
        arm.urdf_path(), base=arm.base, tip=arm.tip if tip else None, locked_joints=locked
    )


def friction_stiffness(arm: Arm, q: object, dt: float = 1e-3) -> float:
    """Largest V dt / M: each joint's damping times dt over its diagonal of M(q).

    The friction time constant of joint i is about M_ii / V_ii; at V dt / M ≫ 1 the
    friction acts faster than a sample (0 without damping).

    Args:
        arm: the loaded arm.
        q: the configuration at which M is taken, shape (nq,) [rad].
        dt: control period [s].
    """
    M = arm.mass_matrix(q)
    friction = np.asarray(arm.damping, dtype=float) + arm.actuators.damping
    return float(np.max(friction * dt / np.diag(M)))


@dataclass(frozen=True)
class ArmRun:
    """One arm's run in one plant.

    Attributes:
        arm: the entry.
        plant: ``"own"`` or ``"mujoco"``.
        track: the :class:`TrackRun` (for MuJoCo: the own run's arm, reference and q0
            with the controller and result of the MuJoCo run).
        seconds: wall-clock time of the run, set-up included [s].
    """

    arm: ArmEntry
    plant: str
    track: TrackRun
    seconds: float

    @property
    def summary(self) -> Mapping[str, Any]:
        """The :func:`run_track` summary (for MuJoCo: re-measured on the MuJoCo run)."""
        return self.track.summary


def _resummarise(track: TrackRun, controller: CartesianLQController, result) -> TrackRun:
    axes = "xy" if controller.task.kind == "planar" else "xyz"
    metrics = result.metrics(axes=axes)
    limits = np.asarray(track.arm.effort_limits, dtype=float)
    peak = np.asarray(metrics["peak_torque_Nm"], dtype=float)
    finite = np.isfinite(limits)
    summary = dict(track.summary)
    summary.update(
        {
            key: metrics[key]
            for key in (
                "max_position_error_mm",
                "rms_position_error_mm",
                "max_orientation_error_rad",
                "saturated_fraction",
                "all_finite",
                "diverged",
                "step_time_us_median",
            )
        }
    )
    summary["peak_torque_Nm"] = peak.tolist()
    summary["peak_torque_fraction"] = (
        float(np.max(peak[finite] / limits[finite])) if np.any(finite) else None
    )
    return TrackRun(track.arm, controller, track.reference, track.q0, result, summary)


def run(
    arm: ArmEntry | str,
    plant: str = "own",
    *,
    dt: float = 1e-3,
    duration: float = 2.0,
    own: ArmRun | None = None,
    **options: Any,
) -> ArmRun:
    """The default :func:`run_track` circle of one arm, in the own plant or in MuJoCo.

    Args:
        arm: the entry or its name.
        plant: ``"own"`` (the library's plant) or ``"mujoco"``
            (:class:`cartesian_lq.mujoco_plant.MujocoPlant` with its default settings).
        dt: control period [s].
        duration: simulated time [s].
        own: for ``plant="mujoco"``, the own plant's run to reuse for the arm, start,
            reference and controller settings (default: computed first).
        **options: further :func:`run_track` keywords (riccati, iterations, ...).

    Returns:
        The :class:`ArmRun`; its ``seconds`` are the run's own (for MuJoCo: the
        MuJoCo plant's build and run, without the own run given as ``own``).
    """
    if isinstance(arm, str):
        arm = entry(arm)
    plant = choice("plant", plant, PLANTS)
    dt = positive_float("dt", dt)
    duration = positive_float("duration", duration)
    if plant == "own":
        start = time.perf_counter()
        track = run_track(load(arm), dt=dt, duration=duration, **options)
        return ArmRun(arm, "own", track, time.perf_counter() - start)
    from ..mujoco_plant import MujocoPlant

    if own is None:
        own = run(arm, "own", dt=dt, duration=duration, **options)
    track = own.track
    start = time.perf_counter()
    controller = track.controller.with_weights()
    result = simulate(
        track.arm,
        controller,
        track.reference,
        track.q0,
        duration=duration,
        plant=MujocoPlant(track.arm),
    )
    mujoco_track = _resummarise(track, controller, result)
    return ArmRun(arm, "mujoco", mujoco_track, time.perf_counter() - start)


def _agrees(own_mm: float | None, other_mm: float | None) -> bool:
    if own_mm is None or other_mm is None:
        return False
    if not (math.isfinite(own_mm) and math.isfinite(other_mm)):
        return False
    return abs(other_mm - own_mm) <= AGREEMENT_RTOL * own_mm + AGREEMENT_ATOL_MM


def measure(arm: ArmEntry, *, dt: float = 1e-3, duration: float = 2.0) -> dict[str, object]:
    """One row of the table: the own and MuJoCo runs of ``arm``, or the error they raise.

    Args:
        arm: the entry.
        dt: control period [s].
        duration: simulated time [s].

    Returns:
        JSON-ready: ``name``, ``robot``, ``urdf``, ``base``, ``tip``, ``nv``,
        ``coordinates``, ``friction_stiffness`` (:func:`friction_stiffness` at q0),
        ``max_position_error_mm``, ``max_orientation_error_mrad``,
        ``peak_torque_fraction``, ``saturated_fraction``, ``all_finite``,
        ``mujoco_max_position_error_mm``, ``mujoco_all_finite``, ``agrees``,
        ``seconds`` and ``mujoco_seconds`` [s]; ``error`` (the exception's type and
        message, None if none) and ``mujoco_error``.
    """
    row: dict[str, object] = {
        "name": arm.name,
        "robot": arm.robot,
        "urdf": arm.urdf,
        "base": arm.base,
        "tip": arm.tip,
        "error": None,
        "mujoco_error": None,
    }
    try:
        own = run(arm, "own", dt=dt, duration=duration)
    except Exception as error:  # a survey row, not a crash: the row says what failed
        row["error"] = _message(error)
        return row
    summary = own.summary
    orientation = summary["max_orientation_error_rad"]
    row.update(
        {
            "nv": own.track.arm.nv,
            "coordinates": summary["coordinates"],
            "friction_stiffness": friction_stiffness(own.track.arm, own.track.q0, dt),
            "max_position_error_mm": summary["max_position_error_mm"],
            "max_orientation_error_mrad": None if orientation is None else 1e3 * orientation,
            "peak_torque_fraction": summary["peak_torque_fraction"],
            "saturated_fraction": summary["saturated_fraction"],
            "all_finite": summary["all_finite"],
            "seconds": own.seconds,
        }
    )
    try:
        other = run(arm, "mujoco", dt=dt, duration=duration, own=own)
    except Exception as error:  # as above
        row["mujoco_error"] = _message(error)
        row["agrees"] = False
        return row
    row.update(
        {
            "mujoco_max_position_error_mm": other.summary["max_position_error_mm"],
            "mujoco_all_finite": other.summary["all_finite"],
            "agrees": _agrees(
                summary["max_position_error_mm"], other.summary["max_position_error_mm"]
            ),
            "mujoco_seconds": other.seconds,
        }
    )
    return row


def _message(error: Exception) -> str:
    """``Type: message`` with example-robot-data's folder left out of the paths."""
    text = f"{type(error).__name__}: {error}"
    try:
        return text.replace(f"{example_robot_data_dir() / 'robots'}/", "")
    except Exception:  # no example-robot-data: the message as it is
        return text


def _number(value: object, digits: int = 3) -> str:
    if value is None:
        return "–"
    value = float(value)  # type: ignore[arg-type]
    if not math.isfinite(value):
        return str(value)
    return f"{value:.{digits}f}" if abs(value) < 1e4 else f"{value:.2e}"


def _significant(value: object, digits: int = 2) -> str:
    """``value`` with ``digits`` significant digits (errors span four decades here)."""
    if value is None:
        return "–"
    value = float(value)  # type: ignore[arg-type]
    return f"{value:#.{digits}g}" if math.isfinite(value) else str(value)


def table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The Markdown table of :func:`measure` rows.

    Args:
        rows: what :func:`measure` returns for each arm.
    """
    lines = [
        "| arm | joints | max position error [mm] | max orientation error [mrad] "
        "| peak torque / limit | saturated | MuJoCo max error [mm] | MuJoCo − own [µm] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        if row.get("error"):
            message = str(row["error"]).splitlines()[0][:120]
            lines.append(f"| {row['robot']} | – | fails: {message} | | | | | |")
            continue
        saturated = float(row["saturated_fraction"])
        if row.get("mujoco_error"):
            mujoco = "fails: " + str(row["mujoco_error"]).splitlines()[0][:80]
        else:
            mujoco = _significant(row["mujoco_max_position_error_mm"])
        own_mm = row["max_position_error_mm"]
        other_mm = row.get("mujoco_max_position_error_mm")
        difference = 1e3 * (float(other_mm) - float(own_mm)) if other_mm is not None else None
        agreement = f"{difference:+#.2g}" if difference is not None else "–"
        if not row.get("agrees"):
            agreement += " (NO)"
        lines.append(
            f"| {row['robot']} | {row['nv']} | {_significant(own_mm)} "
            f"| {_number(row['max_orientation_error_mrad'], 2)} "
            f"| {_number(row['peak_torque_fraction'], 2)} "
            f"| {'no' if saturated == 0.0 else f'{100 * saturated:.1f} %'} | {mujoco} "
            f"| {agreement} |"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Measure every arm (or those named) and print the table; 1 if any row fails.

    ``python -m cartesian_lq.apps.example_robot_data [NAME ...] [--json FILE] [--dt S]
    [--duration S]``

    Args:
        argv: the command line without the program name; default ``sys.argv[1:]``.
    """
    parser = argparse.ArgumentParser(
        prog="python -m cartesian_lq.apps.example_robot_data",
        description=(main.__doc__ or "").splitlines()[0],
    )
    parser.add_argument("names", nargs="*", help="arms to run (default: all)")
    parser.add_argument("--json", type=Path, help="write the rows to this JSON file")
    parser.add_argument("--dt", type=float, default=1e-3, help="control period [s]")
    parser.add_argument("--duration", type=float, default=2.0, help="simulated time [s]")
    args = parser.parse_args(argv)
    selected = [entry(name) for name in args.names] if args.names else list(ARMS)
    rows: list[dict[str, Any]] = []
    for arm in selected:
        row = measure(arm, dt=args.dt, duration=args.duration)
        rows.append(row)
        seconds = [row.get(key) for key in ("seconds", "mujoco_seconds")]
        times = " + ".join(f"{t:.1f}" for t in seconds if t is not None) or "0"
        print(f"{arm.name}: {times} s", file=sys.stderr, flush=True)
    print(table(rows))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(rows, indent=2))
    failed = [
        r["name"]
        for r in rows
        if r.get("error")
        or r.get("mujoco_error")
        or not r.get("all_finite")
        or not r.get("agrees")
        or float(r.get("saturated_fraction") or 0.0) > 0.0
    ]
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
