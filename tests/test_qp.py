"""The torque QP (:mod:`wbc.qp`) and the controller in mode "qp": agreement with the sum mode when
nothing binds, the barrier, joint and torque rows when it must act, infeasible demand, solver
failures, every backend, argument errors, the blend on a mode switch, and the paper's experiments."""

import numpy as np
import pytest
import qpsolvers

import wbc
import wbc.qp
from wbc.collision import repulsion
from wbc.collision.config import PairConfig
from wbc.qp import QPSettings, TorqueQP
from wbc.qp.constraints import Constraint
from wbc.qp.solvers import DAQP, SolverResult
from wbc.sim.scenarios import D_START, HumanPush, justin_stack

smoothstep = repulsion.smoothstep.py_func  # the kernel's code, run by Python

pytestmark = [pytest.mark.filterwarnings("ignore::qpsolvers.warnings.SparseConversionWarning"),
              pytest.mark.filterwarnings("ignore:The default value of raise_error:PendingDeprecationWarning")]


def closing_state(robot, shoulder=0.7, speed=1.5):
    """Shoulders rotated inwards by `shoulder` rad (forearms near the abdomen, several pairs inside
    d_start) and v = -0.8 * sum of the active pairs' gradients, scaled to `speed` rad/s at most: the
    active pairs close at about 1 m/s."""
    q = robot.neutral()
    q[robot.joint_index("left_arm_1")] += shoulder
    q[robot.joint_index("right_arm_1")] -= shoulder
    st = wbc.State(robot)
    st.update(q, np.zeros(robot.nv))
    active = st.pairs.clearance < D_START
    v = -0.8 * st.pairs.grad[active].sum(axis=0)
    return q, v * speed / np.abs(v).max()


def row_tol(l):
    return 1e-6 * (1.0 + np.abs(l))


def solve_hard(qp, drop_pairs=False, slack=False):
    """The same QP with both slacks fixed at 0 (slack=True: free as in the QP; drop_pairs: without the
    pair rows), solved by DAQP via qpsolvers; None if infeasible. x = (tau, s, sigma), the library's
    constraints only."""
    rows = np.ones(qp.C.shape[0], dtype=bool)
    if drop_pairs:
        rows[: qp.P] = False
    upper, lower = rows & np.isfinite(qp.u), rows & np.isfinite(qp.l)
    G = np.vstack([qp.C[upper], -qp.C[lower]])
    h = np.concatenate([qp.u[upper], -qp.l[lower]])
    ub = qp.ub.copy()
    ub[-2:] = 1e20 if slack else 0.0
    return qpsolvers.solve_qp(qp.H, qp.g, G, h, lb=qp.lb, ub=ub, solver="daqp")


@pytest.fixture(scope="module")
def closing(justin):
    """(q, v, sum-mode torque, qp-mode torque, its diagnostics, the controller) at the closing state."""
    q, v = closing_state(justin)
    sum_ctrl = justin_stack(justin, "sum")
    sum_ctrl.torque_limit = False  # the plain sum, beyond the limits
    tau_sum = sum_ctrl.compute(q, v)
    ctrl = justin_stack(justin, "qp")
    tau = ctrl.compute(q, v)
    return q, v, tau_sum, tau, ctrl.diagnostics, ctrl


# --- nothing binds: the QP is the sum mode ---------------------------------------------------


@pytest.mark.parametrize("d_start", [0.20, D_START])
def test_qp_equals_sum_when_nothing_binds(justin, d_start):
    """At the neutral posture with small v (every joint >= 0.49 rad from its limits, outside the
    joint rows' 0.3 rad switch-on band) the QP returns the sum torque without calling the solver.
    With d_start = 0.20 no pair is inside d_start; with the paper's 0.30 the abdomen - upper arm
    pairs always are (their clearance stays below 0.24 m in 3000 random configurations), but the
    sum torque meets their rows."""
    q = justin.neutral()
    v = 0.05 * np.random.default_rng(0).normal(size=justin.nv)
    gaps = np.minimum(justin.upper - q, q - justin.lower)
    assert gaps.min() > 0.3
    sum_ctrl, qp_ctrl = justin_stack(justin, "sum", d_start=d_start), justin_stack(justin, "qp", d_start=d_start)
    tau_sum = sum_ctrl.compute(q, v)
    tau = qp_ctrl.compute(q, v)
    d = qp_ctrl.diagnostics
    np.testing.assert_allclose(tau, tau_sum, rtol=0, atol=1e-6)
    assert d.mode == "qp" and d.qp is not None and d.qp.status == "unconstrained"
    assert d.qp.slack == 0.0 and d.qp.binding.size == 0 and d.fallback is None
    assert sum_ctrl.diagnostics.qp is None  # the sum mode does not build the QP
    n_active = int((qp_ctrl.state.pairs.clearance < d_start).sum())
    assert (n_active == 0) if d_start < 0.23 else (n_active >= 2)


# --- the QP must act ----------------------------------------------------------------------------


def test_qp_meets_its_rows_when_it_must_act(justin, closing):
    """Forearms closing on the abdomen at about 1 m/s with torques beyond the limits: the QP torque
    meets every active barrier row (with the reported slack), the joint rows and the torque limits,
    differs from the sum torque, and reports the barrier rows it binds. The barrier, not only the
    torque box, shapes the answer: the QP without the pair rows violates the binding rows. The joint
    limits' task is left out: its torque away from left/right_arm_2's limits leaves every pair row
    slack at this state."""
    q, v, _, _, _, _ = closing
    tasks = [t for t in justin_stack(justin).tasks if t.name != "joint_limits"]
    plain = wbc.Controller(justin, tasks, torque_limit=False)
    tau_sum = plain.compute(q, v)
    ctrl = wbc.Controller(justin, tasks, mode="qp")
    tau = ctrl.compute(q, v)
    d = ctrl.diagnostics
    qp, info, nv, P = ctrl.qp, d.qp, justin.nv, ctrl.qp.P
    assert info.status.startswith("active set") or info.status == "PROXQP_SOLVED"
    assert info.fallback is None and d.fallback is None
    active = qp.pairs.active.copy()
    np.testing.assert_array_equal(active, ctrl.state.pairs.clearance < D_START)
    assert active.sum() >= 4
    lhs = qp.C[:P, :nv] @ tau + info.slack
    assert np.all(lhs[active] >= qp.l[:P][active] - row_tol(qp.l[:P][active]))
    Cj = qp.C[P:, :nv] @ tau
    assert np.all(Cj >= qp.l[P:] - row_tol(qp.l[P:])) and np.all(Cj <= qp.u[P:] + row_tol(qp.u[P:]))
    assert np.all(np.abs(tau) <= justin.effort_limit * (1 + 1e-9))
    assert np.abs(tau_sum / justin.effort_limit).max() > 1.5  # the sum torque is far outside the limits
    assert np.linalg.norm(tau - tau_sum) > 50.0
    # the binding rows: reported, active, tight; the other active rows are not
    assert info.binding.size >= 1 and np.all(active[info.binding])
    residual = lhs - qp.l[:P]
    assert np.all(np.abs(residual[info.binding]) <= 1e-5 * (1 + np.abs(qp.l[info.binding])))
    others = np.setdiff1d(np.flatnonzero(active), info.binding)
    assert np.all(residual[others] > 1e-3)
    free = solve_hard(qp, drop_pairs=True)
    assert free is not None
    assert np.all(qp.C[info.binding, :nv] @ free[:nv] < qp.l[info.binding] - 0.1)
    # the soft slack: barely used here, the barrier is feasible with s = 0 (see the report)
    assert 0.0 <= info.slack < 0.01
    assert solve_hard(qp) is not None


def test_tau_ext_enters_the_predicted_acceleration(justin, closing):
    """tau_ext shifts every row bound by -C tau_ext (qdd = M^-1 (tau + tau_ext - h)); the sum mode
    ignores it."""
    q, v, tau_sum, _, _, _ = closing
    ctrl = justin_stack(justin, "qp")  # its own: assemble overwrites the QP's arrays
    rng = np.random.default_rng(4)
    tau_ext = 5.0 * rng.normal(size=justin.nv)
    plain = justin_stack(justin, "sum")
    plain.torque_limit = False
    np.testing.assert_array_equal(plain.compute(q, v, 0.0, tau_ext), tau_sum)
    qp, nv = ctrl.qp, justin.nv
    ctrl.compute(q, v, 0.0)
    tau0 = ctrl.diagnostics.torques.sum(axis=0)
    qp.assemble(ctrl.state, tau0, None)
    qp.to_torque(ctrl.state, tau0)
    l0, u0, C = qp.l.copy(), qp.u.copy(), qp.C[:, :nv].copy()
    qp.assemble(ctrl.state, tau0, tau_ext)
    qp.to_torque(ctrl.state, tau0)
    finite = np.isfinite(l0)
    shift = C[finite] @ tau_ext
    assert np.abs(shift).max() > 1.0
    np.testing.assert_allclose(qp.l[finite], l0[finite] - shift, rtol=1e-12, atol=1e-9)
    fu = np.isfinite(u0)
    np.testing.assert_allclose(qp.u[fu], u0[fu] - C[fu] @ tau_ext, rtol=1e-12, atol=1e-9)


def test_infeasible_demand_is_relaxed():
    """Torque limits of 1 N m (a separately loaded robot) cannot stop the closing forearms: the hard
    problem (slack fixed at 0) is infeasible, the soft one is not (no joint-row conflict). The QP
    answers with finite torques within the shrunk limits and a slack far above the ~1e-3 m/s^2 the
    soft penalty leaves when the barrier can be met, with every barrier row met up to it."""
    weak = wbc.robots.load("justin")
    weak.effort_limit[:] = 1.0
    q, v = closing_state(weak)
    ctrl = justin_stack(weak, "qp")
    tau = ctrl.compute(q, v)
    d, qp, nv, P = ctrl.diagnostics, ctrl.qp, weak.nv, ctrl.qp.P
    assert solve_hard(qp) is None
    soft = solve_hard(qp, slack=True)
    assert soft is not None
    assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= 1.0 * (1 + 1e-9))
    assert d.fallback is None and d.qp.fallback is None
    assert d.qp.status in ("PROXQP_SOLVED", "PROXQP_MAX_ITER_REACHED: daqp solved")  # ProxQP, or DAQP at its cap
    assert d.qp.slack > 1.0
    assert d.qp.slack == pytest.approx(soft[nv], rel=1e-4)
    lhs = qp.C[:P, :nv] @ tau + d.qp.slack
    act = qp.pairs.active
    assert np.all(lhs[act] >= qp.l[:P][act] - row_tol(qp.l[:P][act]))
    assert d.qp.binding.size >= 1


class Push(Constraint):
    """qdd_j + s >= a (rad/s^2) on one joint, relaxed by a slack of its own (weight 1e-4: cheap)."""

    name = "push"
    rows, slacks, slack_weight = 1, 1, 1e-4

    def __init__(self, robot, joint: str, a: float):
        self.j, self.a = robot.joint_index(joint), a

    def fill(self, state, ctx, G, l, u):
        G[:] = 0.0
        G[0, self.j] = 1.0
        G[0, ctx.slack] = 1.0
        l[0], u[0] = self.a, np.inf


def test_a_constraint_with_its_own_slack_relaxes_only_its_rows(justin, closing):
    """A user row the torque limits cannot meet (qdd = 1e4 rad/s^2 on one elbow) with its own slack:
    x = (tau, s, sigma, s_push), the slack's weight its own; the push's slack takes the violation
    (reported by name) while the joint rows' and the barriers' slacks stay those of the problem
    without it; the torque is DAQP's optimum of the same problem."""
    q, v, _, _, d_ref, _ = closing
    nv = justin.nv
    ctrl = wbc.Controller(justin, justin_stack(justin).tasks, mode="qp", constraints=[Push(justin, "left_arm_4", 1e4)])
    qp = ctrl.qp
    assert qp.slack_columns == {"pair_barriers": slice(nv, nv + 1), "joint_limits": slice(nv + 1, nv + 2),
                                "push": slice(nv + 2, nv + 3)}
    assert qp.H[nv, nv] == qp.H[nv + 1, nv + 1] == QPSettings().slack_weight and qp.H[nv + 2, nv + 2] == 1e-4
    tau = ctrl.compute(q, v)
    info = ctrl.diagnostics.qp
    assert ctrl.diagnostics.fallback is None and set(info.slacks) == {"pair_barriers", "joint_limits", "push"}
    qdd = np.linalg.solve(ctrl.state.M, tau - ctrl.state.nle)[justin.joint_index("left_arm_4")]
    assert info.slacks["push"] > 1e3 and info.slacks["push"] == pytest.approx(1e4 - qdd)
    assert info.joint_slack < 1e-6 and info.slack == pytest.approx(d_ref.qp.slack, abs=1e-5)
    assert info.relaxed
    ref = DAQP().solve("check", qp.H, qp.g, qp.C, qp.l, qp.u, qp.lb, qp.ub)
    assert ref.x is not None
    np.testing.assert_allclose(tau, np.clip(ref.x[:nv], qp.lb[:nv], qp.ub[:nv]), rtol=0,
                               atol=1e-4 * np.abs(tau).max())


def test_constraint_slacks_are_checked(justin):
    class Bad(Push):
        slacks = -1

    class Pricey(Push):
        slack_weight = 0.0

    tasks = justin_stack(justin).tasks
    with pytest.raises(ValueError, match=r"constraints\[0\]\.slacks must be an integer >= 0"):
        wbc.Controller(justin, tasks, mode="qp", constraints=[Bad(justin, "left_arm_4", 1.0)])
    with pytest.raises(ValueError, match=r"constraints\[0\]\.slack_weight \(None or a number > 0\) must be"):
        wbc.Controller(justin, tasks, mode="qp", constraints=[Pricey(justin, "left_arm_4", 1.0)])


@pytest.fixture(scope="module")
def joint_row_conflict():
    """Shoulders 0.9 rad in, v scaled to 2 rad/s (above the 1.92 rad/s limit of left/right_arm_2,
    whose velocity rows then demand a deceleration) and 3 N m torque limits: the joint rows conflict
    with the torque box, so the problem without slacks is infeasible; with them it is not."""
    weak = wbc.robots.load("justin")
    weak.effort_limit[:] = 3.0
    q, v = closing_state(weak, shoulder=0.9, speed=2.0)
    ctrl = justin_stack(weak, "qp")
    tau = ctrl.compute(q, v)
    assert solve_hard(ctrl.qp) is None
    assert solve_hard(ctrl.qp, slack=True) is not None
    return weak, q, v, tau, ctrl


def test_joint_row_conflict_is_relaxed_not_failed(joint_row_conflict):
    """No exception and no fallback: the joint rows' slack gives way, the solve is reported relaxed,
    the torques are finite and within the limits."""
    weak, q, v, tau, ctrl = joint_row_conflict
    d = ctrl.diagnostics
    assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= 3.0 * (1 + 1e-9))
    assert d.fallback is None and d.qp.status in ("PROXQP_SOLVED", "PROXQP_MAX_ITER_REACHED: daqp solved")
    assert d.qp.relaxed and d.qp.joint_slack > 0.05


# --- solver failures ------------------------------------------------------------------------------


def boom():
    raise RuntimeError("boom")


@pytest.mark.parametrize("failure", ["raises", "nan"])
def test_solver_failure_falls_back_to_the_clipped_sum(justin, closing, monkeypatch, failure):
    """A solver that raises or returns NaN: the sum mode's torque (saturated, safety first), the
    reason in diagnostics.fallback, no exception; the next tick with a working solver is normal
    again."""
    q, v, tau_sum, tau_ok, _, _ = closing
    ctrl = justin_stack(justin, "qp")
    rescue, ctrl.qp.rescue = ctrl.qp.rescue, None  # the fallback itself (the rescue solver would answer)
    ctrl.qp.path.active_set = False  # the solver's failure (a guess would answer first)
    nan = SolverResult(np.full(justin.nv + 2, np.nan), "PROXQP_SOLVED", 3)
    # Solver.solve(key, H, g, C, l, u, lb, ub) is the one solver call of every backend and level; a
    # solver that raises breaks the Solver contract, and the QP must still fall back
    monkeypatch.setattr(ctrl.qp.solver, "solve", (lambda *a: boom()) if failure == "raises" else (lambda *a: nan))
    tau = ctrl.compute(q, v)
    d = ctrl.diagnostics
    np.testing.assert_array_equal(tau, justin_stack(justin, "sum").compute(q, v))
    assert not np.allclose(tau, tau_sum)  # the saturation did something
    assert d.fallback is not None and "QP not solved" in d.fallback and "summation torque" in d.fallback
    assert d.qp.fallback == d.fallback
    assert ("RuntimeError: boom" in d.fallback) if failure == "raises" else ("PROXQP_SOLVED" in d.fallback)
    monkeypatch.undo()
    ctrl.qp.rescue = rescue
    np.testing.assert_allclose(ctrl.compute(q, v), tau_ok, rtol=0, atol=1e-6)
    assert ctrl.diagnostics.fallback is None


def test_qpsolvers_failure_falls_back(justin, closing, monkeypatch):
    """qpsolvers returning None (its way to say "not solved") falls back as well."""
    q, v, tau_sum, _, _, _ = closing
    ctrl = wbc.Controller(justin, justin_stack(justin).tasks, mode="qp", qp_solver="qpsolvers:daqp")
    ctrl.qp.rescue, ctrl.qp.path.active_set = None, False
    monkeypatch.setattr(qpsolvers, "solve_qp", lambda *a, **k: None)
    tau = ctrl.compute(q, v)
    np.testing.assert_array_equal(tau, justin_stack(justin, "sum").compute(q, v))
    assert "QP not solved (failed)" in ctrl.diagnostics.fallback


# --- backends -------------------------------------------------------------------------------------


def test_the_documented_backends_are_installed():
    expected = {"proxqp", "qpsolvers:osqp", "qpsolvers:daqp", "qpsolvers:quadprog", "qpsolvers:clarabel",
                "qpsolvers:proxqp"}
    assert expected <= set(wbc.qp.available_solvers())


@pytest.mark.parametrize("solver", wbc.qp.available_solvers())
def test_every_backend_gives_the_same_torque(justin, closing, solver):
    """The same torque as ProxQP to 1e-4 relative (observed: <= 3e-8). OSQP is first-order (ADMM)
    and qpsolvers leaves it at its default tolerances eps_abs = eps_rel = 1e-3 on the residuals,
    without polishing; with M^-1's eigenvalues spread over ~4e3 that allows percent-level torque
    errors, so it is held to 5e-2 relative (observed 2e-2) and its slack is not compared."""
    q, v, _, tau_ref, d_ref, _ = closing
    ctrl = wbc.Controller(justin, justin_stack(justin).tasks, mode="qp", qp_solver=solver)
    tau = ctrl.compute(q, v)
    d = ctrl.diagnostics
    assert d.fallback is None and d.qp.status != "unconstrained"
    rtol = 5e-2 if solver == "qpsolvers:osqp" else 1e-4
    assert np.abs(tau - tau_ref).max() <= rtol * np.abs(tau_ref).max()
    if solver != "qpsolvers:osqp":  # Clarabel's interior point leaves a slack of ~2e-4 where it is 0
        assert d.qp.slack == pytest.approx(d_ref.qp.slack, abs=1e-3 if solver == "qpsolvers:clarabel" else 1e-5)


def test_torque_qp_via_justin_stack(justin, closing):
    """Replacing ctrl.qp by a TorqueQP with another solver works like the constructor argument."""
    q, v, _, tau_ref, _, _ = closing
    ctrl = justin_stack(justin, "qp")
    ctrl.qp = TorqueQP(justin, ctrl.pair_config, solver="qpsolvers:quadprog", settings=QPSettings(active_set=False))
    tau = ctrl.compute(q, v)
    assert ctrl.qp.solver.name == "qpsolvers:quadprog" and ctrl.diagnostics.qp.status == "solved"
    assert np.abs(tau - tau_ref).max() <= 1e-4 * np.abs(tau_ref).max()


# --- argument errors ------------------------------------------------------------------------------


def test_unknown_solver_and_mode_are_named(justin):
    tasks = justin_stack(justin).tasks
    with pytest.raises(ValueError, match="solver must be one of") as err:
        wbc.Controller(justin, tasks, mode="qp", qp_solver="gurobi")
    assert all(name in str(err.value) for name in wbc.qp.available_solvers())
    with pytest.raises(ValueError, match="solver must be one of"):
        TorqueQP(justin, PairConfig.from_distances(len(justin.skeleton.pairs), [D_START]),
                 solver="qpsolvers:nonexistent")
    with pytest.raises(ValueError, match=r"mode must be one of \('sum', 'qp'\)"):
        wbc.Controller(justin, tasks, mode="lqr")
    ctrl = wbc.Controller(justin, tasks)
    with pytest.raises(ValueError, match="mode must be one of"):
        ctrl.mode = "QP"
    assert ctrl.mode == "sum"


# --- mode switch ----------------------------------------------------------------------------------

T_SWITCH, T_END, DT = 0.8, 1.25, 1e-3


def run_with_switch(robot, blend_time):
    """Both hands pushed hard towards each other (experiment 2's pushes at 200 N, 1000 N/m), "sum"
    mode, switched to "qp" at T_SWITCH while the hands are held at ~0.09 m clearance. The QP keeps a
    margin of 0.2 m, so at the switch it asks for a different torque than the sum (the default margin
    of 0.02 m would leave the QP inactive and the test without teeth). A zero-torque probe after the
    pushes records each tick's diagnostics and flips the mode, inside wbc.Simulator's own loop."""
    ctrl = wbc.Controller(robot, justin_stack(robot).tasks, mode="sum", blend_time=blend_time,
                          qp_settings=QPSettings(margin=0.2))
    pushes = [HumanPush(f"{arm}_tcp", target=[0.55, y, 1.12], stiffness=1000.0, max_force=200.0, start=0.1,
                        duration=4.0, damping=10.0, ramp=0.2) for arm, y in (("left", -0.10), ("right", 0.10))]
    rec = {"blend": [], "mode": [], "sum": [], "qp": []}

    def probe(t, state):
        d = ctrl.diagnostics
        rec["blend"].append(d.blend)
        rec["mode"].append(d.mode)
        rec["sum"].append(d.torques.sum(axis=0))
        rec["qp"].append(d.qp)
        if t >= T_SWITCH - 1e-9:
            ctrl.mode = "qp"
        return np.zeros(robot.nv)

    log = wbc.Simulator(robot, ctrl, dt=DT).run(T_END, disturbance=[*pushes, probe])
    assert not log.saturated.any() and not log.fallback
    return log, np.array(rec["blend"]), rec["mode"], np.array(rec["sum"]), rec["qp"]


def per_tick_change(log, blend_time):
    """Largest per-tick torque change (N m) across the switch and blend, and over the rest of the
    hold phase (from 0.55 s, the hands settled, to the end, blend window excluded)."""
    change = np.abs(np.diff(log.tau, axis=0)).max(axis=1)  # change[i]: tick i -> i + 1
    t = log.t[1:]
    window = (t > T_SWITCH) & (t <= T_SWITCH + blend_time + 0.01)
    rest = (t >= 0.55) & ~window
    return change[window].max(), change[rest].max()


def test_mode_switch_blends_without_a_jump(justin):
    """With the default blend_time = 0.2 s the first "qp" tick outputs the sum torque (blend 0), the
    weight follows smoothstep((t - t_switch) / 0.2) to 1, and the torque has no jump: the largest
    per-tick change during the blend is at most twice the largest elsewhere in the hold phase. The
    blend adds at most max smoothstep' * dt / blend_time * |tau_qp - tau_sum| = 0.0075 * ~0.8 N m
    = 0.006 N m per tick on top of the two torques' own change, so a factor 2 leaves room; an
    unblended switch is ~10 times the reference (next test)."""
    blend_time = 0.2
    log, blend, mode, tau_sum, qps = run_with_switch(justin, blend_time)
    k = int(np.argmax(log.t > T_SWITCH + 1e-9))  # the first "qp" tick
    assert mode[k - 1] == "sum" and mode[k] == "qp" and all(m == "qp" for m in mode[k:])
    assert np.all(blend[:k] == 1.0) and all(x is None for x in qps[:k])  # no QP in sum mode
    assert all(x is not None and x.status != "unconstrained" for x in qps[k:k + 200])  # the QP acts
    n = int(round(blend_time / DT))
    expected = [smoothstep(j * DT / blend_time) for j in range(len(blend) - k)]
    np.testing.assert_allclose(blend[k:], expected, rtol=0, atol=1e-9)
    assert blend[k] == 0.0 and 0.0 < blend[k + n // 2] < 1.0 and np.all(blend[k + n:] == 1.0)
    assert np.all(np.diff(blend[k:]) >= 0.0) and np.diff(blend[k:]).max() <= 1.5 * DT / blend_time + 1e-12
    np.testing.assert_array_equal(log.tau[k], tau_sum[k])  # blend 0: the sum torque exactly
    gap = np.abs(log.tau[k + n + 1] - tau_sum[k + n + 1]).max()
    assert gap > 0.3  # after the blend the QP torque is really different from the sum
    across, rest = per_tick_change(log, blend_time)
    assert across <= 2.0 * rest, (across, rest)


def test_mode_switch_without_blend_is_one_tick(justin):
    """blend_time = 0: the first "qp" tick already has blend 1 and the QP's torque (as a fresh QP
    controller computes it at that tick's state), so the torque jumps by far more than 2 x the
    reference change of the previous test: that test would catch an unblended switch."""
    log, blend, mode, tau_sum, qps = run_with_switch(justin, 0.0)
    k = int(np.argmax(log.t > T_SWITCH + 1e-9))
    assert mode[k] == "qp" and np.all(blend == 1.0)
    fresh = wbc.Controller(justin, justin_stack(justin).tasks, mode="qp", qp_settings=QPSettings(margin=0.2))
    tau_qp = fresh.compute(log.q[k], log.v[k], log.t[k], log.tau_ext[k - 1])
    np.testing.assert_allclose(log.tau[k], tau_qp, rtol=0, atol=1e-5)
    assert np.abs(log.tau[k] - tau_sum[k]).max() > 0.3
    across, rest = per_tick_change(log, 0.0)
    assert across > 5.0 * rest, (across, rest)


# --- the paper's experiments in QP mode -----------------------------------------------------------


@pytest.mark.parametrize("experiment", ["experiment1", "experiment2"])
def test_experiments_in_qp_mode(justin, experiment):
    """No capsule touches, no fallback, no torque beyond the limits (the simulator clips, so the
    saturation flag is what shows the controller's own torque stayed inside), joint speeds within
    1.05 x their limits."""
    log = getattr(wbc.sim.scenarios, experiment)("qp", robot=justin)
    assert log.min_clearance > 0.0
    assert not log.fallback
    assert not log.saturated.any()
    assert np.all(np.abs(log.tau) <= justin.effort_limit)
    assert np.all(np.abs(log.v) <= 1.05 * justin.velocity_limit)


def test_tau_ext_is_checked_and_a_non_finite_estimate_is_ignored(justin, closing):
    """A tau_ext of the wrong length is refused, naming it; a list works; a NaN in the estimate is
    ignored for the tick (the QP predicts without it), and the diagnostics say so."""
    q, v, _, tau_ok, _, _ = closing
    ctrl = justin_stack(justin, "qp")
    with pytest.raises(ValueError, match="tau_ext must be 17 numbers"):
        ctrl.compute(q, v, 0.0, np.zeros(3))
    np.testing.assert_allclose(ctrl.compute(q, v, 0.0, [0.0] * justin.nv), tau_ok, rtol=0, atol=1e-6)
    bad = np.zeros(justin.nv)
    bad[5] = np.nan
    tau = ctrl.compute(q, v, 0.0, bad)
    np.testing.assert_allclose(tau, tau_ok, rtol=0, atol=1e-6)
    assert "tau_ext not finite" in ctrl.diagnostics.fallback


def test_toggling_the_mode_every_tick_does_not_jump(justin):
    """The mode flipped on every tick for 0.1 s while the hands are held: each switch turns the
    blend around where it stands, so the torque's per-tick change stays within twice the hold
    phase's (an outside campaign measured 207 N m jumps before)."""
    ctrl = wbc.Controller(justin, justin_stack(justin).tasks, mode="sum", qp_settings=QPSettings(margin=0.2))
    pushes = [HumanPush(f"{arm}_tcp", target=[0.55, y, 1.12], stiffness=1000.0, max_force=200.0, start=0.1,
                        duration=4.0, damping=10.0, ramp=0.2) for arm, y in (("left", -0.10), ("right", 0.10))]
    blends, modes = [], []

    def flip(t, state):
        blends.append(ctrl.diagnostics.blend)
        modes.append(ctrl.diagnostics.mode)
        if T_SWITCH - 1e-9 <= t < T_SWITCH + 0.1:
            ctrl.mode = "qp" if ctrl.mode == "sum" else "sum"
        return np.zeros(justin.nv)

    log = wbc.Simulator(justin, ctrl, dt=DT).run(T_END, disturbance=[*pushes, flip])
    change = np.abs(np.diff(log.tau, axis=0)).max(axis=1)
    k = int(np.argmax(log.t > T_SWITCH + 1e-9))
    toggling = change[k - 1:k + int(0.1 / DT)].max()
    rest = change[int(0.55 / DT):k - 1].max()
    # the weight of "qp" never got far from 0: each switch turned the ramp around at once
    modes_qp = [b if m == "qp" else 1.0 - b
                for b, m in zip(blends[k + 1:k + int(0.1 / DT)], modes[k + 1:], strict=False)]
    assert max(modes_qp) < 0.01
    assert toggling <= 2.0 * rest, (toggling, rest)


def test_a_reused_controller_starts_a_new_run_in_its_mode(justin):
    """Switched to "qp" on the last tick of one run and reused for another: Simulator.run resets
    it, so the new run's first tick applies the QP's torque (blend 1), as a fresh qp controller does,
    and time may start again from 0; without the reset, an earlier t is refused by name."""
    ctrl = justin_stack(justin, "sum")
    sim = wbc.Simulator(justin, ctrl)

    def late_switch(t, state):
        if t >= 0.049:
            ctrl.mode = "qp"
        return np.zeros(justin.nv)

    sim.run(0.05, disturbance=late_switch)
    assert ctrl.mode == "qp" and ctrl._blend_from == "sum"
    q, v = closing_state(justin)
    log = sim.run(0.002, q0=q, v0=v)
    fresh = wbc.Simulator(justin, justin_stack(justin, "qp")).run(0.002, q0=q, v0=v)
    np.testing.assert_allclose(log.tau[0], fresh.tau[0], rtol=0, atol=1e-9)
    assert ctrl.diagnostics.blend == 1.0
    with pytest.raises(ValueError, match="t must not go backwards"):
        ctrl.compute(q, v, 0.0)
