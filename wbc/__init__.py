"""wbc: whole-body torque control for multi-arm robots with the skeleton algorithm for
self-collision avoidance (De Santis et al., DLR Justin).

Subpackages: :mod:`wbc.model` (robot, skeleton, spec), :mod:`wbc.state` (the tick's State),
:mod:`wbc.collision` (closest points, pair evaluation, repulsion), :mod:`wbc.control`
(controller, priorities, diagnostics), :mod:`wbc.qp` (problem, constraints, solvers),
:mod:`wbc.sim` (simulator, scenarios, reports), :mod:`wbc.viz` (meshcat).
"""

from . import geometry, robots, tasks
from .collision.externals import External
from .control.controller import Controller, Diagnostics
from .model.robot import Arm, Robot
from .model.skeleton import Pair, Segment, Skeleton, SkeletonError
from .sim import scenarios
from .sim.simulator import Log, Simulator
from .state import State


def __getattr__(name: str):
    if name == "skeleton_from_urdf":  # imported on first use: it pulls in scipy and the fitting code
        from .model.generate import skeleton_from_urdf

        return skeleton_from_urdf
    raise AttributeError(f"module 'wbc' has no attribute {name!r}")


__all__ = ["Arm", "Controller", "Diagnostics", "External", "Log", "Pair", "Robot", "Segment", "Simulator", "Skeleton",
           "SkeletonError", "State", "geometry", "robots", "scenarios", "skeleton_from_urdf", "tasks"]
