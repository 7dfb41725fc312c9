"""The interface every task implements."""

from __future__ import annotations

import numpy as np

from wbc.state import State


class Task:
    """A control task. In "sum" mode, ``compute(state, out)`` writes the task's joint torque (nv,)
    in N m into ``out`` and returns its potential energy (J), the part of the storage function V it
    contributes (paper II-D). Tasks read the :class:`wbc.state.State` of the tick and never
    recompute kinematics. ``frames``: the URDF frames the task reads through ``state.frame``; a
    controller has its State compute them within the tick's compiled call. Library tasks and a
    user's own tasks are called the same way."""

    name: str = "task"
    frames: tuple[str, ...] = ()
    #: kept whole when the summed torque exceeds the drives' limits (gravity, avoidance, limits);
    #: the other tasks' torque is scaled down first (:func:`wbc.control.saturation.saturate`)
    protected: bool = False

    def compute(self, state: State, out: np.ndarray) -> float:
        """Write the task's torque (nv,) N m at this state into out; return its potential (J)."""
        raise NotImplementedError

    def jacobian(self, state: State) -> tuple[np.ndarray, np.ndarray] | None:
        """The task's rows for priority levels (:mod:`wbc.control.priority`): its Jacobian J
        (m, nv) and the damping R (m,) of each row (1/kg), or None when the task has no task space
        that lower levels must leave alone."""
        return None

    def torque(self, state: State) -> np.ndarray:
        """The task's torque (nv,) at the state, as a new array (convenience for scripts and tests)."""
        out = np.zeros(state.robot.nv)
        self.compute(state, out)
        return out
