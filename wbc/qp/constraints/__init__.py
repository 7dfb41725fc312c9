"""Constraints of the torque QP: each fills its rows from the State (:class:`Constraint`)."""

from .base import Constraint, Layout, QPContext, layout, user_constraints
from .joints import JointLimits
from .pairs import PairBarriers
from .torque import TorqueBounds

__all__ = ["Constraint", "JointLimits", "Layout", "PairBarriers", "QPContext", "TorqueBounds", "layout",
           "user_constraints"]
