"""Sweeps and tuning at scale: many closed-loop runs on local cores or a Dask cluster.

An interface of the library (it imports the library; the library never imports it),
behind the ``sweep`` extra (``pip install -e ".[sweep]"``: pyarrow for the table,
dask[distributed] for clusters, optuna for the tuning, PyYAML for YAML files):

* :class:`RunSettings`, :class:`Grid`: what a run is, and the runs of a sweep;
* :func:`sweep`: run them on any :class:`concurrent.futures.Executor`, one row each;
* :mod:`~cartesian_lq.sweep.executors`: the local process pool, Dask, serial;
* :func:`robustness`, :func:`pareto_front`: quantiles per variant, the front;
* :func:`tune`: the least-torque weights meeting an accuracy at a quantile (Optuna);
* :func:`load_config`: a sweep or a tuning from a TOML or YAML file;
* :mod:`~cartesian_lq.perturbations` (in the library): the plants the runs may draw.
"""

from .config import SweepConfig, load_config
from .engine import sweep
from .executors import SerialExecutor, dask_executor, local_executor
from .runner import METRICS, TIMING_COLUMNS, run_one
from .settings import Grid, RunSettings, run_key
from .statistics import pareto_front, quantile, robustness
from .tune import Tuned, tune

__all__ = [
    "METRICS",
    "TIMING_COLUMNS",
    "Grid",
    "RunSettings",
    "SerialExecutor",
    "SweepConfig",
    "Tuned",
    "dask_executor",
    "load_config",
    "local_executor",
    "pareto_front",
    "quantile",
    "robustness",
    "run_key",
    "run_one",
    "sweep",
    "tune",
]
