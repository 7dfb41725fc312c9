"""Capsules fitted to a robot's link geometry, for a skeleton spec (``wbc skeleton URDF``). Offline
code, SI units (m).

Three modules, each importing only those before it: :mod:`wbc.model.fit.capsule` (the minimal-volume
capsule of a point set, :func:`enclosing_capsule`), :mod:`wbc.model.fit.link_points` (the URDF's
shapes as point sets in their bodies' frames) and :mod:`wbc.model.fit.split` (:func:`fit_capsules`:
one capsule per body, tiny bodies merged into their parent, bulky ones split).

A mesh is reduced to its convex-hull vertices first: a capsule is convex, so a capsule that encloses
the hull's vertices encloses the mesh. Non-convex geometry is therefore fitted as its convex hull
(a split may cut the hull of one geometry across, or separate the geometries of a body).
"""

from .capsule import Capsule, enclosed_fraction, enclosing_capsule, hull_volume
from .link_points import geometry_points, shape_points
from .split import CapsuleFit, fit_capsules

__all__ = ["Capsule", "CapsuleFit", "enclosed_fraction", "enclosing_capsule", "fit_capsules", "geometry_points",
           "hull_volume", "shape_points"]
