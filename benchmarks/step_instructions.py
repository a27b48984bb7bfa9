"""Instructions per warm step of two or more source trees, counted by valgrind (callgrind).

Timings on this shared machine move with the other jobs; instruction counts do not. Per
tree (``PYTHONPATH`` set to it) the replayed closed loop of ``ab_trees.py`` (warm, 2
passes, the ``"moving"`` model unless ``--feedforward`` names another, fast
implementation) is recorded natively, then replayed
under ``valgrind --tool=callgrind`` with instrumentation switched on only after 200
warm-up steps (``callgrind_control -i on``) and costs collected only inside the timed
steps (they run inside ``itertools.starmap``: ``--toggle-collect=*starmap_next``). The
counts per step are exclusive, by object file: CPython (the glue's Python code),
numpy, the compiled kernel (``???``: numba's machine code has no symbols), Pinocchio
and its bindings, libc. Besides instructions (Ir), callgrind's cache model counts L1
instruction and data misses (I1mr, D1mr: a simple model of a 32 kB 8-way L1, no
prefetching; only the comparison means anything). A tree's kernels must be compiled
first. Each replay takes a few minutes (valgrind runs the start-up ~50x slower).

Usage::

    python benchmarks/step_instructions.py /work/wt/old74,. --arm ur5 --steps 200
    python benchmarks/step_instructions.py OLD,. --feedforward accelerating
"""

from __future__ import annotations

import argparse
import collections
import itertools
import os
import pickle
import re
import subprocess
import sys
import tempfile
import time
import warnings

EVENTS = ("Ir", "Dr", "Dw", "I1mr", "D1mr", "D1mw", "ILmr", "DLmr", "DLmw")
SHOWN = ("Ir", "I1mr", "D1mr")


def record(arm_name: str, path: str) -> None:
    """The tree's tracked run and controller settings, pickled (native, in the tree)."""
    warnings.simplefilter("ignore")
    import numpy as np
    from ab_trees import ARMS, tracked_controller

    import cartesian_lq as cl

    run, c = tracked_controller(cl, cl.load_arm(arm_name), ARMS[arm_name])
    data = {
        "task": c.task,
        "dt": c.dt,
        "weights": c.weights,
        "extra": c.coordinates.extra,
        "q": np.ascontiguousarray(run.result.q),
        "v": np.ascontiguousarray(run.result.v),
        "samples": [run.reference.sample(t) for t in run.result.t],
    }
    with open(path, "wb") as file:
        pickle.dump(data, file)


def replay(arm_name: str, path: str, steps: int, marker: str, feedforward: str) -> None:
    """Under valgrind: 200 warm-up steps, wait for instrumentation, ``steps`` counted."""
    warnings.simplefilter("ignore")
    import cartesian_lq as cl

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
    with open(path, "rb") as file:
        d = pickle.load(file)
    controller = cl.CartesianLQController(
        cl.load_arm(arm_name),
        coordinates=d["task"],
        dt=d["dt"],
        weights=d["weights"],
        extra=d["extra"],
        **model,
        **scheme,
    )
    # an unpickled array's dtype equals numpy's float64 but is another object, which older
    # trees' step does not take as a plain input (it then goes through the slower input
    # checks before the kernel, ~5000 more instructions): numpy's own dtype again
    q, v, samples = d["q"].astype(float), d["v"].astype(float), d["samples"]
    K = q.shape[0]
    order = [k % (2 * K - 2) for k in range(200 + steps)]
    calls = [(q[i], v[i], samples[i]) for i in (i if i < K else 2 * K - 2 - i for i in order)]
    step = controller.step_reference
    for args in calls[:200]:
        step(*args)
    open(marker + ".ready", "w").close()
    while not os.path.exists(marker + ".go"):  # busy: valgrind polls while code runs
        pass
    collections.deque(itertools.starmap(step, calls[200:]), maxlen=0)
    sys.stdout.flush()
    os._exit(0)  # the dump at once, without the interpreter's (instrumented) shutdown


def _child(*args: str) -> list[str]:
    """This script's child command line."""
    return [sys.executable, os.path.abspath(__file__), *args]


def count(tree: str, arm: str, steps: int, folder: str, feedforward: str) -> dict[str, list[float]]:
    """Per object file the exclusive costs per step (EVENTS) of ``steps`` replayed steps."""
    env = dict(os.environ, PYTHONPATH=tree, PYTHONHASHSEED="0")
    data, marker = os.path.join(folder, "run.pkl"), os.path.join(folder, "mark")
    out = os.path.join(folder, "callgrind.out")
    subprocess.run(_child("-", "--record", data, "--arm", arm), env=env, check=True)
    command = [
        "valgrind",
        "--tool=callgrind",
        "--trace-children=yes",  # the interpreter re-executes itself
        "--instr-atstart=no",
        "--collect-atstart=no",
        "--toggle-collect=*starmap_next",
        "--cache-sim=yes",
        f"--callgrind-out-file={out}",
        *_child(
            "-",
            "--replay",
            data,
            marker,
            "--arm",
            arm,
            "--steps",
            str(steps),
            "--feedforward",
            feedforward,
        ),
    ]
    with open(out + ".log", "w") as log:
        process = subprocess.Popen(command, env=env, stdout=log, stderr=log)
        while not os.path.exists(marker + ".ready"):
            if process.poll() is not None:
                raise RuntimeError(f"the replay under valgrind failed: see {out}.log")
            time.sleep(1)
        subprocess.run(["callgrind_control", "-i", "on", str(process.pid)], check=True)
        open(marker + ".go", "w").close()
        process.wait()
    return {name: [x / steps for x in costs] for name, costs in _by_object(out).items()}


def _by_object(path: str) -> dict[str, list[int]]:
    """Exclusive costs per object file of a callgrind out file (calls' inclusive lines skipped)."""
    names: dict[str, str] = {}
    current, skip = "?", False
    costs: dict[str, list[int]] = collections.defaultdict(lambda: [0] * len(EVENTS))
    spec = re.compile(r"^(c?)ob=(?:\((\d+)\))?\s*(.*)$")  # cob= also names an id
    with open(path) as file:
        for line in file:
            match = spec.match(line)
            if match:
                called, ident, name = match.groups()
                if ident and name:
                    names[ident] = name
                if not called:
                    current = names.get(ident, name) if ident else name
                continue
            if line.startswith("calls="):
                skip = True
                continue
            if line[:1].isdigit() or line[:1] in "+-*":
                if skip:
                    skip = False
                    continue
                for i, x in enumerate(line.split()[1:]):
                    costs[current][i] += int(x)
    return costs


def _short(name: str) -> str:
    """An object file's short name (``???``: code without symbols, the numba kernels)."""
    base = os.path.basename(name)
    for key in ("libpython", "_multiarray_umath", "libpinocchio", "pywrap", "libc.so", "libm."):
        if key in base:
            return base.split(".cpython")[0]
    return base


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trees", help="comma-separated source trees")
    parser.add_argument("--arm", default="ur5")
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--feedforward", default="moving", help="the replayed reference model")
    parser.add_argument("--record", help=argparse.SUPPRESS)
    parser.add_argument("--replay", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.record:
        record(args.arm, args.record)
        return
    if args.replay:
        replay(args.arm, args.replay[0], args.steps, args.replay[1], args.feedforward)
        return
    trees = [os.path.abspath(tree) for tree in args.trees.split(",")]
    results = {}
    for tree in trees:
        with tempfile.TemporaryDirectory() as folder:
            results[tree] = count(tree, args.arm, args.steps, folder, args.feedforward)
        print(f"{tree}: load average {os.getloadavg()[0]:.1f}", flush=True)
    objects = sorted(
        {name for r in results.values() for name in r},
        key=lambda name: -results[trees[-1]].get(name, [0.0])[0],
    )
    columns = [f"{event} {i}" for i in range(len(trees)) for event in SHOWN]
    print(f"{args.arm}, per step; trees: " + ", ".join(f"{i} {t}" for i, t in enumerate(trees)))
    print("| object | " + " | ".join(columns) + " |")
    print("|---" * (len(columns) + 1) + "|")
    rows = [*objects, "total"]
    for name in rows:
        cells = []
        for tree in trees:
            r = results[tree]
            value = (
                [sum(v[i] for v in r.values()) for i in range(len(EVENTS))]
                if name == "total"
                else r.get(name, [0.0] * len(EVENTS))
            )
            cells += [f"{value[EVENTS.index(e)]:.0f}" for e in SHOWN]
        if name == "total" or any(float(c) >= 100 for c in cells[::3]):
            print(f"| {_short(name) if name != 'total' else 'total'} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    main()
