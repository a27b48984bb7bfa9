r"""Run defaults derived from the arm itself: everything a run needs besides the arm.

What ``cartesian-lq track`` (:func:`cartesian_lq.apps.track.run_track`) and the studies
use when the caller does not choose; each default is a public function so that it can
be inspected and reused on its own:

* :func:`default_coordinates` – which components of the tip pose to track;
* :func:`default_extra` – extra coordinates of eq. (16) so that dim(x1A) = nv;
* :func:`default_weights` – Q11, Q22, Q̃ and P of eq. (8), (15), (17) from tolerances;
* :func:`effort_scale` – the torque scale of each joint (its effort limit or a stand-in);
* :func:`start_configuration` – a start well inside the limits, away from singularities,
  where the arm holds itself against gravity with a margin (:func:`gravity_load`;
  seeded from the SRDF's rest state where one is usable, :func:`srdf_state`);
* :func:`make_trajectory` – circle, line, figure eight, sine or point around the start.

The weights follow the paper's reading of its own numbers (section 4): each weight is
the inverse square of the error one is willing to trade against one unit of the other
costs, "0.1 mm is worth 10 mm/s is worth 10 N m". See :func:`default_weights`.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import pinocchio as pin

from ._checks import choice, positive_float
from .arm import Arm
from .catalog import CATALOG
from .coordinates import (
    TASK_KINDS,
    CoordinateMap,
    ExtraCoordinate,
    JointPositions,
    RelativePosition,
    TaskCoordinates,
    extra_from_spec,
)
from .errors import ParameterError
from .loading import read_srdf_state
from .references import Circle, FigureEight, MinimumJerk, Reference, Sinusoid
from .weights import Weights

__all__ = [
    "DEFAULT_PERIOD",
    "GRAVITY_FRACTION",
    "LIMIT_MARGIN",
    "POSITION_TOLERANCE",
    "RAMP_FRACTION",
    "SIZE_FRACTION",
    "TORQUE_FRACTION",
    "TRAJECTORIES",
    "arm_reach",
    "default_coordinates",
    "default_extra",
    "default_weights",
    "effort_scale",
    "gravity_load",
    "make_trajectory",
    "srdf_state",
    "start_configuration",
    "task_conditioning",
    "task_coordinates",
    "trajectory_plane",
]

TRAJECTORIES = ("circle", "line", "figure8", "sine", "point")
"""The standard trajectories of :func:`make_trajectory`."""

POSITION_TOLERANCE = 1e-4
"""Tip position error [m] worth one unit of cost (the paper's Q11 = 1e8 = 1/(0.1 mm)^2)."""

TOOL_LENGTH = 0.1
"""Lever [m] that turns an orientation error into a position error: an angle θ moves a
point 10 cm from the tip by θ · 0.1 m, so the angle tolerance is 0.1 mm / 0.1 m = 1 mrad."""

VELOCITY_RATE = 100.0
"""Velocity tolerance over position tolerance [1/s] (the paper: 10 mm/s over 0.1 mm)."""

EXTRA_RATIO = 100.0
"""Extra-coordinate tolerance over task tolerance (the paper: 10 mm over 0.1 mm)."""

TORQUE_FRACTION = 0.02
"""Correction torque worth one unit of cost, as a fraction of the joint's effort limit
(the paper: 10 N m of 2000 N m and 1 N m of 200 N m, both 0.5 %; see
:func:`default_weights` for why 2 % here)."""

FALLBACK_ACCELERATION = 10.0
"""Joint acceleration [rad/s²] whose inertial torque M_ii · a enters the fallback torque
scale of a joint without an effort limit (:func:`effort_scale`)."""

FALLBACK_SAMPLES = 16
"""Seeded random configurations (besides q_nominal) over which :func:`effort_scale`
takes the largest gravity torque and inertia of a joint without an effort limit."""

FALLBACK_FACTOR = 2.0
"""Margin of the fallback torque scale over the largest holding torque found."""

FALLBACK_FLOOR = 0.1
"""Smallest fallback torque scale [N m]."""

SIZE_FRACTION = 0.05
"""Default trajectory size as a fraction of the arm's reach (:func:`arm_reach`)."""

DEFAULT_PERIOD = 2.0
"""Default period of the trajectories [s]."""

RAMP_FRACTION = 0.25
"""Fade-in time of the periodic trajectories, as a fraction of the period."""

SPEED_FRACTION = 0.5
"""The default period keeps every joint's speed along the trajectory within this fraction
of its URDF speed limit (:func:`default_period`; the rest is for the feedback)."""

_PREIMAGE_SAMPLES = 100
"""Instants of the kinematic preimage of :func:`joint_speed_ratio` over its duration."""
_PREIMAGE_DAMPING = 1e-6
"""λ² of the preimage's damped least squares (linear rows over the reach, as the angular)."""
_PREIMAGE_GAIN = 0.5
"""Fraction of the preimage's pose error corrected per instant."""

LIMIT_MARGIN = 0.1
"""A start keeps at least this fraction of each bounded joint's range from its limits."""

GRAVITY_FRACTION = 0.5
"""A start should hold the arm against gravity with at most this fraction of each joint's
torque scale (:func:`gravity_load`; the rest is left for the motion and the feedback)."""

GRAVITY_PENALTY = 100.0
"""Weight of the gravity term of :func:`start_configuration`'s objective: a joint loaded
at 0.6 of its scale costs as much as a factor e^4 of manipulability, one at its limit e^100."""

_ASCENT_STEPS = 10
_ASCENT_STEP = 0.1
"""Largest step of the manipulability ascent [rad] (norm over the joints)."""
_MARGIN_ZONE = 0.25
"""The limit-margin term acts within this fraction of a joint's range from a limit."""
_RANDOM_STARTS = 24
_WELL_CONDITIONED = 0.05
"""Inverse condition number of the scaled task Jacobian under which the gradient ascent
from the seed is deemed stuck near a singularity and a random search is added."""


# --------------------------------------------------------------------------------------
# Geometry of the arm
# --------------------------------------------------------------------------------------


def arm_reach(arm: Arm) -> float:
    """Length of the chain from the first joint to the tip [m].

    The sum of the distances between consecutive joint origins and from the last joint
    to the tip; these do not depend on q (for revolute joints), so this bounds the
    tip's distance from the first joint. Prismatic joints add their upper travel.
    Never less than 1 cm.

    Args:
        arm: the arm (its joint origins and tip frame at ``q_nominal``).
    """
    model = arm.model
    data = arm.create_data()
    q = np.asarray(arm.q_nominal, dtype=float)
    pin.framesForwardKinematics(model, data, q)
    points = [data.oMi[j].translation.copy() for j in range(1, model.njoints)]
    points.append(data.oMf[arm.tip_frame_id].translation.copy())
    length = sum(float(np.linalg.norm(b - a)) for a, b in itertools.pairwise(points))
    for j in range(1, model.njoints):
        if model.joints[j].shortname().startswith("JointModelP"):
            index = model.joints[j].idx_q
            upper = model.upperPositionLimit[index]
            if np.isfinite(upper):
                length += max(float(upper), 0.0)
    return max(length, 0.01)


def _is_planar(arm: Arm, seed: int = 0) -> bool:
    """Whether the tip moves in the base xy-plane only (z row and ωx, ωy rows vanish)."""
    rng = np.random.default_rng(seed)
    for q in (np.asarray(arm.q_nominal), *(arm.random_configuration(rng) for _ in range(3))):
        J = arm.frame_jacobian(q)
        if np.abs(J[[2, 3, 4]]).max() > 1e-9:
            return False
    return True


def _rank_of_position(arm: Arm, seed: int = 0) -> int:
    rng = np.random.default_rng(seed)
    ranks = [
        np.linalg.matrix_rank(arm.frame_jacobian(arm.random_configuration(rng))[:3], tol=1e-9)
        for _ in range(4)
    ]
    return int(max(ranks))


def default_coordinates(arm: Arm) -> str:
    """Task coordinates for an arm: the catalog's, else chosen from its joints.

    * a catalog arm (on its catalog chain): the catalog's choice;
    * an arm whose tip moves only in the base xy-plane (every Jacobian checked has a
      zero z row and zero ωx, ωy rows, at the nominal and at three seeded random
      configurations): ``"planar"``;
    * otherwise ``"pose"`` with at least 6 joints, ``"position"`` with 3 to 5.

    Args:
        arm: the arm (its catalog metadata, else its joints and tip Jacobians).

    Returns:
        A kind of :data:`cartesian_lq.coordinates.TASK_KINDS`.

    Raises:
        ParameterError: fewer than 3 joints and not planar in the base xy-plane, or a
            tip whose position the joints can move in fewer than 3 directions (planar
            in another plane: choose a base frame whose z axis is the plane's normal).
    """
    name = arm.metadata.get("catalog")
    if isinstance(name, str) and "extra" in arm.metadata:
        return str(arm.metadata.get("coordinates", CATALOG[name].coordinates))
    if arm.nv >= 2 and _is_planar(arm):
        return "planar"
    if arm.nv < 3 or _rank_of_position(arm) < 3:
        raise ParameterError(
            f"{arm.name}: with {arm.nv} joint(s) the tip cannot be moved in 3 directions, "
            "and the arm is not planar in the base xy-plane; 'planar' coordinates track "
            "base x, y, so pick a base frame whose z axis is normal to the arm's plane"
        )
    return "pose" if arm.nv >= 6 else "position"


def task_coordinates(arm: Arm, coordinates: str | TaskCoordinates | None = None) -> TaskCoordinates:
    """The task coordinates of a run: as given, by kind name, or :func:`default_coordinates`.

    Args:
        arm: the arm (for the default).
        coordinates: a :class:`TaskCoordinates` (returned as is), a kind name of
            :data:`cartesian_lq.coordinates.TASK_KINDS` (on the arm's tip frame), or
            None for :func:`default_coordinates`.

    Raises:
        ParameterError: an unknown kind name.
    """
    if coordinates is None:
        return TaskCoordinates(default_coordinates(arm))
    if isinstance(coordinates, TaskCoordinates):
        return coordinates
    return TaskCoordinates(choice("coordinates", str(coordinates), tuple(TASK_KINDS)))


def _task_jacobian(arm: Arm, q: np.ndarray, task: TaskCoordinates, scale: float) -> np.ndarray:
    """Task rows of the frame Jacobian (ω rows for orientation), linear rows / ``scale``."""
    J = arm.frame_jacobian(q, task.frame)
    if task.has_orientation:
        return np.vstack((J[:3] / scale, J[3:]))
    return J[list(TASK_KINDS[task.kind])] / scale


def task_conditioning(
    arm: Arm, q: object, coordinates: str | TaskCoordinates | None = None
) -> float:
    """Inverse condition number σ_min/σ_max of the task Jacobian at q, in [0, 1].

    The Jacobian is the tip frame's (angular-velocity rows for orientation, not the
    chart's), with its linear rows divided by :func:`arm_reach` so that metres and
    radians weigh alike. 0 at a singularity, 1 for an isotropic arm.

    Args:
        arm: the arm.
        q: the configuration, shape (nq,) [rad].
        coordinates: task coordinates, as :func:`task_coordinates` takes them; default
            :func:`default_coordinates`.
    """
    task = task_coordinates(arm, coordinates)
    q = arm.check_configuration(q)
    return _inverse_condition(_task_jacobian(arm, q, task, arm_reach(arm)))


# --------------------------------------------------------------------------------------
# Extra coordinates and weights
# --------------------------------------------------------------------------------------


def default_extra(
    arm: Arm,
    coordinates: str | TaskCoordinates | None = None,
    *,
    q0: object | None = None,
) -> tuple[ExtraCoordinate, ...]:
    """Extra coordinates (eq. 16) that make dim(x1A) = nv for a redundant arm.

    * A catalog arm on its catalog chain whose entry names extra coordinates that
      complete the task coordinates to nv gets those (``macro_mini_spatial``: the
      small positioner's tip relative to its base, as the paper does;
      ``four_link_planar``: the paper's x̃ = hand − end of link 2, with
      r̃1 = (0.1414, 0) m).
    * Otherwise, with p task coordinates and nv > p joints, the positions of the
      nv − p joints that matter least for the task: of every set of nv − p joints
      (greedily, one joint at a time, beyond 2000 sets), the one whose removal
      leaves the task Jacobian at q0 (linear rows divided by the reach) with the
      largest inverse condition number. Pinning those joints costs the task the
      least dexterity, and J_A = [J_task; E] is then as well conditioned as possible
      (det J_A = ± det of the remaining columns).

    References r̃1 not given by the catalog are the coordinates' values at ``q0``, so
    that a run starts at rest on its reference ("towards the nominal configuration",
    the start configuration being the nominal one of a run).

    Args:
        arm: the arm.
        coordinates: task coordinates; default :func:`default_coordinates`.
        q0: configuration for the choice and the references, shape (nq,) [rad];
            default ``arm.q_nominal``.

    Returns:
        The extra coordinate blocks, possibly empty.
    """
    task = task_coordinates(arm, coordinates)
    q = np.asarray(arm.q_nominal) if q0 is None else arm.check_configuration(q0, "q0")
    blocks: tuple[ExtraCoordinate, ...]
    specs: Any = arm.metadata.get("extra") or ()
    catalog_blocks = tuple(extra_from_spec(spec) for spec in specs)
    needed = arm.nv - task.size
    if catalog_blocks and sum(block.size for block in catalog_blocks) == needed:
        blocks = catalog_blocks
    elif needed <= 0:
        return ()
    else:
        J = _task_jacobian(arm, q, task, arm_reach(arm))
        removed = _least_needed_joints(J, needed)
        blocks = (JointPositions(tuple(arm.joint_names[i] for i in removed)),)
    return tuple(_with_reference(block, arm, task, q) for block in blocks)


def _inverse_condition(J: np.ndarray) -> float:
    singular = np.linalg.svd(J, compute_uv=False)
    return float(singular[-1] / singular[0]) if singular.size and singular[0] > 0.0 else 0.0


def _least_needed_joints(J: np.ndarray, count: int) -> tuple[int, ...]:
    """The ``count`` columns of J whose removal leaves it best conditioned (sorted).

    Exhaustive over the subsets when there are at most 2000 of them, else greedy (one
    column at a time). Ties go to the earlier joints.
    """
    nv = J.shape[1]

    def score(removed: tuple[int, ...]) -> float:
        return _inverse_condition(np.delete(J, removed, axis=1))

    if math.comb(nv, count) <= 2000:
        return max(itertools.combinations(range(nv), count), key=score)
    removed: tuple[int, ...] = ()
    for _ in range(count):
        options = [i for i in range(nv) if i not in removed]
        removed = max((tuple(sorted((*removed, i))) for i in options), key=score)
    return removed


def _with_reference(
    block: ExtraCoordinate, arm: Arm, task: TaskCoordinates, q: np.ndarray
) -> ExtraCoordinate:
    if block.reference is not None:
        return block
    value = CoordinateMap(arm, task, (block,)).compute(q).x1[task.size :]
    if isinstance(block, JointPositions):
        return JointPositions(block.joints, value)
    if isinstance(block, RelativePosition):
        return RelativePosition(block.frame, block.origin, block.axes, value)
    return block


def effort_scale(arm: Arm) -> np.ndarray:
    """Torque scale per joint [N m or N]: its effort limit, or a fallback where unknown.

    Where the URDF gives no effort limit (``effort="0"`` or none,
    :attr:`Arm.unknown_effort_joints`), the scale is a motor sized for the link:

        τ_i = 2 (max_q |g_i(q)| + a · max_q M_ii(q)),  at least 0.1 N m,

    the largest gravity torque of the joint plus the torque that accelerates its own
    inertia M_ii at a = 10 rad/s² (:data:`FALLBACK_ACCELERATION`; the term that sizes
    a joint that carries no gravity load, such as a vertical first axis), both over
    ``q_nominal`` and :data:`FALLBACK_SAMPLES` seeded random configurations within
    the limits, doubled (:data:`FALLBACK_FACTOR`). Never an infinite limit.

    Args:
        arm: the arm (its effort limits, else its gravity and inertia).

    Returns:
        Shape (nv,), finite and positive.
    """
    limits = np.array(arm.effort_limits, dtype=float)
    missing = ~np.isfinite(limits)
    if np.any(missing):
        rng = np.random.default_rng(0)
        samples = [np.asarray(arm.q_nominal, dtype=float)]
        samples += [arm.random_configuration(rng) for _ in range(FALLBACK_SAMPLES)]
        gravity = np.max([np.abs(arm.gravity(q)) for q in samples], axis=0)
        inertia = np.max([np.diag(arm.mass_matrix(q)) for q in samples], axis=0)
        fallback = FALLBACK_FACTOR * (gravity + FALLBACK_ACCELERATION * inertia)
        limits[missing] = np.maximum(fallback[missing], FALLBACK_FLOOR)
    return limits


def default_weights(
    arm: Arm,
    coordinates: str | TaskCoordinates | None = None,
    extra: tuple[ExtraCoordinate, ...] | list[ExtraCoordinate] = (),
) -> Weights:
    r"""Cost weights derived from the arm: each the inverse square of a tolerance.

    The paper's weights (section 4) read as "0.1 mm of position error is worth 10 mm/s
    of velocity error, 10 mm of small-manipulator offset and 10 N m of torque on a
    2000 N m joint (1 N m on a 200 N m one)". The same reading, generalised:

    * task position Q11 = 1/e_x² with e_x = 0.1 mm (:data:`POSITION_TOLERANCE`):
      1e8 [cost/m²], the paper's;
    * task orientation Q11 = 1/e_θ² with e_θ = e_x / 0.1 m = 1 mrad (an angle that
      moves a point 10 cm from the tip by 0.1 mm, :data:`TOOL_LENGTH`): 1e6 [cost/rad²];
    * task velocity Q22 = 1/(100 s⁻¹ · e)²: 10 mm/s and 0.1 rad/s
      (:data:`VELOCITY_RATE`, the paper's 1e4);
    * extra coordinates Q̃ = 1/(100 · e)²: 10 mm for positions (the paper's 1e4),
      0.1 rad for joint positions (:data:`EXTRA_RATIO`) – the task wins, the
      redundancy follows gently;
    * correction torque P_i = 1/(2 % · τmax_i)² (:data:`TORQUE_FRACTION`), so joints
      with small effort limits (wrists, a small positioner) are weighted more heavily
      and the correction is shared in proportion to what each joint can give. The
      paper's 10 N m on its 2000 N m joints and 1 N m on its 200 N m ones are 0.5 %;
      on the catalog arms 0.5 % lets a plant heavier than the model sag, while 2 %
      cuts every error and leaves the peak torque unchanged (it is set by gravity
      and the motion, not by the gains), and stays stable with plants lighter and
      heavier than the model (``tests/test_robustness.py``). Joints whose URDF gives no effort limit
      use :func:`effort_scale`'s fallback (the largest gravity torque over a seeded
      sample of configurations plus M_ii · 10 rad/s², doubled) instead;
    * joint velocity W = 0 when dim(x1A) = nv (the default extra coordinates see to
      that); with fewer coordinates than joints W = 1/(10 rad/s)², which damps the
      self-motion the cost would not see otherwise.

    Args:
        arm: the arm.
        coordinates: task coordinates; default :func:`default_coordinates`.
        extra: the extra coordinate blocks (their units set their tolerances).

    Returns:
        The :class:`Weights`.
    """
    task = task_coordinates(arm, coordinates)
    e_x = POSITION_TOLERANCE
    e_theta = e_x / TOOL_LENGTH
    if task.has_orientation:
        tolerance = np.array([e_x] * 3 + [e_theta] * 3)
    else:
        tolerance = np.full(task.size, e_x)
    extra_tolerance = []
    for block in extra:
        unit = e_theta if isinstance(block, JointPositions) else e_x
        extra_tolerance += [EXTRA_RATIO * unit] * block.size
    effort = effort_scale(arm)
    m = task.size + sum(block.size for block in extra)
    joint_velocity = 0.0 if m >= arm.nv else 1.0 / 10.0**2
    return Weights(
        task=1.0 / tolerance**2,
        velocity=1.0 / (VELOCITY_RATE * tolerance) ** 2,
        torque=1.0 / (TORQUE_FRACTION * effort) ** 2,
        extra=1.0 / np.array(extra_tolerance) ** 2 if extra_tolerance else 0.0,
        joint_velocity=joint_velocity,
    )


# --------------------------------------------------------------------------------------
# Start configuration
# --------------------------------------------------------------------------------------


def srdf_state(arm: Arm) -> tuple[np.ndarray, str] | None:
    """The SRDF's rest configuration of the arm, if one is usable: a start seed.

    The state is read by :func:`cartesian_lq.loading.read_srdf_state` (``*.srdf`` in
    ``../srdf`` relative to the URDF and next to it; a ``group_state`` named
    ``default``, ``home``, ``ready``, ``neutral``, ``initial`` or ``zero``, in that
    order, else the first usable one; values shifted by ±2π into the limits where that
    helps). Joints of the chain it does not name take the middle of their range.

    Args:
        arm: the arm (its URDF path, joints and limits).

    Returns:
        (q, "file.srdf:state") with q of shape (nq,) [rad], or None.
    """
    found = read_srdf_state(arm.urdf_path, arm.joint_names, arm.lower_limits, arm.upper_limits)
    if found is None:
        return None
    positions, label = found
    q = _midrange(arm)
    for name, value in positions.items():
        q[arm.joint_index(name)] = value
    return q, label


def _midrange(arm: Arm) -> np.ndarray:
    lower = np.maximum(arm.lower_limits, -math.pi)
    upper = np.minimum(arm.upper_limits, math.pi)
    middle = 0.5 * (lower + upper)
    return np.where(np.isfinite(middle), middle, 0.0)


def _margin_box(arm: Arm) -> tuple[np.ndarray, np.ndarray]:
    lower, upper = arm.lower_limits, arm.upper_limits
    span = upper - lower
    bounded = np.isfinite(span)
    margin = np.where(bounded, LIMIT_MARGIN * np.where(bounded, span, 0.0), 0.0)
    return np.where(bounded, lower + margin, -np.inf), np.where(bounded, upper - margin, np.inf)


def gravity_load(arm: Arm, q: object, effort: np.ndarray | None = None) -> np.ndarray:
    """Holding torque per joint as a fraction of its torque scale: |g_i(q)| / τ_i.

    Args:
        arm: the arm.
        q: configuration, shape (nq,) [rad].
        effort: the torque scales τ, shape (nv,) [N m or N]; default
            :func:`effort_scale` (the effort limits, or their stand-ins).

    Returns:
        Shape (nv,), dimensionless; above 1 the joint cannot hold the arm at q.
    """
    q = arm.check_configuration(q)
    effort = effort_scale(arm) if effort is None else np.asarray(effort, dtype=float)
    return np.abs(arm.gravity(q)) / effort


def _start_objective(
    arm: Arm, q: np.ndarray, task: TaskCoordinates, reach: float, effort: np.ndarray
) -> float:
    """Objective f of :func:`start_configuration`: log det(J Jᵀ), the margin and gravity terms."""
    J = _task_jacobian(arm, q, task, reach)
    sign, logdet = np.linalg.slogdet(J @ J.T + 1e-12 * np.eye(J.shape[0]))
    value = float(logdet) if sign > 0 else -np.inf
    lower, upper = arm.lower_limits, arm.upper_limits
    span = upper - lower
    bounded = np.isfinite(span) & (span > 0.0)
    if np.any(bounded):
        nearest = np.minimum(q[bounded] - lower[bounded], upper[bounded] - q[bounded])
        fraction = nearest / span[bounded]
        if np.any(fraction <= 0.0):
            return -np.inf
        value += float(np.sum(np.log(np.minimum(fraction / _MARGIN_ZONE, 1.0))))
    excess = np.maximum(np.abs(arm.gravity(q)) / effort - GRAVITY_FRACTION, 0.0)
    value -= GRAVITY_PENALTY * float(np.sum((excess / GRAVITY_FRACTION) ** 2))
    return value


def _ascend(
    arm: Arm,
    q: np.ndarray,
    task: TaskCoordinates,
    reach: float,
    box: tuple[np.ndarray, np.ndarray],
    effort: np.ndarray,
) -> tuple[np.ndarray, float]:
    """Projected gradient ascent of :func:`_start_objective` with backtracking."""
    lower, upper = box
    q = np.clip(q, lower, upper)
    value = _start_objective(arm, q, task, reach, effort)
    step = _ASCENT_STEP
    for _ in range(_ASCENT_STEPS):
        gradient = np.zeros(arm.nv)
        for i in range(arm.nv):
            dq = np.zeros(arm.nv)
            dq[i] = 1e-6
            gradient[i] = (
                _start_objective(arm, q + dq, task, reach, effort)
                - _start_objective(arm, q - dq, task, reach, effort)
            ) / 2e-6
        if not np.all(np.isfinite(gradient)) or np.linalg.norm(gradient) < 1e-8:
            break
        direction = gradient / np.linalg.norm(gradient)
        while step > 1e-4:
            candidate = np.clip(q + step * direction, lower, upper)
            candidate_value = _start_objective(arm, candidate, task, reach, effort)
            if candidate_value > value + 1e-9:
                break
            step *= 0.5
        else:
            break
        improvement = candidate_value - value
        q, value = candidate, candidate_value
        step = min(2.0 * step, _ASCENT_STEP)
        if improvement < 1e-6:
            break
    return q, value


def _above_base(arm: Arm, q: np.ndarray, task: TaskCoordinates) -> bool:
    """Whether every joint origin and the tip are on or above the base's xy-plane."""
    data = arm.create_data()
    pin.framesForwardKinematics(arm.model, data, q)
    frames = [arm.frame_id(task.frame), *(arm.frame_id(name) for name in arm.joint_names)]
    points = [arm.placement_from_data(data, frame).translation for frame in frames]
    return bool(min(point[2] for point in points) >= -1e-9)


def start_configuration(
    arm: Arm, coordinates: str | TaskCoordinates | None = None, *, seed: int = 0
) -> np.ndarray:
    """A start configuration: well inside the limits, away from singularities, self-holding.

    * A catalog arm on its catalog chain: its ``q_nominal`` (chosen by hand).
    * Otherwise a seed: the SRDF's default ``group_state`` if one is usable
      (:func:`srdf_state`), else the middle of the joint ranges (±π for very wide or
      unbounded joints); then improved by a few steps of projected gradient ascent
      (central differences, backtracking, at most 10 steps of at most 0.1 rad, so a
      good seed stays recognisable) on

      f(q) = log det(J Jᵀ) + Σ_bounded log(min(1, d_i / 0.25))
             − 100 Σ_i (max(0, ℓ_i(q) − 0.5) / 0.5)²,

      J the task Jacobian with its linear rows divided by the reach (a row scaling
      only adds a constant to log det, so units do not matter), d_i the distance of
      joint i to its nearer limit as a fraction of its range: the margin term is flat
      in the middle half of each range and falls to −∞ at the limits. ℓ_i =
      |g_i(q)| / τ_i is the gravity load (:func:`gravity_load`, τ =
      :func:`effort_scale`): the gravity term is zero while every joint holds the
      arm with at most half its torque (:data:`GRAVITY_FRACTION`) and grows
      quadratically beyond (:data:`GRAVITY_PENALTY`: ℓ = 0.6 costs 4, ℓ = 1 costs
      100), so a start leaves each joint at least half its effort for the motion and
      the feedback. q is kept inside the limits shrunk by 10 % of each range
      (:data:`LIMIT_MARGIN`).
    * If the result is still badly conditioned (:func:`task_conditioning` < 0.05,
      e.g. a seed on a singularity, where the gradient vanishes by symmetry: the
      middle of a UR's ranges is the stretched arm) or some joint's gravity load is
      above 0.5 (a seed where the arm cannot hold itself with that margin, PR2's
      outstretched shoulder), the same ascent also runs from 24 seeded random
      configurations inside that box. The winner is the best by, in this order:
      every gravity load at most 0.5, every joint and the tip above the base's
      xy-plane (an arm on a table), f.

    Args:
        arm: the arm.
        coordinates: task coordinates; default :func:`default_coordinates`.
        seed: seed of the random search.

    Returns:
        q0, shape (nq,) [rad].
    """
    task = task_coordinates(arm, coordinates)
    name = arm.metadata.get("catalog")
    if isinstance(name, str) and name in CATALOG:
        nominal = np.asarray(CATALOG[name].q_nominal, dtype=float)
        if nominal.shape == (arm.nq,) and np.allclose(nominal, arm.q_nominal):
            return np.array(arm.q_nominal, dtype=float)
    found = srdf_state(arm)
    seed_q = found[0] if found is not None else _midrange(arm)
    reach = arm_reach(arm)
    box = _margin_box(arm)
    effort = effort_scale(arm)

    def holds(q: np.ndarray) -> bool:
        return bool(np.max(gravity_load(arm, q, effort)) <= GRAVITY_FRACTION)

    best, best_value = _ascend(arm, seed_q, task, reach, box, effort)
    if task_conditioning(arm, best, task) < _WELL_CONDITIONED or not holds(best):
        rng = np.random.default_rng(seed)
        best_key = (holds(best), _above_base(arm, best, task), best_value)
        for _ in range(_RANDOM_STARTS):
            start = np.clip(arm.random_configuration(rng, LIMIT_MARGIN), *box)
            q, value = _ascend(arm, start, task, reach, box, effort)
            key = (holds(q), _above_base(arm, q, task), value)
            if key > best_key:
                best, best_key = q, key
    return best


# --------------------------------------------------------------------------------------
# Trajectories
# --------------------------------------------------------------------------------------


def trajectory_plane(
    arm: Arm, q0: object, coordinates: str | TaskCoordinates | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """In-plane axes (u, v) and normal n of the trajectories at the tip pose of q0.

    For ``"planar"`` coordinates the plane is the base xy-plane (n = z). Otherwise it
    is the plane through the tip normal to the direction from the base origin to the
    tip: moving in it changes the tip's distance from the base only to second order,
    so a path in it stays clear of both the outer (stretched) and the inner boundary
    of the workspace. In both cases u = normalise(z × r̂) is horizontal and tangential
    (r̂ the base-to-tip direction; x if the tip is above the base) and v = n × u.

    Args:
        arm: the arm.
        q0: the configuration at whose tip position the plane is taken, shape (nq,)
            [rad].
        coordinates: task coordinates, as :func:`task_coordinates` takes them (their
            frame is the tip; ``"planar"`` ones give the base xy-plane); default
            :func:`default_coordinates`.

    Returns:
        (u, v, n), each shape (3,), orthonormal, u × v = n.
    """
    task = task_coordinates(arm, coordinates)
    q0 = arm.check_configuration(q0, "q0")
    tip = arm.frame_position(q0, task.frame)
    z = np.array([0.0, 0.0, 1.0])
    radial = tip.copy()
    if task.kind == "planar":
        radial[2] = 0.0
    norm = float(np.linalg.norm(radial))
    radial = radial / norm if norm > 1e-9 else z
    normal = z if task.kind == "planar" else radial
    u = np.cross(z, radial)
    if np.linalg.norm(u) < 1e-9:
        u = np.array([1.0, 0.0, 0.0]) - normal[0] * normal
    u = u / np.linalg.norm(u)
    v = np.cross(normal, u)
    return u, v, normal


class _StrokeThereAndBack(Reference):
    """start → start + offset → start ..., minimum-jerk strokes of half a period each."""

    def __init__(self, start: np.ndarray, offset: np.ndarray, period: float) -> None:
        self.start, self.offset, self.period = start, offset, period

    def evaluate(self, times: np.ndarray) -> tuple:
        half = 0.5 * self.period
        phase = np.mod(np.maximum(times, 0.0), self.period)
        back = phase >= half
        tau = np.where(back, phase - half, phase) / half
        shape = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        rate = 30.0 * tau**2 * (1.0 - tau) ** 2 / half
        shape = np.where(back, 1.0 - shape, shape)
        rate = np.where(back, -rate, rate) * (times >= 0.0)
        return self.start + shape[:, None] * self.offset, rate[:, None] * self.offset, None, None


def joint_speed_ratio(
    arm: Arm,
    q0: object,
    reference: Reference,
    coordinates: str | TaskCoordinates | None = None,
    duration: float = DEFAULT_PERIOD,
) -> float:
    """Largest |q̇_i| / v_max,i along ``reference`` from q0, by a kinematic preimage.

    A tool for the defaults, not the controller: the joint path is the damped
    least-squares preimage of the reference's velocity (the tip Jacobian's task rows,
    linear ones over :func:`arm_reach`, damping λ² = 1e-6), with half the pose error
    corrected per instant, at 100 instants over ``duration``. Joints without a speed
    limit do not count.

    Args:
        arm: the arm.
        q0: start configuration, shape (nq,) [rad], on the reference's start.
        reference: the trajectory, in the base frame.
        coordinates: task coordinates; default :func:`default_coordinates`.
        duration: time span [s], > 0.

    Returns:
        The ratio (0 if no joint has a speed limit); above 1, a joint would have to
        exceed its limit to follow the reference.
    """
    task = task_coordinates(arm, coordinates)
    q = arm.check_configuration(q0, "q0").copy()
    duration = positive_float("duration", duration)
    limits = arm.velocity_limits
    limited = np.isfinite(limits)
    if not limited.any():
        return 0.0
    scale = arm_reach(arm)
    rows = slice(None) if task.has_orientation else list(TASK_KINDS[task.kind])
    times = np.linspace(0.0, duration, _PREIMAGE_SAMPLES + 1)
    dt = times[1] - times[0]
    peak = 0.0
    for t in times[:-1]:
        sample = reference.sample(t)
        placement = arm.frame_placement(q, task.frame)
        velocity = np.concatenate((sample.velocity / scale, np.zeros(3)))
        error = np.concatenate(((sample.position - placement.translation) / scale, np.zeros(3)))
        if task.has_orientation and sample.rotation is not None:
            velocity[3:] = sample.angular_velocity
            error[3:] = pin.log3(sample.rotation @ placement.rotation.T)
        J = _task_jacobian(arm, q, task, scale)
        # the path's joint speed (the reference velocity alone) and the step taken
        # (with the correction of the error)
        rates = np.column_stack((velocity[rows], (velocity + _PREIMAGE_GAIN * error / dt)[rows]))
        damped = J @ J.T + _PREIMAGE_DAMPING * np.eye(J.shape[0])
        speed, step = (J.T @ np.linalg.solve(damped, rates)).T
        peak = max(peak, float(np.max(np.abs(speed[limited]) / limits[limited])))
        q = pin.integrate(arm.model, q, step * dt)
    return peak


def default_period(
    kind: str,
    arm: Arm,
    q0: object,
    coordinates: str | TaskCoordinates | None = None,
    size: float | None = None,
) -> float:
    """The default period [s] of a standard trajectory: 2 s, or longer for a slow arm.

    :data:`DEFAULT_PERIOD`, stretched by r / :data:`SPEED_FRACTION` when the trajectory
    at that period asks some joint for a speed ratio r > :data:`SPEED_FRACTION` of its
    URDF limit (:func:`joint_speed_ratio` over one period and the fade-in); the joint
    path keeps its shape, so its speeds fall as 1/period.

    Args:
        kind: one of :data:`TRAJECTORIES`.
        arm: the arm.
        q0: start configuration, shape (nq,) [rad].
        coordinates: task coordinates; default :func:`default_coordinates`.
        size: trajectory size [m]; default 5 % of the reach.
    """
    reference = make_trajectory(kind, arm, q0, coordinates, size, DEFAULT_PERIOD)
    span = DEFAULT_PERIOD * (1.0 + RAMP_FRACTION)
    ratio = joint_speed_ratio(arm, q0, reference, coordinates, span)
    return DEFAULT_PERIOD * max(1.0, ratio / SPEED_FRACTION)


def make_trajectory(
    kind: str,
    arm: Arm,
    q0: object,
    coordinates: str | TaskCoordinates | None = None,
    size: float | None = None,
    period: float | None = None,
) -> Reference:
    """A standard trajectory that starts at rest at the tip pose of q0.

    With p0 the tip position at q0, (u, v, n) from :func:`trajectory_plane`, s = size
    and T = period:

    * ``"circle"``: radius s in the (u, v) plane through p0, centre p0 − s u, one turn
      per T, faded in over T/4 (``ramp_time``);
    * ``"line"``: p0 → p0 + s u → p0 ..., minimum-jerk strokes of T/2 each (at rest at
      both ends of every stroke);
    * ``"figure8"``: lemniscate of Gerono crossing at p0, half width s along u, one
      eight per T, faded in over T/4;
    * ``"sine"``: p0 + s sin(2π t/T) v, faded in over T/4;
    * ``"point"``: a set point p0 + s u reached by a minimum-jerk move of T/2, then
      held (a step would ask for an impulsive torque).

    For ``"pose"`` coordinates the orientation is held at the tip's rotation at q0.

    Args:
        kind: one of :data:`TRAJECTORIES`.
        arm: the arm.
        q0: start configuration, shape (nq,) [rad].
        coordinates: task coordinates; default :func:`default_coordinates`.
        size: s [m], > 0; default 5 % of :func:`arm_reach`.
        period: T [s], > 0; default :func:`default_period` (2 s unless a joint's speed
            limit asks for longer).

    Raises:
        ParameterError: unknown kind, size or period not positive.
    """
    kind = choice("trajectory", kind, TRAJECTORIES)
    task = task_coordinates(arm, coordinates)
    q0 = arm.check_configuration(q0, "q0")
    size = SIZE_FRACTION * arm_reach(arm) if size is None else positive_float("size", size)
    if period is None:
        period = default_period(kind, arm, q0, task, size)
    period = positive_float("period", period)
    placement = arm.frame_placement(q0, task.frame)
    p0 = placement.translation.copy()
    u, v, _ = trajectory_plane(arm, q0, task)
    ramp = RAMP_FRACTION * period
    reference: Reference
    if kind == "circle":
        reference = Circle(p0 - size * u, size, period, axes=(u, v), ramp_time=ramp)
    elif kind == "figure8":
        reference = FigureEight(p0, size, period, axes=(u, v), ramp_time=ramp)
    elif kind == "sine":
        reference = Sinusoid(p0, size * v, period, ramp_time=ramp)
    elif kind == "line":
        reference = _StrokeThereAndBack(p0, size * u, period)
    else:
        reference = MinimumJerk(p0, p0 + size * u, 0.5 * period)
    if task.has_orientation:
        reference = reference.with_orientation(placement.rotation)
    return reference
