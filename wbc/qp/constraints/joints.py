"""Joint position and velocity limits as rows of the torque QP (docs/theory.md, "QP mode").

For a velocity coordinate i of a 1-DoF joint with limits [lo, hi] (rad or m) and speed limit
vmax, the acceleration bounds are qdd <= kq2 (hi - q) - kq1 qdot and qdd <= (vmax - qdot) / T_v
(and their mirror images below); coordinates without position limits (continuous joints, bases)
keep the velocity bounds only. Like the pair rows they switch on smoothly: each bound is relaxed
by (1 - w) a_relax_q, with w = smoothstep((q_band - gap) / q_band) for the position bound (gap:
distance to the limit) and w = smoothstep((|qdot| / vmax - 0.7) / 0.3) for the velocity bound. A
dense QP's cost grows with its number of rows, so only the K coordinates nearest their limits
(smallest time to reach them at the current speed, with a floor) get a row. The rows share one
slack sigma.
"""

from __future__ import annotations

import numba
import numpy as np

from wbc.checks import positive
from wbc.collision.repulsion import smoothstep
from wbc.qp.constraints.base import Constraint


@numba.njit(cache=True, error_model="numpy")
def joint_rows(q_config, q_index, v, lower, upper, vmax, kq1, kq2, T_v, q_band, a_relax_q, G, l, u,
               row0, K, sigma_col, chosen):  # pragma: no cover - compiled
    """Rows row0 + 2r (upper: qdd_i - sigma <= hi) and row0 + 2r + 1 (lower: qdd_i + sigma >= lo)
    of G (rows, n) over (qdd, s, sigma), for the K velocity coordinates nearest their limits; sigma
    >= 0 is the joint rows' slack (column sigma_col). q_config (nq,) is the configuration and
    q_index (nv,) the position of each velocity coordinate in it (any index where lower/upper are
    infinite). Writes the coordinates chosen into chosen (K,)."""
    nv = v.shape[0]
    q = np.empty(nv)
    for i in range(nv):
        q[i] = q_config[q_index[i]]
    urgency = np.empty(nv)
    for i in range(nv):
        gap = min(upper[i] - q[i], q[i] - lower[i])
        if not np.isfinite(gap):  # no position limits: how near the speed limit, as a distance
            gap = max(vmax[i] - abs(v[i]), 0.0)
        urgency[i] = gap / max(abs(v[i]), 0.1)
    taken = np.zeros(nv, dtype=np.bool_)
    for r in range(K):  # the K smallest, in order (K is small: a selection, not a sort)
        best = -1
        for i in range(nv):
            if not taken[i] and (best < 0 or urgency[i] < urgency[best]):
                best = i
        taken[best] = True
        chosen[r] = best
    for r in range(K):
        i = chosen[r]
        rv = a_relax_q * (1.0 - smoothstep((abs(v[i]) / vmax[i] - 0.7) / 0.3))
        ru = a_relax_q * (1.0 - smoothstep((q_band - (upper[i] - q[i])) / q_band))
        rl = a_relax_q * (1.0 - smoothstep((q_band - (q[i] - lower[i])) / q_band))
        hi = min(kq2 * (upper[i] - q[i]) - kq1 * v[i] + ru, (vmax[i] - v[i]) / T_v + rv)
        lo = max(-kq2 * (q[i] - lower[i]) - kq1 * v[i] - rl, (-vmax[i] - v[i]) / T_v - rv)
        up = row0 + 2 * r
        dn = up + 1
        G[up, :] = 0.0
        G[dn, :] = 0.0
        G[up, i] = 1.0
        G[dn, i] = 1.0
        G[up, sigma_col] = -1.0
        G[dn, sigma_col] = 1.0
        l[up] = -np.inf
        u[up] = hi
        l[dn] = lo
        u[dn] = np.inf


class JointLimits(Constraint):
    """Two rows (upper, lower) for each of the K velocity coordinates nearest their limits.

    Args:
        robot: the robot.
        K: how many coordinates get rows (at most nv).
        kq1 (1/s), kq2 (1/s^2), T_v (s), q_band (rad), a_relax_q (rad/s^2): see the module docstring.
    """

    name = "joint_limits"

    def __init__(self, robot, K: int = 4, kq1: float = 20.0, kq2: float = 100.0, T_v: float = 0.01,
                 q_band: float = 0.3, a_relax_q: float = 1000.0):
        if isinstance(K, bool) or not isinstance(K, int | np.integer) or K < 0:
            raise ValueError(f"K (joint_rows) must be an integer >= 0, got {K!r}")
        self.robot = robot
        self.K = min(int(K), robot.nv)
        self.rows = 2 * self.K
        self.kq1, self.kq2, self.T_v = positive("kq1", kq1), positive("kq2", kq2), positive("T_v", T_v)
        self.q_band, self.a_relax_q = positive("q_band", q_band), float(a_relax_q)
        self._lower = np.where(robot.limited, robot.lower[robot.q_index_of_v], -np.inf)
        self._upper = np.where(robot.limited, robot.upper[robot.q_index_of_v], np.inf)
        self._vmax = np.where(robot.velocity_limit > 0, robot.velocity_limit, np.inf)
        self.chosen = np.zeros(self.K, dtype=np.int64)  #: last tick: the coordinates with rows

    def fill(self, state, ctx, G, l, u) -> None:
        """The rows of the K coordinates nearest their limits."""
        if self.K == 0:
            return
        joint_rows(*self.bound_arguments(state, ctx, G, l, u))

    def arguments(self, state, ctx, G, l, u) -> tuple:
        """The arguments of :func:`joint_rows`."""
        return (state.q, self.robot.q_index_of_v, state.v, self._lower, self._upper, self._vmax, self.kq1, self.kq2,
                self.T_v, self.q_band, self.a_relax_q, G, l, u, 0, self.K, ctx.joint_slack, self.chosen)
