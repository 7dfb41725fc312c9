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

from wbc.linalg import cholesky_solve
from wbc.qp.constraints.joints import joint_rows
from wbc.qp.constraints.pairs import fill_pairs
from wbc.qp.constraints.torque import tighten
from wbc.qp.feasibility import feasible

__all__ = ["arguments", "assemble", "forces", "form", "predict", "redundant", "row_keys", "to_torque"]


def arguments(qp, pairs, joints, limit, keyed, check, contacts) -> tuple:
    """The arguments :func:`assemble` and :func:`form` read from their :class:`wbc.bound.Bound`,
    in groups: ``qp`` (the State's L and nle, then the problem's lb, ub, lb0, ub0, h_eff, rhs,
    qdd0, G, lq, uq, H, g, C, l, u, keys and start), ``pairs`` (the largest d_start, whether the
    closest pairs are chosen, the written flag, then :meth:`PairBarriers.arguments
    <wbc.qp.constraints.PairBarriers.arguments>`), ``joints`` (:meth:`JointLimits.arguments
    <wbc.qp.constraints.JointLimits.arguments>`), ``limit`` (the torque limits (nv,)), ``keyed``
    (the pairs' and the joints' chosen rows, the first joint row, the skeleton's pairs:
    :func:`row_keys`), ``check`` (whether :func:`assemble` checks tau0) and ``contacts`` (the
    contact forces' basis A (n, nv), their first column s0, K (nv, n) scratch and their costs wf
    (n,): :func:`to_torque`; n = 0 on a fully actuated robot)."""
    return qp, pairs, joints, limit, keyed, check, contacts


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
def to_torque(G, l, u, Minv, h_eff, tau0, lb, ub, H, g, C, lt, ut, Mh, A, s0, K, wf):  # pragma: no cover - compiled
    """The QP in x = (tau, slacks): H[:nv, :nv] = M^-1, g[:nv] = -M^-1 tau0, and with
    qdd = M^-1 tau - M^-1 h_eff the rows C = [G_q M^-1, G_s], lt = l + G_q M^-1 h_eff (ut alike);
    Mh (nv,) is scratch. A row that every x within the box lb <= x <= ub meets (:func:`redundant`:
    no torque the drives can give reaches its bound this tick) is left empty (C = 0, lt = -inf,
    ut = inf): the feasible set, and so the optimum, are the same without it.

    Contact forces (a floating base, :mod:`wbc.qp.constraints.contacts`): the n columns s0 to
    s0 + n - 1 of x are lambda, whose generalised force is A^T lambda (A (n, nv)), so
    qdd = M^-1 (tau + A^T lambda - h_eff): each row's force columns add G_q K, K = M^-1 A^T (nv, n,
    scratch), and the cost 1/2 (tau + A^T lambda - tau0)^T M^-1 (.) + 1/2 wf lambda^2 has
    H[:nv, F] = K, H[F, F] = A K + diag(wf), g[F] = -K^T tau0 (n = 0: none)."""
    nv, nf = tau0.shape[0], A.shape[0]
    for i in range(nv):
        s = 0.0
        t = 0.0
        for j in range(nv):
            H[i, j] = Minv[i, j]
            s += Minv[i, j] * tau0[j]
            t += Minv[i, j] * h_eff[j]
        g[i] = -s
        Mh[i] = t
    if nf:
        forces(Minv, A, tau0, s0, wf, K, H, g)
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
        for j in range(nv, G.shape[1]):
            C[r, j] = G[r, j]
        for k in range(nv):  # row by row of M^-1 (contiguous), skipping G's zeros (a joint row has one entry)
            gk = G[r, k]
            if gk != 0.0:
                shift += gk * Mh[k]
                for j in range(nv):
                    C[r, j] += gk * Minv[k, j]
                for f in range(nf):
                    C[r, s0 + f] += gk * K[k, f]
        lt[r] = l[r] + shift
        ut[r] = u[r] + shift
        if redundant(C[r], lt[r], ut[r], lb, ub):
            for j in range(G.shape[1]):
                C[r, j] = 0.0
            lt[r] = -np.inf
            ut[r] = np.inf


@numba.njit(cache=True, error_model="numpy")
def forces(Minv, A, tau0, s0, wf, K, H, g):  # pragma: no cover - compiled
    """The contact forces' part of :func:`to_torque`'s cost: K = M^-1 A^T (skipping A's zeros: a
    sole's basis touches the base's and its leg's columns), H[:nv, F] = H[F, :nv]^T = K,
    H[F, F] = A K + diag(wf), g[F] = -K^T tau0 (F the columns s0 to s0 + n - 1)."""
    nv, nf = Minv.shape[0], A.shape[0]
    for i in range(nv):
        for f in range(nf):
            K[i, f] = 0.0
    for f in range(nf):
        for j in range(nv):
            a = A[f, j]
            if a != 0.0:
                for i in range(nv):  # M^-1 is symmetric: row j is column j
                    K[i, f] += Minv[j, i] * a
    for f in range(nf):
        s = 0.0
        for i in range(nv):
            H[i, s0 + f] = K[i, f]
            H[s0 + f, i] = K[i, f]
            s += K[i, f] * tau0[i]
        g[s0 + f] = -s
        for f2 in range(f, nf):
            s = 0.0
            for j in range(nv):
                a = A[f, j]
                if a != 0.0:
                    s += a * K[j, f2]
            if f2 == f:
                s += wf[f]
            H[s0 + f, s0 + f2] = s
            H[s0 + f2, s0 + f] = s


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
    qp, pairs, joints, limit, keyed, check, contacts = a.args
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
    qp, pairs, joints, limit, keyed, check, contacts = a.args
    L, nle, lb, ub, lb0, ub0, h_eff, rhs, qdd0, G, lq, uq, H, g, C, l, u, keys, start = qp
    to_torque(G, lq, uq, Minv, h_eff, tau0, lb, ub, H, g, C, l, u, rhs, *contacts)
    row_keys(keys, *keyed)
    for i in range(tau0.shape[0]):
        start[i] = tau0[i]
