"""Cartesian references: where the tool should be, how fast it should move, over time.

A reference is given physically, in the arm's base frame:

* position ``p(t)`` [m], shape (3,),
* linear velocity ``v(t) = dp/dt`` [m/s], shape (3,),
* optionally a rotation ``R(t)``, shape (3, 3), mapping tool coordinates to base
  coordinates, and its angular velocity ``omega(t)`` [rad/s], shape (3,), expressed in
  the base frame, so that ``dR/dt = [omega]_x R``.

A controller later expresses these in its own task coordinates (Euler angles, charts...).
Every reference here returns a velocity that is the exact time derivative of its
position (and an angular velocity consistent with its rotation), so that the velocity
part of a tracking error never fights the position part.

Every position-only reference can be turned into a 6-D pose reference with a fixed
orientation by :meth:`Reference.with_orientation`; :class:`PosePath` attaches a
time-varying orientation to any position path.

The modules, by kind of reference:

* :mod:`~cartesian_lq.references.base`: :class:`Reference` (a subclass implements
  :meth:`Reference.evaluate`), :class:`ReferenceSample`, :class:`ReferenceWindow`;
* :mod:`~cartesian_lq.references.periodic`: :class:`PaperReference`, :class:`Circle`,
  :class:`FigureEight`, :class:`Sinusoid` (each with an optional C2 fade-in,
  ``ramp_time``) and :func:`plane_basis`;
* :mod:`~cartesian_lq.references.point_to_point`: :class:`Line`, :class:`MinimumJerk`,
  :class:`ConstantPose`;
* :mod:`~cartesian_lq.references.interpolated`: :class:`Waypoints`, :class:`PosePath`;
* :mod:`~cartesian_lq.references.function`: :class:`CallableReference`.
"""

from .base import Reference, ReferenceSample, ReferenceWindow
from .function import CallableReference
from .interpolated import PosePath, Waypoints
from .periodic import Circle, FigureEight, PaperReference, Sinusoid, plane_basis
from .point_to_point import ConstantPose, Line, MinimumJerk

__all__ = [
    "CallableReference",
    "Circle",
    "ConstantPose",
    "FigureEight",
    "Line",
    "MinimumJerk",
    "PaperReference",
    "PosePath",
    "Reference",
    "ReferenceSample",
    "ReferenceWindow",
    "Sinusoid",
    "Waypoints",
    "plane_basis",
]
