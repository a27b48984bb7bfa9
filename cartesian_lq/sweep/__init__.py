"""Sweeps and tuning at scale: many closed-loop runs on local cores or a Dask cluster.

An interface of the library (it imports the library; the library never imports it),
behind the ``sweep`` extra (``pip install -e ".[sweep]"``: pyarrow for the table,
dask[distributed] for clusters, optuna for the tuning):

* :class:`RunSettings`, :class:`Grid`: what a run is, and the runs of a sweep;
* :func:`sweep`: run them on any :class:`concurrent.futures.Executor`, one row each;
* :mod:`~cartesian_lq.sweep.executors`: the local process pool, Dask, serial;
* :mod:`~cartesian_lq.perturbations` (in the library): the plants the runs may draw.
"""

from .engine import sweep
from .executors import SerialExecutor, dask_executor, local_executor
from .runner import METRICS, TIMING_COLUMNS, run_one
from .settings import Grid, RunSettings, run_key

__all__ = [
    "METRICS",
    "TIMING_COLUMNS",
    "Grid",
    "RunSettings",
    "SerialExecutor",
    "dask_executor",
    "local_executor",
    "run_key",
    "run_one",
    "sweep",
]
