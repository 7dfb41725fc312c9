"""Constraints of the torque QP: each fills its rows from the State (:class:`Constraint`)."""

from .base import Constraint, QPContext
from .joints import JointLimits
from .pairs import PairBarriers
from .torque import TorqueBounds

__all__ = ["Constraint", "JointLimits", "PairBarriers", "QPContext", "TorqueBounds"]
