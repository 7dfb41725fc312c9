"""The task library: each task reads the tick's State and returns its torque and potential."""

from .base import Task
from .cartesian_impedance import CartesianImpedance
from .center_of_mass import CenterOfMass
from .contact import Contact
from .gravity import GravityCompensation
from .joint_limits import JointLimitAvoidance
from .joint_posture import JointPosture
from .skeleton_avoidance import SkeletonAvoidance

__all__ = ["CartesianImpedance", "CenterOfMass", "Contact", "GravityCompensation", "JointLimitAvoidance",
           "JointPosture", "SkeletonAvoidance", "Task"]
