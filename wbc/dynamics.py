"""Compiled rigid-body dynamics terms of a tick: mass matrix, gravity torque, their reduction to
the robot's independent coordinates, and the Cholesky factor of the mass matrix.

From the joint placements and world joint Jacobians of :mod:`wbc.kinematics`, the composite
inertia of every subtree is accumulated in world coordinates (mass m, first moment h = m c and
rotational inertia about the world origin I_O). With J_i the world twist of joint i,
M[i, j] = J_j . (I^c_i J_i) for j an ancestor of i (the composite-rigid-body algorithm written in
the world frame) and g_i = -(m J_i,lin . gvec + J_i,ang . (h x gvec)) over the subtree of i. With
q_model = S q (S as triplets k, j, S[k, j]) the robot's quantities are M = S^T M_m S and
g = S^T g_m, and M = L L^T is factorised once per tick; tasks use L for M^-1 products.

pinocchio computes the same M (``crba``) and g (``computeGeneralizedGravity``); tests check this
kernel against both. It exists because each call into pinocchio or numpy costs 2-10 us on these
machines inside a control loop, and one compiled call that reuses the tick's kinematics costs less.
"""

from __future__ import annotations

import numba
import numpy as np


class Inertias:
    """Constant body data of a pinocchio model for :func:`dynamics`: mass (njoints,) kg, centre of
    mass in the joint frame (njoints, 3) m, rotational inertia about it in the joint frame
    (njoints, 3, 3) kg m^2, and the gravity vector (3,) m/s^2; plus scratch arrays."""

    def __init__(self, model):
        nj = model.njoints
        self.mass = np.array([model.inertias[i].mass for i in range(nj)])
        self.lever = np.array([model.inertias[i].lever for i in range(nj)])
        self.inertia = np.array([model.inertias[i].inertia for i in range(nj)])
        self.gravity = np.array(model.gravity.linear, dtype=float)
        self.scratch = (np.zeros(nj), np.zeros((nj, 3)), np.zeros((nj, 3, 3)),
                        np.zeros((model.nv, model.nv)), np.zeros(model.nv))


@numba.njit(cache=True, inline="always")
def _body_inertia(oR, op, lever, inertia, m, i, IO):  # pragma: no cover - compiled
    """World first moment h = m c (3-tuple) of body i, and its rotational inertia about the world
    origin written into IO (3, 3): R I R^T + m (|c|^2 1 - c c^T)."""
    c0 = op[i, 0] + oR[i, 0, 0] * lever[i, 0] + oR[i, 0, 1] * lever[i, 1] + oR[i, 0, 2] * lever[i, 2]
    c1 = op[i, 1] + oR[i, 1, 0] * lever[i, 0] + oR[i, 1, 1] * lever[i, 1] + oR[i, 1, 2] * lever[i, 2]
    c2 = op[i, 2] + oR[i, 2, 0] * lever[i, 0] + oR[i, 2, 1] * lever[i, 1] + oR[i, 2, 2] * lever[i, 2]
    cc = c0 * c0 + c1 * c1 + c2 * c2
    for r in range(3):  # row r of R I, then row r of (R I) R^T; the upper triangle mirrors it below
        x0 = oR[i, r, 0] * inertia[i, 0, 0] + oR[i, r, 1] * inertia[i, 1, 0] + oR[i, r, 2] * inertia[i, 2, 0]
        x1 = oR[i, r, 0] * inertia[i, 0, 1] + oR[i, r, 1] * inertia[i, 1, 1] + oR[i, r, 2] * inertia[i, 2, 1]
        x2 = oR[i, r, 0] * inertia[i, 0, 2] + oR[i, r, 1] * inertia[i, 1, 2] + oR[i, r, 2] * inertia[i, 2, 2]
        for s in range(r, 3):
            IO[r, s] = x0 * oR[i, s, 0] + x1 * oR[i, s, 1] + x2 * oR[i, s, 2]
    # add m (|c|^2 1 - c c^T) and mirror the upper triangle
    IO[0, 0] += m * (cc - c0 * c0)
    IO[1, 1] += m * (cc - c1 * c1)
    IO[2, 2] += m * (cc - c2 * c2)
    IO[0, 1] -= m * c0 * c1
    IO[0, 2] -= m * c0 * c2
    IO[1, 2] -= m * c1 * c2
    IO[1, 0], IO[2, 0], IO[2, 1] = IO[0, 1], IO[0, 2], IO[1, 2]
    return m * c0, m * c1, m * c2


@numba.njit(cache=True, inline="always")
def _inertia_times(m, hx, hy, hz, IO, vx, vy, vz, wx, wy, wz):  # pragma: no cover - compiled
    """The spatial inertia (m, h, I_O) at the world origin applied to the motion [v; w]:
    [m v - h x w; h x v + I_O w] (linear first)."""
    return (m * vx - (hy * wz - hz * wy),
            m * vy - (hz * wx - hx * wz),
            m * vz - (hx * wy - hy * wx),
            hy * vz - hz * vy + IO[0, 0] * wx + IO[0, 1] * wy + IO[0, 2] * wz,
            hz * vx - hx * vz + IO[1, 0] * wx + IO[1, 1] * wy + IO[1, 2] * wz,
            hx * vy - hy * vx + IO[2, 0] * wx + IO[2, 1] * wy + IO[2, 2] * wz)


@numba.njit(cache=True)
def dynamics(oR, op, J, parents, iq, mass, lever, inertia, gvec, S_k, S_j, S_v, v,
             cm, ch, cI, Mm, gm, M, g, L):  # pragma: no cover - compiled
    """Fill M (nv, nv), g (nv,) and L (M = L L^T) in independent coordinates; cm, ch, cI, Mm, gm
    are scratch (composite masses, first moments, inertias about the origin; model M and g).
    Returns the kinetic energy 1/2 v^T M v (J)."""
    nj = parents.shape[0]
    cm[:] = 0.0
    ch[:] = 0.0
    cI[:] = 0.0
    Mm[:] = 0.0
    for i in range(1, nj):
        ch[i, 0], ch[i, 1], ch[i, 2] = _body_inertia(oR, op, lever, inertia, mass[i], i, cI[i])
        cm[i] = mass[i]
    for i in range(nj - 1, 1, -1):
        p = parents[i]
        if p > 0:
            cm[p] += cm[i]
            for r in range(3):
                ch[p, r] += ch[i, r]
                for s in range(3):
                    cI[p, r, s] += cI[i, r, s]
    gx, gy, gz = gvec[0], gvec[1], gvec[2]
    for i in range(1, nj):
        ci = iq[i]
        vx, vy, vz = J[0, ci], J[1, ci], J[2, ci]
        wx, wy, wz = J[3, ci], J[4, ci], J[5, ci]
        m = cm[i]
        hx, hy, hz = ch[i, 0], ch[i, 1], ch[i, 2]
        f0, f1, f2, f3, f4, f5 = _inertia_times(m, hx, hy, hz, cI[i], vx, vy, vz, wx, wy, wz)  # I^c_i J_i
        j = i
        while j > 0:
            cj = iq[j]
            x = J[0, cj] * f0 + J[1, cj] * f1 + J[2, cj] * f2 + J[3, cj] * f3 + J[4, cj] * f4 + J[5, cj] * f5
            Mm[ci, cj] = x
            Mm[cj, ci] = x
            j = parents[j]
        gm[ci] = -(m * (vx * gx + vy * gy + vz * gz)
                   + wx * (hy * gz - hz * gy) + wy * (hz * gx - hx * gz) + wz * (hx * gy - hy * gx))
    return reduce_and_factor(Mm, gm, S_k, S_j, S_v, v, M, g, L)


@numba.njit(cache=True)
def reduce_and_factor(Mm, gm, S_k, S_j, S_v, v, M, g, L):  # pragma: no cover - compiled
    """M = S^T Mm S, g = S^T gm, L with M = L L^T; returns 1/2 v^T M v."""
    nv = M.shape[0]
    ne = S_k.shape[0]
    M[:] = 0.0
    g[:] = 0.0
    for e in range(ne):
        a = S_j[e]
        ka = S_k[e]
        g[a] += S_v[e] * gm[ka]
        for f in range(ne):
            M[a, S_j[f]] += S_v[e] * S_v[f] * Mm[ka, S_k[f]]
    for j in range(nv):
        s = M[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        L[j, j] = np.sqrt(s) if s > 1e-300 else 1e-150
        for i in range(j + 1, nv):
            s = M[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / L[j, j]
    T = 0.0
    for i in range(nv):
        for j in range(nv):
            T += v[i] * M[i, j] * v[j]
    return 0.5 * T


@numba.njit(cache=True)
def inverse_quadratic(L, x, y):  # pragma: no cover - compiled
    """x^T M^-1 x = |L^-1 x|^2 for M = L L^T; y (n,) is scratch (L^-1 x on return)."""
    n = x.shape[0]
    out = 0.0
    for i in range(n):
        s = x[i]
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s / L[i, i]
        out += y[i] * y[i]
    return out


@numba.njit(cache=True)
def cholesky_solve(L, b, out):  # pragma: no cover - compiled
    """out = M^-1 b for M = L L^T."""
    n = b.shape[0]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]


@numba.njit(cache=True)
def cholesky_inverse(L, out, W):  # pragma: no cover - compiled
    """out = M^-1 = L^-T L^-1 for M = L L^T; W (n, n) is scratch (L^-1 in its lower triangle)."""
    n = L.shape[0]
    for j in range(n):  # column j of L^-1, from the diagonal down
        W[j, j] = 1.0 / L[j, j]
        for i in range(j + 1, n):
            s = 0.0
            for k in range(j, i):
                s -= L[i, k] * W[k, j]
            W[i, j] = s / L[i, i]
    for i in range(n):  # (L^-T L^-1)[i, j] = sum over k >= max(i, j) of W[k, i] W[k, j]
        for j in range(i + 1):
            s = 0.0
            for k in range(i, n):
                s += W[k, i] * W[k, j]
            out[i, j] = s
            out[j, i] = s


@numba.njit(cache=True)
def nonlinear_effects(oR, op, J, parents, iq, mass, lever, inertia, gvec, V, A, out):  # pragma: no cover
    """h = C(q, v) v + g(q) (model coordinates) by the recursive Newton-Euler algorithm in world
    coordinates, from the body twists V and bias accelerations A of :func:`wbc.kinematics.velocity_bias`
    (qdd = 0): f_i = I_i (A_i - a_g) + V_i x* (I_i V_i), accumulated from the leaves, h_i = s_i . F_i."""
    nj = parents.shape[0]
    F = np.zeros((nj, 6))
    IO = np.empty((3, 3))
    for i in range(1, nj):
        m = mass[i]
        hx, hy, hz = _body_inertia(oR, op, lever, inertia, m, i, IO)
        # momentum of V and force of the acceleration A - a_g (a_g = [gvec; 0])
        vx, vy, vz, wx, wy, wz = V[i, 0], V[i, 1], V[i, 2], V[i, 3], V[i, 4], V[i, 5]
        p0, p1, p2, l0, l1, l2 = _inertia_times(m, hx, hy, hz, IO, vx, vy, vz, wx, wy, wz)
        f0, f1, f2, n0, n1, n2 = _inertia_times(m, hx, hy, hz, IO, A[i, 0] - gvec[0], A[i, 1] - gvec[1],
                                                A[i, 2] - gvec[2], A[i, 3], A[i, 4], A[i, 5])
        # force cross product [v; w] x* [p; l] = [w x p; v x p + w x l]
        F[i, 0] += f0 + wy * p2 - wz * p1
        F[i, 1] += f1 + wz * p0 - wx * p2
        F[i, 2] += f2 + wx * p1 - wy * p0
        F[i, 3] += n0 + vy * p2 - vz * p1 + wy * l2 - wz * l1
        F[i, 4] += n1 + vz * p0 - vx * p2 + wz * l0 - wx * l2
        F[i, 5] += n2 + vx * p1 - vy * p0 + wx * l1 - wy * l0
    for i in range(nj - 1, 0, -1):
        ci = iq[i]
        out[ci] = (J[0, ci] * F[i, 0] + J[1, ci] * F[i, 1] + J[2, ci] * F[i, 2]
                   + J[3, ci] * F[i, 3] + J[4, ci] * F[i, 4] + J[5, ci] * F[i, 5])
        p = parents[i]
        if p > 0:
            for r in range(6):
                F[p, r] += F[i, r]
