"""Compiled per-pair work of the skeleton algorithm (paper sec. II-B).

One call evaluates every pair: segment endpoints in the world, closest points (the algorithm of
:func:`wbc.geometry.closest_points`, which is the reference these kernels are tested against),
distances, normals and the Jacobians of the collision points (eq. 9). Python never loops over pairs.

Jacobians are returned in the robot's independent coordinates: the model Jacobian column k is
mapped through the coupling matrix S (q_model = S q), stored as triplets (k, j, S[k, j]).
"""

from __future__ import annotations

import numba
import numpy as np

from .geometry import PARALLEL_EPS, POINT_EPS

#: Distance (m) below which the normal (pa - pb) / d is undefined and the fallback is used.
DEGENERATE_DISTANCE = 1e-12


@numba.njit(cache=True, inline="always")
def _clamp01(x):
    return min(1.0, max(0.0, x))


@numba.njit(cache=True, inline="always")
def _gap2(rx, ry, rz, dax, day, daz, dbx, dby, dbz, s, t):
    ex = rx + s * dax - t * dbx
    ey = ry + s * day - t * dby
    ez = rz + s * daz - t * dbz
    return ex * ex + ey * ey + ez * ez


@numba.njit(cache=True)
def closest_params(a1, a2, b1, b2):  # pragma: no cover - compiled
    """(sa, sb) of the closest points of segments [a1, a2], [b1, b2] (arrays (3,)); the algorithm
    of :func:`wbc.geometry.closest_points`, written with scalars so that nothing is allocated."""
    dax, day, daz = a2[0] - a1[0], a2[1] - a1[1], a2[2] - a1[2]
    dbx, dby, dbz = b2[0] - b1[0], b2[1] - b1[1], b2[2] - b1[2]
    rx, ry, rz = a1[0] - b1[0], a1[1] - b1[1], a1[2] - b1[2]
    aa = dax * dax + day * day + daz * daz
    bb = dbx * dbx + dby * dby + dbz * dbz
    ab = dax * dbx + day * dby + daz * dbz
    ar = dax * rx + day * ry + daz * rz
    br = dbx * rx + dby * ry + dbz * rz
    inv_aa = 0.0 if aa <= POINT_EPS else 1.0 / aa
    inv_bb = 0.0 if bb <= POINT_EPS else 1.0 / bb
    cx = day * dbz - daz * dby
    cy = daz * dbx - dax * dbz
    cz = dax * dby - day * dbx
    cc = cx * cx + cy * cy + cz * cz
    best = np.inf
    bs = 0.0
    bt = 0.0
    if cc > PARALLEL_EPS * aa * bb:
        # w = b1 - a1 = -r; s = ((w x db) . c) / cc, t = ((w x da) . c) / cc
        wx, wy, wz = -rx, -ry, -rz
        s = ((wy * dbz - wz * dby) * cx + (wz * dbx - wx * dbz) * cy + (wx * dby - wy * dbx) * cz) / cc
        t = ((wy * daz - wz * day) * cx + (wz * dax - wx * daz) * cy + (wx * day - wy * dax) * cz) / cc
        if 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0:
            best, bs, bt = _gap2(rx, ry, rz, dax, day, daz, dbx, dby, dbz, s, t), s, t
    elif aa > POINT_EPS and bb > POINT_EPS:
        s1 = -ar * inv_aa
        s2 = (ab - ar) * inv_aa
        lo = max(0.0, min(s1, s2))
        hi = min(1.0, max(s1, s2))
        if lo <= hi:
            s = 0.5 * (lo + hi)
            t = _clamp01((br + s * ab) * inv_bb)
            best, bs, bt = _gap2(rx, ry, rz, dax, day, daz, dbx, dby, dbz, s, t), s, t
    for k in range(4):
        if k == 0:
            s, t = 0.0, _clamp01(br * inv_bb)
        elif k == 1:
            s, t = 1.0, _clamp01((br + ab) * inv_bb)
        elif k == 2:
            s, t = _clamp01(-ar * inv_aa), 0.0
        else:
            s, t = _clamp01((ab - ar) * inv_aa), 1.0
        d2 = _gap2(rx, ry, rz, dax, day, daz, dbx, dby, dbz, s, t)
        if d2 < best:
            best, bs, bt = d2, s, t
    return bs, bt


@numba.njit(cache=True)
def fallback_normal(da, db):  # pragma: no cover - compiled
    """Unit normal for touching segments (d = 0): the common normal da x db when the segments are
    not parallel; else the direction perpendicular to the (longer) segment closest to a world axis
    orthogonal to it; world z when both segments are points."""
    c = np.cross(da, db)
    cc = c @ c
    if cc > PARALLEL_EPS * (da @ da) * (db @ db) and cc > 0.0:
        return c / np.sqrt(cc)
    u = da if da @ da >= db @ db else db
    uu = u @ u
    if uu <= POINT_EPS:
        return np.array([0.0, 0.0, 1.0])
    k = np.argmin(np.abs(u))
    e = np.zeros(3)
    e[k] = 1.0
    c = np.cross(u, e)
    return c / np.sqrt(c @ c)


@numba.njit(cache=True)
def segment_endpoints(oR, op, seg_joint, seg_a, seg_b, A, B):  # pragma: no cover - compiled
    """World endpoints A[s], B[s] of every segment from its joint's placement (oR, op)."""
    for s in range(seg_joint.shape[0]):
        j = seg_joint[s]
        for r in range(3):
            A[s, r] = op[j, r] + oR[j, r, 0] * seg_a[s, 0] + oR[j, r, 1] * seg_a[s, 1] + oR[j, r, 2] * seg_a[s, 2]
            B[s, r] = op[j, r] + oR[j, r, 0] * seg_b[s, 0] + oR[j, r, 1] * seg_b[s, 1] + oR[j, r, 2] * seg_b[s, 2]


@numba.njit(cache=True)
def closest_all(A, B, pair_a, pair_b, r_sum, pa, pb, sa, sb, d, clearance, n):  # pragma: no cover
    """Closest points, distance, clearance d - r_a - r_b and normal (b -> a) of every pair."""
    for p in range(pair_a.shape[0]):
        i = pair_a[p]
        j = pair_b[p]
        s, t = closest_params(A[i], B[i], A[j], B[j])
        dist2 = 0.0
        for c in range(3):
            da = B[i, c] - A[i, c]
            db = B[j, c] - A[j, c]
            pa[p, c] = A[i, c] + s * da
            pb[p, c] = A[j, c] + t * db
            e = (A[i, c] - A[j, c]) + s * da - t * db
            n[p, c] = e
            dist2 += e * e
        dist = np.sqrt(dist2)
        sa[p] = s
        sb[p] = t
        d[p] = dist
        clearance[p] = dist - r_sum[p]
        if dist > DEGENERATE_DISTANCE:
            for c in range(3):
                n[p, c] /= dist
        else:
            n[p] = fallback_normal(B[i] - A[i], B[j] - A[j])


@numba.njit(cache=True)
def point_jacobian(J, support_row, p, S_k, S_j, S_v, out):  # pragma: no cover - compiled
    """out (3, nv) = Jacobian of the world point p fixed on a joint with the given support row."""
    out[:] = 0.0
    for e in range(S_k.shape[0]):
        k = S_k[e]
        if support_row[k]:
            v = S_v[e]
            col = S_j[e]
            wx, wy, wz = J[3, k], J[4, k], J[5, k]
            out[0, col] += v * (J[0, k] + wy * p[2] - wz * p[1])
            out[1, col] += v * (J[1, k] + wz * p[0] - wx * p[2])
            out[2, col] += v * (J[2, k] + wx * p[1] - wy * p[0])


@numba.njit(cache=True)
def pair_jacobians(J, support, seg_joint, pair_a, pair_b, pa, pb, n, S_k, S_j, S_v, clearance, cutoff,
                   Ja, Jb, grad):  # pragma: no cover - compiled
    """Collision-point Jacobians Ja, Jb (pairs, 3, nv) (eq. 9) and grad = n^T (Ja - Jb) (pairs, nv),
    the gradient of the distance with respect to q, for the pairs with clearance < cutoff; zero for
    the others."""
    for p in range(pair_a.shape[0]):
        if clearance[p] >= cutoff:
            Ja[p] = 0.0
            Jb[p] = 0.0
            grad[p] = 0.0
            continue
        point_jacobian(J, support[seg_joint[pair_a[p]]], pa[p], S_k, S_j, S_v, Ja[p])
        point_jacobian(J, support[seg_joint[pair_b[p]]], pb[p], S_k, S_j, S_v, Jb[p])
        for c in range(grad.shape[1]):
            grad[p, c] = (n[p, 0] * (Ja[p, 0, c] - Jb[p, 0, c]) + n[p, 1] * (Ja[p, 1, c] - Jb[p, 1, c])
                          + n[p, 2] * (Ja[p, 2, c] - Jb[p, 2, c]))


@numba.njit(cache=True)
def evaluate_pairs(oR, op, J, support, seg_joint, seg_a, seg_b, pair_a, pair_b, r_sum,
                   S_k, S_j, S_v, cutoff, A, B, pa, pb, sa, sb, d, clearance, n, Ja, Jb, grad):  # pragma: no cover
    """Everything of eq. (1)-(9) for all pairs, in one call; returns the index of the pair with the
    smallest clearance."""
    segment_endpoints(oR, op, seg_joint, seg_a, seg_b, A, B)
    closest_all(A, B, pair_a, pair_b, r_sum, pa, pb, sa, sb, d, clearance, n)
    pair_jacobians(J, support, seg_joint, pair_a, pair_b, pa, pb, n, S_k, S_j, S_v, clearance, cutoff,
                   Ja, Jb, grad)
    return np.argmin(clearance)


@numba.njit(cache=True)
def frame_kinematics(oR, op, J, support_row, joint, Rf, pf, S_k, S_j, S_v, R_out, p_out, J_out):  # pragma: no cover
    """World placement (R_out, p_out) of a frame rigid on `joint` with placement (Rf, pf) in it,
    and its 6 x nv Jacobian J_out: linear velocity of the frame origin on top, angular velocity
    below, both in world axes (pinocchio's LOCAL_WORLD_ALIGNED), in independent coordinates."""
    for r in range(3):
        p_out[r] = op[joint, r] + oR[joint, r, 0] * pf[0] + oR[joint, r, 1] * pf[1] + oR[joint, r, 2] * pf[2]
        for c in range(3):
            R_out[r, c] = oR[joint, r, 0] * Rf[0, c] + oR[joint, r, 1] * Rf[1, c] + oR[joint, r, 2] * Rf[2, c]
    point_jacobian(J, support_row, p_out, S_k, S_j, S_v, J_out[:3])
    J_out[3:] = 0.0
    for e in range(S_k.shape[0]):
        k = S_k[e]
        if support_row[k]:
            for r in range(3):
                J_out[3 + r, S_j[e]] += S_v[e] * J[3 + r, k]
