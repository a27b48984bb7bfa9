"""A fresh install's first run: ``cartesian-lq paper`` and the README's quick start.

Each case runs in a fresh interpreter on a new, empty ``NUMBA_CACHE_DIR`` (a throw-away
folder: nothing compiled before, as after ``pip install`` in a new environment or a
container that keeps no cache), then once more on the cache the first run left (the
second run of an install). The interpreter and the installed packages are this one's
(``PYTHONPATH`` as given): the throw-away part is numba's cache, which is what a new
environment lacks; Python's own bytecode cache is warm, which a new environment's is not
(a fraction of a second of the import, not of the compile).

Recorded per case and round: the wall time of the whole process (what the user waits
for), the CPU time of the process and its children, what the run printed on stderr
(the first-run message says which implementation stepped), and, when the run left the
kernels compiling in the background (``cartesian-lq``'s first run does), how long after
the start the cache was complete (the background compile's end: its lock file gone).

Cases:

* ``paper``: ``cartesian-lq paper --out <tmp>`` (figures, claims, the JSON summary);
* ``quick start``: the README's quick-start block, as printed there;
* ``warmup`` (``--warmup``): ``cartesian-lq warmup``, the image-preparation command,
  then ``paper`` on the cache it wrote.

Usage::

    python benchmarks/bench_first_run.py [--rounds 2] [--json benchmarks/results/first_run.json]

Cold compiles are long and noisy on a shared machine: run nothing else meanwhile; the
JSON holds every round, their medians, the machine (CPU model, cores, load) and the date.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_step import machine_info

ROOT = Path(__file__).resolve().parent.parent
CLI = [
    sys.executable,
    "-c",
    "import sys; from cartesian_lq.apps.cli import main; sys.exit(main(sys.argv[1:]))",
]
LOCK_NAME = "cartesian_lq-warmup.lock"
"""The background compile's lock file in the cache folder (cartesian_lq.apps.warmup)."""
BACKGROUND_TIMEOUT_S = 900.0


def quick_start() -> str:
    """The README's quick-start code block (the first ```python block after its heading)."""
    text = (ROOT / "README.md").read_text()
    section = text.split("## Quick start", 1)[1]
    match = re.search(r"```python\n(.*?)```", section, re.S)
    if match is None:
        raise RuntimeError("README.md has no python block under '## Quick start'")
    return match.group(1)


def _cpu_children() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _wait_background(cache: Path, start: float) -> float | None:
    """Seconds from ``start`` until the background compile's lock is gone (None: none ran)."""
    lock = cache / LOCK_NAME
    if not lock.exists():
        return None
    deadline = time.perf_counter() + BACKGROUND_TIMEOUT_S
    while lock.exists() and time.perf_counter() < deadline:
        time.sleep(0.2)
    return time.perf_counter() - start


def run_case(argv: list[str], cache: Path, workdir: Path) -> dict[str, object]:
    """One process on ``cache``: wall and CPU time, exit code, stderr, background compile."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), MPLBACKEND="Agg")
    cpu = _cpu_children()
    start = time.perf_counter()
    done = subprocess.run(argv, env=env, cwd=workdir, capture_output=True, text=True)
    wall = time.perf_counter() - start
    row: dict[str, object] = {
        "wall_s": wall,
        "cpu_s": _cpu_children() - cpu,
        "returncode": done.returncode,
        "stderr": [line for line in done.stderr.splitlines() if line.strip()][-6:],
        "stdout_tail": done.stdout.splitlines()[-1:] if done.stdout else [],
    }
    ready = _wait_background(cache, start)
    row["cache_ready_after_s"] = ready
    if done.returncode != 0:
        print(done.stderr, file=sys.stderr)
    return row


def cases(with_warmup: bool, workdir: Path) -> dict[str, list[list[str]]]:
    """Each case's processes, in order, on one fresh cache."""
    script = workdir / "quick_start.py"
    script.write_text(quick_start())
    paper = [*CLI, "paper", "--out", str(workdir / "paper")]
    table = {
        "paper": [paper, paper],
        "quick start": [[sys.executable, str(script)], [sys.executable, str(script)]],
    }
    if with_warmup:
        table["warmup"] = [[*CLI, "warmup"], paper]
    return table


def summarise(rounds: list[dict[str, object]]) -> dict[str, object]:
    """Medians over the rounds of the first and the second process."""
    out: dict[str, object] = {}
    for label in ("first", "second"):
        rows = [r[label] for r in rounds]  # type: ignore[index]
        out[f"{label}_wall_s_median"] = statistics.median(r["wall_s"] for r in rows)
        out[f"{label}_cpu_s_median"] = statistics.median(r["cpu_s"] for r in rows)
        ready = [r["cache_ready_after_s"] for r in rows if r["cache_ready_after_s"] is not None]
        out[f"{label}_cache_ready_after_s_median"] = statistics.median(ready) if ready else None
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2, help="fresh caches per case")
    parser.add_argument("--warmup", action="store_true", help="also cartesian-lq warmup")
    parser.add_argument("--cases", nargs="*", help="only these cases (default all)")
    parser.add_argument("--json", type=Path, help="write the results here")
    args = parser.parse_args(argv)
    report: dict[str, object] = {
        "command": " ".join(["python benchmarks/bench_first_run.py", *(argv or sys.argv[1:])]),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "machine": machine_info(),
        "pythonpath": os.environ.get("PYTHONPATH"),
        "cases": {},
    }
    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        table = cases(args.warmup, workdir)
        selected = {k: v for k, v in table.items() if not args.cases or k in args.cases}
        results: dict[str, list[dict[str, object]]] = {name: [] for name in selected}
        for round_ in range(args.rounds):  # the cases interleaved round by round
            for name, processes in selected.items():
                cache = Path(tempfile.mkdtemp(prefix="numba-cache-", dir=tmp))
                first = run_case(processes[0], cache, workdir)
                second = run_case(processes[1], cache, workdir)
                results[name].append({"first": first, "second": second})
                print(
                    f"round {round_ + 1} {name:12s} first {first['wall_s']:6.1f} s "
                    f"(cpu {first['cpu_s']:5.1f}, cache ready "
                    f"{first['cache_ready_after_s'] or float('nan'):5.1f} s)  "
                    f"second {second['wall_s']:6.1f} s",
                    flush=True,
                )
                for line in first["stderr"]:  # type: ignore[union-attr]
                    print(f"    | {line}")
        report["cases"] = {
            name: {"rounds": rows, **summarise(rows)} for name, rows in results.items()
        }
    report["machine"]["load_average_after"] = os.getloadavg()  # type: ignore[index]
    if args.json is not None:
        args.json.write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
