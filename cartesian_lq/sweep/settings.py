"""What one run of a sweep is (:class:`RunSettings`) and how a grid lists them (:class:`Grid`).

A run is a plain record of numbers and names, frozen and picklable, so that it travels
to any worker (a local process, a Dask worker on another machine) and identifies its
row of the table: :func:`run_key` hashes it, and a restarted sweep skips the keys it
has already written.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from .._checks import choice, positive_float
from ..apps.settings import FEEDFORWARDS, RICCATI, default_feedforward
from ..apps.track import WEIGHT_CHOICES
from ..defaults import TRAJECTORIES
from ..errors import ParameterError
from ..perturbations import PerturbationModel
from ..tuning import TARGET_ERROR

__all__ = ["COORDINATES", "FEEDFORWARDS", "RICCATI", "Grid", "RunSettings", "run_key"]

COORDINATES = ("pose", "position", "planar")
"""Task coordinates by name (None: the arm's default)."""

_PERTURBATION_FIELDS = tuple(f.name for f in fields(PerturbationModel))
PLANT_SETTINGS = frozenset(_PERTURBATION_FIELDS)
"""The settings that describe the plant (a :class:`PerturbationModel`), not the controller."""


@dataclass(frozen=True)
class RunSettings:
    """One closed-loop run: the arm, the task, the controller, the plant and the seed.

    The arm, task and trajectory are those of ``cartesian-lq track``
    (:func:`~cartesian_lq.apps.track.setup_track`: every unset field is derived from the
    arm); the weights are the tolerance (Bryson) weights of
    :func:`~cartesian_lq.defaults.default_weights` times ``task_scale``,
    ``velocity_scale`` and ``torque_scale`` (on Q11, Q22 and P), or with
    ``weights="tuned"`` those with P tuned by
    :func:`~cartesian_lq.tuning.tune_weights` to ``target_error`` (on the nominal
    model; ``torque_scale`` then multiplies the tuned P). The plant is the arm
    perturbed by a draw of :class:`~cartesian_lq.perturbations.PerturbationModel`
    (its fields, from ``mass_scale`` to ``jitter``) from ``seed``.

    Attributes:
        arm: catalog name or URDF path.
        tip: tip link, None for the catalog's or the leaf.
        base: base link, None for the root.
        coordinates: ``"pose"``, ``"position"``, ``"planar"`` or None (the arm's default).
        trajectory: one of :data:`~cartesian_lq.defaults.TRAJECTORIES`.
        size: trajectory size [m], None for 5 % of the reach.
        period: trajectory period [s], None for the default 2 s.
        duration: simulated time [s], > 0.
        dt: control period [s], > 0.
        riccati: one of :data:`RICCATI`.
        iterations: warm Riccati passes per sample, >= 1.
        feedforward: one of :data:`FEEDFORWARDS`; None (default) for the controller's
            default for ``riccati``
            (:func:`~cartesian_lq.apps.settings.default_feedforward`), written into the
            settings so that the table names it.
        horizon: preview horizon [samples] (``riccati="preview"`` only), else None.
        weights: ``"bryson"`` or ``"tuned"``.
        task_scale: factor on the task weight Q11, > 0.
        velocity_scale: factor on the task velocity weight Q22, >= 0.
        torque_scale: factor on the torque weight P, > 0.
        target_error: the tuning's accuracy target [m] (``weights="tuned"``).
        mass_scale: the plant's mass factor (these fields down to ``jitter`` make the
            plant's :class:`~cartesian_lq.perturbations.PerturbationModel`).
        mass_spread: spread of the mass factor.
        payload: payload at the tip [kg].
        payload_spread: spread of the payload [kg].
        friction: viscous friction per joint [N m s/rad].
        friction_spread: spread of the friction [N m s/rad].
        position_noise: standard deviation of the noise on the measured q [rad].
        velocity_noise: standard deviation of the noise on the measured q̇ [rad/s].
        jitter: sampling jitter [fraction of dt].
        seed: seed of the plant's draw, its sensor noise and its jitter.
        substeps: plant integration steps per control period, >= 1.
        label: free name of the run's variant (a column of the table, not used).
    """

    arm: str
    tip: str | None = None
    base: str | None = None
    coordinates: str | None = None
    trajectory: str = "circle"
    size: float | None = None
    period: float | None = None
    duration: float = 2.0
    dt: float = 1e-3
    riccati: str = "warm"
    iterations: int = 2
    feedforward: str | None = None
    horizon: int | None = None
    weights: str = "bryson"
    task_scale: float = 1.0
    velocity_scale: float = 1.0
    torque_scale: float = 1.0
    target_error: float = TARGET_ERROR
    mass_scale: float = 1.0
    mass_spread: float = 0.0
    payload: float = 0.0
    payload_spread: float = 0.0
    friction: float = 0.0
    friction_spread: float = 0.0
    position_noise: float = 0.0
    velocity_noise: float = 0.0
    jitter: float = 0.0
    seed: int = 0
    substeps: int = 2
    label: str = ""

    def __post_init__(self) -> None:
        if isinstance(self.arm, Path):
            object.__setattr__(self, "arm", str(self.arm))
        if not isinstance(self.arm, str) or not self.arm:
            raise ParameterError(f"arm must be a catalog name or a URDF path, got {self.arm!r}")
        choice("trajectory", self.trajectory, TRAJECTORIES)
        choice("riccati", self.riccati, RICCATI)
        feedforward = self.feedforward or default_feedforward(self.riccati)
        object.__setattr__(self, "feedforward", choice("feedforward", feedforward, FEEDFORWARDS))
        choice("weights", self.weights, WEIGHT_CHOICES)
        if self.coordinates is not None:
            choice("coordinates", self.coordinates, COORDINATES)
        for name in ("duration", "dt", "task_scale", "torque_scale", "target_error"):
            object.__setattr__(self, name, positive_float(name, getattr(self, name)))
        for name in ("size", "period"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, positive_float(name, getattr(self, name)))
        velocity = float(self.velocity_scale)
        if not velocity >= 0.0 or velocity == float("inf"):
            raise ParameterError(f"velocity_scale must be finite and >= 0, got {velocity}")
        object.__setattr__(self, "velocity_scale", velocity)
        for name, least in (("iterations", 1), ("substeps", 1), ("seed", 0)):
            _integer(name, getattr(self, name), least)
        if self.horizon is not None:
            _integer("horizon", self.horizon, 1)
        if (self.riccati == "preview") != (self.horizon is not None):
            raise ParameterError(
                f"horizon goes with riccati='preview' only: riccati={self.riccati!r}, "
                f"horizon={self.horizon!r}"
            )
        for name in _PERTURBATION_FIELDS:
            object.__setattr__(self, name, float(getattr(self, name)))
        self.perturbation_model()  # its checks, now rather than in a worker

    def perturbation_model(self) -> PerturbationModel:
        """The distribution the run's plant is drawn from."""
        return PerturbationModel(**{name: getattr(self, name) for name in _PERTURBATION_FIELDS})

    def as_dict(self) -> dict[str, Any]:
        """The fields by name (plain values)."""
        return dataclasses.asdict(self)

    def variant(self) -> dict[str, Any]:
        """Every field but the seed: runs that differ only by their seed share a variant."""
        values = self.as_dict()
        values.pop("seed")
        return values


def _integer(name: str, value: object, least: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise ParameterError(f"{name} must be an integer >= {least}, got {value!r}")


SETTING_NAMES = tuple(f.name for f in fields(RunSettings))
"""The fields of :class:`RunSettings`, in order (the first columns of a sweep's table)."""


def run_key(settings: RunSettings) -> str:
    """A run's identity: 16 hex digits of the SHA-256 of its settings (sorted JSON).

    Args:
        settings: the run's settings.
    """
    text = json.dumps(settings.as_dict(), sort_keys=True, allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _settings(values: Mapping[str, Any], where: str) -> RunSettings:
    unknown = sorted(set(values) - set(SETTING_NAMES))
    if unknown:
        raise ParameterError(
            f"{where}: unknown setting(s) {', '.join(unknown)}; the settings are "
            f"{', '.join(SETTING_NAMES)}"
        )
    if "arm" not in values:
        raise ParameterError(f"{where}: no arm (a catalog name or a URDF path)")
    return RunSettings(**values)


@dataclass(frozen=True)
class Grid:
    """The runs of a sweep: every case crossed with the product of the axes.

    ``runs()`` lists, for each entry of ``cases`` (a mapping of settings; one empty
    case if there are none) and each point of the product of ``axes`` (the last axis
    varying fastest), the :class:`RunSettings` of ``base`` updated by the case, then
    by the point. ``seeds`` (a count) adds the axis ``seed = 0 .. seeds - 1``
    (last). Cases list settings that do not form a product (a controller variant
    with its own horizon, say); axes those that do.

    Attributes:
        base: settings shared by every run (must name ``arm`` unless every case does).
        axes: name → values, each name a field of :class:`RunSettings`.
        cases: explicit settings, each crossed with the axes.
        seeds: number of seeds per point, or None.

    Raises:
        ParameterError: an unknown setting, an empty axis, a run that is not valid
            (:class:`RunSettings` checks each), or two runs with the same settings.
    """

    base: Mapping[str, Any] = field(default_factory=dict)
    axes: Mapping[str, Sequence[Any]] = field(default_factory=dict)
    cases: Sequence[Mapping[str, Any]] = ()
    seeds: int | None = None

    def __post_init__(self) -> None:
        for name, values in self.axes.items():
            if name not in SETTING_NAMES:
                raise ParameterError(
                    f"axis {name!r} is not a setting; the settings are {', '.join(SETTING_NAMES)}"
                )
            if isinstance(values, str) or not isinstance(values, Sequence) or not values:
                raise ParameterError(f"axis {name!r} must be a non-empty list, got {values!r}")
        if self.seeds is not None:
            _integer("seeds", self.seeds, 1)
            if "seed" in self.axes:
                raise ParameterError("give either seeds (a count) or a seed axis, not both")

    def runs(self) -> tuple[RunSettings, ...]:
        """Every run, in order (see the class docstring)."""
        axes = dict(self.axes)
        if self.seeds is not None:
            axes["seed"] = list(range(self.seeds))
        names = list(axes)
        found: list[RunSettings] = []
        seen: dict[str, int] = {}
        for index, case in enumerate(self.cases or ({},)):
            for point in itertools.product(*(axes[name] for name in names)):
                values = {**self.base, **case, **dict(zip(names, point, strict=True))}
                settings = _settings(values, f"case {index}" if self.cases else "grid")
                key = run_key(settings)
                if key in seen:
                    raise ParameterError(
                        f"runs {seen[key]} and {len(found)} have the same settings "
                        f"({_differences(settings)}); every run of a grid must differ"
                    )
                seen[key] = len(found)
                found.append(settings)
        return tuple(found)

    @classmethod
    def of(cls, runs: Iterable[RunSettings]) -> tuple[RunSettings, ...]:
        """An explicit list of runs, checked like a grid's (each a :class:`RunSettings`).

        Args:
            runs: the runs.
        """
        listed = tuple(runs)
        for index, run in enumerate(listed):
            if not isinstance(run, RunSettings):
                raise ParameterError(f"run {index} is a {type(run).__name__}, not RunSettings")
        keys = [run_key(run) for run in listed]
        if len(set(keys)) != len(keys):
            first = next(k for k in keys if keys.count(k) > 1)
            indices = [i for i, k in enumerate(keys) if k == first]
            raise ParameterError(f"runs {indices} have the same settings; every run must differ")
        return listed


def _differences(settings: RunSettings) -> str:
    """The settings of a run that differ from the defaults, for a message."""
    defaults = RunSettings(arm=settings.arm)
    changed = {
        name: value
        for name, value in settings.as_dict().items()
        if value != getattr(defaults, name)
    }
    return ", ".join(
        f"{name}={value!r}" for name, value in {"arm": settings.arm, **changed}.items()
    )
