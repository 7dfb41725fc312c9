"""Compiled forward kinematics and world joint Jacobians of a tree of 1-DoF joints.

pinocchio computes the same quantities (``computeJointJacobians``: ``data.oMi`` and ``data.J``),
but reading its placements back into Python costs about 2 us per joint, which alone would exceed
the per-tick budget. This kernel writes every joint placement and the world Jacobian into
preallocated numpy arrays in one call; tests check it against pinocchio to 1e-12.

Conventions are pinocchio's ``WORLD`` ones: column k of ``J`` is the spatial velocity of joint k's
motion, expressed at the world origin, linear part first: ``[o_k x w_k; w_k]`` for a revolute joint
with world axis w_k through o_k, ``[w_k; 0]`` for a prismatic one. The Jacobian of a point p fixed
on joint i is ``J[:3, k] + J[3:, k] x p`` over the columns k that support joint i.
"""

from __future__ import annotations

import numba
import numpy as np
import pinocchio as pin

REVOLUTE = 0
PRISMATIC = 1


@numba.njit(cache=True)
def expand(x, S_k, S_j, S_v, out):  # pragma: no cover - compiled
    """out = S x: model coordinates of the independent coordinates x (S as triplets k, j, S[k, j])."""
    out[:] = 0.0
    for e in range(S_k.shape[0]):
        out[S_k[e]] += S_v[e] * x[S_j[e]]

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


def _joint_kind_axis(joint) -> tuple[int, np.ndarray]:
    name = joint.shortname()
    for prefix, kind in (("JointModelR", REVOLUTE), ("JointModelP", PRISMATIC)):
        suffix = name[len(prefix):]
        if name.startswith(prefix) and suffix in _AXES:
            return kind, np.array(_AXES[suffix])
    if name == "JointModelRevoluteUnaligned":
        return REVOLUTE, np.array(joint.extract().axis, dtype=float)
    if name == "JointModelPrismaticUnaligned":
        return PRISMATIC, np.array(joint.extract().axis, dtype=float)
    raise ValueError(
        f"joint type {name} is not supported: the kinematics handles revolute and prismatic "
        "joints with one degree of freedom (URDF types revolute and prismatic; fixed joints become frames)")


class TreeKinematics:
    """The constant data of a pinocchio model's joint tree, ready for :func:`forward`.

    Attributes (njoints = model.njoints, joint 0 is the universe):
        parents (njoints,), R0 (njoints, 3, 3), p0 (njoints, 3): parent joint and joint placement
        in the parent joint frame; axis (njoints, 3), kind (njoints,), iq (njoints,): motion axis in
        the joint frame, REVOLUTE or PRISMATIC, index in q; support (njoints, nv) bool: columns
        that move joint i.
    """

    def __init__(self, model: pin.Model):
        if model.nq != model.nv:
            raise ValueError(f"model has nq = {model.nq} != nv = {model.nv}: only 1-DoF joints are supported")
        nj = model.njoints
        self.njoints = nj
        self.nv = model.nv
        self.parents = np.array(model.parents, dtype=np.int64)
        self.R0 = np.zeros((nj, 3, 3))
        self.p0 = np.zeros((nj, 3))
        self.axis = np.zeros((nj, 3))
        self.kind = np.zeros(nj, dtype=np.int64)
        self.iq = np.zeros(nj, dtype=np.int64)
        self.support = np.zeros((nj, model.nv), dtype=np.bool_)
        self.R0[0] = np.eye(3)
        for i in range(1, nj):
            self.R0[i] = model.jointPlacements[i].rotation
            self.p0[i] = model.jointPlacements[i].translation
            self.kind[i], self.axis[i] = _joint_kind_axis(model.joints[i])
            self.iq[i] = model.joints[i].idx_q
            self.support[i] = self.support[self.parents[i]]
            self.support[i, model.joints[i].idx_v] = True

    def buffers(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """New output arrays (oR, op, J) of shapes (njoints, 3, 3), (njoints, 3), (6, nv)."""
        oR = np.zeros((self.njoints, 3, 3))
        oR[0] = np.eye(3)
        return oR, np.zeros((self.njoints, 3)), np.zeros((6, self.nv))

    def compute(self, q: np.ndarray, oR: np.ndarray, op: np.ndarray, J: np.ndarray) -> None:
        """Fill oR, op (world placement of every joint, m) and J (world joint Jacobian) for the
        model configuration q (model.nq,) (rad, m)."""
        forward(q, self.parents, self.R0, self.p0, self.axis, self.kind, self.iq, oR, op, J)

    def compute_coupled(self, q: np.ndarray, S_k, S_j, S_v, q_model: np.ndarray, oR: np.ndarray,
                        op: np.ndarray, J: np.ndarray) -> None:
        """As :meth:`compute` for independent coordinates q with q_model = S q (written too)."""
        forward_coupled(q, S_k, S_j, S_v, q_model, self.parents, self.R0, self.p0, self.axis, self.kind,
                        self.iq, oR, op, J)


@numba.njit(cache=True, fastmath=False)
def forward(q, parents, R0, p0, axis, kind, iq, oR, op, J):  # pragma: no cover - compiled
    """Forward kinematics and world joint Jacobian; see the module docstring for conventions."""
    M = np.empty((3, 3))
    Rj = np.empty((3, 3))
    for i in range(1, parents.shape[0]):
        par = parents[i]
        qi = q[iq[i]]
        # M = oR[par] @ R0[i]
        for r in range(3):
            for c in range(3):
                M[r, c] = oR[par, r, 0] * R0[i, 0, c] + oR[par, r, 1] * R0[i, 1, c] + oR[par, r, 2] * R0[i, 2, c]
        for r in range(3):
            op[i, r] = op[par, r] + oR[par, r, 0] * p0[i, 0] + oR[par, r, 1] * p0[i, 1] + oR[par, r, 2] * p0[i, 2]
        ax, ay, az = axis[i, 0], axis[i, 1], axis[i, 2]
        w0 = M[0, 0] * ax + M[0, 1] * ay + M[0, 2] * az
        w1 = M[1, 0] * ax + M[1, 1] * ay + M[1, 2] * az
        w2 = M[2, 0] * ax + M[2, 1] * ay + M[2, 2] * az
        if kind[i] == 0:
            # Rodrigues: R = I + sin q [a]x + (1 - cos q) [a]x^2
            s = np.sin(qi)
            v = 1.0 - np.cos(qi)
            Rj[0, 0] = 1.0 - v * (ay * ay + az * az)
            Rj[1, 1] = 1.0 - v * (ax * ax + az * az)
            Rj[2, 2] = 1.0 - v * (ax * ax + ay * ay)
            Rj[0, 1] = -s * az + v * ax * ay
            Rj[1, 0] = s * az + v * ax * ay
            Rj[0, 2] = s * ay + v * ax * az
            Rj[2, 0] = -s * ay + v * ax * az
            Rj[1, 2] = -s * ax + v * ay * az
            Rj[2, 1] = s * ax + v * ay * az
            for r in range(3):
                for c in range(3):
                    oR[i, r, c] = M[r, 0] * Rj[0, c] + M[r, 1] * Rj[1, c] + M[r, 2] * Rj[2, c]
            o0, o1, o2 = op[i, 0], op[i, 1], op[i, 2]
            col = iq[i]
            J[0, col] = o1 * w2 - o2 * w1
            J[1, col] = o2 * w0 - o0 * w2
            J[2, col] = o0 * w1 - o1 * w0
            J[3, col] = w0
            J[4, col] = w1
            J[5, col] = w2
        else:
            for r in range(3):
                for c in range(3):
                    oR[i, r, c] = M[r, c]
            op[i, 0] += w0 * qi
            op[i, 1] += w1 * qi
            op[i, 2] += w2 * qi
            col = iq[i]
            J[0, col] = w0
            J[1, col] = w1
            J[2, col] = w2
            J[3, col] = 0.0
            J[4, col] = 0.0
            J[5, col] = 0.0



@numba.njit(cache=True)
def forward_coupled(q, S_k, S_j, S_v, q_model, parents, R0, p0, axis, kind, iq, oR, op, J):  # pragma: no cover
    """q_model = S q, then :func:`forward`."""
    expand(q, S_k, S_j, S_v, q_model)
    forward(q_model, parents, R0, p0, axis, kind, iq, oR, op, J)


@numba.njit(cache=True)
def velocity_bias(J, parents, iq, v_model, V, A):  # pragma: no cover - compiled
    """Body twists V (njoints, 6) and bias accelerations A (njoints, 6) (the spatial acceleration
    at qdd = 0, J-dot v), world Plücker coordinates at the origin, linear part first:
    V_i = V_p + s_i v_i and A_i = A_p + (V_p x s_i) v_i with s_i the joint's column of J."""
    V[0] = 0.0
    A[0] = 0.0
    for i in range(1, parents.shape[0]):
        p = parents[i]
        c = iq[i]
        vi = v_model[c]
        sv0, sv1, sv2 = J[0, c], J[1, c], J[2, c]
        sw0, sw1, sw2 = J[3, c], J[4, c], J[5, c]
        pv0, pv1, pv2 = V[p, 0], V[p, 1], V[p, 2]
        pw0, pw1, pw2 = V[p, 3], V[p, 4], V[p, 5]
        # motion cross product [pv; pw] x [sv; sw] = [pw x sv + pv x sw; pw x sw]
        A[i, 0] = A[p, 0] + vi * (pw1 * sv2 - pw2 * sv1 + pv1 * sw2 - pv2 * sw1)
        A[i, 1] = A[p, 1] + vi * (pw2 * sv0 - pw0 * sv2 + pv2 * sw0 - pv0 * sw2)
        A[i, 2] = A[p, 2] + vi * (pw0 * sv1 - pw1 * sv0 + pv0 * sw1 - pv1 * sw0)
        A[i, 3] = A[p, 3] + vi * (pw1 * sw2 - pw2 * sw1)
        A[i, 4] = A[p, 4] + vi * (pw2 * sw0 - pw0 * sw2)
        A[i, 5] = A[p, 5] + vi * (pw0 * sw1 - pw1 * sw0)
        V[i, 0] = pv0 + sv0 * vi
        V[i, 1] = pv1 + sv1 * vi
        V[i, 2] = pv2 + sv2 * vi
        V[i, 3] = pw0 + sw0 * vi
        V[i, 4] = pw1 + sw1 * vi
        V[i, 5] = pw2 + sw2 * vi


@numba.njit(cache=True, inline="always")
def point_velocity_bias(V, A, i, x):  # pragma: no cover - compiled
    """Velocity (3,) and bias acceleration (3,) of the world point x fixed on body i:
    v = v_O + w x x, a = a_O + alpha x x + w x v."""
    v = np.empty(3)
    a = np.empty(3)
    w0, w1, w2 = V[i, 3], V[i, 4], V[i, 5]
    v[0] = V[i, 0] + w1 * x[2] - w2 * x[1]
    v[1] = V[i, 1] + w2 * x[0] - w0 * x[2]
    v[2] = V[i, 2] + w0 * x[1] - w1 * x[0]
    a[0] = A[i, 0] + A[i, 4] * x[2] - A[i, 5] * x[1] + w1 * v[2] - w2 * v[1]
    a[1] = A[i, 1] + A[i, 5] * x[0] - A[i, 3] * x[2] + w2 * v[0] - w0 * v[2]
    a[2] = A[i, 2] + A[i, 3] * x[1] - A[i, 4] * x[0] + w0 * v[1] - w1 * v[0]
    return v, a
