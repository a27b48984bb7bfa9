r"""The reference model of the controller as one typed option: Paper, Moving or Accelerating.

The model says how the reference's motion enters the LQ problem (the module docstring
of :mod:`cartesian_lq.controller.cartesian` derives each). Each model carries exactly
the settings it uses, so that an option the model would ignore cannot be written:

* :class:`Paper`: (8)-(14) as printed, Δx1(k+1) = Δx1(k) + dt J q̇ (r1 frozen); r2
  enters only through the linear cost term s that drives h.
* :class:`Moving`: the reference's velocity in the model, an affine drift
  c = [−dt r2; 0] in z(k+1) = Φz + Γu + c: a velocity feedforward.
* :class:`Accelerating`: the moving model with the task acceleration a = ṙ2 − J̇q̇
  persisting over the model's horizon with time constant ``time``, estimated from the
  samples by ``estimate``; ``terms`` says which of ṙ2 and J̇q̇ it includes.

:func:`default_model` is the model a controller gets when none is given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Union

from ..errors import ParameterError
from .schemes import Preview, RiccatiScheme, SchemeError

AccelerationEstimate = Literal["second_order", "first_order", "next_sample"]
"""The difference the accelerating model estimates the task acceleration by: backward over
the samples seen, or forward to the next sample (a window of two samples per step)."""
ACCELERATION_ESTIMATES: tuple[AccelerationEstimate, ...] = (
    "second_order",
    "first_order",
    "next_sample",
)
ACCELERATION_TERMS = ("reference", "drift")
"""The accelerations the accelerating model can include: ṙ2 (the reference's) and J̇q̇
(the drift of the task velocity at constant joint velocity)."""
ACCELERATION_TIME = 0.02
"""How long the accelerating model expects the task acceleration to persist [s]."""


@dataclass(frozen=True)
class Paper:
    """The paper's model (8)-(14) as printed: no drift, r2 only in the cost term s.

    Its stationary costate gives a feedforward Γᵀh of exactly zero
    (:func:`cartesian_lq.lq.stationary_costate_paper_closed_form`): the reference's
    motion is followed through the position error alone, with a lag proportional to
    its speed.
    """

    name = "paper"


@dataclass(frozen=True)
class Moving:
    """The reference's velocity in the model: the drift c = [−dt r2; 0] (a velocity feedforward).

    Its stationary solution holds Δx1 = 0, J q̇ = r2 at equilibrium.
    """

    name = "moving"


@dataclass(frozen=True)
class Accelerating:
    """The moving model with the task acceleration a = ṙ2 − J̇q̇ over the model's horizon.

    The acceleration decays by λ = exp(−dt / ``time``) per sample, so that
    r2(j) = r2 + dt a (1 + λ + … + λ^(j−1)) (:func:`cartesian_lq.lq.accelerating_passes`).
    Not with a :class:`~cartesian_lq.controller.schemes.Preview`, whose window already
    carries the reference's acceleration.

    Attributes:
        time: τ [s], > 0 (``math.inf``: a constant acceleration), how long the task
            acceleration is expected to persist. A constant acceleration is exact for a
            slow reference but, on an arm whose slowest closed-loop modes (a redundant
            arm's null space) outlast the reference's period, asks for a velocity ramp
            that never comes.
        estimate: how a is estimated from the samples: ``"second_order"`` (the
            backward difference (3 x(k) − 4 x(k−1) + x(k−2)) / (2 dt), exact to O(dt²)
            at the sample), ``"first_order"`` ((x(k) − x(k−1)) / dt, the derivative at
            k − 1/2, for noisy samples: its gain on white noise is √2 / dt against
            √26 / (2 dt) ≈ 2.5 / dt) or, where the next sample is known,
            ``"next_sample"``: ṙ2 ≈ (r2(k+1) − r2(k)) / dt, the mean over the hold
            interval, from the first sample on (J̇q̇ by the second-order backward
            difference); a step then takes a window of the current and the next sample.
        terms: the accelerations included, distinct names of ``("reference",
            "drift")`` (normalised to that order); one alone measures its share of the
            error, none is the moving model.
    """

    time: float = ACCELERATION_TIME
    estimate: AccelerationEstimate = "second_order"
    terms: tuple[str, ...] = ACCELERATION_TERMS

    name = "accelerating"

    def __post_init__(self) -> None:
        time = self.time
        if isinstance(time, bool) or not isinstance(time, int | float) or not time > 0.0:
            raise ParameterError(f"Accelerating: time must be a number > 0 [s], got {time!r}")
        object.__setattr__(self, "time", float(time))
        if not isinstance(self.estimate, str) or self.estimate not in ACCELERATION_ESTIMATES:
            allowed = ", ".join(map(repr, ACCELERATION_ESTIMATES))
            raise ParameterError(
                f"Accelerating: estimate must be one of {allowed}, got {self.estimate!r}"
            )
        terms = self.terms
        if isinstance(terms, str) or not isinstance(terms, tuple | list):
            raise ParameterError(
                f"Accelerating: terms must be a sequence of {ACCELERATION_TERMS}, got {terms!r}"
            )
        unknown = [term for term in terms if term not in ACCELERATION_TERMS]
        if unknown or len(set(terms)) != len(terms):
            raise ParameterError(
                f"Accelerating: terms must be distinct names of {ACCELERATION_TERMS}, "
                f"got {tuple(terms)!r}"
            )
        ordered = tuple(term for term in ACCELERATION_TERMS if term in terms)
        object.__setattr__(self, "terms", ordered)

    def decay(self, dt: float) -> float:
        """λ = exp(−dt / τ), the acceleration's persistence per sample (1: constant).

        Args:
            dt: sample time [s], > 0.
        """
        return math.exp(-dt / self.time)


ReferenceModel = Union[Paper, Moving, Accelerating]  # noqa: UP007 (a runtime alias on Python 3.10)
"""Any of the three reference models."""

MODELS: dict[str, type] = {"paper": Paper, "moving": Moving, "accelerating": Accelerating}
"""The models by name."""


def default_model(scheme: RiccatiScheme) -> ReferenceModel:
    """The reference model a controller gets when none is given, for its Riccati scheme.

    ``Accelerating()`` (the reference's motion and the task's acceleration in the model,
    the most accurate in ``cartesian-lq compare``), except with a :class:`Preview`, whose
    window already carries the reference's acceleration: there ``Moving()``.

    Args:
        scheme: the controller's Riccati scheme.
    """
    return Moving() if isinstance(scheme, Preview) else Accelerating()


def checked_model(model: object, scheme: RiccatiScheme) -> ReferenceModel:
    """``model`` (None: :func:`default_model`) checked against the scheme.

    Args:
        model: a :class:`Paper`, :class:`Moving`, :class:`Accelerating` or None.
        scheme: the controller's Riccati scheme.

    Raises:
        ParameterError: anything else.
        SchemeError: :class:`Accelerating` with a :class:`Preview`.
    """
    if model is None:
        return default_model(scheme)
    if not isinstance(model, Paper | Moving | Accelerating):
        raise ParameterError(
            f"model must be a Paper(), Moving() or Accelerating(...), got {model!r}"
        )
    if isinstance(model, Accelerating) and isinstance(scheme, Preview):
        raise SchemeError(
            "model=Accelerating() with a Preview: the window already carries the "
            "reference's acceleration; use model=Moving()"
        )
    return model
