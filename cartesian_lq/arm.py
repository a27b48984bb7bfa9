"""The arm model: a serial chain of a URDF with the terms of eq. (1) and the pose of eq. (3).

All positions, rotations and Jacobians are expressed in the *base* frame (the base link
of the chain), which is fixed. Joint velocities are Pinocchio's ``v`` (here ``nq == nv``:
continuous joints are modelled as revolute).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin
from lxml import etree

from . import charts
from ._checks import as_vector
from .actuators import Actuators
from .errors import (
    FrameNotFoundError,
    MasslessJointError,
    MissingDynamicsError,
    NonFiniteError,
    ParameterError,
    ShapeError,
)
from .loading import ChainModel

FRAME_TYPE_ORDER = (
    pin.FrameType.BODY,
    pin.FrameType.OP_FRAME,
    pin.FrameType.JOINT,
    pin.FrameType.FIXED_JOINT,
    pin.FrameType.SENSOR,
)
"""Which frame a name means when several Pinocchio frames share it: a link's BODY
frame first (a fixed joint is often named like its child link), then an operational
frame, then a joint's frame."""

SINGULAR_MASS_RTOL = 1e-10
"""M + J_a counts as singular where its smallest eigenvalue is below this fraction of
its largest (a joint that moves 1e-10 of the arm's largest inertia about its axis)."""

DYNAMICS_SAMPLES = 4
"""Seeded random configurations, besides q_nominal, at which M + J_a is checked."""

NULL_COMPONENT_FRACTION = 0.3
"""A joint is named as moving no mass when its component of a null vector of M + J_a
is at least this fraction of the vector's largest component."""


class Arm:
    """A serial arm: Pinocchio model of one chain of a URDF, with limits and friction.

    Build it with :func:`cartesian_lq.load_arm`. The Pinocchio ``model`` is never mutated
    after construction; the methods below share one internal ``pinocchio.Data`` and are
    therefore not thread-safe (use :meth:`create_data` and Pinocchio directly for that).

    Args:
        chain: the serial chain the loader built (model, joints, limits, tip).
        name: catalog name; default the URDF file's stem.
        q_nominal: nominal configuration, shape (nq,) [rad or m]; default the middle of
            the joint ranges.
        metadata: the catalog entry's extra data (e.g. ``extra`` coordinates).

    Attributes:
        name: catalog name or URDF file stem.
        model: Pinocchio model of the chain.
        nq, nv: configuration and velocity sizes (equal).
        base, tip: base and tip link names.
        joint_names: movable joints, base to tip, shape (nv,).
        q_nominal: nominal configuration, shape (nq,) [rad or m].
        lower_limits, upper_limits: position limits, shape (nq,) [rad or m].
        effort_limits: shape (nv,) [N m or N]; ``inf`` where the URDF gives none.
        velocity_limits: shape (nv,) [rad/s or m/s]; ``inf`` where the URDF gives none.
        damping: viscous friction, the diagonal of V in eq. (1), from
            ``<dynamics damping>``, shape (nv,) [N m s/rad].
        actuators: the default actuator model of eq. (2): ideal torque sources, with
            the rotor inertia J_a the description gives (MJCF ``armature``).
    """

    def __init__(
        self,
        chain: ChainModel,
        *,
        name: str | None = None,
        q_nominal: Sequence[float] | None = None,
        metadata: Mapping[str, object] | None = None,
    ) -> None:
        self._chain = chain
        self.model: pin.Model = chain.model
        self.name = name or chain.urdf_path.stem
        self.nq = int(self.model.nq)
        self.nv = int(self.model.nv)
        self.base = chain.base
        self.tip = chain.tip
        self.joint_names = chain.joint_names
        self.locked_joints = dict(chain.locked_joints)
        self.metadata = dict(metadata or {})
        self._data = self.model.createData()
        self.lower_limits = np.array(self.model.lowerPositionLimit, dtype=float)
        self.upper_limits = np.array(self.model.upperPositionLimit, dtype=float)
        self.effort_limits = _positive_or_inf(self.model.effortLimit)
        self.velocity_limits = _positive_or_inf(self.model.velocityLimit)
        self.damping = np.array(self.model.damping, dtype=float)
        self.actuators = Actuators.ideal(self.effort_limits)
        if chain.rotor_inertia is not None:  # the description's drives (MJCF armature)
            self.actuators = Actuators(
                np.asarray(chain.rotor_inertia, dtype=float),
                np.zeros(self.nv),
                np.ones(self.nv),
                self.actuators.command_limit,
            )
        self.frame_names = tuple(frame.name for frame in self.model.frames)
        self._frame_ids = _frame_index(self.model)
        self._dynamics_checked: dict[bytes, tuple[type[MissingDynamicsError], str, tuple]] = {}
        self._tip_id = self.frame_id(self.tip)
        self._base_id = self.frame_id(self.base)
        # The base sits above every joint of the chain: its placement is constant.
        pin.framesForwardKinematics(self.model, self._data, pin.neutral(self.model))
        world_to_base = self._data.oMf[self._base_id].copy()
        self.base_in_world = world_to_base
        self._base_is_world = world_to_base.isIdentity(1e-14)
        self._rotation_world_to_base = world_to_base.rotation.T.copy()
        midrange = _midrange(self.lower_limits, self.upper_limits)
        nominal = midrange if q_nominal is None else q_nominal
        # A copy: the caller's array must not become read-only below.
        self.q_nominal = self.check_configuration(nominal, "q_nominal").copy()
        for array in (
            self.lower_limits,
            self.upper_limits,
            self.effort_limits,
            self.velocity_limits,
            self.damping,
            self.q_nominal,
        ):
            array.setflags(write=False)

    # ------------------------------------------------------------------ basics
    @property
    def urdf_path(self) -> Path:
        """The URDF file the arm was read from."""
        return self._chain.urdf_path

    @property
    def urdf_xml(self) -> str:
        """URDF text from which Pinocchio built the full (unreduced) model."""
        return self._chain.urdf_xml

    @property
    def chain(self) -> ChainModel:
        """What loading found: the description's format, the tip and why, locked joints."""
        return self._chain

    @property
    def package_dirs(self) -> tuple[str, ...]:
        """Folders against which ``package://`` URIs resolve."""
        return self._chain.package_dirs

    @property
    def friction_matrix(self) -> np.ndarray:
        """V of eq. (1): diagonal viscous friction, shape (nv, nv) [N m s/rad]."""
        return np.diag(self.damping)

    @property
    def tip_frame_id(self) -> int:
        """Pinocchio frame index of the tip."""
        return self._tip_id

    def __repr__(self) -> str:
        return f"Arm({self.name!r}, nv={self.nv}, base={self.base!r}, tip={self.tip!r})"

    def create_data(self) -> pin.Data:
        """A new ``pinocchio.Data`` for this arm's model."""
        return self.model.createData()

    def frame_id(self, frame: str | None) -> int:
        """Pinocchio index of a frame (link or joint name); ``None`` is the tip.

        A name that is a link's means that link's BODY frame, even where a joint (or an
        operational frame) has the same name; a joint's or operational frame only where
        no link has the name (:data:`FRAME_TYPE_ORDER`).

        Args:
            frame: a link, joint or frame name; None for the tip.

        Raises:
            FrameNotFoundError: no such frame; the message lists the frames that exist.
        """
        if frame is None:
            return self._tip_id
        index = self._frame_ids.get(frame) if isinstance(frame, str) else None
        if index is None:
            raise FrameNotFoundError(str(frame), self.frame_names)
        return index

    @property
    def unknown_effort_joints(self) -> tuple[str, ...]:
        """Joints whose URDF gives no effort limit (``effort="0"`` or none), base first."""
        limits = np.asarray(self.model.effortLimit, dtype=float)
        return tuple(
            name for name, limit in zip(self.joint_names, limits, strict=True) if limit <= 0
        )

    @property
    def massless_links(self) -> tuple[str, ...]:
        """Links moved by the chain's joints whose URDF gives them no mass and no inertia.

        A link counts when it has no ``<inertial>``, or one with zero mass and a zero
        inertia tensor. Links rigidly fixed to the base are not moved and never count.
        """
        try:
            root = etree.fromstring(self.urdf_xml.encode("utf-8"))
        except etree.XMLSyntaxError:
            return ()
        empty = {link.get("name") for link in root.findall("link") if _is_massless(link)}
        moving = [
            frame.name
            for frame in self.model.frames
            if frame.type == pin.FrameType.BODY and frame.parentJoint > 0
        ]
        return tuple(name for name in dict.fromkeys(moving) if name in empty)

    def require_dynamics(self, actuators: Actuators | None = None) -> None:
        """Check that the description carries dynamics the controller and plants can use.

        Two checks, in this order, cached per rotor inertia:

        1. The links moved by the joints carry some mass or inertia (a kinematic-only
           URDF, without ``<inertial>``, carries none): else MissingDynamicsError.
        2. M(q) + J_a of eq. (1)-(2) (J_a the actuators' rotor inertia) is regular at
           ``q_nominal`` and at :data:`DYNAMICS_SAMPLES` seeded random configurations
           within the limits: its smallest eigenvalue is at least
           :data:`SINGULAR_MASS_RTOL` times its largest. Else MasslessJointError names
           the joints with the largest components of the null vectors (at least
           :data:`NULL_COMPONENT_FRACTION` of the largest): joints whose links beyond
           have no inertia about their axis.

        Loading, kinematics, charts and the viewer never call this; the controllers
        and plants call it first in their constructors.

        Args:
            actuators: the actuator model whose rotor inertia J_a [kg m²] is added;
                default the arm's (ideal, J_a = 0). Actuators of another size are
                not checked here (the caller reports the size).

        Raises:
            MissingDynamicsError: no link moved by the chain has a mass or an inertia.
            MasslessJointError: M + J_a is singular (a MissingDynamicsError too).
        """
        actuators = self.actuators if actuators is None else actuators
        if actuators.size != self.nv:
            return
        rotor = np.asarray(actuators.rotor_inertia, dtype=float)
        key = rotor.tobytes()
        if key not in self._dynamics_checked:
            self._dynamics_checked[key] = self._dynamics_problem(rotor)
        kind, message, args = self._dynamics_checked[key]
        if message:
            raise kind(message, *args)

    def _dynamics_problem(self, rotor: np.ndarray) -> tuple[type[MissingDynamicsError], str, tuple]:
        """(error class, one-line message, extra arguments), the message empty if none."""
        massless = self.massless_links
        moved = [self.model.inertias[j] for j in range(1, self.model.njoints)]
        if all(i.mass <= 0.0 and not np.any(i.inertia) for i in moved):
            listed = ", ".join(massless) if massless else "every moving link"
            return (
                MissingDynamicsError,
                f"arm {self.name!r} has no dynamics: no link its joints move has a mass or "
                f"an inertia (no <inertial> on {listed}); kinematics, charts and the viewer "
                "work, the controller and the plants need the masses: give those links an "
                "<inertial> (mass, origin, inertia) in the URDF",
                (massless,),
            )
        rng = np.random.default_rng(0)
        samples = [np.asarray(self.q_nominal, dtype=float)]
        samples += [self.random_configuration(rng) for _ in range(DYNAMICS_SAMPLES)]
        data = self.model.createData()
        named: set[int] = set()
        worst = (np.inf, 0.0)
        for q in samples:
            M = pin.crba(self.model, data, q)
            M = np.triu(M) + np.triu(M, 1).T + np.diag(rotor)
            values, vectors = np.linalg.eigh(M)
            largest = float(values[-1])
            singular = values <= SINGULAR_MASS_RTOL * max(largest, 0.0)
            if not np.any(singular):
                continue
            if values[0] / max(largest, 1e-300) < worst[0] / max(worst[1], 1e-300):
                worst = (float(values[0]), largest)
            for vector in vectors[:, singular].T:
                size = np.abs(vector)
                named.update(np.flatnonzero(size >= NULL_COMPONENT_FRACTION * size.max()))
        if not named:
            return (MissingDynamicsError, "", ())
        joints = tuple(self.joint_names[i] for i in sorted(named))
        beyond = f"; links without <inertial> it moves: {', '.join(massless)}" if massless else ""
        return (
            MasslessJointError,
            f"arm {self.name!r}: joint(s) {', '.join(joints)} move no inertia about their "
            f"axis, so M + J_a is singular (smallest eigenvalue {worst[0]:.3g} of largest "
            f"{worst[1]:.3g} kg m^2){beyond}; give the links beyond an <inertial> in the "
            "URDF, or the actuators a rotor inertia J_a (Actuators.rotor_inertia [kg m^2])",
            (joints, massless),
        )

    def joint_index(self, joint: str) -> int:
        """Index in q and v of a joint of the chain.

        Args:
            joint: the joint's name.

        Raises:
            FrameNotFoundError: the joint is not one of :attr:`joint_names`.
        """
        if joint not in self.joint_names:
            raise FrameNotFoundError(joint, self.joint_names, what="joint")
        return self.joint_names.index(joint)

    def check_configuration(self, q: object, name: str = "q") -> np.ndarray:
        """Return q as a finite float array of shape (nq,), or raise ShapeError/NonFiniteError.

        Args:
            q: the configuration given, shape (nq,) [rad or m].
            name: its name in the error message.
        """
        return as_vector(name, q, self.nq)

    def check_velocity(self, v: object, name: str = "v") -> np.ndarray:
        """Return v as a finite float array of shape (nv,), or raise ShapeError/NonFiniteError.

        Args:
            v: the joint velocity given, shape (nv,) [rad/s or m/s].
            name: its name in the error message.
        """
        return as_vector(name, v, self.nv)

    # ---------------------------------------------------------- dynamics (eq. 1)
    def mass_matrix(self, q: object) -> np.ndarray:
        """M(q) of eq. (1) from CRBA, full and symmetric, shape (nv, nv) [kg m^2].

        Args:
            q: configuration, shape (nq,) [rad].
        """
        q = self.check_configuration(q)
        M = pin.crba(self.model, self._data, q)
        return np.triu(M) + np.triu(M, 1).T

    def nonlinear_effects(self, q: object, v: object) -> np.ndarray:
        """n(q, q̇) of eq. (1): Coriolis and centrifugal torques, gravity excluded.

        Args:
            q: configuration, shape (nq,) [rad].
            v: joint velocity, shape (nv,) [rad/s].

        Returns:
            Shape (nv,) [N m].
        """
        q = self.check_configuration(q)
        v = self.check_velocity(v)
        nle = pin.nonLinearEffects(self.model, self._data, q, v).copy()
        return nle - pin.computeGeneralizedGravity(self.model, self._data, q)

    def gravity(self, q: object) -> np.ndarray:
        """g(q) of eq. (1), shape (nv,) [N m].

        Args:
            q: configuration, shape (nq,) [rad].
        """
        q = self.check_configuration(q)
        return pin.computeGeneralizedGravity(self.model, self._data, q).copy()

    def forward_dynamics(
        self, q: object, v: object, tau: object, actuators: Actuators | None = None
    ) -> np.ndarray:
        """Joint acceleration of eq. (1)-(2) for a joint torque τ (no actuator) [rad/s^2].

        Solves M q̈ = τ - n(q, q̇) - V q̇ - g(q) with Pinocchio's ABA; with ``actuators``
        given, ``tau`` is the actuator command u_a and
        (M + J_a) q̈ = B_a u_a - n - (V + C_a) q̇ - g.

        Args:
            q: configuration, shape (nq,) [rad].
            v: joint velocity, shape (nv,) [rad/s].
            tau: joint torque τ, or with ``actuators`` the command u_a, shape (nv,) [N m].
            actuators: the actuator model of eq. (2); None: τ acts on the joints directly.
        """
        q = self.check_configuration(q)
        v = self.check_velocity(v)
        tau = as_vector("tau", tau, self.nv)
        if actuators is None:
            return pin.aba(self.model, self._data, q, v, tau - self.damping * v).copy()
        if actuators.size != self.nv:
            raise ShapeError(f"actuators describe {actuators.size} joints, the arm has {self.nv}")
        torque = actuators.gain * tau - (self.damping + actuators.damping) * v
        M = self.mass_matrix(q) + np.diag(actuators.rotor_inertia)
        rhs = torque - pin.nonLinearEffects(self.model, self._data, q, v)
        return np.linalg.solve(M, rhs)

    # ------------------------------------------------------- kinematics (eq. 3)
    def frame_placement(self, q: object, frame: str | None = None) -> pin.SE3:
        """Placement of ``frame`` (default: the tip) in the base frame.

        Args:
            q: configuration, shape (nq,) [rad].
            frame: a link, joint or frame name (:meth:`frame_id`); default the tip.
        """
        q = self.check_configuration(q)
        frame_id = self.frame_id(frame)
        pin.framesForwardKinematics(self.model, self._data, q)
        return self._in_base(self._data.oMf[frame_id])

    def frame_position(self, q: object, frame: str | None = None) -> np.ndarray:
        """Origin of ``frame`` in the base frame, shape (3,) [m].

        Args:
            q: configuration, shape (nq,) [rad].
            frame: a link, joint or frame name (:meth:`frame_id`); default the tip.
        """
        return self.frame_placement(q, frame).translation.copy()

    def frame_rotation(self, q: object, frame: str | None = None) -> np.ndarray:
        """Rotation of ``frame`` relative to the base frame, shape (3, 3).

        Args:
            q: configuration, shape (nq,) [rad].
            frame: a link, joint or frame name (:meth:`frame_id`); default the tip.
        """
        return self.frame_placement(q, frame).rotation.copy()

    def frame_positions(self, q: object, frame: str | None = None) -> np.ndarray:
        """Origins of ``frame`` (default: the tip) along a joint trajectory, in the base frame.

        One forward-kinematics pass per configuration, only this frame updated.

        Args:
            q: configurations, shape (K, nq) [rad].
            frame: frame name; default the tip.

        Returns:
            Shape (K, 3) [m].

        Raises:
            ShapeError, NonFiniteError: q is not a finite (K, nq) array.
            FrameNotFoundError: an unknown frame name.
        """
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or q.shape[1] != self.nq:
            raise ShapeError(f"q must have shape (K, {self.nq}), got shape {q.shape}")
        if not np.all(np.isfinite(q)):
            raise NonFiniteError("q must be finite")
        frame_id = self.frame_id(frame)
        return self.base_from_world(self.world_trajectories(q, (frame_id,))[0][frame_id])[0]

    def base_from_world(
        self, positions: np.ndarray, rotations: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """World positions (K, 3) [m] and rotations (K, 3, 3) expressed in the base frame.

        p_base = Rᵀ (p_world − t) and R_base = Rᵀ R_world for the fixed base placement
        (R, t) in the world.

        Args:
            positions: world positions, shape (K, 3) [m].
            rotations: world rotations, shape (K, 3, 3), or None.
        """
        base = self.base_in_world
        in_base = (positions - base.translation) @ base.rotation
        if rotations is None:
            return in_base, None
        return in_base, np.einsum("ji,kjl->kil", base.rotation, rotations)

    def world_trajectories(
        self, q: np.ndarray, frame_ids: Sequence[int], rotation_id: int | None = None
    ) -> tuple[dict[int, np.ndarray], np.ndarray | None]:
        """World origins of frames along a trajectory q (K, nq), q not checked.

        Returns ({frame id: origins (K, 3) [m]}, rotations of ``rotation_id`` (K, 3, 3),
        or None without ``rotation_id``).

        Args:
            q: configurations, shape (K, nq) [rad].
            frame_ids: Pinocchio indices of the frames whose origins are returned.
            rotation_id: Pinocchio index of the frame whose rotations are returned, or None.
        """
        count = q.shape[0]
        ids = tuple(dict.fromkeys(frame_ids))  # each frame once, in order
        if rotation_id is not None and rotation_id not in ids:
            ids += (rotation_id,)
        world = {frame_id: np.empty((count, 3)) for frame_id in ids}
        rotation = None if rotation_id is None else np.empty((count, 3, 3))
        model, data = self.model, self._data
        for k, qk in enumerate(q):
            pin.forwardKinematics(model, data, qk)
            for frame_id in ids:
                placement = pin.updateFramePlacement(model, data, frame_id)
                world[frame_id][k] = placement.translation
                if rotation is not None and frame_id == rotation_id:
                    rotation[k] = placement.rotation
        return world, rotation

    def frame_jacobian(self, q: object, frame: str | None = None) -> np.ndarray:
        """Jacobian of ``frame``'s origin velocity and angular velocity, in base axes.

        Args:
            q: configuration, shape (nq,) [rad].
            frame: a link, joint or frame name (:meth:`frame_id`); default the tip.

        Returns:
            Shape (6, nv): rows [linear velocity [m/s]; angular velocity [rad/s]] per
            unit joint velocity, both expressed in the base frame (Pinocchio's
            LOCAL_WORLD_ALIGNED, rotated into the base).
        """
        q = self.check_configuration(q)
        frame_id = self.frame_id(frame)
        pin.computeJointJacobians(self.model, self._data, q)
        pin.updateFramePlacements(self.model, self._data)
        return self.frame_jacobian_from_data(self._data, frame_id)

    def frame_jacobian_from_data(self, data: pin.Data, frame_id: int) -> np.ndarray:
        """:meth:`frame_jacobian` from a ``data`` already holding joint Jacobians.

        ``pinocchio.computeJointJacobians`` and ``updateFramePlacements`` must have
        been run on ``data``. Shape (6, nv), base axes.

        Args:
            data: Pinocchio data of this arm's model (see above).
            frame_id: the frame's Pinocchio index.
        """
        J = pin.getFrameJacobian(self.model, data, frame_id, pin.LOCAL_WORLD_ALIGNED)
        if self._base_is_world:
            return J
        R = self._rotation_world_to_base
        return np.vstack((R @ J[:3], R @ J[3:]))

    def placement_from_data(self, data: pin.Data, frame_id: int) -> pin.SE3:
        """Placement in the base frame of a frame of ``data`` (placements updated).

        Args:
            data: Pinocchio data of this arm's model, frame placements updated.
            frame_id: the frame's Pinocchio index.
        """
        return self._in_base(data.oMf[frame_id])

    def _in_base(self, world_placement: pin.SE3) -> pin.SE3:
        if self._base_is_world:
            return world_placement.copy()
        return self.base_in_world.actInv(world_placement)

    def pose(self, q: object, frame: str | None = None, chart: str = "zyz") -> np.ndarray:
        """Hand pose p = [x, y, z, angles] of eq. (3) in the base frame.

        Args:
            q: configuration, shape (nq,) [rad].
            frame: frame name; default the tip.
            chart: ``"zyz"`` (R = Rz(φ) Ry(θ) Rz(ψ), angles [φ, θ, ψ]) or ``"rpy"``
                (R = Rz(yaw) Ry(pitch) Rx(roll), angles [roll, pitch, yaw]).

        Returns:
            Shape (6,): position [m] then angles [rad].
        """
        placement = self.frame_placement(q, frame)
        angles = charts.angles_from_rotation(placement.rotation, chart)
        return np.concatenate((placement.translation, angles))

    def pose_jacobian(self, q: object, frame: str | None = None, chart: str = "zyz") -> np.ndarray:
        """J(q) = dp/dq of eq. (3), shape (6, nv).

        The position rows are the frame's linear Jacobian in base axes; the angle rows
        are J_ωE⁻¹(p_E) J_ωq(q), J_ωq the angular-velocity Jacobian, exactly as the
        paper builds them. Singular where the chart is (sin θ = 0 for ``"zyz"``,
        cos(pitch) = 0 for ``"rpy"``).

        Args:
            q: configuration, shape (nq,) [rad].
            frame: a link, joint or frame name (:meth:`frame_id`); default the tip.
            chart: the Euler chart of the angle rows: ``"zyz"`` or ``"rpy"``.
        """
        q = self.check_configuration(q)
        frame_id = self.frame_id(frame)
        pin.computeJointJacobians(self.model, self._data, q)
        pin.updateFramePlacements(self.model, self._data)
        J = self.frame_jacobian_from_data(self._data, frame_id)
        rotation = self.placement_from_data(self._data, frame_id).rotation
        angles = charts.angles_from_rotation(rotation, chart)
        angle_rows = charts.inverse_angular_velocity_matrix(angles, chart) @ J[3:]
        return np.vstack((J[:3], angle_rows))

    # ---------------------------------------------------------------- variants
    def with_inertia_scaled(self, factor: float) -> Arm:
        """A copy whose link masses and inertias are multiplied by ``factor`` (> 0).

        Used as a plant that differs from the controller's model.

        Args:
            factor: the factor on every link's mass and inertia, > 0.
        """
        if not np.isfinite(factor) or factor <= 0.0:
            raise ParameterError(f"inertia scale factor must be positive, got {factor}")
        model = pin.Model(self.model)
        for index in range(1, model.njoints):
            inertia = model.inertias[index]
            model.inertias[index] = pin.Inertia(
                inertia.mass * factor, inertia.lever.copy(), inertia.inertia * factor
            )
        return self.with_model(model, f"{self.name} (inertia x{factor:g})")

    def with_model(self, model: pin.Model, name: str) -> Arm:
        """A copy of this arm (chain, limits, nominal, metadata) on another Pinocchio model.

        For plants that differ from the controller's model in their inertias or
        friction (:mod:`cartesian_lq.perturbations`). ``model`` must be this chain's
        model with other numbers (same joints and frames); it is not copied and must not
        be modified afterwards.

        Args:
            model: this chain's Pinocchio model with other numbers.
            name: the copy's name.

        Raises:
            ParameterError: ``model`` has other joints than this arm's.
        """
        if model.nq != self.nq or model.nv != self.nv or model.njoints != self.model.njoints:
            raise ParameterError(
                f"the model has nq={model.nq}, nv={model.nv}, {model.njoints} joints; "
                f"{self.name} has nq={self.nq}, nv={self.nv}, {self.model.njoints} joints"
            )
        chain = dataclasses.replace(self._chain, model=model, locked_joints=self.locked_joints)
        return Arm(chain, name=name, q_nominal=self.q_nominal, metadata=self.metadata)

    def without_gravity(self) -> Arm:
        """A copy whose model has no gravity: g(q) = 0 in eq. (1), all else the same.

        For a robot that compensates gravity itself (Franka's torque interface): a
        controller built on it commands eq. (5) without the g term, and a plant built
        on it moves like the arm with its gravity compensated.
        """
        model = pin.Model(self.model)
        model.gravity.setZero()
        return self.with_model(model, f"{self.name} (gravity compensated)")

    def random_configuration(self, rng: np.random.Generator, margin: float = 0.0) -> np.ndarray:
        """A configuration drawn uniformly inside the limits shrunk by ``margin`` (a fraction).

        Unbounded or very wide ranges are clipped to ±π around zero. Shape (nq,).

        Args:
            rng: the random generator.
            margin: fraction of each range left out at both ends, in [0, 0.5).
        """
        lower = np.maximum(self.lower_limits, -np.pi)
        upper = np.minimum(self.upper_limits, np.pi)
        span = upper - lower
        return rng.uniform(lower + margin * span, upper - margin * span)


def _frame_index(model: pin.Model) -> dict[str, int]:
    """Frame name -> index, a link's BODY frame before any other of the same name."""
    rank = {kind: order for order, kind in enumerate(FRAME_TYPE_ORDER)}
    best: dict[str, tuple[int, int]] = {}
    for index, frame in enumerate(model.frames):
        key = (rank.get(frame.type, len(rank)), index)
        if frame.name not in best or key < best[frame.name]:
            best[frame.name] = key
    return {name: key[1] for name, key in best.items()}


def _is_massless(link: etree._Element) -> bool:
    """Whether a URDF ``<link>`` has no ``<inertial>``, or zero mass and zero inertia."""
    inertial = link.find("inertial")
    if inertial is None:
        return True
    mass = inertial.find("mass")
    tensor = inertial.find("inertia")
    values = [] if tensor is None else [tensor.get(k, "0") for k in tensor.keys()]
    try:
        mass_value = float(mass.get("value", "0")) if mass is not None else 0.0
        inertia = [float(v) for v in values]
    except ValueError:
        return False
    return mass_value <= 0.0 and not any(inertia)


def _positive_or_inf(values: np.ndarray) -> np.ndarray:
    array = np.array(values, dtype=float)
    return np.where(array > 0.0, array, np.inf)


def _midrange(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    lower = np.maximum(lower, -np.pi)
    upper = np.minimum(upper, np.pi)
    middle = 0.5 * (lower + upper)
    return np.where(np.isfinite(middle), middle, 0.0)
