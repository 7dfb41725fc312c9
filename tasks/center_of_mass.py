"""A spring and damper on the centre of mass: the balance task of a floating base."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc.checks import check_same_robot, nonnegative, positive, string, vector
from wbc.control.priority import EPS
from wbc.model.robot import Robot, check_robot
from wbc.state import State

from .base import Task

_EPS3 = np.full(3, EPS)
_EPS3.flags.writeable = False


class CenterOfMass(Task):
    """tau = J_c^T F, F = K (c_d - c) - D c_dot: the centre of mass c (world, m) pulled to c_d.

    J_c (3, nv) is pinocchio's centre-of-mass Jacobian (``jacobianCenterOfMass`` on the State's
    kinematics, no second pass). On a floating base, J_c M^-1 J_c^T = I / m exactly (m the total
    mass), so the damping D_i = 2 zeta sqrt(K_i m) is critical along every axis; it is capped at
    r m, r = ``State.max_damping_rate`` (what the delayed loop holds). With the base wrench
    distributed to the contacts (:mod:`wbc.control.balance`) this is the centre-of-mass compliance
    of passivity-based balancing (docs/theory.md, "Balance").

    Args:
        robot: the robot.
        target: c_d (3,) m in the world; None: the centre of mass at the neutral posture.
        stiffness: K (N/m), a number or one per axis (x, y, z).
        damping_ratio: zeta, >= 0.
    Potential: 1/2 sum K_i (c_d - c)_i^2.
    """

    def __init__(self, robot: Robot, target=None, stiffness=400.0, damping_ratio: float = 1.0,
                 name: str = "com"):
        self.robot = check_robot(robot)
        self.name = string("name", name)
        self.K = nonnegative("stiffness", stiffness, 3)
        self.damping_ratio = float(nonnegative("damping_ratio", damping_ratio))
        self.mass = positive("the robot's mass", pin.computeTotalMass(robot.model))
        if target is None:
            data = robot.model.createData()
            target = pin.centerOfMass(robot.model, data, robot.full(robot.neutral()), False)
        self.target = vector("target", target, 3).copy()
        self._S = None if not robot.coupled else robot.coupling
        self._J = np.zeros((3, robot.nv))
        self.c, self.c_dot = np.zeros(3), np.zeros(3)  #: the tick's centre of mass (m) and its velocity (m/s)

    def set_target(self, target) -> None:
        """c_d (3,) m, world."""
        self.target[:] = vector("target", target, 3)

    def jacobian(self, state: State) -> tuple[np.ndarray, np.ndarray]:
        """J_c (3, nv) at the state and the projectors' regularisation EPS per row."""
        return self._update(state), _EPS3

    def _update(self, state: State) -> np.ndarray:
        Jm = pin.jacobianCenterOfMass(state.model, state.data, False)  # on the tick's crba kinematics
        J = self._J
        if self._S is None:
            J[:] = Jm
        else:
            np.dot(Jm, self._S, out=J)
        self.c[:] = state.data.com[0]
        np.dot(J, state.v, out=self.c_dot)
        return J

    def compute(self, state: State, out: np.ndarray) -> float:
        """J_c^T F into out (N m); returns the spring potential (J)."""
        if state.robot is not self.robot:
            check_same_robot(self, state)
        J = self._update(state)
        e = self.target - self.c
        m, K = self.mass, self.K
        D = np.minimum(2.0 * self.damping_ratio * np.sqrt(K * m), state.max_damping_rate * m)
        F = K * e - D * self.c_dot
        np.dot(F, J, out=out)
        return 0.5 * float(K @ (e * e))

