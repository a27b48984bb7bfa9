"""The commands of ``cartesian-lq``, one module each: its parser and its run.

Each command module has ``register(commands)``, which adds the command's parser to the
subcommands of ``cartesian-lq`` with ``handler=run``, and ``run(args)``, which does the
work and returns the exit code. The options several commands share are declared once
in :mod:`~cartesian_lq.apps.commands._options`; what their runs share (printing, progress
bars, the kernels' first compilation, the JSON summary) in
:mod:`~cartesian_lq.apps.commands._run`. A command module imports the library inside
``run``, so that building the parser (and ``--help``) loads none of the numerics.
"""

from . import compare, franka, inspect, paper, robots, ros, sweep, track, tune, warmup

COMMANDS = (robots, inspect, paper, track, compare, sweep, tune, ros, franka, warmup)
"""The command modules, in the order ``cartesian-lq --help`` lists them."""

__all__ = ["COMMANDS"]
