"""Tasks of the velocity mode. Each gives, at a :class:`wbc.kinematic.KinematicState`, its error
e(q) and its Jacobian A with de/dt = -A v (exactly: the orientation rows include pinocchio's
Jlog3), and a weight per row; the controller asks A v = gain e / dt of every task in the
weighted least-squares sense, sum (A v - gain e / dt)^T diag(w) (A v - gain e / dt), so a task alone
closes the fraction ``gain`` of its error per tick. The tasks take their row weights as ``cost``
arguments, named as mink's and pink's, and keep them under the same names (``position_cost``,
``orientation_cost``, ``cost``: attributes that may be set, validated), each row's in ``weights``;
they multiply squared residuals: mink's and pink's ``cost`` c, which multiplies the residual, is a
weight c^2 here."""

from __future__ import annotations

import numba
import numpy as np
import pinocchio as pin

from wbc.checks import nonnegative, pose_into, positive, string
from wbc.frame_error import orientation_error
from wbc.model.robot import check_robot


def _gain(value) -> float:
    g = positive("gain", value)
    if g > 1.0:
        raise ValueError(f"gain must be in (0, 1] (the fraction of the error closed per tick), got {value!r}")
    return g


def _skew(x: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def _cost(name: str, value) -> float:
    return nonnegative(name, value).item()


class _Cost:
    """A cost argument kept as an attribute: validated when set, written into the task's
    ``weights`` at rows."""

    def __init__(self, rows: slice, doc: str):
        self.rows, self.__doc__ = rows, doc

    def __set_name__(self, owner, name: str) -> None:
        self.name = name

    def __get__(self, task, owner=None):
        return self if task is None else float(task.weights[self.rows][0])

    def __set__(self, task, value) -> None:
        task.weights[self.rows] = _cost(self.name, value)


_POSITION = _Cost(slice(0, 3), "The weight of the position rows, >= 0 (0 drops them).")
_ORIENTATION = _Cost(slice(3, 6), "The weight of the orientation rows, >= 0 (0 drops them).")


class KinematicTask:
    """A task of the velocity mode: ``residual(state) -> (A (m, nv), e (m,))`` and ``weights`` (m,),
    each row's weight (from the task's ``cost`` arguments). ``frames``: the URDF frames it reads
    through ``state.frame``; the controller registers them with its State once, when it is built."""

    name = "task"
    frames: tuple[str, ...] = ()
    weights: np.ndarray
    _frames: tuple = (None, {})

    def _frame(self, state, name: str):
        """state.frame(name), looked up once per state (a FrameState keeps its identity)."""
        bound, frames = self._frames
        if bound is not state:
            self._frames = bound, frames = state, {}
        fs = frames.get(name)
        if fs is None:
            fs = frames[name] = state.frame(name)
        return fs

    @property
    def gain(self) -> float:
        """The fraction of the error closed per tick, in (0, 1] (default 1; validated when set)."""
        return self.__dict__.get("_gain", 1.0)

    @gain.setter
    def gain(self, value: float) -> None:
        self._gain = _gain(value)

    def residual(self, state) -> tuple[np.ndarray, np.ndarray]:
        """(A, e): the task Jacobian (de/dt = -A v) and the error at this state."""
        raise NotImplementedError


class _PoseTarget(KinematicTask):
    """A task with a target pose (FrameTask: in the world; RelativeFrameTask: in its root's frame),
    kept as R_t (3, 3), p_t (3,)."""

    _R_t: np.ndarray
    _p_t: np.ndarray

    def set_target(self, target: pin.SE3) -> None:
        """The new target pose (pinocchio.SE3; about 1.4 us)."""
        pose_into("target", target, self._R_t, self._p_t)

    @property
    def target(self) -> pin.SE3:
        """The target pose (pinocchio.SE3): a copy (editing it changes nothing); setting the
        attribute is :meth:`set_target`."""
        return pin.SE3(self._R_t, self._p_t)

    @target.setter
    def target(self, value: pin.SE3) -> None:
        self.set_target(value)


class FrameTask(_PoseTarget):
    """A frame's pose: e = (p* - p, log3(R* R^T)) in world axes (m, rad); A = (J_lin, Jlog3(R* R^T)
    J_ang) with the frame's Jacobian J (linear over angular, world axes at its origin).

    Args:
        robot: the robot. frame: a frame of its URDF (a TCP). target: its pose in the world
            (pinocchio.SE3); default the pose at the neutral posture. position_cost,
            orientation_cost: the weights of its position and orientation rows, >= 0 (0 drops
            them); attributes that may be set. gain: in (0, 1].
    """

    position_cost = _POSITION
    orientation_cost = _ORIENTATION

    def __init__(self, robot, frame: str, target: pin.SE3 | None = None, position_cost: float = 1.0,
                 orientation_cost: float = 1.0, gain: float = 1.0, name: str | None = None):
        self.robot = check_robot(robot)
        self.frame = string("frame", frame)
        self.frames = (self.frame,)
        robot.frame_id(frame)
        self.name = f"frame_{frame}" if name is None else string("name", name)
        if target is None:
            data = robot.model.createData()
            pin.framesForwardKinematics(robot.model, data, robot.full(robot.neutral()))
            target = data.oMf[robot.frame_id(frame)]
        self.weights = np.repeat([_cost("position_cost", position_cost), _cost("orientation_cost", orientation_cost)],
                                 3)
        self.gain = gain
        self._A, self._e = np.zeros((6, robot.nv)), np.zeros(6)
        self._R_t, self._p_t = np.eye(3), np.zeros(3)
        self._E = np.zeros((3, 3))  # the rotation error R* R^T
        self.set_target(target)

    def residual(self, state) -> tuple[np.ndarray, np.ndarray]:
        """(A (6, nv), e (6,)) at this state (class docstring); the arrays are reused."""
        fs = self._frame(state, self.frame)
        rotation_error(self._R_t, fs.R, self._p_t, fs.p, self._E, self._e)
        eo, Jl = orientation_error(self._E)
        frame_rows(fs.J, eo, Jl, self._A, self._e)
        return self._A, self._e


class RelativeFrameTask(_PoseTarget):
    """A frame's pose relative to another (e.g. one TCP in the other's frame, for a two-handed
    hold): with R_r, p_r the root's and x = p - p_r, e = (p_rel* - R_r^T x, log3(R_rel* R_rel^T)) in
    the root's axes, R_rel = R_r^T R; A = (R_r^T (J_lin - J_r,lin + [x]x J_r,ang), Jlog3(.) R_r^T
    (J_ang - J_r,ang)).

    Args:
        robot, frame, root: the robot and the two frames. target: the frame's pose in the root's
            frame (pinocchio.SE3); default the one at the neutral posture. position_cost,
            orientation_cost, gain: as :class:`FrameTask`.
    """

    position_cost = _POSITION
    orientation_cost = _ORIENTATION

    def __init__(self, robot, frame: str, root: str, target: pin.SE3 | None = None, position_cost: float = 1.0,
                 orientation_cost: float = 1.0, gain: float = 1.0, name: str | None = None):
        self.robot = check_robot(robot)
        self.frame, self.root = string("frame", frame), string("root", root)
        self.frames = (self.frame, self.root)
        robot.frame_id(frame)
        robot.frame_id(root)
        self.name = f"relative_{frame}_{root}" if name is None else string("name", name)
        if target is None:
            data = robot.model.createData()
            pin.framesForwardKinematics(robot.model, data, robot.full(robot.neutral()))
            target = data.oMf[robot.frame_id(root)].actInv(data.oMf[robot.frame_id(frame)])
        self.weights = np.repeat([_cost("position_cost", position_cost), _cost("orientation_cost", orientation_cost)],
                                 3)
        self.gain = gain
        self._A, self._e = np.zeros((6, robot.nv)), np.zeros(6)
        self._R_t, self._p_t = np.eye(3), np.zeros(3)
        self.set_target(target)

    def residual(self, state) -> tuple[np.ndarray, np.ndarray]:
        """(A (6, nv), e (6,)) at this state (class docstring); the arrays are reused."""
        f, r = self._frame(state, self.frame), self._frame(state, self.root)
        x = f.p - r.p
        Rt = r.R.T
        R_rel = Rt @ f.R
        E = self._R_t @ R_rel.T
        self._e[:3] = self._p_t - Rt @ x
        self._e[3:], Jl = orientation_error(E)
        self._A[:3] = Rt @ (f.J[:3] - r.J[:3] + _skew(x) @ r.J[3:])
        self._A[3:] = Jl @ Rt @ (f.J[3:] - r.J[3:])
        return self._A, self._e


class PostureTask(KinematicTask):
    """Joint positions towards q_ref: e = q_ref (-) q (pinocchio's difference, (nv,)), A = I (exact
    for 1-DoF joints; first order for continuous joints and bases).

    Args:
        robot: the robot. q_ref (nq,): the reference; default the neutral posture.
        cost: the rows' weight, >= 0 (a small one: a posture task fills the null space); an
            attribute that may be set.
        gain: in (0, 1].
    """

    cost = _Cost(slice(None), "The weight of the rows, >= 0.")

    def __init__(self, robot, q_ref: np.ndarray | None = None, cost: float = 1e-2, gain: float = 1.0,
                 name: str = "posture"):
        self.robot = check_robot(robot)
        self.name = string("name", name)
        self.q_ref = robot.neutral() if q_ref is None else q_ref
        self.weights = np.full(robot.nv, _cost("cost", cost))
        self.gain = gain
        self._A = np.eye(robot.nv)

    @property
    def q_ref(self) -> np.ndarray:
        """The reference (nq,), finite (validated when set)."""
        return self._q_ref

    @q_ref.setter
    def q_ref(self, value: np.ndarray) -> None:
        self._q_ref = self.robot.check_configuration(value, "q_ref")

    def residual(self, state) -> tuple[np.ndarray, np.ndarray]:
        """(I (nv, nv), q_ref (-) q (nv,)) at this state."""
        return self._A, self.robot.difference(state.q, self.q_ref)


@numba.njit(cache=True, error_model="numpy")
def rotation_error(R_t, R, p_t, p, E, e):  # pragma: no cover - compiled
    """E (3, 3) = R_t R^T, the rotation from the frame's orientation R to the target's R_t (world
    axes), and e[:3] = p_t - p (m), for :class:`FrameTask`."""
    for i in range(3):
        e[i] = p_t[i] - p[i]
        for j in range(3):
            E[i, j] = R_t[i, 0] * R[j, 0] + R_t[i, 1] * R[j, 1] + R_t[i, 2] * R[j, 2]


@numba.njit(cache=True, error_model="numpy")
def frame_rows(J, eo, Jl, A, e):  # pragma: no cover - compiled
    """A (6, nv) = (J_lin, Jl J_ang) from the frame's Jacobian J (6, nv) and Jl = Jlog3(E), and
    e[3:] = eo = log3(E) (rad), for :class:`FrameTask`."""
    nv = J.shape[1]
    for i in range(3):
        e[3 + i] = eo[i]
        for k in range(nv):
            A[i, k] = J[i, k]
            A[3 + i, k] = Jl[i, 0] * J[3, k] + Jl[i, 1] * J[4, k] + Jl[i, 2] * J[5, k]

