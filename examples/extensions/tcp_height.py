"""A velocity-mode task: a TCP's height towards z* (docs/extending.md)."""

import numpy as np

from wbc.kinematic.tasks import KinematicTask


class TcpHeight(KinematicTask):
    """e = z* - z (m, world z of the frame), de/dt = -J_z v, so A = J_z (1, nv); one row of weight cost."""

    def __init__(self, robot, frame: str, z: float, cost: float = 1.0, gain: float = 0.05):
        self.robot, self.frame, self.z = robot, frame, z
        self.name, self.frames, self.gain = f"height_{frame}", (frame,), gain
        self.weights = np.full(1, cost)
        self._e = np.zeros(1)

    def residual(self, state):
        fs = state.frame(self.frame)
        self._e[0] = self.z - fs.p[2]
        return fs.J[2:3], self._e
