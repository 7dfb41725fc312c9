"""Closest points between line segments (paper eq. 1-8), robust and vectorised.

The paper finds the collision points from the common normal of the two lines (eq. 5-7) and falls
back to the segment ends when the normal misses them. That formula divides by 1 - k^2 (parallel
segments) and by k (perpendicular segments), and clamping t_a and t_b independently can return
points that are not the closest ones. Here the squared distance |p_a(s) - p_b(t)|^2 is minimised
over the unit square (s, t) in [0, 1]^2 exactly: a convex quadratic attains its minimum either at
the unconstrained minimiser (the common-normal solution, when it lies inside the square) or on one
of the four edges, where each edge minimum is a clamped point-segment projection. All five
candidates are computed and the closest one is taken; docs/theory.md gives the details.

The same algorithm, written for one pair at a time, runs in the compiled pair kernel
(:mod:`wbc.collision.kernels`); this module is its reference.
"""

from __future__ import annotations

import numpy as np

#: Squared length (m^2) below which a segment is treated as a point.
POINT_EPS = 1e-24
#: |u_a x u_b|^2 below which two segments are treated as parallel (sin^2 of the angle).
PARALLEL_EPS = 1e-24


def _dot(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", x, y)


def closest_points(
    a1: np.ndarray, a2: np.ndarray, b1: np.ndarray, b2: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Closest points of segments A = [a1, a2] and B = [b1, b2] (eq. 1-8).

    Args:
        a1, a2, b1, b2: endpoints, arrays of shape (..., 3) in one common frame (m); the leading
            axes broadcast against each other.

    Returns:
        (pa, pb, sa, sb, d): the witness points pa = a1 + sa (a2 - a1) and pb = b1 + sb (b2 - b1),
        shape (..., 3); the normalised parameters sa, sb in [0, 1] (the paper's t_a / |p_a2 - p_a1|),
        shape (...); the distance d = |pa - pb| >= 0 (eq. 8), shape (...).

    Parallel segments that overlap have a whole family of closest points; the one returned is the
    midpoint of the overlap, which is symmetric under swapping and reversing the segments.
    """
    a1, a2, b1, b2 = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (a1, a2, b1, b2)))
    if a1.shape[-1:] != (3,):
        raise ValueError(f"closest_points: endpoints must have shape (..., 3), got {a1.shape}")
    da = a2 - a1
    db = b2 - b1
    r = a1 - b1
    aa = _dot(da, da)
    bb = _dot(db, db)
    ab = _dot(da, db)
    ar = _dot(da, r)
    br = _dot(db, r)
    a_pt = aa <= POINT_EPS
    b_pt = bb <= POINT_EPS
    inv_aa = np.where(a_pt, 0.0, 1.0 / np.where(a_pt, 1.0, aa))
    inv_bb = np.where(b_pt, 0.0, 1.0 / np.where(b_pt, 1.0, bb))

    # Edge candidates: one parameter at 0 or 1, the other the clamped projection.
    s_c = np.stack([np.zeros_like(aa), np.ones_like(aa),
                    np.clip(-ar * inv_aa, 0.0, 1.0), np.clip((ab - ar) * inv_aa, 0.0, 1.0)])
    t_c = np.stack([np.clip(br * inv_bb, 0.0, 1.0), np.clip((br + ab) * inv_bb, 0.0, 1.0),
                    np.zeros_like(aa), np.ones_like(aa)])

    # Interior candidate: the common normal (eq. 5-6), written with cross products so that it stays
    # accurate for nearly parallel segments; for parallel ones, the middle of the overlap.
    c = np.cross(da, db)
    cc = _dot(c, c)
    parallel = cc <= PARALLEL_EPS * aa * bb
    safe_cc = np.where(parallel, 1.0, cc)
    w = b1 - a1
    s_i = _dot(np.cross(w, db), c) / safe_cc
    t_i = _dot(np.cross(w, da), c) / safe_cc
    inside = ~parallel & (s_i >= 0.0) & (s_i <= 1.0) & (t_i >= 0.0) & (t_i <= 1.0)
    s1 = -ar * inv_aa
    s2 = (ab - ar) * inv_aa
    lo = np.maximum(0.0, np.minimum(s1, s2))
    hi = np.minimum(1.0, np.maximum(s1, s2))
    overlap = parallel & ~a_pt & ~b_pt & (lo <= hi)
    s_mid = 0.5 * (lo + hi)
    t_mid = np.clip((br + s_mid * ab) * inv_bb, 0.0, 1.0)
    s_0 = np.where(inside, s_i, s_mid)
    t_0 = np.where(inside, t_i, t_mid)
    valid_0 = inside | overlap

    s_all = np.concatenate([s_0[None], s_c])
    t_all = np.concatenate([t_0[None], t_c])
    diff = r[None] + s_all[..., None] * da[None] - t_all[..., None] * db[None]
    d2 = _dot(diff, diff)
    d2[0] = np.where(valid_0, d2[0], np.inf)
    k = np.argmin(d2, axis=0)
    sa = np.take_along_axis(s_all, k[None], axis=0)[0]
    sb = np.take_along_axis(t_all, k[None], axis=0)[0]
    d = np.sqrt(np.take_along_axis(d2, k[None], axis=0)[0])
    pa = a1 + sa[..., None] * da
    pb = b1 + sb[..., None] * db
    return pa, pb, sa, sb, d
