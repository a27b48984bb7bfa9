"""Studies built on the library: the paper's experiment, the comparison, its baselines.

:mod:`~cartesian_lq.studies.paper` (section 4 of the paper and its claims),
:mod:`~cartesian_lq.studies.comparison` (the LQ variants against the classical
controllers of :mod:`~cartesian_lq.studies.baselines`) and
:mod:`~cartesian_lq.studies.figures` (their plots). Studies import the library; the
library never imports them. Nothing is imported here, so that ``import
cartesian_lq.studies.paper`` loads only what the paper needs.
"""
