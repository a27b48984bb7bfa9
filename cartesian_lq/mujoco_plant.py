"""A second, independent plant: the arm's URDF simulated by MuJoCo.

:class:`MujocoPlant` is a drop-in for :class:`cartesian_lq.simulation.Plant` (it
subclasses it, so :func:`cartesian_lq.simulation.simulate` accepts it as
``plant=MujocoPlant(arm)``), but its dynamics come from MuJoCo, a physics engine that
shares no code with Pinocchio. It integrates the same equations (1)-(2),

(M + J_a) q̈ = B_a u_a − n(q, q̇) − (V + C_a) q̇ − g(q) + τ_d,

from MuJoCo's own reading of the URDF: ``qfrc_applied = B_a clip(u_a) + τ_d``, the
command held over the control period (zero-order hold) and ``mj_step`` with MuJoCo's
own integrator: by default ``implicitfast`` (semi-implicit Euler with the joint damping
and the other velocity derivatives of the passive forces taken implicitly, stable for
any damping; first order) at :data:`IMPLICIT_TIMESTEP`, a step of its own, finer than
the Pinocchio plant's. ``integrator="rk4"`` takes MuJoCo's RK4 at the Pinocchio
plant's steps dt / substeps instead: both plants then integrate the same ODE with the
same scheme (``Plant(arm, integrator="rk4")``) and agree to rounding, the bit-level
check of the two models.

How the URDF is made into the model of the :class:`Arm` (:func:`mujoco_urdf`):

* The full URDF text the Arm was built from (:attr:`Arm.urdf_xml`, continuous joints
  already made revolute) is rewritten with lxml. MuJoCo does not resolve
  ``package://`` URIs: every mesh file name is resolved against
  :attr:`Arm.package_dirs` (and the URDF's folder) to an absolute path.
* Geometry plays no part in the dynamics here: contacts are off and no inertia is
  computed from geometry (``inertiafromgeom="false"``), so the URDF's ``<inertial>``
  are the only mass data, used as written (``balanceinertia="false"``), except an
  inertia tensor that is not physical (not positive definite or against the triangle
  inequality, e.g. the 1 mg antennas of TIAGo's base) when MuJoCo refuses the URDF
  for it: it is then compiled again with such tensors replaced by the nearest
  physical ones (eigenvalues raised to the triangle inequality,
  :func:`_physical_inertia`), and massless moving bodies (e.g. the virtual links
  between the three joints of a shoulder, which MuJoCo refuses below its ``mjMINVAL``)
  given :data:`REPAIR_MASS` and :data:`REPAIR_INERTIA` (MuJoCo's ``boundmass``,
  ``boundinertia``); the model check below bounds what that changes. Every visual and
  collision element is dropped: contacts are off, so meshes play no part, and a mesh
  MuJoCo cannot read (COLLADA, ASCII STL, one of too small a volume, a missing file)
  cannot stop the plant.
* Every movable joint the Arm locked (off the chain, mimic, above the base) becomes a
  fixed joint whose origin carries its locked value; floating and planar joints off
  the chain become fixed at their neutral placement, as in :func:`load_chain`. MuJoCo's
  degrees of freedom are then exactly the Arm's joints, matched by name.
* Joint limits are off (the chain's ``<limit>`` removed, ``jnt_limited = 0``) unless
  ``joint_limits=True`` switches MuJoCo's range limits on at the Arm's limits;
  contacts, equality constraints, friction loss and every other constraint are
  disabled (``mjDSBL_CONSTRAINT``); there are no springs. The viscous friction
  V + C_a (``<dynamics damping>`` as the Arm read it plus the actuators' damping) is
  MuJoCo's joint ``damping``; MuJoCo's Coulomb ``frictionloss`` is zero, as the
  Pinocchio plant has none. The rotor inertia J_a is MuJoCo's joint ``armature`` (zero
  for ideal actuators). Gravity is Pinocchio's (``arm.model.gravity``).

The MuJoCo model is checked against the Arm's Pinocchio model when built (mass matrix
and gravity torque at the nominal configuration): an Arm whose model was changed in
memory (:meth:`Arm.with_inertia_scaled`) no longer matches its URDF text and is refused.

A diverging motion gives non-finite states, as with :class:`Plant` (MuJoCo's automatic
reset to ``qpos0`` is disabled); MuJoCo then prints its warning and appends it to
``MUJOCO_LOG.TXT`` in the working directory.

An Arm loaded from an MJCF file is simulated from that file (:func:`mujoco_mjcf`):
MuJoCo compiles the same text Pinocchio read, with its meshes, actuators, tendons,
equalities and the locked joints taken out.

MuJoCo is an optional dependency: ``pip install -e ".[mujoco]"``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
from lxml import etree

from ._checks import choice, positive_float
from .actuators import Actuators
from .arm import Arm
from .errors import ShapeError, URDFError
from .simulation import Plant

__all__ = [
    "IMPLICIT_TIMESTEP",
    "MODEL_CHECK_RTOL",
    "MUJOCO_INTEGRATORS",
    "REPAIR_INERTIA",
    "REPAIR_MASS",
    "MujocoPlant",
    "mujoco_mjcf",
    "mujoco_urdf",
]


MODEL_CHECK_RTOL = 1e-6
"""Relative tolerance of the build-time check of MuJoCo's M(q) and g(q) against the Arm's."""

REPAIR_MASS = 1e-9
"""Mass [kg] given to a massless moving body when MuJoCo refuses the URDF for it."""
REPAIR_INERTIA = 1e-12
"""Principal inertia [kg m^2] given to a body without inertia in that case."""

MUJOCO_INTEGRATORS = ("implicitfast", "implicit", "rk4")
"""MuJoCo integrators :class:`MujocoPlant` offers (``mjINT_IMPLICITFAST``...)."""

IMPLICIT_TIMESTEP = 1e-4
"""MuJoCo's default step [s] with its implicit integrators (10 steps per 1 ms period).

Chosen by measurement: the default :func:`run_track` circle (1 s) in MuJoCo
``implicitfast`` against the Pinocchio plant, maximum tip error difference (its first
order: halving the step halves it) at steps of 0.5, 0.2, 0.1, 0.05 ms: TIAGo's arm
(friction rate λ dt = 252) 1.7, 0.7, 0.3, 0.2 %; the stiff-damping wrist fixture at
V dt / M = 1e3: 3.5, 1.4, 0.7, 0.4 %; UR5 (no friction) 2.4, 1.0, 0.5, 0.3 % (tip paths
within 0.5 um at 0.1 ms). ``implicit`` gives the same to 0.1 %. Cost at 0.1 ms: about
0.5 s of wall time per simulated second for a 6-7 joint arm.
"""

_MOVABLE = ("revolute", "continuous", "prismatic")
_MULTI_DOF = ("floating", "planar")


def _import_mujoco():
    try:
        import mujoco
    except ImportError as error:  # pragma: no cover - exercised without the extra only
        raise ImportError(
            "MujocoPlant needs MuJoCo, an optional extra: pip install -e '.[mujoco]'"
        ) from error
    return mujoco


# ------------------------------------------------------------------ the URDF
def _vector(text: str | None, default: tuple[float, float, float]) -> np.ndarray:
    return np.array([float(s) for s in text.split()]) if text else np.array(default)


def _origin(joint: etree._Element) -> pin.SE3:
    origin = joint.find("origin")
    xyz = _vector(None if origin is None else origin.get("xyz"), (0.0, 0.0, 0.0))
    rpy = _vector(None if origin is None else origin.get("rpy"), (0.0, 0.0, 0.0))
    return pin.SE3(pin.rpy.rpyToMatrix(rpy), xyz)


def _set_origin(joint: etree._Element, placement: pin.SE3) -> None:
    origin = joint.find("origin")
    if origin is None:
        origin = etree.SubElement(joint, "origin")
    rpy = pin.rpy.matrixToRpy(placement.rotation)
    origin.set("xyz", " ".join(repr(float(x)) for x in placement.translation))
    origin.set("rpy", " ".join(repr(float(x)) for x in rpy))


def _lock(joint: etree._Element, value: float) -> None:
    """Make ``joint`` fixed, its origin moved by its motion at ``value`` [rad or m]."""
    kind = joint.get("type")
    placement = _origin(joint)
    if kind in _MOVABLE:
        axis_element = joint.find("axis")
        axis = _vector(None if axis_element is None else axis_element.get("xyz"), (1.0, 0, 0))
        axis = axis / np.linalg.norm(axis)
        if kind == "prismatic":
            motion = pin.SE3(np.eye(3), axis * value)
        else:
            motion = pin.SE3(pin.exp3(axis * value), np.zeros(3))
        placement = placement * motion
    joint.set("type", "fixed")
    for tag in ("axis", "limit", "dynamics", "mimic", "calibration", "safety_controller"):
        for child in joint.findall(tag):
            joint.remove(child)
    _set_origin(joint, placement)


def mujoco_urdf(arm: Arm, physical_inertia: bool = False) -> str:
    """The Arm's URDF rewritten for MuJoCo (see the module docstring).

    Visuals and collisions dropped, every joint the Arm locked made fixed at its locked
    value, ``<dynamics>`` and ``<limit>`` of the chain's joints removed (damping and
    limits are set on the compiled model), and a ``<mujoco><compiler .../></mujoco>``
    element that keeps the URDF's inertials (with ``physical_inertia``, every
    unphysical inertia tensor made physical and massless moving bodies given
    :data:`REPAIR_MASS`, :data:`REPAIR_INERTIA`).

    Args:
        arm: the arm (its URDF and its locked joints).
        physical_inertia: make every inertia physical and give massless moving bodies a small
            mass (see above).

    Raises:
        URDFError: the URDF text does not parse, or a chain joint is missing from it.
    """
    try:
        text = arm.urdf_xml
        root = etree.fromstring(text.encode("utf-8") if isinstance(text, str) else text)
    except etree.XMLSyntaxError as error:
        raise URDFError(f"cannot parse the URDF of {arm.name!r}: {error}") from error
    for old in root.findall("mujoco"):
        root.remove(old)
    for inertia in root.findall("link/inertial/inertia") if physical_inertia else ():
        _physical_inertia(inertia)
    for link in root.findall("link"):
        for element in link.findall("visual") + link.findall("collision"):
            link.remove(element)
    found = set()
    for joint in root.findall("joint"):
        name, kind = joint.get("name"), joint.get("type")
        if name in arm.joint_names:
            found.add(name)
            for tag in ("limit", "dynamics", "mimic", "safety_controller"):
                for child in joint.findall(tag):
                    joint.remove(child)
        elif kind in _MOVABLE or kind in _MULTI_DOF:
            _lock(joint, float(arm.locked_joints.get(name, 0.0)) if kind in _MOVABLE else 0.0)
    missing = [name for name in arm.joint_names if name not in found]
    if missing:
        raise URDFError(f"the URDF of {arm.name!r} has no joints named {missing}")
    mujoco_element = etree.SubElement(root, "mujoco")
    etree.SubElement(
        mujoco_element,
        "compiler",
        strippath="false",
        discardvisual="true",
        balanceinertia="false",
        inertiafromgeom="false",
        fusestatic="false",
        angle="radian",
        **(
            {"boundmass": repr(REPAIR_MASS), "boundinertia": repr(REPAIR_INERTIA)}
            if physical_inertia
            else {}
        ),
    )
    return etree.tostring(root, encoding="unicode")


_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _physical_inertia(element) -> None:
    """Make a URDF ``<inertia>`` element physical in place (MuJoCo refuses others).

    A zero tensor, or one with eigenvalues a <= b <= c, all > 0 and a + b >= c, is left
    as written.
    Else the eigenvalues are raised, in the tensor's principal axes, to
    max(value, 1e-12 c) and then the smaller two so that a + b >= c.
    """
    try:
        xx, xy, xz, yy, yz, zz = (float(element.get(k, "0")) for k in _INERTIA_KEYS)
    except ValueError:
        return  # left to the compilers' messages
    tensor = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    values, axes = np.linalg.eigh(tensor)
    if not np.any(tensor) or (values[0] > 0.0 and values[0] + values[1] >= values[2]):
        return
    top = max(float(values[2]), 1e-12)
    values = np.maximum(values, 1e-12 * top)
    values[2] = top
    if values[0] + values[1] < top:
        values[1] = max(values[1], 0.5 * top)
        values[0] = max(values[0], top - values[1])
    fixed = (axes * values) @ axes.T
    for key, (i, j) in zip(
        _INERTIA_KEYS, ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)), strict=True
    ):
        element.set(key, repr(float(fixed[i, j])))


# ----------------------------------------------------------------- the plant
class MujocoPlant(Plant):
    """The arm's URDF simulated by MuJoCo, a drop-in for :class:`Plant` (eq. 1-2).

    Args:
        arm: the arm simulated; its URDF is loaded into MuJoCo.
        actuators: actuator model; default the arm's (ideal torque sources).
        disturbance: constant joint torque τ_d added to the dynamics, shape (nv,) [N m].
        timestep: MuJoCo's step [s]. Default None: :data:`IMPLICIT_TIMESTEP` with an
            implicit integrator; with ``"rk4"``, :meth:`integrate` takes ``substeps``
            MuJoCo steps of dt / substeps, the steps of :class:`Plant`. Whenever the
            step is set (given, or implicit), :meth:`integrate` ignores ``substeps``
            and takes round(dt / timestep) steps (at least one) of equal length
            covering dt exactly.
        integrator: one of :data:`MUJOCO_INTEGRATORS`: ``"implicitfast"`` (default),
            ``"implicit"`` (the Coriolis derivatives implicit too) or ``"rk4"``.
        joint_limits: switch MuJoCo's joint range limits on, at the Arm's position
            limits (MuJoCo's soft constraint: a joint driven into its limit stops there
            with a small penetration, as a real hard stop); contacts stay off. Default
            off (the plant of eq. 1 has none).

    Attributes:
        model: the compiled ``mujoco.MjModel``.
        data: its ``mujoco.MjData`` (the plant's scratch state; not thread-safe).
        qpos_index, dof_index: MuJoCo's qpos and dof address of each of
            :attr:`Arm.joint_names`, shape (nv,).
        integrator: the MuJoCo integrator in use.
        scheme: ``"mujoco-"`` and the integrator (what :func:`simulate` records).

    Raises:
        ImportError: MuJoCo is not installed.
        ShapeError: ``actuators`` or ``disturbance`` do not have the arm's nv entries.
        ParameterError: ``timestep`` is not a positive number, an unknown integrator.
        URDFError: MuJoCo cannot compile the URDF, its degrees of freedom are not the
            Arm's joints, or its M(q) or g(q) differ from the Arm's by more than
            :data:`MODEL_CHECK_RTOL` (relative).
    """

    def __init__(
        self,
        arm: Arm,
        actuators: Actuators | None = None,
        disturbance: np.ndarray | None = None,
        timestep: float | None = None,
        integrator: str = "implicitfast",
        joint_limits: bool = False,
    ) -> None:
        arm.require_dynamics(actuators)  # masses needed, M + J_a regular
        if actuators is not None and actuators.size != arm.nv:
            raise ShapeError(f"actuators describe {actuators.size} joints, the arm has {arm.nv}")
        integrator = choice("integrator", integrator, MUJOCO_INTEGRATORS)
        super().__init__(arm, actuators, disturbance, integrator="rk4")
        self.integrator = integrator
        self.scheme = f"mujoco-{integrator}"
        mujoco = _import_mujoco()
        self._mujoco = mujoco
        self.model = _compile(mujoco, arm)
        self.data = mujoco.MjData(self.model)
        self.qpos_index = np.array([self.model.joint(n).qposadr[0] for n in arm.joint_names])
        self.dof_index = np.array([self.model.joint(n).dofadr[0] for n in arm.joint_names])
        model = self.model
        model.dof_damping[self.dof_index] = arm.damping + self.actuators.damping
        model.dof_armature[self.dof_index] = self.actuators.rotor_inertia
        model.dof_frictionloss[:] = 0.0
        model.jnt_stiffness[:] = 0.0
        model.jnt_limited[:] = 0
        model.opt.gravity[:] = arm.model.gravity.linear
        model.opt.integrator = {
            "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
            "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
            "rk4": mujoco.mjtIntegrator.mjINT_RK4,
        }[integrator]
        self.joint_limits = bool(joint_limits)
        if self.joint_limits:
            self._limit_joints(arm)
            model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        else:
            model.opt.disableflags |= (
                mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
            )
        # MuJoCo would silently reset a diverging state to qpos0; simulate() must see NaN.
        model.opt.disableflags |= getattr(mujoco.mjtDisableBit, "mjDSBL_AUTORESET", 0)
        if timestep is not None:
            timestep = positive_float("timestep", timestep)
        elif integrator != "rk4":
            timestep = IMPLICIT_TIMESTEP
        self.timestep = timestep
        self._moving_bodies = np.flatnonzero(model.body_weldid != 0)
        self._check(arm.q_nominal)

    def _limit_joints(self, arm: Arm) -> None:
        """MuJoCo's range limits on for every joint with finite position limits."""
        model = self.model
        for name, lower, upper in zip(
            arm.joint_names, arm.lower_limits, arm.upper_limits, strict=True
        ):
            if np.isfinite(lower) and np.isfinite(upper) and upper - lower < 1e10:
                joint = model.joint(name).id
                model.jnt_limited[joint] = 1
                model.jnt_range[joint] = (lower, upper)

    # ------------------------------------------------------------ state mapping
    def _set_state(self, q: np.ndarray, v: np.ndarray) -> None:
        data = self.data
        data.qpos[self.qpos_index] = q
        data.qvel[self.dof_index] = v

    def _drive(self, command: np.ndarray) -> None:
        self.data.qfrc_applied[:] = 0.0
        self.data.qfrc_applied[self.dof_index] = self.actuators.gain * command + self.disturbance

    # ---------------------------------------------------------- the dynamics
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """MuJoCo's M(q) + J_a in the Arm's joint order, shape (nv, nv) [kg m^2].

        Args:
            q: configuration, shape (nq,) [rad].
        """
        mujoco = self._mujoco
        q = self.arm.check_configuration(q)
        self._set_state(q, np.zeros(self.arm.nv))
        mujoco.mj_forward(self.model, self.data)
        full = np.zeros((self.model.nv, self.model.nv))
        if hasattr(self.data, "qM"):  # MuJoCo 3: mj_fullM(m, dst, M)
            mujoco.mj_fullM(self.model, full, self.data.qM)
        else:  # MuJoCo 4: mj_fullM(m, d, dst)
            mujoco.mj_fullM(self.model, self.data, full)
        return full[np.ix_(self.dof_index, self.dof_index)]

    def bias(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """MuJoCo's ``qfrc_bias`` = n(q, q̇) + g(q), shape (nv,) [N m] (no friction).

        Args:
            q: configuration, shape (nq,) [rad].
            v: joint velocity, shape (nv,) [rad/s].
        """
        q = self.arm.check_configuration(q)
        v = self.arm.check_velocity(v)
        self._set_state(q, v)
        self._mujoco.mj_forward(self.model, self.data)
        return self.data.qfrc_bias[self.dof_index].copy()

    def acceleration(self, q: np.ndarray, v: np.ndarray, command: np.ndarray) -> np.ndarray:
        """q̈ [rad/s^2] for an actuator command u_a (not clipped here), from MuJoCo.

        Args:
            q: configuration, shape (nq,) [rad].
            v: joint velocity, shape (nv,) [rad/s].
            command: actuator command u_a, shape (nv,) [N m].
        """
        self._set_state(self.arm.check_configuration(q), self.arm.check_velocity(v))
        self._drive(np.asarray(command, dtype=float))
        self._mujoco.mj_forward(self.model, self.data)
        return self.data.qacc[self.dof_index].copy()

    def integrate(
        self, q: np.ndarray, v: np.ndarray, command: np.ndarray, dt: float, substeps: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Advance (q, q̇) by dt with MuJoCo steps, the command held (ZOH) and clipped.

        Args:
            q: configuration, shape (nq,) [rad].
            v: joint velocity, shape (nv,) [rad/s].
            command: actuator command u_a, shape (nv,), clipped to the actuator limits.
            dt: control period [s].
            substeps: MuJoCo steps per period with ``"rk4"`` and no ``timestep``;
                ignored otherwise.

        Returns:
            (q, q̇) after dt, shapes (nq,), (nv,); non-finite if the motion diverged.
        """
        mujoco = self._mujoco
        command, _ = self.actuators.saturate(command)
        model, data = self.model, self.data
        steps = substeps if self.timestep is None else max(1, round(dt / self.timestep))
        model.opt.timestep = dt / steps
        self._set_state(q, v)
        self._drive(command)
        data.time = 0.0
        for _ in range(steps):
            mujoco.mj_step(model, data)
        return data.qpos[self.qpos_index].copy(), data.qvel[self.dof_index].copy()

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic plus potential energy [J] from MuJoCo (rotor inertia included).

        The potential counts only the bodies that move, as Pinocchio does (bodies welded
        to the world add a constant that MuJoCo would include).

        Args:
            q: configuration, shape (nq,) [rad].
            v: joint velocity, shape (nv,) [rad/s].
        """
        mujoco = self._mujoco
        self._set_state(self.arm.check_configuration(q), self.arm.check_velocity(v))
        mujoco.mj_forward(self.model, self.data)
        mujoco.mj_energyVel(self.model, self.data)  # 1/2 q̇ᵀ (M + J_a) q̇
        bodies = self._moving_bodies
        heights = self.data.xipos[bodies] @ self.model.opt.gravity
        potential = -float(self.model.body_mass[bodies] @ heights)
        return float(self.data.energy[1]) + potential

    # ---------------------------------------------------------------- checks
    def _check(self, q: np.ndarray) -> None:
        """Refuse a MuJoCo model whose M(q) or g(q) is not the Arm's."""
        arm = self.arm
        expected_M = arm.mass_matrix(q) + np.diag(self.actuators.rotor_inertia)
        found_M = self.mass_matrix(q)
        expected_g = arm.gravity(q)
        found_g = self.bias(q, np.zeros(arm.nv))
        error_M = np.abs(found_M - expected_M).max() / np.abs(expected_M).max()
        # Relative to |g| where |g| > 1 N m, absolute below (g = 0 for a horizontal arm).
        error_g = np.abs(found_g - expected_g).max() / max(np.abs(expected_g).max(), 1.0)
        if not (error_M <= MODEL_CHECK_RTOL and error_g <= MODEL_CHECK_RTOL):
            raise URDFError(
                f"MuJoCo's model of the URDF of {arm.name!r} differs from the Arm's Pinocchio "
                f"model at q_nominal: relative difference of M(q) {error_M:.3g}, of g(q) "
                f"{error_g:.3g}, expected <= {MODEL_CHECK_RTOL:g} (an Arm changed in memory, "
                "e.g. by with_inertia_scaled, no longer matches its URDF)"
            )


_MJCF_DROPPED = ("actuator", "tendon", "equality", "contact", "sensor", "keyframe")


def mujoco_mjcf(arm: Arm) -> str:
    """The Arm's MJCF rewritten for MuJoCo, for an arm loaded from an MJCF file.

    Mesh, height-field and texture assets and every geom that uses them dropped (the
    bodies' ``<inertial>`` carry the masses; files may be absent), the joints the Arm
    locked removed (their bodies fixed at the joint's reference, so only locks at zero
    are allowed), and actuators, tendons, equalities, contacts, sensors and keyframes
    removed (the plant drives the joints with ``qfrc_applied``).

    Args:
        arm: an arm loaded from an MJCF file (``arm.chain.mjcf_xml``).

    Raises:
        URDFError: a joint is locked at a value other than zero, or a chain joint is
            missing.
    """
    root = etree.fromstring(arm.chain.mjcf_xml.encode("utf-8"))
    nonzero = {name: value for name, value in arm.locked_joints.items() if value != 0.0}
    if nonzero:
        raise URDFError(
            f"the MuJoCo plant of MJCF arm {arm.name!r} fixes locked joints at their "
            f"reference; {nonzero} are locked elsewhere"
        )
    for tag in _MJCF_DROPPED:
        for element in root.findall(tag):
            root.remove(element)
    dropped_assets: set[str] = set()
    for asset in root.findall("asset"):
        for element in list(asset):
            if element.tag in ("mesh", "hfield", "texture", "skin") or element.get("file"):
                dropped_assets.add(element.get("name") or Path(element.get("file", "")).stem)
                asset.remove(element)
            elif element.tag == "material":
                element.attrib.pop("texture", None)
    for geom in list(root.iter("geom")):
        if geom.get("type") in ("mesh", "hfield", "sdf") or geom.get("mesh"):
            geom.getparent().remove(geom)
    for default in root.iter("default"):
        for geom in default.findall("geom"):
            geom.attrib.pop("mesh", None)
            if geom.get("type") in ("mesh", "hfield", "sdf"):
                geom.set("type", "sphere")
    found = set()
    for joint in list(root.iter("joint")):
        name = joint.get("name")
        if name in arm.joint_names:
            found.add(name)
        elif joint.getparent().tag == "body":
            joint.getparent().remove(joint)
    for free in list(root.iter("freejoint")):
        free.getparent().remove(free)
    missing = [name for name in arm.joint_names if name not in found]
    if missing:
        raise URDFError(f"the MJCF of {arm.name!r} has no joints named {missing}")
    compiler = root.find("compiler")
    if compiler is None:
        compiler = etree.SubElement(root, "compiler")
    compiler.attrib.pop("meshdir", None)
    compiler.attrib.pop("texturedir", None)
    return etree.tostring(root, encoding="unicode")


def _compile(mujoco, arm: Arm):
    """Compile the rewritten URDF; check that its dofs are exactly the Arm's joints."""
    if arm.chain.description_format == "mjcf":
        try:
            model = mujoco.MjModel.from_xml_string(mujoco_mjcf(arm))
        except ValueError as error:
            raise URDFError(f"MuJoCo cannot compile the MJCF of {arm.name!r}: {error}") from error
        return _checked_joints(model, arm)
    try:
        model = mujoco.MjModel.from_xml_string(mujoco_urdf(arm))
    except Exception as error:  # MuJoCo raises ValueError with its compiler message
        if "inertia" not in str(error):
            raise URDFError(f"MuJoCo cannot compile the URDF of {arm.name!r}: {error}") from error
        try:  # an unphysical inertia or a massless body: again with physical ones
            model = mujoco.MjModel.from_xml_string(mujoco_urdf(arm, physical_inertia=True))
        except Exception as again:
            raise URDFError(f"MuJoCo cannot compile the URDF of {arm.name!r}: {again}") from again
    return _checked_joints(model, arm)


def _checked_joints(model, arm: Arm):
    """``model`` if its degrees of freedom are exactly the Arm's joints."""
    names = [model.joint(i).name for i in range(model.njnt)]
    if sorted(names) != sorted(arm.joint_names) or model.nv != arm.nv or model.nq != arm.nq:
        raise URDFError(
            f"MuJoCo's joints of {arm.name!r} are {names} (nq={model.nq}, nv={model.nv}); "
            f"expected the Arm's {list(arm.joint_names)}"
        )
    return model
