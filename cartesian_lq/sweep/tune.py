r"""Tuning under perturbations: the least-torque weights that meet an accuracy at a quantile.

:func:`tune` searches the scales of the default (Bryson) weights
(:func:`~cartesian_lq.defaults.default_weights`): on the task weight Q11, the task
velocity weight Q22 and the torque weight P, optionally the sample time dt and the
preview horizon, with Optuna's TPE sampler. A trial is a set of ``seeds`` runs of
the base settings with the trial's values, one per seed of the plant's
:class:`~cartesian_lq.perturbations.PerturbationModel` (the same seeds for every
trial: the trials compare on the same plants), run through the sweep's executor. Its
measures are the empirical q-quantiles (:func:`~cartesian_lq.sweep.statistics.quantile`,
failed runs infinite) over the seeds of

* the largest tip error e_q [m]: the constraint e_q <= target (Optuna's trial
  constraint ``accuracy`` = e_q / target − 1 <= 0, which the TPE sampler models);
* the peak torque over the effort limit τ_q: the objective, minimised.

The chosen trial is the feasible one of least τ_q; its scales are rounded to three
significant digits and the rounded settings run again on the same seeds, so that the
weights returned (:attr:`Tuned.weights`, :meth:`Tuned.code`) are the ones measured.
Nothing feasible: ``met = False`` and the trial of least e_q, with a
:class:`~cartesian_lq.tuning.TargetNotMetWarning`.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..tuning import TargetNotMetWarning
from ..weights import Weights
from .engine import sweep
from .executors import local_executor, local_workers
from .runner import _setup, scaled_weights
from .settings import RunSettings
from .statistics import quantile

__all__ = ["SEARCH", "Tuned", "tune"]

SEARCH: dict[str, tuple[float, float]] = {
    "task_scale": (1e-2, 1e2),
    "velocity_scale": (1e-2, 1e2),
    "torque_scale": (1e-4, 1e1),
}
"""The default search: log-uniform ranges of the factors on Q11, Q22 and P."""

SEARCHABLE = ("task_scale", "velocity_scale", "torque_scale", "dt", "horizon")
"""What :func:`tune` may search (``horizon``: an integer range, preview runs only)."""


@dataclass(frozen=True)
class Tuned:
    """What :func:`tune` found.

    Attributes:
        settings: the chosen run settings (seed 0; the others as the base's).
        weights: the weights of the chosen settings for the arm (the Bryson weights of
            its default coordinates and extra coordinates, scaled).
        met: whether the chosen settings meet the target at the quantile.
        target_error: the target [m].
        quantile: the quantile q.
        error: e_q of the chosen settings, re-measured [m] (inf: failed runs).
        torque: τ_q of the chosen settings, re-measured.
        seeds: the seeds of every trial.
        trials: every trial: its values, e_q [m], τ_q, feasible.
        message: one line: what was chosen and why.
    """

    settings: RunSettings
    weights: Weights
    met: bool
    target_error: float
    quantile: float
    error: float
    torque: float
    seeds: tuple[int, ...]
    trials: tuple[dict[str, Any], ...]
    message: str

    def code(self) -> str:
        """Python lines that build these weights (paste them next to the controller)."""
        s = self.settings
        searched = sorted({name for trial in self.trials for name in trial["values"]})
        extras = [f"dt = {s.dt!r} s"] + ([f"horizon = {s.horizon}"] if s.horizon else [])
        fields = ", ".join(
            f"{name}={_plain(getattr(self.weights, name))}"
            for name in ("task", "velocity", "torque", "extra", "joint_velocity")
        )
        return "\n".join(
            [
                "from cartesian_lq import Weights",
                f"# {s.arm}: {self.message}",
                f"# searched {', '.join(searched)}; {', '.join(extras)}; the arm's default "
                "coordinates and extra coordinates",
                f"weights = Weights({fields})",
            ]
        )


def _plain(value: object) -> str:
    array = np.asarray(value, dtype=float)
    return repr(float(array)) if array.ndim == 0 else repr(array.tolist())


def _round(value: float, digits: int = 3) -> float:
    return float(f"{value:.{digits - 1}e}")


def _check_search(search: Mapping[str, Sequence[float]], base: RunSettings) -> dict:
    checked: dict[str, tuple[float, float]] = {}
    for name, bounds in search.items():
        if name not in SEARCHABLE:
            raise ParameterError(f"cannot search {name!r}; tune searches {', '.join(SEARCHABLE)}")
        low, high = (float(b) for b in bounds)
        if not (math.isfinite(low) and math.isfinite(high) and 0.0 < low < high):
            raise ParameterError(f"search range of {name} must be 0 < low < high, got {bounds}")
        if name == "horizon" and base.riccati != "preview":
            raise ParameterError("searching the horizon needs riccati='preview' in the base")
        checked[name] = (low, high)
    if not checked:
        raise ParameterError("nothing to search: give at least one range")
    return checked


def tune(
    base: RunSettings,
    *,
    target_error: float,
    quantile_level: float = 0.9,
    seeds: int = 8,
    trials: int = 40,
    search: Mapping[str, Sequence[float]] | None = None,
    executor: Executor | None = None,
    workers: int | None = None,
    sampler_seed: int = 0,
    progress: bool = True,
) -> Tuned:
    """The least-torque weights of ``base`` meeting ``target_error`` at a quantile.

    Args:
        base: the runs' settings but the searched ones (the plant's perturbation model
            in its fields; ``weights="bryson"``: the search scales the Bryson weights).
        target_error: the accuracy asked [m], > 0: the largest tip error of a run, at
            ``quantile_level`` over the seeds.
        quantile_level: q in (0, 1].
        seeds: plants (and noise, jitter) per trial: seeds 0 .. seeds − 1.
        trials: Optuna trials, >= 1.
        search: name → (low, high), log-uniform (``horizon``: integers); names from
            :data:`SEARCHABLE`; default :data:`SEARCH`.
        executor: where the runs execute (see :func:`~cartesian_lq.sweep.sweep`);
            default a local process pool of ``workers``, shut down at the end.
        workers: the default pool's size, and the trials asked at once (default every
            core; 1 on a given executor unless given).
        sampler_seed: seed of the TPE sampler (the search is reproducible).
        progress: a progress bar over the trials.

    Returns:
        The :class:`Tuned` result.

    Raises:
        ParameterError: bad target, quantile, counts or search; a base that tunes its
            own weights (``weights="tuned"``).
        ModuleNotFoundError: Optuna is not installed (the ``sweep`` extra).
    """
    import optuna

    if not (isinstance(target_error, int | float) and math.isfinite(target_error)) or (
        target_error <= 0
    ):
        raise ParameterError(f"target_error must be a positive number [m], got {target_error!r}")
    if not 0.0 < quantile_level <= 1.0:
        raise ParameterError(f"quantile_level must be in (0, 1], got {quantile_level}")
    for name, value in (("seeds", seeds), ("trials", trials)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ParameterError(f"{name} must be an integer >= 1, got {value!r}")
    if base.weights != "bryson":
        raise ParameterError("tune scales the Bryson weights: give a base with weights='bryson'")
    ranges = _check_search(SEARCH if search is None else search, base)
    batch = workers or (local_workers() if executor is None else 1)
    seed_list = tuple(range(seeds))
    owned = executor is None
    pool = local_executor(workers) if owned else executor
    assert pool is not None

    def measure(settings: RunSettings) -> tuple[float, float]:
        runs = [dataclasses.replace(settings, seed=seed) for seed in seed_list]
        rows = sweep(runs, executor=pool, progress=False).to_pylist()
        return _quantiles(rows, quantile_level)

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=sampler_seed)
    study = optuna.create_study(direction="minimize", sampler=sampler)
    history: list[dict[str, Any]] = []
    bar = None
    if progress:
        import sys

        from tqdm.auto import tqdm

        bar = tqdm(total=trials, unit="trial", file=sys.stderr, desc="tune")
    try:
        while len(history) < trials:
            asked = [study.ask() for _ in range(min(batch, trials - len(history)))]
            candidates = [_suggest(trial, ranges, base) for trial in asked]
            runs = [
                dataclasses.replace(candidate, seed=seed)
                for candidate in candidates
                for seed in seed_list
            ]
            rows = sweep(runs, executor=pool, progress=False).to_pylist()
            for number, (trial, candidate) in enumerate(zip(asked, candidates, strict=True)):
                own = rows[number * seeds : (number + 1) * seeds]
                error, torque = _quantiles(own, quantile_level)
                ratio = error / target_error - 1.0 if math.isfinite(error) else 1e300
                trial.set_constraint("accuracy", ratio)
                study.tell(trial, torque if math.isfinite(torque) else 1e300)
                history.append(
                    {
                        "values": dict(trial.params),
                        "error": error,
                        "torque": torque,
                        "feasible": error <= target_error,
                        "settings": candidate,
                    }
                )
                if bar is not None:
                    bar.update(1)
        return _choose(history, base, target_error, quantile_level, seed_list, measure)
    finally:
        if bar is not None:
            bar.close()
        if owned:
            pool.shutdown(wait=True)


def _suggest(
    trial: Any, ranges: Mapping[str, tuple[float, float]], base: RunSettings
) -> RunSettings:
    values: dict[str, Any] = {}
    for name, (low, high) in ranges.items():
        if name == "horizon":
            values[name] = trial.suggest_int(name, int(low), int(high))
        else:
            values[name] = trial.suggest_float(name, low, high, log=True)
    return dataclasses.replace(base, **values)


def _quantiles(rows: Sequence[Mapping[str, Any]], q: float) -> tuple[float, float]:
    """(e_q [m], τ_q) of a trial's rows, failed runs infinite."""
    errors = [
        None if row["status"] != "ok" else 1e-3 * row["max_position_error_mm"] for row in rows
    ]
    torques = [None if row["status"] != "ok" else row["peak_torque_fraction"] for row in rows]
    return quantile(errors, q), quantile(torques, q)


def _choose(
    history: list[dict[str, Any]],
    base: RunSettings,
    target: float,
    q: float,
    seeds: tuple[int, ...],
    measure: Any,
) -> Tuned:
    feasible = [entry for entry in history if entry["feasible"]]
    target_mm = 1e3 * target
    if feasible:
        best = min(feasible, key=lambda entry: entry["torque"])
        rounded = dataclasses.replace(
            best["settings"],
            **{
                name: _round(value) if name != "horizon" else value
                for name, value in best["values"].items()
            },
        )
        error, torque = measure(rounded)
        chosen = rounded
        if error > target:  # rounding lost the target: the trial's own values
            chosen, error, torque = best["settings"], best["error"], best["torque"]
        met = True
        message = (
            f"tip error {1e3 * error:.4g} mm <= target {target_mm:g} mm at the "
            f"{100 * q:g} % quantile of {len(seeds)} plants, peak torque "
            f"{torque:.3g} of the limit ({len(history)} trials)"
        )
    else:
        best = min(history, key=lambda entry: (entry["error"], entry["torque"]))
        chosen, error, torque, met = best["settings"], best["error"], best["torque"], False
        message = (
            f"target {target_mm:g} mm not met in {len(history)} trials: the most accurate "
            f"tracks within {1e3 * error:.4g} mm at the {100 * q:g} % quantile"
        )
        warnings.warn(f"{base.arm}: {message}", TargetNotMetWarning, stacklevel=3)
    chosen = dataclasses.replace(chosen, seed=0)
    weights = scaled_weights(_setup(chosen).weights, chosen)
    trials = tuple({k: v for k, v in entry.items() if k != "settings"} for entry in history)
    return Tuned(chosen, weights, met, target, q, error, torque, seeds, trials, message)
