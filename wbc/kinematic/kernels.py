"""Compiled small dense products of the velocity mode's tick: the pairs and the tracked frames in
one call after pinocchio's computeJointJacobians, the tasks' normal equations (their asked rates
bounded), the limits' box, the damper's rows and the summed repulsion's priority over the tasks.
pinocchio computes the rigid-body quantities; these only combine them."""

from __future__ import annotations

import numba
import numpy as np

from wbc.collision.kernels import evaluate_pairs
from wbc.collision.layout import NORMAL, SA, SB, SIDE_A, SIDE_B
from wbc.collision.repulsion import witness_velocity
from wbc.state.kernels import frame_kinematics


@numba.njit(cache=True, error_model="numpy")
def pairs_and_frames(X, J, seg_joint, pair_index, local_ends, r_sum, sup_ptr, sup_kc, sup_v, sup_columns, cull,
                     cutoff, ends, points, scalars, jacobians, grad, filled, exact, seg, support, f_joint, frame_R,
                     frame_p, S_k, S_j, S_v, fR, fp, fJ):  # pragma: no cover - compiled
    """Every pair (:func:`wbc.collision.kernels.evaluate_pairs`) and every tracked frame f:
    frame_R[f], frame_p[f] its placement in its joint f_joint[f], fR, fp, fJ its world rotation,
    position and Jacobian (linear over angular, world axes). Returns the closest pair (-1: none)."""
    k = evaluate_pairs(X, J, seg_joint, pair_index, local_ends, r_sum, sup_ptr, sup_kc, sup_v, sup_columns, cull,
                       cutoff, ends, points, scalars, jacobians, grad, filled, exact, seg)
    for f in range(f_joint.shape[0]):
        j = f_joint[f]
        frame_kinematics(X, J, support[j], j, frame_R[f], frame_p[f], S_k, S_j, S_v, fR[f], fp[f], fJ[f])
    return k


@numba.njit(cache=True, error_model="numpy")
def obstacle_rates(scalars, points, pair_index, seg_vel, pairs, out):  # pragma: no cover - compiled
    """out[p] = n^T (w_a - w_b) (m/s) for the pairs p in pairs: the part of the clearance rate that
    the external segments' motion makes (w_a, w_b the velocities of the witness points,
    :func:`wbc.collision.repulsion.witness_velocity`, zero on the robot's own segments); the
    evaluator's arrays as in :func:`wbc.collision.kernels.evaluate_pairs`."""
    sa, sb, normal = scalars[SA], scalars[SB], points[NORMAL]
    wa = np.empty(3)
    wb = np.empty(3)
    for k in range(pairs.shape[0]):
        p = pairs[k]
        witness_velocity(seg_vel, pair_index[SIDE_A, p], sa[p], wa)
        witness_velocity(seg_vel, pair_index[SIDE_B, p], sb[p], wb)
        out[p] = normal[p, 0] * (wa[0] - wb[0]) + normal[p, 1] * (wa[1] - wb[1]) + normal[p, 2] * (wa[2] - wb[2])


@numba.njit(cache=True, error_model="numpy")
def accumulate(H, g, A, e, w, scale, inv_weight, v_max, bound):  # pragma: no cover - compiled
    """H += A^T diag(w') A and g -= A^T (w' r): one task's share of the normal equations of
    min |A v - r|^2_w' (A (m, n), e and w (m,), H (n, n), g (n,)), with w' = w inv_weight and the
    asked rates r = f scale e. With top_r = bound sum_j |A[r, j]| v_max[j] (bound times the fastest
    row r can move with v in the box |v| <= v_max), f = min(1, max_r top_r / max_r |scale e_r|)
    over the rows with top_r > 0:
    one factor for the whole task, so that it keeps the direction it asks for and its largest ask
    is at most its largest reachable rate (bound <= 0: f = 1). Clipping each row on its own turned
    TALOS's right-hand target into a motion that hit the velocity box every sixth tick, where the
    velocity damper's linear prediction failed by 1 mm; the smallest of the rows' ratios would let
    one row the joints cannot move (a zero row of A, a singular direction) stop the whole task.
    Returns the number of rows whose ask is above their own top_r; nothing accumulated: -1 if a
    weighted row of A or e is not finite, -2 if a weight w' is above 1 (+ 1e-9: the caller
    normalises by the largest weight)."""
    m, n = A.shape
    for r in range(m):
        if w[r] == 0.0:
            continue
        if w[r] * inv_weight > 1.0 + 1e-9:
            return -2
        if not np.isfinite(e[r]):
            return -1
        for i in range(n):
            if not np.isfinite(A[r, i]):
                return -1
    clipped = 0
    f = 1.0
    if bound > 0.0:
        top_max = asked_max = 0.0
        for r in range(m):
            if w[r] == 0.0:
                continue
            top = 0.0
            for i in range(n):
                top += abs(A[r, i]) * v_max[i]
            top *= bound
            asked = abs(e[r] * scale)
            clipped += asked > top
            if top > 0.0:  # a row no joint moves is left out: no v serves it
                top_max = max(top_max, top)
                asked_max = max(asked_max, asked)
        if asked_max > top_max:
            f = top_max / asked_max
    for r in range(m):
        if w[r] == 0.0:
            continue
        wr = w[r] * inv_weight
        we = wr * e[r] * scale * f
        for i in range(n):
            a = wr * A[r, i]
            if a == 0.0:
                continue
            g[i] -= A[r, i] * we
            for j in range(n):
                H[i, j] += a * A[r, j]
    return clipped


@numba.njit(cache=True, error_model="numpy")
def box(q, q_index, lower, upper, limited, v_max, gain, dt, lb, ub):  # pragma: no cover - compiled
    """lb, ub (nv,): max(-v_max, gain (lower - q) / dt) <= v <= min(v_max, gain (upper - q) / dt)
    for the coordinates with position limits (lower, upper per velocity coordinate, q[q_index]
    their position), |v| <= v_max for the others; lb <= ub always."""
    for i in range(lb.shape[0]):
        lo, hi = -v_max[i], v_max[i]
        if limited[i]:
            x = q[q_index[i]]
            lo = max(lo, min(hi, gain * (lower[i] - x) / dt))
            hi = min(hi, max(-v_max[i], gain * (upper[i] - x) / dt))
            if lo > hi:
                lo = hi
        lb[i], ub[i] = lo, hi


@numba.njit(cache=True, error_model="numpy")
def damper_rows(clearance, grad, rate, d_i, d_s, xi, G, l, chosen, active):  # pragma: no cover - compiled
    """The velocity-damper rows (:class:`wbc.kinematic.SkeletonDamper`): for the pairs with
    clearance c < d_i[p] (all of them in index order if there are at most rows = G.shape[0], else
    the rows of smallest clearance) G[r] = grad[p], l[r] = -xi (c - d_s[p]) / (d_i[p] - d_s[p]) - rate[p]
    (rate (pairs,): the obstacles' share of c-dot, :func:`obstacle_rates`); the other rows empty
    with l = -1e20; chosen (rows,) the pair of each row (-1: none), active (pairs,)."""
    K = G.shape[0]
    n = 0
    for p in range(clearance.shape[0]):
        active[p] = clearance[p] < d_i[p]
        if active[p]:
            n += 1
    idx = np.empty(n, dtype=np.int64)
    k = 0
    for p in range(clearance.shape[0]):
        if active[p]:
            idx[k] = p
            k += 1
    if n > K:
        idx = idx[np.argsort(clearance[idx], kind="mergesort")[:K]]
        active[:] = False
        for r in range(K):
            active[idx[r]] = True
        n = K
    for r in range(K):
        if r < n:
            p = idx[r]
            chosen[r] = p
            for j in range(grad.shape[1]):
                G[r, j] = grad[p, j]
            l[r] = -xi * (clearance[p] - d_s[p]) / (d_i[p] - d_s[p]) - rate[p]
        else:  # always: the caller's buffers may hold anything in the unused rows
            chosen[r] = -1
            for j in range(grad.shape[1]):
                G[r, j] = 0.0
            l[r] = -1e20
    return n


@numba.njit(cache=True, error_model="numpy")
def prevail(v, v_tasks, v_rep, lb, ub, clearance, grad, rate, active, dt, d_s):  # pragma: no cover - compiled
    """The summed repulsion's priority over the tasks (:class:`wbc.kinematic.SkeletonRepulsion`):
    v (nv,) = clip(v_tasks + v_rep, lb, ub) on entry. Each active pair p has the predicted clearance
    c + dt (grad[p] . v + rate[p]) (m) at the next tick; if one falls below min(d_s, c) (a pair
    already inside d_s must not close), the tasks' velocity is scaled by the largest s in [0, 1]
    that keeps every such prediction linear in s above it, v = clip(s v_tasks + v_rep); if that still
    fails, v = clip(v_rep) (s = 0); if that fails too, v = clip(0) (s = -1: the robot stops, the
    clearances of its own pairs do not change to first order). Returns s (1: v unchanged)."""
    nv = v.shape[0]
    if _holds(v, clearance, grad, rate, active, dt, d_s):
        return 1.0
    s = 1.0
    for p in range(clearance.shape[0]):
        if not active[p]:
            continue
        a, b = clearance[p] + dt * rate[p], 0.0
        for j in range(nv):
            a += dt * grad[p, j] * v_rep[j]
            b += dt * grad[p, j] * v_tasks[j]
        floor = min(d_s, clearance[p])
        if b < 0.0:
            s = min(s, max(0.0, (a - floor) / -b))
    for scale in (s, 0.0):
        for j in range(nv):
            v[j] = min(max(scale * v_tasks[j] + v_rep[j], lb[j]), ub[j])
        if _holds(v, clearance, grad, rate, active, dt, d_s):
            return scale
    for j in range(nv):
        v[j] = min(max(0.0, lb[j]), ub[j])
    return -1.0


@numba.njit(cache=True, error_model="numpy")
def _holds(v, clearance, grad, rate, active, dt, d_s):  # pragma: no cover - compiled
    """Whether every active pair's predicted clearance c + dt (grad . v + rate) stays >= min(d_s, c)."""
    for p in range(clearance.shape[0]):
        if not active[p]:
            continue
        c = clearance[p] + dt * rate[p]
        for j in range(v.shape[0]):
            c += dt * grad[p, j] * v[j]
        if c < min(d_s, clearance[p]):
            return False
    return True


@numba.njit(cache=True, error_model="numpy")
def all_finite(x):  # pragma: no cover - compiled
    """Whether every entry of x (n,) is finite (a compiled loop: numpy's isfinite().all() costs
    about 3 us per call here)."""
    for i in range(x.shape[0]):
        if not np.isfinite(x[i]):
            return False
    return True
