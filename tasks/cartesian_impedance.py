"""Cartesian impedance at a frame (the TCP task of eq. 21)."""

from __future__ import annotations

from collections.abc import Callable

import numba
import numpy as np
import pinocchio as pin

from wbc.bound import bind
from wbc.checks import check_same_robot, nonnegative, pose_into, read_only, scalar, string
from wbc.control.priority import EPS
from wbc.frame_error import orientation_error
from wbc.linalg import inverse_quadratic
from wbc.model.robot import Robot, check_robot
from wbc.state import State

from .base import Task

Target = pin.SE3 | Callable[[float], pin.SE3]
_EPS6 = np.full(6, EPS)
_EPS6.flags.writeable = False


class CartesianImpedance(Task):
    """A spring-damper between a frame and its target pose, tau = J^T f_TCP (eq. 21).

    The wrench on the frame is f = -K_p (p - p_d) - D_p pdot (world axes) and the moment
    m = R (-Jlog3(R_e)^T K_r e) - D_r omega with R_e = R_d^T R and e = log3(R_e): the exact negative
    gradient of U = 1/2 (p - p_d)^T K_p (p - p_d) + 1/2 e^T K_r e, so the task is passive.

    Damping design: each of the six Cartesian axes i gets D_i = 2 zeta sqrt(K_i m_i), where
    m_i = 1 / (J M^-1 J^T)_ii is the inertia the robot shows along that axis when the others are
    free. This is critical damping of each axis for zeta = 1, always positive, and needs no matrix
    square root; it ignores the coupling between axes in the Cartesian inertia (docs/theory.md).
    D_i is capped at r m_i, r = ``State.max_damping_rate``, what the delayed loop holds.

    Args:
        robot: the robot.
        frame: the URDF frame, e.g. "left_tcp".
        target: a pin.SE3 in the world, or a callable of time t (s) returning one; None holds the
            frame's pose at robot.neutral(). ``set_target`` changes it later.
        stiffness: translational K_p (N/m), a number or 3 values (world axes); or 6 values, the
            last 3 rotational.
        rotational_stiffness: K_r (N m/rad), a number or 3 values (axes of the target frame);
            None means 0.01 m^2 times the translational stiffness.
        damping_ratio: zeta >= 0.

    Kp, Kr and damping_ratio are attributes that may be set (validated; Kp and Kr read back as
    read-only arrays, so a write into them raises at once instead of bypassing the check);
    ``set_target`` changes the target. The orientation error and its Jacobian are
    :func:`wbc.frame_error.orientation_error` (pinocchio's log3 and Jlog3), as in the velocity mode.
    A target must be finite with an orthonormal rotation; a callable's return is checked each time.
    """

    def __init__(self, robot: Robot, frame: str, target: Target | None = None, stiffness=500.0,
                 damping_ratio: float = 0.7, rotational_stiffness=None, name: str | None = None):
        self.robot = check_robot(robot)
        self.frame = frame
        self.frame_id = robot.frame_id(frame)
        self.frames = (frame,)
        self.name = f"impedance_{frame}" if name is None else string("name", name)
        k = nonnegative("stiffness", stiffness)
        if k.shape == (6,):
            if rotational_stiffness is not None:
                raise ValueError("stiffness has 6 values: rotational_stiffness must then be None")
            kp, kr = k[:3], k[3:]
        else:
            kp = nonnegative("stiffness", stiffness, 3)
            kr = 0.01 * kp if rotational_stiffness is None else rotational_stiffness
        self._gains = np.zeros(7)  # Kp (3), Kr (3), zeta: one array for the kernel
        self._Kp_view, self._Kr_view = read_only(self._gains[0:3]), read_only(self._gains[3:6])
        self.Kp = nonnegative("stiffness", kp, 3)
        self.Kr = nonnegative("rotational_stiffness", kr, 3)
        self.damping_ratio = damping_ratio
        self._Rd, self._pd, self._Re = np.eye(3), np.zeros(3), np.zeros((3, 3))
        self._RdT = self._Rd.T  # a view: set_target writes _Rd in place
        self._Rt, self._pt = np.eye(3), np.zeros(3)  # a callable target's pose at the tick
        self._key, self._args = (None, None, None), None  # (State, frame R, target p) the bound arguments hold
        self._work = np.zeros(robot.nv + 6)  # impedance_torque's scratch
        pose_into("target", pin.SE3.Identity(), self._Rt, self._pt)  # its check compiled now, not in a tick
        if target is None:
            data = robot.model.createData()
            pin.framesForwardKinematics(robot.model, data, robot.full(robot.neutral()))
            target = data.oMf[self.frame_id].copy()
        self.set_target(target)

    @property
    def Kp(self) -> np.ndarray:
        """Translational stiffness (3,) N/m, world axes (read-only: set the attribute to change it)."""
        return self._Kp_view

    @Kp.setter
    def Kp(self, value) -> None:
        self._gains[0:3] = nonnegative("Kp", value, 3)

    @property
    def Kr(self) -> np.ndarray:
        """Rotational stiffness (3,) N m/rad, target-frame axes (read-only: set the attribute to change it)."""
        return self._Kr_view

    @Kr.setter
    def Kr(self, value) -> None:
        self._gains[3:6] = nonnegative("Kr", value, 3)

    @property
    def damping_ratio(self) -> float:
        """zeta >= 0."""
        return float(self._gains[6])

    @damping_ratio.setter
    def damping_ratio(self, value: float) -> None:
        self._gains[6] = scalar("damping_ratio", value)

    def set_target(self, target: Target) -> None:
        """A new target: pin.SE3 (world) or a callable t -> pin.SE3."""
        if isinstance(target, pin.SE3):
            pose_into("target", target, self._Rd, self._pd)
            self._target_fn = None
        elif callable(target):
            self._target_fn = target
        else:
            raise ValueError(f"target must be a pinocchio.SE3 or a callable t -> SE3, got {type(target).__name__}")

    def target_at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(R_d (3, 3), p_d (3,) m) at time t, world axes: the task's own arrays (copy them to keep them)."""
        if self._target_fn is None:
            return self._Rd, self._pd
        M = self._target_fn(t)
        if not isinstance(M, pin.SE3):
            raise ValueError(f"target of {self.name!r}: the callable returned {type(M).__name__} at t = {t!r}, "
                             "not a pinocchio.SE3")
        pose_into(f"target of {self.name!r} at t = {t!r}", M, self._Rt, self._pt)
        return self._Rt, self._pt

    def jacobian(self, state: State) -> tuple[np.ndarray, np.ndarray]:
        """The frame's Jacobian (6, nv) and the projectors' regularisation EPS per row."""
        return state.frame(self.frame_id).J, _EPS6

    def compute(self, state: State, out: np.ndarray) -> float:
        """J^T (f, m) into out (N m); returns the spring potential U (J)."""
        if state.robot is not self.robot:
            check_same_robot(self, state)
        if self._target_fn is None:
            RdT, pd = self._RdT, self._pd
        else:
            Rd, pd = self.target_at(state.t)
            RdT = Rd.T
        fs = state.frame(self.frame_id)
        Re = np.dot(RdT, fs.R, out=self._Re)
        eo, Jl = orientation_error(Re)
        key = self._key  # the arrays keep their identity (a State's, a tracked frame's, the target's): bound once
        if key[0] is not state or key[1] is not fs.R or key[2] is not pd:
            self._key = (state, fs.R, pd)
            self._args = bind((fs.R, fs.p, fs.J, pd, self._gains, state.L, state.L_inv_diag, state.v,
                               state.loop_rates, self._work))
        return impedance_bound(self._args, eo, Jl, out)


@numba.njit(cache=True, error_model="numpy")
def impedance_torque(R, p, J, pd, eo, Jl, gains, L, Ld, v, rate, tau, work):  # pragma: no cover - compiled
    """tau = J^T (f, m) of :class:`CartesianImpedance` (written into tau) from the frame's pose
    (R, p), its Jacobian J (6, nv), the target position pd, the orientation error eo = log3(R_d^T R)
    and Jl = Jlog3(R_d^T R), the gains (Kp (3), Kr (3), zeta), with M = L L^T (Ld = 1 / diag(L));
    each axis's damping is at most rate[0] m_i (rate: State.loop_rates); work (nv + 6,) is scratch.
    Returns U (J)."""
    nv = v.shape[0]
    zeta = gains[6]  # Kp = gains[0:3], Kr = gains[3:6]
    w = work[:6]  # the wrench (f, m), world axes, before damping
    for i in range(3):
        w[i] = -gains[i] * (p[i] - pd[i])
    m0 = m1 = m2 = 0.0  # -Jlog3^T Kr e, in the frame's axes
    for j in range(3):
        kre = gains[3 + j] * eo[j]
        m0 -= Jl[j, 0] * kre
        m1 -= Jl[j, 1] * kre
        m2 -= Jl[j, 2] * kre
    for i in range(3):
        w[3 + i] = R[i, 0] * m0 + R[i, 1] * m1 + R[i, 2] * m2
    y = work[6:6 + nv]
    for i in range(6):
        inv_mass = inverse_quadratic(L, Ld, J[i], y)
        twist = 0.0
        for a in range(nv):
            twist += J[i, a] * v[a]
        inv_mass = max(inv_mass, 1e-12)
        w[i] -= min(2.0 * zeta * np.sqrt(gains[i] / inv_mass), rate[0] / inv_mass) * twist
    for a in range(nv):
        s = 0.0
        for i in range(6):
            s += J[i, a] * w[i]
        tau[a] = s
    U = 0.0
    for i in range(3):
        U += 0.5 * (gains[i] * (p[i] - pd[i]) ** 2 + gains[3 + i] * eo[i] * eo[i])
    return U


@numba.njit(cache=True, error_model="numpy")
def impedance_bound(b, eo, Jl, tau):  # pragma: no cover - compiled
    """:func:`impedance_torque` with the frame's pose and Jacobian, the target position, the gains,
    L, 1 / diag(L), v, the loop rates and the scratch bound in b (:func:`wbc.bound.bind`)."""
    R, p, J, pd, gains, L, Ld, v, rate, work = b.args
    return impedance_torque(R, p, J, pd, eo, Jl, gains, L, Ld, v, rate, tau, work)

