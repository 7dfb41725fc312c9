"""The barrier of every skeleton pair within d_start, as rows of the torque QP (docs/theory.md, "QP mode").

For a pair with clearance c (m) and rate cdot = grad . v, the row asks

    cddot + k1 cdot + k2 (c - margin) >= -(1 - w(c)) a_relax,

an exponential control barrier function (velocity damper) that keeps c >= margin, written in the
torque tau with qdd = M^-1 (tau - h): cddot = grad . qdd + drift. The drift is
n . (a_a - a_b) + |v_t|^2 / d: the bias accelerations (J-dot v, from the body motions that
pinocchio's nonLinearEffects computes anyway) of the two body-fixed collision points along the normal, plus
the turning of the normal with the tangential relative velocity v_t, plus the sliding of the
witness points along the segments (:func:`sliding_correction`). w(c) = smoothstep((d_start - c) /
band) relaxes the row by a_relax (m/s^2) where it switches on, so that it never binds at
c = d_start and the torque stays continuous when a pair becomes active. A robot pair that rests
closer than twice the margin at the neutral posture keeps :data:`MARGIN_SHARE` of its neutral
clearance instead (dual Panda's wrist links rest 12 mm apart: a 20 mm margin pushed them apart from
the first tick, and the oscillation watch took it for an oscillation). Each pair's band is at most
:data:`BAND_SHARE` of its d_start, so that the barrier is whole well before contact (with the
default 0.10 m band and the generated robots' 0.10 m d_start it reached full strength only at
c = 0, and iCub's forearm was pushed into its torso in 14 of 200 pushes its drives resist). The
rows share one slack, the constraint's own.
"""
from __future__ import annotations

import numba
import numpy as np

from wbc.checks import integer, positive, scalar
from wbc.collision.config import PairConfig
from wbc.collision.layout import CLEARANCE, DISTANCE, NORMAL, PA, PB, SA, SB, SIDE_A, SIDE_B
from wbc.collision.repulsion import smoothstep, witness_velocity
from wbc.qp.constraints.base import Constraint

#: the largest share of a pair's d_start that its switch-on band may take
BAND_SHARE = 1.0 / 3.0
#: the largest share of a robot pair's clearance at the neutral posture that its margin may take
MARGIN_SHARE = 0.5


def resting_margins(robot, margin: float) -> np.ndarray:
    """(pairs,) margin (m) for each skeleton pair, or MARGIN_SHARE of a robot pair's clearance at
    the neutral posture where that is less (``robot.neutral_clearance()``): a pair that rests
    inside the margin is not pushed apart at rest. The torque QP's margins and the velocity
    damper's d_security per pair (:class:`wbc.kinematic.SkeletonDamper`)."""
    out = np.full(len(robot.skeleton.pairs), float(margin))
    own = ~robot.skeleton.external_pairs
    out[own] = np.minimum(margin, MARGIN_SHARE * robot.neutral_clearance()[own])
    return out


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def point_velocity_bias(X, V, Agf, gravity, j, x, out):  # pragma: no cover - compiled
    """Velocity v_x = out[0], bias acceleration a_x = out[1] (the acceleration at qdd = 0) of the
    world point x fixed on body j, and the body's angular velocity w = out[2], all in world axes
    (out: (3, 3)). From pinocchio: the placement X[j] (R column-major, then o), the body's spatial
    velocity V[j] = (v, w) and acceleration minus gravity Agf[j] (its own frame, as
    nonLinearEffects leaves them in data.v and data.a_gf), and the gravity vector (m/s^2, world).
    With r = R^T (x - o), a = Agf[j] + (R^T gravity, 0): v_x = R (v + w x r) and
    a_x = R (a_lin + alpha x r + w x (v + w x r)). Returns out."""
    r00, r10, r20, r01, r11, r21, r02, r12, r22 = (X[j, 0], X[j, 1], X[j, 2], X[j, 3], X[j, 4], X[j, 5], X[j, 6],
                                                   X[j, 7], X[j, 8])
    d0, d1, d2 = x[0] - X[j, 9], x[1] - X[j, 10], x[2] - X[j, 11]
    p0 = r00 * d0 + r10 * d1 + r20 * d2  # r = R^T (x - o)
    p1 = r01 * d0 + r11 * d1 + r21 * d2
    p2 = r02 * d0 + r12 * d1 + r22 * d2
    g0, g1, g2 = gravity[0], gravity[1], gravity[2]
    w0, w1, w2 = V[j, 3], V[j, 4], V[j, 5]
    u0 = V[j, 0] + w1 * p2 - w2 * p1  # the point's velocity, body axes
    u1 = V[j, 1] + w2 * p0 - w0 * p2
    u2 = V[j, 2] + w0 * p1 - w1 * p0
    al0, al1, al2 = Agf[j, 3], Agf[j, 4], Agf[j, 5]
    a0 = Agf[j, 0] + r00 * g0 + r10 * g1 + r20 * g2 + al1 * p2 - al2 * p1 + w1 * u2 - w2 * u1
    a1 = Agf[j, 1] + r01 * g0 + r11 * g1 + r21 * g2 + al2 * p0 - al0 * p2 + w2 * u0 - w0 * u2
    a2 = Agf[j, 2] + r02 * g0 + r12 * g1 + r22 * g2 + al0 * p1 - al1 * p0 + w0 * u1 - w1 * u0
    out[0, 0] = r00 * u0 + r01 * u1 + r02 * u2
    out[0, 1] = r10 * u0 + r11 * u1 + r12 * u2
    out[0, 2] = r20 * u0 + r21 * u1 + r22 * u2
    out[1, 0] = r00 * a0 + r01 * a1 + r02 * a2
    out[1, 1] = r10 * a0 + r11 * a1 + r12 * a2
    out[1, 2] = r20 * a0 + r21 * a1 + r22 * a2
    out[2, 0] = r00 * w0 + r01 * w1 + r02 * w2
    out[2, 1] = r10 * w0 + r11 * w1 + r12 * w2
    out[2, 2] = r20 * w0 + r21 * w1 + r22 * w2
    return out


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def sliding_correction(A, B, ia, ib, sa, sb, d, n0, n1, n2, nd0, nd1, nd2, ra, rb):  # pragma: no cover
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
    (1/s); ra, rb (3,): the time derivatives of the segments' direction vectors B - A (m/s), w x (B -
    A) for a robot segment turning at w, the end points' velocity difference for an external one."""
    a0, a1, a2 = B[ia, 0] - A[ia, 0], B[ia, 1] - A[ia, 1], B[ia, 2] - A[ia, 2]
    b0, b1, b2 = B[ib, 0] - A[ib, 0], B[ib, 1] - A[ib, 1], B[ib, 2] - A[ib, 2]
    na = n0 * a0 + n1 * a1 + n2 * a2
    nb = n0 * b0 + n1 * b1 + n2 * b2
    # Hessian of d = |e|, e = (A_a + s a) - (A_b + t b): (I - n n^T) / d in the directions a, -b
    hss = (a0 * a0 + a1 * a1 + a2 * a2 - na * na) / d
    htt = (b0 * b0 + b1 * b1 + b2 * b2 - nb * nb) / d
    hst = -(a0 * b0 + a1 * b1 + a2 * b2 - na * nb) / d
    # g = d/dt (n . a, -n . b) at fixed s, t
    ra0, ra1, ra2 = ra[0], ra[1], ra[2]
    rb0, rb1, rb2 = rb[0], rb[1], rb[2]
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


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _direction_rate(A, B, s, w, seg_vel, out):  # pragma: no cover - compiled
    """out (3,) = d/dt (B[s] - A[s]): w x (B - A) for the body's angular velocity w, plus the end
    points' velocity difference (external segments; zero for the robot's own)."""
    e0, e1, e2 = B[s, 0] - A[s, 0], B[s, 1] - A[s, 1], B[s, 2] - A[s, 2]
    out[0] = w[1] * e2 - w[2] * e1 + seg_vel[1, s, 0] - seg_vel[0, s, 0]
    out[1] = w[2] * e0 - w[0] * e2 + seg_vel[1, s, 1] - seg_vel[0, s, 1]
    out[2] = w[0] * e1 - w[1] * e0 + seg_vel[1, s, 2] - seg_vel[0, s, 2]
    return out


@numba.njit(cache=True, error_model="numpy")
def pair_rows(ends, points, scalars, grad, pair_index, joint_a, joint_b, X, V, Agf, gravity, v, seg_vel, a_obstacle,
              k1, k2, margin, d_start, band, a_relax, G, l, u, slack_col, chosen, active, work):  # pragma: no cover
    """Fill row r of G (rows, n) over (qdd, s, sigma) and its bounds l, u for the pair chosen[r]
    (rows,): grad . qdd + s >= b; a row whose pair is beyond its d_start (P,), or chosen[r] = -1,
    is empty with l = -inf. The shared slack variable (column slack_col) enters every active row
    with +1; active (P,) marks the pairs given a row.
    ends, points, scalars, grad, pair_index: the pair evaluator's arrays grouped by shape
    (:func:`wbc.collision.kernels.evaluate_pairs`: the segments' world end points and the pairs'
    segments for :func:`sliding_correction`, the witness points, parameters, distances, normals);
    joint_a, joint_b: the pairs' joints; X, V, Agf, gravity: pinocchio's joint placements, body
    velocities and accelerations minus gravity after nonLinearEffects, and the gravity vector
    (:func:`point_velocity_bias`). seg_vel (2, segments, 3): the end-point velocities of external
    segments (m/s; zero for the robot's), whose witness points move with them (their part of
    c-dot and of the tangential velocity); a_obstacle (P,): the bound on an external's unknown
    acceleration along the normal (m/s^2; 0 for the robot's own pairs), taken at its worst,
    towards the robot, in the drift. work (4, 3, 3): scratch."""
    nv = v.shape[0]
    seg_A, seg_B = ends[SIDE_A], ends[SIDE_B]
    pa, pb, normal = points[PA], points[PB], points[NORMAL]
    sa, sb, d, clearance = scalars[SA], scalars[SB], scalars[DISTANCE], scalars[CLEARANCE]
    pair_a, pair_b = pair_index[SIDE_A], pair_index[SIDE_B]
    kin_a, kin_b = work[0], work[1]
    ext_a, ext_b, rate_a, rate_b = work[2, 0], work[2, 1], work[2, 2], work[3, 0]
    for r in range(chosen.shape[0]):
        p = chosen[r]
        if p < 0 or clearance[p] >= d_start[p]:
            if p >= 0:
                active[p] = False
            if l[r] != -np.inf:  # rows written, or never filled
                G[r, :] = 0.0
                u[r] = np.inf
                l[r] = -np.inf
            continue
        c = clearance[p]
        G[r, :] = 0.0
        u[r] = np.inf
        active[p] = True
        va, aa, wa = point_velocity_bias(X, V, Agf, gravity, joint_a[p], pa[p], kin_a)
        vb, ab, wb = point_velocity_bias(X, V, Agf, gravity, joint_b[p], pb[p], kin_b)
        witness_velocity(seg_vel, pair_a[p], sa[p], ext_a)
        witness_velocity(seg_vel, pair_b[p], sb[p], ext_b)
        n0, n1, n2 = normal[p, 0], normal[p, 1], normal[p, 2]
        r0, r1, r2 = va[0] + ext_a[0] - vb[0] - ext_b[0], va[1] + ext_a[1] - vb[1] - ext_b[1], \
            va[2] + ext_a[2] - vb[2] - ext_b[2]
        rn = n0 * r0 + n1 * r1 + n2 * r2
        t0, t1, t2 = r0 - rn * n0, r1 - rn * n1, r2 - rn * n2
        drift = n0 * (aa[0] - ab[0]) + n1 * (aa[1] - ab[1]) + n2 * (aa[2] - ab[2]) - a_obstacle[p]
        if d[p] > 1e-9:
            drift += (t0 * t0 + t1 * t1 + t2 * t2) / d[p]
            drift += sliding_correction(seg_A, seg_B, pair_a[p], pair_b[p], sa[p], sb[p], d[p], n0, n1, n2,
                                        t0 / d[p], t1 / d[p], t2 / d[p],
                                        _direction_rate(seg_A, seg_B, pair_a[p], wa, seg_vel, rate_a),
                                        _direction_rate(seg_A, seg_B, pair_b[p], wb, seg_vel, rate_b))
        cdot = n0 * (ext_a[0] - ext_b[0]) + n1 * (ext_a[1] - ext_b[1]) + n2 * (ext_a[2] - ext_b[2])
        for j in range(nv):
            cdot += grad[p, j] * v[j]
        w = smoothstep((d_start[p] - c) / band[p])
        b = -drift - k1 * cdot - k2 * (c - margin[p]) - (1.0 - w) * a_relax
        for j in range(nv):
            G[r, j] = grad[p, j]
        G[r, slack_col] = 1.0
        l[r] = b


@numba.njit(cache=True, error_model="numpy")
def choose_pairs(clearance, d_start, chosen, active):  # pragma: no cover - compiled
    """chosen (K,) = the pairs within their d_start (P,), all of them in index order if there are
    at most K, else the K of smallest clearance in order of clearance (ties by index); -1 pads;
    active (P,) cleared. Allocates nothing: the K best so far are kept sorted in chosen."""
    K = chosen.shape[0]
    n = 0
    for p in range(clearance.shape[0]):
        active[p] = False
        if clearance[p] < d_start[p]:
            n += 1
    if K == 0:
        return
    if n <= K:
        k = 0
        for p in range(clearance.shape[0]):
            if clearance[p] < d_start[p]:
                chosen[k] = p
                k += 1
        for r in range(k, K):
            chosen[r] = -1
        return
    k = 0  # the K smallest so far, sorted (insertion: K is small beside the pairs)
    for p in range(clearance.shape[0]):
        c = clearance[p]
        if not c < d_start[p] or (k == K and not c < clearance[chosen[K - 1]]):
            continue
        r = k if k < K else K - 1
        while r > 0 and c < clearance[chosen[r - 1]]:
            chosen[r] = chosen[r - 1]
            r -= 1
        chosen[r] = p
        if k < K:
            k += 1


@numba.njit(cache=True, error_model="numpy")
def fill_pairs(min_pair, d_max, select, written, ends, points, scalars, grad, pair_index, joint_a, joint_b, X, V, Agf,
               gravity, v, seg_vel, a_obstacle, k1, k2, margin, d_start, band, a_relax, G, l, u, slack_col, chosen,
               active, work):  # pragma: no cover - compiled
    """The pair rows of one tick: none within d_max (the largest d_start) of the closest pair
    min_pair (-1: none), the rows emptied once (written[0] says whether they hold values); else
    (with select: the closest pairs chosen, :func:`choose_pairs`) :func:`pair_rows`."""
    if min_pair < 0 or scalars[CLEARANCE][min_pair] >= d_max:
        if written[0]:
            G[:] = 0.0
            l[:] = -np.inf
            u[:] = np.inf
            active[:] = False
            written[0] = False
        return
    written[0] = True
    if select:
        choose_pairs(scalars[CLEARANCE], d_start, chosen, active)
    pair_rows(ends, points, scalars, grad, pair_index, joint_a, joint_b, X, V, Agf, gravity, v, seg_vel, a_obstacle, k1,
              k2, margin, d_start, band, a_relax, G, l, u, slack_col, chosen, active, work)


class PairBarriers(Constraint):
    """One barrier row per skeleton pair (inactive pairs: an empty row with l = -inf).

    Args:
        robot: the robot.
        pairs: the :class:`wbc.collision.config.PairConfig` of the robot's pairs: a pair gets its
            row below its ``d_start`` (m of clearance, finite and >= 0; the controller's gives each
            pair the largest d_start of its avoidance tasks).
        k1 (1/s), k2 (1/s^2), margin (m), band (m), a_relax (m/s^2): see the module docstring; k1, k2
            and band > 0, margin and a_relax >= 0 (each ValueError names the argument).
        max_rows: None (a row per pair, row p for pair p) or K: K rows, each tick for the K pairs of
            smallest clearance within their d_start (:func:`choose_pairs`; ``chosen`` maps rows to
            pairs), so the QP's size follows the active pairs.

    Pairs with an external capsule (:class:`wbc.External`) add the capsule's motion to c-dot and
    bound its unknown acceleration by its ``max_acceleration`` (:func:`pair_rows`).
    """

    name = "pair_barriers"
    slacks = 1

    def __init__(self, robot, pairs: PairConfig, k1: float = 12.0, k2: float = 36.0, margin: float = 0.02,
                 band: float = 0.10, a_relax: float = 20.0, max_rows: int | None = None):
        self.robot = robot
        sk = robot.skeleton
        P = len(sk.pairs)
        if not (isinstance(pairs, PairConfig) and pairs.pairs == P and np.all(np.isfinite(pairs.d_start))
                and np.all(pairs.d_start >= 0)):
            raise ValueError(f"pairs must be a wbc.collision.config.PairConfig of the robot's {P} pairs with "
                             f"d_start finite and >= 0 (m), got {pairs!r}")
        d = np.array(pairs.d_start)  # writable: the compiled kernels take the same array type as before
        max_rows = P if max_rows is None else integer("max_rows (QPSettings.pair_rows)", max_rows, 0)
        self.rows = min(P, max_rows)
        #: (rows,) the pair of each row this tick (-1: none); the identity when every pair has its row
        self.chosen = np.arange(self.rows, dtype=np.int64)
        self._select = self.rows < P
        self.d_start = d  #: (pairs,) the clearance (m) below which each pair has its row
        self._d_max = float(d.max()) if P else 0.0
        self.k1, self.k2 = positive("k1", k1), positive("k2", k2)
        margin, band = scalar("margin", margin), positive("band", band)
        #: (pairs,) each pair's margin (m): margin, or MARGIN_SHARE of a robot pair's neutral clearance
        self.margins = resting_margins(robot, margin)
        #: (pairs,) each pair's switch-on band (m): band, or BAND_SHARE of a shorter d_start
        self.bands = np.minimum(band, BAND_SHARE * d)
        self.a_relax = scalar("a_relax", a_relax)
        self._joint_a = sk.joint[sk.pair_index[:, 0]].copy()
        self._joint_b = sk.joint[sk.pair_index[:, 1]].copy()
        #: (pairs,) the bound (m/s^2) on an external capsule's acceleration, 0 for the robot's own pairs
        self.a_obstacle = np.zeros(P)
        for p, ext in sk.pair_externals():
            self.a_obstacle[p] = ext.max_acceleration
        self.active = np.zeros(P, dtype=np.bool_)  #: last tick: pairs with a row
        #: whether the rows hold values (cleared once on the first tick without an active pair)
        self.written = np.ones(1, dtype=np.bool_)
        self._gravity = np.array(robot.model.gravity.linear, dtype=float)
        self._work = np.zeros((4, 3, 3))  # pair_rows' scratch

    @property
    def d_max(self) -> float:
        """The largest d_start (m): no row without a pair closer than that."""
        return self._d_max

    def fill(self, state, ctx, G, l, u) -> None:
        """The pair rows at this state (see the module docstring), when a pair is within its d_start."""
        _ = state.body_motions  # computed this tick (with h), into the arrays bound below
        fill_pairs(state.min_pair, self._d_max, self._select, self.written, *self.bound_arguments(state, ctx, G, l, u))

    def arguments(self, state, ctx, G, l, u) -> tuple:
        """The arguments of :func:`pair_rows` (the body motions those of this tick, with h)."""
        ev, (V, Agf) = state.evaluator, state.body_motions
        return (ev.ends, ev.points, ev.scalars, state.pairs.grad, ev.pair_index, self._joint_a, self._joint_b,
                state.placements, V, Agf, self._gravity, state.v, self.robot.skeleton.velocity, self.a_obstacle,
                self.k1, self.k2, self.margins, self.d_start, self.bands, self.a_relax, G, l, u, ctx.slack, self.chosen,
                self.active, self._work)
