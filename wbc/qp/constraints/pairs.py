"""The barrier of every skeleton pair within d_start, as rows of the torque QP (docs/theory.md, "QP mode").

For a pair with clearance c (m) and rate cdot = grad . v, the row asks

    cddot + k1 cdot + k2 (c - margin) >= -(1 - w(c)) a_relax,

an exponential control barrier function (velocity damper) that keeps c >= margin, written in the
torque tau with qdd = M^-1 (tau - h): cddot = grad . qdd + drift. The drift is
n . (a_a - a_b) + |v_t|^2 / d: the bias accelerations (J-dot v, from pinocchio's
computeJointJacobiansTimeVariation) of the two body-fixed collision points along the normal, plus
the turning of the normal with the tangential relative velocity v_t, plus the sliding of the
witness points along the segments (:func:`sliding_correction`). w(c) = smoothstep((d_start - c) /
band) relaxes the row by a_relax (m/s^2) where it switches on, so that it never binds at
c = d_start and the torque stays continuous when a pair becomes active. The rows share one slack.
"""
from __future__ import annotations

import numba
import numpy as np

from wbc.checks import positive
from wbc.collision.repulsion import smoothstep
from wbc.qp.constraints.base import Constraint


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def point_velocity_bias(J, dJ, support_row, v, x, out):  # pragma: no cover - compiled
    """Velocity v_x = out[0], bias acceleration a_x = out[1] (the acceleration at qdd = 0) of the
    world point x fixed on a body, and the body's angular velocity w = out[2] (out: (3, 3)), from
    pinocchio's world joint Jacobians J, their time derivative dJ (6, model.nv), the body's support
    row and the model velocity v: with (v_O, w) = J v and (a_O, alpha) = dJ v over the supporting
    columns, v_x = v_O + w x x and a_x = a_O + alpha x x + w x v_x. Returns out."""
    vo0 = vo1 = vo2 = w0 = w1 = w2 = ao0 = ao1 = ao2 = al0 = al1 = al2 = 0.0
    for k in range(v.shape[0]):
        if support_row[k]:
            vk = v[k]
            vo0 += J[0, k] * vk
            vo1 += J[1, k] * vk
            vo2 += J[2, k] * vk
            w0 += J[3, k] * vk
            w1 += J[4, k] * vk
            w2 += J[5, k] * vk
            ao0 += dJ[0, k] * vk
            ao1 += dJ[1, k] * vk
            ao2 += dJ[2, k] * vk
            al0 += dJ[3, k] * vk
            al1 += dJ[4, k] * vk
            al2 += dJ[5, k] * vk
    vx0 = vo0 + w1 * x[2] - w2 * x[1]
    vx1 = vo1 + w2 * x[0] - w0 * x[2]
    vx2 = vo2 + w0 * x[1] - w1 * x[0]
    out[0, 0], out[0, 1], out[0, 2] = vx0, vx1, vx2
    out[1, 0] = ao0 + al1 * x[2] - al2 * x[1] + w1 * vx2 - w2 * vx1
    out[1, 1] = ao1 + al2 * x[0] - al0 * x[2] + w2 * vx0 - w0 * vx2
    out[1, 2] = ao2 + al0 * x[1] - al1 * x[0] + w0 * vx1 - w1 * vx0
    out[2, 0], out[2, 1], out[2, 2] = w0, w1, w2
    return out


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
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


@numba.njit(cache=True, error_model="numpy")
def pair_rows(ends, points, scalars, grad, pair_index, joint_a, joint_b, J, dJ, support, v_model, v, k1, k2, margin,
              d_start, band, a_relax, G, l, u, slack_col, active):  # pragma: no cover
    """Fill one row of G (rows, n) over (qdd, s, sigma) and its bounds l, u per pair: grad . qdd
    + s >= b; inactive pairs get an empty row with l = -inf. The shared slack variable (column
    slack_col) enters every active row with +1.
    ends, points, scalars, grad, pair_index: the pair evaluator's arrays grouped by shape
    (:func:`wbc.collision.kernels.evaluate_pairs`: the segments' world end points and the pairs'
    segments for :func:`sliding_correction`, the witness points, parameters, distances, normals);
    joint_a, joint_b: the pairs' joints; J, dJ (6, model.nv), support, v_model: pinocchio's world
    joint Jacobians, their time derivative, the support rows and the model velocity
    (:func:`point_velocity_bias`)."""
    nv = v.shape[0]
    seg_A, seg_B = ends[0], ends[1]
    pa, pb, normal = points[0], points[1], points[2]
    sa, sb, d, clearance = scalars[0], scalars[1], scalars[2], scalars[3]
    pair_a, pair_b = pair_index[0], pair_index[1]
    kin_a = np.empty((3, 3))
    kin_b = np.empty((3, 3))
    for p in range(clearance.shape[0]):
        G[p, :] = 0.0
        u[p] = np.inf
        c = clearance[p]
        if c >= d_start:
            l[p] = -np.inf
            active[p] = False
            continue
        active[p] = True
        va, aa, wa = point_velocity_bias(J, dJ, support[joint_a[p]], v_model, pa[p], kin_a)
        vb, ab, wb = point_velocity_bias(J, dJ, support[joint_b[p]], v_model, pb[p], kin_b)
        n0, n1, n2 = normal[p, 0], normal[p, 1], normal[p, 2]
        r0, r1, r2 = va[0] - vb[0], va[1] - vb[1], va[2] - vb[2]
        rn = n0 * r0 + n1 * r1 + n2 * r2
        t0, t1, t2 = r0 - rn * n0, r1 - rn * n1, r2 - rn * n2
        drift = n0 * (aa[0] - ab[0]) + n1 * (aa[1] - ab[1]) + n2 * (aa[2] - ab[2])
        if d[p] > 1e-9:
            drift += (t0 * t0 + t1 * t1 + t2 * t2) / d[p]
            drift += sliding_correction(seg_A, seg_B, pair_a[p], pair_b[p], sa[p], sb[p], d[p], n0, n1, n2,
                                        t0 / d[p], t1 / d[p], t2 / d[p], wa, wb)
        cdot = 0.0
        for j in range(nv):
            cdot += grad[p, j] * v[j]
        w = smoothstep((d_start - c) / band)
        b = -drift - k1 * cdot - k2 * (c - margin) - (1.0 - w) * a_relax
        for j in range(nv):
            G[p, j] = grad[p, j]
        G[p, slack_col] = 1.0
        l[p] = b


class PairBarriers(Constraint):
    """One barrier row per skeleton pair (inactive pairs: an empty row with l = -inf).

    Args:
        robot: the robot.
        d_start: clearance (m) below which a pair gets its row.
        k1 (1/s), k2 (1/s^2), margin (m), band (m), a_relax (m/s^2): see the module docstring.
    """

    name = "pair_barriers"

    def __init__(self, robot, d_start: float, k1: float = 12.0, k2: float = 36.0, margin: float = 0.02,
                 band: float = 0.10, a_relax: float = 20.0):
        self.robot = robot
        self.d_start = float(d_start)
        self.k1, self.k2 = positive("k1", k1), positive("k2", k2)
        self.margin, self.band, self.a_relax = float(margin), positive("band", band), float(a_relax)
        self.rows = len(robot.skeleton.pairs)
        sk = robot.skeleton
        self._joint_a = sk.joint[sk.pair_index[:, 0]].copy()
        self._joint_b = sk.joint[sk.pair_index[:, 1]].copy()
        self.active = np.zeros(self.rows, dtype=np.bool_)  #: last tick: pairs with a row
        self._args: tuple = ()
        self._key: tuple = ()  # (ctx, state, G, l, u) the bound arguments were taken for

    def fill(self, state, ctx, G, l, u) -> None:
        """The pair rows at this state (see the module docstring); pinocchio's J-dot is computed
        only when a pair is within d_start."""
        r, k = state.pairs, state.min_pair
        if k < 0 or r.clearance[k] >= self.d_start:
            G[:] = 0.0
            l[:] = -np.inf
            u[:] = np.inf
            self.active[:] = False
            return
        dJ = state.dJ_model
        key = (ctx, state, G, l, u)
        if len(self._key) != 5 or any(a is not b for a, b in zip(self._key, key, strict=True)):
            self._key = key  # the arrays of one State and one QP keep their identity: bind them once
            ev = state.evaluator
            self._args = (ev.ends, ev.points, ev.scalars, r.grad, ev.pair_index, self._joint_a, self._joint_b,
                          state.J_model, dJ, self.robot.support, state.v_model, state.v, self.k1, self.k2,
                          self.margin, self.d_start, self.band, self.a_relax, G, l, u, ctx.slack, self.active)
        pair_rows(*self._args)
