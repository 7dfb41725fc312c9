"""Compiled per-pair work of the skeleton algorithm (paper sec. II-B).

One call evaluates every pair: segment endpoints in the world, closest points (the algorithm of
:func:`wbc.geometry.closest_points`, which is the reference these kernels are tested against),
distances, normals and the Jacobians of the collision points (eq. 9). Python never loops over pairs.

The kinematics come from pinocchio: ``X`` (njoints, 12) are the joint placements ``data.oMi`` in
pinocchio's memory layout (rotation column-major, then translation; see
:func:`wbc.model.views.placements`), ``J`` (6, model.nv) is ``data.J``, the world joint Jacobians
(column k: the spatial velocity of joint k's motion at the world origin, linear part first). The
Jacobian of a point p fixed on joint i is ``J[:3, k] + J[3:, k] x p`` over the columns k that
support joint i. Jacobians are returned in the robot's independent coordinates: the model column
k is mapped through the coupling matrix S (v_model = S v), stored as triplets (k, j, S[k, j]).
"""

from __future__ import annotations

import numba
import numpy as np

from wbc.collision.layout import CLEARANCE, DISTANCE, NORMAL, PA, PB, SA, SB, SIDE_A, SIDE_B
from wbc.geometry import PARALLEL_EPS, POINT_EPS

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
def inverse_square(x):  # pragma: no cover - compiled
    """1 / x for a squared length x (m^2), 0 for a point (x <= POINT_EPS)."""
    return 0.0 if x <= POINT_EPS else 1.0 / x


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True, inline="always")
def closest_of(rx, ry, rz, dax, day, daz, dbx, dby, dbz, aa, bb, inv_aa, inv_bb):  # pragma: no cover - compiled
    """(sa, sb) of the closest points of segments a1 + s da, b1 + t db, s, t in [0, 1], given
    r = a1 - b1, da and db as scalars, aa = |da|^2, bb = |db|^2 and their inverses (0 for a
    point: :func:`inverse_square`): the minimum of :func:`wbc.geometry.closest_points`.

    Non-parallel segments have one closest pair (the squared distance is strictly convex in
    (s, t)), found in one pass: s of the common normal (cross products, accurate for nearly
    parallel segments) clamped to [0, 1], t optimal for that s; if that t leaves [0, 1] it is
    clamped and s is made optimal for it (the minimum then lies on that edge). Parallel segments
    and points (either segment shorter than sqrt(POINT_EPS)) take the reference's candidates: the
    middle of the overlap and the four edges."""
    ab = dax * dbx + day * dby + daz * dbz
    ar = dax * rx + day * ry + daz * rz
    br = dbx * rx + dby * ry + dbz * rz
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
    dax, day, daz = a2[0] - a1[0], a2[1] - a1[1], a2[2] - a1[2]
    dbx, dby, dbz = b2[0] - b1[0], b2[1] - b1[1], b2[2] - b1[2]
    aa = dax * dax + day * day + daz * daz
    bb = dbx * dbx + dby * dby + dbz * dbz
    return closest_of(a1[0] - b1[0], a1[1] - b1[1], a1[2] - b1[2], dax, day, daz, dbx, dby, dbz, aa, bb,
                      inverse_square(aa), inverse_square(bb))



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
def _closest_pair_exact(A, seg, i, j, r_sum, p, pa, pb, sa, sb, d, clearance, n):  # pragma: no cover
    """The exact closest points, distance, clearance and normal of pair p (segments i, j; seg:
    each segment's direction, squared length and its inverse, see :func:`closest_all`)."""
    dax, day, daz = seg[i, 0], seg[i, 1], seg[i, 2]
    dbx, dby, dbz = seg[j, 0], seg[j, 1], seg[j, 2]
    rx, ry, rz = A[i, 0] - A[j, 0], A[i, 1] - A[j, 1], A[i, 2] - A[j, 2]
    s, t = closest_of(rx, ry, rz, dax, day, daz, dbx, dby, dbz, seg[i, 3], seg[j, 3], seg[i, 4], seg[j, 4])
    ex, ey, ez = rx + s * dax - t * dbx, ry + s * day - t * dby, rz + s * daz - t * dbz
    pa[p, 0], pa[p, 1], pa[p, 2] = A[i, 0] + s * dax, A[i, 1] + s * day, A[i, 2] + s * daz
    pb[p, 0], pb[p, 1], pb[p, 2] = A[j, 0] + t * dbx, A[j, 1] + t * dby, A[j, 2] + t * dbz
    dist = np.sqrt(ex * ex + ey * ey + ez * ez)
    sa[p] = s
    sb[p] = t
    d[p] = dist
    clearance[p] = dist - r_sum
    if dist > DEGENERATE_DISTANCE:
        inv = 1.0 / dist
        n[p, 0], n[p, 1], n[p, 2] = ex * inv, ey * inv, ez * inv
    else:
        n[p, 0], n[p, 1], n[p, 2] = fallback_normal(dax, day, daz, dbx, dby, dbz)
    return clearance[p]


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def closest_all(A, B, pair_a, pair_b, r_sum, pa, pb, sa, sb, d, clearance, n, cull, exact,
                seg):  # pragma: no cover - compiled
    """Closest points, distance, clearance d - r_a - r_b and normal (b -> a) of every pair; A, B
    (segments, 3) the segments' world endpoints. Each segment's direction, squared length and its
    inverse, and its bounding sphere (centre, half length), are formed once into seg (segments, 9),
    not once per pair.

    The broadphase (docs/theory.md, "Broadphase"): the segments lie within their spheres, so a
    pair's clearance is at least |c_a - c_b| - h_a - h_b - r_a - r_b. A pair whose bound is at
    least cull[p] (its Jacobian cut-off; inf: never) is certified beyond it without its exact
    distance: exact[p] = False, clearance and d hold the bound, normal the direction from c_b to
    c_a, pa, pb the centres, sa = sb = 0.5. Every other pair is exact, and so is the closest pair
    (a certified pair whose bound is below the smallest exact clearance is computed exactly: its
    clearance is at least its bound, so none left out can be closer)."""
    ns = A.shape[0]
    for k in range(ns):
        x, y, z = B[k, 0] - A[k, 0], B[k, 1] - A[k, 1], B[k, 2] - A[k, 2]
        ll = x * x + y * y + z * z
        seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3], seg[k, 4] = x, y, z, ll, inverse_square(ll)
        seg[k, 5], seg[k, 6], seg[k, 7] = A[k, 0] + 0.5 * x, A[k, 1] + 0.5 * y, A[k, 2] + 0.5 * z
        seg[k, 8] = 0.5 * np.sqrt(ll)
    best = np.inf
    culled = 0
    for p in range(pair_a.shape[0]):
        i = pair_a[p]
        j = pair_b[p]
        reach = cull[p] + r_sum[p] + seg[i, 8] + seg[j, 8]
        cx, cy, cz = seg[i, 5] - seg[j, 5], seg[i, 6] - seg[j, 6], seg[i, 7] - seg[j, 7]
        c2 = cx * cx + cy * cy + cz * cz
        dc, bound, certified = 0.0, 0.0, False
        if c2 >= reach * reach and reach > 0.0:  # then the bound is at least cull[p], up to one rounding
            dc = np.sqrt(c2)
            bound = dc - seg[i, 8] - seg[j, 8] - r_sum[p]
            certified = bound >= cull[p]
        if certified:  # clearance >= bound >= cull[p]
            exact[p] = False
            d[p] = dc - seg[i, 8] - seg[j, 8]
            clearance[p] = bound
            n[p, 0], n[p, 1], n[p, 2] = cx / dc, cy / dc, cz / dc
            for c in range(3):
                pa[p, c] = seg[i, 5 + c]
                pb[p, c] = seg[j, 5 + c]
            sa[p] = 0.5
            sb[p] = 0.5
            culled += 1
            continue
        exact[p] = True
        best = min(best, _closest_pair_exact(A, seg, i, j, r_sum[p], p, pa, pb, sa, sb, d, clearance, n))
    if culled == 0:
        return
    for p in range(pair_a.shape[0]):  # the closest pair exact, even when every pair is beyond its cut-off
        if not exact[p] and clearance[p] <= best:  # a tie too: the pair named closest is exact
            exact[p] = True
            best = min(best, _closest_pair_exact(A, seg, pair_a[p], pair_b[p], r_sum[p], p, pa, pb, sa, sb, d,
                                                 clearance, n))


@numba.njit(cache=True, error_model="numpy")
def exact_clearances(A, B, pair_a, pair_b, r_sum, clearance, exact, out):  # pragma: no cover - compiled
    """out (P,) = every pair's exact clearance (m): clearance where exact, else computed now from
    the segments' end points A, B (segments, 3) (the pairs :func:`closest_all` certified)."""
    for p in range(pair_a.shape[0]):
        if exact[p]:
            out[p] = clearance[p]
            continue
        i, j = pair_a[p], pair_b[p]
        dax, day, daz = B[i, 0] - A[i, 0], B[i, 1] - A[i, 1], B[i, 2] - A[i, 2]
        dbx, dby, dbz = B[j, 0] - A[j, 0], B[j, 1] - A[j, 1], B[j, 2] - A[j, 2]
        aa, bb = dax * dax + day * day + daz * daz, dbx * dbx + dby * dby + dbz * dbz
        rx, ry, rz = A[i, 0] - A[j, 0], A[i, 1] - A[j, 1], A[i, 2] - A[j, 2]
        s, t = closest_of(rx, ry, rz, dax, day, daz, dbx, dby, dbz, aa, bb, inverse_square(aa), inverse_square(bb))
        ex, ey, ez = rx + s * dax - t * dbx, ry + s * day - t * dby, rz + s * daz - t * dbz
        out[p] = np.sqrt(ex * ex + ey * ey + ez * ez) - r_sum[p]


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


def support_lists(support: np.ndarray, S_k: np.ndarray, S_j: np.ndarray,
                  S_v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per joint i, the coupling entries (model column k, independent column j, value S[k, j])
    whose model column moves it, and the distinct independent columns they reach: (ptr (2,
    njoints + 1), kc (2, entries) the k and j of each entry, v (entries,) its value, columns);
    joint i's entries are [ptr[0, i], ptr[0, i + 1]), its columns columns[ptr[1, i]:ptr[1, i + 1]].
    support (njoints, model.nv) is :attr:`wbc.Robot.support`; (S_k, S_j, S_v) the coupling
    triplets (:attr:`wbc.Robot.coupling_triplets`)."""
    nj = support.shape[0]
    ptr = np.zeros((2, nj + 1), dtype=np.int64)
    entries, columns = [], []
    for i in range(nj):
        e = np.flatnonzero(support[i][S_k])
        entries.extend(e.tolist())
        columns.extend(sorted(set(S_j[e].tolist())))
        ptr[0, i + 1], ptr[1, i + 1] = len(entries), len(columns)
    e = np.array(entries, dtype=np.int64)
    kc = np.ascontiguousarray(np.vstack([S_k[e], S_j[e]]).astype(np.int64).reshape(2, -1))
    return ptr, kc, np.ascontiguousarray(S_v[e], dtype=float), np.array(columns, dtype=np.int64)


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def support_jacobian(J, ptr, kc, kv, columns, joint, px, py, pz, out, p):  # pragma: no cover - compiled
    """out[p] (3, nv) = Jacobian of the world point (px, py, pz) fixed on `joint`, written in the
    columns that joint's motion reaches only (:func:`support_lists`); the other columns are left as
    they are (zero: no joint moves them)."""
    for c in range(ptr[1, joint], ptr[1, joint + 1]):
        col = columns[c]
        out[p, 0, col] = 0.0
        out[p, 1, col] = 0.0
        out[p, 2, col] = 0.0
    for q in range(ptr[0, joint], ptr[0, joint + 1]):
        k = kc[0, q]
        col = kc[1, q]
        v = kv[q]
        wx, wy, wz = J[3, k], J[4, k], J[5, k]
        out[p, 0, col] += v * (J[0, k] + wy * pz - wz * py)
        out[p, 1, col] += v * (J[1, k] + wz * px - wx * pz)
        out[p, 2, col] += v * (J[2, k] + wx * py - wy * px)


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _zero_columns(ptr, columns, joint, X, grad, p):  # pragma: no cover - compiled
    for c in range(ptr[1, joint], ptr[1, joint + 1]):
        col = columns[c]
        X[p, 0, col] = 0.0
        X[p, 1, col] = 0.0
        X[p, 2, col] = 0.0
        grad[p, col] = 0.0


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def pair_jacobians(J, ptr, kc, kv, columns, seg_joint, pair_a, pair_b, pa, pb, n, clearance, cutoff, Ja, Jb, grad,
                   filled):  # pragma: no cover - compiled
    """Collision-point Jacobians Ja, Jb (pairs, 3, nv) (eq. 9) and grad = n^T (Ja - Jb) (pairs, nv),
    the gradient of the distance with respect to q, for the pairs with clearance < cutoff (pairs,);
    zero for the others. Each point's Jacobian is formed over the columns that move its body only
    (ptr, kc, kv, columns: :func:`support_lists`), whose other columns stay zero. filled (pairs,)
    records which pairs hold Jacobians, so that a pair beyond its cut-off is zeroed once when it
    leaves (in its support columns), not every tick: the work grows with the pairs within their
    cut-off, not with all pairs."""
    for p in range(pair_a.shape[0]):
        if clearance[p] >= cutoff[p]:
            if filled[p]:
                _zero_columns(ptr, columns, seg_joint[pair_a[p]], Ja, grad, p)
                _zero_columns(ptr, columns, seg_joint[pair_b[p]], Jb, grad, p)
                filled[p] = False
            continue
        filled[p] = True
        ja, jb = seg_joint[pair_a[p]], seg_joint[pair_b[p]]
        support_jacobian(J, ptr, kc, kv, columns, ja, pa[p, 0], pa[p, 1], pa[p, 2], Ja, p)
        support_jacobian(J, ptr, kc, kv, columns, jb, pb[p, 0], pb[p, 1], pb[p, 2], Jb, p)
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
def evaluate_pairs(X, J, seg_joint, pair_index, local_ends, r_sum, sup_ptr, sup_kc, sup_v, sup_columns, cull, cutoff,
                   ends, points, scalars, jacobians, grad, filled, exact, seg):  # pragma: no cover
    """Everything of eq. (1)-(9) for all pairs, in one call, from pinocchio's placements X and
    joint Jacobians J, into the arrays of a :class:`wbc.collision.pairs.PairEvaluator` (grouped
    by shape, read through the names of :mod:`wbc.collision.layout`; sup_*: the joints' supports
    with the coupling, :func:`support_lists`; cutoff and filled (pairs,): see
    :func:`pair_jacobians`; cull (pairs,), exact (pairs,) and the scratch seg (segments, 9): see
    :func:`closest_all`); returns the index of the pair with the smallest clearance (-1 without
    pairs)."""
    segment_endpoints(X, seg_joint, local_ends[SIDE_A], local_ends[SIDE_B], ends[SIDE_A], ends[SIDE_B])
    closest_all(ends[SIDE_A], ends[SIDE_B], pair_index[SIDE_A], pair_index[SIDE_B], r_sum, points[PA], points[PB],
                scalars[SA], scalars[SB], scalars[DISTANCE], scalars[CLEARANCE], points[NORMAL], cull, exact, seg)
    pair_jacobians(J, sup_ptr, sup_kc, sup_v, sup_columns, seg_joint, pair_index[SIDE_A], pair_index[SIDE_B],
                   points[PA], points[PB], points[NORMAL], scalars[CLEARANCE], cutoff, jacobians[SIDE_A],
                   jacobians[SIDE_B], grad, filled)
    return closest_pair(scalars[CLEARANCE])


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def closest_pair(clearance):  # pragma: no cover - compiled
    """Index of the smallest clearance, -1 for no pairs."""
    k = -1
    for p in range(clearance.shape[0]):
        if k < 0 or clearance[p] < clearance[k]:
            k = p
    return k


@numba.njit(cache=True, error_model="numpy")
def fallback_normal_call(da0, da1, da2, db0, db1, db2):  # pragma: no cover - compiled
    """:func:`fallback_normal` callable from Python (the coal backend's degenerate pairs)."""
    return fallback_normal(da0, da1, da2, db0, db1, db2)


@numba.njit(cache=True, error_model="numpy")
def pair_jacobians_call(J, ptr, kc, kv, columns, seg_joint, pair_a, pair_b, pa, pb, n, clearance, cutoff, Ja, Jb,
                        grad, filled):  # pragma: no cover - compiled
    """:func:`pair_jacobians` callable from Python (the coal backend), cached as every kernel."""
    pair_jacobians(J, ptr, kc, kv, columns, seg_joint, pair_a, pair_b, pa, pb, n, clearance, cutoff, Ja, Jb, grad,
                   filled)
