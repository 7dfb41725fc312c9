"""The velocity-mode controller: tasks in the least-squares sense, the skeleton, joint limits ->
joint velocities v (nv,) for one tick dt.

    min_v  sum_tasks |A v - gain e / dt|^2_W + damping |v|^2       (the tasks' weighted errors)

Bounds and fallbacks (docs/position_controlled.md, "Bounds and fallbacks"):

- each task's asked rates gain e / dt are scaled by one factor so that no row r asks more than
  +-K sum_j |A_rj| v_max,j (K = ``task_rate_bound``), K times what the joints' speed limits let
  it reach, however far its target (``diagnostics.clipped`` counts the rows above the bound);
- the weights are divided by W = max(1, the largest task weight), so a huge cost leaves the
  damping and the QP's slack weights in charge of their rows (unchanged for weights <= 1);
- a task whose weighted rows of A or e are not finite is dropped for the tick; normal equations
  that give no finite least-squares velocity drop the tasks (zero task velocity); a velocity that
  is still not finite becomes zero, clipped to the limits. Each is a ``diagnostics.fallback``,
  counted in ``diagnostics.fallbacks``;
- in ``mode="sum"`` the repulsion prevails over the tasks (:meth:`SkeletonRepulsion.prevail`,
  ``diagnostics.task_scale``, counted in ``diagnostics.scaled``).

- ``mode="sum"`` (with :class:`~wbc.kinematic.SkeletonRepulsion` or no avoidance): the damped
  least-squares solution plus the summed repulsive velocity, clipped to the limits' box.
- ``mode="qp"`` (with :class:`~wbc.kinematic.SkeletonDamper` or no avoidance): when the
  least-squares velocity already meets every row and bound it is the optimum and no QP is solved
  (status "unconstrained"); else, when the active set of the previous tick or of the one before
  it, or the rows and bounds the least-squares velocity violates, passes the KKT check of
  :mod:`wbc.qp.active_set` (after at most a bounded number of repairs), its exact solution
  (status "active set (previous)", "(earlier)" or "(violated)"); else ProxQP (dense, built once
  with fixed dimensions and warm-started; :class:`wbc.qp.solvers.ProxQP`). The QP is over
  x = (v, s, slacks of the user's constraints) with the damper rows G v + s >= l (s >= 0 their
  slack, weight ``slack_weight``, so that a pair already inside d_s or rows that the limits make
  infeasible still give an answer; :class:`~wbc.kinematic.constraints.DamperRows`), then the rows
  of the user's constraints (:class:`wbc.qp.constraints.Constraint` over (v, slacks), each with
  its own slacks), and the limits as box bounds. The
  solver's work is bounded (max_iter outer x max_iter_in inner iterations); a problem it does not
  solve goes to the rescue solver (DAQP; :class:`wbc.qp.solvers.RescueChain`, the same chain as
  the torque QP's, here without the rescue taking the next ticks first), then to ProxQP's last
  iterate if it stopped at its cap, and only then to the least-squares velocity (clipped), each
  recorded in the diagnostics. A solver's answer is solved again exactly on its own active set
  when that passes the KKT check.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from wbc.checks import choice, flag, integer, positive
from wbc.collision.config import PairConfig
from wbc.compiled import announcing
from wbc.kinematic.avoidance import SkeletonDamper, SkeletonRepulsion
from wbc.kinematic.constraints import DamperRows
from wbc.kinematic.kernels import accumulate, all_finite
from wbc.kinematic.limits import VelocityLimits
from wbc.kinematic.state import KinematicState
from wbc.kinematic.tasks import KinematicTask
from wbc.linalg import solve_spd
from wbc.model.robot import check_robot
from wbc.qp.constraints import Constraint, layout, user_constraints
from wbc.qp.feasibility import feasible
from wbc.qp.path import SolvePath
from wbc.qp.solvers import ProxQP, RescueChain, Solver, make_solver

MODES = ("sum", "qp")
_BIG = 1e20
#: the accepted tick dt (s)
DT_RANGE = (1e-6, 1.0)


_NO_SLACK: Mapping[str, float] = MappingProxyType({})


@dataclass
class KinematicDiagnostics:
    """One tick: status ("sum", or the QP's word), iterations, fallback (None or what was used
    instead, and why: a QP not solved, a task dropped, a non-finite velocity replaced), slacks (the
    largest slack of each QP constraint that owns one, by name, m/s or rad/s; the damper rows' is
    ``slack``), rows (pairs with a damper row or within d_start), the smallest clearance (m) with
    its pair index, clipped (task rows whose asked rate was above the bound) and task_scale
    (mode "sum": the factor on the tasks' velocity for the repulsion's priority, 1 when it did not
    act, 0 tasks dropped, -1 the robot stopped). Counted since the controller was built: fallbacks
    (ticks with a fallback) and scaled (ticks with task_scale < 1)."""

    status: str = "sum"
    iterations: int = 0
    fallback: str | None = None
    slacks: Mapping[str, float] = field(default_factory=lambda: _NO_SLACK)
    rows: int = 0
    min_clearance: float = np.inf
    min_pair: int = -1
    clipped: int = 0
    task_scale: float = 1.0
    fallbacks: int = 0
    scaled: int = 0

    @property
    def slack(self) -> float:
        """The damper rows' slack s (m/s)."""
        return self.slacks.get(DamperRows.name, 0.0)


class KinematicController:
    """Joint velocities from tasks, the skeleton and the limits (module docstring).

    Args:
        robot: the robot. tasks: :class:`~wbc.kinematic.tasks.KinematicTask` objects.
        avoidance: a :class:`~wbc.kinematic.SkeletonRepulsion` (mode "sum"), a
            :class:`~wbc.kinematic.SkeletonDamper` (mode "qp") or None.
        dt: the tick (s). mode: "sum" or "qp"; default the avoidance's ("qp" without one).
        damping: the regularisation of |v|^2, > 0. limits: a :class:`~wbc.kinematic.VelocityLimits`,
            or None for the default one (gain 0.5, the URDF's velocity limits).
        slack_weight: the cost of the damper rows' slack and of every constraint's that sets none,
            > 0 (read when the controller is built). solver: "proxqp" (default) or any
            :func:`wbc.qp.solvers.available_solvers` name or Solver; rescue: the solver (default
            DAQP) that gets a problem the first did not solve, or None. max_iter, max_iter_in,
            eps_abs: ProxQP's outer and inner iteration caps and absolute tolerance (rad/s).
        active_set: try the active-set guesses (module docstring) before the solver; False: the
            solver on every tick on which the least-squares velocity does not meet the rows.
        constraints: further :class:`wbc.qp.constraints.Constraint` objects of the QP (mode "qp"
            only), after the damper's rows: rows over x = (v, slacks) (m/s, rad/s) filled from the
            :class:`~wbc.kinematic.KinematicState`, each with its own slacks.
        task_rate_bound: K, > 0: each task row asks at most K sum_j |A_rj| v_max,j, the task's rows
            scaled alike (module docstring; default 10, above the 6.4 the velocity experiments
            ask), or None for no bound.
    """

    @announcing("the first velocity controller")
    def __init__(self, robot, tasks: Sequence[KinematicTask], avoidance=None, dt: float = 1e-3, mode: str | None = None,
                 damping: float = 1e-6, limits: VelocityLimits | None = None, slack_weight: float = 1e4,
                 solver: str | Solver = "proxqp", rescue: str | Solver | None = "daqp", max_iter: int = 20,
                 max_iter_in: int = 10, eps_abs: float = 1e-6, active_set: bool = True,
                 constraints: Sequence[Constraint] = (), task_rate_bound: float | None = 10.0):
        self.robot = check_robot(robot)
        if isinstance(tasks, KinematicTask) or not isinstance(tasks, Sequence):
            raise ValueError(f"tasks must be a list of wbc.kinematic tasks, got {tasks!r}")
        for k, t in enumerate(tasks):
            if not isinstance(t, KinematicTask):
                raise ValueError(f"tasks[{k}] must be a wbc.kinematic task (FrameTask, RelativeFrameTask, "
                                 f"PostureTask), got {t!r}")
            if t.robot is not robot:
                raise ValueError(f"tasks[{k}] ({t.name!r}) was built for another robot")
        self.tasks = list(tasks)
        if avoidance is not None and not isinstance(avoidance, SkeletonRepulsion | SkeletonDamper):
            raise ValueError(f"avoidance must be a wbc.kinematic.SkeletonRepulsion, SkeletonDamper or None, "
                             f"got {avoidance!r}")
        if avoidance is not None and avoidance.robot is not robot:
            raise ValueError("avoidance was built for another robot")
        mode = (avoidance.mode if avoidance is not None else "qp") if mode is None else mode
        self.mode = choice("mode", mode, MODES)
        if avoidance is not None and avoidance.mode != self.mode:
            wanted = "SkeletonRepulsion" if self.mode == "sum" else "SkeletonDamper"
            raise ValueError(f"mode {self.mode!r} takes a {wanted} as avoidance, got a {type(avoidance).__name__}")
        self.avoidance = avoidance
        self.dt = positive("dt", dt)
        if not DT_RANGE[0] <= self.dt <= DT_RANGE[1]:
            raise ValueError(f"dt must be in [{DT_RANGE[0]:g}, {DT_RANGE[1]:g}] s, got {dt!r}")
        self.task_rate_bound = None if task_rate_bound is None else positive("task_rate_bound", task_rate_bound)
        self.damping = positive("damping", damping)
        if limits is not None and not isinstance(limits, VelocityLimits):
            raise ValueError(f"limits must be a wbc.kinematic.VelocityLimits or None, got {limits!r}")
        self.limits = VelocityLimits(robot) if limits is None else limits
        self.slack_weight = positive("slack_weight", slack_weight)
        eps_abs = positive("eps_abs", eps_abs)
        active_set = flag("active_set", active_set)
        user = user_constraints(constraints)
        if user and self.mode != "qp":
            raise ValueError(f"constraints need mode 'qp' (the velocity QP), got mode {self.mode!r}")
        P = len(robot.skeleton.pairs)
        #: the pairs' d_start (the avoidance's) and Jacobian cut-off
        self.pair_config = PairConfig.from_distances(P, [] if avoidance is None else [avoidance.pair_d_start])
        self.state = KinematicState(robot, pairs=self.pair_config)
        for t in self.tasks:
            for f in t.frames:
                self.state.frame(f)
        nv = robot.nv
        self._H, self._g = np.zeros((nv, nv)), np.zeros(nv)
        self._H0 = self.damping * np.eye(nv)
        self._L, self._b, self._v_ls = np.zeros((nv, nv)), np.zeros(nv), np.zeros(nv)
        self.diagnostics = KinematicDiagnostics()
        self.v = np.zeros(nv)  #: the last tick's joint velocities
        self.chain: RescueChain | None = None  #: the QP's solver and rescue (mode "qp")
        self.constraints: list[Constraint] = []  #: the QP's constraints, the damper's rows first (mode "qp")
        if self.mode == "qp":
            self._damper = DamperRows(avoidance if isinstance(avoidance, SkeletonDamper) else None, self.slack_weight)
            self.constraints = [self._damper, *user]
            lay = layout(self.constraints, nv, self.slack_weight)
            n, rows = lay.n, lay.rows
            self.row_slices: dict[str, slice] = lay.row_slices  #: the rows of each constraint, by name
            self.slack_columns: dict[str, slice] = lay.slack_columns  #: each constraint's slack columns, by name
            self._Hx, self._gx = np.zeros((n, n)), np.zeros(n)
            self._Hx[range(nv, n), range(nv, n)] = lay.weights
            self._C, self._l, self._u = np.zeros((rows, n)), np.full(rows, -_BIG), np.full(rows, _BIG)
            self._lb, self._ub = np.zeros(n), np.full(n, _BIG)
            self._blocks = [(c, ctx, self._C[sl], self._l[sl], self._u[sl])
                            for c, ctx in zip(self.constraints, lay.contexts, strict=True)
                            for sl in (lay.row_slices[c.name],) if c.rows]
            self._bounded = [c for c in self.constraints if type(c).bounds is not Constraint.bounds]
            self._layout = lay
            self._no_slack = lay.no_slacks
            first = ProxQP(eps_abs, integer("max_iter", max_iter, 1), integer("max_iter_in", max_iter_in, 1)) \
                if solver == "proxqp" else make_solver(solver)
            self.chain = RescueChain(first, None if rescue is None else make_solver(rescue), ticks=0,
                                     rescued="{first}, {rescue}: {status}")
            #: the guesses, the chain and the polish of every solve (:mod:`wbc.qp.path`, as the torque QP's)
            self.path = SolvePath(self.chain, active_set, 10 * eps_abs)
            # the guesses carry the active set over by key: the damper's rows by pair, the others by row
            R = self._damper.rows
            if rows == R:
                self._keys, self._pair_keys = self._damper.keys, None
            else:
                self._keys = np.concatenate([np.full(R, -1), P + np.arange(rows - R)]).astype(np.int64)
                self._pair_keys = self._keys[:R]
            self._key_count = P + rows - R
            self.path.guess("kinematic", n, rows, self._key_count)  # compiled (or loaded) now, not in a tick
            self._start = np.zeros(n)  # (v_ls, 0): the guess from what the least squares violate

    @property
    def solver(self) -> Solver | None:
        """The QP's solver (mode "qp"; settable), or None."""
        return None if self.chain is None else self.chain.solver

    @solver.setter
    def solver(self, value: str | Solver) -> None:
        self._qp_chain("solver").solver = make_solver(value)

    @property
    def rescue(self) -> Solver | None:
        """The QP's rescue solver (mode "qp"; settable), or None."""
        return None if self.chain is None else self.chain.rescue

    @rescue.setter
    def rescue(self, value: str | Solver | None) -> None:
        self._qp_chain("rescue").rescue = None if value is None else make_solver(value)

    def _qp_chain(self, name: str) -> RescueChain:
        if self.chain is None:
            raise ValueError(f"{name} is the velocity QP's: mode 'qp' only, the controller's mode is {self.mode!r}")
        return self.chain

    def compute(self, q: np.ndarray) -> np.ndarray:
        """Joint velocities v (nv,) (rad/s, m/s) at the configuration q (nq,) for one tick."""
        st, d = self.state, self.diagnostics
        st.update(q)
        dt = self.dt
        H, g = self._H, self._g
        d.fallback, d.slacks, d.iterations, d.task_scale = None, _NO_SLACK, 0, 1.0
        if not self._normal_equations(st, 1.0):  # a weight above 1: normalised by the largest
            self._normal_equations(st, 1.0 / max(float(t.weights.max(initial=0.0)) for t in self.tasks))
        lb, ub = self.limits.bounds(st.q, dt)
        np.negative(g, out=self._b)
        v_ls = self._v_ls
        if not solve_spd(H, self._b, self._L, v_ls) or not all_finite(v_ls):
            H[:] = self._H0  # damping > 0 keeps H positive definite: only overflowing tasks get here
            g[:] = 0.0
            v_ls[:] = 0.0
            self._fall_back("tasks' normal equations not solvable (not finite): the tasks dropped this tick")
        if self.mode == "sum":
            d.status = "sum"
            if self.avoidance is None:
                d.rows, v = 0, np.clip(v_ls, lb, ub)
            else:
                v_rep = self.avoidance.velocity(st)
                d.rows = int(self.avoidance.active.sum())
                v = np.clip(v_ls + v_rep, lb, ub)
                d.task_scale = self.avoidance.prevail(st, v, v_ls, v_rep, lb, ub, dt)
                d.scaled += d.task_scale < 1.0
        else:
            v = self._solve(st, H, g, lb, ub, v_ls)
        if not all_finite(v):
            v = np.clip(np.zeros(self.robot.nv), lb, ub)
            self._fall_back("velocity not finite: zero velocity, clipped to the limits")
        d.fallbacks += d.fallback is not None
        d.min_pair = st.min_pair
        d.min_clearance = float(st.pairs.clearance[st.min_pair]) if st.min_pair >= 0 else np.inf
        self.v[:] = v
        return v.copy()

    def _normal_equations(self, st, inv_weight: float) -> bool:
        """H, g of the tasks at this state, their weights times inv_weight (module docstring);
        False (H, g incomplete) if a weight times inv_weight is above 1."""
        d, dt, H, g = self.diagnostics, self.dt, self._H, self._g
        H[:] = self._H0
        g[:] = 0.0
        d.clipped, dropped = 0, []
        v_max, bound = self.limits.v_max, 0.0 if self.task_rate_bound is None else self.task_rate_bound
        for t in self.tasks:
            A, e = t.residual(st)
            clipped = accumulate(H, g, A, e, t.weights, t.gain / dt, inv_weight, v_max, bound)
            if clipped == -2:
                return False
            if clipped == -1:
                dropped.append(t.name)
            else:
                d.clipped += clipped
        for name in dropped:
            self._fall_back(f"task {name!r}: residual not finite, dropped this tick")
        return True

    def _fall_back(self, why: str) -> None:
        """Record a fallback of this tick (several are joined by "; ")."""
        d = self.diagnostics
        d.fallback = why if d.fallback is None else f"{d.fallback}; {why}"

    def _solve(self, st, H, g, lb, ub, v_ls) -> np.ndarray:
        nv, d = self.robot.nv, self.diagnostics
        self._Hx[:nv, :nv] = H
        self._gx[:nv] = g
        for c, ctx, G, l, u in self._blocks:
            c.fill(st, ctx, G, l, u)
        d.rows = self._damper.filled
        self._lb[:nv], self._ub[:nv] = lb, ub
        for c in self._bounded:
            c.bounds(st, self._lb, self._ub)
        lb, ub = self._lb[:nv], self._ub[:nv]
        d.slacks = self._no_slack
        # nothing binds: the least-squares velocity is the optimum
        if feasible(v_ls, v_ls, self._C, self._l, self._u, lb, ub):
            d.status, d.iterations = "unconstrained", 0
            self.path.forget()
            return v_ls.copy()
        if self._pair_keys is not None:
            self._pair_keys[:] = self._damper.keys
        self._start[:nv] = v_ls
        r = self.path.solve("kinematic", self._Hx, self._gx, self._C, self._l, self._u, self._lb, self._ub,
                            self._keys, self._key_count, self._start)
        d.status, d.iterations = r.status, r.iterations
        x = r.x
        if x is None and r.iterate is not None:
            x = r.iterate
            self._fall_back(f"QP stopped at its iteration cap ({r.status}): its last iterate, clipped")
        if x is None:
            self._fall_back(f"QP not solved ({d.status}): the least-squares velocity, clipped to the limits")
            return np.clip(v_ls, lb, ub)
        d.slacks = self._layout.slacks(x)
        return np.clip(x[:nv], lb, ub)

    def step(self, q: np.ndarray) -> np.ndarray:
        """The next configuration: q integrated with :meth:`compute`'s v over dt (pinocchio's integrate)."""
        v = self.compute(q)
        return self.robot.integrate(self.state.q, v * self.dt)
