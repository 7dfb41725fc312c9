"""Priority levels of a controller (paper sec. II-D) with dynamically consistent null spaces.

A controller may order its tasks in levels, highest first. In summation mode the torque is

    tau = sum_k N_k^T tau_k,

with tau_k the sum of the torques of the tasks of level k and N_k^T = I - J^T (J M^-1 J^T + R)^-1
J M^-1 the (damped) dynamically consistent null-space projector of the stacked task Jacobians J
of all levels above k (N_1 = I), so that nothing below a level accelerates that level's task
space. A task gives its rows through ``jacobian(state) -> (J (m, nv), R (m,))`` or None (no task
space, e.g. gravity compensation or a posture at the lowest level); R is the damping of each row
(1/kg): EPS for an ordinary task, larger for rows that are entering (the skeleton's pairs fade in
with their activation, so the torque stays continuous).

The paper's master/slave case is three levels: ``[[gravity, master TCP], [avoidance], [slave TCP,
posture]]``: the master arm's goal is primary, the avoidance acts in its null space, the slave's goal
in the avoidance's null space. With a human arm as the master (pHRI) both robot arms are slaves:
``[[gravity], [avoidance], [TCP tasks, posture]]``. In QP mode every level with a task space
above the lowest, except the avoidance's (its pairs are the QP's barrier rows, above every level),
is a strict priority level of the QP (:func:`qp_levels`, :meth:`wbc.qp.TorqueQP.solve`): any number
of them, each optimal subject to the rows and to the levels above it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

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
    S = robot.coupling
    model = robot.model
    for k, j in enumerate(robot.skeleton.joint):
        cols = slice(model.idx_vs[int(j)], model.idx_vs[int(j)] + model.nvs[int(j)])  # empty for the universe
        for name, arm in robot.arms.items():
            if np.any(S[cols][:, list(arm.joints)] != 0):
                out[k] = name
    return out


def resolve_levels(tasks: Sequence, levels: Sequence[Sequence]) -> list[list[int]]:
    """The levels as lists of task indices; each level lists tasks (objects or names), every task
    in exactly one level."""
    names = [t.name for t in tasks]
    try:
        levels = list(levels)
    except TypeError:
        raise ValueError(f"levels must be a list of levels (lists of tasks or task names), got {levels!r}") from None
    out, seen = [], set()
    for n, level in enumerate(levels):
        if isinstance(level, str) or not isinstance(level, Sequence) or not level:
            raise ValueError(f"levels[{n}] must be a non-empty list of tasks or task names, got {level!r}")
        idx = []
        for item in level:
            k = next((i for i, t in enumerate(tasks) if t is item), None) if not isinstance(item, str) else \
                (names.index(item) if item in names else None)
            if k is None:
                raise ValueError(f"levels[{n}]: {item!r} is not one of the controller's tasks {names}")
            if k in seen:
                raise ValueError(f"levels: task {names[k]!r} is in more than one level")
            seen.add(k)
            idx.append(k)
        out.append(idx)
    missing = [names[k] for k in range(len(tasks)) if k not in seen]
    if missing:
        raise ValueError(f"levels: every task must be in a level; missing {missing}")
    return out


def prioritised(state, torques: np.ndarray, levels: list[list[int]],
                tasks: Sequence) -> tuple[np.ndarray, list[tuple[np.ndarray | None, np.ndarray]]]:
    """tau = sum_k N_k^T tau_k over the levels (module docstring), and per level its stacked task
    Jacobian J_k (m_k, nv) (None: no task space) and the torque of the levels down to it,
    sum_{j <= k} N_j^T tau_j (nv,), which depends on no level below k.

    Args:
        state: the tick's State.
        torques: (tasks, nv) each task's torque this tick.
        levels: task indices per level, highest first (:func:`resolve_levels`).
        tasks: the tasks (for their ``jacobian(state)``).
    """
    Minv = state.Minv
    tau = np.zeros(Minv.shape[0])
    Js: list[np.ndarray] = []
    Rs: list[np.ndarray] = []
    per_level = []
    for level in levels:
        tau_k = torques[level].sum(axis=0)
        tau = tau + (projector(np.vstack(Js), Minv, np.concatenate(Rs)) @ tau_k if Js else tau_k)
        own = []
        for k in level:
            rows = tasks[k].jacobian(state)
            if rows is not None and rows[0].shape[0]:
                own.append(rows[0])
                Rs.append(rows[1])
        Js += own
        per_level.append((np.vstack(own) if own else None, tau))
    return tau, per_level


def prioritised_torque(state, torques: np.ndarray, levels: list[list[int]], tasks: Sequence) -> np.ndarray:
    """tau = sum_k N_k^T tau_k over the levels (:func:`prioritised`)."""
    return prioritised(state, torques, levels, tasks)[0]


def qp_levels(per_level: list[tuple[np.ndarray | None, np.ndarray]], levels: list[list[int]],
              avoidance: Sequence[int]) -> list[tuple[np.ndarray, np.ndarray]]:
    """The strict priority levels of the torque QP, highest first, each (J_k, tau0_k) from
    :func:`prioritised`: every level above the lowest that has a task space and holds none of the
    ``avoidance`` tasks (whose pairs are the QP's rows); the lowest level is the QP's own cost."""
    return [(J, tau) for (J, tau), level in zip(per_level[:-1], levels[:-1], strict=True)
            if J is not None and not any(k in avoidance for k in level)]
