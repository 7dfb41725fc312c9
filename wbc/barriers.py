"""Acceleration-level barrier rows of the torque QP: one per skeleton pair within d_start, and the
joint position and velocity limits (docs/theory.md, "QP mode").

For a pair with clearance c (m) and rate cdot = grad . v, the row asks

    cddot + k1 cdot + k2 (c - margin) >= -(1 - w(c)) a_relax,

an exponential control barrier function (velocity damper) that keeps c >= margin, written in the
torque tau with qdd = M^-1 (tau - h): cddot = grad . qdd + drift. The drift is
n . (a_a - a_b) + |v_t|^2 / d: the bias accelerations (J-dot v) of the two body-fixed collision
points along the normal, plus the turning of the normal with the tangential relative velocity v_t,
plus the sliding of the witness points along the segments (:func:`sliding_correction`).
w(c) = smoothstep((d_start - c) / band) relaxes the row by a_relax (m/s^2) where it switches on,
so that it never binds at c = d_start and the torque stays continuous when a pair becomes active.

For joint i with limits [lo, hi] (rad) and speed limit vmax (rad/s), the acceleration bounds are
qdd <= kq2 (hi - q) - kq1 qdot and qdd <= (vmax - qdot) / T_v (and their mirror images below).
Like the pair rows they switch on smoothly: each bound is relaxed by (1 - w) a_relax_q, with
w = smoothstep((q_band - gap) / q_band) for the position bound (gap: distance to the limit, rad)
and w = smoothstep((|qdot| / vmax - 0.7) / 0.3) for the velocity bound. A dense QP's cost grows
with its number of rows, so only the K joints nearest their limits (smallest time to reach them at
the current speed, with a floor) get a row.
"""

from __future__ import annotations

import numba
import numpy as np

from .kinematics import point_velocity_bias
from .repulsion import smoothstep


@numba.njit(cache=True)
def sliding_correction(A, B, ia, ib, sa, sb, d, n0, n1, n2, nd0, nd1, nd2, wa, wb):  # pragma: no cover
    """The witness points' sliding term of the clearance's second derivative (m/s^2), <= 0.

    With d(s, t, q) the distance between the points at parameters s, t of the two segments and the
    clearance the minimum over (s, t), the envelope theorem gives cdot = d_q . qdot (body-fixed
    points), but cddot = (body-fixed second derivative) + g . xi, where xi = (sdot, tdot) follows
    from keeping the minimum: H xi = -g, H the Hessian of d in (s, t) and g the time derivative of
    (dd/ds, dd/dt) at fixed (s, t). The parameters strictly inside (0, 1) slide; one at a segment
    end stays there (dd/ds is nonzero there, except at ties of measure zero). Returns
    -g_S^T H_SS^-1 g_S over the sliding set S; 0 if nothing slides or H_SS is singular (parallel
    segments, where the witness points are not unique): the body-fixed prediction is then used.
    A, B (segments, 3): the segments' world end points (m); ia, ib: the pair's segments; nd: dn/dt
    (1/s); wa, wb: the segments' angular velocities (rad/s)."""
    a0, a1, a2 = B[ia, 0] - A[ia, 0], B[ia, 1] - A[ia, 1], B[ia, 2] - A[ia, 2]
    b0, b1, b2 = B[ib, 0] - A[ib, 0], B[ib, 1] - A[ib, 1], B[ib, 2] - A[ib, 2]
    na = n0 * a0 + n1 * a1 + n2 * a2
    nb = n0 * b0 + n1 * b1 + n2 * b2
    # Hessian of d = |e|, e = (A_a + s a) - (A_b + t b): (I - n n^T) / d in the directions a, -b
    hss = (a0 * a0 + a1 * a1 + a2 * a2 - na * na) / d
    htt = (b0 * b0 + b1 * b1 + b2 * b2 - nb * nb) / d
    hst = -(a0 * b0 + a1 * b1 + a2 * b2 - na * nb) / d
    # g = d/dt (n . a, -n . b) at fixed s, t, with da/dt = wa x a
    ra0, ra1, ra2 = wa[1] * a2 - wa[2] * a1, wa[2] * a0 - wa[0] * a2, wa[0] * a1 - wa[1] * a0
    rb0, rb1, rb2 = wb[1] * b2 - wb[2] * b1, wb[2] * b0 - wb[0] * b2, wb[0] * b1 - wb[1] * b0
    gs = nd0 * a0 + nd1 * a1 + nd2 * a2 + n0 * ra0 + n1 * ra1 + n2 * ra2
    gt = -(nd0 * b0 + nd1 * b1 + nd2 * b2 + n0 * rb0 + n1 * rb1 + n2 * rb2)
    if 0.0 < sa < 1.0 and 0.0 < sb < 1.0:
        det = hss * htt - hst * hst
        if not det > 1e-9 * (hss * htt + hst * hst):
            return 0.0
        return -(htt * gs * gs - 2.0 * hst * gs * gt + hss * gt * gt) / det
    if 0.0 < sa < 1.0:
        return -gs * gs / hss if hss > 1e-12 else 0.0
    if 0.0 < sb < 1.0:
        return -gt * gt / htt if htt > 1e-12 else 0.0
    return 0.0


@numba.njit(cache=True)
def pair_rows(clearance, d, normal, pa, pb, sa, sb, grad, seg_A, seg_B, pair_a, pair_b, joint_a, joint_b, V, A,
              v, Minv, Minv_h, k1, k2, margin, d_start, band, a_relax, C, l, u, slack_col,
              active):  # pragma: no cover
    """Fill one row of C (rows, n) and its bounds l, u per pair; inactive pairs get an empty row
    with l = -inf. The shared slack variable (column slack_col) enters every active row with +1.
    seg_A, seg_B (segments, 3): the segments' world end points; sa, sb: the witness parameters;
    pair_a, pair_b: the pairs' segments (for :func:`sliding_correction`)."""
    nv = v.shape[0]
    for p in range(clearance.shape[0]):
        C[p, :] = 0.0
        u[p] = np.inf
        c = clearance[p]
        if c >= d_start:
            l[p] = -np.inf
            active[p] = False
            continue
        active[p] = True
        va, aa = point_velocity_bias(V, A, joint_a[p], pa[p])
        vb, ab = point_velocity_bias(V, A, joint_b[p], pb[p])
        n0, n1, n2 = normal[p, 0], normal[p, 1], normal[p, 2]
        r0, r1, r2 = va[0] - vb[0], va[1] - vb[1], va[2] - vb[2]
        rn = n0 * r0 + n1 * r1 + n2 * r2
        t0, t1, t2 = r0 - rn * n0, r1 - rn * n1, r2 - rn * n2
        drift = n0 * (aa[0] - ab[0]) + n1 * (aa[1] - ab[1]) + n2 * (aa[2] - ab[2])
        if d[p] > 1e-9:
            drift += (t0 * t0 + t1 * t1 + t2 * t2) / d[p]
            drift += sliding_correction(seg_A, seg_B, pair_a[p], pair_b[p], sa[p], sb[p], d[p], n0, n1, n2,
                                        t0 / d[p], t1 / d[p], t2 / d[p], V[joint_a[p], 3:], V[joint_b[p], 3:])
        cdot = 0.0
        for j in range(nv):
            cdot += grad[p, j] * v[j]
        w = smoothstep((d_start - c) / band)
        b = -drift - k1 * cdot - k2 * (c - margin) - (1.0 - w) * a_relax
        gh = 0.0
        for j in range(nv):
            s = 0.0
            for k in range(nv):
                s += grad[p, k] * Minv[k, j]
            C[p, j] = s
        for j in range(nv):
            gh += grad[p, j] * Minv_h[j]
        C[p, slack_col] = 1.0
        l[p] = b + gh


@numba.njit(cache=True)
def joint_rows(q, v, lower, upper, vmax, kq1, kq2, T_v, q_band, a_relax_q, Minv, Minv_h, C, l, u, row0, K,
               sigma_col):  # pragma: no cover - compiled
    """Rows row0 + 2r (upper: Minv[i] tau - sigma <= hi) and row0 + 2r + 1 (lower: Minv[i] tau + sigma
    >= lo), bounds shifted by (M^-1 h)_i, for the K joints nearest their limits; sigma >= 0 is the
    joint rows' slack (column sigma_col). Returns the joints chosen."""
    nv = q.shape[0]
    urgency = np.empty(nv)
    for i in range(nv):
        gap = min(upper[i] - q[i], q[i] - lower[i])
        urgency[i] = gap / max(abs(v[i]), 0.1)
    chosen = np.argsort(urgency)[:K]
    for r in range(K):
        i = chosen[r]
        rv = a_relax_q * (1.0 - smoothstep((abs(v[i]) / vmax[i] - 0.7) / 0.3))
        ru = a_relax_q * (1.0 - smoothstep((q_band - (upper[i] - q[i])) / q_band))
        rl = a_relax_q * (1.0 - smoothstep((q_band - (q[i] - lower[i])) / q_band))
        hi = min(kq2 * (upper[i] - q[i]) - kq1 * v[i] + ru, (vmax[i] - v[i]) / T_v + rv)
        lo = max(-kq2 * (q[i] - lower[i]) - kq1 * v[i] - rl, (-vmax[i] - v[i]) / T_v - rv)
        up = row0 + 2 * r
        dn = up + 1
        C[up, :] = 0.0
        C[dn, :] = 0.0
        for j in range(nv):
            C[up, j] = Minv[i, j]
            C[dn, j] = Minv[i, j]
        C[up, sigma_col] = -1.0
        C[dn, sigma_col] = 1.0
        l[up] = -np.inf
        u[up] = hi + Minv_h[i]
        l[dn] = lo + Minv_h[i]
        u[dn] = np.inf
    return chosen
