"""Applications on the library: ``cartesian-lq`` and what its commands run.

:mod:`~cartesian_lq.apps.cli` (the ``cartesian-lq`` command: it builds the parser from
:mod:`~cartesian_lq.apps.commands`, one module per command, and dispatches),
:mod:`~cartesian_lq.apps.track` (``cartesian-lq track``: any arm on a standard
trajectory with the defaults of :mod:`cartesian_lq.defaults`) and
:mod:`~cartesian_lq.apps.view` (``python -m cartesian_lq.apps.view``: a picture of an arm
tracking). Applications import the library and the studies; neither imports them.
"""
