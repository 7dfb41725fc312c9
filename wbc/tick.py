"""The analytic backend's tick as one compiled call on one record.

:class:`TickData` is a numba structref holding every array that :func:`tick` reads or writes: the
robot's constant kinematic, skeleton and inertial data, and the State's output arrays (the numpy
arrays the State exposes are the same memory). Passing one record instead of the 60 arrays it
holds matters here: numba unboxes each array argument separately, about 0.1 us apiece on these
machines, which was a tenth of the whole control tick.

:func:`tick` checks the input, then computes the kinematics (:mod:`wbc.kinematics`), every pair
(:mod:`wbc.kernels`, eq. 1-11), the mass matrix, gravity and Cholesky factor (:mod:`wbc.dynamics`)
and the placements and Jacobians of the tracked frames. :func:`inverse_mass` and :func:`nonlinear`
compute M^-1 and the nonlinear effects on first use in the tick (the flags in ``lazy``).
"""

from __future__ import annotations

import numba
import numpy as np
from numba import types
from numba.experimental import structref

from .dynamics import cholesky_inverse, dynamics, nonlinear_effects
from .kernels import evaluate_pairs, frame_kinematics
from .kinematics import expand, forward_coupled, velocity_bias

#: the fields of :class:`TickData`, in order
FIELDS = (
    "q", "v", "q_model", "S_k", "S_j", "S_v",
    "parents", "R0", "p0", "axis", "kind", "iq", "support", "oR", "op", "J",
    "seg_joint", "seg_a", "seg_b", "pair_a", "pair_b", "r_sum", "cutoff",
    "A", "B", "pa", "pb", "sa", "sb", "d", "clearance", "normal", "Ja", "Jb", "grad",
    "mass", "lever", "inertia", "gvec", "cm", "ch", "cI", "Mm", "gm", "M", "g", "L",
    "f_joint", "f_R", "f_p", "fR", "fp", "fJ",
    "lazy", "Minv", "Minv_work", "v_model", "twists", "bias", "hm", "h",
)

#: status codes of :func:`tick` for input it refused (no work done)
BAD_SHAPE = -1
Q_NOT_FINITE = -2
V_NOT_FINITE = -3


@structref.register
class TickDataType(types.StructRef):
    """numba type of :class:`TickData`."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(t)) for name, t in fields)


class TickData(structref.StructRefProxy):
    """The arrays of one State's tick (see :data:`FIELDS`), passed to :func:`tick` as one
    argument. Build it with ``TickData(*arrays)`` in the order of FIELDS; it refers to the arrays,
    it does not copy them."""


structref.define_proxy(TickData, TickDataType, list(FIELDS))


@numba.njit(cache=True)
def tracked_frames(td):  # pragma: no cover - compiled
    """Placement (fR, fp) and 6 x nv Jacobian fJ of every tracked frame from the joint kinematics."""
    # fields read once: each read of a record field costs a reference count update
    f_joint, f_R, f_p, fR, fp, fJ, support = td.f_joint, td.f_R, td.f_p, td.fR, td.fp, td.fJ, td.support
    oR, op, J, S_k, S_j, S_v = td.oR, td.op, td.J, td.S_k, td.S_j, td.S_v
    for k in range(f_joint.shape[0]):
        j = f_joint[k]
        frame_kinematics(oR, op, J, support[j], j, f_R[k], f_p[k], S_k, S_j, S_v, fR[k], fp[k], fJ[k])


@numba.njit(cache=True)
def tick(q, v, td):  # pragma: no cover - compiled
    """One tick of the analytic State: q, v (nv,) are copied into td.q, td.v and everything is
    computed from them. Returns (index of the closest pair, kinetic energy J), or (status, 0) with
    a negative status (BAD_SHAPE, Q_NOT_FINITE, V_NOT_FINITE) and nothing computed."""
    tq, tv = td.q, td.v
    n = tq.shape[0]
    if q.shape[0] != n or v.shape[0] != n:
        return BAD_SHAPE, 0.0
    for i in range(n):
        if not np.isfinite(q[i]):
            return Q_NOT_FINITE, 0.0
        if not np.isfinite(v[i]):
            return V_NOT_FINITE, 0.0
    for i in range(n):
        tq[i] = q[i]
        tv[i] = v[i]
    forward_coupled(td.q, td.S_k, td.S_j, td.S_v, td.q_model, td.parents, td.R0, td.p0, td.axis, td.kind, td.iq,
                    td.oR, td.op, td.J)
    k = evaluate_pairs(td.oR, td.op, td.J, td.support, td.seg_joint, td.seg_a, td.seg_b, td.pair_a, td.pair_b,
                       td.r_sum, td.S_k, td.S_j, td.S_v, td.cutoff, td.A, td.B, td.pa, td.pb, td.sa, td.sb, td.d,
                       td.clearance, td.normal, td.Ja, td.Jb, td.grad)
    T = dynamics(td.oR, td.op, td.J, td.parents, td.iq, td.mass, td.lever, td.inertia, td.gvec, td.S_k, td.S_j,
                 td.S_v, td.v, td.cm, td.ch, td.cI, td.Mm, td.gm, td.M, td.g, td.L)
    tracked_frames(td)
    td.lazy[0] = 0
    td.lazy[1] = 0
    return k, T


@numba.njit(cache=True)
def inverse_mass(td):  # pragma: no cover - compiled
    """td.Minv = M^-1 from the Cholesky factor, unless already computed this tick."""
    if td.lazy[0] == 0:
        cholesky_inverse(td.L, td.Minv, td.Minv_work)
        td.lazy[0] = 1


@numba.njit(cache=True)
def nonlinear(td):  # pragma: no cover - compiled
    """Unless already computed this tick: v_model = S v, the body twists and bias accelerations
    (State.V and State.A, :func:`wbc.kinematics.velocity_bias`), and h = S^T (C(q, v) v + g(q)) (nv,) N m."""
    if td.lazy[1] != 0:
        return
    S_k, S_j, S_v, hm, h = td.S_k, td.S_j, td.S_v, td.hm, td.h
    expand(td.v, S_k, S_j, S_v, td.v_model)
    velocity_bias(td.J, td.parents, td.iq, td.v_model, td.twists, td.bias)
    nonlinear_effects(td.oR, td.op, td.J, td.parents, td.iq, td.mass, td.lever, td.inertia, td.gvec, td.twists,
                      td.bias, hm)
    h[:] = 0.0
    for e in range(S_k.shape[0]):
        h[S_j[e]] += S_v[e] * hm[S_k[e]]
    td.lazy[1] = 1
