"""What one controller step allocates, per step, and where it comes from.

    python benchmarks/step_allocations.py [--json FILE] [--steps 200]

For the Panda and the UR5 (their default track run, replayed), the warm scheme and the
default reference model, ``limits="off"`` and ``limits="all"``, the ordinary step and
the servo step (``servo_buffers=True``, where this tree has it): per step after 50
warm-up steps, with the garbage collector off,

* tracemalloc's peak above the level at the step's start and the level's growth [B]
  (``tests/allocation_probe.py``: one mark before and one after each call);
* ``sys.getallocatedblocks()`` after minus before the step (objects kept).

Then the sources: each operation of the ordinary compiled step on its own, with the
same arguments, peak [B] (pinocchio's calls, the output block, its views, the state
and the diagnostics objects). Counts do not depend on the machine's load.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import sys
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from allocation_probe import AllocationProbe

import cartesian_lq as cl
from cartesian_lq.apps.track import run_track

ARMS = {"panda": "pose", "ur5": "pose"}
WARMUP = 50


def controller_like(run, **options) -> cl.CartesianLQController:
    c = run.controller
    return cl.CartesianLQController(
        run.arm,
        coordinates=c.task,
        dt=c.dt,
        weights=c.weights,
        extra=c.coordinates.extra,
        **options,
    )


def per_step(controller, run, steps: int) -> dict[str, float]:
    """Peak, growth [B] and allocated blocks per step: medians and maxima over ``steps``."""
    result = run.result
    q, v = np.ascontiguousarray(result.q), np.ascontiguousarray(result.v)
    samples = [run.reference.sample(t) for t in result.t]
    count = q.shape[0]
    controller.reset()
    for k in range(WARMUP):
        controller.step_reference(q[k % count], v[k % count], samples[k % count])
    blocks = np.zeros(steps)
    probe = AllocationProbe(2 * steps)
    step = controller.step_reference
    gc.disable()
    try:
        with probe:
            for k in range(steps):
                i = (WARMUP + k) % count
                qi, vi, sample = q[i], v[i], samples[i]
                before = sys.getallocatedblocks()
                probe.mark(0)
                step(qi, vi, sample)
                probe.mark(1)
                blocks[k] = sys.getallocatedblocks() - before
    finally:
        gc.enable()
    labels, peak, growth = probe.rows()
    peak, growth = peak[labels == 1], growth[labels == 1]
    return {
        "peak_median": float(np.median(peak)),
        "peak_max": float(peak.max()),
        "growth_max": float(growth.max()),
        "blocks_median": float(np.median(blocks)),
        "blocks_max": float(blocks.max()),
        "compiled_steps": int(type(controller.diagnostics).__name__ != "StepDiagnostics"),
    }


def sources(run) -> dict[str, float]:
    """Peak [B] of each operation of the ordinary compiled step, made on its own."""
    import pinocchio as pin

    from cartesian_lq.controller.diagnostics import CompiledDiagnostics
    from cartesian_lq.controller.state import ServoState

    controller = controller_like(run)
    controller.step_reference(run.result.q[0], run.result.v[0], run.reference.sample(0.0))
    fast = controller._compiled
    assert fast is not None
    model, data, frame = fast.model, fast.data, fast.frame
    q, v = np.ascontiguousarray(run.result.q[1]), np.ascontiguousarray(run.result.v[1])
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    block = np.empty(fast.block_size)
    M = pin.crba(model, data, q)
    nv = v.shape[0]
    operations = {
        "pin.computeJointJacobians": lambda: pin.computeJointJacobians(model, data, q),
        "pin.updateFramePlacement(...).homogeneous": lambda: (
            pin.updateFramePlacement(model, data, frame).homogeneous
        ),
        "pin.getFrameJacobian": lambda: pin.getFrameJacobian(model, data, frame, lwa),
        "pin.crba": lambda: pin.crba(model, data, q),
        "pin.nonLinearEffects": lambda: pin.nonLinearEffects(model, data, q, v),
        "np.empty(block_size) (the output block)": lambda: np.empty(fast.block_size),
        "a view (command block[:nv], each state view)": lambda: block[:nv],
        "ServoState.of_block": lambda: ServoState.of_block("zyz", block, fast.at, fast.nx),
        "CompiledDiagnostics(...)": lambda: CompiledDiagnostics(
            fast.sizes, "zyz", block, (fast.build_model, M, block), None
        ),
        "pin.computeAllTerms (the servo path's)": lambda: pin.computeAllTerms(model, data, q, v),
        "pin.updateFramePlacements (the servo path's)": lambda: pin.updateFramePlacements(
            model, data
        ),
    }
    peaks = {}
    for name, operation in operations.items():
        for _ in range(5):
            operation()
        tracemalloc.start()
        level = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        operation()
        peaks[name] = float(tracemalloc.get_traced_memory()[1] - level)
        tracemalloc.stop()
    return peaks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path)
    parser.add_argument("--steps", type=int, default=200)
    args = parser.parse_args()
    import inspect

    has_servo = "servo_buffers" in inspect.signature(cl.CartesianLQController).parameters
    rows = []
    source_rows = {}
    for name, coordinates in ARMS.items():
        run = run_track(name, coordinates=coordinates, duration=0.3, dt=1e-3)
        for limits in ("off", "all"):
            for servo in (False, True) if has_servo else (False,):
                options: dict[str, object] = {"limits": limits}
                if servo:
                    options["servo_buffers"] = True
                row = {"arm": name, "limits": limits, "servo_buffers": servo}
                row.update(per_step(controller_like(run, **options), run, args.steps))
                rows.append(row)
                print(
                    f"{name:6s} limits={limits:3s} servo_buffers={servo!s:5s} "
                    f"peak median/max {row['peak_median']:6.0f} / {row['peak_max']:6.0f} B, "
                    f"growth max {row['growth_max']:5.0f} B, blocks median/max "
                    f"{row['blocks_median']:.0f} / {row['blocks_max']:.0f}"
                )
        source_rows[name] = sources(run)
        for source, peak in source_rows[name].items():
            print(f"    {name:6s} {source:46s} {peak:6.0f} B")
    if args.json:
        payload = {
            "load_average": os.getloadavg(),
            "steps": args.steps,
            "rows": rows,
            "sources": source_rows,
        }
        args.json.write_text(json.dumps(payload, indent=1) + "\n")


if __name__ == "__main__":
    main()
