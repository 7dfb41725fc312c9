"""The public name ``wbc.geometry`` of :mod:`wbc.collision.geometry` (closest points, eq. 1-8)."""

from wbc.collision.geometry import PARALLEL_EPS, POINT_EPS, closest_points

__all__ = ["PARALLEL_EPS", "POINT_EPS", "closest_points"]
