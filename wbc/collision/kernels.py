"""Compiled per-pair work of the skeleton algorithm (paper sec. II-B).

One call evaluates every pair: segment endpoints in the world, closest points (the algorithm of
:func:`wbc.collision.geometry.closest_points`, which is the reference these kernels are tested against),
distances, normals and the Jacobians of the collision points (eq. 9). Python never loops over pairs.

The kinematics come from pinocchio: ``X`` (njoints, 12) are the joint placements ``data.oMi`` in
pinocchio's memory layout (rotation column-major, then translation; see
:func:`wbc.state.views.placements`), ``J`` (6, model.nv) is ``data.J``, the world joint Jacobians
(column k: the spatial velocity of joint k's motion at the world origin, linear part first). The
Jacobian of a point p fixed on joint i is ``J[:3, k] + J[3:, k] x p`` over the columns k that
support joint i. Jacobians are returned in the robot's independent coordinates: the model column
k is mapped through the coupling matrix S (v_model = S v), stored as triplets (k, j, S[k, j]).
"""

from __future__ import annotations

import numba
import numpy as np

from wbc.collision.geometry import PARALLEL_EPS, POINT_EPS

#: Distance (m) below which the normal (pa - pb) / d is undefined and the fallback is used.
DEGENERATE_DISTANCE = 1e-12


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _clamp01(x):
    return min(1.0, max(0.0, x))


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _gap2(rx, ry, rz, dax, day, daz, dbx, dby, dbz, s, t):
    ex = rx + s * dax - t * dbx
    ey = ry + s * day - t * dby
    ez = rz + s * daz - t * dbz
    return ex * ex + ey * ey + ez * ez


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True, inline="always")
def closest_of(rx, ry, rz, dax, day, daz, dbx, dby, dbz):  # pragma: no cover - compiled
    """(sa, sb) of the closest points of segments a1 + s da, b1 + t db, s, t in [0, 1], given
    r = a1 - b1, da and db as scalars: the minimum of :func:`wbc.collision.geometry.closest_points`.

    Non-parallel segments have one closest pair (the squared distance is strictly convex in
    (s, t)), found in one pass: s of the common normal (cross products, accurate for nearly
    parallel segments) clamped to [0, 1], t optimal for that s; if that t leaves [0, 1] it is
    clamped and s is made optimal for it (the minimum then lies on that edge). Parallel segments
    and points (either segment shorter than sqrt(POINT_EPS)) take the reference's candidates: the
    middle of the overlap and the four edges."""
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
    if aa > POINT_EPS and bb > POINT_EPS and cc > PARALLEL_EPS * aa * bb:
        # w = b1 - a1 = -r; s = ((w x db) . c) / cc
        wx, wy, wz = -rx, -ry, -rz
        s = _clamp01(((wy * dbz - wz * dby) * cx + (wz * dbx - wx * dbz) * cy + (wx * dby - wy * dbx) * cz) / cc)
        t = (br + s * ab) * inv_bb
        if t < 0.0:
            return _clamp01(-ar * inv_aa), 0.0
        if t > 1.0:
            return _clamp01((ab - ar) * inv_aa), 1.0
        return s, t
    best = np.inf
    bs = 0.0
    bt = 0.0
    if aa > POINT_EPS and bb > POINT_EPS:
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


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def closest_params(a1, a2, b1, b2):  # pragma: no cover - compiled
    """(sa, sb) of the closest points of segments [a1, a2], [b1, b2] (arrays (3,)):
    :func:`closest_of`, nothing allocated."""
    return closest_of(a1[0] - b1[0], a1[1] - b1[1], a1[2] - b1[2], a2[0] - a1[0], a2[1] - a1[1], a2[2] - a1[2],
                      b2[0] - b1[0], b2[1] - b1[1], b2[2] - b1[2])


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def fallback_normal(da0, da1, da2, db0, db1, db2):  # pragma: no cover - compiled
    """Unit normal (3-tuple) for touching segments (d = 0) with directions da, db: the common
    normal da x db when the segments are not parallel; else the direction perpendicular to the
    (longer) segment closest to a world axis orthogonal to it; world z when both are points."""
    cx = da1 * db2 - da2 * db1
    cy = da2 * db0 - da0 * db2
    cz = da0 * db1 - da1 * db0
    cc = cx * cx + cy * cy + cz * cz
    aa = da0 * da0 + da1 * da1 + da2 * da2
    bb = db0 * db0 + db1 * db1 + db2 * db2
    if not (cc > PARALLEL_EPS * aa * bb and cc > 0.0):
        if max(aa, bb) <= POINT_EPS:
            return 0.0, 0.0, 1.0
        u0, u1, u2 = (da0, da1, da2) if aa >= bb else (db0, db1, db2)
        a0, a1, a2 = abs(u0), abs(u1), abs(u2)  # u x e_k, e_k the world axis along u's smallest component
        if a0 <= a1 and a0 <= a2:
            cx, cy, cz = 0.0, u2, -u1
        elif a1 <= a2:
            cx, cy, cz = -u2, 0.0, u0
        else:
            cx, cy, cz = u1, -u0, 0.0
        cc = cx * cx + cy * cy + cz * cz
    r = 1.0 / np.sqrt(cc)
    return cx * r, cy * r, cz * r


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def placed(X, j, x, out):  # pragma: no cover - compiled
    """out (3,) = oMi[j].act(x): the world position of the point x (3,) given in joint j's frame."""
    for r in range(3):
        out[r] = X[j, 9 + r] + X[j, r] * x[0] + X[j, 3 + r] * x[1] + X[j, 6 + r] * x[2]


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def segment_endpoints(X, seg_joint, seg_a, seg_b, end_a, end_b):  # pragma: no cover - compiled
    """World endpoints end_a[s], end_b[s] (m) of every segment from its joint's placement."""
    for s in range(seg_joint.shape[0]):
        placed(X, seg_joint[s], seg_a[s], end_a[s])
        placed(X, seg_joint[s], seg_b[s], end_b[s])


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def closest_all(A, B, pair_a, pair_b, r_sum, pa, pb, sa, sb, d, clearance, n):  # pragma: no cover
    """Closest points, distance, clearance d - r_a - r_b and normal (b -> a) of every pair; A, B
    (segments, 3) the segments' world endpoints."""
    for p in range(pair_a.shape[0]):
        i = pair_a[p]
        j = pair_b[p]
        s, t = closest_of(A[i, 0] - A[j, 0], A[i, 1] - A[j, 1], A[i, 2] - A[j, 2], B[i, 0] - A[i, 0],
                          B[i, 1] - A[i, 1], B[i, 2] - A[i, 2], B[j, 0] - A[j, 0], B[j, 1] - A[j, 1],
                          B[j, 2] - A[j, 2])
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
            n[p, 0], n[p, 1], n[p, 2] = fallback_normal(B[i, 0] - A[i, 0], B[i, 1] - A[i, 1], B[i, 2] - A[i, 2],
                                                        B[j, 0] - A[j, 0], B[j, 1] - A[j, 1], B[j, 2] - A[j, 2])


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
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


def support_lists(support: np.ndarray, S_k: np.ndarray, S_j: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per joint i, the coupling triplets e whose model column S_k[e] moves it and the distinct
    independent columns S_j[e] they reach: (ptr (2, njoints + 1), triplets, columns), joint i's
    triplets[ptr[0, i]:ptr[0, i + 1]] and columns[ptr[1, i]:ptr[1, i + 1]]. support (njoints,
    model.nv) is :attr:`wbc.Robot.support`; (S_k, S_j) the coupling triplets' model and
    independent columns."""
    nj = support.shape[0]
    ptr = np.zeros((2, nj + 1), dtype=np.int64)
    triplets, columns = [], []
    for i in range(nj):
        e = np.flatnonzero(support[i][S_k])
        triplets.extend(e.tolist())
        columns.extend(sorted(set(S_j[e].tolist())))
        ptr[0, i + 1], ptr[1, i + 1] = len(triplets), len(columns)
    return ptr, np.array(triplets, dtype=np.int64), np.array(columns, dtype=np.int64)


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def support_jacobian(J, ptr, triplets, columns, joint, p, S_k, S_j, S_v, out):  # pragma: no cover - compiled
    """out (3, nv) = Jacobian of the world point p fixed on `joint`, written in the columns that
    joint's motion reaches only (:func:`support_lists`); the other columns are left as they are
    (zero: no joint moves them)."""
    for c in range(ptr[1, joint], ptr[1, joint + 1]):
        col = columns[c]
        out[0, col] = 0.0
        out[1, col] = 0.0
        out[2, col] = 0.0
    for q in range(ptr[0, joint], ptr[0, joint + 1]):
        e = triplets[q]
        k = S_k[e]
        v = S_v[e]
        col = S_j[e]
        wx, wy, wz = J[3, k], J[4, k], J[5, k]
        out[0, col] += v * (J[0, k] + wy * p[2] - wz * p[1])
        out[1, col] += v * (J[1, k] + wz * p[0] - wx * p[2])
        out[2, col] += v * (J[2, k] + wx * p[1] - wy * p[0])


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def pair_jacobians(J, ptr, triplets, columns, seg_joint, pair_a, pair_b, pa, pb, n, S_k, S_j, S_v, clearance, cutoff,
                   Ja, Jb, grad, filled):  # pragma: no cover - compiled
    """Collision-point Jacobians Ja, Jb (pairs, 3, nv) (eq. 9) and grad = n^T (Ja - Jb) (pairs, nv),
    the gradient of the distance with respect to q, for the pairs with clearance < cutoff (pairs,);
    zero for the others. Each point's Jacobian is formed over the columns that move its body only
    (ptr, triplets, columns: :func:`support_lists`), whose other columns stay zero. filled
    (pairs,) records which pairs hold Jacobians, so that a pair beyond its cut-off is zeroed once
    when it leaves, not every tick: the work grows with the pairs within their cut-off, not with
    all pairs."""
    for p in range(pair_a.shape[0]):
        if clearance[p] >= cutoff[p]:
            if filled[p]:
                Ja[p] = 0.0
                Jb[p] = 0.0
                grad[p] = 0.0
                filled[p] = False
            continue
        filled[p] = True
        ja, jb = seg_joint[pair_a[p]], seg_joint[pair_b[p]]
        support_jacobian(J, ptr, triplets, columns, ja, pa[p], S_k, S_j, S_v, Ja[p])
        support_jacobian(J, ptr, triplets, columns, jb, pb[p], S_k, S_j, S_v, Jb[p])
        n0, n1, n2 = n[p, 0], n[p, 1], n[p, 2]
        for c in range(ptr[1, jb], ptr[1, jb + 1]):
            grad[p, columns[c]] = 0.0
        for c in range(ptr[1, ja], ptr[1, ja + 1]):
            col = columns[c]
            grad[p, col] = n0 * Ja[p, 0, col] + n1 * Ja[p, 1, col] + n2 * Ja[p, 2, col]
        for c in range(ptr[1, jb], ptr[1, jb + 1]):
            col = columns[c]
            grad[p, col] -= n0 * Jb[p, 0, col] + n1 * Jb[p, 1, col] + n2 * Jb[p, 2, col]


@numba.njit(cache=True, error_model="numpy")
def evaluate_pairs(X, J, seg_joint, pair_index, local_ends, r_sum, sup_ptr, sup_triplets, sup_columns, S_k, S_j, S_v,
                   cutoff, ends, points, scalars, jacobians, grad, filled):  # pragma: no cover
    """Everything of eq. (1)-(9) for all pairs, in one call, from pinocchio's placements X and
    joint Jacobians J, into the arrays of a :class:`wbc.collision.pairs.PairEvaluator` (grouped
    by shape: pair_index = (pair_a, pair_b), local_ends = (seg_a, seg_b), ends = (end_a, end_b),
    points = (pa, pb, normal), scalars = (sa, sb, d, clearance), jacobians = (Ja, Jb); sup_*: the
    joints' supports, :func:`support_lists`; cutoff and filled (pairs,): see
    :func:`pair_jacobians`); returns the index of the pair with the smallest clearance (-1
    without pairs)."""
    segment_endpoints(X, seg_joint, local_ends[0], local_ends[1], ends[0], ends[1])
    closest_all(ends[0], ends[1], pair_index[0], pair_index[1], r_sum, points[0], points[1], scalars[0], scalars[1],
                scalars[2], scalars[3], points[2])
    pair_jacobians(J, sup_ptr, sup_triplets, sup_columns, seg_joint, pair_index[0], pair_index[1], points[0],
                   points[1], points[2], S_k, S_j, S_v, scalars[3], cutoff, jacobians[0], jacobians[1], grad, filled)
    return closest_pair(scalars[3])


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def closest_pair(clearance):  # pragma: no cover - compiled
    """Index of the smallest clearance, -1 for no pairs."""
    k = -1
    for p in range(clearance.shape[0]):
        if k < 0 or clearance[p] < clearance[k]:
            k = p
    return k
