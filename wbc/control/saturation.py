"""Torque saturation with safety first (docs/theory.md, "Torque saturation").

When the summed torque exceeds what the drives can deliver, clipping each joint alone would bend
the torque of every task, the avoidance and the limits included. Instead the torque is split into
the protected tasks' part tau_p (gravity, skeleton avoidance, joint limits: ``Task.protected``) and
the rest tau_r = tau - tau_p, and only the rest is scaled:

    tau = tau_p + alpha tau_r,   alpha = the largest value in [0, 1] with |tau| <= limit,

so the lower-priority tasks keep their direction and lose magnitude together. If tau_p alone exceeds
a limit and no alpha in [0, 1] brings it back, that joint is clipped (the diagnostics say so) and
alpha is set by the other joints.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, error_model="numpy")
def saturate(tau, rows, protected, limit, out):  # pragma: no cover - compiled
    """out = tau_p + alpha (tau - tau_p), then clipped to |out| <= limit; tau_p is the sum of the
    rows (tasks, nv) with protected[k]. Returns (alpha, clipped): the scale of the unprotected part
    (1 when nothing exceeds) and whether the protected part alone exceeded a limit (that joint is
    clipped; rounding at the limit is clipped silently)."""
    nv = tau.shape[0]
    alpha = 1.0
    over = False
    for j in range(nv):
        out[j] = tau[j]
        if abs(tau[j]) > limit[j]:
            over = True
    if not over:
        return alpha, False
    tau_p = np.zeros(nv)
    for k in range(rows.shape[0]):
        if protected[k]:
            for j in range(nv):
                tau_p[j] += rows[k, j]
    clipped = False
    for j in range(nv):
        if abs(tau[j]) <= limit[j]:  # within at alpha = 1: no bound on the largest alpha
            continue
        r = tau[j] - tau_p[j]
        if r == 0.0:  # the protected part alone is past the limit
            clipped = True
            continue
        hi = (limit[j] - tau_p[j]) / r if r > 0.0 else (-limit[j] - tau_p[j]) / r
        lo = (-limit[j] - tau_p[j]) / r if r > 0.0 else (limit[j] - tau_p[j]) / r
        if hi < 0.0 or hi < lo:  # no alpha in [0, 1] brings this joint within: it is clipped
            clipped = True
            continue
        alpha = min(alpha, hi)
    for j in range(nv):
        x = tau_p[j] + alpha * (tau[j] - tau_p[j])
        if abs(x) > limit[j] * (1.0 + 1e-12):  # beyond rounding: the protected part forced it
            clipped = True
        out[j] = min(max(x, -limit[j]), limit[j])
    return alpha, clipped
