"""What one cycle of the Franka torque loop allocates, against franka-sim (the protocol simulator).

    CARTESIAN_LQ_FRANKA_SIM=<venv> python benchmarks/bench_franka.py \
        --json benchmarks/results/franka.json

Starts franka-sim as ``tests/test_franka_sim.py`` does (its own venv, see
``tests/protocol_simulator.py``), connects with pylibfranka (``RealtimeConfig.kIgnore``)
and measures with tracemalloc (``tests/allocation_probe.py``):

* per pylibfranka call the loop makes: the objects it returns and their bytes (results
  held, so that each one's size is counted), and the C heap it takes (glibc's
  ``mallinfo2``: the C++ state a ``RobotState`` wraps is a ``new``, invisible to
  tracemalloc);
* a 1 s circle run by :func:`~cartesian_lq.franka.run_torque_loop` on the robot, with
  marks on entry to ``readOnce``, ``writeOnce`` and around the controller's step
  (proxies that allocate nothing): per stretch, the peak above its start [B] over the
  cycles after the first 8. The loop's own share of every stretch is 0 B
  (``tests/test_franka_loop.py``), so what is measured is pylibfranka's and the
  controller's.

Timing is not measured here (tracemalloc slows every allocation): see
``tests/test_franka_sim.py -s``.
"""

from __future__ import annotations

import argparse
import ctypes
import gc
import json
import os
import sys
import tempfile
import tracemalloc
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from allocation_probe import AllocationProbe
from protocol_simulator import build_models, simulator_python, start_server

from cartesian_lq.franka import (
    FRANKA_CYCLE,
    RunLog,
    connect,
    libfranka_command,
    prepare,
    run_torque_loop,
)

READ, STEP, STEPPED, WRITE = 1, 2, 3, 4
STRETCHES = {
    STEP: "readOnce and the state's attributes (to the step)",
    STEPPED: "the controller's step",
    STEPPED * 10: "shaper and tau_J (step to writeOnce)",
    READ: "writeOnce and the record (to the next readOnce)",
}
WARM_CYCLES = 8
HELD = 200
"""Results held per call measured."""


class _MallInfo2(ctypes.Structure):
    _fields_ = [
        (name, ctypes.c_size_t)
        for name in (
            "arena ordblks smblks hblks hblkhd usmblks fsmblks uordblks fordblks keepcost"
        ).split()
    ]


def _c_heap() -> int:
    """Bytes in use on glibc's heap (``mallinfo2().uordblks``)."""
    libc = ctypes.CDLL(None)
    libc.mallinfo2.restype = _MallInfo2
    return int(libc.mallinfo2().uordblks)


def _objects(value: object) -> int:
    """Objects a result is made of: itself and, for a list or tuple, its items (recursively)."""
    if isinstance(value, list | tuple):
        return 1 + sum(_objects(item) for item in value)
    return 1


def _bytes(value: object) -> int:
    if isinstance(value, list | tuple):
        return sys.getsizeof(value) + sum(_bytes(item) for item in value)
    return sys.getsizeof(value)


def per_call(name: str, call) -> dict[str, Any]:
    """Objects, Python bytes (tracemalloc) and C heap bytes per call, results held.

    Two passes: tracemalloc's own records live on the C heap, so the C heap is read
    in a pass without it. An attribute whose wrapper pybind returns again (the same
    object each call: a reference to the state's member) counts 0 new bytes.
    """
    call()
    held: list[object] = [None] * HELD
    gc.disable()
    heap = _c_heap()
    for k in range(HELD):
        held[k] = call()
    heap = _c_heap() - heap
    held = [None] * HELD
    tracemalloc.start()
    traced = tracemalloc.get_traced_memory()[0]
    for k in range(HELD):
        held[k] = call()
    traced = tracemalloc.get_traced_memory()[0] - traced
    tracemalloc.stop()
    gc.enable()
    sample = held[0]
    return {
        "call": name,
        "objects": _objects(sample),
        "object_bytes": _bytes(sample),
        "traced_bytes": traced / HELD,
        "c_heap_bytes": heap / HELD,
        "returns": type(sample).__name__,
        "same_object_each_call": held[0] is held[1],
    }


class ControlProbe:
    """pylibfranka's active control, marking on entry to readOnce and writeOnce."""

    def __init__(self, control: Any, probe: AllocationProbe) -> None:
        self.control, self.probe = control, probe

    def readOnce(self):
        self.probe.mark(READ)
        return self.control.readOnce()

    def writeOnce(self, command) -> None:
        self.probe.mark(WRITE)
        self.control.writeOnce(command)


class RobotProbe:
    def __init__(self, robot: Any, probe: AllocationProbe) -> None:
        self.robot, self.probe = robot, probe

    def start_torque_control(self) -> ControlProbe:
        return ControlProbe(self.robot.start_torque_control(), self.probe)

    def stop(self) -> None:
        self.robot.stop()


class ControllerProbe:
    """The controller, with marks before and after its step."""

    def __init__(self, controller: Any, probe: AllocationProbe) -> None:
        self.controller, self.probe = controller, probe
        self.dt, self.needs_window = controller.dt, False

    def reset(self) -> None:
        self.controller.reset()

    @property
    def diagnostics(self):
        return self.controller.diagnostics

    def step_reference(self, q, v, reference):
        self.probe.mark(STEP)
        command = self.controller.step_reference(q, v, reference)
        self.probe.mark(STEPPED)
        return command


def loop_stretches(robot: Any, setup: Any) -> dict[str, Any]:
    """Per stretch of a cycle: the peak above its start [B] (median, max) and the growth."""
    steps = len(setup.samples)
    shaper = setup.shaper
    log = RunLog(
        steps + shaper.longest_ramp + 2, 7, 7, setup.controller.coordinates.size, FRANKA_CYCLE
    )
    probe = AllocationProbe(6 * steps)
    controller = ControllerProbe(setup.controller, probe)
    with probe:
        outcome = run_torque_loop(
            RobotProbe(robot, probe), controller, setup.samples, shaper, log, libfranka_command()
        )
    labels, peak, growth = probe.rows()
    if not outcome.ok:
        raise RuntimeError(f"the measured run failed: {outcome}")
    tracking = 4 * int(log.tracking().sum())  # a tracking cycle's stretches: its 4 marks
    labels, peak, growth = labels[:tracking], peak[:tracking], growth[:tracking]
    previous = np.concatenate(([READ], labels[:-1]))
    labels = np.where((labels == WRITE) & (previous == STEPPED), STEPPED * 10, labels)
    steady = np.arange(labels.size) >= 4 * WARM_CYCLES
    table = {}
    for label, name in STRETCHES.items():
        chosen = steady & (labels == label)
        table[name] = {
            "stretches": int(chosen.sum()),
            "peak_median_B": float(np.median(peak[chosen])),
            "peak_max_B": float(np.max(peak[chosen])),
            "kept_B": float(np.sum(growth[chosen])),
        }
    return {"outcome": outcome.reason, "cycles": int(log.tracking().sum()), "stretches": table}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=None, help="write the results here")
    args = parser.parse_args(argv)
    import pylibfranka

    python, _ = simulator_python()
    with tempfile.TemporaryDirectory() as folder_name:
        folder = Path(folder_name)
        models = build_models(python, folder)
        server = start_server(
            python, folder / "fr3.xml", folder / "server.log", "--enforce-motion-limits"
        )
        try:
            server.ready_for_a_client()
            robot = connect("127.0.0.1", realtime="ignore")
            state = robot.read_once()
            setup = prepare(
                folder / "fr3.urdf", np.array(state.q), duration=1.0, torque_scale=100.0,
                rotor_inertia=models["armature"], joint_damping=models["damping"],
            )  # fmt: skip
            control = robot.start_torque_control()
            command = pylibfranka.Torques([0.0] * 7)
            calls = [
                per_call("readOnce() (its tuple, RobotState, Duration)", lambda: control.readOnce())
            ]

            live, _ = control.readOnce()
            for name, call in (
                ("state.q", lambda: live.q),
                ("state.dq", lambda: live.dq),
                ("state.O_T_EE", lambda: live.O_T_EE),
                ("state.time", lambda: live.time),
                ("state.time.to_sec()", lambda: live.time.to_sec()),
                ("state.current_errors", lambda: live.current_errors),
                ("state.control_command_success_rate", lambda: live.control_command_success_rate),
            ):
                calls.append(per_call(name, call))
            control.readOnce()
            command.motion_finished = True
            control.writeOnce(command)
            control = live = None
            stretches = loop_stretches(robot, setup)
            del robot
        finally:
            server.stop()
    results = {
        "what": "allocations of one cycle of cartesian_lq.franka's loop against franka-sim 1.1.7",
        "load_average": os.getloadavg(),
        "python": sys.version.split()[0],
        "pylibfranka": pylibfranka.__version__,
        "per_call": calls,
        "loop": stretches,
    }
    for row in calls:
        print(
            f"{row['call']:58s} {row['objects']:3d} objects {row['object_bytes']:6d} B "
            f"(traced {row['traced_bytes']:7.1f} B, C heap {row['c_heap_bytes']:7.1f} B)"
        )
    cycles = stretches["cycles"]
    print(f"loop: {stretches['outcome']}, {cycles} cycles; per stretch after {WARM_CYCLES}:")
    for name, row in stretches["stretches"].items():
        print(
            f"  {name:52s} peak median {row['peak_median_B']:7.1f} B, "
            f"max {row['peak_max_B']:7.1f} B, kept {row['kept_B']:.0f} B over {row['stretches']}"
        )
    print(f"load average {results['load_average']}")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
