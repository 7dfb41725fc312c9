"""Bounded work per tick: the QP on a robot whose wrist torque limits bind (Baxter, 15 N m wrists,
one wrist joint cut to 3 N m), counted in solver iterations, never in seconds."""

import numpy as np
import pinocchio as pin
import pytest
from conftest import build_baxter
from wbc.tasks import CartesianImpedance, GravityCompensation, JointPosture, SkeletonAvoidance

import wbc
from wbc.qp import QPSettings
from wbc.qp.solvers import DAQP, ProxQP, SolverResult, make_solver


def reaching_controller(robot, solver, **kw):
    """Stiff TCP targets far above and ahead of the hands, turned by about 1 rad: the wrists
    cannot deliver what the impedances ask for."""
    imps = [CartesianImpedance(robot, robot.arms[s].tcp, stiffness=1500.0) for s in ("left", "right")]
    for task in imps:
        R, p = task.target_at(0.0)
        task.set_target(pin.SE3(pin.utils.rpyToMatrix(1.0, -0.7, 0.9) @ R, p + np.array([0.25, 0.0, 0.3])))
    tasks = [GravityCompensation(robot), *imps, JointPosture(robot, stiffness=2.0), SkeletonAvoidance(robot, 0.15)]
    return wbc.Controller(robot, tasks, mode="qp", qp_solver=solver, **kw)


def run(robot, ctrl, ticks=1200):
    """Semi-implicit Euler on the State's dynamics with the drives' limits; per tick the QP info."""
    q, v, st, infos = robot.neutral(), np.zeros(robot.nv), ctrl.state, []
    for i in range(ticks):
        tau = ctrl.compute(q, v, i * 1e-3)
        infos.append((ctrl.diagnostics.qp, tau.copy()))
        qdd = st.solve(np.clip(tau, -robot.effort_limit, robot.effort_limit) - st.nle)
        v = v + 1e-3 * qdd
        q = robot.integrate(q, 1e-3 * v)
    return infos


@pytest.fixture(scope="module")
def weak_baxter():
    robot = build_baxter()
    for arm in robot.arms.values():
        robot.effort_limit[arm.joints[-1]] = 3.0  # w2: 3 N m
    return robot


@pytest.mark.parametrize("name", ["proxqp", "daqp"])
def test_binding_wrist_limits_take_bounded_iterations(weak_baxter, name):
    robot = weak_baxter
    solver = make_solver(name)
    assert robot.effort_limit[robot.joint_index("left_w0")] == 15.0  # Baxter's own wrist limit
    ctrl = reaching_controller(robot, solver)
    infos = run(robot, ctrl)
    limit = robot.effort_limit
    bound = [np.any(np.abs(tau) >= limit * (1 - 1e-6)) for _, tau in infos]
    solved = [info for info, _ in infos if info.status != "unconstrained"]
    assert sum(bound) > 200 and len(solved) > 200  # the torque limits bind, the QP works on many ticks
    # the solver's cap, and the rescue's when the solver stopped at it
    assert max(info.iterations for info in solved) <= solver.max_iterations + ctrl.qp.rescue.max_iterations
    for info, tau in infos:
        assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= limit * (1 + 1e-9))
        assert info.fallback is None or "QP not solved" in info.fallback or "QP not converged" in info.fallback


def test_proxqp_caps_inner_and_outer_iterations():
    s = ProxQP(max_iter=7, max_iter_in=3)
    assert s.max_iterations == 28  # 7 outer iterations of up to 3 inner ones and one more
    with pytest.raises(ValueError, match="max_iter_in must be an integer >= 1"):
        ProxQP(max_iter_in=0)
    with pytest.raises(ValueError, match="max_iter must be an integer >= 1"):
        ProxQP(max_iter=-1)
    with pytest.raises(ValueError, match="eps_abs must be finite and > 0"):
        ProxQP(eps_abs=float("nan"))
    with pytest.raises(ValueError, match="iter_limit must be an integer >= 1"):
        DAQP(iter_limit=0)


class GivesUp(ProxQP):
    """A solver that always stops at its cap without an iterate."""

    def solve(self, key, *problem):
        return SolverResult(None, "PROXQP_MAX_ITER_REACHED", self.max_iterations)


TICKS = 10  #: RescueChain.ticks of the rescue test


def test_a_solver_that_gives_up_is_rescued(weak_baxter):
    """A solver that stops at its cap: the rescue solver (DAQP) answers the same problem, with no
    fallback, and (with RescueChain.ticks > 0) takes the next ticks first."""
    ctrl = reaching_controller(weak_baxter, GivesUp())
    ctrl.qp.path.active_set = False  # every constrained tick to the solver
    ctrl.qp.chain.ticks = TICKS
    infos = run(weak_baxter, ctrl, ticks=50)
    solved = [info for info, _ in infos if info.status != "unconstrained"]
    assert solved and not any(i.fallback for i in solved)
    assert solved[0].status == "PROXQP_MAX_ITER_REACHED: daqp solved"
    # the rescue takes the next TICKS problems first, then the solver gets one again
    first = TICKS + 1
    assert all(i.status == "daqp solved (after a rescue)" for i in solved[1:first])
    assert all(i.status == "PROXQP_MAX_ITER_REACHED: daqp solved" for i in solved[first::first])


def test_a_solver_that_gives_up_is_a_recorded_fallback(weak_baxter):
    """Without a rescue solver, a solver that stops at its cap (x None) leaves the tick with the
    saturated summation torque and the reason in the diagnostics; the next ticks go on."""
    ctrl = reaching_controller(weak_baxter, GivesUp())
    ctrl.qp.rescue, ctrl.qp.path.active_set = None, False
    infos = run(weak_baxter, ctrl, ticks=50)
    gave_up = [info for info, _ in infos if info.status != "unconstrained"]
    assert gave_up and all(i.fallback and "PROXQP_MAX_ITER_REACHED" in i.fallback for i in gave_up)


def test_the_budget_flag_reports_a_slow_tick(weak_baxter):
    """QPSettings.budget: a tick whose QP took longer is flagged (a budget of 1 ns flags every
    solved tick; the default 1 ms none of these)."""
    infos = run(weak_baxter, reaching_controller(weak_baxter, DAQP(), qp_settings=QPSettings(budget=1e-9)), 30)
    solved = [info for info, _ in infos if info.status != "unconstrained"]
    assert solved and all(info.over_budget for info in solved)  # not vacuous: some ticks solved a QP
    with pytest.raises(ValueError, match="QPSettings.budget must be finite and > 0"):
        reaching_controller(weak_baxter, "proxqp", qp_settings=QPSettings(budget=0.0))
