"""Per-step cost of the LQ controller: warm (1, 2, 3 passes), exact, preview (25, 50, 100).

Preview at each horizon twice: the costate sweep (the default: warm passes for R, only
h swept) and the paper's Riccati sweep from R(N) = 0; the Riccati sweep with horizon 50
also from the stationary terminal cost. The warm steps run the library's default
reference model (``accelerating``; the previews ``moving``), and warm 2 once more with the
``moving`` model and once with the accelerating model's next-sample estimate
(``acceleration_estimate="next_sample"``: a window of two samples per step).
``vs_warm`` divides the row's median by the arm's compiled warm step with 2 passes
(same run).

Each arm first tracks its default trajectory with :func:`cartesian_lq.apps.track.run_track` (a short
closed-loop run); the recorded states and reference samples are then replayed through
each controller variant, so that warm passes see a slowly changing Φ, Γ as in a servo
loop. Per variant: a warm-up, then the wall time of each :meth:`step_reference` call
(the public per-step API, reference conversion included), in ``--rounds`` blocks
interleaved with the arm's other variants, so that a burst of load from another
process cannot fall on one variant's whole measurement. Every ratio is measured in
the same run: ``speedup_vs_exact`` divides the arm's ``exact`` median by the row's.

Then, unless ``--no-compile``, the kernels' one-off compile (:func:`compile_times`):
:func:`cartesian_lq.apps.warmup.compile_kernels` in a fresh process on an empty
``NUMBA_CACHE_DIR`` (cold) and in a second process on the cache the first one wrote
(warm); ``--compile-only`` measures only that.

Usage::

    python benchmarks/bench_step.py --json step.json [--quick] [--arms panda chain30]
    python benchmarks/bench_step.py --compile-only --json compile.json

BLAS is pinned to one thread (:func:`cartesian_lq.controller.servo_threads`); the fast
path calls no BLAS anyway, ``exact`` and the numpy implementation do.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from chain_urdf import write_chain
from machine import cpu_model, load_average

import cartesian_lq as cl
from cartesian_lq.apps.settings import (
    default_feedforward,
    limits_from_options,
    model_from_options,
    scheme_from_options,
)
from cartesian_lq.apps.track import run_track
from cartesian_lq.controller import servo_threads

CATALOG_ARMS = {
    "four_link_planar": "planar",
    "panda": "pose",
    "ur5": "pose",
    "macro_mini_spatial": "position",
}
CHAINS = (10, 20, 30, 50)
DT = 1e-3


def machine_info() -> dict[str, object]:
    """CPU, cores, load, BLAS thread pools and library versions."""
    import numba
    import pinocchio
    import scipy
    from threadpoolctl import threadpool_info

    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "load_average": load_average(),
        "blas": [
            {"api": i.get("internal_api"), "threads": i.get("num_threads")}
            for i in threadpool_info()
        ],
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "pinocchio": pinocchio.__version__,
        "numba": numba.__version__,
    }


def load(name: str, folder: str) -> tuple[cl.Arm, str]:
    """An arm by catalog name or ``chain<n>``, and its task coordinates."""
    if name.startswith("chain"):
        return cl.load_arm(write_chain(int(name[5:]), folder)), "position"
    return cl.load_arm(name), CATALOG_ARMS[name]


def trajectory(arm: cl.Arm, coordinates: str, duration: float):
    """A short closed-loop run: the controller settings, the states and the reference."""
    run = run_track(arm, coordinates=coordinates, duration=duration, dt=DT)
    if not run.summary["all_finite"]:
        raise RuntimeError(f"{arm.name}: the trajectory run diverged")
    return run


def controller_for(run, **options) -> cl.CartesianLQController:
    """The run's controller with other options; the flat ones (``riccati="warm"`` +
    keywords, ``feedforward``, ``acceleration_estimate``, ``limit_barrier``) made typed."""
    keywords = ("iterations", "horizon", "preview_terminal", "preview_sweep")
    flat = {k: options.pop(k) for k in keywords if k in options}
    options["riccati"] = scheme_from_options(options.get("riccati", "warm"), **flat)
    feedforward = options.pop("feedforward", None)
    estimate = options.pop("acceleration_estimate", None)
    if feedforward is not None or estimate is not None:
        options["model"] = model_from_options(
            feedforward, options["riccati"], acceleration_estimate=estimate
        )
    # the track run's limits="all" is not carried (its other options are the defaults)
    options["limits"] = limits_from_options(
        options.get("limits", "torque"), options.pop("limit_barrier", None)
    )
    options["model"] = options.get("model")  # None: the scheme's default, derived again
    return run.controller.with_options(**options)


class Variant:
    """One controller variant replaying the recorded run, timed block by block."""

    def __init__(self, controller, states, references, steps: int, warmup: int) -> None:
        self.controller, self.states, self.references = controller, states, references
        self.steps = steps
        self.k = 0
        self.times: list[float] = []
        controller.reset()
        self.run(warmup, record=False)

    def run(self, count: int, record: bool = True) -> None:
        """Time ``count`` more calls (the recorded states there and back: no jump)."""
        q, v = self.states
        K = q.shape[0]
        step, references = self.controller.step_reference, self.references
        clock = time.perf_counter
        times = self.times
        for _ in range(count):
            i = self.k % (2 * K - 2)
            i = i if i < K else 2 * K - 2 - i
            start = clock()
            step(q[i], v[i], references[i])
            elapsed = clock() - start
            self.k += 1
            if record:
                times.append(elapsed)


def driven_states(run, states):
    """The states with the middle joint put next to its upper limit and driven into it.

    Joint nv // 2 from 5 cm (rad or m) inside its upper limit to 1 cm past it, at half its
    speed limit (1 rad/s if it has none): the constrained step meets an active range
    limit in nearly every step (its QP runs), the clipped one ignores it.
    """
    arm = run.arm
    q, v = np.array(states[0]), np.array(states[1])
    joint = arm.nv // 2
    upper = float(arm.upper_limits[joint])
    speed = float(arm.velocity_limits[joint])
    q[:, joint] = upper - np.linspace(0.05, -0.01, q.shape[0])
    v[:, joint] = 0.5 * speed if np.isfinite(speed) else 1.0
    return np.ascontiguousarray(q), np.ascontiguousarray(v)


def bench_arm(
    name: str, folder: str, quick: bool, rounds: int, only_limits: bool = False
) -> list[dict[str, object]]:
    """All variants of one arm, interleaved: ``rounds`` blocks each, in turn.

    A burst of load from another process then falls on a block of every variant
    rather than on the whole measurement of one (the medians pool the blocks).
    """
    arm, coordinates = load(name, folder)
    run = trajectory(arm, coordinates, 0.15 if quick else 0.5)
    result = run.result
    states = (np.ascontiguousarray(result.q), np.ascontiguousarray(result.v))
    samples = [run.reference.sample(t) for t in result.t]
    scale = 0.1 if quick else 1.0
    variants: list[tuple[dict[str, object], Variant]] = []

    def add(mode: str, references, steps: int, replay=states, **options) -> None:
        controller = controller_for(run, riccati=mode, **options)
        row = {
            "arm": name,
            "nv": arm.nv,
            "coordinates": coordinates,
            "mode": mode,
            # "exact" runs scipy's DARE in both implementations
            "implementation": "numpy"
            if mode == "exact"
            else options.get("implementation", "compiled"),
            "passes": options.get("iterations") if mode == "warm" else None,
            "horizon": options.get("horizon"),
            "terminal": controller.settings_record()["preview_terminal"],
            "sweep": controller.settings_record()["preview_sweep"],
            "limits": options.get("limits"),
            "feedforward": controller.model.name,
            "limit_barrier": options.get("limit_barrier"),  # None: the default
            "estimate": options.get("acceleration_estimate"),  # None: the default
            "driven": replay is not states,
        }
        variants.append((row, Variant(controller, replay, references, steps, 50)))

    add("exact", samples, max(20, int(300 * scale)))
    # the limits: the same warm step clipped (the default) and constrained, on the run's
    # own states (no limit active) and on states driven into a range limit
    driven = driven_states(run, states)
    for limits in ("torque", "all"):
        for replay in (states, driven):
            add("warm", samples, max(20, int(3000 * scale)), replay, iterations=2, limits=limits)
    if run.controller.coordinates.extra_size:  # "all" without the range barrier (its cost)
        for replay in (states, driven):
            count = max(20, int(3000 * scale))
            add("warm", samples, count, replay, iterations=2, limits="all", limit_barrier=0.0)

    for passes in () if only_limits else (1, 2, 3):
        add("warm", samples, max(20, int(3000 * scale)), iterations=passes)
    if not only_limits:  # the default model (accelerating) against the moving one
        add("warm", samples, max(20, int(3000 * scale)), iterations=2, feedforward="moving")
        pairs = [run.reference.window(t, DT, 1) for t in result.t]  # this and the next
        count = max(20, int(3000 * scale))
        add("warm", pairs, count, iterations=2, acceleration_estimate="next_sample")
    if not only_limits:
        add("warm", samples, max(20, int(300 * scale)), iterations=2, implementation="numpy")
    for horizon in () if only_limits else (25, 50, 100):
        windows = [run.reference.window(t, DT, horizon) for t in result.t]
        steps = 1000 if horizon < 100 else 500
        count = max(20, int(steps * scale))
        add("preview", windows, count, horizon=horizon, preview_sweep="costate")
        add("preview", windows, count, horizon=horizon, preview_sweep="riccati")
        if horizon == 50:  # the stationary terminal cost (warm passes, then the sweep)
            add(
                "preview",
                windows,
                count,
                horizon=horizon,
                preview_terminal="stationary",
                preview_sweep="riccati",
            )
    for r in range(rounds):
        for _, variant in variants:
            share = variant.steps * (r + 1) // rounds - variant.steps * r // rounds
            variant.run(share)
    rows = []
    for row, variant in variants:
        times = np.array(variant.times)
        row.update(
            steps=times.size,
            rounds=rounds,
            median_us=float(np.median(times) * 1e6),
            p99_us=float(np.percentile(times, 99) * 1e6),
        )
        print(
            f"{name:20s} {row['mode']:8s} {row['implementation']:9s} "
            f"passes={row['passes']!s:4s} horizon={row['horizon']!s:4s} "
            f"sweep={row['sweep']!s:8s} "
            f"median {row['median_us']:9.1f} us  p99 {row['p99_us']:9.1f} us",
            flush=True,
        )
        rows.append(row)
    exact = rows[0]
    warm = next(r for r in rows if r["mode"] == "warm" and r["passes"] == 2)
    for row in rows:
        row["speedup_vs_exact"] = exact["median_us"] / row["median_us"]
        row["vs_warm"] = row["median_us"] / warm["median_us"]
    return rows


COMPILE_SCRIPT = """
import json, time
t0 = time.perf_counter()
import cartesian_lq
from cartesian_lq.apps.warmup import compile_kernels
t1 = time.perf_counter()
report = compile_kernels()
print(json.dumps({
    "import_s": t1 - t0,
    "warm_up_s": report.seconds,
    "compile_s": report.compile_seconds,
    "kernels_compiled": len(report.compiled),
}))
"""


def compile_times() -> dict[str, dict[str, float]]:
    """The kernels' one-off compile, as the commands do it, in two fresh processes.

    Both processes share a new, empty ``NUMBA_CACHE_DIR``: the first compiles every
    kernel (``cold_cache``), the second loads them from the cache (``warm_cache``).
    Each reports its import time, the wall time of
    :func:`cartesian_lq.apps.warmup.compile_kernels`, the part of it spent compiling
    and how many kernels numba compiled.
    """
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        times = {}
        for label in ("cold_cache", "warm_cache"):
            output = subprocess.run(
                [sys.executable, "-c", COMPILE_SCRIPT], env=env, capture_output=True, text=True
            )
            if output.returncode != 0:
                raise RuntimeError(output.stderr)
            times[label] = json.loads(output.stdout.splitlines()[-1])
    return times


def compile_markdown(report: dict) -> str:
    """The compile times as a markdown table, cold cache then warm."""
    lines = [
        "| numba cache | import [s] | warm-up [s] | of which compiling [s] | kernels compiled |",
        "|---|---|---|---|---|",
    ]
    for label, name in (("cold_cache", "cold (fresh)"), ("warm_cache", "warm (second process)")):
        row = report["compile"][label]
        lines.append(
            f"| {name} | {row['import_s']:.1f} | {row['warm_up_s']:.1f} | "
            f"{row['compile_s']:.1f} | {row['kernels_compiled']} |"
        )
    return "\n".join(lines)


def markdown(report: dict) -> str:
    """The rows as a markdown table, one line per arm and variant."""
    lines = [
        "| arm | nv | mode | passes / N | median [us] | p99 [us] | speedup vs exact "
        "| time / warm 2 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in report["rows"]:
        # results stored before the implementations' names say "fast" and "reference"
        compiled = row["implementation"] in ("compiled", "fast")
        mode = row["mode"] if compiled else f"{row['mode']} (numpy)"
        if row.get("sweep"):
            mode += f" {row['sweep']}"
        if row.get("terminal") == "stationary" and row.get("sweep") != "costate":
            mode += " + terminal"  # (the costate sweep always has it)
        if row.get("feedforward", default_feedforward(row["mode"])) != default_feedforward(
            row["mode"]
        ):
            mode += f" {row['feedforward']}"
        if row.get("estimate"):
            mode += f" {row['estimate']}"
        if row.get("limits") is not None:
            mode += f" limits={row['limits']}"
            if row.get("limit_barrier") is not None:
                mode += f" limit_barrier={row['limit_barrier']:g}"
            mode += ", driven into a range limit" if row.get("driven") else ", none active"
        if row["mode"] == "exact":
            mode = "exact (scipy DARE)"
        size = row["passes"] if row["mode"] == "warm" else row["horizon"]
        lines.append(
            f"| {row['arm']} | {row['nv']} | {mode} | {size if size is not None else ''} | "
            f"{row['median_us']:.1f} | {row['p99_us']:.1f} | {row['speedup_vs_exact']:.1f} | "
            + (f"{row['vs_warm']:.2f} |" if "vs_warm" in row else "|")
        )
    return "\n".join(lines)


def preview_markdown(report: dict) -> str:
    """One line per arm: warm 2, both preview sweeps at N = 25, 50, 100, their ratios."""
    lines = [
        "| arm | warm 2 [us] | costate N = 25 / 50 / 100 [us] | costate 100 / warm 2 "
        "| riccati N = 25 / 50 / 100 [us] | riccati 100 / warm 2 | riccati 50 + terminal [us] |",
        "|---|---|---|---|---|---|---|",
    ]
    arms: dict[str, list[dict]] = {}
    for row in report["rows"]:
        arms.setdefault(row["arm"], []).append(row)
    for arm, rows in arms.items():
        warm = next(r for r in rows if r["mode"] == "warm" and r["passes"] == 2)
        costate = {r["horizon"]: r for r in rows if r.get("sweep") == "costate"}
        riccati = {
            r["horizon"]: r for r in rows if r.get("sweep") == "riccati" and r["terminal"] == "zero"
        }
        terminal = next(
            r for r in rows if r.get("sweep") == "riccati" and r["terminal"] == "stationary"
        )

        def times(by_horizon: dict) -> str:
            return " / ".join(f"{by_horizon[n]['median_us']:.0f}" for n in (25, 50, 100))

        lines.append(
            f"| {arm} | {warm['median_us']:.1f} | {times(costate)} | "
            f"{costate[100]['vs_warm']:.2f} | {times(riccati)} | {riccati[100]['vs_warm']:.1f} | "
            f"{terminal['median_us']:.0f} |"
        )
    return "\n".join(lines)


def _row(rows: list[dict], **match: object) -> dict:
    """The first row whose entries equal ``match``'s."""
    return next(r for r in rows if all(r.get(k) == v for k, v in match.items()))


def summary_markdown(report: dict) -> str:
    """One line per arm: the default step and its ratios (the README's "Speed" table).

    The default step is warm, 2 passes, the accelerating model, ``limits="torque"``
    (clipped); each ratio divides a variant's median by it (same run): the moving
    model, the next-sample estimate, the costate and the Riccati preview at N = 100,
    ``limits="all"`` with no limit active and driven into a range limit, exact.
    """
    header = (
        "| arm | warm 2 [us] | moving | next-sample | costate preview 100 | Riccati preview 100 "
        "| limits=all, none active | limits=all, driven | exact |"
    )
    lines = [header, "|---|---|---|---|---|---|---|---|---|"]
    arms: dict[str, list[dict]] = {}
    for row in report["rows"]:
        arms.setdefault(row["arm"], []).append(row)
    for arm, rows in arms.items():
        base = _row(rows, mode="warm", passes=2, limits="torque", driven=False)
        cells = [
            _row(rows, mode="warm", passes=2, feedforward="moving"),
            _row(rows, mode="warm", passes=2, estimate="next_sample"),
            _row(rows, mode="preview", horizon=100, sweep="costate"),
            _row(rows, mode="preview", horizon=100, sweep="riccati"),
            _row(rows, mode="warm", limits="all", driven=False, limit_barrier=None),
            _row(rows, mode="warm", limits="all", driven=True, limit_barrier=None),
            _row(rows, mode="exact"),
        ]
        ratios = " | ".join(f"{r['median_us'] / base['median_us']:.2f}" for r in cells)
        lines.append(f"| {arm} | {base['median_us']:.1f} | {ratios} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="write the numbers to this file")
    parser.add_argument("--quick", action="store_true", help="a tenth of the steps")
    parser.add_argument(
        "--arms",
        nargs="*",
        default=[*CATALOG_ARMS, *(f"chain{n}" for n in CHAINS)],
        help="catalog names and chain<n>",
    )
    parser.add_argument("--rounds", type=int, default=5, help="interleaved blocks per variant")
    parser.add_argument("--no-compile", action="store_true", help="skip the compile timing")
    parser.add_argument(
        "--compile-only", action="store_true", help="only the compile timing (no step timing)"
    )
    parser.add_argument("--table", type=Path, help="print the table of a JSON file and exit")
    parser.add_argument(
        "--preview-table", type=Path, help="print the previews' table of a JSON file and exit"
    )
    parser.add_argument(
        "--summary-table",
        type=Path,
        help="print the default step and its ratios per arm (the README's) and exit",
    )
    parser.add_argument(
        "--only-limits",
        action="store_true",
        help="only exact and the warm step with limits='torque' / 'all' (none active, driven)",
    )
    args = parser.parse_args(argv)
    if args.summary_table:
        print(summary_markdown(json.loads(args.summary_table.read_text())))
        return 0
    if args.preview_table:
        print(preview_markdown(json.loads(args.preview_table.read_text())))
        return 0
    if args.table:
        saved = json.loads(args.table.read_text())
        if saved.get("rows"):
            print(markdown(saved))
        if "compile" in saved:
            print(compile_markdown(saved))
        return 0
    report: dict[str, object] = {"command": " ".join(["python", *sys.argv])}
    with servo_threads(1):
        report["machine"] = machine_info()
        rows = []
        with tempfile.TemporaryDirectory() as folder:
            for name in [] if args.compile_only else args.arms:
                rows.extend(bench_arm(name, folder, args.quick, args.rounds, args.only_limits))
    report["rows"] = rows
    if not args.no_compile:
        report["compile"] = compile_times()
    if args.json:
        args.json.write_text(json.dumps(report, indent=1))
    if rows:
        print(markdown(report))
    if "compile" in report:
        print(compile_markdown(report))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
