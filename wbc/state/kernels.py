"""Compiled small dense products of the State's tick: the coupling reduction S^T M S, the Cholesky
factor of M, frame placements and Jacobians from pinocchio's joint placements and Jacobians, and
the M^-1 products tasks need. Rigid-body quantities themselves come from pinocchio
(:mod:`wbc.state.state`); these kernels only combine them. The coupling S is given as triplets
(model column k, robot column j, S[k, j]); see :class:`wbc.Robot`.
"""

from __future__ import annotations

import numba
import numpy as np

from wbc.collision.kernels import closest_all, closest_pair, pair_jacobians, point_jacobian, segment_endpoints


@numba.njit(cache=True, error_model="numpy")
def prepare(q, v, q_state, v_state, Sq_k, Sq_j, Sq_v, offset, S_k, S_j, S_v, q_model,
            v_model):  # pragma: no cover - compiled
    """Check q, v (shapes and finiteness) and copy them into q_state, v_state; q_model = S_q q +
    offset, v_model = S v. Returns 0, or -1 for a wrong shape, -2 for a non-finite q, -3 for a
    non-finite v (nothing written)."""
    if q.shape[0] != q_state.shape[0] or v.shape[0] != v_state.shape[0]:
        return -1
    for i in range(q.shape[0]):
        if not np.isfinite(q[i]):
            return -2
    for i in range(v.shape[0]):
        if not np.isfinite(v[i]):
            return -3
    for i in range(q.shape[0]):
        q_state[i] = q[i]
    for i in range(v.shape[0]):
        v_state[i] = v[i]
    for i in range(q_model.shape[0]):
        q_model[i] = offset[i]
    for e in range(Sq_k.shape[0]):
        q_model[Sq_k[e]] += Sq_v[e] * q[Sq_j[e]]
    v_model[:] = 0.0
    for e in range(S_k.shape[0]):
        v_model[S_k[e]] += S_v[e] * v[S_j[e]]
    return 0


@numba.njit(cache=True, error_model="numpy")
def reduce_vector(xm, S_k, S_j, S_v, out):  # pragma: no cover - compiled
    """out (nv,) = S^T xm for a model generalised force xm (model.nv,)."""
    out[:] = 0.0
    for e in range(S_k.shape[0]):
        out[S_j[e]] += S_v[e] * xm[S_k[e]]


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def reduce_and_factor(Mm, gm, S_k, S_j, S_v, v, M, g, L, Ld):  # pragma: no cover - compiled
    """M = S^T Mm S, g = S^T gm, L with M = L L^T and Ld = 1 / diag(L); returns the kinetic energy
    1/2 v^T M v (J). A pivot below 1e-300 (a massless chain) is replaced by 1e-150, so L stays finite."""
    nv = M.shape[0]
    ne = S_k.shape[0]
    M[:] = 0.0
    g[:] = 0.0
    for e in range(ne):
        g[S_j[e]] += S_v[e] * gm[S_k[e]]
    for e in range(ne):
        a = S_j[e]
        ka = S_k[e]
        for f in range(ne):
            M[a, S_j[f]] += S_v[e] * S_v[f] * Mm[ka, S_k[f]]
    for i in range(nv):  # exactly symmetric: the sums above run in another order below the diagonal
        for j in range(i + 1, nv):
            M[j, i] = M[i, j]
    for j in range(nv):
        s = M[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        L[j, j] = np.sqrt(s) if s > 1e-300 else 1e-150
        Ld[j] = 1.0 / L[j, j]
        for i in range(j + 1, nv):
            s = M[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s * Ld[j]
    T = 0.0
    for i in range(nv):
        for j in range(nv):
            T += v[i] * M[i, j] * v[j]
    return 0.5 * T


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def frame_kinematics(X, J, support_row, joint, Rf, pf, S_k, S_j, S_v, R_out, p_out, J_out):  # pragma: no cover
    """World placement (R_out, p_out) of a frame rigid on `joint` with placement (Rf, pf) in it,
    and its 6 x nv Jacobian J_out: linear velocity of the frame origin on top, angular velocity
    below, both in world axes (pinocchio's LOCAL_WORLD_ALIGNED), in independent coordinates."""
    for r in range(3):
        p_out[r] = X[joint, 9 + r] + X[joint, r] * pf[0] + X[joint, 3 + r] * pf[1] + X[joint, 6 + r] * pf[2]
        for c in range(3):
            R_out[r, c] = X[joint, r] * Rf[0, c] + X[joint, 3 + r] * Rf[1, c] + X[joint, 6 + r] * Rf[2, c]
    point_jacobian(J, support_row, p_out, S_k, S_j, S_v, J_out[:3])
    J_out[3:] = 0.0
    for e in range(S_k.shape[0]):
        k = S_k[e]
        if support_row[k]:
            for r in range(3):
                J_out[3 + r, S_j[e]] += S_v[e] * J[3 + r, k]


@numba.njit(cache=True, error_model="numpy")
def tick(X, J, Mm, gm, v, S_k, S_j, S_v, ML, gLd, support, seg_joint, pair_index, local_ends, r_sum, sup_ptr,
         sup_kc, sup_v, sup_columns, cutoff, ends,
         points, scalars, jacobians, grad, filled, f_joint, frame_R, frame_p, fJ):  # pragma: no cover - compiled
    """After pinocchio's crba and gravity: ML = (M, L), gLd = (g, 1/diag(L))
    (:func:`reduce_and_factor`), every pair (eq. 1-9, the stages of
    :func:`wbc.collision.kernels.evaluate_pairs`) and the tracked frames: frame_R = (placement in
    the joint, world rotation), frame_p likewise, fJ their Jacobians. Returns (index of the closest
    pair or -1, kinetic energy J)."""
    T = reduce_and_factor(Mm, gm, S_k, S_j, S_v, v, ML[0], gLd[0], ML[1], gLd[1])
    # the pair arrays grouped by shape, as in wbc.collision.kernels.evaluate_pairs
    clearance, normal = scalars[3], points[2]
    segment_endpoints(X, seg_joint, local_ends[0], local_ends[1], ends[0], ends[1])
    closest_all(ends[0], ends[1], pair_index[0], pair_index[1], r_sum, points[0], points[1], scalars[0], scalars[1],
                scalars[2], clearance, normal)
    pair_jacobians(J, sup_ptr, sup_kc, sup_v, sup_columns, seg_joint, pair_index[0], pair_index[1], points[0],
                   points[1], normal, clearance, cutoff, jacobians[0], jacobians[1], grad, filled)
    for f in range(f_joint.shape[0]):
        j = f_joint[f]
        frame_kinematics(X, J, support[j], j, frame_R[0, f], frame_p[0, f], S_k, S_j, S_v, frame_R[1, f],
                         frame_p[1, f], fJ[f])
    return closest_pair(clearance), T


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def inverse_quadratic(L, Ld, x, y):  # pragma: no cover - compiled
    """x^T M^-1 x = |L^-1 x|^2 for M = L L^T, Ld = 1 / diag(L); y (n,) is scratch (L^-1 x on return)."""
    n = x.shape[0]
    out = 0.0
    for i in range(n):
        s = x[i]
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s * Ld[i]
        out += y[i] * y[i]
    return out


@numba.njit(cache=True, error_model="numpy")
def cholesky_solve(L, b, out):  # pragma: no cover - compiled
    """out = M^-1 b for M = L L^T."""
    n = b.shape[0]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]


@numba.njit(cache=True, error_model="numpy")
def cholesky(H, L, rel):  # pragma: no cover - compiled
    """L (lower, n x n) = the Cholesky factor of the symmetric H; returns -1, or the first column
    j whose pivot is not above rel * max(1, H[j, j]) (H is not numerically positive definite
    there; with rel > 0: its row j depends on the rows before it). L is complete only on -1."""
    n = H.shape[0]
    for j in range(n):
        s = H[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > rel * max(1.0, H[j, j]):
            return j
        L[j, j] = np.sqrt(s)
        for i in range(j + 1, n):
            t = H[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / L[j, j]
        for i in range(j):
            L[i, j] = 0.0
    return -1


@numba.njit(cache=True, error_model="numpy")
def solve_spd(H, b, L, out):  # pragma: no cover - compiled
    """out = H^-1 b for a symmetric positive definite H (n, n), through its Cholesky factor written
    into L; returns False (out untouched) if H is not numerically positive definite."""
    if cholesky(H, L, 0.0) >= 0:
        return False
    cholesky_solve(L, b, out)
    return True


@numba.njit(cache=True, error_model="numpy")
def lower_inverse(L, W):  # pragma: no cover - compiled
    """W's lower triangle = L^-1 for a lower-triangular L (n, n)."""
    n = L.shape[0]
    for j in range(n):  # column j of L^-1, from the diagonal down
        W[j, j] = 1.0 / L[j, j]
        for i in range(j + 1, n):
            s = 0.0
            for k in range(j, i):
                s -= L[i, k] * W[k, j]
            W[i, j] = s / L[i, i]


@numba.njit(cache=True, error_model="numpy")
def inverse_diagonal(L, out, W):  # pragma: no cover - compiled
    """out = diag(M^-1) (n,) for M = L L^T: sum over k >= i of (L^-1)[k, i]^2; W (n, n) is scratch."""
    n = L.shape[0]
    lower_inverse(L, W)
    for i in range(n):
        s = 0.0
        for k in range(i, n):
            s += W[k, i] * W[k, i]
        out[i] = s


@numba.njit(cache=True, error_model="numpy")
def cholesky_inverse(L, out, W):  # pragma: no cover - compiled
    """out = M^-1 = L^-T L^-1 for M = L L^T; W (n, n) is scratch (L^-1 in its lower triangle)."""
    n = L.shape[0]
    lower_inverse(L, W)
    for i in range(n):  # (L^-T L^-1)[i, j] = sum over k >= max(i, j) of W[k, i] W[k, j]
        for j in range(i + 1):
            s = 0.0
            for k in range(i, n):
                s += W[k, i] * W[k, j]
            out[i, j] = s
            out[j, i] = s
