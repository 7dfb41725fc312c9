"""The contract between a task and the controller: every hook the controller reads, declared once.

:class:`Task` lives here, in the layer that reads it, so that the controller checks its tasks
without importing the task library above it; ``wbc.tasks.Task`` is this class.
"""

from __future__ import annotations

import numpy as np

from wbc.model.robot import Robot
from wbc.state import State

__all__ = ["Task"]


class Task:
    """A control task. In "sum" mode, ``compute(state, out)`` writes the task's joint torque (nv,)
    in N m into ``out`` and returns its potential energy (J), the part of the storage function V it
    contributes (paper II-D). Tasks read the :class:`wbc.state.State` of the tick and never
    recompute kinematics. Library tasks and a user's own tasks subclass Task and are called the
    same way; a subclass overrides the hooks below that apply to it (class or instance attributes).

    Hooks the controller reads (:class:`wbc.Controller`):
        name: the task's name, distinct within a controller.
        robot: the robot the task was built for, or None (any robot); the controller refuses a
            task built for a robot of other sizes.
        frames: the URDF frames the task reads through ``state.frame``; the controller has its
            State compute them within the tick's compiled call.
        protected: kept whole when the summed torque exceeds the drives' limits (gravity,
            avoidance, limits); the other tasks' torque is scaled down first
            (:func:`wbc.control.saturation.saturate`).
        pair_d_start: None for a task that is not a pair avoidance; else (pairs,) the clearance
            (m) below which it acts on each skeleton pair (eq. 16-19). The controller forms its
            :class:`wbc.collision.config.PairConfig` from these: which pairs' collision-point
            Jacobians the State computes, and where the QP's barrier rows start.
        active: for an avoidance task, (pairs,) bool, the pairs it acted on at the last tick (the
            controller's :class:`wbc.control.diagnostics.Diagnostics` records the first
            avoidance task's); None otherwise.
        master, slaves: an avoidance task's master arm (a name of ``robot.arms``, or None) and
            slave arms (paper II-D); naming either requires the controller's priority levels.
        generators: 0 for a task that is not a contact; else the number of its force variables
            (:class:`wbc.tasks.Contact`), and the task gives, for the tick, ``A`` (generators, nv)
            the generalised force of each (written by its compute), ``weight(t)`` in [0, 1],
            ``normal_bounds(t)`` (N, the total normal force's bounds at t), ``rows``,
            ``jacobian_rows(state)`` (rows, nv) and ``drift(state)`` (rows,), the constrained
            directions the QP holds still (J qdd = -drift). Contacts need a robot with unactuated
            coordinates (``robot.na < robot.nv``): the controller chooses their forces.
    """

    name: str = "task"
    robot: Robot | None = None
    frames: tuple[str, ...] = ()
    protected: bool = False
    pair_d_start: np.ndarray | None = None
    active: np.ndarray | None = None
    master: str | None = None
    slaves: tuple[str, ...] = ()
    generators: int = 0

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
