"""Deprecated alias of :mod:`cartesian_lq.studies.comparison` (goes in the next release)."""

from ._moved import moved

moved(__name__, "cartesian_lq.studies.comparison")
