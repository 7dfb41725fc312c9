"""wbc: whole-body torque control for multi-arm robots with the skeleton algorithm for
self-collision avoidance (De Santis et al., DLR Justin)."""

from . import geometry, robots
from .robot import Arm, Robot
from .skeleton import Pair, Segment, Skeleton, SkeletonError

__all__ = ["Arm", "Pair", "Robot", "Segment", "Skeleton", "SkeletonError", "geometry", "robots"]
