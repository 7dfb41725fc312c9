"""The robot's kinematics at one tick of the velocity mode, computed once and read by every task:
pinocchio's joint placements and world joint Jacobians (``computeJointJacobians``), the skeleton's
pairs (eq. 1-9, :class:`wbc.collision.pairs.PairEvaluator`'s compiled kernel on those arrays) and
the frames the tasks track. No mass matrix: the velocity mode needs none."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc.collision.config import PairConfig
from wbc.collision.pairs import PairEvaluator, PairResult
from wbc.kinematic.kernels import obstacle_rates, pairs_and_frames
from wbc.model.robot import Robot, check_robot
from wbc.model.views import copy_placements, placements
from wbc.state import kernels
from wbc.state.state import FrameState


class KinematicState:
    """Placements, joint Jacobians, pairs and frames at the configuration q.

    Attributes (after ``update``; overwritten by the next one):
        q (nq,): the configuration (pinocchio's convention); q_model (model.nq,) with coupled joints.
        J_model (6, model.nv): world joint Jacobians (a view of pinocchio's data.J).
        pairs: the skeleton's :class:`wbc.collision.pairs.PairResult` (Jacobians for the pairs
            within their ``jacobian_cutoff``); min_pair: the closest pair's index (-1 without pairs).
        pair_config: the :class:`wbc.collision.config.PairConfig` given (or every pair's).
        obstacle_rate (P,): n^T (w_a - w_b) (m/s), the share of each pair's clearance rate that
            external capsules' motion makes (:meth:`wbc.External.set`'s velocities at the witness
            points; 0 for the robot's own pairs): c-dot = grad . v + obstacle_rate.

    Args:
        robot: the robot.
        pairs: the :class:`wbc.collision.config.PairConfig` (a controller's, from its avoidance):
            collision-point Jacobians only for pairs with clearance below its jacobian_cutoff.
            None: every pair's.
    """

    def __init__(self, robot: Robot, pairs: PairConfig | None = None):
        self.robot = robot = check_robot(robot)
        self.model = model = robot.model
        self.data = model.createData()
        self.evaluator = PairEvaluator(robot, "analytic", pairs)
        self.pair_config: PairConfig = self.evaluator.config
        self.pairs: PairResult = self.evaluator.result
        self.q, self._v = robot.neutral(), np.zeros(robot.nv)
        self.q_model, self._v_model = np.zeros(model.nq), np.zeros(model.nv)
        Sq = np.nonzero(robot.coupling_q)
        self._prepare = (self._v, Sq[0].astype(np.int64), Sq[1].astype(np.int64),
                         robot.coupling_q[Sq].astype(float), robot.coupling_offset, *robot.coupling_triplets)
        pin.computeJointJacobians(model, self.data, pin.neutral(model))
        self._X, viewed = placements(self.data, model.njoints)
        self._copy = not viewed
        self.J_model = self.data.J
        self._S = robot.coupling_triplets
        self._fids: list[int] = []
        self._frames: dict[int, FrameState] = {}
        self._build_frames()
        sk = robot.skeleton
        self._external_pairs = np.flatnonzero(sk.external_pairs).astype(np.int64)
        self.obstacle_rate = np.zeros(len(sk.pairs))
        ev = self.evaluator
        self._rates = (ev.scalars, ev.points, ev.pair_index, sk.velocity, self._external_pairs, self.obstacle_rate)
        self.min_pair = -1
        self.update(robot.neutral())

    def _build_frames(self) -> None:
        model, F, nv = self.model, len(self._fids), self.robot.nv
        f_joint = np.array([model.frames[f].parentJoint for f in self._fids], dtype=np.int64)
        frame_R = np.array([model.frames[f].placement.rotation for f in self._fids]).reshape(F, 3, 3)
        frame_p = np.array([model.frames[f].placement.translation for f in self._fids]).reshape(F, 3)
        fR, fp, fJ = np.zeros((F, 3, 3)), np.zeros((F, 3)), np.zeros((F, 6, nv))
        for k, fid in enumerate(self._fids):
            fs = self._frames[fid]
            fR[k], fp[k], fJ[k] = fs.R, fs.p, fs.J
            fs.R, fs.p, fs.J = fR[k], fp[k], fJ[k]
        ev = self.evaluator
        self._args = (self._X, self.J_model, *ev.kernel_args, ev.jacobian_cutoff, *ev.kernel_outputs,
                      self.robot.support, f_joint, np.ascontiguousarray(frame_R), np.ascontiguousarray(frame_p),
                      *self._S, fR, fp, fJ)

    def update(self, q: np.ndarray) -> None:
        """Compute everything for the configuration q (nq,); a wrong shape or a non-finite entry
        raises ValueError naming q."""
        q = np.ascontiguousarray(q, dtype=float)
        status = kernels.prepare(q, self._v, self.q, *self._prepare, self.q_model, self._v_model) \
            if q.shape == self.q.shape else -1
        if status < 0:
            self.robot.check_configuration(q, "q")
            raise ValueError(f"q must have shape ({self.robot.nq},) with finite entries")
        pin.computeJointJacobians(self.model, self.data, self.q_model)
        if self._copy:
            copy_placements(self.data, self._X)
        self.min_pair = int(pairs_and_frames(*self._args))
        if len(self._external_pairs):
            obstacle_rates(*self._rates)
        self.evaluator.min_index = self.min_pair

    def frame(self, name: str) -> FrameState:
        """A frame's world rotation R (3, 3), position p (3,) (m) and Jacobian J (6, nv) (linear over
        angular, world axes at the frame's origin), computed by every update once asked for (the
        first request recomputes this tick's)."""
        fid = self.robot.frame_id(name)
        fs = self._frames.get(fid)
        if fs is None:
            fs = self._frames[fid] = FrameState(np.empty((3, 3)), np.empty(3), np.empty((6, self.robot.nv)))
            self._fids.append(fid)
            self._build_frames()
            self.update(self.q.copy())
        return fs
