"""The torque QP of mode "qp" (docs/theory.md, "QP mode").

Decision variables x = (tau, s, sigma): the joint torque tau (nv,), one slack s >= 0 shared by the
barrier rows of the skeleton pairs and one slack sigma >= 0 shared by the joint-limit rows. The cost
keeps the torque nearest to the summation mode's torque tau0 = sum of the tasks' torques in the
metric M^-1,

    1/2 (tau - tau0)^T M^-1 (tau - tau0) + w_s/2 (s^2 + sigma^2),

so that with no constraint binding the QP returns tau0, the summation mode's behaviour. Rows: the
barrier of every pair within d_start (:func:`wbc.barriers.pair_rows`, relaxed by s), acceleration
bounds from the position and velocity limits of the K joints nearest their limits
(:func:`wbc.barriers.joint_rows`, relaxed by sigma), and the torque limits as hard box bounds. The
slacks make every problem feasible whatever the torque limits. The penalty is soft: a binding row
leaves a slack of order (violation it would need) / w_s, about 1e-3 m/s^2 with w_s = 1e4; a slack
above ``QPSettings.relaxed_above`` means the row was given up, and is reported as ``relaxed``.

ProxQP's dense solver is built once with fixed dimensions (inactive pair rows have l = -inf) and
updated and warm-started on every tick that needs it: when tau0 itself meets every row and bound it
is the QP's solution (the unconstrained minimiser of the strictly convex cost is feasible, so the
KKT conditions hold with zero multipliers) and the solver is not called; the diagnostics report
status "unconstrained". Any solver of qpsolvers can be chosen instead of ProxQP.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import proxsuite
import qpsolvers

from .barriers import joint_rows, pair_rows
from .robot import Robot
from .state import State
from .tick import inverse_mass, nonlinear


def available_solvers() -> tuple[str, ...]:
    """"proxqp" (proxsuite's dense solver, direct) and every solver qpsolvers finds installed."""
    return ("proxqp",) + tuple(f"qpsolvers:{s}" for s in qpsolvers.available_solvers)


@dataclass
class QPSettings:
    """Parameters of the barrier rows and the solver.

    k1 (1/s), k2 (1/s^2): barrier gains, cddot + k1 cdot + k2 (c - margin) >= 0;
    margin (m): the clearance the barrier keeps; band (m), a_relax (m/s^2): the barrier is relaxed by
    (1 - smoothstep((d_start - c)/band)) a_relax so it switches on continuously;
    slack_weight: w_s; relaxed_above: slack (m/s^2, rad/s^2) above which a row counts as given up;
    kq1, kq2, T_v: joint-limit barrier gains (1/s, 1/s^2) and velocity-limit
    horizon (s); q_band (rad), a_relax_q (rad/s^2): the joint rows' smooth switch-on (see
    :mod:`wbc.barriers`); joint_rows: K, how many joints get a limit row; eps_abs: solver tolerance;
    max_iter: ProxQP iterations.
    """

    k1: float = 12.0
    k2: float = 36.0
    margin: float = 0.02
    band: float = 0.10
    a_relax: float = 20.0
    slack_weight: float = 1e4
    relaxed_above: float = 0.05
    joint_rows: int = 4
    kq1: float = 20.0
    kq2: float = 100.0
    T_v: float = 0.01
    q_band: float = 0.3
    a_relax_q: float = 1000.0
    eps_abs: float = 1e-7
    max_iter: int = 200


@dataclass
class QPInfo:
    """Outcome of one solve: status (the solver's word, or "unconstrained" when tau0 met every row),
    iterations, the barrier slack s (m/s^2) and the joint-row slack sigma (rad/s^2), relaxed (a slack
    above QPSettings.relaxed_above: a row was given up for the torque limits), the binding pair rows,
    the joints with a limit row, fallback (None or why tau0 was used)."""

    status: str
    iterations: int
    slack: float
    joint_slack: float
    relaxed: bool
    binding: np.ndarray
    limit_joints: np.ndarray
    fallback: str | None = None


@numba.njit(cache=True)
def _assemble(td, tau0, tau_ext, slack_weight, H, g, Minv_h, h_eff, joint_a, joint_b, k1, k2, margin, d_start, band,
              a_relax, active, lower, upper, vmax, kq1, kq2, T_v, q_band, a_relax_q, K, C, l, u,
              tau_max):  # pragma: no cover - compiled
    """From the State's record td (M^-1 and h computed here if the tick has not yet): H, g of the
    cost, then the pair rows and the K joint rows, with h - tau_ext in the predicted acceleration.
    Returns (whether tau0 with zero slacks meets every row and bound, the joints with a row)."""
    inverse_mass(td)
    nonlinear(td)
    Minv, h, v = td.Minv, td.h, td.v
    nv = v.shape[0]
    for i in range(nv):
        h_eff[i] = h[i] - tau_ext[i]
    H[:] = 0.0
    g[:] = 0.0
    for i in range(nv):
        s = 0.0
        t = 0.0
        for j in range(nv):
            H[i, j] = Minv[i, j]
            s += Minv[i, j] * tau0[j]
            t += Minv[i, j] * h_eff[j]
        g[i] = -s
        Minv_h[i] = t
    H[nv, nv] = slack_weight
    H[nv + 1, nv + 1] = slack_weight
    P = td.clearance.shape[0]
    pair_rows(td.clearance, td.d, td.normal, td.pa, td.pb, td.sa, td.sb, td.grad, td.A, td.B, td.pair_a, td.pair_b,
              joint_a, joint_b, td.twists, td.bias, v, Minv, Minv_h, k1, k2, margin, d_start, band, a_relax, C, l, u,
              nv, active)
    chosen = np.zeros(0, dtype=np.int64)
    if K > 0:
        chosen = joint_rows(td.q, v, lower, upper, vmax, kq1, kq2, T_v, q_band, a_relax_q, Minv, Minv_h, C, l, u, P,
                            K, nv + 1)
    return _feasible(tau0, C, l, u, tau_max), chosen


@numba.njit(cache=True)
def _feasible(tau, C, l, u, tau_max):  # pragma: no cover - compiled
    """tau (with zero slack) meets every row l <= C x <= u and |tau| <= tau_max."""
    nv = tau.shape[0]
    for i in range(nv):
        if abs(tau[i]) > tau_max[i]:
            return False
    for r in range(C.shape[0]):
        s = 0.0
        for j in range(nv):
            s += C[r, j] * tau[j]
        if s < l[r] or s > u[r]:
            return False
    return True


#: tolerance (m/s^2) within which level 2 keeps level 1's primary-task acceleration
PRIORITY_TOL = 1e-4


class TorqueQP:
    """Builds and solves the torque QP of one controller; see the module docstring.

    Args:
        robot: the robot.
        d_start: clearance below which a pair gets its barrier row (the avoidance task's d_start).
        solver: "proxqp" or "qpsolvers:<name>" (see :func:`available_solvers`).
        settings: :class:`QPSettings`.
    """

    def __init__(self, robot: Robot, d_start: float, solver: str = "proxqp", settings: QPSettings | None = None):
        solvers = available_solvers()
        if solver not in solvers:
            raise ValueError(f"solver must be one of {solvers}, got {solver!r}")
        self.robot = robot
        self.solver = solver
        self.d_start = float(d_start)
        self.settings = settings or QPSettings()
        nv, P = robot.nv, len(robot.skeleton.pairs)
        self.nv, self.P = nv, P
        self.K = min(int(self.settings.joint_rows), nv)
        n, n_in = nv + 2, P + 2 * self.K
        self.H, self.g = np.zeros((n, n)), np.zeros(n)
        self.C, self.l, self.u = np.zeros((n_in, n)), np.zeros(n_in), np.zeros(n_in)
        self.l_box = np.concatenate([-robot.effort_limit, [0.0, 0.0]])
        self.u_box = np.concatenate([robot.effort_limit, [np.inf, np.inf]])
        self._Minv_h, self._h_eff, self._no_ext = np.zeros(nv), np.zeros(nv), np.zeros(nv)
        self._tau_max = np.ascontiguousarray(robot.effort_limit, dtype=float)
        self._active = np.zeros(P, dtype=np.bool_)
        self._limit_joints = np.zeros(0, dtype=np.int64)
        sk = robot.skeleton
        self._joint_a = sk.joint[sk.pair_index[:, 0]].copy()
        self._joint_b = sk.joint[sk.pair_index[:, 1]].copy()
        self._qps: dict[str, proxsuite.proxqp.dense.QP] = {}
        self._x0 = np.zeros(nv + 2)
        self.x = None  #: the last solution (tau, s, sigma), or the torque used on a fallback

    def _build(self, n_in: int) -> proxsuite.proxqp.dense.QP:
        qp = proxsuite.proxqp.dense.QP(self.H.shape[0], 0, n_in, True)
        qp.settings.eps_abs = self.settings.eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = self.settings.max_iter
        qp.settings.verbose = False
        qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        qp.settings.primal_infeasibility_solving = True
        return qp

    def assemble(self, state: State, tau0: np.ndarray, tau_ext: np.ndarray | None = None) -> bool:
        """Fill H, g, C, l, u for the state and the nominal torque tau0 (nv,); tau_ext (nv,), the
        measured external joint torque, enters the predicted acceleration qdd = M^-1 (tau + tau_ext - h).
        Returns whether tau0 itself meets every row and the torque limits (it then solves the QP)."""
        s, r = self.settings, self.robot
        ext = self._no_ext if tau_ext is None else np.ascontiguousarray(tau_ext, dtype=float)
        feasible, self._limit_joints = _assemble(
            state.record, np.ascontiguousarray(tau0, dtype=float), ext, s.slack_weight, self.H, self.g,
            self._Minv_h, self._h_eff, self._joint_a, self._joint_b, s.k1, s.k2, s.margin, self.d_start, s.band,
            s.a_relax, self._active, r.lower, r.upper, r.velocity_limit, s.kq1, s.kq2, s.T_v, s.q_band, s.a_relax_q,
            self.K, self.C, self.l, self.u, self._tau_max)
        return feasible

    def solve(self, state: State, tau0: np.ndarray, tau_ext: np.ndarray | None = None,
              primary: np.ndarray | None = None) -> tuple[np.ndarray, QPInfo]:
        """The QP torque (nv,) and what happened; on any solver failure, tau0 clipped to the torque
        limits and the reason in info.fallback. Never raises for numerical reasons.

        primary: (m, nv) Jacobian of a primary task (the master TCPs). The QP is then solved in two
        levels with strict priority: level 1 keeps the primary task's acceleration J M^-1 tau
        nearest to what tau0 commands, subject to every row; level 2 minimises the usual cost with
        level 1's primary acceleration as an equality constraint.
        """
        nv = self.nv
        if self.assemble(state, tau0, tau_ext):
            # the cost's unconstrained minimiser meets every row and bound: it is the QP's solution
            self.x = self._x0.copy()
            self.x[:nv] = tau0
            return tau0.copy(), QPInfo("unconstrained", 0, 0.0, 0.0, False, np.zeros(0, dtype=int),
                                       self._limit_joints.copy())
        try:
            if primary is None:
                x, status, iters = self._solve("single", self.H, self.g, self.C, self.l, self.u)
            else:
                x, status, iters = self._solve_levels(state.Minv, primary, tau0)
        except Exception as exc:  # noqa: BLE001 - a solver error must not stop the control loop
            x, status, iters = None, f"error: {type(exc).__name__}: {exc}", 0
        if x is None or not np.all(np.isfinite(x)):
            tau = np.clip(tau0, -self.robot.effort_limit, self.robot.effort_limit)
            self.x = np.concatenate([tau, [0.0, 0.0]])
            return tau, QPInfo(status, iters, 0.0, 0.0, False, np.zeros(0, dtype=int), self._limit_joints.copy(),
                               fallback=f"QP not solved ({status}): summation torque used")
        self.x = x
        tau = np.clip(x[:nv], -self.robot.effort_limit, self.robot.effort_limit)
        rows = self.C[: self.P, :nv] @ tau + x[nv] - self.l[: self.P]
        binding = np.flatnonzero(self._active & (rows < 1e-6 * (1.0 + np.abs(self.l[: self.P]))))
        relaxed = bool(max(x[nv], x[nv + 1]) > self.settings.relaxed_above or status.endswith("FEASIBLE"))
        return tau, QPInfo(status, iters, float(x[nv]), float(x[nv + 1]), relaxed, binding,
                           self._limit_joints.copy())

    def _solve_levels(self, Minv: np.ndarray, primary: np.ndarray, tau0: np.ndarray):
        """Level 1: min |J M^-1 (tau - tau0)|^2_Lambda + delta |tau - tau0|^2_M^-1 s.t. the rows,
        Lambda = (J M^-1 J^T)^-1 the task's inertia and delta = 1e-2 a regulariser that keeps the
        Hessian well conditioned (it only picks among level-1 optima when a row conflicts with the
        task); level 2: the usual cost s.t. the rows and J M^-1 tau within PRIORITY_TOL (m/s^2) of
        level 1's. If level 1 fails the single-level QP answers; if level 2 fails, level 1's
        torque is used; both are reported in the status."""
        nv = self.nv
        JM = primary @ Minv
        Lam = np.linalg.inv(JM @ primary.T + 1e-9 * np.eye(JM.shape[0]))
        H1 = np.zeros_like(self.H)
        H1[:nv, :nv] = JM.T @ Lam @ JM + 1e-2 * Minv
        H1[nv:, nv:] = self.H[nv:, nv:]
        g1 = np.zeros_like(self.g)
        g1[:nv] = -H1[:nv, :nv] @ tau0
        x1, status1, it1 = self._solve("level1", H1, g1, self.C, self.l, self.u)
        if x1 is None:
            x, status, it = self._solve("single", self.H, self.g, self.C, self.l, self.u)
            return x, f"level 1 {status1}: single-level QP {status}", it1 + it
        a1 = JM @ x1[:nv]
        C2 = np.zeros((self.C.shape[0] + JM.shape[0], nv + 2))
        C2[: self.C.shape[0]] = self.C
        C2[self.C.shape[0]:, :nv] = JM
        l2 = np.concatenate([self.l, a1 - PRIORITY_TOL])
        u2 = np.concatenate([self.u, a1 + PRIORITY_TOL])
        x2, status2, it2 = self._solve("level2", self.H, self.g, C2, l2, u2)
        if x2 is None:
            return x1, f"level 2 {status2}: level 1 torque used", it1 + it2
        return x2, status2, it1 + it2

    def _solve(self, key: str, H, g, C, l, u):
        """One QP with rows l <= C x <= u and the box bounds; (x or None, status, iterations)."""
        if self.solver != "proxqp":
            return self._solve_qpsolvers(H, g, C, l, u)
        qp = self._qps.get(key)
        if qp is None:
            qp = self._qps[key] = self._build(C.shape[0])
            qp.init(H, g, None, None, C, l, u, self.l_box, self.u_box)
        else:
            qp.update(H, g, None, None, C, l, u, self.l_box, self.u_box)
        qp.solve()
        res = qp.results
        status = res.info.status
        out = proxsuite.proxqp.QPSolverOutput
        ok = status in (out.PROXQP_SOLVED, out.PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE)
        return (res.x.copy() if ok else None), str(status).rsplit(".", 1)[-1], int(res.info.iter)

    def _solve_qpsolvers(self, H, g, C, l, u):
        name = self.solver.split(":", 1)[1]
        upper = np.isfinite(u)
        lower = np.isfinite(l)
        G = np.vstack([C[upper], -C[lower]])
        hv = np.concatenate([u[upper], -l[lower]])
        ub = np.where(np.isfinite(self.u_box), self.u_box, 1e20)
        x = qpsolvers.solve_qp(H, g, G, hv, lb=self.l_box, ub=ub, solver=name)
        return x, "solved" if x is not None else "failed", 0
