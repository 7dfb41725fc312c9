"""The controller: one State per tick, every task read from it, the torques combined (eq. 21)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numba
import numpy as np

from wbc.checks import choice, nonnegative
from wbc.collision.repulsion import smoothstep
from wbc.control.priority import prioritised_torque, segment_arms
from wbc.model.robot import Robot
from wbc.qp import QPInfo, QPSettings, TorqueQP
from wbc.qp.constraints import Constraint
from wbc.qp.solvers import Solver
from wbc.state import State

MODES = ("sum", "qp")


@dataclass(slots=True)
class Diagnostics:
    """What one tick did (its arrays are this record's own).

    Attributes:
        t: time (s).
        mode: the mode that produced tau.
        tau: the commanded torque (nv,), N m.
        torques: (tasks, nv) each task's torque, rows in the order of task_names.
        task_names: the tasks' names.
        potentials: (tasks,) each task's potential (J).
        active_mask: (pairs,) pairs with clearance < d_start of the avoidance task.
        min_clearance: smallest clearance over all pairs (m), and min_pair its names.
        T: kinetic energy (J).
        avoidance: row indices of the avoidance tasks.
        pair_names: names of all pairs.
        qp: the QP's :class:`wbc.qp.QPInfo` when the QP was solved this tick.
        blend: weight of the current mode while a mode switch is being blended (1 otherwise).
    Derived: U_c, the total repulsion potential U_c,tot (J); V = T + sum of the potentials, the
    storage function (paper II-D); task_torques, active, active_names.
        fallback: None, or why tau is not what the mode computed.
    """

    t: float
    mode: str
    tau: np.ndarray
    torques: np.ndarray
    task_names: list[str]
    potentials: np.ndarray
    active_mask: np.ndarray
    min_clearance: float
    min_pair: tuple[str, str]
    T: float
    avoidance: list[int]
    pair_names: list[tuple[str, str]] = field(repr=False, default_factory=list)
    fallback: str | None = None
    qp: QPInfo | None = None
    blend: float = 1.0

    @property
    def U_c(self) -> float:
        """U_c,tot (J)."""
        return float(sum(self.potentials[k] for k in self.avoidance))

    @property
    def V(self) -> float:
        """The storage function V = T + U + U_c,tot (J)."""
        return self.T + float(self.potentials.sum())

    @property
    def task_torques(self) -> dict[str, np.ndarray]:
        """{task name: its torque (nv,)}."""
        return dict(zip(self.task_names, self.torques, strict=True))

    @property
    def active(self) -> np.ndarray:
        """Indices of the active pairs."""
        return np.flatnonzero(self.active_mask)

    @property
    def active_names(self) -> list[tuple[str, str]]:
        """Segment names of the active pairs."""
        return [self.pair_names[i] for i in self.active]


@numba.njit(cache=True)
def _sum_rows(rows, U, out):  # pragma: no cover - compiled
    """out = sum of the rows whose entries and potential U[k] are all finite; a row that is not is
    left out and its U set to 0. Returns True if every row was finite."""
    out[:] = 0.0
    all_ok = True
    for k in range(rows.shape[0]):
        ok = np.isfinite(U[k])
        for j in range(rows.shape[1]):
            if not np.isfinite(rows[k, j]):
                ok = False
        if ok:
            for j in range(rows.shape[1]):
                out[j] += rows[k, j]
        else:
            U[k] = 0.0
            all_ok = False
    return all_ok


class Controller:
    """Combines tasks into a joint torque.

    Args:
        robot: the robot.
        tasks: the task objects; their names must be distinct.
        mode: "sum": tau = sum of the tasks' torques (eq. 21); "qp": the torque nearest to that sum
            (metric M^-1) that keeps every pair's barrier, the torque limits and the joint limits
            (:mod:`wbc.qp`).
        backend: pair evaluation backend of the State, "analytic" or "coal".
        qp_solver: a :class:`wbc.qp.solvers.Solver`, "proxqp" or "qpsolvers:<name>"
            (:func:`wbc.qp.available_solvers`).
        qp_settings: :class:`wbc.qp.QPSettings`.
        constraints: further :class:`wbc.qp.constraints.Constraint` objects for the QP.
        blend_time: when ``mode`` changes between ticks, the torque moves from the old mode's to
            the new mode's over this time (s), with a C1 ramp.

    ``compute(q, v, t)`` returns tau (nv,) and keeps the tick's :class:`Diagnostics` in
    ``ctrl.diagnostics``; ``ctrl.state`` is the tick's :class:`wbc.state.State`.
    """

    def __init__(self, robot: Robot, tasks: Sequence, mode: str = "sum", backend: str = "analytic",
                 qp_solver: str | Solver = "proxqp", qp_settings: QPSettings | None = None,
                 blend_time: float = 0.2, constraints: Sequence[Constraint] = ()):
        self.robot = robot
        self.tasks = list(tasks)
        for k, task in enumerate(self.tasks):
            if not (callable(getattr(task, "compute", None)) and isinstance(getattr(task, "name", None), str)):
                raise ValueError(f"tasks[{k}] must be a wbc.tasks.Task (a name and compute(state, out)), got {task!r}")
        names = [t.name for t in self.tasks]
        if len(set(names)) != len(names):
            raise ValueError(f"tasks must have distinct names, got {names}")
        self.task_names = names
        self._mode = choice("mode", mode, MODES)
        self._blend_from: str | None = None
        self._blend_start: float | None = None
        self.blend_time = float(nonnegative("blend_time", blend_time))
        self._avoidance = [k for k, t in enumerate(self.tasks) if hasattr(t, "active") and hasattr(t, "d_start")]
        cutoff = max((self.tasks[k].d_start for k in self._avoidance), default=np.inf)
        self.state = State(robot, backend, jacobian_cutoff=cutoff)
        for task in self.tasks:
            for frame in getattr(task, "frames", ()):
                self.state.track(frame)
        self._names = self.state.pairs.names
        self.qp = TorqueQP(robot, 0.0 if cutoff == np.inf else cutoff, qp_solver, qp_settings, constraints)
        self._setup_priority()
        #: the avoidance task whose active pairs the diagnostics record, if any
        self._first_avoidance = self.tasks[self._avoidance[0]] if self._avoidance else None
        self._no_pairs = np.zeros(len(self._names), dtype=bool)
        self._rows_shape = (len(self.tasks), robot.nv)
        self._computes = [task.compute for task in self.tasks]
        self.diagnostics: Diagnostics | None = None

    def _setup_priority(self) -> None:
        """Roles of the tasks for master/slave prioritisation (wbc.control.priority), if the avoidance task
        names a master or slaves."""
        self._priority = None
        sca = self.tasks[self._avoidance[0]] if self._avoidance else None
        if sca is None or (getattr(sca, "master", None) is None and not getattr(sca, "slaves", ())):
            return
        masters = [sca.master] if sca.master else []
        for arm in masters:
            self.state.track(self.robot.arms[arm].tcp)
        tcp_of = {self.robot.arms[a].tcp: a for a in self.robot.arms}
        roles = []
        for k, task in enumerate(self.tasks):
            arm = tcp_of.get(getattr(task, "frame", None))
            if k == self._avoidance[0]:
                roles.append("avoidance")
            elif type(task).__name__ == "GravityCompensation":
                roles.append("gravity")
            elif arm in masters:
                roles.append("master")
            elif arm in sca.slaves:
                roles.append("slave")
            else:
                roles.append("other")
        seg_arm = segment_arms(self.robot)
        pi = self.robot.skeleton.pair_index
        pair_is_slave = np.array([seg_arm[a] in sca.slaves or seg_arm[b] in sca.slaves for a, b in pi])
        self._priority = (np.array(roles), [self.robot.arms[a].tcp for a in masters], pair_is_slave,
                          sca.d_start, sca.damping_ramp)

    @property
    def mode(self) -> str:
        """"sum" or "qp"; setting it between ticks blends the torque over blend_time."""
        return self._mode

    @mode.setter
    def mode(self, value: str) -> None:
        value = choice("mode", value, MODES)
        if value != self._mode:
            self._blend_from, self._blend_start = self._mode, None
        self._mode = value

    def compute(self, q: np.ndarray, v: np.ndarray, t: float = 0.0, tau_ext: np.ndarray | None = None) -> np.ndarray:
        """Joint torque (nv,) N m at positions q (nv,) rad, velocities v (nv,) rad/s, time t (s).

        tau_ext: the external joint torque (nv,) N m as the joint torque sensors estimate it; the
        QP mode uses it to predict the acceleration its barrier rows bound (the sum mode ignores it).
        """
        st = self.state
        rows = np.empty(self._rows_shape)  # this tick's own: the record keeps it
        U = np.empty(self._rows_shape[0])
        st.update(q, v, t)  # checks q and v
        for k, compute in enumerate(self._computes):
            U[k] = compute(st, rows[k])
        tau = np.empty(self._rows_shape[1])
        fallback = None
        if not _sum_rows(rows, U, tau):
            bad = [n for n, row in zip(self.task_names, rows, strict=True) if not np.all(np.isfinite(row))]
            fallback = f"non-finite output from {bad or 'a potential'}: dropped this tick"
            rows[~np.all(np.isfinite(rows), axis=1)] = 0.0
        if self._priority is not None:
            roles, tcps, pair_is_slave, d_start, band = self._priority
            tau = prioritised_torque(st, rows, roles, [st.frame(f).J for f in tcps], pair_is_slave, d_start, band)
        info = None
        need_qp = self._mode == "qp" or self._blend_from == "qp"
        if need_qp:
            primary = None
            if self._priority is not None and self._priority[1]:
                primary = np.vstack([st.frame(f).J for f in self._priority[1]])
            tau_qp, info = self.qp.solve(st, tau, tau_ext, primary)
            fallback = info.fallback or fallback
        blend = 1.0
        if self._blend_from is not None:
            if self._blend_start is None:
                self._blend_start = t
            blend = smoothstep((t - self._blend_start) / self.blend_time) if self.blend_time > 0 else 1.0
            if blend >= 1.0:
                self._blend_from = None
        if self._mode == "qp":
            tau = tau_qp if blend >= 1.0 else blend * tau_qp + (1.0 - blend) * tau
        elif need_qp:
            tau = blend * tau + (1.0 - blend) * tau_qp
        d = self._diagnostics(t, tau, rows, U, fallback)
        d.qp, d.blend = info, blend
        self.diagnostics = d
        return tau

    def _diagnostics(self, t: float, tau: np.ndarray, rows: np.ndarray, U: np.ndarray,
                     fallback: str | None) -> Diagnostics:
        st = self.state
        k = st.min_pair
        sca = self._first_avoidance
        active = self._no_pairs if sca is None else sca.active.copy()
        clearance, names = (st.pairs.clearance[k], self._names[k]) if k >= 0 else (np.inf, ("", ""))
        return Diagnostics(t, self._mode, tau, rows, self.task_names, U, active, clearance, names, st.T,
                           self._avoidance, self._names, fallback)
