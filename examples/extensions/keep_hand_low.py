"""A torque task: a one-sided spring that keeps a TCP below a height (docs/extending.md)."""

import numpy as np

import wbc


class KeepHandLow(wbc.tasks.Task):
    """Pulls the frame down when it is above z_max (m, world z): f_z = -k (z - z_max) there,
    tau = J_z^T f_z (eq. 20's mapping), potential U = k (z - z_max)^2 / 2 (J)."""

    def __init__(self, robot: wbc.Robot, frame: str = "left_tcp", z_max: float = 1.3, stiffness: float = 500.0):
        self.robot, self.frame = robot, frame
        self.name, self.frames = f"keep_{frame}_low", (frame,)
        self.z_max, self.stiffness = z_max, stiffness

    def compute(self, state, out):
        fs = state.frame(self.frame)
        excess = max(fs.p[2] - self.z_max, 0.0)
        out[:] = fs.J[2] * (-self.stiffness * excess)
        return 0.5 * self.stiffness * excess**2

    def jacobian(self, state):
        return state.frame(self.frame).J[2:3], np.full(1, 1e-6)
