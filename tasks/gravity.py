"""Gravity compensation: tau = g(q)."""

from __future__ import annotations

import numpy as np

from wbc.checks import check_same_robot, string
from wbc.model.robot import Robot, check_robot
from wbc.state import State

from .base import Task


class GravityCompensation(Task):
    """tau = g(q), the gravity torque of the model (N m), so that the other tasks act on a
    weightless robot. Its potential is zero: it cancels the gravity potential of the robot, so the
    closed loop's storage function holds neither (paper II-D, U(q))."""

    protected = True

    def __init__(self, robot: Robot, name: str = "gravity"):
        self.robot = check_robot(robot)
        self.name = string("name", name)

    def compute(self, state: State, out: np.ndarray) -> float:
        """g(q) into out; potential 0 (J)."""
        if state.robot is not self.robot:
            check_same_robot(self, state)
        np.copyto(out, state.g)
        return 0.0
