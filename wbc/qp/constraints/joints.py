"""Joint position and velocity limits as rows of the torque QP (docs/theory.md, "QP mode").

For a velocity coordinate i of a 1-DoF joint with limits [lo, hi] (rad or m) and speed limit
vmax, the acceleration bounds are qdd <= kq2 (hi - q) - kq1 qdot and qdd <= (vmax - qdot) / T_v
(and their mirror images below); coordinates without position limits (continuous joints, bases)
keep the velocity bounds only. Like the pair rows they switch on smoothly: each bound is relaxed
by (1 - w) a_relax_q, with w = smoothstep((q_band - gap) / q_band) for the position bound (gap:
distance to the limit) and w = smoothstep((|qdot| / vmax - 0.7) / 0.3) for the velocity bound. Every
coordinate with a limit has its two rows; those far from both limits (the bounds fully relaxed)
are inactive that tick. ``K`` may cap the rows at the K coordinates nearest their limits (smallest
time to reach them at the current speed, with a floor). The rows share one slack sigma, the
constraint's own.
"""

from __future__ import annotations

import numba
import numpy as np

from wbc.checks import integer, positive
from wbc.collision.repulsion import smoothstep
from wbc.qp.constraints.base import Constraint


@numba.njit(cache=True, error_model="numpy")
def joint_rows(q_config, q_index, v, lower, upper, vmax, kq1, kq2, T_v, q_band, a_relax_q, G, l, u,
               row0, K, sigma_col, candidates, chosen, urgency, taken):  # pragma: no cover - compiled
    """Rows row0 + 2r (upper: qdd_i - sigma <= hi) and row0 + 2r + 1 (lower: qdd_i + sigma >= lo)
    of G (rows, n) over (qdd, s, sigma) for K of the candidate coordinates (those with a position
    or speed limit): all of them when K is their number, else the K nearest their limits; sigma
    >= 0 is the joint rows' slack (column sigma_col). A coordinate at least q_band from both
    position limits and below 0.7 of its speed limit has both bounds fully relaxed: its rows are
    inactive (l = -inf, u = inf), as a pair's beyond d_start. q_config (nq,) is the configuration
    and q_index (nv,) the position of each velocity coordinate in it (any index where lower/upper
    are infinite). Writes the coordinates given rows into chosen (K,); urgency (candidates,) and
    taken (candidates,) bool are scratch."""
    nc = candidates.shape[0]
    if K < nc:
        for c in range(nc):
            i = candidates[c]
            q = q_config[q_index[i]]
            gap = min(upper[i] - q, q - lower[i])
            if not np.isfinite(gap):  # no position limits: how near the speed limit, as a distance
                gap = max(vmax[i] - abs(v[i]), 0.0)
            urgency[c] = gap / max(abs(v[i]), 0.1)
        taken[:] = False
        for r in range(K):  # the K smallest, in order (K is small: a selection, not a sort)
            best = -1
            for c in range(nc):
                if not taken[c] and (best < 0 or urgency[c] < urgency[best]):
                    best = c
            taken[best] = True
            chosen[r] = candidates[best]
    else:
        for r in range(K):
            chosen[r] = candidates[r]
    for r in range(K):
        i = chosen[r]
        q = q_config[q_index[i]]
        wv = smoothstep((abs(v[i]) / vmax[i] - 0.7) / 0.3)
        wu = smoothstep((q_band - (upper[i] - q)) / q_band)
        wl = smoothstep((q_band - (q - lower[i])) / q_band)
        up = row0 + 2 * r
        dn = up + 1
        G[up, :] = 0.0
        G[dn, :] = 0.0
        G[up, i] = 1.0
        G[dn, i] = 1.0
        G[up, sigma_col] = -1.0
        G[dn, sigma_col] = 1.0
        l[up] = -np.inf
        u[dn] = np.inf
        if wv == 0.0 and wu == 0.0 and wl == 0.0:
            u[up] = np.inf
            l[dn] = -np.inf
            continue
        rv = a_relax_q * (1.0 - wv)
        u[up] = min(kq2 * (upper[i] - q) - kq1 * v[i] + a_relax_q * (1.0 - wu), (vmax[i] - v[i]) / T_v + rv)
        l[dn] = max(-kq2 * (q - lower[i]) - kq1 * v[i] - a_relax_q * (1.0 - wl), (-vmax[i] - v[i]) / T_v - rv)


class JointLimits(Constraint):
    """Two rows (upper, lower) for each coordinate with a position or speed limit.

    Args:
        robot: the robot.
        K: None (every such coordinate) or how many of them get rows, the nearest their limits.
        kq1 (1/s), kq2 (1/s^2), T_v (s), q_band (rad), a_relax_q (rad/s^2): see the module docstring.
    """

    name = "joint_limits"
    slacks = 1

    def __init__(self, robot, K: int | None = None, kq1: float = 20.0, kq2: float = 100.0, T_v: float = 0.01,
                 q_band: float = 0.3, a_relax_q: float = 1000.0):
        K = None if K is None else integer("K (QPSettings.joint_rows)", K, 0)
        self.robot = robot
        self._lower, self._upper, self._vmax = robot.lower_v, robot.upper_v, robot.speed_limit
        self._candidates = np.flatnonzero(robot.limited | np.isfinite(self._vmax)).astype(np.int64)
        nc = self._candidates.size
        self.K = nc if K is None else min(int(K), nc)
        self.rows = 2 * self.K
        self.kq1, self.kq2, self.T_v = positive("kq1", kq1), positive("kq2", kq2), positive("T_v", T_v)
        self.q_band, self.a_relax_q = positive("q_band", q_band), positive("a_relax_q", a_relax_q)
        self.chosen = np.zeros(self.K, dtype=np.int64)  #: last tick: the coordinates with rows
        self._urgency, self._taken = np.zeros(nc), np.zeros(nc, dtype=np.bool_)  # joint_rows' scratch

    def fill(self, state, ctx, G, l, u) -> None:
        """The rows of the coordinates with limits."""
        if self.K == 0:
            return
        joint_rows(*self.bound_arguments(state, ctx, G, l, u))

    def arguments(self, state, ctx, G, l, u) -> tuple:
        """The arguments of :func:`joint_rows`."""
        return (state.q, self.robot.q_index_of_v, state.v, self._lower, self._upper, self._vmax, self.kq1, self.kq2,
                self.T_v, self.q_band, self.a_relax_q, G, l, u, 0, self.K, ctx.slack, self._candidates,
                self.chosen, self._urgency, self._taken)
