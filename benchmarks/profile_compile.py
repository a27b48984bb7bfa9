"""Where the kernels' cold compile goes: CPU seconds per numba dispatcher and per pass.

Runs :func:`cartesian_lq.apps.warmup.compile_kernels` in this process (point
``NUMBA_CACHE_DIR`` at an empty folder, or nothing compiles) and prints

* the process CPU time of the warm-up (CPU, not wall time: on a shared machine the
  wall time of a compile measures the other jobs as much as the compile);
* per dispatcher the CPU seconds of its own compile, nested compiles excluded (numba
  compiles a callee while it types the caller), from numba's ``numba:compile`` events;
* per dispatcher where those seconds go: LLVM's function passes (``fopt``, run as each
  function is added), its module passes after the callees are linked in (``mopt``),
  machine-code generation (``codegen``: MCJIT's object emission) and the numba passes
  around them (typing, IR inlining, lowering to LLVM IR), each exclusive of the compiles
  nested in it (CPU seconds, by wrapping numba's ``CPUCodeLibrary`` and ``PassManager``
  methods: private numba interfaces, a benchmark's business only);
* the servo kernel's compiler passes (wall seconds, from numba's metadata).

Usage::

    NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/profile_compile.py [--top 15] [--json out.json]

Two trees compared fairly: both at the same time, each on its own empty cache, and the
CPU totals compared (``benchmarks/README.md``, "Compile time").
"""

from __future__ import annotations

import argparse
import json
import time
from collections import defaultdict
from pathlib import Path

from numba.core import codegen, compiler_machinery, event

LLVM_PHASES = (
    ("_optimize_functions", "fopt"),
    ("_optimize_final_module", "mopt"),
)
"""The ``CPUCodeLibrary`` methods timed, and their labels."""


class _Exclusive(event.Listener):
    """CPU seconds per dispatcher, the compiles nested in it subtracted."""

    def __init__(self) -> None:
        self.stack: list[list] = []
        self.seconds: dict[str, float] = defaultdict(float)
        self.phases: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))

    def current(self) -> str:
        """The dispatcher compiling now (the innermost)."""
        return self.stack[-1][0] if self.stack else "?"

    def nested(self) -> float:
        """CPU seconds of the compiles nested in the current one so far."""
        return self.stack[-1][2] if self.stack else 0.0

    def on_start(self, event_: event.Event) -> None:
        name = getattr(event_.data["dispatcher"], "__qualname__", "?")
        self.stack.append([name, time.process_time(), 0.0])

    def on_end(self, event_: event.Event) -> None:
        name, start, nested = self.stack.pop()
        spent = time.process_time() - start
        self.seconds[name] += spent - nested
        if self.stack:
            self.stack[-1][2] += spent


def _instrument(listener: _Exclusive) -> None:
    """Time LLVM's phases and numba's passes into ``listener.phases`` (CPU, exclusive)."""

    def timed(owner: type, method: str, label: str) -> None:
        original = getattr(owner, method)

        def wrapper(self, *args, **kwargs):
            start, nested = time.process_time(), listener.nested()
            try:
                return original(self, *args, **kwargs)
            finally:
                spent = time.process_time() - start - (listener.nested() - nested)
                listener.phases[listener.current()][label] += spent

        setattr(owner, method, wrapper)

    for method, label in LLVM_PHASES:
        timed(codegen.CPUCodeLibrary, method, label)
    timed(codegen.JITCodeLibrary, "_finalize_specific", "codegen")
    run_pass = compiler_machinery.PassManager._runPass

    def each_pass(self, index, pass_, state):
        start, nested = time.process_time(), listener.nested()
        try:
            return run_pass(self, index, pass_, state)
        finally:
            spent = time.process_time() - start - (listener.nested() - nested)
            listener.phases[listener.current()]["pass:" + pass_.name()] += spent

    compiler_machinery.PassManager._runPass = each_pass


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--top", type=int, default=15, help="dispatchers to list")
    parser.add_argument("--json", type=Path, help="write every dispatcher's phases here")
    parser.add_argument(
        "--no-friction", dest="friction", action="store_false", help="as a paper run warms up"
    )
    args = parser.parse_args()
    listener = _Exclusive()
    _instrument(listener)
    start = time.process_time()
    with event.install_listener("numba:compile", listener):
        from cartesian_lq._compiled import servo
        from cartesian_lq.apps.warmup import compile_kernels

        compile_kernels(friction=args.friction)
    total = time.process_time() - start
    print(f"warm-up CPU {total:.1f} s")
    print("  exclusive s  dispatcher            fopt  mopt  codegen  | numba's largest passes")
    ranked = sorted(listener.seconds.items(), key=lambda item: -item[1])
    for name, seconds in ranked[: args.top]:
        phases = listener.phases[name]
        passes = sorted(((v, k[5:]) for k, v in phases.items() if k.startswith("pass:")))[::-1]
        print(
            f"  {seconds:7.2f} s  {name[:20]:20s} {phases['fopt']:5.2f} {phases['mopt']:5.2f} "
            f"{phases['codegen']:6.2f}   | "
            + " ".join(f"{label}={value:.2f}" for value, label in passes[:3])
        )
    llvm = {
        label: sum(p[label] for p in listener.phases.values())
        for label in ("fopt", "mopt", "codegen")
    }
    print("  all dispatchers: " + ", ".join(f"{k} {v:.1f} s" for k, v in llvm.items()))
    if args.json is not None:
        args.json.write_text(
            json.dumps(
                {
                    "cpu_s": total,
                    "exclusive_s": listener.seconds,
                    "phases_s": listener.phases,
                    "llvm_s": llvm,
                },
                indent=1,
            )
            + "\n"
        )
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
