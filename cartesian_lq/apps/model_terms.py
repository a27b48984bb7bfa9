"""``python -m cartesian_lq.apps.model_terms``: each left-out term's share of the error.

Runs :func:`cartesian_lq.studies.model_terms.run_model_terms` on the comparison's
scenarios and on the catalog's default track circles and prints one Markdown table
(``--json FILE`` also writes the numbers; ``--only comparison|track`` runs one set;
``--acceleration-time S`` sets the accelerating variants' acceleration_time, ``inf``
for a constant acceleration).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from ..studies import model_terms


def main(argv: Sequence[str] | None = None) -> int:
    """Run the measurement and print the table.

    Args:
        argv: the command-line arguments after the program name (``--only``,
            ``--json``, ``--acceleration-time``); None: ``sys.argv[1:]``.

    Returns:
        The exit status, 0.
    """
    parser = argparse.ArgumentParser(prog="python -m cartesian_lq.apps.model_terms")
    parser.add_argument("--only", choices=("comparison", "track"), default=None)
    parser.add_argument("--json", type=Path, default=None, help="write the numbers here")
    parser.add_argument(
        "--acceleration-time",
        type=float,
        default=None,
        help="acceleration_time [s] of the accelerating variants (inf: constant; "
        "default the controller's)",
    )
    args = parser.parse_args(argv)
    cases = []
    if args.only in (None, "comparison"):
        cases += model_terms.comparison_cases()
    if args.only in (None, "track"):
        cases += model_terms.track_cases()
    table = model_terms.run_model_terms(
        cases,
        acceleration_time=args.acceleration_time,
        progress=lambda line: print(line, file=sys.stderr, flush=True),
    )
    print(model_terms.format_table(table))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(table, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
