"""Where the runs execute: any :class:`concurrent.futures.Executor`.

* :func:`local_executor`: a process pool on the local cores (the default of
  :func:`~cartesian_lq.sweep.sweep`); each worker process loads the compiled kernels
  once when it starts (:func:`~cartesian_lq.sweep.runner.warm_worker`) and keeps the
  arms it has loaded for the runs that follow. Workers are started with ``spawn``
  (no state inherited from the parent), with one BLAS thread each.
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


def local_executor(workers: int | None = None) -> ProcessPoolExecutor:
    """A process pool of ``workers`` processes (default :func:`local_workers`).

    Raises:
        ParameterError: ``workers`` is not an integer >= 1.
    """
    if workers is None:
        workers = local_workers()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"workers must be an integer >= 1, got {workers!r}")
    return ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_initialise_worker,
    )


@contextlib.contextmanager
def dask_executor(address: str) -> Iterator[Executor]:
    """The executor of the Dask scheduler at ``address``; the client closes on exit.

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
        """Call ``fn(*args, **kwargs)`` now; a future holding its result or exception."""
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as error:
            if isinstance(error, KeyboardInterrupt | SystemExit):
                raise
            future.set_exception(error)
        return future
