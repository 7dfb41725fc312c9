"""The torque QP's assembly in one compiled call per tick (docs/theory.md, "QP mode").

A :class:`wbc.bound.Bound` of :func:`arguments` holds every array the library's rows are written
from and into: the State's (Cholesky factor L, nle, q, v, the joint placements and body motions,
the pair evaluator's arrays),
the problem's buffers (rows over qdd and over tau, box bounds, H, g, row keys) and the built-in
constraints' parameters (:class:`~wbc.qp.constraints.PairBarriers`,
:class:`~wbc.qp.constraints.JointLimits`, :class:`~wbc.qp.constraints.TorqueBounds`), bound once
per (State, problem), so a tick passes one handle instead of about sixty arrays.

:func:`assemble` writes the predicted acceleration qdd0 = M^-1 (tau0 + tau_ext - h), every pair
and joint row and the torque bounds, and checks tau0 against them, in one call;
:func:`form` writes the QP over x = (tau, slacks) and the rows' keys on the ticks where tau0 does
not solve it. The kernels are those of the constraints themselves (:func:`fill_pairs`,
:func:`joint_rows`, :func:`tighten`), so the rows are the same, bit for bit, as
the constraints' own ``fill`` writes them.
"""

from __future__ import annotations

import numba
import numpy as np

from wbc.linalg import cholesky_solve, forward
from wbc.qp.constraints.joints import joint_rows
from wbc.qp.constraints.pairs import fill_pairs
from wbc.qp.constraints.torque import tighten
from wbc.qp.feasibility import feasible

__all__ = ["arguments", "assemble", "form", "form_least", "from_least", "least_distance", "predict",
           "redundant", "row_keys", "to_torque"]


def arguments(qp, pairs, joints, limit, keyed, check, least) -> tuple:
    """The arguments :func:`assemble` and :func:`form` read from their :class:`wbc.bound.Bound`,
    in groups: ``qp`` (the State's L and nle, then the problem's lb, ub, lb0, ub0, h_eff, rhs,
    qdd0, G, lq, uq, H, g, C, l, u, keys and start), ``pairs`` (the largest d_start, whether the
    closest pairs are chosen, the written flag, then :meth:`PairBarriers.arguments
    <wbc.qp.constraints.PairBarriers.arguments>`), ``joints`` (:meth:`JointLimits.arguments
    <wbc.qp.constraints.JointLimits.arguments>`), ``limit`` (the torque limits (nv,)), ``keyed``
    (the pairs' and the joints' chosen rows, the first joint row, the skeleton's pairs:
    :func:`row_keys`), ``check`` (whether :func:`assemble` checks tau0) and ``least`` (None: the
    QP over x = (tau, slacks), :func:`to_torque`; or the arguments of :func:`least_distance`
    after the problem's: y, A, s0, scale, zlb, zub)."""
    return qp, pairs, joints, limit, keyed, check, least


@numba.njit(cache=True, error_model="numpy")
def predict(L, tau0, nle, tau_ext, h_eff, rhs, qdd0, lb, ub, lb0, ub0):  # pragma: no cover - compiled
    """h_eff = h - tau_ext, qdd0 = M^-1 (tau0 - h_eff) (M = L L^T; rhs is scratch), and the box
    bounds reset to lb0, ub0 (before the constraints tighten them)."""
    for i in range(tau0.shape[0]):
        h_eff[i] = nle[i] - tau_ext[i]
        rhs[i] = tau0[i] - h_eff[i]
    cholesky_solve(L, rhs, qdd0)
    for i in range(lb.shape[0]):
        lb[i] = lb0[i]
        ub[i] = ub0[i]


@numba.njit(cache=True, error_model="numpy")
def to_torque(G, l, u, Minv, h_eff, tau0, lb, ub, H, g, C, lt, ut, Mh):  # pragma: no cover - compiled
    """The QP in x = (tau, slacks): H[:nv, :nv] = M^-1, g[:nv] = -M^-1 tau0, and with
    qdd = M^-1 tau - M^-1 h_eff the rows C = [G_q M^-1, G_s], lt = l + G_q M^-1 h_eff (ut alike);
    Mh (nv,) is scratch. A row that every x within the box lb <= x <= ub meets (:func:`redundant`:
    no torque the drives can give reaches its bound this tick) is left empty (C = 0, lt = -inf,
    ut = inf): the feasible set, and so the optimum, are the same without it."""
    nv = tau0.shape[0]
    for i in range(nv):
        s = 0.0
        t = 0.0
        for j in range(nv):
            H[i, j] = Minv[i, j]
            s += Minv[i, j] * tau0[j]
            t += Minv[i, j] * h_eff[j]
        g[i] = -s
        Mh[i] = t
    for r in range(G.shape[0]):
        if l[r] == -np.inf and u[r] == np.inf:  # an inactive row: nothing to substitute
            for j in range(G.shape[1]):
                C[r, j] = 0.0
            lt[r] = l[r]
            ut[r] = u[r]
            continue
        shift = 0.0
        for j in range(nv):
            C[r, j] = 0.0
        for k in range(nv):  # row by row of M^-1 (contiguous), skipping G's zeros (a joint row has one entry)
            gk = G[r, k]
            if gk != 0.0:
                shift += gk * Mh[k]
                for j in range(nv):
                    C[r, j] += gk * Minv[k, j]
        for j in range(nv, G.shape[1]):
            C[r, j] = G[r, j]
        lt[r] = l[r] + shift
        ut[r] = u[r] + shift
        if redundant(C[r], lt[r], ut[r], lb, ub):
            for j in range(G.shape[1]):
                C[r, j] = 0.0
            lt[r] = -np.inf
            ut[r] = np.inf


@numba.njit(cache=True, error_model="numpy")
def least_distance(G, l, u, L, h_eff, tau0, lb, ub, g, C, lt, ut,  # pragma: no cover - compiled
                   y, A, s0, scale, zlb, zub):
    """The QP in least-distance coordinates z = (w, z_s): w = L^-1 u (nv,) with u = tau + A^T lambda
    the generalised force (M = L L^T), z_j = x_j / scale_j for the slack and force columns j >= nv
    (scale_j = 1 / sqrt(cost_j)), so that the cost 1/2 |u - tau0|^2_{M^-1} + sum cost_j/2 x_j^2 is
    1/2 |z|^2 + g^T z with g = (-L^-1 tau0, 0) and the Hessian is the identity (set once).

    qdd = L^-T w - M^-1 h_eff, so a row over (qdd, slacks) becomes C = [(L^-1 G_q^T)^T, G_s scale]
    (one forward substitution per row, from the row's first entry), lt = l + C_w . (L^-1 h_eff)
    (ut alike; y (nv,) holds L^-1 h_eff); the rows after G's are the torques,
    lb_i <= tau_i = L[i] w - sum_f A[f, i] lambda_f <= ub_i (the box of x: the drives' limits, 0
    on the unactuated coordinates), A (n, nv) the force basis of the columns s0 to s0 + n - 1. The
    box of z: w free, z_j within [lb_j, ub_j] / scale_j. Inactive rows (l = -inf, u = inf) stay
    empty."""
    nv, m, nf = tau0.shape[0], G.shape[0], A.shape[0]
    forward(L, h_eff, y)
    forward(L, tau0, g)
    for i in range(nv):
        g[i] = -g[i]
    for r in range(m):
        for j in range(C.shape[1]):
            C[r, j] = 0.0
        if l[r] == -np.inf and u[r] == np.inf:
            lt[r] = l[r]
            ut[r] = u[r]
            continue
        k0 = 0
        while k0 < nv and G[r, k0] == 0.0:
            k0 += 1
        shift = 0.0
        for i in range(k0, nv):  # (L^-1 G_q^T)_i, forward from the row's first entry
            s = G[r, i]
            for k in range(k0, i):
                s -= L[i, k] * C[r, k]
            C[r, i] = s / L[i, i]
            shift += C[r, i] * y[i]
        for j in range(nv, G.shape[1]):
            C[r, j] = G[r, j] * scale[j - nv]
        lt[r] = l[r] + shift
        ut[r] = u[r] + shift
    for i in range(nv):
        r = m + i
        for j in range(C.shape[1]):
            C[r, j] = 0.0
        for j in range(i + 1):
            C[r, j] = L[i, j]
        for f in range(nf):
            C[r, s0 + f] = -A[f, i] * scale[s0 - nv + f]
        lt[r] = lb[i]
        ut[r] = ub[i]
        zlb[i] = -np.inf
        zub[i] = np.inf
    for j in range(nv, zlb.shape[0]):
        zlb[j] = lb[j] / scale[j - nv]
        zub[j] = ub[j] / scale[j - nv]


@numba.njit(cache=True, error_model="numpy")
def redundant(c, lo, hi, lb, ub):  # pragma: no cover - compiled
    """Whether lo <= c x <= hi holds for every x in the box lb <= x <= ub (n,): the row's least and
    largest value over the box, sum_j min and max of c_j lb_j and c_j ub_j (a zero c_j adds
    nothing, whatever its bounds), lie within [lo, hi]."""
    least = 0.0
    most = 0.0
    for j in range(c.shape[0]):
        cj = c[j]
        if cj > 0.0:
            least += cj * lb[j]
            most += cj * ub[j]
        elif cj < 0.0:
            least += cj * ub[j]
            most += cj * lb[j]
    return least >= lo and most <= hi


@numba.njit(cache=True, error_model="numpy")
def row_keys(keys, pair_chosen, joint_chosen, joint_row0, pairs):  # pragma: no cover - compiled
    """What each row stands for this tick, for the active-set guesses: pair row r the pair
    pair_chosen[r] (-1: none), joint rows joint_row0 + 2r, + 1 the keys pairs + 2 joint_chosen[r]
    (upper) and + 1 (lower); the other rows keep theirs."""
    for r in range(pair_chosen.shape[0]):
        keys[r] = pair_chosen[r]
    for r in range(joint_chosen.shape[0]):
        keys[joint_row0 + 2 * r] = pairs + 2 * joint_chosen[r]
        keys[joint_row0 + 2 * r + 1] = pairs + 2 * joint_chosen[r] + 1


@numba.njit(cache=True, error_model="numpy")
def assemble(a, tau0, tau_ext, min_pair):  # pragma: no cover - compiled
    """One tick's rows over (qdd, slacks) and box bounds for the state, with the nominal torque
    tau0 (nv,) and the measured external torque tau_ext (nv,); min_pair: the State's closest pair
    (-1: none). Returns whether tau0 meets every row and bound (True without the check, when the
    caller checks after rows of its own)."""
    qp, pairs, joints, limit, keyed, check, least = a.args
    L, nle, lb, ub, lb0, ub0, h_eff, rhs, qdd0, G, lq, uq, H, g, C, l, u, keys, start = qp
    predict(L, tau0, nle, tau_ext, h_eff, rhs, qdd0, lb, ub, lb0, ub0)
    fill_pairs(min_pair, *pairs)
    joint_rows(*joints)
    tighten(lb, ub, limit)
    if not check:
        return True
    return feasible(tau0, qdd0, G, lq, uq, lb, ub)


@numba.njit(cache=True, error_model="numpy")
def form(a, tau0, Minv):  # pragma: no cover - compiled
    """The QP over x = (tau, slacks) from the assembled rows (:func:`to_torque`, M^-1 (nv, nv)),
    each row's key (:func:`row_keys`) and the guesses' start point (tau0, 0)."""
    qp, pairs, joints, limit, keyed, check, least = a.args
    L, nle, lb, ub, lb0, ub0, h_eff, rhs, qdd0, G, lq, uq, H, g, C, l, u, keys, start = qp
    to_torque(G, lq, uq, Minv, h_eff, tau0, lb, ub, H, g, C, l, u, rhs)
    row_keys(keys, *keyed)
    for i in range(tau0.shape[0]):
        start[i] = tau0[i]


@numba.njit(cache=True, error_model="numpy")
def form_least(a, tau0):  # pragma: no cover - compiled
    """The QP in least-distance coordinates from the assembled rows (:func:`least_distance`: a
    floating base), each row's key (:func:`row_keys`) and the guesses' start point (L^-1 tau0, 0)."""
    qp, pairs, joints, limit, keyed, check, least = a.args
    L, nle, lb, ub, lb0, ub0, h_eff, rhs, qdd0, G, lq, uq, H, g, C, l, u, keys, start = qp
    least_distance(G, lq, uq, L, h_eff, tau0, lb, ub, g, C, l, u, *least)
    row_keys(keys, *keyed)
    for i in range(tau0.shape[0]):
        start[i] = -g[i]


@numba.njit(cache=True, error_model="numpy")
def from_least(z, L, A, s0, scale, x):  # pragma: no cover - compiled
    """x = (tau, slacks) (n,) of the least-distance z (:func:`least_distance`): x_j = scale_j z_j
    after tau, tau = L w - A^T lambda (w = z[:nv], lambda the force columns s0 on)."""
    nv, nf = L.shape[0], A.shape[0]
    for j in range(nv, x.shape[0]):
        x[j] = scale[j - nv] * z[j]
    for i in range(nv):
        s = 0.0
        for k in range(i + 1):
            s += L[i, k] * z[k]
        for f in range(nf):
            s -= A[f, i] * x[s0 + f]
        x[i] = s
