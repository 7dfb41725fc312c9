"""wbc: whole-body torque control for multi-arm robots with the skeleton algorithm for
self-collision avoidance (De Santis et al., DLR Justin)."""

from . import geometry, robots, scenarios, tasks
from .controller import Controller, Diagnostics
from .robot import Arm, Robot
from .simulator import Log, Simulator
from .skeleton import Pair, Segment, Skeleton, SkeletonError
from .state import State

__all__ = ["Arm", "Controller", "Diagnostics", "Log", "Pair", "Robot", "Segment", "Simulator", "Skeleton",
           "SkeletonError", "State", "geometry", "robots", "scenarios", "tasks"]
