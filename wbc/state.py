"""The robot's state at one control tick, computed once and read by every task.

``State.update(q, v, t)`` runs the kinematics (joint placements and world joint Jacobians), the
skeleton's pair evaluation, the mass matrix, the gravity torque and the mass matrix's Cholesky
factor (:mod:`wbc.dynamics`, from the same kinematics), and the tracked frames, in one compiled
call on one record (:mod:`wbc.tick`). The inverse mass matrix, the
nonlinear effects and frame placements/Jacobians are computed on first use in the tick and cached.
Everything is in the robot's independent coordinates (see :class:`wbc.Robot`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dynamics import Inertias, cholesky_solve, dynamics
from .kernels import frame_kinematics
from .pairs import PairEvaluator, PairResult
from .robot import Robot
from .tick import TickData, inverse_mass, nonlinear, tick, tracked_frames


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
    twists and bias accelerations of :func:`wbc.kinematics.velocity_bias`). ``frame(name_or_id)``:
    a frame's placement and Jacobian; frames registered with ``track`` are computed by every
    update, in the same compiled call, the others on first use in the tick. The arrays are
    overwritten by the next update.
    """

    def __init__(self, robot: Robot, backend: str = "analytic", jacobian_cutoff: float = np.inf):
        self.robot = robot
        self.model = robot.model
        self._kin = robot.kinematics
        self.oR, self.op, self.J = self._kin.buffers()
        self._pairs = PairEvaluator(robot, backend, jacobian_cutoff)
        self._analytic = backend == "analytic"
        # frame id or name -> [tick computed (None: tracked), FrameState, frame_kinematics constants]
        self._frames: dict[int | str, list] = {}
        self._tracked: list[int] = []
        self._tick = 0
        nv, nm = robot.nv, robot.model.nq
        self._trip = robot.coupling_triplets
        self.q_model, self.v_model = np.zeros(nm), np.zeros(nm)
        self.M, self.L, self.g = np.zeros((nv, nv)), np.zeros((nv, nv)), np.zeros(nv)
        self._Minv_buf, self._Minv_work = np.zeros((nv, nv)), np.zeros((nv, nv))
        self._lazy = np.zeros(2, dtype=np.int64)  # M^-1, h computed this tick
        self.V, self.A = np.zeros((robot.model.njoints, 6)), np.zeros((robot.model.njoints, 6))
        self._hm, self._h_buf = np.zeros(nm), np.zeros(nv)
        inertias = Inertias(robot.model)
        kin = robot.kinematics
        self._dyn_consts = (kin.parents, kin.iq, inertias.mass, inertias.lever, inertias.inertia, inertias.gravity)
        self._dyn_scratch = inertias.scratch
        self.pairs: PairResult = self._pairs.result
        self.q = robot.neutral()  # the tick's own copies of q and v
        self.v = np.zeros(robot.nv)
        self.t = 0.0
        self._build_record()
        tick.disable_compile(False)
        self.update(self.q.copy(), self.v.copy(), 0.0)  # compiles (or loads) tick for this record's types
        tick.disable_compile(True)  # so that other argument types raise TypeError in update, not compile

    def _build_record(self) -> None:
        """The :class:`wbc.tick.TickData` of this State, with arrays for the tracked frames."""
        kin, sk, r, nv = self._kin, self.robot.skeleton, self.pairs, self.robot.nv
        F = len(self._tracked)
        f_joint = np.array([self.model.frames[f].parentJoint for f in self._tracked], dtype=np.int64)
        f_R = np.array([self.model.frames[f].placement.rotation for f in self._tracked]).reshape(F, 3, 3)
        f_p = np.array([self.model.frames[f].placement.translation for f in self._tracked]).reshape(F, 3)
        self._fR, self._fp, self._fJ = np.zeros((F, 3, 3)), np.zeros((F, 3)), np.zeros((F, 6, nv))
        ev = self._pairs
        self._record = TickData(
            self.q, self.v, self.q_model, *self._trip,
            kin.parents, kin.R0, kin.p0, kin.axis, kin.kind, kin.iq, kin.support, self.oR, self.op, self.J,
            sk.joint, sk.a_joint, sk.b_joint, ev.pair_a, ev.pair_b, ev.r_sum, ev.jacobian_cutoff,
            ev.A, ev.B, r.pa, r.pb, r.sa, r.sb, r.d, r.clearance, r.normal, r.Ja, r.Jb, r.grad,
            *self._dyn_consts[2:], *self._dyn_scratch, self.M, self.g, self.L,
            f_joint, f_R, f_p, self._fR, self._fp, self._fJ,
            self._lazy, self._Minv_buf, self._Minv_work, self.v_model, self.V, self.A, self._hm, self._h_buf)
        for k, fid in enumerate(self._tracked):
            fs = self._frames[fid][1]
            fs.R, fs.p, fs.J = self._fR[k], self._fp[k], self._fJ[k]

    def track(self, frame: int | str) -> None:
        """Compute this frame (pinocchio frame id or URDF name) in every update, within the one
        compiled call. Call it before the control loop: the frame's arrays are reallocated, so
        FrameStates obtained earlier are updated in place but arrays taken from them are not."""
        fid = self._frame_index(frame)
        if fid in self._tracked:
            return
        self._tracked.append(fid)
        self.frame(fid)
        self._frames[fid][0] = None  # the name's key holds the same entry
        self._build_record()
        tracked_frames(self._record)

    def update(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> None:
        """Compute everything for this tick. q, v: (nv,) independent positions (rad) and velocities
        (rad/s), ideally contiguous float64 arrays (anything else is converted first); a wrong shape
        or a non-finite entry raises ValueError before anything is computed."""
        if self._analytic:
            self.update_with(tick, q, v, t)
            return
        q, v = self._converted(q, v)
        if q.shape != self.q.shape or v.shape != self.v.shape or not (np.all(np.isfinite(q))
                                                                      and np.all(np.isfinite(v))):
            self._refuse(q, v)
        np.copyto(self.q, q)
        np.copyto(self.v, v)
        self._kin.compute_coupled(q, *self._trip, self.q_model, self.oR, self.op, self.J)
        self._pairs.evaluate_model(self.q_model, copy=False)
        self.min_pair = self._pairs.min_index
        self.T = dynamics(self.oR, self.op, self.J, *self._dyn_consts, *self._trip, v, *self._dyn_scratch,
                          self.M, self.g, self.L)
        tracked_frames(self._record)
        self._lazy[:] = 0
        self._done(t)

    def update_with(self, kernel, q: np.ndarray, v: np.ndarray, t: float, *extra) -> None:
        """As ``update``, with the analytic backend, through ``kernel(q, v, record, *extra)``: a
        compiled function that runs :func:`wbc.tick.tick` on the State's record first and returns
        its result, and may then compute more from the record (:mod:`wbc.tasks.fused`)."""
        try:
            k, T = kernel(q, v, self._record, *extra)
        except TypeError:  # not contiguous float64 arrays: the kernels compile for no other types
            q, v = self._converted(q, v)
            k, T = kernel(q, v, self._record, *extra)
        if k < 0:
            self._refuse(q, v)
        self.min_pair, self.T = k, T
        self._done(t)

    def _done(self, t: float) -> None:
        self.t = t
        self._tick += 1

    @property
    def record(self) -> TickData:
        """The :class:`wbc.tick.TickData` the analytic tick runs on."""
        return self._record

    def tracked_index(self, frame: int | str) -> int:
        """The row of a tracked frame in the record's frame arrays (fR, fp, fJ)."""
        return self._tracked.index(self._frame_index(frame))

    def _converted(self, q, v) -> tuple[np.ndarray, np.ndarray]:
        return self.robot.check_configuration(q, "q"), self.robot.check_configuration(v, "v")

    def _refuse(self, q, v) -> None:
        self._converted(q, v)  # raises the error that names q or v
        raise ValueError(f"q and v must be finite arrays of shape ({self.robot.nv},)")

    @property
    def Minv(self) -> np.ndarray:
        """Inverse mass matrix (nv, nv)."""
        if not self._lazy[0]:
            inverse_mass(self._record)
        return self._Minv_buf

    def solve(self, b: np.ndarray) -> np.ndarray:
        """M^-1 b (nv,)."""
        out = np.empty(self.robot.nv)
        cholesky_solve(self.L, np.ascontiguousarray(b, dtype=float), out)
        return out

    @property
    def h(self) -> np.ndarray:
        """Nonlinear effects S^T (C(q, v) v + g(q)) (nv,), N m; also fills v_model, V and A."""
        if not self._lazy[1]:
            nonlinear(self._record)
        return self._h_buf

    def _frame_index(self, frame: int | str) -> int:
        return int(frame) if isinstance(frame, int | np.integer) else self.robot.frame_id(frame)

    def frame(self, frame: int | str) -> FrameState:
        """Placement and Jacobian of a frame (pinocchio frame id or URDF name), computed once per tick."""
        entry = self._frames.get(frame)
        if entry is None:
            fid = self._frame_index(frame)
            entry = self._frames.get(fid)
            if entry is None:
                entry = [-1, FrameState(np.empty((3, 3)), np.empty(3), np.empty((6, self.robot.nv))),
                         self.robot.frame_constants(fid)]
                self._frames[fid] = entry
                self._frames[self.model.frames[fid].name] = entry
        fs = entry[1]
        if entry[0] is not None and entry[0] != self._tick:
            frame_kinematics(self.oR, self.op, self.J, *entry[2], fs.R, fs.p, fs.J)
            entry[0] = self._tick
        return fs
