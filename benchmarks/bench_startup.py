"""Startup of the command line: ``import cartesian_lq`` and ``cartesian-lq --help``.

Each case runs in a fresh interpreter, ``--rounds`` times, the cases interleaved round by
round so that a burst of load from another process does not fall on one case's whole
measurement; the wall time of the whole process is recorded (what a user waits for).
A separate probe run of each case records which heavy libraries (numba, Pinocchio,
matplotlib, scipy, numpy) the process had imported by its end.

Cases: ``python -c pass`` (the interpreter alone, the floor), ``import cartesian_lq``,
``cartesian-lq --help`` and ``cartesian-lq track --help``.

Usage::

    python benchmarks/bench_startup.py [--rounds 15] [--json benchmarks/results/startup.json]

The JSON holds the median, minimum and maximum of each case [s], the libraries each
imported, and the machine (CPU model, cores, load average, Python) and date.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import machine_basics

HEAVY = ("numba", "pinocchio", "matplotlib", "scipy", "numpy")
"""The libraries whose import the probe records."""

CLI = "from cartesian_lq.apps.cli import main; main({argv!r})"
CASES = {
    "python -c pass": "pass",
    "import cartesian_lq": "import cartesian_lq",
    "cartesian-lq --help": CLI.format(argv=["--help"]),
    "cartesian-lq track --help": CLI.format(argv=["track", "--help"]),
}
"""Each case as the code a fresh interpreter runs (the console script's body for the CLI)."""

PROBE = """
import json, sys
try:
    exec({code!r})
except SystemExit:
    pass
loaded = [name for name in {heavy!r} if name in sys.modules]
with open({out!r}, "w") as file:
    json.dump(loaded, file)
"""


def machine_info() -> dict[str, object]:
    """CPU model, cores, load average, Python, and the date (UTC)."""
    return machine_basics()


def commit() -> str | None:
    """The repository's commit (``-dirty`` with uncommitted changes), or None outside git."""
    folder = Path(__file__).resolve().parent

    def git(*args: str) -> str:
        done = subprocess.run(["git", *args], capture_output=True, text=True, cwd=folder)
        if done.returncode:
            raise OSError(done.stderr)
        return done.stdout.strip()

    try:
        head = git("rev-parse", "HEAD")
        dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    except OSError:
        return None
    return head + ("-dirty" if dirty else "")


def time_once(code: str) -> float:
    """Wall time [s] of a fresh interpreter running ``code``."""
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-c", code],
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return time.perf_counter() - start


def imported(code: str) -> list[str]:
    """The :data:`HEAVY` libraries a fresh interpreter running ``code`` has imported."""
    with tempfile.TemporaryDirectory() as folder:
        out = str(Path(folder) / "loaded.json")
        subprocess.run(
            [sys.executable, "-c", PROBE.format(code=code, heavy=HEAVY, out=out)],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        return json.loads(Path(out).read_text())


def measure(rounds: int) -> dict[str, dict[str, object]]:
    """Each case's times over ``rounds`` interleaved rounds, and what it imported."""
    for code in CASES.values():  # one run each first: the file system's cache warm
        time_once(code)
    times: dict[str, list[float]] = {name: [] for name in CASES}
    for _ in range(rounds):
        for name, code in CASES.items():
            times[name].append(time_once(code))
    return {
        name: {
            "median_s": statistics.median(samples),
            "min_s": min(samples),
            "max_s": max(samples),
            "imported": imported(CASES[name]),
        }
        for name, samples in times.items()
    }


def main(argv: list[str] | None = None) -> int:
    """Measure, print a table, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=15, help="runs per case (default 15)")
    parser.add_argument(
        "--json",
        type=Path,
        default=Path(__file__).resolve().parent / "results" / "startup.json",
        help="where to write the results (default benchmarks/results/startup.json)",
    )
    args = parser.parse_args(argv)
    cases = measure(args.rounds)
    report = {
        "command": " ".join(["python benchmarks/bench_startup.py", *(argv or sys.argv[1:])]),
        "machine": machine_info(),
        "commit": commit(),
        "rounds": args.rounds,
        "cases": cases,
    }
    print(f"{'case':28} {'median [s]':>10} {'min [s]':>8} {'max [s]':>8}  imported")
    for name, case in cases.items():
        print(
            f"{name:28} {case['median_s']:10.3f} {case['min_s']:8.3f} {case['max_s']:8.3f}  "
            + (", ".join(case["imported"]) or "-")  # type: ignore[arg-type]
        )
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
