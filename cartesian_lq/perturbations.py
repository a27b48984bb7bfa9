r"""Plants that differ from the controller's model: masses, payload, friction, noise, jitter.

A closed loop is only as good as its model; these records say how the simulated plant
differs from the arm the controller was built on, so that a run (or a Monte-Carlo set
of runs) measures the loop under model error:

* :class:`PlantPerturbation` is one plant: a factor on each moving body's mass and
  rotational inertia, a point payload at the tool, viscous friction added at the
  joints, Gaussian sensor noise on q and q̇, and jitter of the sample instants;
  :meth:`PlantPerturbation.plant` builds the :class:`~cartesian_lq.simulation.Plant`,
  :meth:`PlantPerturbation.sensor_noise` the
  :class:`~cartesian_lq.simulation.SensorNoise` for
  :func:`~cartesian_lq.simulation.simulate`.
* :class:`PerturbationModel` is a distribution of plants, each quantity stated as a
  nominal value and a half-width of a uniform spread; :meth:`PerturbationModel.sample`
  draws one :class:`PlantPerturbation` from a seed (the same seed, the same plant).

The perturbed quantities, for body i (the link moved by joint i) of the model:

* mass m_i and rotational inertia I_i (about the body's centre of mass) times
  ``mass_scale[i]``; the centre of mass stays where it is;
* a payload of ``payload`` kg, a point mass at the origin of the task frame (the tool),
  added to the body that carries that frame: the gravity torque grows by
  m_p g₀ J_z(q)ᵀ (``tests/test_perturbations.py``);
* the viscous friction V of eq. (1) plus ``friction`` [N m s/rad] at each joint (a
  plant with friction is integrated by the exponential scheme, see
  :class:`~cartesian_lq.simulation.Plant`);
* sensor noise: q and q̇ as measured are the true ones plus N(0, σ²) per joint,
  σ = ``position_noise`` [rad], ``velocity_noise`` [rad/s];
* jitter: the k-th sample is taken at t_k = k dt + ε_k, ε_k ~ U(−j dt, j dt) drawn
  independently, j = ``jitter`` < 1/2. The controller still assumes the period dt and
  reads the reference at k dt; the plant holds each command over the true period
  t_{k+1} − t_k = dt + ε_{k+1} − ε_k, so the instants wander around the nominal grid
  without drifting from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .arm import Arm
from .errors import ParameterError
from .simulation import Plant, SensorNoise

__all__ = [
    "MAX_JITTER",
    "JitteredPlant",
    "PerturbationModel",
    "PlantPerturbation",
]

MAX_JITTER = 0.5
"""Jitter is a fraction of dt below this: every true period t_{k+1} − t_k stays positive."""


def _non_negative(name: str, value: float) -> float:
    number = float(value)
    if not math.isfinite(number) or number < 0.0:
        raise ParameterError(f"{name} must be a finite number >= 0, got {value!r}")
    return number


def _jitter(value: float) -> float:
    jitter = _non_negative("jitter", value)
    if jitter >= MAX_JITTER:
        raise ParameterError(f"jitter must be below {MAX_JITTER} (a fraction of dt), got {value}")
    return jitter


@dataclass(frozen=True)
class PlantPerturbation:
    """One plant that differs from the controller's model (see the module docstring).

    Attributes:
        mass_scale: factor on each body's mass and rotational inertia, a scalar or one
            per joint (nv,); > 0.
        payload: point mass at the tool [kg], >= 0.
        friction: viscous friction added at each joint, a scalar or (nv,)
            [N m s/rad], >= 0.
        position_noise: standard deviation of the noise on the measured q [rad], >= 0.
        velocity_noise: standard deviation of the noise on the measured q̇ [rad/s], >= 0.
        jitter: half-width of the sample-instant offsets, a fraction of dt in
            [0, :data:`MAX_JITTER`).
        seed: seed of the sensor noise and the jitter draws.
    """

    mass_scale: float | tuple[float, ...] = 1.0
    payload: float = 0.0
    friction: float | tuple[float, ...] = 0.0
    position_noise: float = 0.0
    velocity_noise: float = 0.0
    jitter: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        scales = np.atleast_1d(np.asarray(self.mass_scale, dtype=float))
        if not np.all(np.isfinite(scales)) or np.any(scales <= 0.0):
            raise ParameterError(f"mass_scale must be positive and finite, got {self.mass_scale}")
        friction = np.atleast_1d(np.asarray(self.friction, dtype=float))
        if not np.all(np.isfinite(friction)) or np.any(friction < 0.0):
            raise ParameterError(f"friction must be finite and >= 0, got {self.friction}")
        for name in ("payload", "position_noise", "velocity_noise"):
            object.__setattr__(self, name, _non_negative(name, getattr(self, name)))
        object.__setattr__(self, "jitter", _jitter(self.jitter))
        for name, values in (("mass_scale", scales), ("friction", friction)):
            scalar = np.ndim(getattr(self, name)) == 0
            plain = float(values[0]) if scalar else tuple(map(float, values))
            object.__setattr__(self, name, plain)

    @property
    def is_nominal(self) -> bool:
        """Whether the plant is the controller's model itself, measured without noise."""
        return bool(
            np.all(np.asarray(self.mass_scale) == 1.0)
            and self.payload == 0.0
            and not np.any(np.asarray(self.friction))
            and self.position_noise == 0.0
            and self.velocity_noise == 0.0
            and self.jitter == 0.0
        )

    def arm(self, arm: Arm) -> Arm:
        """The perturbed arm: masses, inertias, payload and friction (not noise, jitter).

        Args:
            arm: the nominal arm (not modified).

        Raises:
            ParameterError: ``mass_scale`` or ``friction`` has neither 1 nor nv entries,
                or a body is not moved by exactly one joint.
        """
        model = pin.Model(arm.model)
        if model.njoints - 1 != arm.nv:
            raise ParameterError(
                f"{arm.name}: {model.njoints - 1} bodies for {arm.nv} joints; a per-body "
                "perturbation needs one single-degree-of-freedom joint per body"
            )
        scales = _per_joint("mass_scale", self.mass_scale, arm.nv)
        for index in range(1, model.njoints):
            inertia = model.inertias[index]
            factor = scales[index - 1]
            model.inertias[index] = pin.Inertia(
                inertia.mass * factor, inertia.lever.copy(), inertia.inertia * factor
            )
        if self.payload > 0.0:
            frame = model.frames[arm.tip_frame_id]
            point = pin.Inertia(self.payload, np.zeros(3), np.zeros((3, 3)))
            model.inertias[frame.parentJoint] += frame.placement.act(point)
        model.damping = np.asarray(model.damping) + _per_joint("friction", self.friction, arm.nv)
        return arm.with_model(model, f"{arm.name} (perturbed)")

    def plant(self, arm: Arm) -> Plant:
        """The :class:`Plant` of :meth:`arm`, a :class:`JitteredPlant` with jitter.

        Args:
            arm: the nominal arm (not modified).
        """
        perturbed = self.arm(arm)
        if self.jitter > 0.0:
            return JitteredPlant(perturbed, jitter=self.jitter, seed=self.seed)
        return Plant(perturbed)

    def sensor_noise(self) -> SensorNoise | None:
        """The :class:`SensorNoise` of :func:`simulate`, None without noise."""
        if self.position_noise == 0.0 and self.velocity_noise == 0.0:
            return None
        return SensorNoise(self.position_noise, self.velocity_noise, seed=self.seed)


def _per_joint(name: str, value: float | tuple[float, ...], nv: int) -> np.ndarray:
    array = np.atleast_1d(np.asarray(value, dtype=float))
    if array.size == 1:
        return np.full(nv, float(array[0]))
    if array.shape != (nv,):
        raise ParameterError(f"{name} must be a scalar or {nv} values, got {array.size}")
    return array


class JitteredPlant(Plant):
    """A :class:`Plant` whose sample instants jitter around the nominal grid.

    The k-th call of :meth:`integrate` advances the state over
    dt + ε_{k+1} − ε_k instead of dt (see :mod:`cartesian_lq.perturbations`), ε_k ~
    U(−j dt, j dt) independent, ε_0 drawn at construction. The offsets are drawn from
    ``seed`` in the order of the calls: a plant steps one run.

    Args:
        arm: the simulated arm.
        jitter: j, a fraction of dt in (0, :data:`MAX_JITTER`).
        seed: seed of the offsets.

    Attributes:
        elapsed: true time integrated so far [s] (the sum of the true periods).
    """

    def __init__(self, arm: Arm, *, jitter: float, seed: int = 0) -> None:
        super().__init__(arm)
        self.jitter = _jitter(jitter)
        self._rng = np.random.default_rng(seed)
        self._offset = float(self._rng.uniform(-1.0, 1.0))  # ε_k / (j dt)
        self.elapsed = 0.0

    def period(self, dt: float) -> float:
        """The true period of the next sample [s], > 0 (draws the next offset).

        Args:
            dt: the nominal control period [s], > 0.
        """
        following = float(self._rng.uniform(-1.0, 1.0))
        period = dt + self.jitter * dt * (following - self._offset)
        self._offset = following
        return period

    def integrate(
        self, q: np.ndarray, v: np.ndarray, command: np.ndarray, dt: float, substeps: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Advance (q, q̇) over the true period of this sample (see :meth:`period`).

        Args:
            q: configuration, shape (nq,) [rad].
            v: joint velocity, shape (nv,) [rad/s].
            command: actuator command u_a, shape (nv,) [N m], held over the period.
            dt: the nominal control period [s]; the true one is :meth:`period`'s.
            substeps: integrator steps per period, >= 1.
        """
        period = self.period(dt)
        self.elapsed += period
        return super().integrate(q, v, command, period, substeps)


@dataclass(frozen=True)
class PerturbationModel:
    """A distribution of plants: each quantity a nominal value ± a uniform spread.

    :meth:`sample` draws, from one seed: each body's mass factor
    ``mass_scale`` (1 + U(−s, s)), s = ``mass_spread``; the payload
    ``payload`` + U(−``payload_spread``, ``payload_spread``) [kg]; each joint's added
    friction ``friction`` + U(−``friction_spread``, ``friction_spread``)
    [N m s/rad]. The noise levels and the jitter are fixed; the seed also seeds
    their draws in the run.

    Attributes:
        mass_scale: nominal factor on every body's mass and inertia, > 0.
        mass_spread: relative half-width of each body's factor, in [0, 1).
        payload: nominal payload at the tool [kg], >= 0.
        payload_spread: half-width [kg], at most ``payload``.
        friction: nominal added viscous friction per joint [N m s/rad], >= 0.
        friction_spread: half-width [N m s/rad], at most ``friction``.
        position_noise: σ on the measured q [rad].
        velocity_noise: σ on the measured q̇ [rad/s].
        jitter: sample-instant jitter, a fraction of dt (see :class:`JitteredPlant`).
    """

    mass_scale: float = 1.0
    mass_spread: float = 0.0
    payload: float = 0.0
    payload_spread: float = 0.0
    friction: float = 0.0
    friction_spread: float = 0.0
    position_noise: float = 0.0
    velocity_noise: float = 0.0
    jitter: float = 0.0

    def __post_init__(self) -> None:
        for name in (
            "mass_spread",
            "payload",
            "payload_spread",
            "friction",
            "friction_spread",
            "position_noise",
            "velocity_noise",
        ):
            object.__setattr__(self, name, _non_negative(name, getattr(self, name)))
        scale = float(self.mass_scale)
        if not math.isfinite(scale) or scale <= 0.0:
            raise ParameterError(f"mass_scale must be positive and finite, got {self.mass_scale}")
        object.__setattr__(self, "mass_scale", scale)
        if self.mass_spread >= 1.0:
            raise ParameterError(f"mass_spread must be below 1, got {self.mass_spread}")
        if self.payload_spread > self.payload:
            raise ParameterError(
                f"payload_spread {self.payload_spread} kg exceeds the payload {self.payload} kg "
                "(a payload cannot be negative)"
            )
        if self.friction_spread > self.friction:
            raise ParameterError(
                f"friction_spread {self.friction_spread} exceeds the friction {self.friction} "
                "(friction cannot be negative)"
            )
        object.__setattr__(self, "jitter", _jitter(self.jitter))

    @property
    def is_random(self) -> bool:
        """Whether two seeds can give two different plants (a spread, noise or jitter)."""
        return bool(
            self.mass_spread
            or self.payload_spread
            or self.friction_spread
            or self.position_noise
            or self.velocity_noise
            or self.jitter
        )

    def sample(self, nv: int, seed: int) -> PlantPerturbation:
        """One plant of the distribution for an arm of ``nv`` joints, drawn from ``seed``.

        Args:
            nv: the arm's number of joints.
            seed: the seed of the draw (the same seed, the same plant).
        """
        rng = np.random.default_rng(seed)
        scales = self.mass_scale * (1.0 + rng.uniform(-self.mass_spread, self.mass_spread, nv))
        payload = self.payload + rng.uniform(-self.payload_spread, self.payload_spread)
        friction = self.friction + rng.uniform(-self.friction_spread, self.friction_spread, nv)
        return PlantPerturbation(
            mass_scale=tuple(float(s) for s in scales),
            payload=max(float(payload), 0.0),
            friction=tuple(max(float(f), 0.0) for f in friction),
            position_noise=self.position_noise,
            velocity_noise=self.velocity_noise,
            jitter=self.jitter,
            seed=int(seed),
        )
