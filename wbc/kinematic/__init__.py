"""Velocity (IK) mode for position- and velocity-controlled robots (the paper's alternative: the
repulsion mapped into joint velocities instead of torques). One tick: :class:`KinematicState`
(pinocchio's placements and joint Jacobians, the skeleton's pairs) -> each task's error and
Jacobian -> the skeleton as a summed repulsive velocity (``mode="sum"``) or as velocity-damper rows
of a ProxQP velocity QP (``mode="qp"``), joint position and velocity limits -> joint velocities."""

from .avoidance import SkeletonDamper, SkeletonRepulsion
from .controller import KinematicController, KinematicDiagnostics
from .limits import VelocityLimits
from .state import KinematicState
from .tasks import FrameTask, PostureTask, RelativeFrameTask

__all__ = ["FrameTask", "KinematicController", "KinematicDiagnostics", "KinematicState", "PostureTask",
           "RelativeFrameTask", "SkeletonDamper", "SkeletonRepulsion", "VelocityLimits"]
