"""The drives' torque limits as box bounds of the torque QP."""

from __future__ import annotations

import numba
import numpy as np

from wbc.checks import read_only
from wbc.qp.constraints.base import Constraint


@numba.njit(cache=True, error_model="numpy")
def tighten(lb, ub, limit):  # pragma: no cover - compiled
    """lb[i] = max(lb[i], -limit[i]), ub[i] = min(ub[i], limit[i]) for the first limit.shape[0] entries."""
    for i in range(limit.shape[0]):
        lb[i] = max(lb[i], -limit[i])
        ub[i] = min(ub[i], limit[i])


class TorqueBounds(Constraint):
    """|tau_i| <= limit_i (N m) for every joint, hard (box bounds, no rows); on a robot with
    unactuated coordinates (a floating base) their tau is 0: no drive acts there.

    Args:
        robot: the robot; its effort limits (the URDF's) unless ``limit`` is given.
        limit: (nv,) torque limits (N m), > 0 (inf: none); the unactuated coordinates' entries are
            replaced by 0.
    """

    name = "torque_bounds"

    def __init__(self, robot, limit: np.ndarray | None = None):
        self._nv = robot.nv
        self._undriven = np.flatnonzero(~robot.actuated_mask)
        self.limit = robot.effort_limit if limit is None else limit

    @property
    def limit(self) -> np.ndarray:
        """The torque limits (nv,) N m (0 on the unactuated coordinates), a read-only view: set the
        attribute (validated) to change them (in place: the view and the compiled assembly see the
        new limits)."""
        return self._view

    @limit.setter
    def limit(self, value) -> None:
        nv = self._nv
        try:
            lim = np.array(value, dtype=float)
        except (TypeError, ValueError):
            lim = None
        if (lim is None or isinstance(value, bool | str) or lim.shape != (nv,) or np.any(np.isnan(lim))
                or not np.all(lim > 0)):
            raise ValueError(f"limit must be ({nv},) torques > 0 N m (inf for none), one per joint, got {value!r}")
        lim[self._undriven] = 0.0
        if hasattr(self, "_limit"):  # in place: the compiled assembly holds the array
            self._limit[:] = lim
            return
        self._limit = lim
        self._view = read_only(lim)

    def bounds(self, state, lb: np.ndarray, ub: np.ndarray) -> None:
        """lb[:nv] >= -limit, ub[:nv] <= limit."""
        tighten(lb, ub, self._limit)
