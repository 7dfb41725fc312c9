"""Evaluation of every skeleton pair for a configuration (paper sec. II-B, eq. 1-11).

Two backends behind one interface:

- ``"analytic"``: the closest-point algorithm of :mod:`wbc.geometry` for all pairs in
  one compiled call (:mod:`wbc.collision.kernels`).
- ``"coal"``: a pinocchio GeometryModel of capsules and ``computeDistances`` with coal.

Both read pinocchio's kinematics (joint placements and world joint Jacobians) and compute the
collision-point Jacobians from pinocchio's joint Jacobians.

Both return a :class:`PairResult`. The collision point used for the Jacobians is the body-fixed
point at the witness position (see docs/theory.md for why this, and not the sliding point of
eq. 10-11, is what the torque needs).
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from wbc.checks import flag
from wbc.collision.config import PairConfig
from wbc.collision.kernels import (
    DEGENERATE_DISTANCE,
    evaluate_pairs,
    exact_clearances,
    fallback_normal_call,
    pair_jacobians_call,
    support_lists,
)
from wbc.collision.layout import CLEARANCE, DISTANCE, NORMAL, PA, PB, SA, SB, SIDE_A, SIDE_B
from wbc.model.robot import Robot
from wbc.model.views import copy_placements, placements

BACKENDS = ("analytic", "coal")



def _fallback_normal(da: np.ndarray, db: np.ndarray) -> np.ndarray:
    """:func:`wbc.collision.kernels.fallback_normal` of the directions da, db (3,) as an array (3,)."""
    return np.array(fallback_normal_call(*da, *db))


@dataclass
class PairResult:
    """Every pair of the skeleton at one configuration; arrays indexed by pair (P pairs).

    Attributes:
        names: (P,) list of (segment a, segment b).
        pa, pb: (P, 3) witness points on the segments, world frame (m).
        sa, sb: (P,) their normalised positions along the segments, in [0, 1].
        d: (P,) distance |pa - pb| between the segments (m), eq. (8).
        clearance: (P,) d - d0, the gap between the capsule surfaces (m); d0 = r_a + r_b.
        normal: (P, 3) unit vector from pb to pa; when d < 1e-12 m, the fallback of
            :func:`wbc.collision.kernels.fallback_normal` (common normal of the two segments).
        Ja, Jb: (P, 3, nv) world linear Jacobians of the body-fixed points at pa and pb, eq. (9)
            (zero for pairs beyond their jacobian_cutoff, :class:`wbc.collision.config.PairConfig`).
        grad: (P, nv) gradient of d with respect to q, n^T (Ja - Jb).
        exact: (P,) whether the pair's entries are exact; a pair certified beyond its
            jacobian_cutoff by the broadphase (:func:`wbc.collision.kernels.closest_all`) is not:
            its clearance and d are lower bounds (at least the cut-off), its normal the direction
            between the segments' centres, pa and pb those centres. The closest pair is exact.
    """

    names: list[tuple[str, str]]
    pa: np.ndarray
    pb: np.ndarray
    sa: np.ndarray
    sb: np.ndarray
    d: np.ndarray
    clearance: np.ndarray
    normal: np.ndarray
    Ja: np.ndarray
    Jb: np.ndarray
    grad: np.ndarray
    exact: np.ndarray

    def copy(self) -> PairResult:
        """A deep copy (arrays included)."""
        return PairResult(names=list(self.names), pa=self.pa.copy(), pb=self.pb.copy(), sa=self.sa.copy(),
                          sb=self.sb.copy(), d=self.d.copy(), clearance=self.clearance.copy(),
                          normal=self.normal.copy(), Ja=self.Ja.copy(), Jb=self.Jb.copy(), grad=self.grad.copy(),
                          exact=self.exact.copy())


class PairEvaluator:
    """Evaluates every pair of ``robot.skeleton`` with one call per tick.

    ``evaluate`` returns a new :class:`PairResult`; with ``copy=False`` (the control loop's way) it
    returns the evaluator's own buffers, which the next call overwrites.

    Args:
        robot: the robot.
        backend: "analytic" or "coal".
        pairs: the :class:`wbc.collision.config.PairConfig` of the robot's pairs: Jacobians (Ja, Jb,
            grad) are computed for the pairs with clearance below its ``jacobian_cutoff`` and are
            zero for the others (a controller forms it from its avoidance tasks). None: every pair's.
        broadphase: certify the pairs whose bounding spheres are beyond their jacobian_cutoff
            without their exact distance (True; ``PairResult.exact``), or compute every pair
            exactly (False).
    """

    def __init__(self, robot: Robot, backend: str = "analytic", pairs: PairConfig | None = None,
                 broadphase: bool = True):
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        P = len(robot.skeleton.pairs)
        if pairs is None:
            pairs = PairConfig.from_distances(P, [])
        if not isinstance(pairs, PairConfig) or pairs.pairs != P or not np.all(pairs.jacobian_cutoff > 0):
            raise ValueError(f"pairs must be a wbc.collision.config.PairConfig of the robot's {P} pairs with "
                             f"jacobian_cutoff > 0 m, got {pairs!r}")
        self.config = pairs  #: the pairs' d_start and Jacobian cut-off (m)
        #: (pairs,) config.jacobian_cutoff as the kernels take it: writable, as numba's dispatcher
        #: types a read-only array on a slower path (about 0.04 us per argument per call)
        self.jacobian_cutoff = np.array(pairs.jacobian_cutoff)
        self.filled = np.zeros(P, dtype=np.bool_)  #: (pairs,) the pairs whose Jacobians are computed (nonzero)
        self._broadphase = flag("broadphase", broadphase)
        #: (pairs,) the clearance (m) from which the broadphase certifies a pair: the cut-off, or inf (off)
        self.cull = self.jacobian_cutoff.copy() if broadphase else np.full(P, np.inf)
        self.robot = robot
        self.backend = backend
        robot._in_use = True
        sk = self.skeleton = robot.skeleton
        nv, ns = robot.nv, len(sk.segments)
        # the arrays are grouped by shape, so that a compiled kernel takes few arguments (numba
        # unboxes each array argument apart, about 0.07 us apiece here), indexed by the names of
        # wbc.collision.layout; each attribute name is a view
        self.seg_joint = np.ascontiguousarray(sk.joint)  #: (segments,) the joint of each segment
        self.pair_index = np.ascontiguousarray(sk.pair_index.T)  #: (2, P) the segments of each pair
        self.pair_a, self.pair_b = self.pair_index[SIDE_A], self.pair_index[SIDE_B]  #: (P,) each pair's segments
        #: (2, segments, 3) a, b in the joints (m): the skeleton's own array, which External.set writes
        self.local_ends = sk.local_ends
        self.r_sum = sk.radius[self.pair_a] + sk.radius[self.pair_b]  #: (P,) d0 = r_a + r_b (m)
        self.ends = np.zeros((2, ns, 3))  #: (end_a, end_b): the segments' world end points at the last evaluation (m)
        self.end_a, self.end_b = self.ends[SIDE_A], self.ends[SIDE_B]
        self.points = np.zeros((3, P, 3))  #: (pa, pb, normal)
        self.scalars = np.zeros((4, P))  #: (sa, sb, d, clearance)
        self.jacobians = np.zeros((2, P, 3, nv))  #: (Ja, Jb)
        pt, sc, jac = self.points, self.scalars, self.jacobians
        self.result = PairResult(names=[(p.a, p.b) for p in sk.pairs], pa=pt[PA], pb=pt[PB], sa=sc[SA], sb=sc[SB],
                                 d=sc[DISTANCE], clearance=sc[CLEARANCE], normal=pt[NORMAL], Ja=jac[SIDE_A],
                                 Jb=jac[SIDE_B], grad=np.zeros((P, nv)), exact=np.ones(P, dtype=np.bool_))
        self._seg = np.zeros((ns, 9))  # closest_all's per-segment scratch
        #: the joints' supports (:func:`wbc.collision.kernels.support_lists`)
        self.supports = support_lists(robot.support, *robot.coupling_triplets)
        #: the arguments of :func:`wbc.collision.kernels.evaluate_pairs` after X, J
        self.kernel_args = (self.seg_joint, self.pair_index, self.local_ends, self.r_sum, *self.supports, self.cull)
        self.kernel_outputs = (self.ends, self.points, self.scalars, self.jacobians, self.result.grad, self.filled,
                               self.result.exact, self._seg)
        self.min_index = -1  #: index of the pair with the smallest clearance at the last evaluation (-1: none)
        self._data = None  # the evaluator's own pinocchio Data, for evaluate(q)
        if backend == "coal":
            self._build_coal()

    def _build_coal(self) -> None:
        sk = self.robot.skeleton
        self._gmodel = pin.GeometryModel()
        for k, seg in enumerate(sk.segments):
            placement, length = _capsule_placement(sk.a_joint[k], sk.b_joint[k])
            geom = pin.GeometryObject(seg.name, int(sk.joint[k]), placement,
                                      coal.Capsule(seg.radius, length))  # radius, full length
            self._gmodel.addGeometryObject(geom)
        for ia, ib in sk.pair_index:
            self._gmodel.addCollisionPair(pin.CollisionPair(int(ia), int(ib)))
        self._gdata = pin.GeometryData(self._gmodel)
        self._external = np.flatnonzero(sk.external)

    def _place_externals(self) -> None:
        """The external capsules' placements and lengths from their end points (after
        updateGeometryPlacements: they are on the universe, whose placement is the identity)."""
        sk = self.robot.skeleton
        for k in self._external:
            placement, length = _capsule_placement(sk.a_joint[k], sk.b_joint[k])
            self._gdata.oMg[int(k)] = placement
            self._gmodel.geometryObjects[int(k)].geometry.halfLength = 0.5 * length

    def evaluate(self, q: np.ndarray, copy: bool = True) -> PairResult:
        """All pairs at the configuration q (nq,), with the evaluator's own pinocchio Data."""
        return self.evaluate_model(self.robot.full(q), copy)

    def evaluate_model(self, q_model: np.ndarray, copy: bool = True) -> PairResult:
        """All pairs at a model configuration (model.nq,), coupled joints included."""
        model = self.robot.model
        if self._data is None:
            self._data = model.createData()
            pin.computeJointJacobians(model, self._data, pin.neutral(model))
            self._X, viewed = placements(self._data, model.njoints)
            self._copy = not viewed
        pin.computeJointJacobians(model, self._data, np.ascontiguousarray(q_model, dtype=float))
        if self._copy:
            copy_placements(self._data, self._X)
        if self.backend == "analytic":
            self.evaluate_kinematics(self._X, self._data.J)
        else:
            self.evaluate_coal(self._data, self._X)
        return self.result.copy() if copy else self.result

    @property
    def broadphase(self) -> bool:
        """Whether the broadphase certifies far pairs (fixed at construction: the compiled kernels
        hold the evaluator's arrays)."""
        return self._broadphase

    def clearances(self, out: np.ndarray | None = None) -> np.ndarray:
        """Every pair's exact clearance (P,) m at the last evaluation: ``result.clearance`` with the
        pairs the broadphase certified (``result.exact`` False, their entry a lower bound) computed
        now from the segments' end points (for logs and reports; the control loop needs only the
        exact ones). Into out when given."""
        P = len(self.r_sum)
        if out is None:
            out = np.empty(P)
        elif not (isinstance(out, np.ndarray) and out.shape == (P,) and out.dtype == np.float64
                  and out.flags.c_contiguous and out.flags.writeable):
            raise ValueError(f"out must be a writable contiguous float64 array of shape ({P},), got {out!r}")
        r = self.result
        exact_clearances(self.end_a, self.end_b, self.pair_a, self.pair_b, self.r_sum, r.clearance, r.exact, out)
        return out

    def evaluate_kinematics(self, X: np.ndarray, J: np.ndarray) -> PairResult:
        """All pairs from pinocchio's joint placements X (njoints, 12, see
        :func:`wbc.model.views.placements`) and world joint Jacobians J (6, model.nv), computed
        this tick; analytic kernel. Returns the evaluator's buffers, overwritten by the next call."""
        self.min_index = int(evaluate_pairs(X, J, *self.kernel_args, self.jacobian_cutoff, *self.kernel_outputs))
        return self.result

    def evaluate_coal(self, data: pin.Data, X: np.ndarray) -> int:
        """All pairs with coal, from pinocchio's kinematics in data (placements and data.J computed
        this tick; X their view); returns the index of the closest pair (-1 without pairs)."""
        model, r = self.robot.model, self.result
        sk = self.robot.skeleton
        pin.updateGeometryPlacements(model, data, self._gmodel, self._gdata)
        if len(self._external):
            self._place_externals()
        pin.computeDistances(self._gmodel, self._gdata)
        rows = [(res.normal, res.getNearestPoint1(), res.getNearestPoint2(), res.min_distance)
                for res in self._gdata.distanceResults]
        ia, ib = self.pair_a, self.pair_b
        if rows:
            n12 = np.array([row[0] for row in rows])  # unit, from capsule a to capsule b
            p1 = np.array([row[1] for row in rows])
            p2 = np.array([row[2] for row in rows])
            r.clearance[:] = [row[3] for row in rows]
            r.pa[:] = p1 - sk.radius[ia, None] * n12
            r.pb[:] = p2 + sk.radius[ib, None] * n12
            r.normal[:] = -n12
        r.d[:] = r.clearance + self.r_sum
        R = X[:, :9].reshape(-1, 3, 3).transpose(0, 2, 1)[sk.joint]
        self.end_a[:] = np.einsum("sij,sj->si", R, sk.a_joint) + X[sk.joint, 9:]
        self.end_b[:] = np.einsum("sij,sj->si", R, sk.b_joint) + X[sk.joint, 9:]
        A, B = self.end_a, self.end_b
        r.sa[:] = _param(A[ia], B[ia], r.pa)
        r.sb[:] = _param(A[ib], B[ib], r.pb)
        for k in np.flatnonzero(r.d <= DEGENERATE_DISTANCE):
            r.normal[k] = _fallback_normal(B[ia[k]] - A[ia[k]], B[ib[k]] - A[ib[k]])
        r.exact[:] = True
        pair_jacobians_call(data.J, *self.supports, sk.joint, ia, ib, r.pa, r.pb, r.normal,
                            r.clearance, self.jacobian_cutoff, r.Ja, r.Jb, r.grad, self.filled)
        self.min_index = int(np.argmin(r.clearance)) if rows else -1
        return self.min_index


def _capsule_placement(a: np.ndarray, b: np.ndarray) -> tuple[pin.SE3, float]:
    """The placement (its z axis along b - a, origin at the middle) and full length (m) of coal's
    capsule around the segment [a, b]."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), axis / length).matrix() if length > 0 else np.eye(3)
    return pin.SE3(R, 0.5 * (a + b)), length


def _param(p1: np.ndarray, p2: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Normalised positions (n,) of the points x (n, 3) along the segments [p1, p2] (n, 3)."""
    u = p2 - p1
    uu = np.einsum("ij,ij->i", u, u)
    t = np.einsum("ij,ij->i", x - p1, u) / np.where(uu > 0, uu, 1.0)
    return np.clip(np.where(uu > 0, t, 0.0), 0.0, 1.0)
