"""The robot's state at one control tick, computed once with pinocchio and read by every task.

``State.update(q, v, t)`` checks the input, forms the model configuration (q_model = S_q q +
offset, v_model = S v), and calls pinocchio's ``crba`` in the WORLD convention (joint placements
``data.oMi``, world joint Jacobians ``data.J`` and the mass matrix ``data.M``) and
``computeGeneralizedGravity`` (``data.g``). One compiled call (:func:`wbc.state.kernels.tick`) then
reduces M and g to the independent coordinates, factors M = L L^T, evaluates every skeleton pair
(eq. 1-9) and the tracked frames, reading pinocchio's arrays through views
(:mod:`wbc.model.views`). On first use in a tick: the inverse mass matrix (from L), the nonlinear
effects (pinocchio's ``nonLinearEffects``) and the Jacobians' time variation
(``computeJointJacobiansTimeVariation``), and frames that are not tracked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.bound import bind
from wbc.collision.config import PairConfig
from wbc.collision.pairs import PairEvaluator, PairResult
from wbc.linalg import cholesky_inverse, cholesky_solve, inverse_diagonal
from wbc.model.robot import Robot, check_robot
from wbc.model.views import copy_motions, copy_placements, motions, placements
from wbc.state import kernels

_crba, _gravity, _WORLD = pin.crba, pin.computeGeneralizedGravity, pin.Convention.WORLD


@dataclass
class FrameState:
    """A frame at this tick: rotation R (3, 3) and position p (3,) in the world (m), and the
    Jacobian J (6, nv): linear velocity of the frame origin over angular velocity, world axes
    (pinocchio's LOCAL_WORLD_ALIGNED), in the robot's independent coordinates."""

    R: np.ndarray
    p: np.ndarray
    J: np.ndarray


class State:
    """Kinematics and dynamics at (q, v, t), shared by the tasks of one controller.

    Attributes (after ``update``; the arrays are overwritten by the next one):
        q (nq,), v (nv,), t: the tick's configuration (pinocchio convention), velocity (rad/s,
            m/s) and time (s).
        q_model (model.nq,), v_model (model.nv,): the same for the model, coupled joints included.
        data: the pinocchio Data these are computed in.
        J_model: (6, model.nv) world joint Jacobians (a view of ``data.J``).
        M (nv, nv): mass matrix S^T M S (kg m^2, kg); L its Cholesky factor (M = L L^T) and
            L_inv_diag (nv,) = 1 / diag(L); g (nv,) gravity torque (N m); T kinetic energy (J).
        pairs: the skeleton's :class:`wbc.collision.pairs.PairResult`; min_pair the index of the
            closest pair (-1 without pairs); evaluator: the :class:`wbc.collision.pairs.PairEvaluator`
            that fills it (its end_a, end_b are the segments' world endpoints; its config the
            :class:`wbc.collision.config.PairConfig` given).
        loop_rates: (2,) ``[max_damping_rate, max_stiffness_rate]`` (1/s, 1/s^2), the form the
            tasks' compiled kernels read (an array bound once, so a change of a bound reaches them;
            writable, as numba types a read-only array on a slower path: set the two properties,
            which validate, not this).
    On first use in the tick: ``Minv`` (nv, nv); ``nle`` (nv,) nonlinear effects
    S^T (C(q, v) v + g(q)) (N m) and with it ``body_motions`` (the bodies' velocities and bias
    accelerations); ``dJ_model`` (6, model.nv), the time derivative of J_model (a view of
    ``data.dJ``). ``frame(name_or_id)``: a frame's placement and Jacobian; frames
    registered with ``track`` are computed by every update in the compiled call.

    Args:
        robot: the robot.
        backend: pair evaluation, "analytic" (the compiled kernel) or "coal" (coal's distances).
        pairs: the :class:`wbc.collision.config.PairConfig` (a controller's, from its avoidance
            tasks): collision-point Jacobians only for pairs with clearance below its
            jacobian_cutoff. None: every pair's.
    """

    def __init__(self, robot: Robot, backend: str = "analytic", pairs: PairConfig | None = None):
        self.robot = robot = check_robot(robot)
        self.model = model = robot.model
        self.data = model.createData()
        self.evaluator = PairEvaluator(robot, backend, pairs)
        self.pairs: PairResult = self.evaluator.result
        self._analytic = backend == "analytic"
        # the coal backend's compiled tick computes no Jacobians: evaluate_coal does
        self._no_cutoff = np.full(len(robot.skeleton.pairs), -np.inf)
        nv = robot.nv
        self.q, self.v, self.t = robot.neutral(), np.zeros(robot.nv), 0.0
        self.q_model, self.v_model = np.zeros(model.nq), np.zeros(model.nv)
        Sq = np.nonzero(robot.coupling_q)
        self._Sq = (Sq[0].astype(np.int64), Sq[1].astype(np.int64), robot.coupling_q[Sq].astype(float),
                    robot.coupling_offset)
        self._S = robot.coupling_triplets
        self._prepare_args = bind((self.q, self.v, *self._Sq, *self._S, self.q_model, self.v_model))
        self._ML, self._gLd = np.zeros((2, nv, nv)), np.zeros((2, nv))  # grouped for the compiled tick
        (self.M, self.L), (self.g, self.L_inv_diag) = self._ML, self._gLd
        self.T = 0.0
        self.min_pair = -1
        self.loop_rates = np.array([np.inf, np.inf])
        self._Minv, self._Minv_work, self._nle = np.zeros((nv, nv)), np.zeros((nv, nv)), np.zeros(nv)
        self._tick = 0
        self._lazy = {"Minv": -1, "Minv_diag": -1, "nle": -1, "dJ": -1}
        self._Minv_diag = np.zeros(nv)
        pin.crba(model, self.data, pin.neutral(model), pin.Convention.WORLD)
        self._X, viewed = placements(self.data, model.njoints)
        #: the placements are copied from data.oMi each tick when no view of them could be taken
        self.placements_copied = not viewed
        pin.nonLinearEffects(model, self.data, pin.neutral(model), self.v_model)
        (self._V, v_viewed), (self._Agf, a_viewed) = motions(self.data.v, model.njoints), \
            motions(self.data.a_gf, model.njoints)
        #: the body motions are copied from data.v and data.a_gf each tick when no view could be taken
        self.motions_copied = not (v_viewed and a_viewed)
        self.J_model = self.data.J
        self._Mm, self._gm, self._nle_m, self._dJ = self.data.M, self.data.g, self.data.nle, self.data.dJ
        # frame id -> [tick computed (None: tracked), FrameState]; names map to the same entries
        self._frames: dict[int | str, list] = {}
        self._tracked: list[int] = []
        self._build_frames()
        self.update(self.q.copy(), self.v.copy(), 0.0)
        kernels.prepare_bound.disable_compile()  # other argument types raise TypeError: update converts them

    @property
    def max_damping_rate(self) -> float:
        """The largest rate c / m (1/s) that one damping term of a task may have: c its damping
        coefficient along a direction, m the robot's inertia along it. The controller sets it from
        its loop (:func:`wbc.control.loop.loop_rates`, docs/theory.md, "Delay"); inf (a State of its
        own) means no bound."""
        return float(self.loop_rates[0])

    @max_damping_rate.setter
    def max_damping_rate(self, value: float) -> None:
        self.loop_rates[0] = _rate("max_damping_rate", value, "1/s")

    @property
    def max_stiffness_rate(self) -> float:
        """The largest k / m (1/s^2) that the repulsion's spring may have, k its stiffness along a
        pair's normal, m the pair's relative inertia along it: the square of the highest natural
        frequency the loop holds (:func:`wbc.control.loop.loop_rates`); inf means no bound. The
        posture and impedance springs are not capped (their potential, and passivity, stay)."""
        return float(self.loop_rates[1])

    @max_stiffness_rate.setter
    def max_stiffness_rate(self, value: float) -> None:
        self.loop_rates[1] = _rate("max_stiffness_rate", value, "1/s^2")

    def _build_frames(self) -> None:
        model, F, nv = self.model, len(self._tracked), self.robot.nv
        self._f_joint = np.array([model.frames[f].parentJoint for f in self._tracked], dtype=np.int64)
        # (placement in the joint, world) rotations and positions, and the Jacobians, of the tracked frames
        self._frame_R, self._frame_p, self._fJ = np.zeros((2, F, 3, 3)), np.zeros((2, F, 3)), np.zeros((F, 6, nv))
        for k, fid in enumerate(self._tracked):
            self._frame_R[0, k] = model.frames[fid].placement.rotation
            self._frame_p[0, k] = model.frames[fid].placement.translation
            fs = self._frames[fid][1]
            fs.R, fs.p, fs.J = self._frame_R[1, k], self._frame_p[1, k], self._fJ[k]
        ev = self.evaluator
        self._tick_args = bind((
            self._X, self.J_model, self._Mm, self._gm, self.v, *self._S, self._ML, self._gLd, self.robot.support,
            *ev.kernel_args, ev.jacobian_cutoff if self._analytic else self._no_cutoff, *ev.kernel_outputs,
            self._f_joint,
            self._frame_R, self._frame_p, self._fJ))

    def track(self, frame: int | str) -> None:
        """Compute this frame (pinocchio frame id or URDF name) in every update, within the one
        compiled call. Call it before the control loop: the frame's arrays are reallocated, so
        FrameStates obtained earlier are updated in place but arrays taken from them are not."""
        fid = self._frame_index(frame)
        if fid in self._tracked:
            return
        self.frame(fid)
        self._tracked.append(fid)
        self._frames[fid][0] = None  # the name's key holds the same entry
        self._build_frames()
        self.update(self.q.copy(), self.v.copy(), self.t)

    def update(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> None:
        """Compute everything for this tick. q (nq,) configuration in pinocchio's convention, v
        (nv,) velocity (rad/s, m/s), t (s); a wrong shape or a non-finite entry raises ValueError
        naming q or v before anything is computed."""
        try:
            status = kernels.prepare_bound(q, v, self._prepare_args)
        except TypeError:  # not contiguous float64 arrays: prepare compiles for no other types
            q, v = self.robot.check_configuration(q, "q"), self.robot.check_velocity(v, "v")
            status = kernels.prepare_bound(q, v, self._prepare_args)
        if status < 0:
            self.robot.check_configuration(q, "q")  # raises the error that names q or v
            self.robot.check_velocity(v, "v")
            raise ValueError(f"q must have shape ({self.robot.nq},) and v ({self.robot.nv},), both finite")
        model, data, qm = self.model, self.data, self.q_model
        _crba(model, data, qm, _WORLD)
        _gravity(model, data, qm)
        if self.placements_copied:
            copy_placements(data, self._X)
        self.min_pair, self.T = kernels.tick_bound(self._tick_args)
        if not self._analytic:
            self.min_pair = self.evaluator.evaluate_coal(data, self._X)
        self.t = t
        self._tick += 1

    def _fresh(self, what: str) -> bool:
        """True the first time `what` is asked for in this tick."""
        if self._lazy[what] == self._tick:
            return False
        self._lazy[what] = self._tick
        return True

    @property
    def Minv(self) -> np.ndarray:
        """Inverse mass matrix (nv, nv), from L."""
        if self._fresh("Minv"):
            cholesky_inverse(self.L, self._Minv, self._Minv_work)
        return self._Minv

    @property
    def Minv_diag(self) -> np.ndarray:
        """diag(M^-1) (nv,), 1/(kg m^2) or 1/kg: 1/(M^-1)_ii is coordinate i's effective inertia
        with the other coordinates free. From L, once per tick (the tasks' damping bounds read it)."""
        if self._fresh("Minv_diag"):
            inverse_diagonal(self.L, self._Minv_diag, self._Minv_work)
        return self._Minv_diag

    @property
    def nle(self) -> np.ndarray:
        """Nonlinear effects S^T (C(q, v) v + g(q)) (nv,), N m (pinocchio's nonLinearEffects)."""
        if self._fresh("nle"):
            pin.nonLinearEffects(self.model, self.data, self.q_model, self.v_model)
            kernels.reduce_vector(self._nle_m, *self._S, self._nle)
            if self.motions_copied:
                copy_motions(self.data.v, self._V)
                copy_motions(self.data.a_gf, self._Agf)
        return self._nle

    @property
    def body_motions(self) -> tuple[np.ndarray, np.ndarray]:
        """(V, A_gf), each (njoints, 6) linear over angular, in each joint's own frame: the body
        velocities (m/s, rad/s) and the body accelerations at qdd = 0 minus gravity (m/s^2,
        rad/s^2), as pinocchio's nonLinearEffects leaves them in data.v and data.a_gf (views)."""
        _ = self.nle
        return self._V, self._Agf

    @property
    def dJ_model(self) -> np.ndarray:
        """Time derivative (6, model.nv) of the world joint Jacobians (pinocchio's
        computeJointJacobiansTimeVariation; a view of data.dJ)."""
        if self._fresh("dJ"):
            pin.computeJointJacobiansTimeVariation(self.model, self.data, self.q_model, self.v_model)
        return self._dJ

    def solve(self, b: np.ndarray) -> np.ndarray:
        """M^-1 b (nv,)."""
        out = np.empty(self.robot.nv)
        cholesky_solve(self.L, np.ascontiguousarray(b, dtype=float), out)
        return out

    @property
    def placements(self) -> np.ndarray:
        """(njoints, 12) the joint placements data.oMi, row j: R[:, 0], R[:, 1], R[:, 2], p (m)."""
        return self._X

    def _frame_index(self, frame: int | str) -> int:
        return int(frame) if isinstance(frame, int | np.integer) else self.robot.frame_id(frame)

    def frame(self, frame: int | str) -> FrameState:
        """Placement and Jacobian of a frame (pinocchio frame id or URDF name), computed once per tick."""
        entry = self._frames.get(frame)
        if entry is None:
            fid = self._frame_index(frame)
            entry = self._frames.get(fid)
            if entry is None:
                entry = [-1, FrameState(np.empty((3, 3)), np.empty(3), np.empty((6, self.robot.nv)))]
                self._frames[fid] = entry
                self._frames[self.model.frames[fid].name] = entry
        if entry[0] is not None and entry[0] != self._tick:
            fs, f = entry[1], self.model.frames[self._frame_index(frame)]
            j = f.parentJoint
            kernels.frame_kinematics_call(self._X, self.J_model, self.robot.support[j], j,
                                     np.ascontiguousarray(f.placement.rotation), f.placement.translation.copy(),
                                     *self._S, fs.R, fs.p, fs.J)
            entry[0] = self._tick
        return entry[1]


def _rate(name: str, value, unit: str) -> float:
    """value as a float > 0 (or inf), else ValueError naming the bound."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        x = float("nan")
    if not x > 0:
        raise ValueError(f"{name} must be > 0 ({unit}) or inf, got {value!r}")
    return x
