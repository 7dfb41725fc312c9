"""wbc: whole-body torque control for multi-arm robots with the skeleton algorithm for
self-collision avoidance (De Santis et al., DLR Justin).

Layers, each importing only from those before it (tests/test_layers.py): the ground
(:mod:`wbc.linalg` small dense algebra, :mod:`wbc.geometry` closest points, :mod:`wbc.checks`
argument checks); :mod:`wbc.model` (robot, skeleton, spec, pinocchio views) and the robot library
:mod:`wbc.robots`; :mod:`wbc.collision` (pair evaluation, repulsion, externals); :mod:`wbc.state`
(the tick's State); :mod:`wbc.qp` (problem, constraints, solvers); :mod:`wbc.control` (torque
controller, priorities, diagnostics) and :mod:`wbc.kinematic` (velocity mode); :mod:`wbc.tasks`;
:mod:`wbc.sim` (simulator, scenarios, reports); :mod:`wbc.viz` (meshcat); the command line.
"""

import sys as _sys

from . import geometry, robots, tasks
from .collision.externals import External
from .control.controller import Controller, Diagnostics
from .model.generate import skeleton_from_urdf
from .model.robot import Arm, Robot
from .model.skeleton import Pair, Segment, Skeleton, SkeletonError
from .sim import scenarios
from .sim.simulator import Log, Simulator
from .state import State

# wbc.scenarios is wbc.sim.scenarios: importable under that name too (from wbc.scenarios import stand_push)
_sys.modules[f"{__name__}.scenarios"] = scenarios

__all__ = ["Arm", "Controller", "Diagnostics", "External", "Log", "Pair", "Robot", "Segment", "Simulator", "Skeleton",
           "SkeletonError", "State", "geometry", "robots", "scenarios", "skeleton_from_urdf", "tasks"]
