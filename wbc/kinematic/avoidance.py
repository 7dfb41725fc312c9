"""The skeleton in the velocity mode, two ways (paper sec. II-C's repulsion, mapped into joint
velocities instead of torques).

- :class:`SkeletonRepulsion` (``mode="sum"``): every pair within d_start asks its clearance to
  grow at h(c) (m/s): "linear", h = speed (d_start - c) / d_start (eq. 16 as a velocity), or
  "hyperbolic", h = speed (d_start - c) / c (speed at c = d_start / 2, unbounded at contact, so
  that it overcomes any finite approach speed of the tasks); the rows G = grad (n^T (J_a - J_b),
  eq. 9) of those pairs give the repulsive joint velocity through a damped pseudo-inverse,
  v_rep = G^T (G G^T + lambda^2 I)^-1 h, summed with the tasks' velocity.
- :class:`SkeletonDamper` (``mode="qp"``): every pair within the influence distance d_i gets the
  velocity-damper row of Faverjon and Tournassoud, c-dot = grad . v >= -xi (c - d_s) / (d_i - d_s),
  which lets the clearance c fall at most at xi (m/s) at d_i and not at all at the security distance
  d_s (c then decays exponentially towards d_s and never crosses it in continuous time).
"""

from __future__ import annotations

import numpy as np

from wbc.checks import check_robot, choice, integer, positive
from wbc.kinematic.kernels import damper_rows


class SkeletonRepulsion:
    """The summed repulsive velocity (module docstring).

    Args:
        robot: the robot. d_start: clearance (m) below which a pair repels, > 0.
        speed: the clearance rate (m/s): at contact ("linear") or at d_start / 2 ("hyperbolic"), > 0.
        shape: "hyperbolic" (default) or "linear".
        damping: lambda of the pseudo-inverse (m/s per rad/s), > 0: bounds v_rep near
            singular configurations of the pairs' rows.
    """

    mode = "sum"
    SHAPES = ("hyperbolic", "linear")

    def __init__(self, robot, d_start: float = 0.10, speed: float = 2.0, shape: str = "hyperbolic",
                 damping: float = 0.05):
        self.robot = check_robot(robot)
        self.d_start = positive("d_start", d_start)
        self.speed = positive("speed", speed)
        self.shape = choice("shape", shape, self.SHAPES)
        self.damping = positive("damping", damping)
        self.active = np.zeros(len(robot.skeleton.pairs), dtype=bool)  #: last tick: pairs within d_start

    def velocity(self, state) -> np.ndarray:
        """v_rep (nv,) at this state (rad/s, m/s); zero when no pair is within d_start."""
        c = state.pairs.clearance
        np.less(c, self.d_start, out=self.active)
        sel = np.flatnonzero(self.active)
        if not len(sel):
            return np.zeros(self.robot.nv)
        G = state.pairs.grad[sel]
        c = c[sel]
        if self.shape == "linear":
            h = self.speed * (self.d_start - c) / self.d_start
        else:  # a clearance at or below 0 (contact, penetration) asks the rate at 1 mm
            h = self.speed * (self.d_start - c) / np.maximum(c, 1e-3)
        return G.T @ np.linalg.solve(G @ G.T + self.damping ** 2 * np.eye(len(sel)), h)


class SkeletonDamper:
    """Velocity-damper rows of the velocity QP (module docstring).

    Args:
        robot: the robot. d_influence: d_i (m), the clearance below which a pair gets its row.
        d_security: d_s (m), 0 <= d_s < d_i. xi: the clearance rate (m/s) allowed at d_i, > 0.
        max_rows: K, the most rows: the K pairs of smallest clearance within d_i (default 24: the
            QP's size follows the pairs that matter; measured on TALOS's 94 pairs, a row per pair
            made ProxQP stop at its iteration cap on half the ticks of experiment 1 and the tick
            6x slower, with the same clearances), or None for a row per pair.
    """

    mode = "qp"

    def __init__(self, robot, d_influence: float = 0.10, d_security: float = 0.02, xi: float = 0.5,
                 max_rows: int | None = 24):
        self.robot = check_robot(robot)
        self.d_influence = positive("d_influence", d_influence)
        d_s = np.asarray(d_security, dtype=float)
        if isinstance(d_security, bool) or d_s.ndim or not np.isfinite(d_s) or not 0.0 <= d_s < self.d_influence:
            raise ValueError(f"d_security must be a number in [0, d_influence = {self.d_influence}) (m), "
                             f"got {d_security!r}")
        self.d_security = float(d_s)
        self.xi = positive("xi", xi)
        P = len(robot.skeleton.pairs)
        self.rows = P if max_rows is None else min(P, integer("max_rows", max_rows, 0))
        self.active = np.zeros(P, dtype=bool)  #: last tick: pairs with a row
        self.chosen = np.full(self.rows, -1, dtype=np.int64)  #: last tick: the pair of each row (-1: none)

    @property
    def d_start(self) -> float:
        """The clearance (m) below which a pair's Jacobians are needed: d_influence."""
        return self.d_influence

    def bound(self, clearance: np.ndarray) -> np.ndarray:
        """-xi (c - d_s) / (d_i - d_s): the least clearance rate (m/s) allowed at clearances c (m)."""
        return -self.xi * (np.asarray(clearance, dtype=float) - self.d_security) / (self.d_influence - self.d_security)

    def fill(self, state, G: np.ndarray, l: np.ndarray) -> int:
        """Rows G (rows, nv) and lower bounds l (rows,) over v at this state: grad . v >= bound(c)
        for the chosen pairs (all within d_i, or the rows of smallest clearance); the other rows
        empty with l = -1e20. Returns the number of rows filled."""
        return int(damper_rows(state.pairs.clearance, state.pairs.grad, self.d_influence, self.d_security, self.xi,
                               G, l, self.chosen, self.active))
