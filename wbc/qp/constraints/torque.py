"""The drives' torque limits as box bounds of the torque QP."""

from __future__ import annotations

import numba
import numpy as np

from wbc.qp.constraints.base import Constraint


@numba.njit(cache=True, error_model="numpy")
def tighten(lb, ub, limit):  # pragma: no cover - compiled
    """lb[i] = max(lb[i], -limit[i]), ub[i] = min(ub[i], limit[i]) for the first limit.shape[0] entries."""
    for i in range(limit.shape[0]):
        lb[i] = max(lb[i], -limit[i])
        ub[i] = min(ub[i], limit[i])


class TorqueBounds(Constraint):
    """|tau_i| <= limit_i (N m) for every joint, hard (box bounds, no rows).

    Args:
        robot: the robot; its effort limits (the URDF's) unless ``limit`` is given.
        limit: (nv,) torque limits (N m), > 0.
    """

    name = "torque_bounds"

    def __init__(self, robot, limit: np.ndarray | None = None):
        lim = np.asarray(robot.effort_limit if limit is None else limit, dtype=float)
        if lim.shape != (robot.nv,) or not np.all(lim > 0):
            raise ValueError(f"limit must be ({robot.nv},) torques > 0 N m, got {limit!r}")
        self.limit = lim

    @property
    def limit(self) -> np.ndarray:
        """The torque limits (nv,) N m; may be set (validated) or changed in place."""
        return self._limit

    @limit.setter
    def limit(self, value) -> None:
        lim = np.array(value, dtype=float)
        if lim.ndim != 1 or not np.all(lim > 0):
            raise ValueError(f"limit must be torques > 0 N m, one per joint, got {value!r}")
        self._limit = lim

    def bounds(self, state, lb: np.ndarray, ub: np.ndarray) -> None:
        """lb[:nv] >= -limit, ub[:nv] <= limit."""
        tighten(lb, ub, self._limit)
