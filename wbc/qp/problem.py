"""The torque QP of mode "qp" (docs/theory.md, "QP mode").

Decision variables x = (tau, s, sigma, ...): the joint torque tau (nv,), then the slack columns of
the constraints in order (:class:`wbc.qp.constraints.Constraint`, each owning its own): one slack
s >= 0 shared by the barrier rows of the skeleton pairs, one slack sigma >= 0 shared by the
joint-limit rows, then those of the user's constraints. The cost keeps the torque nearest to the
summation mode's torque tau0 = sum of the tasks' torques in the metric M^-1,

    1/2 (tau - tau0)^T M^-1 (tau - tau0) + w_s/2 (s^2 + sigma^2 + ...),

so that with no constraint binding the QP returns tau0, the summation mode's behaviour. Rows come from
:class:`wbc.qp.constraints.Constraint` objects: the barrier of every pair within d_start
(:class:`~wbc.qp.constraints.PairBarriers`, relaxed by s), acceleration bounds from the position
and velocity limits of every joint that has them (:class:`~wbc.qp.constraints.JointLimits`,
relaxed by sigma), the torque limits as hard box bounds (:class:`~wbc.qp.constraints.TorqueBounds`),
and any constraint of the user's (with a slack of its own, or none for hard rows). The
slacks make every problem feasible whatever the torque limits. The penalty is soft: a binding row
leaves a slack of order (violation it would need) / w_s, about 1e-3 m/s^2 with w_s = 1e4
(``QPSettings.slack_weight``, or the constraint's own ``slack_weight``); a slack above
``QPSettings.relaxed_above`` means the row was given up, and is reported as ``relaxed``.

On a robot with unactuated coordinates (a floating base) the contact forces are variables too
(:mod:`wbc.qp.constraints.contacts`) and the solver gets the same QP in least-distance
coordinates, whose Hessian is the identity (:func:`wbc.qp.assembly.least_distance`, ``problem``);
``x`` is always in the variables above.

The problem has fixed dimensions (inactive rows have l = -inf), so a :class:`wbc.qp.solvers.Solver`
(ProxQP by default, or any qpsolvers backend) keeps it and warm-starts, with a rescue solver
(:class:`wbc.qp.solvers.RescueChain`). When tau0 itself meets
every row and bound it is the QP's solution (the unconstrained minimiser of the strictly convex
cost is feasible, so the KKT conditions hold with zero multipliers) and the solver is not called;
the diagnostics report status "unconstrained". The solvers' work is bounded by iteration caps;
the QP's wall time is measured and a tick over ``QPSettings.budget`` is reported.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numba
import numpy as np

from wbc.bound import bind
from wbc.checks import flag, integer, positive, scalar
from wbc.collision.config import PairConfig
from wbc.model.robot import Robot
from wbc.qp.assembly import arguments, assemble, form, form_least, from_least
from wbc.qp.constraints import Constraint, JointLimits, PairBarriers, TorqueBounds, layout, user_constraints
from wbc.qp.constraints.contacts import ContactDynamics
from wbc.qp.feasibility import feasible
from wbc.qp.path import SolvePath
from wbc.qp.solvers import RescueChain, Solver, available_solvers, make_solver
from wbc.qp.solvers.rescue import attempt
from wbc.state import State

__all__ = ["QPInfo", "QPSettings", "TorqueQP", "available_solvers"]


@dataclass
class QPSettings:
    """Parameters of the library's constraints and of the problem.

    k1 (1/s), k2 (1/s^2): barrier gains, cddot + k1 cdot + k2 (c - margin) >= 0;
    margin (m): the clearance the barrier keeps (a pair that rests closer than twice it at the
    neutral posture keeps half its neutral clearance); band (m), a_relax (m/s^2): the barrier is relaxed by
    (1 - smoothstep((d_start - c)/band)) a_relax so it switches on continuously, band at most a
    third of each pair's d_start (:class:`~wbc.qp.constraints.PairBarriers`); slack_weight: w_s > 0;
    relaxed_above: slack (m/s^2, rad/s^2) above which a row counts as given up; kq1, kq2, T_v: joint-limit barrier gains
    (1/s, 1/s^2) and velocity-limit horizon (s); q_band (rad), a_relax_q (rad/s^2): the joint rows'
    smooth switch-on; joint_rows: None (every joint with a limit has its rows) or K, how many
    joints get them, the nearest their limits (:class:`~wbc.qp.constraints.JointLimits`); pair_rows:
    None (one row per skeleton pair) or K, the most rows the pairs get, filled each tick by the K
    closest pairs within their d_start (for skeletons with many pairs, e.g. with external capsules:
    the QP's size then follows the active pairs, not all pairs); budget
    (s): the wall time one tick's QP may take
    before the diagnostics flag it; active_set: try the active-set guesses of :mod:`wbc.qp.path`
    (the two previous solves' active sets, the rows tau0 violates; exact, KKT-checked) before the
    solver, and solve the solver's answer again exactly on its active set (True), or ask the solver
    on every constrained tick (False).

    Every field is validated when set (at construction or later), with a ValueError naming
    ``QPSettings.<field>``: k1, k2, band, slack_weight, kq1, kq2, T_v, q_band, a_relax_q and budget
    are finite numbers > 0; margin, a_relax and relaxed_above finite numbers >= 0; joint_rows and
    pair_rows None or an integer >= 0; active_set a bool. A controller reads its settings when it
    is built.
    """

    k1: float = 12.0
    k2: float = 36.0
    margin: float = 0.02
    band: float = 0.10
    a_relax: float = 20.0
    slack_weight: float = 1e4
    relaxed_above: float = 0.05
    joint_rows: int | None = None
    pair_rows: int | None = None
    kq1: float = 20.0
    kq2: float = 100.0
    T_v: float = 0.01
    q_band: float = 0.3
    a_relax_q: float = 1000.0
    budget: float = 1e-3
    active_set: bool = True

    def __setattr__(self, name: str, value) -> None:
        """Every field is checked when set, at construction and after it: a ValueError names
        ``QPSettings.<field>`` (positive fields must be finite numbers > 0, the others finite and
        >= 0, joint_rows None or an integer >= 0; bools and strings are not numbers)."""
        rule = _SETTINGS_RULES.get(name)
        if rule is None:
            raise ValueError(f"QPSettings has no field {name!r}; the fields are {list(_SETTINGS_RULES)}")
        object.__setattr__(self, name, rule(f"QPSettings.{name}", value))


def _joint_rows(name: str, value) -> int | None:
    return None if value is None else integer(f"{name} (None or an integer >= 0)", value, 0)


#: how each QPSettings field is checked
_SETTINGS_RULES = {"k1": positive, "k2": positive, "margin": scalar, "band": positive, "a_relax": scalar,
                   "slack_weight": positive, "relaxed_above": scalar, "joint_rows": _joint_rows,
                   "pair_rows": _joint_rows, "kq1": positive, "kq2": positive, "T_v": positive, "q_band": positive,
                   "a_relax_q": positive, "budget": positive, "active_set": flag}


@dataclass
class QPInfo:
    """Outcome of one solve: status (the solver's word, or "unconstrained" when tau0 met every row),
    iterations, slacks (the largest slack of each constraint that owns one, by name: m/s^2 or
    rad/s^2), relaxed (a slack above QPSettings.relaxed_above: a row was given up for the torque
    limits), the binding pair rows, the joints with a limit row, fallback (None or why tau0 was
    used), the QP's wall time (s) and whether it exceeded the budget."""

    status: str
    iterations: int
    slacks: Mapping[str, float]
    relaxed: bool
    binding: np.ndarray
    limit_joints: np.ndarray
    fallback: str | None = None
    time: float = 0.0
    over_budget: bool = False

    @property
    def slack(self) -> float:
        """The pair barriers' slack s (m/s^2)."""
        return self.slacks.get(PairBarriers.name, 0.0)

    @property
    def joint_slack(self) -> float:
        """The joint-limit rows' slack sigma (rad/s^2)."""
        return self.slacks.get(JointLimits.name, 0.0)


@numba.njit(cache=True, error_model="numpy")
def finish(x, C, l, chosen, binding):  # pragma: no cover - compiled
    """The pairs whose barrier row binds at the solver's x (row r of C, l for the pair chosen[r]:
    within 1e-6 relative of its bound) written into binding; returns how many."""
    n = 0
    for r in range(chosen.shape[0]):
        if chosen[r] < 0 or l[r] == -np.inf:
            continue
        row = -l[r]
        for j in range(x.shape[0]):
            row += C[r, j] * x[j]
        if row < 1e-6 * (1.0 + abs(l[r])):
            binding[n] = chosen[r]
            n += 1
    return n


_NONE = np.zeros(0, dtype=np.int64)
_NONE.flags.writeable = False

#: the weight of |tau - tau0_k|^2_{M^-1} beside a priority level's task term |J M^-1 (tau - tau0_k)|^2_Lambda
#: (it keeps the level's Hessian positive definite and picks among the level's optima)
LEVEL_REGULARISER = 0.1


class TorqueQP:
    """Builds and solves the torque QP of one controller; see the module docstring.

    Args:
        robot: the robot.
        pairs: the :class:`wbc.collision.config.PairConfig` of the robot's pairs (the
            controller's): a pair gets its barrier row below its d_start (m of clearance).
        solver: a :class:`wbc.qp.solvers.Solver` or its name (:func:`available_solvers`).
        settings: :class:`QPSettings`.
        constraints: further :class:`wbc.qp.constraints.Constraint` objects, after the library's.
        rescue: the solver (or its name) that gets a problem ``solver`` does not solve, or None
            (:class:`wbc.qp.solvers.RescueChain`, with ``RESCUE_TICKS``).
        contacts: the controller's contact tasks. On a robot with unactuated coordinates
            :class:`wbc.qp.constraints.contacts.ContactDynamics` (the first constraint after the
            library's) adds the contact forces as variables and the rows that hold the contacts
            (``self.dynamics``; ``self.forces`` the forces' columns of x): the joint columns are
            the drives' torques, 0 on the unactuated coordinates (the box), and the generalised
            force is tau + A^T lambda. None on a fully actuated robot.

    Every solve goes through :class:`wbc.qp.path.SolvePath` (``self.path``): the active-set guesses
    (``QPSettings.active_set``), then the solver and the rescue; ``self.path.answered`` counts who
    answered.
    """

    def __init__(self, robot: Robot, pairs: PairConfig, solver: str | Solver = "proxqp",
                 settings: QPSettings | None = None, constraints: Sequence[Constraint] = (),
                 rescue: str | Solver | None = "daqp", contacts: Sequence = ()):
        self.robot = robot
        if settings is not None and not isinstance(settings, QPSettings):
            raise ValueError(f"settings (the controller's qp_settings) must be a wbc.qp.QPSettings or None, "
                             f"got {settings!r}")
        s = self.settings = settings or QPSettings()
        #: the solver and its rescue, with their rescue counters
        self.chain = RescueChain(make_solver(solver), None if rescue is None else make_solver(rescue))
        #: the guesses, the chain and the polish of every solve, with the count of who answered
        self.path = SolvePath(self.chain, s.active_set)
        self.pairs = PairBarriers(robot, pairs, s.k1, s.k2, s.margin, s.band, s.a_relax, s.pair_rows)
        self.pair_config = pairs  #: the pairs' d_start and Jacobian cut-off
        self.joints = JointLimits(robot, s.joint_rows, s.kq1, s.kq2, s.T_v, s.q_band, s.a_relax_q)
        nv = robot.nv
        self.floating = floating = robot.na < nv  #: the QP is formed in least-distance coordinates
        self.torque = TorqueBounds(robot)
        self._h_eff = np.zeros(nv)
        self.dynamics = ContactDynamics(robot, contacts) if floating else None
        self.constraints: list[Constraint] = [self.pairs, self.joints, self.torque,
                                              *([self.dynamics] if floating else []), *user_constraints(constraints)]
        lay = layout(self.constraints, nv, s.slack_weight)
        self.nv, self.P = nv, self.pairs.rows
        n, n_in = lay.n, lay.rows
        #: the rows over (qdd, slacks) (G, lq, uq); the box of x = (tau, slacks) (lb, ub)
        self.G, self.lq, self.uq = np.zeros((n_in, n)), np.zeros(n_in), np.zeros(n_in)
        self.lb, self.ub = np.zeros(n), np.zeros(n)
        m = n_in + (nv if floating else 0)  # least-distance coordinates: the torques are rows
        #: the solver's QP (H, g, C, l, u and the box zlb, zub): over x, or over z on a floating base
        self.H, self.g = (np.eye(n), np.zeros(n)) if floating else (np.zeros((n, n)), np.zeros(n))
        if not floating:
            self.H[range(nv, n), range(nv, n)] = lay.weights
        self.C, self.l, self.u = np.zeros((m, n)), np.zeros(m), np.zeros(m)
        self.zlb, self.zub = (np.zeros(n), np.zeros(n)) if floating else (self.lb, self.ub)
        self._lo, self._hi = self.lb[:nv], self.ub[:nv]  # the torque's box
        self._lb0 = np.concatenate([np.full(nv, -np.inf), np.zeros(n - nv)])  # before the constraints' bounds
        self._ub0 = np.full(n, np.inf)
        self.row_slices: dict[str, slice] = lay.row_slices  #: the row range of each constraint in C, by name
        self.slack_columns: dict[str, slice] = lay.slack_columns  #: each constraint's slack columns in x, by name
        self._layout = lay
        self._no_slack = lay.no_slacks
        self._rhs, self._qdd0, self._no_ext = np.zeros(nv), np.zeros(nv), np.zeros(nv)
        #: the contact forces' columns of x (an empty slice on a fully actuated robot)
        self.forces = self.slack_columns.get(ContactDynamics.name, slice(0, 0)) if floating else slice(0, 0)
        #: z_j = x_j / scale_j for the columns after tau (least-distance coordinates)
        self._scale = 1.0 / np.sqrt(lay.weights)
        F = self.forces
        self._least = ((np.zeros(nv), self.dynamics.A, F.start, self._scale, self.zlb, self.zub)
                       if floating else None)  # wbc.qp.assembly.least_distance's own arguments
        self.solved = False  #: whether the last solve's x is the QP's answer (False: the fallback torque)
        #: the user's constraints' blocks (the library's rows are written by one compiled call, wbc.qp.assembly)
        self._user = [(c, ctx, self.G[sl], self.lq[sl], self.uq[sl])
                      for c, ctx in zip(self.constraints[3:], lay.contexts[3:], strict=True)
                      for sl in (self.row_slices[c.name],)]
        self._assembly, self._assembled_for = None, None  # the bound assembly arguments and their State
        self._x0 = np.zeros(n)
        self._start = np.zeros(n)  # (tau0, 0): the point whose violated rows and bounds are a guess
        # what each row stands for, so that an active set carries over by it: the pair rows by pair,
        # the joint rows by joint and side, the user's rows by row
        P_all, jr = len(robot.skeleton.pairs), self.row_slices[JointLimits.name]
        self._keys = np.full(m, -1, dtype=np.int64)
        self._keys[jr.stop:] = P_all + 2 * nv + np.arange(m - jr.stop)
        self._key_count = P_all + 2 * nv + m - jr.stop
        self._joint_row0 = jr.start
        self._binding = np.zeros(self.P, dtype=np.int64)
        self._stages: dict[tuple[int, int, bool], tuple] = {}  # the buffers of each priority level's QP
        self._warm = False
        self.x = None  #: the last solution (tau, slacks), or the torque used on a fallback

    @property
    def solver(self) -> Solver:
        """The first solver (settable)."""
        return self.chain.solver

    @solver.setter
    def solver(self, value: str | Solver) -> None:
        self.chain.solver = make_solver(value)

    @property
    def rescue(self) -> Solver | None:
        """The rescue solver, or None (settable)."""
        return self.chain.rescue

    @rescue.setter
    def rescue(self, value: str | Solver | None) -> None:
        self.chain.rescue = None if value is None else make_solver(value)

    def reset(self) -> None:
        """Start a new run: the rescue counters cleared (every problem to the solver first) and no
        active set carried over."""
        self.path.reset()

    def warm(self, state: State) -> None:
        """Compile (or load) every kernel a QP tick may need, on this state, so that no tick of
        the control loop compiles: assembly, the torque form and one solve by the solver and by
        the rescue solver of the single-level problem, which builds their problems here (the
        first solve builds ProxQP's, measured 1.3 ms)."""
        if self._warm:
            return
        tau0 = np.zeros(self.nv)
        self.assemble(state, tau0, None)
        self.to_torque(state, tau0)
        feasible(tau0, self._qdd0, self.G, self.lq, self.uq, self.lb, self.ub)
        for solver in (self.chain.solver, self.chain.rescue):
            if solver is not None:
                attempt(solver, "single", *self.problem)
        self.path.guess("single", *self.C.shape[::-1], self._key_count)
        finish(self._x0, self.C, self.l, self.pairs.chosen, self._binding)
        if self.floating:
            from_least(self._x0, state.L, self.dynamics.A, self.forces.start, self._scale, np.empty_like(self._x0))
        self._warm = True

    def _bound(self, state: State):
        """The :class:`wbc.bound.Bound` of this problem's assembly on ``state``
        (:func:`wbc.qp.assembly.arguments`), built on first use (a State's arrays keep their
        identity, so one is built per State)."""
        if self._assembled_for is not state:
            jr, pr = self.row_slices[JointLimits.name], self.row_slices[PairBarriers.name]
            pb, jl = self.pairs, self.joints
            qp = (state.L, state.nle, self.lb, self.ub, self._lb0, self._ub0, self._h_eff, self._rhs, self._qdd0,
                  self.G, self.lq, self.uq, self.H, self.g, self.C, self.l, self.u, self._keys, self._start)
            ctx = self._layout.contexts
            pairs = (pb.d_max, pb.rows < len(self.robot.skeleton.pairs), pb.written,
                     *pb.arguments(state, ctx[0], self.G[pr], self.lq[pr], self.uq[pr]))
            joints = jl.arguments(state, ctx[1], self.G[jr], self.lq[jr], self.uq[jr])
            keyed = (pb.chosen, jl.chosen, self._joint_row0, len(self.robot.skeleton.pairs))
            self._assembly = bind(arguments(qp, pairs, joints, self.torque.limit, keyed, not self._user,
                                            self._least))
            self._assembled_for = state
        return self._assembly

    def assemble(self, state: State, tau0: np.ndarray, tau_ext: np.ndarray | None = None) -> bool:
        """Fill the rows G, lq, uq over (qdd, slacks) and the box lb, ub for the state, and check
        the nominal torque tau0 (nv,) against them: tau_ext (nv,), the measured external joint
        torque, enters the predicted acceleration qdd0 = M^-1 (tau0 + tau_ext - h). Returns whether
        tau0 meets every row and bound (it then solves the QP); :meth:`to_torque` forms the QP. The
        library's rows take one compiled call (:func:`wbc.qp.assembly.assemble`), the user's
        constraints their own ``fill`` and ``bounds`` after it."""
        _ = state.nle  # with the body motions the pair rows read
        ok = assemble(self._bound(state), tau0, self._no_ext if tau_ext is None else tau_ext, state.min_pair)
        if not self._user:
            return ok
        for c, ctx, G, l, u in self._user:
            if c.rows:
                c.fill(state, ctx, G, l, u)
            c.bounds(state, self.lb, self.ub)
        return feasible(tau0, self._qdd0, self.G, self.lq, self.uq, self.lb, self.ub)

    def to_torque(self, state: State, tau0: np.ndarray) -> None:
        """H, g and the rows C, l, u over x = (tau, slacks) from the assembled rows (M^-1 from
        the State), each row's key for the active-set guesses and their start point (tau0, 0)."""
        if self.floating:
            form_least(self._bound(state), tau0)
        else:
            form(self._bound(state), tau0, state.Minv)

    @property
    def problem(self) -> tuple[np.ndarray, ...]:
        """The QP the solver gets, (H, g, C, l, u, lb, ub): over x = (tau, slacks), or on a floating
        base over the least-distance coordinates z (H = I, :func:`wbc.qp.assembly.least_distance`;
        x from z by :func:`wbc.qp.assembly.from_least`)."""
        return self.H, self.g, self.C, self.l, self.u, self.zlb, self.zub

    def solve(self, state: State, tau0: np.ndarray, tau_ext: np.ndarray | None = None,
              levels: Sequence[tuple[np.ndarray, np.ndarray]] = (),
              fallback: np.ndarray | None = None) -> tuple[np.ndarray, QPInfo]:
        """The QP torque (nv,) and what happened. When the solver (and the rescue) stop at the
        work cap with a finite iterate (ProxQP's ``MAX_ITER_REACHED``) that meets every row and
        bound to ``QPSettings.relaxed_above``, that iterate is used, clipped to the torque bounds;
        on any other failure, ``fallback`` (the controller passes the sum mode's torque, saturated
        safety first) or else tau0, clipped to the torque bounds. Either way the reason
        is in info.fallback. Never raises for numerical reasons.

        levels: strict priority levels above the QP's own cost, highest first, each (J (m_k, nv),
        tau0_k (nv,)): a task Jacobian and the torque the levels down to it command (summed with
        their null-space projections, :func:`wbc.control.priority.prioritised_torque`). Level k's
        QP minimises |J_k M^-1 (tau - tau0_k)|^2_Lambda_k + LEVEL_REGULARISER |tau - tau0_k|^2_M^-1
        (Lambda_k = (J_k M^-1 J_k^T)^-1, the task's inertia) subject to every row and to the task
        accelerations J_j M^-1 tau of the levels above at their optimal values (equality rows);
        then the usual cost subject to all of them. A level depends on no level below it. If
        level 1 fails the single-level QP answers; if a later one fails, the torque of the level
        above it is used (named in the status).
        """
        start = time.perf_counter()
        if type(levels) is not tuple and not isinstance(levels, Sequence):
            raise ValueError(f"levels must be a sequence of (J (m, nv), tau0_k (nv,)) pairs, highest first, "
                             f"got {type(levels).__name__}")
        nv = self.nv
        unconstrained = self.assemble(state, tau0, tau_ext)
        limits = self.joints.chosen.copy()
        if unconstrained:
            self.path.forget()
            self.x = self._x0.copy()
            self.x[:nv] = tau0
            self.solved = True
            return tau0.copy(), QPInfo(status="unconstrained", iterations=0, slacks=self._no_slack, relaxed=False,
                                       binding=_NONE, limit_joints=limits, time=time.perf_counter() - start)
        self.to_torque(state, tau0)
        keys = self._keys
        if levels:
            x, status, iters, iterate = self._solve_levels(state.Minv, levels, tau0)
        else:
            res = self.path.solve("single", *self.problem, keys, self._key_count, self._start)
            x, status, iters, iterate = res.x, res.status, res.iterations, res.iterate
        elapsed = time.perf_counter() - start
        over = elapsed > self.settings.budget
        lo, hi = self._lo, self._hi
        note = None
        if x is None and iterate is not None and self._violation(iterate) <= self.settings.relaxed_above:
            x, note = iterate, f"QP not converged ({status}): its last iterate used (rows met)"
        if x is None:
            tau = np.clip(tau0 if fallback is None else fallback, lo, hi)
            self.x = np.concatenate([tau, self._x0[nv:]])
            self.solved = False
            return tau, QPInfo(status=status, iterations=iters, slacks=self._no_slack, relaxed=False, binding=_NONE,
                               limit_joints=limits,
                               fallback=f"QP not solved ({status}): summation torque used (saturated, safety first)",
                               time=elapsed, over_budget=over)
        n = finish(x, self.C, self.l, self.pairs.chosen, self._binding)
        if self.floating:
            x = self._from_least(x)
        tau = np.clip(x[:nv], lo, hi)
        x[:nv] = tau  # the torque applied: within the box to the solver's tolerance, here exactly
        self.x = x
        self.solved = True
        binding = self._binding[:n].copy() if n else _NONE
        slacks = self._layout.slacks(x)  # every column after tau is some constraint's slack
        relaxed = bool(max(slacks.values(), default=0.0) > self.settings.relaxed_above or status.endswith("FEASIBLE"))
        return tau, QPInfo(status=status, iterations=iters, slacks=slacks, relaxed=relaxed, binding=binding,
                           limit_joints=limits, fallback=note, time=elapsed, over_budget=over)

    def _from_least(self, z: np.ndarray) -> np.ndarray:
        """x = (tau, slacks) of the least-distance solution z (a new array)."""
        x = np.empty_like(z)
        from_least(z, self._assembled_for.L, self.dynamics.A, self.forces.start, self._scale, x)
        return x

    def _violation(self, x: np.ndarray) -> float:
        """The largest violation of a row or bound of the single-level problem by the solver's x."""
        Cx = self.C @ x
        lo = np.max(self.l - Cx, initial=0.0)
        hi = np.max(Cx - self.u, initial=0.0)
        box = max(np.max(self.zlb - x, initial=0.0), np.max(x - self.zub, initial=0.0))
        return float(max(lo, hi, box))

    def _stage(self, k: int, rows: int, own_cost: bool) -> tuple:
        """The buffers of level k's QP with ``rows`` equality rows of the levels above: H, g (its
        own if own_cost, else the usual cost's, self.H and self.g), C, l, u and the row keys, built
        once per shape."""
        buf = self._stages.get((k, rows, own_cost))
        if buf is None:
            n, m = self.H.shape[0], self.C.shape[0]
            H, g = (self.H.copy(), np.zeros(n)) if own_cost else (self.H, self.g)
            keys = np.concatenate([self._keys, self._key_count + np.arange(rows)])
            buf = (H, g, np.zeros((m + rows, n)), np.zeros(m + rows), np.zeros(m + rows), keys)
            self._stages[(k, rows, own_cost)] = buf
        return buf

    def _solve_levels(self, Minv: np.ndarray, levels: Sequence[tuple[np.ndarray, np.ndarray]], tau0: np.ndarray):
        """The levels' QPs in order, then the usual cost (see :meth:`solve`). Returns (x or None,
        status, iterations, the last iterate of a capped solve or None)."""
        nv, m = self.nv, self.C.shape[0]
        done = 0  # equality rows of the levels solved so far
        x_above, iters, JMs = None, 0, []
        for k in range(len(levels) + 1):
            H, g, C, l, u, keys = self._stage(k, done, k < len(levels))
            C[:m], l[:m], u[:m] = self.C, self.l, self.u
            keys[:m] = self._keys
            r = m
            for JM in JMs:
                C[r:r + JM.shape[0], :nv] = JM
                l[r:r + JM.shape[0]] = u[r:r + JM.shape[0]] = JM @ x_above[:nv]
                r += JM.shape[0]
            if k < len(levels):
                J, tau_k = levels[k]
                JM, H[:nv, :nv], target = self._level(J, tau_k, Minv)
                g[:nv] = -H[:nv, :nv] @ target
                self._start[:nv] = target
            else:
                self._start[:nv] = self._coordinates(tau0)
            res = self.path.solve(f"level {k + 1}" if k < len(levels) else f"levels {k}", H, g, C, l, u, self.zlb,
                                  self.zub, keys, self._key_count + done, self._start)
            iters += res.iterations
            if res.x is None:
                if k == 0:
                    self._start[:nv] = self._coordinates(tau0)
                    r1 = self.path.solve("single", *self.problem, self._keys, self._key_count, self._start)
                    return (r1.x, f"level 1 {res.status}: single-level QP {r1.status}", iters + r1.iterations,
                            r1.iterate if r1.iterate is not None else res.iterate)
                return x_above, f"level {k + 1} {res.status}: level {k}'s torque used", iters, None
            x_above = res.x
            if k < len(levels):
                JMs.append(JM)
                done += JM.shape[0]
        return x_above, res.status, iters, None

    def _coordinates(self, tau: np.ndarray) -> np.ndarray:
        """The QP's joint coordinates of the generalised force tau (nv,): tau, or L^-1 tau in
        least-distance coordinates."""
        return np.linalg.solve(self._assembled_for.L, tau) if self.floating else tau

    def _level(self, J: np.ndarray, tau_k: np.ndarray, Minv: np.ndarray):
        """Level terms over the QP's joint coordinates (the generalised force u, or w = L^-1 u):
        the task's accelerations' rows B (B u or B w is J qdd + const), the cost's block
        B^T Lambda B + LEVEL_REGULARISER R (R = M^-1, or I) and the level's target in the same
        coordinates; Lambda = (J M^-1 J^T)^-1 the task's inertia."""
        if self.floating:
            B = np.linalg.solve(self._assembled_for.L, J.T).T  # J L^-T: J M^-1 u = J L^-T w
            R = np.eye(self.nv)
        else:
            B, R = J @ Minv, Minv
        Lam = np.linalg.inv(B @ (J.T if not self.floating else B.T) + 1e-9 * np.eye(J.shape[0]))
        return B, B.T @ Lam @ B + LEVEL_REGULARISER * R, self._coordinates(tau_k)
