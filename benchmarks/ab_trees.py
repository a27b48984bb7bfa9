"""Step time of two or more source trees of cartesian_lq, interleaved: an A/B of commits.

Each round runs one fresh process per tree (``PYTHONPATH`` set to the tree), in turn,
the order rotated per round; each process replays a short closed-loop run of every arm
through a warm controller (2 passes, the ``"moving"`` reference model, the default
before the accelerating one, so that every tree runs the same model; fast
implementation) and times each ``step_reference`` call. The medians pool the rounds; the
per-round medians show how much the machine's load moved them (``--feedforward
accelerating``: the accelerating model in every tree instead); the least mean of 100
consecutive steps (over all rounds) is the figure least moved by other jobs on a loaded
machine. A tree's kernels must be compiled first (its ``__pycache__``, or
``tree=CACHE_DIR`` to point ``NUMBA_CACHE_DIR`` at a cache). ``TREE+servo`` runs the
tree's controller with ``servo_buffers=True`` (the allocation-free step), a column of
its own beside the tree's ordinary step.

Usage::

    git worktree add /tmp/old 74dca25
    python benchmarks/ab_trees.py /tmp/old,. --rounds 4 --steps 3000 [--feedforward accelerating]
    python benchmarks/ab_trees.py /tmp/old,.,.+servo --feedforward accelerating
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import warnings

import numpy as np

ARMS = {"four_link_planar": "planar", "panda": "pose", "ur5": "pose"}


def tracked_controller(cl, arm, coordinates: str, feedforward: str = "moving", **options):
    """A short default track run of ``arm`` and a warm controller with its settings.

    Warm, 2 passes, the ``"moving"`` model (the same model in every tree) unless
    ``feedforward`` (a model's name) says otherwise, the compiled implementation; the
    imports fall back to older trees' names; ``options``: more of the controller's.
    """
    try:
        from cartesian_lq.apps.track import run_track
    except ImportError:  # before the applications package
        from cartesian_lq.tracking import run_track
    try:
        from cartesian_lq.controller import Warm

        scheme: dict[str, object] = {"riccati": Warm(iterations=2)}
    except ImportError:  # before the typed schemes
        scheme = {"riccati": "warm", "iterations": 2}
    try:  # the typed reference model
        from cartesian_lq.controller.models import MODELS

        model: dict[str, object] = {"model": MODELS[feedforward]()}
    except ImportError:  # before it: the model's name
        model = {"feedforward": feedforward}
    run = run_track(arm, coordinates=coordinates, duration=0.3, dt=1e-3)
    c = run.controller
    controller = cl.CartesianLQController(
        arm,
        coordinates=c.task,
        dt=c.dt,
        weights=c.weights,
        extra=c.coordinates.extra,
        **model,
        **scheme,
        **options,
    )
    return run, controller


def replay(controller, run, steps: int, warmup: int = 200):
    """Time ``steps`` ``step_reference`` calls replaying ``run`` back and forth.

    Returns:
        (times [s] after ``warmup`` calls, q, v, the reference samples).
    """
    q, v = np.ascontiguousarray(run.result.q), np.ascontiguousarray(run.result.v)
    samples = [run.reference.sample(t) for t in run.result.t]
    K = q.shape[0]
    step, clock, times = controller.step_reference, time.perf_counter, []
    for k in range(steps + warmup):
        i = k % (2 * K - 2)
        i = i if i < K else 2 * K - 2 - i
        start = clock()
        step(q[i], v[i], samples[i])
        if k >= warmup:
            times.append(clock() - start)
    return times, q, v, samples


def least_batch_mean(times: list[float], batch: int = 100) -> float:
    """The least mean of ``batch`` consecutive times [us]."""
    batches = np.array(times[: len(times) // batch * batch]).reshape(-1, batch)
    return float(batches.mean(axis=1).min()) * 1e6


def run_child(
    script: str, tree: str, steps: int, cache: str | None = None, feedforward: str | None = None
) -> dict:
    """``script --child`` in a fresh process on ``tree``; its last line, parsed.

    ``TREE+servo``: the child's controllers with ``servo_buffers=True``.
    """
    servo = tree.endswith("+servo")
    tree = tree.removesuffix("+servo")
    env = dict(os.environ, PYTHONPATH=tree)
    if cache:
        env["NUMBA_CACHE_DIR"] = cache
    command = [sys.executable, os.path.abspath(script), "-", "--child", "--steps", str(steps)]
    if feedforward is not None:
        command += ["--feedforward", feedforward]
    if servo:
        command.append("--servo-buffers")
    done = subprocess.run(command, env=env, capture_output=True, text=True, cwd=tree)
    if done.returncode:
        raise RuntimeError(done.stderr[-2000:])
    return json.loads(done.stdout.splitlines()[-1])


def child(steps: int, feedforward: str, servo_buffers: bool = False) -> None:
    """Time ``steps`` calls per arm in this process's tree; print {arm: [seconds]}."""
    warnings.simplefilter("ignore")  # an older tree's deprecations
    import cartesian_lq as cl
    from cartesian_lq.controller import servo_threads

    out = {}
    with servo_threads(1):
        for name, coordinates in ARMS.items():
            options = {"servo_buffers": True} if servo_buffers else {}
            run, controller = tracked_controller(
                cl, cl.load_arm(name), coordinates, feedforward, **options
            )
            out[name] = replay(controller, run, steps)[0]
    print(json.dumps(out))


def _absolute(tree: str) -> str:
    """The tree's absolute path, its ``+servo`` kept."""
    path = tree.removesuffix("+servo")
    return os.path.abspath(path) + tree[len(path) :]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trees", help="comma-separated source trees, each TREE or TREE=CACHE")
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--feedforward", default="moving", help="the controllers' model")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--servo-buffers", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.steps, args.feedforward, args.servo_buffers)
        return
    specs = [spec.split("=", 1) for spec in args.trees.split(",")]
    trees = [_absolute(spec[0]) for spec in specs]
    caches = {
        tree: spec[1] if len(spec) > 1 else None for tree, spec in zip(trees, specs, strict=True)
    }
    pooled: dict[str, dict[str, list[float]]] = {t: {} for t in trees}
    rounds: dict[str, dict[str, list[float]]] = {t: {} for t in trees}
    least: dict[str, dict[str, float]] = {t: {} for t in trees}
    for r in range(args.rounds):
        for tree in trees[r % len(trees) :] + trees[: r % len(trees)]:
            measured = run_child(__file__, tree, args.steps, caches[tree], args.feedforward)
            for arm, times in measured.items():
                pooled[tree].setdefault(arm, []).extend(times)
                rounds[tree].setdefault(arm, []).append(float(np.median(times)) * 1e6)
                best = least_batch_mean(times)
                least[tree][arm] = min(least[tree].get(arm, np.inf), best)
        print(f"round {r}: load average {os.getloadavg()[0]:.1f}", flush=True)
    print("| arm | " + " | ".join(trees) + " | ratio last / first |")
    print("|---" * (len(trees) + 2) + "|")
    for arm in ARMS:
        medians = [float(np.median(pooled[t][arm])) * 1e6 for t in trees]
        cells = [
            f"{m:.1f} ({' '.join(f'{x:.1f}' for x in rounds[t][arm])}; least {least[t][arm]:.1f})"
            for m, t in zip(medians, trees, strict=True)
        ]
        print(f"| {arm} | " + " | ".join(cells) + f" | {medians[-1] / medians[0]:.2f} |")


if __name__ == "__main__":
    main()
