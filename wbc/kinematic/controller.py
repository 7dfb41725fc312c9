"""The velocity-mode controller: tasks in the least-squares sense, the skeleton, joint limits ->
joint velocities v (nv,) for one tick dt.

    min_v  sum_tasks |A v - gain e / dt|^2_W + damping |v|^2       (the tasks' weighted errors)

- ``mode="sum"`` (with :class:`~wbc.kinematic.SkeletonRepulsion` or no avoidance): the damped
  least-squares solution plus the summed repulsive velocity, clipped to the limits' box.
- ``mode="qp"`` (with :class:`~wbc.kinematic.SkeletonDamper` or no avoidance): when the
  least-squares velocity already meets every row and bound it is the optimum and no QP is solved
  (status "unconstrained"); else, when the active set of the previous tick or of the one before
  it, or the rows and bounds the least-squares velocity violates, passes the KKT check of
  :mod:`wbc.qp.active_set` (after at most a bounded number of repairs), its exact solution
  (status "active set (previous)", "(earlier)" or "(violated)"); else ProxQP (dense, built once
  with fixed dimensions and warm-started; :class:`wbc.qp.solvers.ProxQP`). The QP is over
  x = (v, s) with the damper rows G v + s >= l (s >= 0 one slack, weight ``slack_weight``, so that
  a pair already inside d_s or rows that the limits make infeasible still give an answer) and the
  limits as box bounds. The
  solver's work is bounded (max_iter outer x max_iter_in inner iterations); a problem it does not
  solve goes to the rescue solver (DAQP), then to ProxQP's last iterate if it stopped at its cap,
  and only then to the least-squares velocity (clipped), each recorded in the diagnostics. A
  solver's answer is solved again exactly on its own active set when that passes the KKT check.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from wbc.checks import check_robot, choice, flag, integer, positive
from wbc.kinematic.avoidance import SkeletonDamper, SkeletonRepulsion
from wbc.kinematic.kernels import accumulate, meets
from wbc.kinematic.limits import VelocityLimits
from wbc.kinematic.state import KinematicState
from wbc.kinematic.tasks import KinematicTask
from wbc.qp.active_set import ActiveSetGuess
from wbc.qp.solvers import ProxQP, Solver, make_solver
from wbc.state.kernels import solve_spd

MODES = ("sum", "qp")
_BIG = 1e20


@dataclass
class KinematicDiagnostics:
    """One tick: status ("sum", or the QP's word), iterations, fallback (None or why the sum-mode
    answer was used), slack (m/s, the damper rows' relaxation), rows (pairs with a damper row or
    within d_start) and the smallest clearance (m) with its pair index."""

    status: str = "sum"
    iterations: int = 0
    fallback: str | None = None
    slack: float = 0.0
    rows: int = 0
    min_clearance: float = np.inf
    min_pair: int = -1


class KinematicController:
    """Joint velocities from tasks, the skeleton and the limits (module docstring).

    Args:
        robot: the robot. tasks: :class:`~wbc.kinematic.tasks.KinematicTask` objects.
        avoidance: a :class:`~wbc.kinematic.SkeletonRepulsion` (mode "sum"), a
            :class:`~wbc.kinematic.SkeletonDamper` (mode "qp") or None.
        dt: the tick (s). mode: "sum" or "qp"; default the avoidance's ("qp" without one).
        damping: the regularisation of |v|^2, > 0. limits: a :class:`~wbc.kinematic.VelocityLimits`,
            or None for the default one (gain 0.5, the URDF's velocity limits).
        slack_weight: the cost of the damper rows' slack, > 0. solver: "proxqp" (default) or any
            :func:`wbc.qp.solvers.available_solvers` name or Solver; rescue: the solver (default
            DAQP) that gets a problem the first did not solve, or None. max_iter, max_iter_in,
            eps_abs: ProxQP's outer and inner iteration caps and absolute tolerance (rad/s).
        active_set: try the active-set guesses (module docstring) before the solver; False: the
            solver on every tick on which the least-squares velocity does not meet the rows.
    """

    def __init__(self, robot, tasks: Sequence[KinematicTask], avoidance=None, dt: float = 1e-3, mode: str | None = None,
                 damping: float = 1e-6, limits: VelocityLimits | None = None, slack_weight: float = 1e4,
                 solver: str | Solver = "proxqp", rescue: str | Solver | None = "daqp", max_iter: int = 20,
                 max_iter_in: int = 10, eps_abs: float = 1e-6, active_set: bool = True):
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
        self.damping = positive("damping", damping)
        if limits is not None and not isinstance(limits, VelocityLimits):
            raise ValueError(f"limits must be a wbc.kinematic.VelocityLimits or None, got {limits!r}")
        self.limits = VelocityLimits(robot) if limits is None else limits
        self.slack_weight = positive("slack_weight", slack_weight)
        self._eps_abs = eps_abs = positive("eps_abs", eps_abs)
        active_set = flag("active_set", active_set)
        cutoff = avoidance.pair_d_start if avoidance is not None else np.inf
        self.state = KinematicState(robot, jacobian_cutoff=cutoff if len(robot.skeleton.pairs) else np.inf)
        for t in self.tasks:
            for f in (getattr(t, "frame", None), getattr(t, "root", None)):
                if f is not None:
                    self.state.frame(f)
        nv = robot.nv
        self._H, self._g = np.zeros((nv, nv)), np.zeros(nv)
        self._H0 = self.damping * np.eye(nv)
        self._L, self._b, self._v_ls = np.zeros((nv, nv)), np.zeros(nv), np.zeros(nv)
        self.diagnostics = KinematicDiagnostics()
        self.v = np.zeros(nv)  #: the last tick's joint velocities
        self.solver, self.rescue = None, None
        if self.mode == "qp":
            rows = avoidance.rows if isinstance(avoidance, SkeletonDamper) else 0
            self._rows = rows
            self._Hx, self._gx = np.zeros((nv + 1, nv + 1)), np.zeros(nv + 1)
            self._C, self._l, self._u = np.zeros((rows, nv + 1)), np.full(rows, -_BIG), np.full(rows, _BIG)
            self._C[:, nv] = 1.0
            self._Cv = self._C[:, :nv]
            self._lb, self._ub = np.zeros(nv + 1), np.full(nv + 1, _BIG)
            self.solver = ProxQP(eps_abs, integer("max_iter", max_iter, 1), integer("max_iter_in", max_iter_in, 1)) \
                if solver == "proxqp" else make_solver(solver)
            self.rescue = None if rescue is None else make_solver(rescue)
            keys = len(robot.skeleton.pairs)
            self._keys = avoidance.chosen if isinstance(avoidance, SkeletonDamper) else np.zeros(0, dtype=np.int64)
            self._guess = ActiveSetGuess(nv + 1, rows, keys) if active_set else None
            self._start = np.zeros(nv + 1)  # (v_ls, 0): the guess from what the least squares violate

    def compute(self, q: np.ndarray) -> np.ndarray:
        """Joint velocities v (nv,) (rad/s, m/s) at the configuration q (nq,) for one tick."""
        st, d = self.state, self.diagnostics
        st.update(q)
        dt = self.dt
        H, g = self._H, self._g
        H[:] = self._H0
        g[:] = 0.0
        for t in self.tasks:
            A, e = t.residual(st)
            accumulate(H, g, A, e, t.weights, t.gain / dt)
        lb, ub = self.limits.bounds(st.q, dt)
        np.negative(g, out=self._b)
        v_ls = self._v_ls
        if not solve_spd(H, self._b, self._L, v_ls):  # damping > 0 keeps H positive definite
            v_ls[:] = 0.0
        d.fallback, d.slack, d.iterations = None, 0.0, 0
        if self.mode == "sum":
            v = v_ls if self.avoidance is None else v_ls + self.avoidance.velocity(st)
            d.status, d.rows = "sum", 0 if self.avoidance is None else int(self.avoidance.active.sum())
            v = np.clip(v, lb, ub)
        else:
            v = self._solve(st, H, g, lb, ub, v_ls)
        d.min_pair = st.min_pair
        d.min_clearance = float(st.pairs.clearance[st.min_pair]) if st.min_pair >= 0 else np.inf
        self.v[:] = v
        return v.copy()

    def _solve(self, st, H, g, lb, ub, v_ls) -> np.ndarray:
        nv, d = self.robot.nv, self.diagnostics
        self._Hx[:nv, :nv] = H
        self._Hx[nv, nv] = self.slack_weight
        self._gx[:nv] = g
        if self._rows:
            d.rows = self.avoidance.fill(st, self._Cv, self._l)
        self._lb[:nv], self._ub[:nv] = lb, ub
        guess = self._guess
        if meets(v_ls, self._C, self._l, lb, ub):  # nothing binds: the least-squares velocity is the optimum
            d.status, d.iterations = "unconstrained", 0
            if guess is not None:
                guess.forget()
            return v_ls.copy()
        args = (self._Hx, self._gx, self._C, self._l, self._u, self._lb, self._ub)
        if guess is not None:
            self._start[:nv] = v_ls
            which = guess.solve(*args, self._keys, self._start)
            if which is not None:
                d.status, d.iterations, d.slack = f"active set ({which})", 0, float(guess.x[nv])
                return np.clip(guess.x[:nv], lb, ub)
        r = self.solver.solve("kinematic", *args)
        d.status, d.iterations = r.status, r.iterations
        x = r.x
        if x is None and self.rescue is not None:
            r2 = self.rescue.solve("kinematic", *args)
            d.iterations += r2.iterations
            if r2.x is not None:
                x, d.status = r2.x, f"{r.status}, {self.rescue.name}: {r2.status}"
        if x is None and r.iterate is not None:
            x, d.fallback = r.iterate, f"QP stopped at its iteration cap ({r.status}): its last iterate, clipped"
        if x is None:
            d.fallback = f"QP not solved ({d.status}): the least-squares velocity, clipped to the limits"
            return np.clip(v_ls, lb, ub)
        if guess is not None and guess.polish(x, *args, self._keys, 10 * self._eps_abs):
            x = guess.x  # the solver's active set, solved exactly
        d.slack = float(x[nv])
        return np.clip(x[:nv], lb, ub)

    def step(self, q: np.ndarray) -> np.ndarray:
        """The next configuration: q integrated with :meth:`compute`'s v over dt (pinocchio's integrate)."""
        v = self.compute(q)
        return self.robot.integrate(self.state.q, v * self.dt)
