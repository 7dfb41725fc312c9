"""The task library: each task reads the tick's State and returns its torque and potential."""

from .base import Task
from .cartesian_impedance import CartesianImpedance
from .gravity import GravityCompensation
from .joint_limits import JointLimitAvoidance
from .joint_posture import JointPosture
from .skeleton_avoidance import SkeletonAvoidance

__all__ = ["CartesianImpedance", "GravityCompensation", "JointLimitAvoidance", "JointPosture", "SkeletonAvoidance",
           "Task"]
