"""Run a study command and keep its JSON with the run's metadata in ``benchmarks/results/``.

The commands of the library (``cartesian-lq paper --json``, ``cartesian-lq compare
--json``, ...) write their numbers without saying where and when they ran. This script
runs one recipe (one or several such commands), reads what each wrote, and stores it
unchanged under ``runs`` beside the metadata the results pages show: the command, the
machine (CPU model, cores, load average, library versions), the date and the commit.

Usage::

    python benchmarks/results_record.py paper        # the paper's experiment and variants
    python benchmarks/results_record.py --list       # every recipe and its commands
    python benchmarks/results_pages.py               # then regenerate the pages
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

from machine import cpu_model, load_average

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"

CLI = ["cartesian-lq"]
"""How a recipe names the command line; run as ``python -m cartesian_lq.apps.cli``."""

PAPER_VARIANTS: list[list[str]] = [
    [],
    ["--feedforward", "moving"],
    ["--riccati", "exact"],
    ["--riccati", "exact", "--feedforward", "moving"],
    ["--riccati", "preview", "--horizon", "100"],
    ["--riccati", "preview", "--horizon", "100", "--feedforward", "moving"],
    ["--costate", "stationary"],
    ["--iterations", "1"],
    ["--iterations", "3"],
    ["--dt", "0.0005"],
    ["--dt", "0.002"],
    ["--dt", "0.005"],
    ["--dt", "0.002", "--feedforward", "moving"],
]
"""The options of each variant of the paper's experiment (the first: as printed)."""

CATALOG_ARMS = ("four_link_planar", "macro_mini_spatial", "panda", "ur3", "ur5", "ur10", "kinova")
"""The catalog's arms, in the order of ``cartesian-lq robots``."""

RECIPES: dict[str, list[list[str]]] = {
    "paper": [[*CLI, "paper", *options, "--quiet"] for options in PAPER_VARIANTS],
    "comparison": [[*CLI, "compare", "--no-limits", "--quiet"]],
    "limit_study": [["python", "-m", "cartesian_lq.studies.limit_study"]],
    "menagerie": [["python", "-m", "cartesian_lq.apps.example_robot_data"]],
    "model_terms": [
        ["python", "-m", "cartesian_lq.apps.model_terms", "--acceleration-time", "inf"]
    ],
    "track": [
        [*CLI, "track", name, "--duration", "2", *options, "--quiet"]
        for options in ([], ["--feedforward", "moving"])
        for name in CATALOG_ARMS
    ],
}
"""Each recipe's commands; each is run with ``--json FILE`` (and ``--out DIR`` for the CLI)."""


def machine_info() -> dict[str, object]:
    """CPU model, cores, load average and the versions of the numerical libraries."""
    import numba
    import numpy
    import pinocchio
    import scipy

    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "load_average": load_average(),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "pinocchio": pinocchio.__version__,
        "numba": numba.__version__,
    }


def _commit() -> str | None:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True
        )
    except (OSError, subprocess.CalledProcessError):
        return None
    return out.stdout.strip() or None


def _argv(command: list[str], json_path: Path, out: Path) -> list[str]:
    """The command as run: the CLI through this interpreter, with its output options."""
    if command[: len(CLI)] == CLI:
        options = ["--json", str(json_path), "--out", str(out)]
        return [sys.executable, "-m", "cartesian_lq.apps.cli", *command[len(CLI) :], *options]
    assert command[0] == "python", command
    return [sys.executable, *command[1:], "--json", str(json_path)]


def record(name: str) -> Path:
    """Run recipe ``name`` and write ``benchmarks/results/<name>.json``."""
    commands = RECIPES[name]
    started = datetime.datetime.now(datetime.timezone.utc)
    runs = []
    with tempfile.TemporaryDirectory() as folder:
        for index, command in enumerate(commands):
            json_path = Path(folder) / f"{index}.json"
            argv = _argv(command, json_path, Path(folder) / f"out{index}")
            print(" ".join(command), flush=True)
            completed = subprocess.run(argv, cwd=ROOT, check=False)
            if completed.returncode not in (0, 3) or not json_path.exists():
                raise SystemExit(f"{' '.join(command)} failed (exit {completed.returncode})")
            runs.append({"command": " ".join(command), "result": json.loads(json_path.read_text())})
    record = {
        "command": f"python benchmarks/results_record.py {name}",
        "commands": [" ".join(command) for command in commands],
        "machine": machine_info(),
        "date": started.strftime("%Y-%m-%d"),
        "commit": _commit(),
        "runs": runs,
    }
    target = RESULTS / f"{name}.json"
    target.write_text(json.dumps(record, indent=1) + "\n")
    return target


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recipes", nargs="*", metavar="RECIPE", help=f"of {sorted(RECIPES)}")
    parser.add_argument("--list", action="store_true", help="print every recipe's commands")
    args = parser.parse_args(argv)
    if args.list or not args.recipes:
        for name, commands in RECIPES.items():
            print(f"{name}:")
            for command in commands:
                print(f"    {' '.join(command)}")
        return 0
    unknown = sorted(set(args.recipes) - set(RECIPES))
    if unknown:
        parser.error(f"unknown recipe {', '.join(unknown)}: choose from {', '.join(RECIPES)}")
    for name in args.recipes:
        print(f"wrote {record(name).relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
