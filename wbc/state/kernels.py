"""Compiled small dense products of the State's tick: the coupling reduction S^T M S, the Cholesky
factor of M, frame placements and Jacobians from pinocchio's joint placements and Jacobians (the M^-1
products tasks need are in :mod:`wbc.linalg`). Rigid-body quantities themselves come from pinocchio
(:mod:`wbc.state.state`); these kernels only combine them. The coupling S is given as triplets
(model column k, robot column j, S[k, j]); see :class:`wbc.Robot`.
"""

from __future__ import annotations

import numba
import numpy as np

from wbc.collision.kernels import closest_all, closest_pair, pair_jacobians, point_jacobian, segment_endpoints
from wbc.collision.layout import CLEARANCE, DISTANCE, NORMAL, PA, PB, SA, SB, SIDE_A, SIDE_B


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
def frame_kinematics_call(X, J, support_row, joint, Rf, pf, S_k, S_j, S_v, R_out, p_out,
                          J_out):  # pragma: no cover - compiled
    """:func:`frame_kinematics` callable from Python (that kernel has no CPython wrapper: the tick
    calls it from compiled code), for a frame asked for outside the tracked ones; cached, as every
    kernel (a twin compiled with ``numba.njit(kernel.py_func)`` was compiled again, 1.1 s, in every
    process)."""
    frame_kinematics(X, J, support_row, joint, Rf, pf, S_k, S_j, S_v, R_out, p_out, J_out)


@numba.njit(cache=True, error_model="numpy")
def tick(X, J, Mm, gm, v, S_k, S_j, S_v, ML, gLd, support, seg_joint, pair_index, local_ends, r_sum, sup_ptr,
         sup_kc, sup_v, sup_columns, cull, cutoff, ends, points, scalars, jacobians, grad, filled, exact, seg, f_joint,
         frame_R, frame_p, fJ):  # pragma: no cover - compiled
    """After pinocchio's crba and gravity: ML = (M, L), gLd = (g, 1/diag(L))
    (:func:`reduce_and_factor`), every pair (eq. 1-9, the stages of
    :func:`wbc.collision.kernels.evaluate_pairs`, written out here: a call to it costs 0.4 us more
    per tick) and the tracked frames: frame_R = (placement in the joint, world rotation), frame_p
    likewise, fJ their Jacobians. Returns (index of the closest pair or -1, kinetic energy J)."""
    T = reduce_and_factor(Mm, gm, S_k, S_j, S_v, v, ML[0], gLd[0], ML[1], gLd[1])
    # the pair arrays grouped by shape, read through the names of wbc.collision.layout
    clearance, normal = scalars[CLEARANCE], points[NORMAL]
    segment_endpoints(X, seg_joint, local_ends[SIDE_A], local_ends[SIDE_B], ends[SIDE_A], ends[SIDE_B])
    closest_all(ends[SIDE_A], ends[SIDE_B], pair_index[SIDE_A], pair_index[SIDE_B], r_sum, points[PA], points[PB],
                scalars[SA], scalars[SB], scalars[DISTANCE], clearance, normal, cull, exact, seg)
    pair_jacobians(J, sup_ptr, sup_kc, sup_v, sup_columns, seg_joint, pair_index[SIDE_A], pair_index[SIDE_B],
                   points[PA], points[PB], normal, clearance, cutoff, jacobians[SIDE_A], jacobians[SIDE_B], grad,
                   filled)
    for f in range(f_joint.shape[0]):
        j = f_joint[f]
        frame_kinematics(X, J, support[j], j, frame_R[0, f], frame_p[0, f], S_k, S_j, S_v, frame_R[1, f],
                         frame_p[1, f], fJ[f])
    return closest_pair(clearance), T


@numba.njit(cache=True, error_model="numpy")
def prepare_bound(q, v, b):  # pragma: no cover - compiled
    """:func:`prepare` of q, v with the rest of its arguments bound in b (:func:`wbc.bound.bind`)."""
    return prepare(q, v, *b.args)


@numba.njit(cache=True, error_model="numpy")
def tick_bound(b):  # pragma: no cover - compiled
    """:func:`tick` with its arguments bound in b (:func:`wbc.bound.bind`)."""
    return tick(*b.args)

