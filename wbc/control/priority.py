"""Master/slave prioritisation of the arms (paper sec. II-D) with dynamically consistent null spaces.

The "master" arm has its goal (its TCP task) as the primary task and the collision avoidance in
its null space; a "slave" arm must keep the avoidance as its main task and follows its own goal in
the avoidance's null space; with a human arm as the master, both robot arms are slaves (pHRI).
In summation mode the torque is

    tau = g + tau_master + N_1^T tau_c + N_12^T (tau_slaves + tau_others),

with tau_master the master TCP tasks' torques, tau_c the avoidance torque, tau_slaves the slave TCP
tasks' torques and tau_others the remaining tasks (posture, ...). N_1^T = I - J_1^T Lambda_1 J_1 M^-1
is the dynamically consistent null-space projector of the stacked master TCP Jacobians J_1,
Lambda_1 = (J_1 M^-1 J_1^T)^-1, so nothing below level 1 accelerates the master TCP. N_12 is the
projector of [J_1; W G], G the rows n^T (J_a - J_b) of the pairs within d_start that involve a
slave segment and W their activations: the rows enter as the damped projector
N^T = I - J^T (J M^-1 J^T + R)^-1 J M^-1 with R = diag(r_p), r_p = eps + mu (1 - w_p), so a pair
that enters d_start joins the avoidance task gradually and the torque stays continuous.
"""

from __future__ import annotations

import numpy as np

from wbc.collision.repulsion import smoothstep

#: regularisation of the projectors (m/s^2 per N, i.e. 1/kg)
EPS = 1e-6
#: damping of a pair row that is just entering d_start
MU = 10.0


def projector(J: np.ndarray, Minv: np.ndarray, R: np.ndarray | None = None) -> np.ndarray:
    """N^T = I - J^T (J M^-1 J^T + R)^-1 J M^-1, the (damped) dynamically consistent null-space
    projector of J (m, nv) acting on torques; R (m,) the damping per row (default EPS)."""
    nv = Minv.shape[0]
    if J.shape[0] == 0:
        return np.eye(nv)
    JM = J @ Minv
    A = JM @ J.T
    A[np.diag_indices_from(A)] += EPS if R is None else R
    return np.eye(nv) - J.T @ np.linalg.solve(A, JM)


def segment_arms(robot) -> np.ndarray:
    """(segments,) the arm each skeleton segment belongs to ("" for none, e.g. the torso)."""
    out = np.full(len(robot.skeleton.segments), "", dtype=object)
    for k, j in enumerate(robot.skeleton.joint):
        vidx = robot.model.joints[int(j)].idx_v
        for name, arm in robot.arms.items():
            if any(robot.coupling[vidx, a] != 0 for a in arm.joints):
                out[k] = name
    return out


def prioritised_torque(state, torques: np.ndarray, roles: np.ndarray, master_jacobians: list[np.ndarray],
                       pair_is_slave: np.ndarray, d_start: float, band: float) -> np.ndarray:
    """The summation-mode torque with priorities (module docstring).

    Args:
        state: the tick's State.
        torques: (tasks, nv) each task's torque this tick.
        roles: (tasks,) per task "gravity", "master", "avoidance", "slave" or "other".
        master_jacobians: the master TCP Jacobians (6, nv) each.
        pair_is_slave: (pairs,) the pair involves a segment of a slave arm.
        d_start, band: activation of a pair row: w = smoothstep((d_start - c) / band).
    """
    Minv = state.Minv

    def pick(role: str) -> np.ndarray:
        return torques[roles == role].sum(axis=0)

    J1 = np.vstack(master_jacobians) if master_jacobians else np.zeros((0, Minv.shape[0]))
    N1T = projector(J1, Minv)
    pairs = state.pairs
    sel = np.flatnonzero(pair_is_slave & (pairs.clearance < d_start))
    w = np.array([smoothstep((d_start - c) / band) for c in pairs.clearance[sel]])
    G = pairs.grad[sel]
    J12 = np.vstack([J1, G])
    R = np.concatenate([np.full(J1.shape[0], EPS), EPS + MU * (1.0 - w)])
    N12T = projector(J12, Minv, R)
    return pick("gravity") + pick("master") + N1T @ pick("avoidance") + N12T @ (pick("slave") + pick("other"))
