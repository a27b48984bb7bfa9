"""Where the kernels' cold compile goes: CPU seconds per numba dispatcher and per pass.

Runs :func:`cartesian_lq.apps.warmup.compile_kernels` in this process (point
``NUMBA_CACHE_DIR`` at an empty folder, or nothing compiles) and prints

* the process CPU time of the warm-up (CPU, not wall time: on a shared machine the
  wall time of a compile measures the other jobs as much as the compile);
* per dispatcher the CPU seconds of its own compile, nested compiles excluded (numba
  compiles a callee while it types the caller), from numba's ``numba:compile`` events;
* the servo kernel's compiler passes (wall seconds, from numba's metadata).

Usage::

    NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/profile_compile.py [--top 15]

Two trees compared fairly: both at the same time, each on its own empty cache, and the
CPU totals compared (``benchmarks/README.md``, "Compile time").
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

from numba.core import event


class _Exclusive(event.Listener):
    """CPU seconds per dispatcher, the compiles nested in it subtracted."""

    def __init__(self) -> None:
        self.stack: list[list] = []
        self.seconds: dict[str, float] = defaultdict(float)

    def on_start(self, event_: event.Event) -> None:
        name = getattr(event_.data["dispatcher"], "__qualname__", "?")
        self.stack.append([name, time.process_time(), 0.0])

    def on_end(self, event_: event.Event) -> None:
        name, start, nested = self.stack.pop()
        spent = time.process_time() - start
        self.seconds[name] += spent - nested
        if self.stack:
            self.stack[-1][2] += spent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--top", type=int, default=15, help="dispatchers to list")
    args = parser.parse_args()
    listener = _Exclusive()
    start = time.process_time()
    with event.install_listener("numba:compile", listener):
        from cartesian_lq._compiled import servo
        from cartesian_lq.apps.warmup import compile_kernels

        compile_kernels()
    print(f"warm-up CPU {time.process_time() - start:.1f} s")
    ranked = sorted(listener.seconds.items(), key=lambda item: -item[1])
    for name, seconds in ranked[: args.top]:
        print(f"  {seconds:7.2f} s  {name}")
    for signature in servo.servo_step.signatures:
        times = servo.servo_step.get_metadata(signature).get("pipeline_times", {})
        for pipeline, passes in times.items():
            rows = sorted(
                ((t.init + t.run + t.finalize, name) for name, t in passes.items()), reverse=True
            )
            print(f"servo_step, {pipeline} pipeline (wall s):")
            for seconds, name in rows[:6]:
                print(f"  {seconds:7.2f} s  {name}")


if __name__ == "__main__":
    main()
