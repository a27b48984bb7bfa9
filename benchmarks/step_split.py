"""Where a warm servo step's time goes, in one or more source trees: kernel against glue.

For each tree (one fresh process each, ``PYTHONPATH`` set to it, in turn, the order
rotated per round) and each arm: the replayed closed loop of ``ab_trees.py`` (warm, 2
passes, the ``"moving"`` model, fast implementation), timed per ``step_reference`` call;
the arguments of one call of the compiled kernel are recorded (``_kernels.servo_step``
wrapped for one call) and the kernel is timed alone on them in a loop (``kernel``,
numba's dispatch included), then with the friction model switched off in its
configuration (``kernel without friction``: what the friction model costs where the arm
has joint friction; trees before the friction model have none); and the Pinocchio calls
of a step alone (``pinocchio``). ``glue`` is the step minus kernel and Pinocchio: input
checks, copies into the work array, the state and diagnostics objects. Every figure is
the least mean over batches (100 consecutive steps; 20 consecutive kernel or Pinocchio
calls) over all rounds [us]: on a shared machine the least figures are those least moved
by other jobs. Ratios only mean anything within one run.

The ``in loop`` columns time the same parts inside the replayed loop instead (a second
replay with the kernel call and the five Pinocchio calls wrapped in timers; the batch of
100 steps with the least total): a kernel timed alone in a tight loop runs on warm
caches, inside the loop it shares them with the interpreter and Pinocchio. The wrappers
add the same few calls to every tree.

Usage::

    python benchmarks/step_split.py /work/wt/old74,. --rounds 3
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings

import numpy as np
from ab_trees import ARMS, least_batch_mean, replay, run_child, tracked_controller


def _least_of(call, repeats: int, batch: int = 20) -> float:
    """The least mean of ``batch`` consecutive calls over ``repeats`` calls [us]."""
    clock = time.perf_counter
    best = np.inf
    for _ in range(repeats // batch):
        start = clock()
        for _ in range(batch):
            call()
        best = min(best, (clock() - start) / batch)
    return float(best) * 1e6


_PINOCCHIO_CALLS = (
    "computeJointJacobians",
    "updateFramePlacement",
    "getFrameJacobian",
    "crba",
    "nonLinearEffects",
)


def _in_loop(controller, run, steps: int, kernels, pin) -> dict[str, float]:
    """Kernel, Pinocchio and glue timed inside the replayed loop (the least batch) [us]."""
    clock, spent = time.perf_counter, [0.0, 0.0]

    def timed(function, slot):
        def call(*args):
            start = clock()
            out = function(*args)
            spent[slot] += clock() - start
            return out

        return call

    kernel = kernels.servo_step
    originals = {name: getattr(pin, name) for name in _PINOCCHIO_CALLS}
    kernels.servo_step = timed(kernel, 0)
    for name, function in originals.items():
        setattr(pin, name, timed(function, 1))
    q, v = np.ascontiguousarray(run.result.q), np.ascontiguousarray(run.result.v)
    samples = [run.reference.sample(t) for t in run.result.t]
    K, step, rows = q.shape[0], controller.step_reference, []
    try:
        for k in range(steps + 200):
            i = k % (2 * K - 2)
            i = i if i < K else 2 * K - 2 - i
            spent[0] = spent[1] = 0.0
            start = clock()
            step(q[i], v[i], samples[i])
            total = clock() - start
            if k >= 200:
                rows.append((total, spent[0], spent[1]))
    finally:
        kernels.servo_step = kernel
        for name, function in originals.items():
            setattr(pin, name, function)
    batches = np.array(rows[: len(rows) // 100 * 100]).reshape(-1, 100, 3).mean(axis=1) * 1e6
    total, kernel_us, pinocchio_us = batches[np.argmin(batches[:, 0])]
    return {
        "step in loop": float(total),
        "kernel in loop": float(kernel_us),
        "pinocchio in loop": float(pinocchio_us),
    }


def child(steps: int) -> None:
    """Time the step, the kernel and Pinocchio per arm; print {arm: {part: us}}."""
    warnings.simplefilter("ignore")
    import pinocchio as pin

    import cartesian_lq as cl
    from cartesian_lq import _kernels
    from cartesian_lq.controller import servo_threads

    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    out = {}
    with servo_threads(1):
        for name, coordinates in ARMS.items():
            arm = cl.load_arm(name)
            run, controller = tracked_controller(cl, arm, coordinates)
            times, q, v, samples = replay(controller, run, steps)
            K, step = q.shape[0], controller.step_reference
            kernel = _kernels.servo_step
            recorded: list[tuple] = []

            def record(*args, kernel=kernel, recorded=recorded):
                recorded.append(tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args))
                return kernel(*args)

            _kernels.servo_step = record
            try:
                step(q[K // 2], v[K // 2], samples[K // 2])
            finally:
                _kernels.servo_step = kernel
            args = recorded[-1]
            for _ in range(200):
                kernel(*args)
            model, data, frame = arm.model, arm.create_data(), controller._compiled.frame
            qk, vk = q[K // 2], v[K // 2]

            def pinocchio(model=model, data=data, frame=frame, qk=qk, vk=vk):
                pin.computeJointJacobians(model, data, qk)
                pin.updateFramePlacement(model, data, frame).homogeneous  # noqa: B018
                pin.getFrameJacobian(model, data, frame, lwa)
                pin.crba(model, data, qk)
                pin.nonLinearEffects(model, data, qk, vk)

            without = list(args)
            friction = getattr(_kernels, "I_FRICTION", None)
            if friction is not None:  # the configuration is the argument before ws
                cfg_i = np.array(without[-2])
                cfg_i[friction] = 0
                without[-2] = cfg_i
            out[name] = {
                "step": least_batch_mean(times),
                "kernel": _least_of(lambda args=args, kernel=kernel: kernel(*args), steps),
                "kernel without friction": _least_of(
                    lambda args=without, kernel=kernel: kernel(*args), steps
                ),
                "pinocchio": _least_of(pinocchio, steps),
                **_in_loop(controller, run, steps, _kernels, pin),
            }
    print(json.dumps(out))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trees", help="comma-separated source trees")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.steps)
        return
    trees = [os.path.abspath(tree) for tree in args.trees.split(",")]
    best: dict[str, dict[str, dict[str, float]]] = {t: {} for t in trees}
    for r in range(args.rounds):
        for tree in trees[r % len(trees) :] + trees[: r % len(trees)]:
            for arm, parts in run_child(__file__, tree, args.steps).items():
                for part, value in parts.items():
                    kept = best[tree].setdefault(arm, {}).get(part, np.inf)
                    best[tree][arm][part] = min(kept, value)
        print(f"round {r}: load average {os.getloadavg()[0]:.1f}", flush=True)
    print(
        "| arm | tree | step | kernel | kernel without friction | pinocchio | glue "
        "| in loop: step | kernel | pinocchio | glue |"
    )
    print("|---" * 11 + "|")
    for arm in ARMS:
        for tree in trees:
            b = best[tree][arm]
            glue = b["step"] - b["kernel"] - b["pinocchio"]
            loop_glue = b["step in loop"] - b["kernel in loop"] - b["pinocchio in loop"]
            print(
                f"| {arm} | {tree} | {b['step']:.2f} | {b['kernel']:.2f} | "
                f"{b['kernel without friction']:.2f} | {b['pinocchio']:.2f} | {glue:.2f} | "
                f"{b['step in loop']:.2f} | {b['kernel in loop']:.2f} | "
                f"{b['pinocchio in loop']:.2f} | {loop_glue:.2f} |"
            )


if __name__ == "__main__":
    main()
