"""The BLAS thread pool around a servo loop."""

from __future__ import annotations

from typing import Any


def servo_threads(threads: int = 1) -> Any:
    """Context manager that limits the BLAS thread pool (threadpoolctl), e.g. ``1``.

    The compiled step calls no BLAS; the numpy implementation and ``"exact"`` do, and
    on a loaded machine a multi-threaded BLAS call on a small matrix can stall for
    milliseconds. Use ``with servo_threads(): ...`` around a servo loop or simulation.

    Args:
        threads: the most threads each BLAS library may use inside the ``with`` block.
    """
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=threads, user_api="blas")
