"""Contacts with the ground: a foot's sole (surface) or a point, whose forces the controller chooses.

A contact's own torque is a damping of its frame's velocity (zero while it holds, :meth:`Contact.compute`).
It gives the controller the directions its forces can take:
each contact point (a sole's four corners, or the point) pushes along the edges of the square pyramid
inscribed in its friction cone, f = sum_j lambda_j (n + mu' d_j), lambda_j >= 0, with n the
surface normal, d_j = +-t_1 +- t_2 the tangents' diagonals and mu' = mu / sqrt(2): each edge lies
on the cone (|mu' d_j| = mu), so every such force is inside it, |f_t| <= mu f_n, and the pyramid
holds |f_x|, |f_y| <= mu' f_n along the sole's axes. Forces at the four corners of a sole keep the centre of
pressure inside the sole and bound the yaw moment by what friction can hold (docs/theory.md,
"Contacts"). The generalised force of lambda is A^T lambda with A (generators, nv): row (k, j) is
J_k^T (n + mu' d_j), J_k the corner's world Jacobian. The controller distributes the tasks' base
wrench over these forces (sum mode, :mod:`wbc.control.balance`) or makes them variables of the
torque QP (qp mode, :class:`wbc.qp.constraints.ContactDynamics`), where the contact also holds its
frame still: J_c qdd + dJ_c v = -k_v J_c v (6 rows for a sole, 3 for a point).

A contact is switched on and off smoothly: its weight w(t) ramps from 0 to 1 (or back) over
``ramp`` s with a C1 smoothstep, and the total normal force is bounded by w f_max (and below by
w f_min), so that forces, and the torques, move continuously when a foot is placed or lifted.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pinocchio as pin

from wbc.checks import nonnegative, positive, string, vector
from wbc.collision.repulsion import smoothstep
from wbc.linalg import solve_spd
from wbc.model.robot import Robot, check_robot
from wbc.state import State

from .base import Task

#: while a contact switches on or off, its normal force is bounded by its weight times this many of
#: the robot's weights (or f_max if lower)
RAMP_WEIGHTS = 1.0

#: the pyramid's edge directions in the contact frame's tangent plane: the diagonals (+-x +- y)
_DIRECTIONS = np.array([[1.0, 1.0, 0.0], [1.0, -1.0, 0.0], [-1.0, 1.0, 0.0], [-1.0, -1.0, 0.0]])


@numba.njit(cache=True, error_model="numpy")
def contact_basis(R, J, corners, mu, A, normals):  # pragma: no cover - compiled
    """A (K * 4, nv): the generalised force of a unit lambda on each pyramid edge n + mu (+-t_1 +-
    t_2) at each corner; R (3, 3), J (6, nv) the contact frame's world rotation and Jacobian (linear
    over angular, world axes, at the frame's origin); corners (K, 3) in the frame (m); mu the
    pyramid's ratio along each tangent (mu / sqrt(2)); normals (3,) <- the frame's z axis."""
    nv = J.shape[1]
    for a in range(3):
        normals[a] = R[a, 2]
    r = np.empty(3)
    g = np.empty(3)
    m = np.empty(3)
    for k in range(corners.shape[0]):
        for a in range(3):
            r[a] = R[a, 0] * corners[k, 0] + R[a, 1] * corners[k, 1] + R[a, 2] * corners[k, 2]
        for j in range(4):
            sx = 1.0 if j < 2 else -1.0
            sy = 1.0 if j % 2 == 0 else -1.0
            for a in range(3):
                g[a] = R[a, 2] + mu * (sx * R[a, 0] + sy * R[a, 1])
            m[0] = r[1] * g[2] - r[2] * g[1]
            m[1] = r[2] * g[0] - r[0] * g[2]
            m[2] = r[0] * g[1] - r[1] * g[0]
            row = 4 * k + j
            for c in range(nv):
                A[row, c] = (g[0] * J[0, c] + g[1] * J[1, c] + g[2] * J[2, c]
                             + m[0] * J[3, c] + m[1] * J[4, c] + m[2] * J[5, c])


@numba.njit(cache=True, error_model="numpy")
def contact_drift(X, V, Agf, joint, R_jf, p_jf, gravity, out):  # pragma: no cover - compiled
    """out (6,) <- the contact frame's acceleration at qdd = 0, world axes: the classical linear
    acceleration of its origin (m/s^2) over the angular acceleration (rad/s^2), from pinocchio's
    body motions (V, Agf: (njoints, 6) linear over angular in each joint's frame, Agf the
    acceleration minus gravity) of the frame's joint, its placement in the joint (R_jf, p_jf), the
    joint placements X (njoints, 12) and gravity (3,) (m/s^2, world)."""
    Rj = np.empty((3, 3))
    for c in range(3):
        for a in range(3):
            Rj[a, c] = X[joint, 3 * c + a]
    vl, w, al, aw = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for a in range(3):
        vl[a], w[a] = V[joint, a], V[joint, 3 + a]
        # the joint's acceleration at qdd = 0: Agf plus gravity in the joint's axes (Agf = a - g)
        al[a] = Agf[joint, a] + Rj[0, a] * gravity[0] + Rj[1, a] * gravity[1] + Rj[2, a] * gravity[2]
        aw[a] = Agf[joint, 3 + a]
    # at the frame's origin, still in the joint's axes: v + w x p, a + alpha x p
    vf = vl + np.array([w[1] * p_jf[2] - w[2] * p_jf[1], w[2] * p_jf[0] - w[0] * p_jf[2],
                        w[0] * p_jf[1] - w[1] * p_jf[0]])
    af = al + np.array([aw[1] * p_jf[2] - aw[2] * p_jf[1], aw[2] * p_jf[0] - aw[0] * p_jf[2],
                        aw[0] * p_jf[1] - aw[1] * p_jf[0]])
    # classical acceleration: spatial plus w x v
    cl = af + np.array([w[1] * vf[2] - w[2] * vf[1], w[2] * vf[0] - w[0] * vf[2], w[0] * vf[1] - w[1] * vf[0]])
    for a in range(3):
        out[a] = Rj[a, 0] * cl[0] + Rj[a, 1] * cl[1] + Rj[a, 2] * cl[2]
        out[3 + a] = Rj[a, 0] * aw[0] + Rj[a, 1] * aw[1] + Rj[a, 2] * aw[2]


@numba.njit(cache=True, error_model="numpy")
def contact_damping(L, Ld, J, v, gain, out, Y, S, SL, Jv, x):  # pragma: no cover - compiled
    """out (nv,) = -gain J^T Lambda J v, Lambda = (J M^-1 J^T)^-1 (M = L L^T, Ld = 1 / diag(L)), J
    (R, nv); Y (nv, R), S, SL (R, R), Jv, x (R,) scratch. Returns False (out zero) when J M^-1 J^T
    is not positive definite (a contact its joints cannot move)."""
    R, n = J.shape
    for r in range(R):
        s = 0.0
        for j in range(n):
            s += J[r, j] * v[j]
        Jv[r] = s
        for i in range(n):  # Y[:, r] = L^-1 J[r]
            t = J[r, i]
            for k in range(i):
                t -= L[i, k] * Y[k, r]
            Y[i, r] = t * Ld[i]
    for a in range(R):
        for b in range(R):
            t = 0.0
            for i in range(n):
                t += Y[i, a] * Y[i, b]
            S[a, b] = t
    out[:] = 0.0
    if not solve_spd(S, Jv, SL, x):
        return False
    for r in range(R):
        f = -gain * x[r]
        for j in range(n):
            out[j] += J[r, j] * f
    return True


class Contact(Task):
    """A contact of the robot with the ground (module docstring); in the task list, it adds the
    damping of :meth:`compute` (zero while the contact holds) and gives the controller its force
    directions.

    Args:
        robot: the robot.
        frame: a sole's name in ``robot.soles`` (a surface contact of that rectangle), or a frame
            of the model (a surface contact if ``size`` is given, else a point contact at
            ``centre``).
        size: (length, width) m of a sole rectangle in the frame's xy plane, or None.
        centre: (3,) m, the sole's centre or the point, in the frame (a sole's own by default).
        mu: friction coefficient, > 0; the pyramid is inscribed in the cone (mu / sqrt(2)).
        f_max: the largest total normal force (N), > 0 (inf: none); f_min: the least (N), >= 0,
            held while the contact is active (a few N keep a foot loaded). While the contact
            switches, its bound is w min(f_max, RAMP_WEIGHTS x the robot's weight), so that the
            force goes to zero continuously even without an f_max.
        ramp: the time (s) over which the contact switches on or off, >= 0.
        k_v: the contact's velocity damping (1/s): in qp mode J_c qdd + dJ_c v = -k_v J_c v, in sum
            mode the torque of :meth:`compute`.
        active: whether the contact starts switched on.

    The surface normal is the frame's z axis (out of the ground); the sole's corners are
    (centre +- length/2 x +- width/2 y). ``generators`` is the number of force variables
    (16 for a sole, 4 for a point), ``rows`` the contact's constrained directions (6 or 3).
    """

    def __init__(self, robot: Robot, frame: str, size=None, centre=None, mu: float = 0.7,
                 f_max: float = np.inf, f_min: float = 0.0, ramp: float = 0.1, k_v: float = 10.0,
                 active: bool = True, name: str | None = None):
        self.robot = check_robot(robot)
        sole = robot.soles.get(frame) if isinstance(frame, str) else None
        if sole is not None:
            frame_name = sole.frame
            size = sole.size if size is None else size
            centre = sole.centre if centre is None else centre
        else:
            frame_name = frame
        self.frame_id = robot.frame_id(frame_name)
        self.frame = frame_name
        self.frames = (frame_name,)
        self.name = f"contact_{frame}" if name is None else string("name", name)
        c = np.zeros(3) if centre is None else vector("centre", centre, 3)
        if size is None:
            self.kind = "point"
            self.corners = c[None, :].copy()
        else:
            s = nonnegative("size", size, 2)
            if not np.all(s > 0):
                raise ValueError(f"size must be two numbers > 0 (length, width in m), got {size!r}")
            self.kind = "surface"
            self.size = tuple(s.tolist())
            self.corners = np.array([c + [sx * s[0] / 2, sy * s[1] / 2, 0.0]
                                     for sx in (1, -1) for sy in (1, -1)])
        self.centre = c
        self.mu = positive("mu", mu)
        self.f_max = np.inf if f_max == np.inf else positive("f_max (a number > 0, or inf)", f_max)
        self.f_min = float(nonnegative("f_min", f_min))
        if self.f_min >= self.f_max:
            raise ValueError(f"f_min ({f_min} N) must be below f_max ({f_max} N)")
        self.ramp = float(nonnegative("ramp", ramp))
        weight = pin.computeTotalMass(robot.model) * float(np.linalg.norm(robot.model.gravity.linear))
        #: the normal force bound (N) that the weight scales while the contact switches
        self.f_ramp = float(min(self.f_max, RAMP_WEIGHTS * weight))
        self.k_v = float(nonnegative("k_v", k_v))
        self.generators = 4 * self.corners.shape[0]
        self.rows = 6 if self.kind == "surface" else 3
        self._mu_inner = self.mu / math.sqrt(2.0)
        self._switch = (-np.inf, 1.0 if active else 0.0, 1.0 if active else 0.0)  # (t0, from, to)
        f = robot.model.frames[self.frame_id]
        self._joint = int(f.parentJoint)
        self._R_jf = np.ascontiguousarray(f.placement.rotation)
        self._p_jf = f.placement.translation.copy()
        self._gravity = robot.model.gravity.linear.copy()
        self.A = np.zeros((self.generators, robot.nv))  #: (generators, nv) the tick's force basis
        self.normal = np.zeros(3)  #: the tick's surface normal (world)
        self._drift = np.zeros(6)
        self._J_point = np.zeros((3, robot.nv))
        R = self.rows
        self._damping_work = (np.zeros((robot.nv, R)), np.zeros((R, R)), np.zeros((R, R)), np.zeros(R), np.zeros(R))

    def weight(self, t: float) -> float:
        """The contact's weight w(t) in [0, 1]: 1 on, 0 off, a C1 ramp between after a switch."""
        t0, a, b = self._switch
        if a == b or self.ramp == 0.0:
            return b if t >= t0 else a
        return a + (b - a) * smoothstep.py_func((t - t0) / self.ramp)

    def normal_bounds(self, t: float) -> tuple[float, float]:
        """(lo, hi) N, the bounds of the total normal force at t: w f_min and f_max when on,
        w f_ramp while switching (w the weight), 0 when off."""
        w = self.weight(t)
        return w * self.f_min, self.f_max if w >= 1.0 else w * self.f_ramp

    def activate(self, t: float) -> None:
        """Switch the contact on from time t (s) over ``ramp`` (from its weight at t)."""
        self._switch = (float(t), self.weight(t), 1.0)

    def release(self, t: float) -> None:
        """Switch the contact off from time t (s) over ``ramp`` (from its weight at t)."""
        self._switch = (float(t), self.weight(t), 0.0)

    def compute(self, state: State, out: np.ndarray) -> float:
        """The contact's damping into out, -w k_v J_c^T Lambda_c J_c v (N m; zero while the contact
        holds, J_c v = 0), Lambda_c = (J_c M^-1 J_c^T)^-1 the contact's inertia and w its weight:
        in sum mode, a foot that rocks or slides is braked as the QP's contact rows brake it
        (J_c qdd = -k_v J_c v), instead of moving freely under torques computed for a foot on the
        ground; k_v is capped at ``state.max_damping_rate``. Potential 0 (J). Updates the tick's
        force basis A."""
        self.update(state)
        w = self.weight(state.t)
        if w == 0.0 or self.k_v == 0.0:
            out[:] = 0.0
            return 0.0
        contact_damping(state.L, state.L_inv_diag, self.jacobian_rows(state), state.v,
                        w * min(self.k_v, state.max_damping_rate), out, *self._damping_work)
        return 0.0

    def update(self, state: State) -> np.ndarray:
        """The tick's force basis A (generators, nv) and surface normal, from the tracked frame."""
        fs = state.frame(self.frame_id)
        contact_basis(fs.R, fs.J, self.corners, self._mu_inner, self.A, self.normal)
        return self.A

    def jacobian_rows(self, state: State) -> np.ndarray:
        """The contact's constrained rows (rows, nv), world axes: the frame's Jacobian for a sole
        (linear over angular), the point's linear Jacobian J_o - [r]x J_w for a point."""
        fs = state.frame(self.frame_id)
        if self.kind == "surface":
            return fs.J
        r = fs.R @ self.centre
        Jp, Jw = self._J_point, fs.J[3:]
        Jp[:] = fs.J[:3]
        Jp[0] -= r[1] * Jw[2] - r[2] * Jw[1]
        Jp[1] -= r[2] * Jw[0] - r[0] * Jw[2]
        Jp[2] -= r[0] * Jw[1] - r[1] * Jw[0]
        return Jp

    def drift(self, state: State) -> np.ndarray:
        """(rows,) the constrained directions' acceleration at qdd = 0 plus k_v times their
        velocity (m/s^2, rad/s^2, world axes): the contact rows hold J_c qdd = -drift."""
        V, Agf = state.body_motions
        d = self._drift
        contact_drift(state.placements, V, Agf, self._joint, self._R_jf, self._p_jf, self._gravity, d)
        J = self.jacobian_rows(state)
        if self.kind == "point":  # at the point r from the frame's origin: a_o + alpha x r + w x (w x r)
            fs = state.frame(self.frame_id)
            r = fs.R @ self.centre
            w = fs.J[3:] @ state.v
            d[:3] += np.cross(d[3:], r) + np.cross(w, np.cross(w, r))
            d = d[:3]
        d += self.k_v * (J @ state.v)
        return d

    def resultant(self, state: State, lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The contact's total force (3,) N in the world and its centre of pressure (3,) m in the
        world (the frame's origin for a point contact, or when the normal force is zero), from its
        force variables lam (generators,)."""
        fs = state.frame(self.frame_id)
        mu, R = self._mu_inner, fs.R
        edges = R[:, 2][None, :] + mu * (_DIRECTIONS @ R.T)  # (4, 3) world
        lam = np.asarray(lam, dtype=float).reshape(self.corners.shape[0], 4)
        forces = lam @ edges  # (K, 3) per corner
        total = forces.sum(axis=0)
        points = fs.p + self.corners @ R.T
        fn = forces @ R[:, 2]
        cop = fs.p + R @ self.centre if fn.sum() <= 0 else (fn @ points) / fn.sum()
        return total, cop

