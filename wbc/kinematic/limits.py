"""Joint position and velocity limits of the velocity mode, as box bounds on v (one tick dt):
max(-v_max, gain (q_min - q) / dt) <= v <= min(v_max, gain (q_max - q) / dt) on the joints with
position limits, |v| <= v_max on the others; gain < 1 approaches a limit geometrically instead of
reaching it in one tick. A joint already beyond a limit (numerically) gets a bound that moves it
back (the lower and upper bound both clipped into [-v_max, v_max], never crossing)."""

from __future__ import annotations

import numpy as np

from wbc.checks import positive
from wbc.kinematic.kernels import box
from wbc.model.robot import check_robot

#: stands for an unbounded joint speed (rad/s, m/s) in the box
UNBOUNDED = 1e6


class VelocityLimits:
    """Box bounds (lb, ub) (nv,) on the joint velocities at q for the tick dt (module docstring).

    Args:
        robot: the robot. gain: the share in (0, 1] of the distance to a position limit that one
            tick may cover. velocity_scale: v_max = velocity_scale x the URDF's velocity limits, > 0.
    """

    def __init__(self, robot, gain: float = 0.5, velocity_scale: float = 1.0):
        self.robot = check_robot(robot)
        self.gain = positive("gain", gain)
        if self.gain > 1.0:
            raise ValueError(f"gain must be in (0, 1], got {gain!r}")
        scale = positive("velocity_scale", velocity_scale)
        self.v_max = np.minimum(np.where(np.isfinite(robot.speed_limit), robot.speed_limit * scale, UNBOUNDED),
                                UNBOUNDED)
        self._limited = np.ascontiguousarray(robot.limited)
        self._qi = np.ascontiguousarray(robot.q_index_of_v)
        self._lower = np.where(self._limited, robot.lower_v, 0.0)
        self._upper = np.where(self._limited, robot.upper_v, 0.0)
        self.lb, self.ub = -self.v_max.copy(), self.v_max.copy()

    def bounds(self, q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(lb, ub) at the configuration q (nq,) for one tick dt (s); the arrays are reused."""
        box(np.ascontiguousarray(q, dtype=float), self._qi, self._lower, self._upper, self._limited, self.v_max,
            self.gain, float(dt), self.lb, self.ub)
        return self.lb, self.ub
