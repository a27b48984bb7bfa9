"""Deprecated: moved to :mod:`cartesian_lq.apps.cli` (this alias goes in the next release).

``python -m cartesian_lq.cli`` still runs the command; the console script
``cartesian-lq`` points at :func:`cartesian_lq.apps.cli.main`.
"""

from ._moved import moved

if __name__ == "__main__":
    from .apps.cli import main

    raise SystemExit(main())

moved(__name__, "cartesian_lq.apps.cli")
