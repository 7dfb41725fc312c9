"""Joint-space PD towards a posture."""

from __future__ import annotations

from collections.abc import Sequence

import numba
import numpy as np

from wbc.bound import bind
from wbc.checks import check_same_robot, nonnegative, read_only, string
from wbc.control.priority import EPS
from wbc.model.robot import Robot, check_robot
from wbc.state import State

from .base import Task


class JointPosture(Task):
    """tau_i = -K_i e_i - D_i v_i on the chosen velocity coordinates, zero on the others, with
    e = q (-) q_ref (pinocchio's difference: q - q_ref for revolute and prismatic joints).

    Args:
        robot: the robot.
        q_ref: reference posture, (nq,) in pinocchio's convention; None means robot.neutral().
        stiffness: K (N m/rad), a number or one per chosen joint.
        damping: D (N m s/rad), a number or one per chosen joint; None means critical damping
            with respect to the mass matrix diagonal at each tick, D_i = 2 sqrt(K_i M_ii). Either is
            capped at r / (M^-1)_ii, r = ``State.max_damping_rate``, what the delayed loop holds.
        joints: joint names (all velocity coordinates of each) or indices into v to act on;
            None means all.
    Potential: 1/2 sum K_i e_i^2.

    q_ref, stiffness and damping are attributes that may be set (validated); they read back as
    read-only arrays, so a write into them raises at once instead of bypassing the check.
    """

    def __init__(self, robot: Robot, q_ref: np.ndarray | None = None, stiffness=10.0, damping=None,
                 joints: Sequence[str | int] | None = None, name: str = "posture"):
        self.robot = check_robot(robot)
        self.name = string("name", name)
        if joints is None:
            idx = np.arange(robot.nv)
        else:
            if isinstance(joints, str | int | np.integer):
                joints = [joints]
            if not isinstance(joints, Sequence | np.ndarray):
                raise ValueError(f"joints must be a list of joint names or integer indices, got {joints!r}")
            bad = [j for j in joints if not isinstance(j, str | int | np.integer) or isinstance(j, bool)]
            if bad:
                raise ValueError(f"joints must be joint names or integer indices, got {bad!r}")
            idx = np.array([i for j in joints for i in (robot.joint_dofs(j) if isinstance(j, str) else [int(j)])],
                           dtype=int)
            if idx.size == 0 or np.any(idx < 0) or np.any(idx >= robot.nv) or len(set(idx)) != idx.size:
                raise ValueError(f"joints must be distinct joint names or indices in [0, {robot.nv}), got {joints!r}")
        self.joints = idx.astype(np.int64)
        self._q_ref = robot.neutral() if q_ref is None else robot.check_configuration(q_ref, "q_ref").copy()
        self._q_ref_view = read_only(self._q_ref)
        self.stiffness = stiffness
        self.damping = damping
        self._zero = np.zeros(robot.nv)
        self._rows = np.eye(robot.nv)[self.joints]
        self._eps = np.full(self.joints.size, EPS)

    @property
    def q_ref(self) -> np.ndarray:
        """The reference posture (nq,) (read-only: set the attribute to change it)."""
        return self._q_ref_view

    @q_ref.setter
    def q_ref(self, value: np.ndarray) -> None:
        self._q_ref[:] = self.robot.check_configuration(value, "q_ref")

    @property
    def stiffness(self) -> np.ndarray:
        """K (N m/rad), one per chosen coordinate (read-only: set the attribute to change it)."""
        return self._K_view

    @stiffness.setter
    def stiffness(self, value) -> None:
        self._K = nonnegative("stiffness", value, self.joints.size).copy()
        self._K_view = read_only(self._K)
        self._bound = None

    @property
    def damping(self) -> np.ndarray | None:
        """D (N m s/rad), one per chosen coordinate, or None for critical damping (read-only: set
        the attribute to change it)."""
        return None if self._critical else self._D_view

    @damping.setter
    def damping(self, value) -> None:
        n = self.joints.size
        D = np.zeros(n) if value is None else nonnegative("damping", value, n).copy()
        self._critical, self._D = value is None, D
        self._D_view = read_only(D)
        self._bound = None

    def jacobian(self, state: State) -> tuple[np.ndarray, np.ndarray]:
        """The selection rows of the chosen coordinates (joints, nv) and EPS per row."""
        return self._rows, self._eps

    def compute(self, state: State, out: np.ndarray) -> float:
        """-K e - D v into out (N m), e = q (-) q_ref; returns 1/2 e^T K e (J)."""
        if state.robot is not self.robot:
            check_same_robot(self, state)
        minv_diag = state.Minv_diag  # this tick's
        if self._bound is not state:  # a State's arrays keep their identity: bind them once (and again when K or
            self._bound = state  # D is set: their arrays are replaced)
            self._args = bind((state.v, self.joints, self._K, self._D, state.M, minv_diag, state.loop_rates))
        if self.robot.euclidean:  # q (-) q_ref = q - q_ref, formed in the kernel
            return posture_bound(self._args, state.q, self._q_ref, self._critical, out)
        return posture_bound(self._args, self.robot.difference(self._q_ref, state.q), self._zero, self._critical, out)


@numba.njit(cache=True, error_model="numpy")
def posture_torque(q, q_ref, v, joints, K, D, critical, M, minv_diag, rate, out):  # pragma: no cover - compiled
    """out = -K e - D v on the joints with e = q - q_ref (nv,) (D_i = 2 sqrt(K_i M_ii) if critical),
    D_i capped at rate[0] / (M^-1)_ii (minv_diag = diag(M^-1); rate: State.loop_rates); returns U."""
    out[:] = 0.0
    U = 0.0
    for n in range(joints.shape[0]):
        i = joints[n]
        ei = q[i] - q_ref[i]
        d = 2.0 * np.sqrt(K[n] * M[i, i]) if critical else D[n]
        if rate[0] < np.inf:
            d = min(d, rate[0] / max(minv_diag[i], 1e-12))
        out[i] = -K[n] * ei - d * v[i]
        U += 0.5 * K[n] * ei * ei
    return U


@numba.njit(cache=True, error_model="numpy")
def posture_bound(b, q, q_ref, critical, out):  # pragma: no cover - compiled
    """:func:`posture_torque` with v, joints, K, D, M, diag(M^-1) and the loop rates bound in b
    (:func:`wbc.bound.bind`)."""
    v, joints, K, D, M, minv_diag, rate = b.args
    return posture_torque(q, q_ref, v, joints, K, D, critical, M, minv_diag, rate, out)

