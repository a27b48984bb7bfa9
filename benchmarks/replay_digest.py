"""SHA-256 of replayed commands per arm and scheme: "the same bits" for a kernel change.

A change that should not touch the numerics (a block moved in the work array, a stage
compiled apart, a glue shortcut) is checked by running this in the tree before and after
it and comparing the printed digests (``diff``). Per arm (the four-link arm, the Panda,
the UR5) a short default track run is recorded once (``run_track``, 0.1 s at 1 kHz);
its states and reference samples (windows for a preview) are replayed through a fresh
controller of each variant below, and the bytes of every command, then the last step's
R and h, are hashed. ``fast`` counts the steps the compiled kernel ran (a digest of
steps the numpy step redid would not test the kernel).

Usage::

    PYTHONPATH=BEFORE python benchmarks/replay_digest.py > before.txt
    PYTHONPATH=AFTER python benchmarks/replay_digest.py > after.txt
    diff before.txt after.txt
"""

from __future__ import annotations

import hashlib
import warnings

import numpy as np

import cartesian_lq as cl
from cartesian_lq._compiled import servo
from cartesian_lq.actuators import Actuators
from cartesian_lq.apps.track import run_track
from cartesian_lq.controller import Moving, Preview, Warm, servo_threads

ARMS = {"four_link_planar": "planar", "panda": "pose", "ur5": "pose"}
DURATION = 0.1  # [s] of the recorded run
HORIZON = 10  # samples of the preview variants

VARIANTS: dict[str, dict[str, object]] = {
    "warm 2 (accelerating)": {},
    "warm 3": {"riccati": Warm(iterations=3)},
    "warm moving": {"model": Moving()},
    "stationary costate": {"riccati": Warm(costate="stationary"), "model": Moving()},
    "zoh": {"discretization": "zoh"},
    "limits all": {"limits": "all"},
    "joint friction": {"friction": True},
    "preview costate": {"riccati": Preview(HORIZON)},
    "preview riccati": {"riccati": Preview(HORIZON, sweep="riccati")},
    "preview riccati + terminal": {
        "riccati": Preview(HORIZON, sweep="riccati", terminal="stationary")
    },
}


def _controller(arm, recorded, options: dict[str, object]):
    """A controller like the recorded run's, with ``options`` changed."""
    base = recorded.controller
    options = dict(options)
    if options.pop("friction", False):  # C_a = 0.5 N m s/rad on every joint
        a = arm.actuators
        options["actuators"] = Actuators(
            a.rotor_inertia, np.full(arm.nv, 0.5), a.gain, a.command_limit
        )
    return cl.CartesianLQController(
        arm,
        coordinates=base.task,
        dt=base.dt,
        weights=base.weights,
        extra=base.coordinates.extra,
        **options,
    )


def digest(arm, recorded, options: dict[str, object]) -> tuple[str, int, int]:
    """(SHA-256 of the replayed commands and the last R, h; fast steps; steps)."""
    controller = _controller(arm, recorded, options)
    result, reference, dt = recorded.result, recorded.reference, recorded.controller.dt
    scheme = options.get("riccati")
    window = scheme.horizon if isinstance(scheme, Preview) else None
    kernel, calls = servo.servo_step, [0]

    def counted(*args):
        status = kernel(*args)
        calls[0] += status == 0
        return status

    sha = hashlib.sha256()
    servo.servo_step = counted
    try:
        for t, q, v in zip(result.t, result.q, result.v, strict=True):
            sample = reference.sample(t) if window is None else reference.window(t, dt, window)
            command = controller.step_reference(np.array(q), np.array(v), sample)
            sha.update(np.ascontiguousarray(command, dtype=np.float64).tobytes())
    finally:
        servo.servo_step = kernel
    state = controller.state
    for array in (state.R, state.h):
        if array is not None:
            sha.update(np.ascontiguousarray(array).tobytes())
    return sha.hexdigest(), calls[0], len(result.t)


def main() -> None:
    warnings.simplefilter("ignore")  # the runs' own warnings are not what is compared
    with servo_threads(1):
        for name, coordinates in ARMS.items():
            arm = cl.load_arm(name)
            recorded = run_track(arm, coordinates=coordinates, duration=DURATION)
            for variant, options in VARIANTS.items():
                sha, fast, steps = digest(arm, recorded, options)
                print(f"{name:18s} {variant:28s} fast {fast:3d}/{steps} {sha}", flush=True)


if __name__ == "__main__":
    main()
