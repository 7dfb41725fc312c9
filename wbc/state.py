"""The robot's state at one control tick, computed once and read by every task.

``State.update(q, v, t)`` runs the kinematics (joint placements and world joint Jacobians), the
skeleton's pair evaluation, the mass matrix, the gravity torque and the mass matrix's Cholesky
factor (:mod:`wbc.dynamics`, compiled, from the same kinematics). The inverse mass matrix, the
nonlinear effects and frame placements/Jacobians are computed on first use in the tick and cached.
Everything is in the robot's independent coordinates (see :class:`wbc.Robot`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from .dynamics import Inertias, cholesky_inverse, cholesky_solve, dynamics, nonlinear_effects
from .kernels import evaluate_pairs, frame_kinematics
from .kinematics import expand, forward_coupled, velocity_bias
from .pairs import PairEvaluator, PairResult
from .robot import Robot


@dataclass
class FrameState:
    """A frame at this tick: rotation R (3, 3) and position p (3,) in the world (m), and the
    Jacobian J (6, nv): linear velocity of the frame origin over angular velocity, world axes."""

    R: np.ndarray
    p: np.ndarray
    J: np.ndarray


class State:
    """Kinematics and dynamics at (q, v, t), shared by the tasks of one controller.

    Attributes (after ``update``): q, v (nv,), t (s); q_model, v_model (model.nq,); oR, op, J:
    joint placements and world joint Jacobians of the model; pairs: the skeleton's
    :class:`PairResult`, min_pair: the index of the closest pair; M (nv, nv) mass matrix (kg m^2)
    and its Cholesky factor L; g (nv,) gravity torque (N m); T kinetic energy (J). On first use in
    the tick: Minv, h (nonlinear effects C v + g, N m; computing it also fills V and A, the body
    twists and bias accelerations of :func:`wbc.kinematics.velocity_bias`), frame(name_or_id). The
    arrays are overwritten by the next update.
    """

    def __init__(self, robot: Robot, backend: str = "analytic", jacobian_cutoff: float = np.inf):
        self.robot = robot
        self.model = robot.model
        self._kin = robot.kinematics
        self.oR, self.op, self.J = self._kin.buffers()
        self._pairs = PairEvaluator(robot, backend, jacobian_cutoff)
        self._analytic = backend == "analytic"
        self._frames: dict[int, list] = {}  # frame id -> [tick computed, FrameState, kernel constants]
        self._tick = 0
        nv, nm = robot.nv, robot.model.nq
        self._trip = robot.coupling_triplets
        self.q_model, self.v_model = np.zeros(nm), np.zeros(nm)
        self.M, self.L, self.g = np.zeros((nv, nv)), np.zeros((nv, nv)), np.zeros(nv)
        self._Minv_buf = np.zeros((nv, nv))
        self.V, self.A = np.zeros((robot.model.njoints, 6)), np.zeros((robot.model.njoints, 6))
        self._hm, self._h_buf = np.zeros(nm), np.zeros(nv)
        inertias = Inertias(robot.model)
        kin = robot.kinematics
        self._dyn_consts = (kin.parents, kin.iq, inertias.mass, inertias.lever, inertias.inertia, inertias.gravity)
        self._dyn_scratch = inertias.scratch
        self.pairs: PairResult = self._pairs.result
        self._tick_args = (*self._trip, self.q_model, kin.parents, kin.R0, kin.p0, kin.axis, kin.kind, kin.iq,
                           self.oR, self.op, self.J, *self._pairs.kernel_args, *self._dyn_consts,
                           *self._dyn_scratch, self.M, self.g, self.L)
        self.q = robot.neutral()  # the tick's own copies of q and v
        self.v = np.zeros(robot.nv)
        self.t = 0.0
        self.update(self.q, self.v, 0.0)

    def update(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> None:
        """Compute everything for this tick. q, v: (nv,) independent positions (rad) and velocities."""
        np.copyto(self.q, q)
        np.copyto(self.v, v)
        self.t = t
        if self._analytic:
            self.min_pair, self.T = analytic_tick(q, v, *self._tick_args)
        else:
            self._kin.compute_coupled(q, *self._trip, self.q_model, self.oR, self.op, self.J)
            self._pairs.evaluate_model(self.q_model, copy=False)
            self.min_pair = self._pairs.min_index
            self.T = dynamics(self.oR, self.op, self.J, *self._dyn_consts, *self._trip, v, *self._dyn_scratch,
                              self.M, self.g, self.L)
        self._Minv = None
        self._h = None
        self._tick += 1

    @property
    def Minv(self) -> np.ndarray:
        """Inverse mass matrix (nv, nv)."""
        if self._Minv is None:
            cholesky_inverse(self.L, self._Minv_buf)
            self._Minv = self._Minv_buf
        return self._Minv

    def solve(self, b: np.ndarray) -> np.ndarray:
        """M^-1 b (nv,)."""
        out = np.empty(self.robot.nv)
        cholesky_solve(self.L, np.ascontiguousarray(b, dtype=float), out)
        return out

    @property
    def h(self) -> np.ndarray:
        """Nonlinear effects S^T (C(q, v) v + g(q)) (nv,), N m; also fills V and A."""
        if self._h is None:
            bias_and_h(self.v, *self._trip, self.v_model, self.J, self._kin.parents, self._kin.iq, self.oR, self.op,
                       *self._dyn_consts[2:], self.V, self.A, self._hm, self._h_buf)
            self._h = self._h_buf
        return self._h

    def frame(self, frame: int | str) -> FrameState:
        """Placement and Jacobian of a frame (pinocchio frame id or URDF name), computed once per tick."""
        fid = int(frame) if isinstance(frame, int | np.integer) else self.robot.frame_id(frame)
        entry = self._frames.get(fid)
        if entry is None:
            entry = [-1, FrameState(np.empty((3, 3)), np.empty(3), np.empty((6, self.robot.nv))),
                     self.robot.frame_constants(fid)]
            self._frames[fid] = entry
        fs = entry[1]
        if entry[0] != self._tick:
            frame_kinematics(self.oR, self.op, self.J, *entry[2], fs.R, fs.p, fs.J)
            entry[0] = self._tick
        return fs


@numba.njit(cache=True)
def analytic_tick(q, v, S_k, S_j, S_v, q_model, parents, R0, p0, axis, kind, iq, oR, op, J,
                  support, seg_joint, seg_a, seg_b, pair_a, pair_b, r_sum, S_k2, S_j2, S_v2, cutoff,
                  A, B, pa, pb, sa, sb, d, clearance, n, Ja, Jb, grad,
                  parents2, iq2, mass, lever, inertia, gvec, cm, ch, cI, Mm, gm, M, g, L):  # pragma: no cover
    """Kinematics, every pair and the dynamics terms of one tick in one compiled call; returns the
    index of the closest pair and the kinetic energy."""
    forward_coupled(q, S_k, S_j, S_v, q_model, parents, R0, p0, axis, kind, iq, oR, op, J)
    k = evaluate_pairs(oR, op, J, support, seg_joint, seg_a, seg_b, pair_a, pair_b, r_sum, S_k2, S_j2, S_v2,
                       cutoff, A, B, pa, pb, sa, sb, d, clearance, n, Ja, Jb, grad)
    T = dynamics(oR, op, J, parents2, iq2, mass, lever, inertia, gvec, S_k, S_j, S_v, v, cm, ch, cI, Mm, gm,
                 M, g, L)
    return k, T


@numba.njit(cache=True)
def bias_and_h(v, S_k, S_j, S_v, v_model, J, parents, iq, oR, op, mass, lever, inertia, gvec, V, A, hm,
               h):  # pragma: no cover - compiled
    """v_model = S v, body twists V and bias accelerations A, and h = S^T (C v + g)."""
    expand(v, S_k, S_j, S_v, v_model)
    velocity_bias(J, parents, iq, v_model, V, A)
    nonlinear_effects(oR, op, J, parents, iq, mass, lever, inertia, gvec, V, A, hm)
    h[:] = 0.0
    for e in range(S_k.shape[0]):
        h[S_j[e]] += S_v[e] * hm[S_k[e]]
