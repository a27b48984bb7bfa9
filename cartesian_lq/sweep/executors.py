"""Where the runs execute: any :class:`concurrent.futures.Executor`.

* :func:`local_executor`: a process pool on the local cores (the default of
  :func:`~cartesian_lq.sweep.sweep`); each worker process loads the compiled kernels
  once (:func:`~cartesian_lq.sweep.runner.warm_worker`: inherited from the parent with
  ``fork``, the default on Linux, loaded at start with ``spawn``) and keeps the arms
  it has loaded for the runs that follow; one BLAS thread each.
* :func:`dask_executor`: a Dask cluster's executor,
  ``distributed.Client(address).get_executor()``; Dask's own launchers
  (``dask_jobqueue.SLURMCluster``, ``PBSCluster``, ``dask_kubernetes``...) start
  such a cluster on many machines: pass its scheduler address, or its ``Client``'s
  ``get_executor()`` as ``executor=``. Dask workers are long-lived processes, so
  their arms and kernels are loaded once per worker as well.
* :class:`SerialExecutor`: every run in the calling thread, one after the other
  (debugging, and the reference the parallel tables are compared with).
* Ray: an ``ObjectRef``'s ``future()`` is a :class:`concurrent.futures.Future`, so an
  executor whose ``submit(fn, *args)`` returns ``ray.remote(fn).remote(*args).future()``
  plugs in as any other (README, "Sweeps and tuning").
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from typing import Any

from ..errors import ParameterError
from .runner import warm_worker

__all__ = ["SerialExecutor", "dask_executor", "local_executor", "local_workers"]


def local_workers() -> int:
    """The cores this process may use (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _initialise_worker() -> None:
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")
    warm_worker()


def local_executor(
    workers: int | None = None, start_method: str | None = None
) -> ProcessPoolExecutor:
    """A process pool of ``workers`` processes (default :func:`local_workers`).

    With ``fork`` (the default where the platform has it) the kernels are loaded in
    this process first and the workers inherit them, loaded arms included: a worker
    starts in milliseconds. With ``spawn`` (elsewhere, or asked) each worker imports
    the library and loads the kernels from numba's cache when it starts (seconds).
    Every worker runs with one BLAS thread.

    Args:
        workers: number of processes, >= 1; default :func:`local_workers`.
        start_method: ``"fork"``, ``"spawn"`` or ``"forkserver"``; default ``fork`` where the
            platform has it.

    Raises:
        ParameterError: ``workers`` is not an integer >= 1, or an unknown start method.
    """
    if workers is None:
        workers = local_workers()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"workers must be an integer >= 1, got {workers!r}")
    methods = multiprocessing.get_all_start_methods()
    if start_method is None:
        start_method = "fork" if "fork" in methods else "spawn"
    if start_method not in methods:
        raise ParameterError(f"start_method must be one of {methods}, got {start_method!r}")
    if start_method == "fork":
        warm_worker()  # once here; the forked workers inherit the loaded kernels
    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context(start_method),
        initializer=_initialise_worker,
    )
    for started in [pool.submit(os.getpid) for _ in range(workers)]:
        started.result()  # every worker started now, before the caller starts threads
    return pool


@contextlib.contextmanager
def dask_executor(address: str) -> Iterator[Executor]:
    """The executor of the Dask scheduler at ``address``; the client closes on exit.

    Args:
        address: the scheduler's address (``tcp://host:8786``).

    Raises:
        ModuleNotFoundError: ``distributed`` is not installed (``pip install
            cartesian-lq[sweep]``).
    """
    from distributed import Client

    client = Client(address)
    try:
        yield client.get_executor()
    finally:
        client.close()


class SerialExecutor(Executor):
    """Runs each submitted call at once, in the calling thread; its future is done."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        """Call ``fn(*args, **kwargs)`` now; a future holding its result or exception.

        Args:
            fn: the function.
            *args: its positional arguments.
            **kwargs: its keyword arguments.
        """
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as error:
            if isinstance(error, KeyboardInterrupt | SystemExit):
                raise
            future.set_exception(error)
        return future
