"""Joint-space PD towards a posture."""

from __future__ import annotations

from collections.abc import Sequence

import numba
import numpy as np

from wbc.checks import nonnegative
from wbc.robot import Robot
from wbc.state import State

from .base import Task


class JointPosture(Task):
    """tau_i = K_i (q_ref,i - q_i) - D_i v_i on the chosen joints, zero on the others.

    Args:
        robot: the robot.
        q_ref: reference posture, (nv,) (rad); None means robot.neutral().
        stiffness: K (N m/rad), a number or one per chosen joint.
        damping: D (N m s/rad), a number or one per chosen joint; None means critical damping
            with respect to the mass matrix diagonal at each tick, D_i = 2 sqrt(K_i M_ii).
        joints: joint names or indices to act on; None means all.
    Potential: 1/2 sum K_i (q_i - q_ref,i)^2.

    q_ref and damping may be set; q_ref, stiffness and damping may be changed in place, so a
    controller that computes this task in its compiled tick (:mod:`wbc.tasks.fused`) always sees
    the values the task holds.
    """

    def __init__(self, robot: Robot, q_ref: np.ndarray | None = None, stiffness=10.0, damping=None,
                 joints: Sequence[str | int] | None = None, name: str = "posture"):
        self.robot = robot
        self.name = name
        if joints is None:
            idx = np.arange(robot.nv)
        else:
            if isinstance(joints, str):
                joints = [joints]
            bad = [j for j in joints if not isinstance(j, str | int | np.integer) or isinstance(j, bool)]
            if bad:
                raise ValueError(f"joints must be joint names or integer indices, got {bad!r}")
            idx = np.array([robot.joint_index(j) if isinstance(j, str) else int(j) for j in joints], dtype=int)
            if idx.size == 0 or np.any(idx < 0) or np.any(idx >= robot.nv) or len(set(idx)) != idx.size:
                raise ValueError(f"joints must be distinct joint names or indices in [0, {robot.nv}), got {joints!r}")
        self.joints = idx.astype(np.int64)
        self._q_ref = robot.neutral() if q_ref is None else robot.check_configuration(q_ref, "q_ref").copy()
        self._K = nonnegative("stiffness", stiffness, idx.size).copy()
        self._D = np.zeros(idx.size)
        self._critical = np.ones(1, dtype=np.bool_)
        self.damping = damping

    @property
    def q_ref(self) -> np.ndarray:
        """The reference posture (nv,) rad."""
        return self._q_ref

    @q_ref.setter
    def q_ref(self, value: np.ndarray) -> None:
        self._q_ref[:] = self.robot.check_configuration(value, "q_ref")

    @property
    def stiffness(self) -> np.ndarray:
        """K (N m/rad), one per chosen joint."""
        return self._K

    @property
    def damping(self) -> np.ndarray | None:
        """D (N m s/rad), one per chosen joint, or None for critical damping."""
        return None if self._critical[0] else self._D

    @damping.setter
    def damping(self, value) -> None:
        if value is not None:
            self._D[:] = nonnegative("damping", value, self.joints.size)
        self._critical[0] = value is None

    def compute(self, state: State, out: np.ndarray) -> float:
        """K (q_ref - q) - D v into out (N m); returns 1/2 e^T K e (J)."""
        return posture_torque(state.q, state.v, self._q_ref, self.joints, self._K, self._D, self._critical[0], state.M,
                              out)


@numba.njit(cache=True)
def posture_torque(q, v, q_ref, joints, K, D, critical, M, out):  # pragma: no cover - compiled
    """out = K (q_ref - q) - D v on the joints (D_i = 2 sqrt(K_i M_ii) if critical); returns U."""
    out[:] = 0.0
    U = 0.0
    for n in range(joints.shape[0]):
        i = joints[n]
        e = q[i] - q_ref[i]
        d = 2.0 * np.sqrt(K[n] * M[i, i]) if critical else D[n]
        out[i] = -K[n] * e - d * v[i]
        U += 0.5 * K[n] * e * e
    return U
