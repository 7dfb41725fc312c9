"""The check that lets both QPs skip their solver: the unconstrained answer meets every row and
bound, so it is the optimum (the strictly convex cost's minimiser is feasible: the KKT conditions
hold with zero multipliers and zero slacks)."""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["feasible"]


@numba.njit(cache=True, error_model="numpy")
def feasible(x, y, G, l, u, lb, ub):  # pragma: no cover - compiled
    """Whether lb[i] <= x[i] <= ub[i] for the first x.shape[0] variables and l <= G[:, :n] y <= u
    with n = y.shape[0] (the slack columns of G, at zero slack, ignored). The torque QP passes
    x = tau0 (nv,) and y = qdd0 (nv,), its rows being over the accelerations; the velocity QP
    passes the least-squares velocity as both. Rows with l = -inf and u = inf are skipped."""
    for i in range(x.shape[0]):
        if x[i] < lb[i] or x[i] > ub[i]:
            return False
    n = y.shape[0]
    for r in range(G.shape[0]):
        if l[r] == -np.inf and u[r] == np.inf:  # an empty row (a pair beyond d_start, a joint far from its limits)
            continue
        s = 0.0
        for j in range(n):
            s += G[r, j] * y[j]
        if s < l[r] or s > u[r]:
            return False
    return True
