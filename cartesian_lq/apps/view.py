"""``python -m cartesian_lq.apps.view ARM PNG``: a picture of an arm tracking its default circle.

The application around :mod:`cartesian_lq.view` (the viewer itself, a library package
imported lazily so that the core runs without meshcat): load an arm, run
:func:`~cartesian_lq.apps.track.run_track`, render the end of the run to a PNG.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from ..catalog import load_arm
from ..view import snapshot
from .track import run_track

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m cartesian_lq.apps.view ARM PNG``: a PNG of an arm tracking a circle.

    The arm (catalog name or URDF path) tracks :func:`cartesian_lq.apps.track.run_track`'s
    default circle; the PNG shows it at the end of the run with the reference and the
    traced tip path.

    Args:
        argv: the command-line arguments after the program name (``ARM PNG`` and the
            options ``--help`` lists); None: ``sys.argv[1:]``.

    Returns:
        The exit status, 0.
    """
    parser = argparse.ArgumentParser(  # its description: the docstring before Args:
        prog="python -m cartesian_lq.apps.view",
        description=main.__doc__ and main.__doc__.partition("\n\n    Args:")[0],
    )
    parser.add_argument("arm", help="catalog name or URDF path")
    parser.add_argument("png", type=Path, help="PNG file to write")
    parser.add_argument("--duration", type=float, default=2.0, help="tracked time [s]")
    parser.add_argument("--trajectory", default="circle", help="run_track trajectory")
    parser.add_argument("--extent", type=float, default=None, help="trajectory size [m]")
    parser.add_argument("--size", type=int, nargs=2, default=(1024, 768), metavar=("W", "H"))
    parser.add_argument(
        "--direction",
        type=float,
        nargs=3,
        default=(1.0, 0.9, 0.55),
        metavar=("X", "Y", "Z"),
        help="from the arm towards the camera, scene frame",
    )
    args = parser.parse_args(argv)
    arm = load_arm(args.arm)
    run = run_track(arm, trajectory=args.trajectory, size=args.extent, duration=args.duration)
    path = snapshot(
        arm,
        args.png,
        result=run.result,
        window_size=tuple(args.size),
        direction=tuple(args.direction),
    )
    print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
