"""Bytes allocated between marks placed in test doubles: what a stretch of code allocates.

:class:`AllocationProbe` reads tracemalloc at each :meth:`~AllocationProbe.mark` and
records, for the stretch since the previous mark, the peak of the traced memory above
its level at that mark (every object made in the stretch, even one freed at once, raises
the peak by its size) and the level's growth (what the stretch kept). The probe's own
objects (the numbers tracemalloc returns, the row counter) are released before the
level is taken and the peak reset, so an empty stretch reads 0 B.

tracemalloc sees what Python's allocators hand out (objects, numpy's data, pybind's
Python wrappers), not a C++ ``new`` inside an extension, nor an object CPython takes
from one of its free lists (a float, an empty list literal ``[]``) without allocating.
"""

from __future__ import annotations

import tracemalloc

import numpy as np


class AllocationProbe:
    """Up to ``capacity`` marks: label, peak above the last mark's level [B], growth [B].

    Use as a context manager (tracemalloc runs inside it); the first mark only takes the
    level (what ran before it is not measured).
    """

    def __init__(self, capacity: int) -> None:
        self.labels = np.zeros(capacity, dtype=np.int64)
        self.peak = np.zeros(capacity)
        self.growth = np.zeros(capacity)
        self.count = np.zeros(1, dtype=np.int64)
        self._level = int(1e12) + capacity  # an int object of its own, as every level after
        self._started = False

    def __enter__(self) -> AllocationProbe:
        tracemalloc.start()
        return self

    def __exit__(self, *exc: object) -> None:
        tracemalloc.stop()

    def mark(self, label: int) -> None:
        """End the stretch since the last mark (recorded under ``label``), start the next."""
        memory = tracemalloc.get_traced_memory()  # read first, then the tuple is made
        if self._started:
            row = self.count[0]
            self.labels[row] = label
            self.peak[row] = memory[1] - self._level
            self.growth[row] = memory[0] - self._level
            self.count[0] += 1
            del row
        del memory
        self._started = True
        self._level = tracemalloc.get_traced_memory()[0]  # the old level's int is freed
        tracemalloc.reset_peak()

    def rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(labels, peak [B], growth [B]) of the stretches measured."""
        n = int(self.count[0])
        return self.labels[:n], self.peak[:n], self.growth[:n]
