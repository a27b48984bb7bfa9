"""The Pinocchio part of the compiled step before and after 55e626c, interleaved, per arm.

    python benchmarks/pinocchio_terms.py [--rounds 7]

Before: ``computeJointJacobians``, ``updateFramePlacement(...).homogeneous``,
``getFrameJacobian`` (LOCAL_WORLD_ALIGNED), ``crba``, ``nonLinearEffects`` (each returns
a new array). After: :class:`~cartesian_lq.controller.kinematics.KinematicTerms`
(``computeAllTerms``, which also computes the centre of mass, its Jacobian and the
energies, ``updateFramePlacements`` over every frame, one compiled copy). Per arm (the
Panda, the UR5, the generated 10-, 30- and 50-link chains of ``chain_urdf.py``) at one
random state: the mean time of a block of calls [µs], the two in turn, ``--rounds``
blocks each; medians and their ratio (one run, one process).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))

from chain_urdf import write_chain

import cartesian_lq as cl
from cartesian_lq.controller.kinematics import KinematicTerms


def timed(call, count: int) -> float:
    """Mean time of ``count`` calls [µs]."""
    start = time.perf_counter()
    for _ in range(count):
        call()
    return (time.perf_counter() - start) / count * 1e6


def compare(arm: cl.Arm, rounds: int) -> tuple[float, float]:
    """(before, after) [µs] of one arm: medians of ``rounds`` interleaved blocks."""
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    model, frame = arm.model, arm.frame_id(None)
    data = model.createData()
    rng = np.random.default_rng(0)
    q, v = pin.randomConfiguration(model), rng.normal(0.0, 1.0, model.nv)
    terms = KinematicTerms(model, model.createData(), frame)
    M = np.empty((model.nv, model.nv))

    def before() -> None:
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacement(model, data, frame).homogeneous  # noqa: B018
        pin.getFrameJacobian(model, data, frame, lwa)
        pin.crba(model, data, q)
        pin.nonLinearEffects(model, data, q, v)

    def after() -> None:
        terms.update(q, v, M)

    count = 2000 if model.nv < 20 else 500
    timed(before, count // 10)
    timed(after, count // 10)
    times: dict[str, list[float]] = {"before": [], "after": []}
    for _ in range(rounds):
        times["before"].append(timed(before, count))
        times["after"].append(timed(after, count))
    return float(np.median(times["before"])), float(np.median(times["after"]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        arms = [cl.load_arm("panda"), cl.load_arm("ur5")]
        arms += [cl.load_arm(write_chain(n, folder)) for n in (10, 30, 50)]
        print("| arm | nv | before [µs] | after [µs] | after / before |")
        print("|---|---|---|---|---|")
        for arm in arms:
            old, new = compare(arm, args.rounds)
            print(f"| {arm.name} | {arm.nv} | {old:.2f} | {new:.2f} | {new / old:.2f} |")
    print(f"load average {os.getloadavg()}")


if __name__ == "__main__":
    main()
